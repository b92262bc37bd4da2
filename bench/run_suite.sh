#!/usr/bin/env bash
# The standard benchmark suite behind `make bench` (docs/benchmarks.md): built-in generators and
# the real volumes of ../shared/data, 512², an oblique and an axis-aligned view, every built
# algorithm, errors against ray-exact; then the orders of convergence. Writes bench/results/*
# and bench/RESULTS.md. Sized for about 10–15 minutes on 2 cores: repeat counts below.
#
#   bench/run_suite.sh [DVRX_BINARY]      (default build/dvrx)
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${1:-build/dvrx}
OUT=bench/results
SIZE=${DVRX_BENCH_SIZE:-512}
DATA=../shared/data
mkdir -p "$OUT"
START=$(date +%s)

# name scene view repeat [extra dvrx bench options...]
run() {
    local name=$1 scene=$2 view=$3 repeat=$4
    shift 4
    echo "== $name ($scene, view $view, repeat $repeat) $(($(date +%s) - START)) s"
    "$BIN" bench "$scene" --sizes "$SIZE" --view "$view" --repeat "$repeat" --quiet \
        -o "$OUT/$name" "$@"
}

have() { [ -f "$DATA/$1" ]; }

# Real volumes. neghip and engine also sweep the regular step and 1 → 2 threads.
if have neghip_64x64x64_uint8.raw; then
    run neghip-oblique scenes/neghip.json 30,20 3 --threads 1,2 --steps 2,1,0.5,0.25
    run neghip-axis    scenes/neghip.json 0,0   3 --threads 2
fi
if have headsq_64x64x93_uint16.raw; then
    run headsq-oblique scenes/headsq.json 30,20 3 --threads 2
    run headsq-axis    scenes/headsq.json 0,0   2 --threads 2
fi
if have engine_256x256x128_uint8.raw.gz; then
    run engine-oblique scenes/engine.json 30,20 2 --threads 1,2 --steps 1,0.5 --error-metrics none
    run engine-axis    scenes/engine.json 0,0   1 --threads 2 --error-metrics none
fi
if have bonsai_256x256x256_uint8.raw.gz; then
    run bonsai-oblique scenes/bonsai.json 30,20 1 --threads 2 --error-metrics none
    run bonsai-axis    scenes/bonsai.json 0,0   1 --threads 2 --error-metrics none
fi

# Built-in generators (the scenes of scenes/ with a generator volume). blobs is the issues'
# 64³ / 512² timing case (the peers run it too: make bench-peers).
run blobs-oblique          scenes/blobs.json          30,20 5 --threads 1,2 --steps 1,0.5
run marschner-lobb-oblique scenes/marschner-lobb.json 30,20 3 --threads 2
run marschner-lobb-axis    scenes/marschner-lobb.json 0,0   3 --threads 2
run phantom-oblique        scenes/phantom.json        30,20 2 --threads 2 --error-metrics none
run phantom-axis           scenes/phantom.json        0,0   1 --threads 2 --error-metrics none

echo "== convergence $(($(date +%s) - START)) s"
"$BIN" bench --convergence --threads 2 --quiet -o "$OUT/convergence"
ELAPSED=$(($(date +%s) - START))

echo "$ELAPSED" > "$OUT/suite_seconds.txt"
bench/write_results.sh "$BIN"
