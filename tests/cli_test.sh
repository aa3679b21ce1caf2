#!/usr/bin/env bash
# The brume program as a user runs it: exit statuses, one-line errors, whole-or-absent outputs.
set -u
brume=$1
samples=$2
testfiles=$3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fails=0
pass=0
check() {  # check NAME EXPECTED_STATUS COMMAND...
    local name=$1 want=$2
    shift 2
    "$@" >"$dir/out" 2>"$dir/err"
    local got=$?
    if [ "$got" != "$want" ]; then
        echo "FAIL $name: exit $got, expected $want"; cat "$dir/err"; fails=$((fails + 1))
    elif [ "$want" != 0 ] && [ "$(wc -l <"$dir/err")" != 1 ]; then
        echo "FAIL $name: expected one line on stderr, got:"; cat "$dir/err"; fails=$((fails + 1))
    else
        pass=$((pass + 1))
    fi
}
"$samples" "$dir" --cloud-size 64 || { echo "FAIL: samples"; exit 1; }

check help 0 "$brume" --help
grep -q "brume render" "$dir/out" || { echo "FAIL: --help lacks render"; fails=$((fails + 1)); }
check render-help 0 "$brume" render --help
for opt in -o --grid --res --camera --eye --look-at --up --fov --ortho-width --sigma-a --emission \
           --density-scale --background --integrator --filter --step --threads --seed --quiet --threshold; do
    grep -q -- "$opt" "$dir/out" || { echo "FAIL: render --help lacks $opt"; fails=$((fails + 1)); }
done
check convert-help 0 "$brume" convert --help
for opt in --from --grid --dims --type --endian --voxel-size --half-width --fog --keep-nan --compression --half \
           --name --threshold --window --clip --resample --prune --stats; do
    grep -q -- "$opt" "$dir/out" || { echo "FAIL: convert --help lacks $opt"; fails=$((fails + 1)); }
done
check bench-help 0 "$brume" bench --help
for opt in --out --res --max-spp --peer --scaling --quiet; do
    grep -q -- "$opt" "$dir/out" || { echo "FAIL: bench --help lacks $opt"; fails=$((fails + 1)); }
done
"$brume" --help | grep -q "brume convert" || { echo "FAIL: --help lacks convert"; fails=$((fails + 1)); }
check version 0 "$brume" --version
check info 0 "$brume" info "$dir/cloud.vdb"
grep -q "active voxels" "$dir/out" || { echo "FAIL: info output"; fails=$((fails + 1)); }

check render-exr 0 "$brume" render "$dir/cloud.vdb" -o "$dir/a.exr" --res 64x36 --quiet
[ -s "$dir/a.exr" ] || { echo "FAIL: no exr"; fails=$((fails + 1)); }
check render-png 0 "$brume" render "$dir/cloud.vdb" -o "$dir/a.png" --res 64x36 --quiet --filter nearest --integrator march --step 0.5
[ -s "$dir/a.png" ] || { echo "FAIL: no png"; fails=$((fails + 1)); }
check quiet-is-quiet 0 "$brume" render "$dir/cloud.vdb" -o "$dir/q.png" --res 16x16 --quiet
[ ! -s "$dir/err" ] || { echo "FAIL: --quiet printed"; cat "$dir/err"; fails=$((fails + 1)); }
check summary-line 0 "$brume" render "$dir/cloud.vdb" -o "$dir/s.png" --res 16x16
grep -q "rays" "$dir/err" || { echo "FAIL: no summary line"; fails=$((fails + 1)); }
cat >"$dir/scene.json" <<JSON
{"film": {"width": 32, "height": 16, "output": "from_scene.exr"}, "volumes": [{"file": "cloud.vdb"}]}
JSON
check scene 0 "$brume" render "$dir/scene.json" -o "$dir/override.exr" --quiet
cat >"$dir/two.json" <<JSON
{"film": {"width": 32, "height": 16}, "volumes": [{"file": "cloud.vdb"}, {"file": "sphere.vdb", "medium": {"sigma_a": 0.5}}],
 "lights": [{"type": "directional", "direction": [0, -1, -1]}]}
