#!/usr/bin/env bash
# Re-creates Kim & Pang's Figures 6.1, 6.2 and 6.3 (section 6 of the paper) as dvrx reports:
#   paper-out/fig6-1/  corners3 (3x3x3), proj-gouraud vs ray-face-data, threshold 0.06
#   paper-out/fig6-2/  neghip (Hipip) 64^3, ray-face-data vs ray-face-color, threshold 0.11,
#                      with the sculpted surface of the number of cells (VRML97 and glTF)
#   paper-out/fig6-3/  CT sub-volume 64x128x56 (engine), proj-gouraud vs ray-face-data, 0.2
# Each folder holds index.html (self-contained, open it offline), the PNGs it shows, the
# sculpted surfaces sculpted.{a,b}.{wrl,glb} and compare.exr with every layer.
# Usage: scripts/make-paper.sh [OUT_DIR]   (DVRX=path/to/dvrx to use another build)
# `dvrx compare` exits 1 when the pair differs beyond tolerance, which is what these figures
# show, so 1 is not an error here; 2 (bad input, e.g. ../shared/data missing) is.
set -euo pipefail

cd "$(dirname "$0")/.."
DVRX=${DVRX:-./build/dvrx}
OUT=${1:-paper-out}

if [[ ! -x "$DVRX" ]]; then
    echo "make-paper: $DVRX not found; build first (make build)" >&2
    exit 2
fi

status=0
for n in 1 2 3; do
    scene="scenes/paper-fig6-$n.json"
    dir="$OUT/fig6-$n"
    mkdir -p "$dir"
    echo "== Figure 6.$n: $scene -> $dir"
    rc=0
    "$DVRX" compare "$scene" --report "$dir" -o "$dir/compare.exr" --quiet || rc=$?
    if [[ $rc -gt 1 ]]; then
        echo "make-paper: dvrx compare failed on $scene (exit $rc)" >&2
        status=$rc
        continue
    fi
    [[ $rc -eq 1 ]] && echo "   (the two algorithms differ beyond tolerance, as the figure shows)"
    echo "   $dir/index.html"
done
exit $status
