#!/usr/bin/env bash
# bad_input.sh BRUME EXR_DIFF DIR CASE: one bad input, as a user meets it. For a file case (DIR/CASE.vdb or
# DIR/CASE.json): `render` and `info` exit with status 1 and one line on stderr naming the file, in bounded
# time, leaving no output and nothing in the temporary folder. CASE "flips" runs every DIR/flip-*.vdb:
# each either fails that way or renders an image without a NaN.
set -u
brume=$1 exrdiff=$2 dir=$3 case=$4
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
export TMPDIR=$work/tmp
mkdir "$TMPDIR"
fails=0
fail() { echo "FAIL $case: $*"; fails=$((fails + 1)); }

# Refusals come within 120 s; files on which OpenVDB's reader loops (spin-*) within 5 s: brume promises 2 s
# plus an honest read of the file (0.3 s for these), and the rest is room for a slow or busy CI machine
# (0.1 to 0.9 s on 2 busy cores; 12 to 30 s before brume checked the root's counts and watched the reader).
limit_ms=120000
case $case in spin-*) limit_ms=5000 ;; esac
expect_error() {  # expect_error FILE COMMAND...
    local file=$1
    shift
    local start=$(date +%s%N)
    timeout 300 "$@" >"$work/out" 2>"$work/err"
    local rc=$? took=$((($(date +%s%N) - start) / 1000000))
    [ "$rc" = 1 ] || { fail "$* exited $rc, expected 1"; cat "$work/err"; return; }
    [ "$(wc -l <"$work/err")" = 1 ] || { fail "$* printed more than one line:"; cat "$work/err"; }
    grep -qF "$(basename "$file")" "$work/err" || fail "the message does not name $(basename "$file"): $(cat "$work/err")"
    [ "$took" -le "$limit_ms" ] || fail "took $took ms (the limit is $limit_ms)"
}

check_clean() {
    [ ! -e "$work/out.exr" ] || fail "a failed render left out.exr"
    [ -z "$(ls -A "$TMPDIR")" ] || fail "left files in TMPDIR: $(ls -A "$TMPDIR")"
    ls -a "$work" | grep -q '\.tmp' && fail "left a temporary file: $(ls -a "$work")"
}

if [ "$case" = flips ]; then
    n=0 ok=0
    for f in "$dir"/flip-*-*.vdb; do
        case $f in *flip-source*) continue ;; esac
        n=$((n + 1))
        timeout 300 "$brume" render "$f" -o "$work/out.exr" --res 16x16 --quiet 2>"$work/err"
        rc=$?
        if [ "$rc" = 0 ]; then
            ok=$((ok + 1))
            "$exrdiff" --finite "$work/out.exr" || fail "$f: NaN in the image"
            rm -f "$work/out.exr"
        elif [ "$rc" = 1 ]; then
            [ "$(wc -l <"$work/err")" = 1 ] && grep -qF "$(basename "$f")" "$work/err" || { fail "$f: message"; cat "$work/err"; }
        else
            fail "$f: exit status $rc"; cat "$work/err"
        fi
        check_clean
    done
    [ "$n" -ge 30 ] || fail "only $n flipped files"
    echo "$n flipped files: $ok rendered, $((n - ok)) refused"
