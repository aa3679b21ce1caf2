#!/usr/bin/env bash
# render_inputs.sh BRUME EXR_DIFF DIR: `brume render` takes every format `brume convert` reads (DIR holds
# the good files make_convert_files writes). Each renders to exactly the image of its .vdb conversion (the
# same readers, the same placement), and not to a blank image; a scene names them too, with its "read"
# object for raw arrays and meshes.
set -u
brume=$1 exrdiff=$2 dir=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fails=0
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
view=(--res 48x32 --eye 3,9,-40 --look-at 1.5,1,2 --sigma-a 0.02 --quiet)

same() {  # same NAME INPUT [read options...]: render INPUT directly, and through convert, and compare ($VIEW: more view options)
    local name=$1 in=$2
    shift 2
    "$brume" render "$in" -o "$work/$name-direct.exr" "${view[@]}" ${VIEW:-} "$@" || { fail "$name: render exited $?"; return; }
    "$brume" convert "$in" "$work/$name.vdb" --quiet "$@" || { fail "$name: convert exited $?"; return; }
    "$brume" render "$work/$name.vdb" -o "$work/$name-vdb.exr" "${view[@]}" ${VIEW:-} || { fail "$name: render of the .vdb"; return; }
    out=$("$exrdiff" "$work/$name-direct.exr" "$work/$name-vdb.exr")
    echo "$out" | grep -q "^rmse_rgba=0 max_rgba=0 " || fail "$name: direct render differs from the converted file's: $out"
    [ "$("$exrdiff" --alpha-max "$work/$name-direct.exr")" != 0 ] || fail "$name: blank image"
}

same nifti "$dir/good.nii"
same nrrd "$dir/good.nrrd"
same mrc "$dir/good.mrc"
same metaimage "$dir/good.mha"
same vtk "$dir/good.vtk"
same vti "$dir/good.vti"
same cube "$dir/good.cube"
dose=/usr/lib/python3/dist-packages/pydicom/data/test_files/rtdose.dcm
if [ -e "$dose" ]; then VIEW="--eye -234,-244,-500 --look-at -234,-244,-727" same dicom "$dose"; elif [ "${CI:-}" = true ]; then fail "python3-pydicom's rtdose.dcm missing under CI=true"; fi
"$brume" convert "$dir/good.nii" "$work/good.nvdb" --quiet
same nvdb "$work/good.nvdb"
cp "$dir/good.nii" "$work/no-extension"
same sniffed "$work/no-extension" --from nifti
printf 'v 0 0 0\nv 3 0 0\nv 3 2 0\nv 0 2 0\nv 0 0 4\nv 3 0 4\nv 3 2 4\nv 0 2 4\nf 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n' >"$work/box.obj"
same mesh "$work/box.obj" --voxel-size 0.25
same mesh-fog "$work/box.obj" --voxel-size 0.25 --fog
head -c $((4 * 3 * 5 * 4)) /dev/urandom >"$work/noise.raw"
same raw "$work/noise.raw" --dims 4,3,5 --type u32 --voxel-size 0.5

# Units a person does not have to guess: with no medium option the coefficients come from the volume, so
# the same array in millimetres and in metres (voxel 1 and 0.001) gives the same picture: bit for bit with
# exact shadows (every quantity brume computes is in cell space or scales with the voxel). The default
# look's transmittance cache is left out: which of its lookups fall back to exact rays at leaf faces
# depends on the rounding of positions, so its images agree only to the cache's own error.
head -c $((24 * 20 * 16)) /dev/urandom >"$work/noise8.raw"
"$brume" render "$work/noise8.raw" -o "$work/mm.exr" --dims 24,20,16 --type u8 --voxel-size 1 --res 48x32 --quiet --no-shadow-cache
"$brume" render "$work/noise8.raw" -o "$work/m.exr" --dims 24,20,16 --type u8 --voxel-size 0.001 --res 48x32 --quiet --no-shadow-cache
out=$("$exrdiff" "$work/mm.exr" "$work/m.exr")
echo "$out" | grep -q "^rmse_rgba=0 max_rgba=0 " || fail "millimetres and metres differ: $out"
[ "$("$exrdiff" --alpha-max "$work/mm.exr")" != 0 ] || fail "blank default-look image"
awk -v m="$("$exrdiff" --rgb-max "$work/mm.exr")" 'BEGIN { exit !(m > 0.05) }' || fail "the default look is a dark silhouette"
"$brume" render "$work/noise8.raw" -o "$work/d.exr" --dims 24,20,16 --type u8 --res 48x32 --quiet --explain >"$work/explain"
grep -q "^plan: look: default" "$work/explain" || fail "--explain does not say the default look: $(cat "$work/explain")"
grep -q "^plan: medium: chosen from the volume" "$work/explain" || fail "--explain does not say the chosen medium"
grep -q "^plan: single scattering: on" "$work/explain" || fail "the default look has no light: $(cat "$work/explain")"
"$brume" render "$work/noise8.raw" -o "$work/explicit.exr" --dims 24,20,16 --type u8 --res 48x32 --quiet --explain --sigma-a 0.01 >"$work/explain2"
grep -q "look: default\|chosen from the volume" "$work/explain2" && fail "an explicit --sigma-a still chose the medium"
grep -q "single scattering: off" "$work/explain2" || fail "an explicit medium got a light"

# A scene names a mesh and a raw array with their read options.
cat >"$work/scene.json" <<JSON
{"film": {"width": 48, "height": 32}, "camera": {"eye": [3, 9, -40], "look_at": [1.5, 1, 2]},
 "volumes": [{"file": "box.obj", "read": {"voxel_size": 0.25, "fog": true}, "medium": {"sigma_a": 0.02}}]}
JSON
"$brume" render "$work/scene.json" -o "$work/scene.exr" --quiet || fail "scene with a mesh: exit $?"
out=$("$exrdiff" "$work/scene.exr" "$work/mesh-fog-direct.exr")
echo "$out" | grep -q "^rmse_rgba=0 max_rgba=0 " || fail "scene mesh differs from the direct render: $out"
# Errors keep their one line: a raw array without its dimensions, and emission grids from a non-.vdb file.
"$brume" render "$work/noise.raw" -o "$work/x.exr" --quiet 2>"$work/err"
[ "$?" != 0 ] && [ "$(wc -l <"$work/err")" = 1 ] || fail "raw without --dims: $(cat "$work/err")"
cat >"$work/bad.json" <<JSON
{"volumes": [{"file": "box.obj", "medium": {"temperature_grid": "temperature"}}]}
JSON
"$brume" render "$work/bad.json" -o "$work/x.exr" --quiet 2>"$work/err"
[ "$?" = 2 ] && grep -q "not one" "$work/err" || fail "temperature grid of a mesh: $(cat "$work/err")"
[ ! -e "$work/x.exr" ] || fail "a failed render left its output"
[ "$fails" = 0 ] && echo "ok: every convert input renders as its conversion"
[ "$fails" = 0 ]
