#!/usr/bin/env bash
# run_fuzz.sh vdb|scene FUZZER SECONDS WORKDIR BRUME MAKE_BAD_FILES SOURCE_DIR
# Runs one libFuzzer target for SECONDS from a seed corpus made here (small good .vdb files from
# make_bad_files --seeds, or the sample and bad-input scenes), keeping what it finds under WORKDIR:
# corpus/ grows between runs, crash-* / leak-* / timeout-* / oom-* files are findings. Exit status 0 when the
# run found nothing.
set -u
kind=$1 fuzzer=$2 seconds=$3 work=$4 brume=$5 makebad=$6 src=$7
mkdir -p "$work/seeds" "$work/corpus" "$work/findings" "$work/tmp"
case $kind in
    vdb)
        "$makebad" --seeds "$work/seeds" || exit 1
        export BRUME_CHECKER=$brume
        extra=(-max_len=200000 -timeout=120) ;;
    scene)
        cp "$src"/samples/*.json "$src"/tests/data/bad_scenes/*.json "$work/seeds/"
        extra=(-max_len=4096 -timeout=10 -dict="$src/tests/fuzz/scene.dict") ;;
    *) echo "run_fuzz.sh: unknown target $kind"; exit 2 ;;
esac
export TMPDIR=$work/tmp
# Undefined behaviour is fatal, except what ubsan.supp names (inside TBB).
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$src/tests/fuzz/ubsan.supp"
# rss_limit: OpenVDB reads a file the child check passed in process; 4 GiB leaves room for ASan's shadow.
"$fuzzer" "$work/corpus" "$work/seeds" -max_total_time="$seconds" -rss_limit_mb=4096 -print_final_stats=1 \
    -artifact_prefix="$work/findings/" "${extra[@]}" >"$work/log" 2>&1
status=$?
grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|^#[0-9]+.*DONE" "$work/log" | tail -3
# slow-unit-* are inputs that took over 10 s: bounded (the child's time and memory limits), so reported, not failed.
slow=$(ls -A "$work/findings" | grep -c '^slow-unit-')
findings=$(ls -A "$work/findings" | grep -vc '^slow-unit-')
echo "$kind: $seconds s, exit $status, $findings findings, $slow slow inputs (over 10 s), corpus $(ls "$work/corpus" | wc -l) inputs"
if [ "$status" != 0 ] || [ "$findings" != 0 ]; then
    grep -E "ERROR|SUMMARY|==[0-9]+==" "$work/log" | head -20
    ls "$work/findings"
    exit 1
fi