JSON
check two-volumes 0 "$brume" render "$dir/two.json" -o "$dir/two.exr" --quiet --sigma-s 1 --explain
grep -q "volumes: 2" "$dir/out" || { echo "FAIL: two volumes not explained"; fails=$((fails + 1)); }
check two-volumes-bounces 0 "$brume" render "$dir/two.json" -o "$dir/two.exr" --quiet --sigma-s 1 --bounces 2 --spp 2
# A transfer function from the command line and from a scene (inline), and a JSON file beside the scene.
check tf-inline 0 "$brume" render "$dir/cloud.vdb" -o "$dir/tf.exr" --res 24x16 --quiet --tf "0:0,0,0,0;0.5:1,0.5,0.2,8" --explain
grep -q "transfer function 0:0,0,0,0;0.5:1,0.5,0.2,8" "$dir/out" || { echo "FAIL: --tf not in the plan"; fails=$((fails + 1)); }
check tf-colormap 0 "$brume" render "$dir/cloud.vdb" -o "$dir/tf.exr" --res 24x16 --quiet --tf viridis --tf-range 0.1,0.9 --explain
grep -q "colormap range: 0.1 to 0.9 (--tf-range)" "$dir/out" || { echo "FAIL: --tf-range not applied"; cat "$dir/out"; fails=$((fails + 1)); }
check tf-range-reversed 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf viridis --tf-range 0.9,0.1
check tf-range-no-colormap 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf "0:0;1:1" --tf-range 0,1
check tf-unknown-preset 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf CT-Nope
echo '{"unit_distance": 0.05, "points": [[0, 0, 0, 0, 0], [0.5, 1, 0.5, 0.2, 0.3]]}' >"$dir/tf.json"
cat >"$dir/tf_scene.json" <<JSON
{"film": {"width": 24, "height": 16}, "volumes": [{"file": "cloud.vdb", "medium": {"transfer_function": "tf.json"}}]}
JSON
check tf-scene-file 0 "$brume" render "$dir/tf_scene.json" -o "$dir/tf2.exr" --quiet --explain
grep -q "opacity per 0.05 world units" "$dir/out" || { echo "FAIL: the scene's transfer function file was not read"; cat "$dir/out"; fails=$((fails + 1)); }
# The march through several volumes, with single scattering: what it computes, said by --explain.
check two-volumes-march 0 "$brume" render "$dir/two.json" -o "$dir/two.exr" --quiet --sigma-s 1 --integrator march --explain
grep -q "march integrator.*in-scattered light per sample" "$dir/out" || { echo "FAIL: the march through two volumes does not scatter"; cat "$dir/out"; fails=$((fails + 1)); }
[ -s "$dir/two.exr" ] || { echo "FAIL: the march through two volumes wrote nothing"; fails=$((fails + 1)); }
[ -s "$dir/override.exr" ] || { echo "FAIL: -o did not override the scene"; fails=$((fails + 1)); }

check explain 0 "$brume" render "$dir/cloud.vdb" -o "$dir/l.exr" --res 16x16 --quiet --explain --sigma-s 2 --light 0,0,-1 --light -1,0,0,1,0.5,0.2 --env 0.1 --shadow-cache
grep -q "single scattering: on" "$dir/out" || { echo "FAIL: --explain"; cat "$dir/out"; fails=$((fails + 1)); }
check explain-off 0 "$brume" render "$dir/cloud.vdb" -o "$dir/l.exr" --res 16x16 --quiet --explain --light 0,0,-1 --sigma-a 1
grep -q "single scattering: off" "$dir/out" || { echo "FAIL: --explain without sigma_s"; fails=$((fails + 1)); }
for opt in --sigma-s --g --light --env --shadow-cache --shadow-step --explain --dry-run --json --stats-json --quality --error --strict --bounces --spp; do
    "$brume" render --help | grep -q -- "$opt" || { echo "FAIL: render --help lacks $opt"; fails=$((fails + 1)); }
done

# Voxels that are not densities: rendered as 0 with one warning line, or refused with --strict.
"$testfiles" "$dir" || { echo "FAIL: test files"; exit 1; }
"$brume" render "$dir/nan.vdb" -o "$dir/nan.exr" --res 16x16 >"$dir/out" 2>"$dir/err"
[ $? = 0 ] && grep -q "3 voxels are not a density (1 NaN, 1 infinite, 1 negative)" "$dir/err" \
    && [ "$(grep -c warning "$dir/err")" = 1 ] || { echo "FAIL: NaN voxels warning"; cat "$dir/err"; fails=$((fails + 1)); }
