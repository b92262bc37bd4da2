#!/usr/bin/env python3
"""Compare two algorithms on a real volume and plot the image, diff.A and ncells.

    PYTHONPATH=build/python python3 examples/python/compare_plot.py [OUT_DIR]

Uses scenes/bucky.json (the C60 buckyball; `make data` or DVRX_DATA finds its file) when it loads,
else scenes/demo.json (a built-in generator). Writes OUT_DIR/compare.png (default: the current
folder). Headless: set MPLBACKEND=Agg (the test script does).
"""

import pathlib
import sys

import matplotlib

if "MPLBACKEND" not in __import__("os").environ:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import dvrx

ROOT = pathlib.Path(__file__).resolve().parents[2]
out_dir = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
out_dir.mkdir(parents=True, exist_ok=True)

# 1. The scene: shared data when present, else the demo's generator.
try:
    scene = dvrx.Scene.load(str(ROOT / "scenes" / "bucky.json"), size=(128, 128))
except dvrx.InputError as e:
    print(f"shared data not found ({e.reason}); using scenes/demo.json")
    scene = dvrx.Scene.load(str(ROOT / "scenes" / "demo.json"), size=(128, 128))

# 2. Two algorithms, every metric and the pair layers.
c = dvrx.compare(scene, "proj-gouraud", "ray-face-data")
print(c)
print(f"diff.A: rms {c.summary['diff.A']['rms']:.3g}, max {c.summary['diff.A']['max_abs']:.3g}")

# 3. The picture: a's image (over black), diff.A (diverging about 0) and a's ncells.
fig, axes = plt.subplots(1, 3, figsize=(12, 4))
axes[0].imshow(np.clip(c.image_a[..., :3], 0, 1))
axes[0].set_title(f"{c.a} on {scene.name}")
d = c.layers["diff.A"]
lim = float(np.abs(d).max()) or 1.0
im = axes[1].imshow(d, cmap="RdBu_r", vmin=-lim, vmax=lim)
axes[1].set_title(f"diff.A ({c.a} - {c.b})")
fig.colorbar(im, ax=axes[1], shrink=0.8)
im = axes[2].imshow(c.layers["a.ncells"], cmap="viridis")
axes[2].set_title("a.ncells (cells until A >= T)")
fig.colorbar(im, ax=axes[2], shrink=0.8)
for ax in axes:
    ax.set_axis_off()
fig.tight_layout()
out = out_dir / "compare.png"
fig.savefig(out, dpi=80)
print(f"Wrote {out}")
