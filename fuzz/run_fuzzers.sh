#!/usr/bin/env bash
# Run every libFuzzer target of build-fuzz for SECONDS each, JOBS at a time:
#   fuzz/run_fuzzers.sh BUILD_DIR SECONDS JOBS [TARGET...]
# Seeds are generated into BUILD_DIR/corpus/<target>/ (scenes/ and ../shared/data sidecars);
# what a run finds new is kept in BUILD_DIR/corpus-found/<target>/ for the next run. A crash
# leaves its input in BUILD_DIR/artifacts/ and makes this script exit 1 after printing the log
# tail and how to replay it. One summary line per target: runs, time, corpus files and bytes.
set -uo pipefail
cd "$(dirname "$0")/.."
build=${1:?build dir}
seconds=${2:-60}
jobs=${3:-2}
shift 3 || true
targets=("$@")
# FUZZ_RUNS=N (the short pass of `make test`): seed 1 and N inputs per target, so that the run is
# the same on every machine; SECONDS still bounds it. Unset: run for SECONDS with a random seed.
fixed=()
[ -n "${FUZZ_RUNS:-}" ] && fixed=(-seed=1 -runs="$FUZZ_RUNS")
[ ${#targets[@]} -gt 0 ] || targets=(scene tf raw nrrd metaimage nifti vtk outside)

rm -rf "$build/corpus"
"$build/fuzz/dvrx_fuzz_corpus" scenes ../shared/data "$build/corpus" || exit 1
mkdir -p "$build/artifacts" "$build/logs"

run_one() {
    local t=$1 build=$2 seconds=$3
    local found="$build/corpus-found/$t" seeds="$build/corpus/$t" log="$build/logs/$t.log"
    # The fixed pass starts from the seeds alone, as on a clean clone.
    if [ -n "$FUZZ_FIXED" ]; then
        found="$build/corpus-fixed/$t"
        rm -rf "$found"
    fi
    mkdir -p "$found" "$seeds"
    local start=$SECONDS
    # -timeout: one input taking over 10 s is a hang; -rss_limit_mb: the targets load with
    # maxVoxels 2^20, so 2 GiB means a limit was bypassed. stdin is closed: nothing may read it.
    "$build/fuzz/${t}_fuzz" ${FUZZ_FIXED:-} -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1 -artifact_prefix="$build/artifacts/$t-" "$found" "$seeds" \
        </dev/null >"$log" 2>&1
    local rc=$?
    local runs files bytes
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    files=$(find "$found" "$seeds" -type f | wc -l)
    bytes=$(cat "$found"/* "$seeds"/* 2>/dev/null | wc -c)
    if [ $rc -eq 0 ]; then
        printf 'fuzz %-10s ok     %8s runs in %3d s, corpus %4d files, %7d bytes\n' \
            "$t" "${runs:-?}" $((SECONDS - start)) "$files" "$bytes"
    else
        printf 'fuzz %-10s FAILED (exit %d) after %d s; log %s\n' "$t" $rc $((SECONDS - start)) "$log"
        tail -n 40 "$log" | sed 's/^/    /'
        echo "    replay: $build/fuzz/${t}_fuzz $build/artifacts/$t-<hash>"
    fi
    return $rc
}
export -f run_one
export FUZZ_FIXED="${fixed[*]:-}"

printf '%s\n' "${targets[@]}" |
    xargs -P "$jobs" -I{} bash -c 'run_one "$@"' _ {} "$build" "$seconds"