check strict 1 "$brume" render "$dir/nan.vdb" -o "$dir/strict.exr" --strict
[ ! -e "$dir/strict.exr" ] || { echo "FAIL: --strict left an image"; fails=$((fails + 1)); }
# The same for every grid a render reads: here a temperature grid, and a second volume.
cat >"$dir/temp.json" <<JSON
{"film": {"width": 16, "height": 16}, "volumes": [{"file": "nan_temperature.vdb", "medium": {"temperature_grid": "temperature"}}]}
JSON
"$brume" render "$dir/temp.json" -o "$dir/t.exr" >"$dir/out" 2>"$dir/err"
[ $? = 0 ] && grep -q "1 voxels are not a density (1 NaN, 0 infinite, 0 negative) in .*nan_temperature.vdb 'temperature'" "$dir/err" \
    || { echo "FAIL: NaN temperature warning"; cat "$dir/err"; fails=$((fails + 1)); }
check strict-temperature 1 "$brume" render "$dir/temp.json" -o "$dir/strict.exr" --strict
grep -q "'temperature' has 1 voxels" "$dir/err" || { echo "FAIL: --strict temperature message"; cat "$dir/err"; fails=$((fails + 1)); }
cat >"$dir/twonan.json" <<JSON
{"film": {"width": 16, "height": 16}, "volumes": [{"file": "cloud.vdb"}, {"file": "nan.vdb"}]}
JSON
check strict-second-volume 1 "$brume" render "$dir/twonan.json" -o "$dir/strict.exr" --strict
[ ! -e "$dir/strict.exr" ] || { echo "FAIL: --strict left an image"; fails=$((fails + 1)); }

# Usage errors: status 2.
check bad-light 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --light 1,2
check bad-g 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --g 1.5
check tf-unsorted 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf "0.5:1;0.2:0"
check tf-duplicate 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf "0.5:1;0.5:0"
check tf-nan 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf "nan:1"
check tf-negative 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf "0:1,1,1,-0.5"
check tf-empty 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf ""
check tf-unit-without-tf 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf-unit-distance 2
check tf-missing-file 1 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --tf "$dir/nope.json"
grep -q "nope.json: cannot read the transfer function" "$dir/err" || { echo "FAIL: a missing --tf file is not named"; fails=$((fails + 1)); }
check no-args 2 "$brume"
check bad-command 2 "$brume" paint
check bad-flag 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --frobnicate
check bad-res 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --res 12
check bad-camera 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --camera fisheye
check missing-value 2 "$brume" render "$dir/cloud.vdb" -o
check negative-sigma 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --sigma-a -1
check no-output 2 "$brume" render "$dir/cloud.vdb"
check bad-fov 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --fov 180
check eye-at-look-at 2 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --eye 0,0,0 --look-at 0,0,0
# Run-time errors: status 1, no output left.
check missing-file 1 "$brume" render "$dir/nope.vdb" -o "$dir/x.exr"
printf 'not a vdb file at all' >"$dir/junk.vdb"
check junk-file 1 "$brume" render "$dir/junk.vdb" -o "$dir/x.exr"
: >"$dir/empty.vdb"
check empty-file 1 "$brume" render "$dir/empty.vdb" -o "$dir/x.exr"
head -c 3000 "$dir/cloud.vdb" >"$dir/trunc.vdb"
check truncated-file 1 "$brume" render "$dir/trunc.vdb" -o "$dir/x.exr"
# Truncations that make OpenVDB 10 hang, allocate without bound or load a different tree in process.
for n in 10 100 200 300 500 1000 20000; do
    head -c $n "$dir/box.vdb" >"$dir/cut$n.vdb"
    check truncated-$n 1 timeout 120 "$brume" render "$dir/cut$n.vdb" -o "$dir/x.exr"
    check info-truncated-$n 1 timeout 120 "$brume" info "$dir/cut$n.vdb"
