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
    unknown-extension | slc-volume) want=2 ;;
    output-folder-missing) in=$dir/good.nii out=$work/no/such/out.vdb ;;
esac
if [ "$case" = nvdb-flipped ]; then
    # A good .nvdb (written with a full checksum) with one byte changed, at offsets all through it: refused,
    # or (a byte of the file's redundant metadata) converted to what the good file gives.
    "$brume" convert "$dir/good.nii" "$work/good.nvdb" --compression none --quiet || { echo "FAIL $case: cannot make the file"; exit 1; }
    "$brume" convert "$work/good.nvdb" "$work/good.vdb" --quiet && "$brume" info "$work/good.vdb" | tail -n +2 >"$work/good.info"
    size=$(stat -c %s "$work/good.nvdb")
    fails=0 refused=0
    for at in 40 200 700 $((size / 3)) $((size / 2)) $((size - 30)); do
        cp "$work/good.nvdb" "$work/f.nvdb"
        printf '\x5a' | dd of="$work/f.nvdb" bs=1 seek=$at conv=notrunc status=none
        cmp -s "$work/good.nvdb" "$work/f.nvdb" && continue  # the byte was already 0x5a
        timeout 120 "$brume" convert "$work/f.nvdb" "$work/out.vdb" --quiet >"$work/stdout" 2>"$work/err"
        rc=$?
        if [ "$rc" = 0 ]; then
            "$brume" info "$work/out.vdb" | tail -n +2 | cmp -s - "$work/good.info" ||
                { echo "FAIL $case: byte $at: converted to something else"; fails=1; }
            rm -f "$work/out.vdb"
        else
            refused=$((refused + 1))
            [ "$rc" = 1 ] && [ "$(wc -l <"$work/err")" = 1 ] && [ ! -e "$work/out.vdb" ] ||
                { echo "FAIL $case: byte $at: exit $rc: $(cat "$work/err")"; fails=1; rm -f "$work/out.vdb"; }
        fi
    done
    [ "$refused" -ge 4 ] || { echo "FAIL $case: only $refused of the corrupted files were refused"; fails=1; }
    [ "$fails" = 0 ] && echo "ok $case: $refused of 6 refused, the rest converted as the good file"
    exit $fails
fi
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
