#!/usr/bin/env bash
# Collects bench/results/* into bench/RESULTS.md (called by run_suite.sh and peers/run_peers.sh).
#   bench/write_results.sh [DVRX_BINARY]
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-build/dvrx}
OUT=bench/results
SIZE=${DVRX_BENCH_SIZE:-512}
ELAPSED=$(cat "$OUT/suite_seconds.txt" 2>/dev/null || echo "?")
# RESULTS.md: machine, date, commit, the tables, links to the plots.
{
    echo "# Benchmark results"
    echo
    echo "Written by \`make bench\` (bench/run_suite.sh); how to read it: [docs/benchmarks.md](../docs/benchmarks.md)."
    echo
    echo "- machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'), $(nproc) cores online, $(awk '/MemTotal/ {printf "%.0f GiB", $2/1048576}' /proc/meminfo)"
    echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC'); load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "- commit: $(git rev-parse --short HEAD 2>/dev/null || echo unknown)$(git diff --quiet 2>/dev/null || echo ' (with uncommitted changes)')"
    echo "- binary: $BIN ($("$BIN" --version)); image ${SIZE}x${SIZE}, orthographic; suite time ${ELAPSED} s"
    echo "- timings: one warm-up, then the median / min / max of N runs (N in each table's heading); \`--metrics none\` (image only) in the timed runs; errors against \`ray-exact\` on the same scene and size"
    if awk -v n="$(nproc)" '{ exit !($1 > n + 0.5) }' /proc/loadavg; then
        echo
        echo "**Warning:** the load average ($(cut -d' ' -f1 /proc/loadavg)) exceeded the $(nproc) cores while this was written: other processes shared the CPU, so absolute times are inflated and 1 → 2 thread speed-ups are not representative (a second thread gets no free core). Errors and orders of convergence do not depend on load; ratios measured side by side in one run are the most robust timings here."
    fi
    echo
    echo "## Orders of convergence"
    echo
    echo "![convergence](results/convergence/convergence.svg)"
    echo
    cat "$OUT/convergence/convergence.md"
    echo
    if [ -f "$OUT/peers-constant/bench.md" ]; then
        echo "## Peers: the mapping check on a constant field (closed form)"
        echo
        sed '1,2d' "$OUT/peers-constant/bench.md"
        echo
    fi
    if [ -f "$OUT/peers-neghip/bench.md" ] || [ -f "$OUT/peers-engine/bench.md" ]; then
        echo "## Peers (make bench-peers)"
        echo
        for p in peers-blobs peers-neghip peers-engine peers-marschner-lobb-dense peers-lidc2-dense; do
            [ -f "$OUT/$p/bench.md" ] || continue
            echo "![$p](results/$p/error_vs_time.svg)"
            echo
            cat "$OUT/$p/bench.md"
            [ -f "$OUT/$p/peers/ratios.md" ] && cat "$OUT/$p/peers/ratios.md"
            echo
        done
    fi
    if [ -f "$OUT/scaling/scaling.md" ]; then
        echo "## Cost against size (make bench-scaling)"
        echo
        [ -f "$OUT/scaling/notes.md" ] && cat "$OUT/scaling/notes.md" && echo
        echo "![time against volume size](results/scaling/scaling_volume.svg)"
        echo "![time against image size](results/scaling/scaling_image.svg)"
        echo "![peak memory against volume size](results/scaling/scaling_memory.svg)"
        echo
        cat "$OUT/scaling/scaling.md"
        echo
    fi
    echo "## Error against time"
    echo
    for d in "$OUT"/*/; do
        n=$(basename "$d")
        case $n in convergence|scaling|peers-*) continue ;; esac
        [ -f "$d/bench.md" ] || continue
        echo "#### $n"
        echo
        echo "![$n](results/$n/error_vs_time.svg)"
        [ -f "$d/speedup.svg" ] && echo "![$n speed-up](results/$n/speedup.svg)"
        echo
        sed '1,2d' "$d/bench.md"
        echo
    done
} > bench/RESULTS.md
echo "Wrote bench/RESULTS.md"
