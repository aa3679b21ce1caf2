#!/usr/bin/env bash
# brume farm end to end on a single-node Slurm started here (tests/farm/slurm_local.sh): a 3-frame x
# 4-tile sequence through sbatch (prepass, render array, merge array), one render task cancelled while it
# waits, `farm status` naming it, `farm resubmit` rerunning it alone with the merges; every merged frame
# equals the single-node render of the sequence bit for bit; the same sequence as one task a frame; and a
# render array killed while it runs, resubmitted; and one status seeing tasks running and queued at once,
# counted as squeue lists them. Without Slurm it skips (77), except under CI=true, where it fails.
set -u
brume=$(realpath "$1") samples=$(realpath "$2") exrdiff=$(realpath "$3") here=$(cd "$(dirname "$0")" && pwd)
dir=$(mktemp -d)
slurm=$dir/slurm
cleanup() { "$here/slurm_local.sh" stop "$slurm" >/dev/null 2>&1; rm -rf "$dir"; }
trap cleanup EXIT
# Ports of our own, so that a test Slurm does not meet another one on this machine.
export SLURMCTLD_PORT=$((20000 + RANDOM % 20000)) SLURMD_PORT=$((40001 + RANDOM % 20000))
if ! why=$("$here/slurm_local.sh" start "$slurm"); then
    if [ "${CI:-}" = true ]; then echo "FAIL: Slurm cannot start: $why"; exit 1; fi
    echo "SKIP: Slurm cannot start here: $why"; exit 77
fi
eval "$why"
fails=0
fail() { echo "FAIL $*"; fails=$((fails + 1)); }
wait_queue() {  # until squeue lists nothing (or 240 s)
    for _ in $(seq 480); do [ -z "$(squeue -h 2>/dev/null)" ] && return 0; sleep 0.5; done
    fail "the queue is not empty after 240 s: $(squeue -h | head -3)"; return 1
}
same_frames() {  # same_frames LABEL REF_PREFIX OUT_PREFIX: frames 1-3 identical bit for bit
    for f in 1 2 3; do
        d=$("$exrdiff" "$2.000$f.exr" "$3.000$f.exr" 2>&1)
        echo "$d" | grep -q "identical=yes" || fail "$1: frame $f differs from the single-node render: $d"
    done
}
cd "$dir"
"$samples" "$dir" --cloud-size 48 >/dev/null || { echo "FAIL: samples"; exit 1; }
cp cloud.vdb seq.0001.vdb; cp sphere.vdb seq.0002.vdb; cp blobs.vdb seq.0003.vdb
args=(--res 48x32 --light -1,-1,-1,3,3,3)
"$brume" render 'seq.####.vdb' --frames 1-3 "${args[@]}" -o "$dir/single.####.exr" --quiet || fail "the single-node render"
out=$("$brume" farm submit 'seq.####.vdb' --frames 1-3 --tiles 4 -o "$dir/out/f.####.exr" --dir farm -- "${args[@]}") || fail "submit: $out"
render=$(echo "$out" | sed -n 's/.* render \([0-9]*\) .*/\1/p')
[ -n "$render" ] || fail "submit did not say its render job: $out"
# Kill the last task while it waits for the prepass (the tasks depend on it): it never runs.
scancel "${render}_11" || fail "scancel ${render}_11"
wait_queue
status=$("$brume" farm status --dir farm); st=$?
[ "$st" = 1 ] || fail "status after the cancel: exit $st, expected 1: $status"
echo "$status" | grep -q '^failed: task 11 (frame 3, tile 3/4)' || fail "status does not name task 11: $status"
echo "$status" | grep -q '^render: 12 tasks: 11 done' || fail "status does not count 11 done: $status"
out=$("$brume" farm resubmit --dir farm) || fail "resubmit: $out"
echo "$out" | grep -q 'resubmitted 1 render task(s) (11) and 3 merge(s)' || fail "resubmit: $out"
wait_queue
status=$("$brume" farm status --dir farm) || fail "status after the resubmit: $status"
echo "$status" | grep -q '^frames: 3 of 3 written' || fail "not every frame merged: $status"
same_frames "tiles" "$dir/single" "$dir/out/f"
out=$("$brume" farm resubmit --dir farm)
echo "$out" | grep -q '^nothing to resubmit' || fail "a second resubmit found work: $out"
# One tile a frame: each task writes its frame, no merge.
out=$("$brume" farm submit 'seq.####.vdb' --frames 1-3 -o "$dir/whole/f.\$F4.exr" --dir farm1 -- "${args[@]}") || fail "submit one tile: $out"
echo "$out" | grep -q 'no merge' || fail "one tile: $out"
wait_queue
status=$("$brume" farm status --dir farm1) || fail "status, one tile: $status"
same_frames "one tile" "$dir/single" "$dir/whole/f"
# Kill the render array while its tasks run (whichever run or wait then): the parts are whole or absent, so
# resubmit reruns what was killed and the frames are still the single-node ones.
"$brume" render 'seq.####.vdb' --frames 1-3 --res 192x128 --light -1,-1,-1,3,3,3 -o "$dir/big.####.exr" --quiet || fail "big single"
out=$("$brume" farm submit 'seq.####.vdb' --frames 1-3 --tiles 4 -o "$dir/killed/f.####.exr" --dir farm2 -- --res 192x128 --light -1,-1,-1,3,3,3) ||
    fail "submit farm2: $out"