done
check wrong-grid 1 "$brume" render "$dir/cloud.vdb" -o "$dir/x.exr" --grid nope
check missing-folder 1 "$brume" render "$dir/cloud.vdb" -o "$dir/no/such/x.exr"
mkdir "$dir/isdir.exr"
check output-is-folder 1 "$brume" render "$dir/cloud.vdb" -o "$dir/isdir.exr"
check bad-extension 1 "$brume" render "$dir/cloud.vdb" -o "$dir/x.tiff"
echo '{"camera": {"fov_deg": "x"}}' >"$dir/bad.json"
check bad-scene 1 "$brume" render "$dir/bad.json" -o "$dir/x.exr"
grep -q "bad.json: camera.fov_deg" "$dir/err" || { echo "FAIL: scene error does not name file and key"; fails=$((fails + 1)); }
check info-missing 1 "$brume" info "$dir/nope.vdb"
[ ! -e "$dir/x.exr" ] || { echo "FAIL: a failed render left x.exr"; fails=$((fails + 1)); }
ls -a "$dir" | grep -q tmp && { echo "FAIL: temporary file left"; fails=$((fails + 1)); }

# Machine-readable: --dry-run --json prints the plan as JSON (and renders nothing); --stats-json writes the
# frame's counters, whose ray count is the pixel count; --json without --explain or --dry-run is a usage error.
jcheck() {  # jcheck NAME FILE PYTHON_EXPR (on d, the parsed JSON)
    python3 -c "import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if ($3) else 1)" "$2" ||
        { echo "FAIL $1: $(head -c 300 "$2")"; fails=$((fails + 1)); }
}
check dry-run-json 0 "$brume" render "$dir/cloud.vdb" -o "$dir/j.exr" --res 32x16 --light 0,-1,0,2,2,2 --sigma-s 1 --dry-run --json --quiet
[ ! -e "$dir/j.exr" ] || { echo "FAIL: --dry-run wrote an image"; fails=$((fails + 1)); }
jcheck dry-run-json "$dir/out" 'd["plan"]["scattering"] and d["plan"]["lights"] == 1 and len(d["camera"]["eye"]) == 3 and d["volume"]["grid"] == "density" and d["volume"]["load"]["child_process"]'
check stats-json 0 "$brume" render "$dir/cloud.vdb" -o "$dir/j.exr" --res 32x16 --quiet --stats-json "$dir/stats.json"
jcheck stats-json "$dir/stats.json" 'd["stats"]["rays"] == 32 * 16 and d["width"] == 32 and d["stats"]["seconds"] > 0 and d["output"].endswith("j.exr")'
ls "$dir" | grep -q 'stats.json.tmp' && { echo "FAIL: stats temporary left"; fails=$((fails + 1)); }
check json-alone 2 "$brume" render "$dir/cloud.vdb" -o "$dir/j2.exr" --json


