#!/usr/bin/env bash
# `make bench-peers`: dvrx beside VTK 9 and yt 4 (bench/peers/README.md). Installs the peers'
# Debian packages when run as root (they are never part of `make test` or install-deps.sh),
# checks the TF/camera mapping on a constant field, then neghip (every peer), engine (the
# peers that take a 256×256×128 grid: VTK fixed-point and yt) and two dense volumes, and
# refreshes bench/RESULTS.md.
#
#   bench/peers/run_peers.sh [DVRX_BINARY]
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${1:-build/dvrx}
OUT=bench/results
PY=/usr/bin/python3
PKGS="python3-vtk9 python3-yt xvfb xauth"
REPEAT=${DVRX_PEERS_REPEAT:-3}

missing=$(for p in $PKGS; do dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"; done)
if [ -n "$missing" ]; then
    if [ "$(id -u)" = 0 ]; then
        DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $missing
    else
        echo "bench-peers needs: apt-get install -y --no-install-recommends $missing (as root)"
        exit 2
    fi
fi
if ! "$PY" -c "import yt" 2>/dev/null; then
    echo "(yt is not importable: the yt peer is skipped)"
fi

peers() { xvfb-run -a -s "-screen 0 1280x1024x24" "$PY" bench/peers/peers.py "$@"; }

if [ "${DVRX_PEERS_DENSE_ONLY:-0}" != 1 ]; then
# 1. The mapping check: a constant field, where every renderer has the closed form.
peers bench/peers/constant.json --dvrx "$BIN" --size 256x256 --repeat 1 -o "$OUT/peers-constant/peers"
"$BIN" bench bench/peers/constant.json --algos ray-face-data,ray-regular,proj-texture --sizes 256 \
    --threads 2 --repeat 1 --quiet --peers "$OUT/peers-constant/peers/peers.json" -o "$OUT/peers-constant"

# 2. blobs (the issues' 64³ smooth field at 512²) and neghip: every peer; engine: fixed-point
#    and yt (the tetrahedral mappers would need 42 M tets).
peers scenes/blobs.json --dvrx "$BIN" --size 512x512 --repeat "$REPEAT" -o "$OUT/peers-blobs/peers"
"$BIN" bench scenes/blobs.json --sizes 512 --threads 2 --repeat "$REPEAT" --steps 1,0.5 \
    --error-metrics none --quiet --title "blobs 64^3 with peers" \
    --peers "$OUT/peers-blobs/peers/peers.json" -o "$OUT/peers-blobs"
peers scenes/neghip.json --dvrx "$BIN" --size 512x512 --repeat "$REPEAT" -o "$OUT/peers-neghip/peers"
"$BIN" bench scenes/neghip.json --sizes 512 --threads 2 --repeat "$REPEAT" --steps 1,0.5,0.25 \
    --error-metrics none --quiet --title "neghip with peers" \
    --peers "$OUT/peers-neghip/peers/peers.json" -o "$OUT/peers-neghip"
if [ -f ../shared/data/engine_256x256x128_uint8.raw.gz ]; then
    peers scenes/engine.json --dvrx "$BIN" --size 512x512 --repeat "$REPEAT" \
        --mappers fixed-point,yt --pairs fixed-point:ray-regular,fixed-point:ray-face-data,yt:ray-regular \
        -o "$OUT/peers-engine/peers"
    "$BIN" bench scenes/engine.json --sizes 512 --threads 2 --repeat 2 --steps 1,0.5 \
        --error-metrics none --quiet --title "engine with peers" \
        --peers "$OUT/peers-engine/peers/peers.json" -o "$OUT/peers-engine"
fi
fi # DVRX_PEERS_DENSE_ONLY
# 3. Dense volumes (issue 16): every cell visible, so skipping saves nothing — the
#    Marschner–Lobb signal on 128³ float32 and the LIDC2 chest CT (256×256×133, anisotropic,
#    uniform regions) under TFs over their whole value range; fixed-point and yt.
#    DVRX_PEERS_DENSE_ONLY=1 runs only this part (bench/RESULTS.md is then not rewritten);
#    DVRX_PEERS_DENSE_MAPPERS=fixed-point leaves yt out (minutes per frame on these).
dense() {
    local name=$1 steps=$2
    peers "scenes/$name.json" --dvrx "$BIN" --size 512x512 --repeat "$REPEAT" \
        --mappers "${DVRX_PEERS_DENSE_MAPPERS:-fixed-point,yt}" \
        --pairs fixed-point:ray-regular,fixed-point:ray-face-data,yt:ray-regular \
        -o "$OUT/peers-$name/peers"
    "$BIN" bench "scenes/$name.json" --sizes 512 --threads 2 --repeat 2 --steps "$steps" \
        --error-metrics none --quiet --title "$name with peers" \
        --peers "$OUT/peers-$name/peers/peers.json" -o "$OUT/peers-$name"
}
dense marschner-lobb-dense 1,0.5
if [ -f ../shared/data/lidc2_256x256x133_uint8.raw.gz ] || [ -f data/lidc2_256x256x133_uint8.raw.gz ]; then
    dense lidc2-dense 1.40625,0.703125
fi
[ "${DVRX_PEERS_DENSE_ONLY:-0}" = 1 ] && exit 0
bench/write_results.sh "$BIN"
