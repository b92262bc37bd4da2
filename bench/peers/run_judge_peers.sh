#!/usr/bin/env bash
# `make judge-peers`: VTK's fixed-point and GPU (Mesa llvmpipe) ray casters judged by dvrx judge
# against ray-exact on the benchmark scenes (docs/judge-peers.md). Installs VTK's Debian packages
# when run as root (never part of `make test`); skips, saying so, when they cannot be had.
#
#   bench/peers/run_judge_peers.sh [DVRX_BINARY]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${1:-build/dvrx}
OUT=bench/results/judge-peers
PY=/usr/bin/python3
PKGS="python3-vtk9 xvfb xauth"
SIZE=${DVRX_JUDGE_PEERS_SIZE:-256x256}

missing=$(for p in $PKGS; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"; done)
if [ -n "$missing" ]; then
    if [ "$(id -u)" = 0 ]; then
        DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $missing
    else
        echo "judge-peers: SKIPPED: needs apt-get install -y --no-install-recommends $missing (as root)"
        exit 0
    fi
fi
judge() { xvfb-run -a -s "-screen 0 1280x1024x24" "$PY" bench/peers/judge_peers.py "$@"; }
for scene in blobs neghip engine; do
    judge "scenes/$scene.json" --dvrx "$BIN" --size "$SIZE" -o "$OUT/$scene" || echo "($scene: not judged)"
done
echo "judge-peers: reports in $OUT/*/vtk-*-report/index.html"