# brume slice: outputs, and one-line refusals of bad flags.
check slice-png 0 "$brume" slice "$dir/cloud.vdb" -o "$dir/s.png" --axis y --quiet
check slice-exr 0 "$brume" slice "$dir/cloud.vdb" -o "$dir/s.exr" --plane 0,0,0,1,1,0 --quiet
check slice-ortho3 0 "$brume" slice "$dir/cloud.vdb" -o "$dir/s3.png" --ortho3 --colormap viridis --window 0.5 --level 0.3 --quiet
[ -s "$dir/s.png" ] && [ -s "$dir/s.exr" ] && [ -s "$dir/s3.png" ] || { echo "FAIL: slice wrote no image"; fails=$((fails + 1)); }
check slice-bad-axis 2 "$brume" slice "$dir/cloud.vdb" -o "$dir/b.png" --axis w
check slice-two-planes 2 "$brume" slice "$dir/cloud.vdb" -o "$dir/b.png" --axis x --ortho3
check slice-bad-plane 2 "$brume" slice "$dir/cloud.vdb" -o "$dir/b.png" --plane 0,0,0,0,0,0
check slice-bad-colormap 2 "$brume" slice "$dir/cloud.vdb" -o "$dir/b.png" --colormap jet
check slice-bad-output 2 "$brume" slice "$dir/cloud.vdb" -o "$dir/b.jpg"
check slice-missing-file 1 "$brume" slice "$dir/none.vdb" -o "$dir/b.png"
[ -e "$dir/b.png" ] && { echo "FAIL: a refused slice left an image"; fails=$((fails + 1)); }
# brume render --iso: a frame, and the refusals.
check iso-render 0 "$brume" render "$dir/cloud.vdb" -o "$dir/iso.png" --res 64x36 --iso 0.3 --quiet
# An isovalue at the data's smallest value (its empty space) draws nothing: refused naming the range.
check iso-bad-value 1 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --iso 0
check aov-slices 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.exr" --aov depth --integrator slices
check aov-gpu 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.exr" --aov depth --device gpu
check aov-unknown 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.exr" --aov depth,glow
check iso-with-slices 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --iso 0.3 --integrator slices
# What a projection or a lone isosurface cannot show is refused, not dropped (each once rendered without it).
check blend-tf-iso 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --blend max --tf viridis --iso 0.3
grep -q "^brume: --iso takes no --blend" "$dir/err" || { echo "FAIL blend-tf-iso: $(cat "$dir/err")"; fails=$((fails + 1)); }
check blend-pre 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --blend max --tf viridis --classify pre
grep -q "^brume: --classify pre does not apply to --blend" "$dir/err" || { echo "FAIL blend-pre: $(cat "$dir/err")"; fails=$((fails + 1)); }
check iso-slice-plane 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --iso 0.3 --slice-plane 0,0,0,0,0,1
grep -q "^brume: --slice-plane is drawn inside a volume's composite" "$dir/err" || { echo "FAIL iso-slice-plane: $(cat "$dir/err")"; fails=$((fails + 1)); }
check tf-iso-slice-plane 0 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --res 32x18 --iso 0.3 --tf viridis --slice-plane 0,0,0,0,0,1 --quiet
# The GPU path's flags, and what it refuses (the refusal is found before any context is made).
check device-bad 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --device gpx
check device-index-bad 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --device gpu:x
check gpu-format-on-cpu 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --gpu-format r16f
check gpu-refuses-iso 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --iso 0.3 --device gpu
check gpu-refuses-error 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --error 1e-3 --device gpu
check turntable-zero 2 "$brume" render "$dir/cloud.vdb" -o "$dir/b.png" --turntable 0
# A turntable writes its frames, numbered in place of the #s.
check turntable 0 "$brume" render "$dir/cloud.vdb" -o "$dir/spin.##.png" --res 16x16 --turntable 3 --quiet
for k in 00 01 02; do [ -s "$dir/spin.$k.png" ] || { echo "FAIL turntable: no frame $k"; fails=$((fails + 1)); }; done
# A 3-frame sequence writes 3 files, one camera for all (framed over the sequence), and --resume renders none.
cp "$dir/cloud.vdb" "$dir/seq.0001.vdb"; cp "$dir/sphere.vdb" "$dir/seq.0002.vdb"; cp "$dir/box.vdb" "$dir/seq.0003.vdb"
check frames 0 "$brume" render "$dir/seq.####.vdb" --frames 1-3 --res 16x16 --sigma-a 1 -o "$dir/f.\$F4.exr" --explain
for k in 0001 0002 0003; do [ -s "$dir/f.$k.exr" ] || { echo "FAIL frames: no frame $k"; fails=$((fails + 1)); }; done
[ "$(grep -c '^camera:' "$dir/out")" = 3 ] && [ "$(grep '^camera:' "$dir/out" | sort -u | wc -l)" = 1 ] ||
    { echo "FAIL frames: the camera is not the same for every frame:"; grep '^camera:' "$dir/out"; fails=$((fails + 1)); }
# With no coefficient given the medium is chosen once for the sequence: the same for every frame.
check frames-chosen 0 "$brume" render "$dir/seq.####.vdb" --frames 1-3 --res 16x16 -o "$dir/c.\$F.png" --explain
[ "$(grep -c '^medium:' "$dir/out")" = 3 ] && [ "$(grep '^medium:' "$dir/out" | sort -u | wc -l)" = 1 ] ||
    { echo "FAIL frames-chosen: the medium changes between frames:"; grep '^medium:' "$dir/out"; fails=$((fails + 1)); }
