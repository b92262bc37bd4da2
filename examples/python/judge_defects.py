#!/usr/bin/env python3
"""Make "outside" images with known defects from dvrx's own render and let dvrx.judge name them.

    PYTHONPATH=build/python python3 examples/python/judge_defects.py [OUT_DIR]

Each defect is one a real renderer commonly has (SPEC §11): rows flipped, straight alpha, sRGB
encoding, an opacity unit distance twice ours, a Riemann sum at step 1.5, and two pairs of them
(the sub-pixel shift is in tests/crossval_judge_test.cpp: it needs the camera moved). Prints what was fitted and the residual after the fit, and writes
OUT_DIR/judge_defects.png (the residual before and after the fit of each). Headless: set
MPLBACKEND=Agg (the test script does).
"""

import os
import pathlib
import sys

import matplotlib

if "MPLBACKEND" not in os.environ:
    matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import dvrx

ROOT = pathlib.Path(__file__).resolve().parents[2]
out_dir = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
out_dir.mkdir(parents=True, exist_ok=True)
scene = dvrx.Scene.load(str(ROOT / "scenes" / "demo.json"), size=(96, 80))
exact = dvrx.render(scene, "ray-exact", metrics="none").rgba


def srgb(c):
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(np.maximum(c, 0), 1 / 2.4) - 0.055)


def straight(img):
    out = img.copy()
    a = img[..., 3:4]
    out[..., :3] = np.where(a > 0, img[..., :3] / np.maximum(a, 1e-30), 0)
    return out


def encoded(img):
    out = img.copy()
    out[..., :3] = srgb(img[..., :3])
    return out


d = scene.json
defects = {
    "rows flipped": exact[::-1].copy(),
    "straight alpha": straight(exact),
    "sRGB encoded": encoded(exact),
    "flipped + straight": straight(exact)[::-1].copy(),
}
# Unit distance twice ours: the same alpha points read per 2 units → sigma / 2.
half = dvrx.Scene.from_dict({**d, "transfer_function": {"points": [
    [p[0], p[1], p[2], p[3], p[4] / 2] for p in d["transfer_function"]["points"]]}}) \
    if "points" in d["transfer_function"] else None
if half is not None:
    h = dvrx.render(half, "ray-exact", metrics="none").rgba
    defects["unit distance x2"] = h
    defects["unit distance x2 + sRGB"] = encoded(h)
# A plain sampling ray caster: the left Riemann sum at step 1.5 (dvrx.judge's model of one).
defects["Riemann sum, h = 1.5"] = dvrx.riemann_sum(scene, 1.5)

print("%-26s %-46s %10s %10s" % ("defect", "fitted", "RMS", "after fit"))
fig, axes = plt.subplots(2, len(defects), figsize=(2.2 * len(defects), 4.6))
for col, (name, img) in enumerate(defects.items()):
    j = dvrx.judge(scene, img.astype(np.float32), worst=0)
    c = j.conventions
    fitted = []
    if c["flip_y"]:
        fitted.append("flip")
    if c["straight_alpha"]:
        fitted.append("straight")
    if c["encoding"] != "linear":
        fitted.append(c["encoding"] + ("" if c["encoding"] == "srgb" else " %.3f" % c["gamma"]))
    if abs(c["unit_distance_factor"] - 1) > 1e-6:
        fitted.append("k %.4f" % c["unit_distance_factor"])
    if c["sample_step"] is not None:
        fitted.append("h %.4f" % c["sample_step"])
    if any(abs(s) > 0 for s in c["shift_px"]):
        fitted.append("shift (%+.3f, %+.3f)" % tuple(c["shift_px"]))
    print("%-26s %-46s %10.3g %10.3g" % (name, ", ".join(fitted) or "-", j.rms, j.residual_rms))
    for row, key in enumerate(("diff.A", "resid.A")):
        ax = axes[row][col]
        v = j.layers[key]
        m = max(float(np.abs(v).max()), 1e-12)
        ax.imshow(v, cmap="RdBu_r", vmin=-m, vmax=m)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title("%s\n%s max %.1g" % (name, key, m) if row == 0 else "%s max %.1g" % (key, m),
                     fontsize=7)
fig.tight_layout()
fig.savefig(out_dir / "judge_defects.png", dpi=110)
print("wrote", out_dir / "judge_defects.png")
