#!/usr/bin/env bash
# convert_bad.sh BRUME DIR CASE: `brume convert` on one bad input (DIR/CASE.*, made by make_convert_files)
# exits 1 (2 for a usage error) with one line naming the file, in bounded time, leaving no output.
set -u
brume=$1 dir=$2 case=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
in=$(ls "$dir/$case".* 2>/dev/null | head -1)
want=1 extra=()
case $case in
    missing-file) in=$dir/no-such-file.nii ;;
    raw-size-mismatch) extra=(--dims 4,3,5 --type u16) ;;
    unknown-extension) want=2 ;;
    output-folder-missing) in=$dir/good.nii out=$work/no/such/out.vdb ;;
esac
[ -n "$in" ] || { echo "FAIL $case: no input file"; exit 1; }
out=${out:-$work/out.vdb}
timeout 120 "$brume" convert "$in" "$out" "${extra[@]}" >"$work/stdout" 2>"$work/err"
rc=$?
fails=0
[ "$rc" = "$want" ] || { echo "FAIL $case: exit $rc, expected $want"; cat "$work/err"; fails=1; }
[ "$(wc -l <"$work/err")" = 1 ] || { echo "FAIL $case: expected one line on stderr:"; cat "$work/err"; fails=1; }
name=$(basename "$in")
[ "$case" = output-folder-missing ] && name=out.vdb
grep -qF "$name" "$work/err" || { echo "FAIL $case: the message does not name $name: $(cat "$work/err")"; fails=1; }
[ ! -e "$out" ] || { echo "FAIL $case: left $out"; fails=1; }
ls -a "$work" | grep -q '\.tmp' && { echo "FAIL $case: left a temporary file"; fails=1; }
[ "$fails" = 0 ] && echo "ok $case: $(cat "$work/err")"
exit $fails