[ -s "$dir/c.1.png" ] && [ -s "$dir/c.3.png" ] || { echo "FAIL frames-chosen: \$F not filled in"; fails=$((fails + 1)); }
before=$(stat -c %Y.%s "$dir"/f.000?.exr)
check frames-resume 0 "$brume" render "$dir/seq.####.vdb" --frames 1-3 --res 16x16 --sigma-a 1 -o "$dir/f.\$F4.exr" --resume
grep -q "0 rendered, 3 skipped" "$dir/err" || { echo "FAIL frames-resume: $(cat "$dir/err")"; fails=$((fails + 1)); }
[ "$before" = "$(stat -c %Y.%s "$dir"/f.000?.exr)" ] || { echo "FAIL frames-resume: a frame was rewritten"; fails=$((fails + 1)); }
rm "$dir/f.0002.exr"
check frames-resume-one 0 "$brume" render "$dir/seq.####.vdb" --frames 1-3 --res 16x16 --sigma-a 1 -o "$dir/f.\$F4.exr" --resume --quiet
[ -s "$dir/f.0002.exr" ] || { echo "FAIL frames-resume-one: frame 2 not rendered again"; fails=$((fails + 1)); }
# A keyframed camera follows its keys over a sequence (a scene whose volume file is the pattern).
cat >"$dir/keys.json" <<'JSON'
{"camera": {"keys": [{"frame": 1, "eye": [0, 0, 5], "look_at": [0, 0, 0]}, {"frame": 3, "eye": [4, 0, 1], "look_at": [0, 2, 0]}]},
 "film": {"width": 16, "height": 16},
 "volumes": [{"file": "seq.####.vdb", "medium": {"sigma_a": 1}}]}
JSON
check frames-keys 0 "$brume" render "$dir/keys.json" --frames 1-3 --explain --quiet -o "$dir/k.####.png"
grep -q '^camera: persp eye 2,0,3 look_at 0,1,0 ' "$dir/out" ||
    { echo "FAIL frames-keys: frame 2's camera is not halfway:"; grep '^camera:' "$dir/out"; fails=$((fails + 1)); }
[ -s "$dir/k.0003.png" ] || { echo "FAIL frames-keys: no frame 3"; fails=$((fails + 1)); }
# An --up over a keyframed camera replaces every key's up and holds for the whole path, under motion blur
# too (it once did nothing there).
sed 's/"film"/"motion_blur": {"samples": 4}, "film"/; s/\("look_at": \[[^]]*\]\)}/\1, "up": [0, 1, 0]}/g' "$dir/keys.json" >"$dir/keys_mb.json"
[ "$(grep -o '"up"' "$dir/keys_mb.json" | wc -l)" = 2 ] || { echo "FAIL keys-motion: the keys have no up of their own"; fails=$((fails + 1)); }
check keys-motion 0 "$brume" render "$dir/keys_mb.json" --frames 2-2 --quiet -o "$dir/km.png"
check keys-motion-up 0 "$brume" render "$dir/keys_mb.json" --frames 2-2 --quiet -o "$dir/kmu.png" --up 1,1,0
cmp -s "$dir/km.0002.png" "$dir/kmu.0002.png" && { echo "FAIL keys-motion-up: --up changed nothing"; fails=$((fails + 1)); }
check frames-bad 2 "$brume" render "$dir/seq.####.vdb" --frames 3-1 -o "$dir/f.exr"
check frames-word 2 "$brume" render "$dir/seq.####.vdb" --frames one-three -o "$dir/f.exr"
grep -q "^brume: --frames: expected A-B (frame numbers, A <= B), got 'one-three'" "$dir/err" || { echo "FAIL frames-word: $(cat "$dir/err")"; fails=$((fails + 1)); }
check resume-alone 2 "$brume" render "$dir/cloud.vdb" --resume -o "$dir/f.exr"
check frames-missing 1 "$brume" render "$dir/seq.####.vdb" --frames 1-4 --res 16x16 --sigma-a 1 -o "$dir/g.####.exr"
# AOV layers of a volume frame, with their names and brume's header attributes in the EXR.
check aov-layers 0 "$brume" render "$dir/cloud.vdb" -o "$dir/aov.exr" --res 32x18 --quiet \
    --aov beauty,alpha,depth,transmittance,emission,direct,albedo,normal,position,samples
