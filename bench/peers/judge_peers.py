#!/usr/bin/python3
"""The peers as dvrx judge's first users (`make judge-peers`, docs/judge-peers.md): render a dvrx
scene with VTK's fixed-point CPU ray caster and its GPU ray caster (OpenGL, Mesa's software
llvmpipe under Xvfb) the way a VTK user writes it, write what the script set in VTK's own terms
(vtk.json: camera, colour/opacity TF with scalar_opacity_unit_distance, image size), and judge
each image with `dvrx judge SCENE IMAGE.npy --from-vtk vtk.json` against ray-exact.

    xvfb-run -a /usr/bin/python3 bench/peers/judge_peers.py SCENE --dvrx build/dvrx -o DIR
"""

import argparse
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from peers import grab_rgb, image_data, load_scene, vtk_property, vtk_window  # noqa: E402


def vtk_terms(prop, camera, width, height):
    """What the VTK script set, read back from the VTK objects, as `dvrx judge --from-vtk` takes it."""
    ctf, otf = prop.GetRGBTransferFunction(), prop.GetScalarOpacity()
    color, opacity = [], []
    node = [0.0] * 6
    for i in range(ctf.GetSize()):
        ctf.GetNodeValue(i, node)
        color.append([node[0], node[1], node[2], node[3]])
    node4 = [0.0] * 4
    for i in range(otf.GetSize()):
        otf.GetNodeValue(i, node4)
        opacity.append([node4[0], node4[1]])
    eye, centre, up, w, h = camera
    return {
        "camera": {"position": list(map(float, eye)), "focal_point": list(map(float, centre)),
                   "view_up": list(map(float, up)), "parallel_projection": True,
                   "parallel_scale": float(h / 2.0)},
        "transfer_function": {"color": color, "opacity": opacity,
                              "scalar_opacity_unit_distance": prop.GetScalarOpacityUnitDistance()},
        "image": {"width": width, "height": height},
    }


def render_rgba(vtk, mapper, prop, camera, width, height):
    """Premultiplied RGBA (row 0 at the top) from two frames: over black C, over white C + 1 − A."""
    ren, win, _, _ = vtk_window(vtk, mapper, prop, camera, width, height)
    frames = []
    for bg in ((0, 0, 0), (1, 1, 1)):
        ren.SetBackground(*bg)
        win.Render()
        frames.append(grab_rgb(vtk, win, width, height))
    black, white = frames
    alpha = np.clip(1.0 - (white - black).mean(axis=2), 0.0, 1.0)
    return np.dstack([black, alpha]).astype(np.float32), win


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--dvrx", default="build/dvrx")
    ap.add_argument("--size", default="256x256")
    ap.add_argument("--mappers", default="fixed-point,gpu")
    ap.add_argument("--sample-distance", type=float, default=1.0,
                    help="VTK's sample distance in world units (VTK's default: 1)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    os.makedirs(a.output, exist_ok=True)
    width, height = (int(x) for x in a.size.lower().split("x"))
    _, data, sp, origin, points, camera = load_scene(a.scene, width, height)

    import vtk
    img = image_data(vtk, data, sp, origin)
    results = []
    for name in a.mappers.split(","):
        if name == "fixed-point":
            m = vtk.vtkFixedPointVolumeRayCastMapper()
            m.SetNumberOfThreads(a.threads)
        elif name == "gpu":
            m = vtk.vtkGPUVolumeRayCastMapper()
        else:
            raise SystemExit("judge_peers.py: unknown mapper " + name)
        m.SetInputData(img)
        m.SetSampleDistance(a.sample_distance)
        m.SetAutoAdjustSampleDistances(0)
        m.SetImageSampleDistance(1.0)
        # VTK converts opacity per sample: alpha_u = 1 - exp(-sigma) per unit distance 1, every
        # TF piece subdivided (VTK interpolates alpha, dvrx sigma: bench/peers/README.md).
        prop = vtk_property(vtk, points, "alpha")
        try:
            rgba, win = render_rgba(vtk, m, prop, camera, width, height)
        except Exception as e:  # a mapper that cannot run here is reported, not fatal
            print("%s: not run (%s)" % (name, e))
            continue
        if name == "gpu":
            info = win.ReportCapabilities() if hasattr(win, "ReportCapabilities") else ""
            renderer = [l for l in info.splitlines() if "OpenGL renderer" in l]
            print("gpu: " + (renderer[0].strip() if renderer else "OpenGL renderer unknown"))
        stem = os.path.join(a.output, "vtk-" + name)
        np.save(stem + ".npy", rgba)
        with open(stem + ".vtk.json", "w") as f:
            json.dump(vtk_terms(prop, camera, width, height), f, indent=1)
        cmd = [a.dvrx, "judge", a.scene, stem + ".npy", "--from-vtk", stem + ".vtk.json",
               "--threads", str(a.threads), "--json", "-o", stem + ".judge.exr",
               "--report", stem + "-report"]
        print(" ".join(cmd), flush=True)
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode == 2:
            print(p.stderr)
            raise SystemExit(2)
        j = json.loads(p.stdout)
        j["mapper"] = name
        j["sample_distance"] = a.sample_distance
        results.append(j)
        c = j["conventions"]
        print("%s: rms %.3g, ssim %.4f, flip %.4f; shift %s, flip_y %s, straight %s, %s, k %.3g, "
              "step %s; residual %.3g\n  %s" % (
                  name, j["rms"], j["ssim"], j["flip"], c["shift_px"], c["flip_y"],
                  c["straight_alpha"], c["encoding"], c["unit_distance_factor"], c["sample_step"],
                  j["residual_rms"], j["summary"]))
    with open(os.path.join(a.output, "judge-peers.json"), "w") as f:
        json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
