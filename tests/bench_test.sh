#!/usr/bin/env bash
# brume bench and the quality options on tiny scenes: the frontier's error falls as effort rises, the CSV
# parses, the plots are SVG, --scaling writes its curves, --quality and --error render.
set -u
brume=$1 samples=$2 exrdiff=$3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
"$samples" "$dir" --cloud-size 48 >/dev/null || { echo "FAIL: samples"; exit 1; }
field() {  # field CSV METHOD SETTING COLUMN
    awk -F, -v m="$2" -v s="$3" -v c="$4" '$1 == m && $2 == s { print $c }' "$1"
}
# a < b, both numbers: an empty field (a row that is missing) fails rather than reading as 0.
lt() {
    case "$1$2" in *[0-9]*) ;; *) return 1 ;; esac
    [ -n "$1" ] && [ -n "$2" ] && awk -v a="$1" -v b="$2" 'BEGIN { exit !(a + 0 < b + 0) }'
}
svg_ok() {
    head -1 "$1" | grep -q '^<?xml' && grep -q '<svg ' "$1" && tail -1 "$1" | grep -q '^</svg>$' &&
        [ "$(grep -c '<polyline' "$1")" -ge "$2" ] || fail "$1 is not the expected SVG"
    if command -v xmllint >/dev/null; then xmllint --noout "$1" || fail "$1 is not well-formed XML"; fi
}

# No lights: exact, march steps.
"$brume" bench "$dir/cloud.vdb" --out "$dir/b1" --res 40x24 --sigma-a 4 --quiet || fail "bench exited $?"
csv=$dir/b1/frontier.csv
[ "$(head -1 "$csv")" = "method,setting,effort,seconds,rmse,max_abs,over_1_255,rmse_alpha,max_alpha" ] || fail "CSV header"
awk -F, 'NR > 1 && NF != 9 { bad = 1 } END { exit bad }' "$csv" || fail "CSV rows do not have 9 fields"
[ "$(wc -l <"$csv")" -ge 10 ] || fail "CSV has $(wc -l <"$csv") lines"
coarse=$(field "$csv" "march trilinear" "step 4" 5) fine=$(field "$csv" "march trilinear" "step 0.125" 5)
lt "$fine" "$coarse" || fail "march error does not fall with the step: step 4 $coarse, step 0.125 $fine"
exact=$(field "$csv" "exact trilinear" "trilinear" 5)
lt "$exact" 1e-6 || fail "exact trilinear is $exact from the reference"
svg_ok "$dir/b1/frontier.svg" 3
grep -q '| march trilinear | step 1 |' "$dir/b1/frontier.md" || fail "Markdown table"

# Single scattering: marched shadows converge, the exact shadows are the reference's method.
"$brume" bench "$dir/cloud.vdb" --out "$dir/b2" --res 24x16 --sigma-a 0.5 --sigma-s 9 --light -0.75,-0.35,-0.56,25,24,21 \
    --quiet || fail "lit bench exited $?"
coarse=$(field "$dir/b2/frontier.csv" "marched shadows" "shadow step 4" 5)
fine=$(field "$dir/b2/frontier.csv" "marched shadows" "shadow step 0.125" 5)
lt "$fine" "$coarse" || fail "marched shadows do not converge: $coarse -> $fine"
field "$dir/b2/frontier.csv" "transmittance cache" "cache" 5 | grep -q . || fail "no cache row"

# A scene that asks for the cache: the exact-shadow row and the reference must still be exact.
cat >"$dir/lit.json" <<JSON
{"film": {"width": 24, "height": 16}, "volumes": [{"file": "cloud.vdb", "medium": {"sigma_a": 0.5, "sigma_s": 9}}],
 "lights": [{"type": "directional", "direction": [-0.75, -0.35, -0.56], "intensity": 25}],
 "integrator": {"shadow_cache": true, "shadow_step": 2}}
JSON
"$brume" bench "$dir/lit.json" --out "$dir/b4" --res 24x16 --quiet || fail "scene bench exited $?"
exact=$(field "$dir/b4/frontier.csv" "exact shadows" "exact" 5) cache=$(field "$dir/b4/frontier.csv" "transmittance cache" "cache" 5)
lt "$exact" 1e-6 || fail "exact shadows in a cache scene are $exact from the reference"
lt 1e-6 "$cache" || fail "the cache row ($cache) equals the reference: the scene's settings leaked"

# Random walks: error falls with spp; the reference states its own error.
"$brume" bench "$dir/cloud.vdb" --out "$dir/b3" --res 16x10 --sigma-a 0.5 --sigma-s 9 --light -0.75,-0.35,-0.56,25,24,21 \
    --bounces 2 --max-spp 16 --quiet || fail "walk bench exited $?"
one=$(field "$dir/b3/frontier.csv" "random walk" "1 spp" 5) sixteen=$(field "$dir/b3/frontier.csv" "random walk" "16 spp" 5)
lt "$sixteen" "$one" || fail "walk error does not fall with spp: $one -> $sixteen"
grep -q "half the RMSE between its halves" "$dir/b3/frontier.md" || fail "reference's own error not stated"

"$brume" bench "$dir/cloud.vdb" --out "$dir/s" --scaling --res 16x10 --quiet || fail "scaling exited $?"
[ "$(grep -c '^image size,' "$dir/s/scaling.csv")" = 4 ] || fail "scaling: image sizes"
[ "$(grep -c '^occupancy,' "$dir/s/scaling.csv")" = 4 ] || fail "scaling: occupancy"
for f in image-size occupancy grid-size threads; do svg_ok "$dir/s/scaling-$f.svg" 1; done

"$brume" render "$dir/cloud.vdb" -o "$dir/q.exr" --res 32x18 --quality draft --quiet || fail "--quality draft"
"$brume" render "$dir/cloud.vdb" -o "$dir/q.exr" --res 32x18 --quality best 2>/dev/null; [ $? = 2 ] || fail "--quality best is not a usage error"
"$brume" render "$dir/cloud.vdb" -o "$dir/e.exr" --res 64x36 --sigma-a 4 --error 1e-3 2>"$dir/err" || fail "--error"
grep -q -- "--error 1e-3: " "$dir/err" || fail "--error did not say what it chose: $(cat "$dir/err")"
[ -s "$dir/e.exr" ] || fail "--error wrote no image"
# The frame it renders is within its target of the reference (docs/accuracy.md says it stays under it).
"$brume" render "$dir/cloud.vdb" -o "$dir/ref.exr" --res 64x36 --sigma-a 4 --quality reference --quiet || fail "reference render"
rmse=$("$exrdiff" "$dir/e.exr" "$dir/ref.exr" | sed 's/^rmse_rgba=\([^ ]*\).*/\1/')
lt "$rmse" 1e-3 || fail "--error 1e-3 rendered a frame $rmse from the reference"
"$brume" bench --help | grep -q -- "--scaling" || fail "bench --help"
[ "$fails" = 0 ] && echo "bench tests passed"
[ "$fails" = 0 ]