elif [ "${case#output-}" != "$case" ]; then
    # Outputs that cannot be written; the input is good.
    in=$dir/good-zip.vdb
    case $case in
        output-missing-folder) out=$work/no/such/folder/out.exr ;;
        output-is-folder) out=$work/out.exr; mkdir "$out" ;;
        output-read-only-folder)
            # root writes through permission bits, so as root the read-only place is /proc.
            if [ "$(id -u)" = 0 ]; then out=/proc/brume-test-out.exr; else mkdir "$work/ro"; chmod 555 "$work/ro"; out=$work/ro/out.exr; fi ;;
        output-full-disk) out=$work/full.exr ;;
        output-full-disk-png) out=$work/full.png ;;
        *) echo "FAIL $case: unknown case"; exit 1 ;;
    esac
    if [ "${case#output-full-disk}" != "$case" ]; then
        # A disk that fills during the write: a 1 KiB file size limit (SIGXFSZ ignored, so writes fail with EFBIG).
        # The limit also stops a .vdb's tree from being handed over in shared memory (a memfd is a file), so
        # the input is a small NRRD, which brume reads in process: 8^3 bytes of 255.
        in=$work/box.nrrd
        printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: raw\n\n' >"$in"
        head -c 512 /dev/zero | tr '\0' '\377' >>"$in"
        expect_error "$out" bash -c 'trap "" XFSZ; ulimit -f 1; exec "$@"' _ "$brume" render "$in" -o "$out" --res 256x256 --quiet
        [ ! -e "$out" ] || fail "a failed write left $out"
    else
        expect_error "$out" "$brume" render "$in" -o "$out" --res 16x16 --quiet
        [ -d "$work/out.exr" ] || [ ! -e "$work/out.exr" ] || fail "a failed render left out.exr"
    fi
    ls -a "$work" "$work/ro" 2>/dev/null | grep -q '\.tmp' && fail "left a temporary file"
    [ -z "$(ls -A "$TMPDIR")" ] || fail "left files in TMPDIR"
elif [ -e "$dir/$case.json" ]; then
    cp "$dir"/*.json "$work/" 2>/dev/null
    expect_error "$case.json" "$brume" render "$dir/$case.json" -o "$work/out.exr" --quiet
    # Scenes whose only fault is one value (their volume is a good file): the message names its key.
    case $case in
        scene-g-out-of-range) key="volumes\[0\].medium.g must be in" ;;
        scene-negative-sigma) key="volumes\[0\].medium.sigma_a must not be negative" ;;
        *) key="" ;;
    esac
    [ -z "$key" ] || grep -q "$key" "$work/err" || fail "the message does not name the key ($key): $(cat "$work/err")"
    check_clean
else
    f=$dir/$case.vdb
    [ -e "$f" ] || { echo "FAIL $case: $f was not made"; exit 1; }
    case $case in
        type-mismatched-*)
            # A float grid's bytes under an int32 type name make a well-formed int32 grid, which is read
            # as density like any int32 grid: it renders (finite), or is refused as any bad file is.
            timeout 300 "$brume" render "$f" -o "$work/out.exr" --res 16x16 --quiet 2>"$work/err"
            rc=$?
            if [ "$rc" = 0 ]; then "$exrdiff" --finite "$work/out.exr" || fail "NaN in the image"; rm -f "$work/out.exr"
            else [ "$rc" = 1 ] && [ "$(wc -l <"$work/err")" = 1 ] || fail "exit $rc: $(cat "$work/err")"; fi ;;
        *) expect_error "$f" "$brume" render "$f" -o "$work/out.exr" --res 16x16 --quiet ;;
    esac
    check_clean
    case $case in
        # Well-formed files that hold nothing brume can render: `info` describes them (a file of no grids
        # is refused by info as by render: nothing in it to describe).
        non-affine-transform | wrong-grid-type | nonzero-background | type-mismatched-*)
            "$brume" info "$f" >"$work/out" 2>"$work/err" || fail "info failed on a well-formed file: $(cat "$work/err")" ;;
        *) expect_error "$f" "$brume" info "$f" ;;
    esac
    # Which guard refused a loop: brume's own check of the root's counts, or, where that cannot reach (a
    # stream's second grid), the watch on OpenVDB's reader (or its time limit, on a machine too busy to
    # give the child half a second of CPU time in 2 s).
    case $case in
        spin-stream-second-grid) grep -qE "went round in a loop|did not finish in" "$work/err" || fail "not stopped by the watch: $(cat "$work/err")" ;;
        spin-*) grep -q "root declares" "$work/err" || fail "not refused by the check of the root's counts: $(cat "$work/err")" ;;
    esac
fi
[ "$fails" = 0 ] && echo "ok $case"
[ "$fails" = 0 ]