for name in depth.Z transmittance.R emission.G direct.B albedo.R N.X P.Z samples.Y brume/version brume/command brume/camera worldToCamera; do
    grep -aq "$name" "$dir/aov.exr" || { echo "FAIL aov-layers: no $name in the EXR header"; fails=$((fails + 1)); }
done
# Meshes: a quad (OBJ) as a holdout in front of the cloud, a ground plane, a missing mesh, refusals.
cat >"$dir/quad.obj" <<'OBJ'
v -0.3 -0.3 0.2
v 0.3 -0.3 0.2
v 0.3 0.3 0.2
v -0.3 0.3 0.2
f 1 2 3 4
OBJ
cat >"$dir/mesh.json" <<JSON
{"film": {"width": 48, "height": 27},
 "volumes": [{"file": "cloud.vdb", "medium": {"sigma_a": 2, "sigma_s": 6}}],
 "lights": [{"type": "directional", "direction": [-1, -1, -1], "intensity": 3}],
 "meshes": [{"file": "quad.obj", "translate": [0, 0, 0.3], "material": {"holdout": true}},
            {"file": "quad.obj", "scale": 0.5, "rotate_deg": [0, 90, 0], "material": {"color": [0.8, 0.2, 0.1], "specular": 0.4}}],
 "ground": {"material": {"color": 0.5}}}
JSON
check mesh-render 0 "$brume" render "$dir/mesh.json" -o "$dir/mesh.png" --explain
grep -q '^plan: surfaces: 3 mesh(es), 6 triangles' "$dir/out" || { echo "FAIL mesh-render: no surfaces line"; grep surfaces "$dir/out"; fails=$((fails + 1)); }
check mesh-frame 0 "$brume" render "$dir/mesh.json" -o "$dir/mesh.png" --quiet
[ -s "$dir/mesh.png" ] || { echo "FAIL mesh-frame: no image"; fails=$((fails + 1)); }
sed 's/quad.obj", "translate/none.obj", "translate/' "$dir/mesh.json" >"$dir/mesh-missing.json"
check mesh-missing 1 "$brume" render "$dir/mesh-missing.json" -o "$dir/m.png"
grep -q 'meshes\[0\]' "$dir/err" || { echo "FAIL mesh-missing: the error does not name the entry"; cat "$dir/err"; fails=$((fails + 1)); }
check mesh-with-bounces 2 "$brume" render "$dir/mesh.json" -o "$dir/m.png" --bounces 2
sed 's/"specular": 0.4/"specular": 4/' "$dir/mesh.json" >"$dir/mesh-bad.json"
check mesh-bad-material 1 "$brume" render "$dir/mesh-bad.json" -o "$dir/m.png"
[ -e "$dir/m.png" ] && { echo "FAIL: a refused mesh scene left an image"; fails=$((fails + 1)); }
# Motion blur: a box with a velocity grid, a missing velocity grid, a backwards shutter.
check motion-blur 0 "$brume" render "$dir/moving.vdb" -o "$dir/mb.exr" --res 24x16 --sigma-a 2 --velocity vel --motion-blur -0.5,0.5 --fps 1 --motion-samples 4 --explain
grep -q '^plan: volume: on, motion-blurred march' "$dir/out" || { echo "FAIL motion-blur: not the motion march"; fails=$((fails + 1)); }
check motion-blur-frame 0 "$brume" render "$dir/moving.vdb" -o "$dir/mb.exr" --res 24x16 --sigma-a 2 --velocity vel --motion-blur -0.5,0.5 --fps 1 --motion-samples 4 --quiet
check motion-no-velocity-grid 1 "$brume" render "$dir/moving.vdb" -o "$dir/mb2.exr" --velocity speed --motion-blur 0,1
check motion-fps-alone 2 "$brume" render "$dir/moving.vdb" -o "$dir/mb2.exr" --fps 30
check motion-backwards 2 "$brume" render "$dir/moving.vdb" -o "$dir/mb2.exr" --velocity vel --motion-blur 1,0

