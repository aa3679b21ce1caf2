#!/usr/bin/env bash
# render --tile and brume merge without a scheduler: parts of a frame merge into the whole frame bit for
# bit (RGBA and extra layers), with uneven bands; parts that do not fit are refused; farm submit --dry-run
# writes its scripts and submits nothing.
set -u
brume=$1 samples=$2 exrdiff=$3 litscene=$4  # samples/cloud_lit.json
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fails=0
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
"$samples" "$dir" --cloud-size 48 >/dev/null || { echo "FAIL: samples"; exit 1; }
cp "$litscene" "$dir/cloud_lit.json"
scene=$dir/cloud_lit.json
common=(--res 40x23 --quiet --aov depth,emission,direct,samples)
"$brume" render "$scene" -o "$dir/whole.exr" "${common[@]}" || fail "whole frame"
parts=()
for i in 0 1 2 3 4; do  # 23 rows in 5 bands: 4, 5, 4, 5, 5
    "$brume" render "$scene" -o "$dir/part$i.exr" --tile "$i/5" "${common[@]}" || fail "tile $i"
    parts+=("$dir/part$i.exr")
done
"$brume" merge "${parts[@]}" -o "$dir/merged.exr" --quiet || fail "merge"
out=$("$exrdiff" "$dir/whole.exr" "$dir/merged.exr")
echo "$out" | grep -q "identical=yes" || fail "merged parts differ from the whole frame: $out"
# The parts' counters are summed: the merged frame's rays are the whole frame's.
whole=$(tr -d '\0' <"$dir/whole.exr" | grep -ao 'brume/stats/rays.[^b]*' | head -1)
merged=$(tr -d '\0' <"$dir/merged.exr" | grep -ao 'brume/stats/rays.[^b]*' | head -1)
[ -n "$whole" ] && [ "$whole" = "$merged" ] || fail "ray counts: whole '$whole', merged '$merged'"
# --frame with patterns.
cp "$dir/part0.exr" "$dir/p0.0007.exr"; cp "$dir/part1.exr" "$dir/p1.0007.exr"; cp "$dir/part2.exr" "$dir/p2.0007.exr"
cp "$dir/part3.exr" "$dir/p3.0007.exr"; cp "$dir/part4.exr" "$dir/p4.0007.exr"
"$brume" merge --frame 7 "$dir/p0.####.exr" "$dir/p1.####.exr" "$dir/p2.####.exr" "$dir/p3.####.exr" "$dir/p4.####.exr" \
    -o "$dir/m.\$F4.exr" --quiet || fail "merge --frame"
[ -s "$dir/m.0007.exr" ] || fail "merge --frame wrote no m.0007.exr"
# Refusals: a part twice, a part missing, parts of another frame, bad --tile values.
check() {  # check NAME STATUS COMMAND...
    local name=$1 want=$2
    shift 2
    "$@" >"$dir/out" 2>"$dir/err"
    local got=$?
    [ "$got" = "$want" ] || { fail "$name: exit $got, expected $want: $(cat "$dir/err")"; return; }
    [ "$want" = 0 ] || [ "$(wc -l <"$dir/err")" = 1 ] || fail "$name: expected one line on stderr: $(cat "$dir/err")"
}
check merge-overlap 1 "$brume" merge "${parts[@]}" "$dir/part2.exr" -o "$dir/bad.exr"
check merge-gap 1 "$brume" merge "$dir/part0.exr" "$dir/part1.exr" -o "$dir/bad.exr"
"$brume" render "$scene" -o "$dir/other.exr" --res 40x24 --tile 4/5 --quiet
check merge-other-frame 1 "$brume" merge "$dir/part0.exr" "$dir/part1.exr" "$dir/part2.exr" "$dir/part3.exr" "$dir/other.exr" -o "$dir/bad.exr"
check merge-not-exr 1 "$brume" merge "$dir/nope.exr" -o "$dir/bad.exr"
[ -e "$dir/bad.exr" ] && fail "a refused merge left an output"
check tile-beyond 2 "$brume" render "$scene" -o "$dir/t.exr" --tile 5/5
check tile-word 2 "$brume" render "$scene" -o "$dir/t.exr" --tile a/b
check tile-png 2 "$brume" render "$scene" -o "$dir/t.png" --tile 0/2
check tile-more-than-rows 2 "$brume" render "$scene" -o "$dir/t.exr" --res 8x4 --tile 0/5
check tile-turntable 2 "$brume" render "$scene" -o "$dir/t.exr" --tile 0/2 --turntable 4
# farm submit --dry-run: the scripts, three sbatch commands, nothing submitted.
check farm-dry-run 0 "$brume" farm submit "$scene" --frames 1-3 --tiles 4 -o "$dir/frames/f.####.exr" --dir "$dir/farm" --dry-run -- --res 40x23
[ "$(grep -c '^sbatch --parsable' "$dir/out")" = 3 ] || fail "farm-dry-run: expected 3 sbatch commands: $(cat "$dir/out")"
grep -q '^#SBATCH --array=0-11$' "$dir/farm/render.sbatch" || fail "farm-dry-run: the render array is not 0-11"
grep -q '^#SBATCH --array=0-2$' "$dir/farm/merge.sbatch" || fail "farm-dry-run: the merge array is not 0-2"
[ -e "$dir/farm/farm.json" ] && fail "farm-dry-run wrote farm.json"
check farm-no-pattern 2 "$brume" farm submit "$scene" --frames 1-3 -o "$dir/f.exr" --dir "$dir/farm2" --dry-run
check farm-own-option 2 "$brume" farm submit "$scene" --frames 1-3 -o "$dir/f.#.exr" --dir "$dir/farm2" --dry-run -- --tile 0/2
check farm-frames-backwards 2 "$brume" farm submit "$scene" --frames 3-1 -o "$dir/f.#.exr" --dir "$dir/farm2" --dry-run
grep -q "^brume: farm submit: --frames: expected A-B with A <= B, got '3-1'" "$dir/err" || fail "farm-frames-backwards: $(cat "$dir/err")"
check farm-no-job 1 "$brume" farm status --dir "$dir/nowhere"
echo "merge test: $fails failed"
[ "$fails" = 0 ]