render=$(echo "$out" | sed -n 's/.* render \([0-9]*\) .*/\1/p')
seen="no task seen running"
for _ in $(seq 400); do
    running=$(squeue -h -r -t RUNNING -o %i | grep "^${render}_" | tr '\n' ' ')
    [ -n "$running" ] && { seen="killed while running: $running"; break; }
    sleep 0.05
done
scancel --full --signal=KILL "$render"; scancel "$render"
wait_queue
"$brume" farm status --dir farm2 >"$dir/status2"
out=$("$brume" farm resubmit --dir farm2) || fail "resubmit farm2: $out"
wait_queue
status=$("$brume" farm status --dir farm2) || fail "status after the killed array's resubmit: $status"
same_frames "killed array" "$dir/big" "$dir/killed/f"
echo "killed array ($seen): $(head -1 "$dir/status2"), then $out"
# Running told from queued: each render task asks for every CPU of the node, so they run one at a time, and
# the brume they run waits 60 s before rendering, so one task runs while the others queue. One status, taken
# while squeue's own view (listed before and after it, the same) shows both, must count the RUNNING tasks as
# running and the PENDING ones as queued.
cat >"$dir/slow-brume" <<SLOW
#!/usr/bin/env bash
case " \$* " in *" --resume "*) sleep 60;; esac  # render tasks; the prepass (--dry-run) goes straight on
exec "$brume" "\$@"
SLOW
chmod +x "$dir/slow-brume"
out=$("$brume" farm submit 'seq.####.vdb' --frames 1-1 --tiles 4 -o "$dir/held/f.####.exr" --dir farm3 --cpus "$(nproc)" \
      --brume "$dir/slow-brume" -- "${args[@]}") || fail "submit farm3: $out"
render=$(echo "$out" | sed -n 's/.* render \([0-9]*\) .*/\1/p') merge=$(echo "$out" | sed -n 's/.* merge \([0-9]*\) .*/\1/p')
seen=""
for _ in $(seq 240); do
    before=$(squeue -h -r -j "$render" -o '%i %T' 2>/dev/null | sort)
    running=$(echo "$before" | grep -c ' RUNNING$') pending=$(echo "$before" | grep -c ' PENDING$')
    if [ "$running" -ge 1 ] && [ "$pending" -ge 1 ]; then
        status=$("$brume" farm status --dir farm3)
        after=$(squeue -h -r -j "$render" -o '%i %T' 2>/dev/null | sort)
        [ "$before" = "$after" ] && { seen=yes; break; }
    fi
    sleep 0.5
done
if [ -z "$seen" ]; then
    fail "squeue never showed farm3's render tasks running and pending at once: $(squeue -h -r 2>&1 | head -5)"
else
    echo "$status" | grep -q "^render: 4 tasks: 0 done, $running running, $pending queued, 0 failed" ||
        fail "status does not count what squeue lists ($running running, $pending pending): $status"
    echo "running and queued: squeue lists $running running, $pending pending; status: $(echo "$status" | grep '^render:')"
fi
scancel "$render" "$merge"
wait_queue
[ "$fails" = 0 ] || { echo "logs:"; tail -n 3 farm/logs/* 2>/dev/null | head -40; }
echo "farm test: $fails failed"
[ "$fails" = 0 ]
