#!/usr/bin/env bash
# The flat tree's layout seen from both sides: every member's offset and every buffer array's stride as
# glslang lays out std430 (reflection of layout_check.comp) equal what C++ uses (layout_offsets).
# Without glslangValidator (glslang-tools) it skips (exit 77); under CI=true it fails.
set -u
offsets=$1 include=$2 shader=$(dirname "$0")/layout_check.comp
if ! command -v glslangValidator >/dev/null; then
    echo "glslangValidator is not installed (apt-get install glslang-tools)"
    [ "${CI:-}" = true ] && exit 1
    exit 77
fi
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
glslangValidator -I"$include" -l -q --reflect-all-block-variables "$shader" >"$dir/refl" 2>&1 ||
    { echo "FAIL: glslang does not compile the layout"; cat "$dir/refl"; exit 1; }
# "name: offset N, ... topLevelArrayStride S" -> "name N S" (S 0 where the member is not in an array)
sed -n 's/^\([^:]*\): offset \([0-9]*\),.*/\1 \2/p' "$dir/refl" >"$dir/names"
paste -d' ' "$dir/names" <(sed -n 's/^[^:]*: offset [0-9]*,.*/&/p' "$dir/refl" |
    sed 's/.*topLevelArrayStride \([0-9]*\).*/\1/; t; s/.*/0/') >"$dir/glsl"
"$offsets" >"$dir/cpp"
fails=0
while read -r name off stride; do
    grep -qxF "$name $off $stride" "$dir/glsl" || { echo "FAIL: $name: C++ offset $off stride $stride, GLSL: $(awk -v n="$name" '$1 == n' "$dir/glsl" | head -1 | grep . || echo missing)"; fails=$((fails + 1)); }
done <"$dir/cpp"
n=$(wc -l <"$dir/cpp")
[ "$n" -ge 80 ] || { echo "FAIL: only $n members compared"; exit 1; }
[ "$fails" = 0 ] && echo "layout: $n members agree between C++ and GLSL std430"
[ "$fails" = 0 ]