# Settings that cannot draw anything of the data: refused (status 1), naming the data's range or box; in a
# sequence, a blank frame is written with a warning. (The cloud's values lie in 0 .. 1.)
check tf-transparent 1 "$brume" render "$dir/cloud.vdb" -o "$dir/t.png" --tf "50:1,1,1,0;60:1,1,1,0.5"
grep -q "transparent over the data's values (0 .. " "$dir/err" || { echo "FAIL tf-transparent: $(cat "$dir/err")"; fails=$((fails + 1)); }
[ -e "$dir/t.png" ] && { echo "FAIL tf-transparent: an image was written"; fails=$((fails + 1)); }
check iso-above 1 "$brume" render "$dir/cloud.vdb" -o "$dir/t.png" --iso 500
grep -q "outside the data's values (0 .. " "$dir/err" || { echo "FAIL iso-above: $(cat "$dir/err")"; fails=$((fails + 1)); }
check iso-one-above 0 "$brume" render "$dir/cloud.vdb" -o "$dir/t.png" --iso 0.3,500 --res 16x16
grep -q "warning: --iso 500 is above the data's values" "$dir/err" || { echo "FAIL iso-one-above: no warning: $(cat "$dir/err")"; fails=$((fails + 1)); }
check frames-blank 0 "$brume" render "$dir/seq.####.vdb" --frames 1-3 --res 16x16 -o "$dir/blank.####.png" --tf "50:1,1,1,0;60:1,1,1,0.5"
[ "$(grep -c 'warning: frame [123]: --tf: ' "$dir/err")" = 3 ] && [ -s "$dir/blank.0003.png" ] ||
    { echo "FAIL frames-blank: $(cat "$dir/err")"; fails=$((fails + 1)); }
check slice-misses 1 "$brume" slice "$dir/cloud.vdb" -o "$dir/t.png" --axis z --at 500
grep -q "misses the volume (its world box is \[" "$dir/err" || { echo "FAIL slice-misses: $(cat "$dir/err")"; fails=$((fails + 1)); }
check slice-point-outside 1 "$brume" slice "$dir/cloud.vdb" -o "$dir/t.png" --ortho3 --point 500,0,0
# Options that would change nothing are refused, naming the option as typed.
check aov-png 2 "$brume" render "$dir/cloud.vdb" -o "$dir/t.png" --aov depth,emission
grep -q -- "--aov: " "$dir/err" || { echo "FAIL aov-png: $(cat "$dir/err")"; fails=$((fails + 1)); }
check shade-without-tf 2 "$brume" render "$dir/cloud.vdb" -o "$dir/t.png" --shade on
grep -q -- "--shade " "$dir/err" || { echo "FAIL shade-without-tf: $(cat "$dir/err")"; fails=$((fails + 1)); }
check velocity-alone 2 "$brume" render "$dir/moving.vdb" -o "$dir/t.exr" --velocity vel
grep -q -- "--velocity vel .*--motion-blur" "$dir/err" || { echo "FAIL velocity-alone: $(cat "$dir/err")"; fails=$((fails + 1)); }
check slice-window-zero 2 "$brume" slice "$dir/cloud.vdb" -o "$dir/t.png" --window 0
check slice-window-negative 2 "$brume" slice "$dir/cloud.vdb" -o "$dir/t.png" --window -10
check slice-window-exr 2 "$brume" slice "$dir/cloud.vdb" -o "$dir/t.exr" --window 1
check iso-decreasing 2 "$brume" render "$dir/cloud.vdb" -o "$dir/t.png" --iso 50,20
grep -q -- "^brume: --iso 50,20: values must increase strictly" "$dir/err" || { echo "FAIL iso-decreasing: $(cat "$dir/err")"; fails=$((fails + 1)); }
check sigma-negative 2 "$brume" render "$dir/cloud.vdb" -o "$dir/t.png" --sigma-a -1
grep -q -- "^brume: --sigma-a -1: must not be negative" "$dir/err" || { echo "FAIL sigma-negative: $(cat "$dir/err")"; fails=$((fails + 1)); }
# A scene file's own mistakes still name its key.
printf '{"volumes": [{"file": "cloud.vdb", "medium": {"sigma_a": -1}}]}' >"$dir/badkey.json"
check scene-key 1 "$brume" render "$dir/badkey.json" -o "$dir/t.png"
grep -q "sigma_a" "$dir/err" || { echo "FAIL scene-key: $(cat "$dir/err")"; fails=$((fails + 1)); }

echo "$pass passed, $fails failed"
[ "$fails" = 0 ]
