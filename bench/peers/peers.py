#!/usr/bin/python3
"""Peers side by side (bench/peers/README.md): render a dvrx scene with VTK 9 and yt 4 using the
same volume, transfer function, camera and image size; time each renderer the same way as dvrx
(one warm-up, then N runs, median), alternating dvrx and the peer in one run; write each
peer's image as raw float32 RGBA (premultiplied, row 0 at the top) and a peers.json that
`dvrx bench SCENE --peers peers.json` measures against ray-exact and puts on its plots.

Run with Debian's python (/usr/bin/python3) under xvfb-run for the OpenGL mappers:
    xvfb-run -a /usr/bin/python3 bench/peers/peers.py SCENE --dvrx build/dvrx -o DIR
"""

import argparse
import gzip
import json
import math
import os
import statistics
import subprocess
import sys
import time

import numpy as np

# --- Scene: volume, TF, camera (SPEC §1–§3, §9) -------------------------------------------

DTYPES = {"uint8": "<u1", "uint16": "<u2", "int16": "<i2", "float32": "<f4", "float64": "<f8",
          "int8": "<i1", "uint32": "<u4", "int32": "<i4"}


def find_data_file(base, name):
    """SPEC §9's search path: next to the scene, each folder of DVRX_DATA, the project's data/
    (filled by `make data`), then ../shared/data beside the project."""
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    folders = [base] + [d for d in os.environ.get("DVRX_DATA", "").split(":") if d]
    folders += [os.path.join(root, "data"), os.path.join(root, "..", "shared", "data")]
    for d in folders:
        if os.path.exists(os.path.join(d, name)):
            return os.path.join(d, name)
    raise SystemExit("peers.py: %s not found in %s (run `make data`)" % (name, ", ".join(folders)))


def load_volume(scene_path, vol):
    """Vertex samples (x fastest) as float32 [nz, ny, nx], spacing, origin."""
    base = os.path.dirname(os.path.abspath(scene_path))
    spacing = np.array(vol.get("spacing", [1, 1, 1]), dtype=float)
    origin = np.array(vol.get("origin", [0, 0, 0]), dtype=float)
    if "generator" in vol:
        name, dims, params = vol["generator"], vol.get("dims", [8, 8, 8]), vol.get("params", {})
        nx, ny, nz = dims
        if name == "constant":
            data = np.full((nz, ny, nx), float(params.get("value", 0.0)), dtype=np.float32)
        elif name == "ramp":
            axis = "xyz".index(params.get("axis", "x"))
            idx = np.indices((nz, ny, nx))[2 - axis].astype(float)
            data = (params.get("v0", 0.0) + params.get("slope", 1.0) * idx * spacing[axis]).astype(np.float32)
        elif name == "blobs":
            # docs/generators.md: min(1, sum of three Gaussians) on the box mapped to [0, 1]^3.
            k, j, i = np.indices((nz, ny, nx)).astype(float)
            p = [i / (nx - 1), j / (ny - 1), k / (nz - 1)]
            s = np.zeros((nz, ny, nx))
            for c in ((0.35, 0.4, 0.5), (0.65, 0.55, 0.45), (0.5, 0.7, 0.6)):
                s += np.exp(-sum((p[a] - c[a]) ** 2 for a in range(3)) / 0.02)
            data = np.minimum(1.0, s).astype(np.float32)
        elif name == "marschner-lobb":
            # docs/generators.md: Marschner & Lobb eq. 1 on the box mapped to q in [-1, 1]^3
            # (float64, then float32 like io/generators.cpp).
            fm, alpha = float(params.get("fm", 6.0)), float(params.get("alpha", 0.25))
            k, j, i = np.indices((nz, ny, nx)).astype(float)
            x, y, z = -1.0 + 2.0 * i / (nx - 1), -1.0 + 2.0 * j / (ny - 1), -1.0 + 2.0 * k / (nz - 1)
            rho = np.cos(2.0 * math.pi * fm * np.cos(math.pi * np.sqrt(x * x + y * y) / 2.0))
            data = ((1.0 - np.sin(math.pi * z / 2.0) + alpha * (1.0 + rho)) /
                    (2.0 * (1.0 + alpha))).astype(np.float32)
        else:
            raise SystemExit("peers.py: generator %r not reproduced here "
                             "(constant, ramp, blobs, marschner-lobb)" % name)
        return data, spacing, origin
    path = find_data_file(base, vol["file"])
    dims, dtype = vol.get("dims"), vol.get("dtype")
    sidecar = path[:-7] if path.endswith(".raw.gz") else path[:-4]
    if (dims is None or dtype is None) and os.path.exists(sidecar + ".json"):
        meta = json.load(open(sidecar + ".json"))
        dims = dims or meta.get("dims")
        dtype = dtype or meta.get("dtype")
        if "spacing" not in vol and "spacing" in meta:
            spacing = np.array(meta["spacing"], dtype=float)
    raw = gzip.open(path).read() if path.endswith(".gz") else open(path, "rb").read()
    data = np.frombuffer(raw, dtype=DTYPES[dtype]).astype(np.float32)
    nx, ny, nz = dims
    return data.reshape((nz, ny, nx)), spacing, origin


def tf_sigma_points(tf):
    """[(v, r, g, b, sigma)] per world unit (alpha_points converted per point, SPEC §2)."""
    if "points" in tf:
        return [tuple(map(float, p)) for p in tf["points"]]
    d = float(tf["unit_distance"])
    return [(p[0], p[1], p[2], p[3], -math.log(max(1e-300, 1.0 - p[4])) / d) for p in tf["alpha_points"]]


def sin_deg(a):
    q = a / 90.0
    if q == round(q):
        return [0.0, 1.0, 0.0, -1.0][int(round(q)) % 4]
    return math.sin(math.radians(a))


def cos_deg(a):
    return sin_deg(a + 90.0)


def orbit_camera(cam, lower, upper, width, height, view=None):
    """SPEC §3 orbit form, orthographic: eye, centre, up, view width w and height h."""
    az, el, roll, zoom = cam.get("azimuth", 0), cam.get("elevation", 0), cam.get("roll", 0), cam.get("zoom", 1)
    if view:
        parts = [float(x) for x in view.split(",")]
        az, el = parts[0], parts[1]
        roll = parts[2] if len(parts) > 2 else 0.0
    c = 0.5 * (lower + upper)
    r = 0.5 * np.linalg.norm(upper - lower)
    d = 2 * r
    dirv = np.array([cos_deg(el) * sin_deg(az), sin_deg(el), cos_deg(el) * cos_deg(az)])
    eye = c + d * dirv
    up = np.array([-sin_deg(el) * sin_deg(az), cos_deg(el), -sin_deg(el) * cos_deg(az)])
    f = (c - eye) / np.linalg.norm(c - eye)
    if roll:
        # Rodrigues rotation of up about f by the right-hand rule.
        cr, sr = cos_deg(roll), sin_deg(roll)
        up = up * cr + np.cross(f, up) * sr + f * np.dot(f, up) * (1 - cr)
    w = 2 * r / zoom
    return eye, c, up, w, w * height / width


def sigma_at(points, v):
    """σ(v) and colour of our piecewise-linear TF (constant outside, later point of a step)."""
    if v <= points[0][0]:
        return points[0][4], points[0][1:4]
    for a, b in zip(points, points[1:]):
        if a[0] <= v < b[0] or (v == b[0] and b is points[-1]):
            t = 0.0 if b[0] == a[0] else (v - a[0]) / (b[0] - a[0])
            col = tuple(a[i] + t * (b[i] - a[i]) for i in (1, 2, 3))
            return a[4] + t * (b[4] - a[4]), col
    return points[-1][4], points[-1][1:4]


# --- VTK ------------------------------------------------------------------------------------

def vtk_property(vtk, points, kind, subdivide=32):
    """The volume property for a mapper. `kind`: 'alpha' — VTK's per-sample rule
    α_Δ = 1 − (1 − α_u)^(Δ/d_u) with d_u = 1 world unit, α_u = 1 − e^{−σ}; 'attenuation' —
    the scalar opacity value read as extinction per unit distance (d_u = 1): the value is σ."""
    ctf = vtk.vtkColorTransferFunction()
    ctf.SetColorSpaceToRGB()
    otf = vtk.vtkPiecewiseFunction()
    lo, hi = points[0][0], points[-1][0]
    # Subdivide every piece: VTK interpolates α_u linearly, ours interpolates σ linearly.
    xs = []
    for a, b in zip(points, points[1:]):
        for k in range(subdivide):
            xs.append(a[0] + (b[0] - a[0]) * k / subdivide)
    xs.append(hi)
    prev = None
    for x in xs:
        if prev is not None and x <= prev:
            x = prev + 1e-6 * max(1.0, abs(hi - lo))  # a step: just after the previous point
        s, col = sigma_at(points, x)
        val = s if kind == "attenuation" else 1.0 - math.exp(-s)
        otf.AddPoint(x, min(val, 1.0) if kind == "alpha" else val)
        ctf.AddRGBPoint(x, *col)
        prev = x
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(ctf)
    prop.SetScalarOpacity(otf)
    prop.SetScalarOpacityUnitDistance(1.0)
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOff()
    return prop


def image_data(vtk, data, spacing, origin):
    from vtkmodules.util import numpy_support
    img = vtk.vtkImageData()
    nz, ny, nx = data.shape
    img.SetDimensions(nx, ny, nz)
    img.SetSpacing(*spacing)
    img.SetOrigin(*origin)
    arr = numpy_support.numpy_to_vtk(np.ascontiguousarray(data).ravel(), deep=True,
                                     array_type=vtk.VTK_FLOAT)
    arr.SetName("v")
    img.GetPointData().SetScalars(arr)
    return img


def load_scene(scene_path, width, height, view=None):
    """A dvrx scene as the peers see it: (scene JSON, volume array [z][y][x], spacing, origin,
    σ TF points, orbit camera of width x height)."""
    scene = json.load(open(scene_path))
    data, spacing, origin = load_volume(scene_path, scene["volume"])
    sp = spacing if "spacing" not in scene["volume"] else np.array(scene["volume"]["spacing"], float)
    nz, ny, nx = data.shape
    lower, upper = origin, origin + (np.array([nx, ny, nz]) - 1) * sp
    points = tf_sigma_points(scene["transfer_function"])
    camera = orbit_camera(scene.get("camera", {}), lower, upper, width, height, view)
    return scene, data, sp, origin, points, camera


def vtk_window(vtk, mapper, prop, camera, width, height):
    """mapper and prop in an offscreen window of width x height with dvrx's orthographic camera
    (eye, centre, up, view width, view height); returns (renderer, window, camera, distance)."""
    eye, centre, up, w, h = camera
    vol = vtk.vtkVolume()
    vol.SetMapper(mapper)
    vol.SetProperty(prop)
    ren = vtk.vtkRenderer()
    ren.AddVolume(vol)
    ren.SetBackground(0, 0, 0)
    cam = ren.GetActiveCamera()
    cam.ParallelProjectionOn()
    cam.SetPosition(*eye)
    cam.SetFocalPoint(*centre)
    cam.SetViewUp(*up)
    cam.SetParallelScale(h / 2.0)
    # Rays start at the eye plane (SPEC §3): near plane just in front of the eye.
    dist = float(np.linalg.norm(np.array(centre) - np.array(eye)))
    cam.SetClippingRange(1e-3 * dist, 4.0 * dist)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(width, height)
    win.AddRenderer(ren)
    win.SetMultiSamples(0)
    return ren, win, cam, dist


def grab_rgb(vtk, win, width, height):
    """The window's back buffer as RGB floats in [0, 1], row 0 at the top (dvrx's order)."""
    from vtkmodules.util import numpy_support
    w2i = vtk.vtkWindowToImageFilter()
    w2i.SetInput(win)
    w2i.SetInputBufferTypeToRGB()
    w2i.ReadFrontBufferOff()
    w2i.Update()
    a = numpy_support.vtk_to_numpy(w2i.GetOutput().GetPointData().GetScalars())
    return a.reshape(height, width, 3)[::-1].astype(np.float64) / 255.0


class VtkPeer:
    """One VTK mapper in its own render window, camera and TF set from the scene."""

    def __init__(self, vtk, mapper_name, img, points, camera, width, height, sample_distance, threads):
        self.vtk, self.name = vtk, mapper_name
        eye, centre, up, w, h = camera
        t0 = time.perf_counter()
        if mapper_name == "fixed-point":
            m = vtk.vtkFixedPointVolumeRayCastMapper()
            m.SetInputData(img)
            m.SetSampleDistance(sample_distance)
            m.SetInteractiveSampleDistance(sample_distance)
            m.SetAutoAdjustSampleDistances(0)
            m.SetImageSampleDistance(1.0)
            m.SetNumberOfThreads(threads)
            kind = "alpha"
        else:
            tets = vtk.vtkDataSetTriangleFilter()
            tets.SetInputData(img)
            tets.Update()
            self.tets = tets.GetOutput()
            if mapper_name == "ug-raycast":
                m = vtk.vtkUnstructuredGridVolumeRayCastMapper()
                m.SetNumberOfThreads(threads)
                m.SetAutoAdjustSampleDistances(0)
                m.SetImageSampleDistance(1.0)
            elif mapper_name == "ug-zsweep":
                m = vtk.vtkUnstructuredGridVolumeZSweepMapper()
                m.SetAutoAdjustSampleDistances(0)
                m.SetImageSampleDistance(1.0)
            elif mapper_name == "projected-tetra":
                m = vtk.vtkProjectedTetrahedraMapper()
            else:
                raise SystemExit("peers.py: unknown mapper " + mapper_name)
            m.SetInputData(self.tets)
            # The unstructured mappers read the scalar opacity as extinction per unit distance
            # (checked on the constant field: README).
            kind = "attenuation"
        self.kind = kind
        self.setup_seconds = time.perf_counter() - t0
        ren, win, cam, dist = vtk_window(vtk, m, vtk_property(vtk, points, kind), camera, width,
                                         height)
        self.mapper, self.ren, self.win, self.cam, self.dist = m, ren, win, cam, dist
        self.width, self.height = width, height

    def render(self):
        """Wall time of one frame (the camera is touched so nothing is reused)."""
        self.cam.SetClippingRange(1e-3 * self.dist, 4.0 * self.dist)
        self.cam.Modified()
        t0 = time.perf_counter()
        self.win.Render()
        return time.perf_counter() - t0

    def grab(self, background, render=True):
        self.ren.SetBackground(*background)
        if render:
            self.render()
        return grab_rgb(self.vtk, self.win, self.width, self.height)

    def image_rgba(self):
        """Premultiplied RGBA from two frames: over black C, over white C + (1 − A)."""
        black = self.grab((0, 0, 0), render=False)  # the last timed frame, over black
        white = self.grab((1, 1, 1))
        self.ren.SetBackground(0, 0, 0)
        alpha = np.clip(1.0 - (white - black).mean(axis=2), 0.0, 1.0)
        return np.dstack([black, alpha]).astype(np.float32)


# --- yt -------------------------------------------------------------------------------------

class YtPeer:
    """yt 4 volume rendering (grey_opacity: emission c·σ and absorption σ per unit length).
    yt's data are cell-centred: each dvrx cell becomes one yt cell over the same box holding
    the trilinear field at its centre; yt interpolates from its own vertex averages (README)."""

    def __init__(self, data, spacing, origin, points, camera, width, height, sample_distance):
        import yt
        yt.set_log_level(50)
        self.yt = yt
        t0 = time.perf_counter()
        nz, ny, nx = data.shape
        lower = origin
        upper = origin + (np.array([nx, ny, nz]) - 1) * spacing
        bbox = np.array([lower, upper]).T
        # One yt cell per dvrx cell, over the same box, holding the trilinear field at its centre
        # (the mean of its 8 corners).
        d = data.astype(np.float64)
        cells = 0.125 * (d[:-1, :-1, :-1] + d[1:, :-1, :-1] + d[:-1, 1:, :-1] + d[:-1, :-1, 1:] +
                         d[1:, 1:, :-1] + d[1:, :-1, 1:] + d[:-1, 1:, 1:] + d[1:, 1:, 1:])
        ds = yt.load_uniform_grid({"v": np.ascontiguousarray(cells.transpose(2, 1, 0))},
                                  (nx - 1, ny - 1, nz - 1), bbox=bbox, length_unit=1.0, nprocs=1)
        sc = yt.create_scene(ds, field=("stream", "v"), lens_type="plane-parallel")
        src = sc[0]
        src.log_field = False
        eye, centre, up, w, h = camera
        # yt's ray parameter runs over [0, 1] across the camera's depth, so extinction per world
        # unit is scaled by that depth; its RGB tables are weighted by the alpha table, so they
        # hold the colour c and the emission becomes c·σ (README, checked on the constant field).
        depth = 4.0 * float(np.linalg.norm(upper - lower))
        lo, hi = points[0][0], points[-1][0]
        tf = yt.ColorTransferFunction((lo, hi), grey_opacity=True, nbins=1024)
        xs = np.linspace(lo, hi, 1024)
        vals = [sigma_at(points, x) for x in xs]
        sig = np.array([v[0] for v in vals])
        col = np.array([v[1] for v in vals])
        for i in range(3):
            tf.funcs[i].y[:] = col[:, i]
        tf.funcs[3].y[:] = sig * depth
        src.set_transfer_function(tf)
        cam = sc.camera
        cam.resolution = (width, height)
        cam.set_width(ds.arr([w, h, depth], "code_length"))
        cam.set_position(ds.arr(eye, "code_length"), north_vector=up)
        cam.focus = ds.arr(centre, "code_length")
        cam.switch_orientation(normal_vector=np.array(centre) - np.array(eye), north_vector=up)
        self.sc, self.width, self.height = sc, width, height
        self.setup_seconds = time.perf_counter() - t0
        self.samples_per_cell = max(1, int(round(min(spacing) / sample_distance)))

    def render(self):
        t0 = time.perf_counter()
        self.last = self.sc.render()
        return time.perf_counter() - t0

    def image_rgba(self):
        im = np.asarray(self.last, dtype=np.float64)
        # yt's image is indexed [x, y] with y = 0 at the top here (checked on a ramp): transpose.
        im = im.transpose(1, 0, 2)
        return np.clip(im, 0.0, None).astype(np.float32)


# --- The run ----------------------------------------------------------------------------------

def dvrx_seconds(dvrx, scene, algo, size, view, threads, step):
    # --repeat 1: a warm-up render, then one timed render in the same process — as the peers
    # are timed (their set-up and first frame are not in their medians either).
    cmd = [dvrx, "render", scene, "--algo", algo, "--size", "%dx%d" % size, "--metrics", "none",
           "--threads", str(threads), "--json", "--no-png", "--repeat", "1",
           "-o", os.devnull + ".exr"]
    cmd[-1] = os.path.join(TMP, "dvrx_peer_run.exr")
    if view:
        cmd += ["--view", view]
    if step:
        cmd += ["--step", repr(step)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)["seconds"]


TMP = "/tmp"


def main():
    global TMP
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--dvrx", default="build/dvrx")
    ap.add_argument("--size", default="512x512")
    ap.add_argument("--view", default="")
    ap.add_argument("--mappers", default="fixed-point,ug-raycast,ug-zsweep,projected-tetra,yt")
    ap.add_argument("--pairs", default="fixed-point:ray-regular,fixed-point:ray-face-data,"
                    "ug-raycast:ray-face-data,ug-zsweep:proj-face-data,projected-tetra:proj-gouraud,"
                    "yt:ray-regular")
    ap.add_argument("--sample-distance", type=float, default=0.0,
                    help="world units; default half the smallest spacing (dvrx's default step)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--max-tets-cells", type=int, default=70 ** 3,
                    help="skip the tetrahedral mappers above this many cells")
    ap.add_argument("-o", "--output", required=True)
    a = ap.parse_args()
    os.makedirs(a.output, exist_ok=True)
    TMP = a.output
    w, h = (int(x) for x in a.size.lower().split("x"))
    scene, data, sp, origin, points, camera = load_scene(a.scene, w, h, a.view)
    step = a.sample_distance or 0.5 * float(min(sp))
    nz, ny, nx = data.shape
    cells = (nx - 1) * (ny - 1) * (nz - 1)
    pairs = {}
    for p in a.pairs.split(","):
        m, algo = p.split(":")
        pairs.setdefault(m, []).append(algo)

    import vtk
    img = image_data(vtk, data, sp, origin)
    results = []
    for name in a.mappers.split(","):
        if name != "fixed-point" and name != "yt" and cells > a.max_tets_cells:
            print("%s: skipped (%d cells > --max-tets-cells %d)" % (name, cells, a.max_tets_cells))
            continue
        try:
            if name == "yt":
                peer = YtPeer(data, sp, origin, points, camera, w, h, step)
            else:
                peer = VtkPeer(vtk, name, img, points, camera, w, h, step, a.threads)
        except Exception as e:  # a peer that cannot run here is reported, not fatal
            print("%s: not run (%s)" % (name, e))
            continue
        algos = pairs.get(name, [])
        # Warm-up of both, then alternate: dvrx pair(s), the peer.
        peer.render()
        for algo in algos:
            dvrx_seconds(a.dvrx, a.scene, algo, (w, h), a.view, a.threads, step)
        t_peer, t_dvrx = [], {algo: [] for algo in algos}
        for _ in range(a.repeat):
            for algo in algos:
                t_dvrx[algo].append(dvrx_seconds(a.dvrx, a.scene, algo, (w, h), a.view, a.threads, step))
            t_peer.append(peer.render())
        rgba = peer.image_rgba()
        image = "%s_%dx%d.rgba.f32" % (name, w, h)
        rgba.astype("<f4").tofile(os.path.join(a.output, image))
        rec = {"name": ("vtk-" + name) if name != "yt" else "yt", "mapper": name, "width": w, "height": h,
               "image": image, "seconds": t_peer, "setup_seconds": peer.setup_seconds,
               "sample_distance": step if name in ("fixed-point", "yt") else 0.0, "threads": a.threads,
               "tf_mapping": getattr(peer, "kind", "yt-grey-opacity"),
               "dvrx": {algo: t for algo, t in t_dvrx.items()}}
        results.append(rec)
        med = statistics.median(t_peer)
        line = "%-16s median %.4f s (setup %.2f s)" % (rec["name"], med, peer.setup_seconds)
        for algo, t in t_dvrx.items():
            line += " | %s %.4f s, dvrx/peer %.3f" % (algo, statistics.median(t), statistics.median(t) / med)
        print(line, flush=True)
        del peer
    json.dump(results, open(os.path.join(a.output, "peers.json"), "w"), indent=2)
    with open(os.path.join(a.output, "ratios.md"), "w") as f:
        f.write("\nMeasured side by side (alternating, one warm-up each, median of %d), %dx%d, "
                "%d threads, sample distance %.3g:\n\n" % (a.repeat, w, h, a.threads, step))
        f.write("| peer | peer median s | dvrx algorithm | dvrx median s | dvrx / peer |\n"
                "|---|---|---|---|---|\n")
        for rec in results:
            pm = statistics.median(rec["seconds"])
            for algo, t in rec["dvrx"].items():
                dm = statistics.median(t)
                f.write("| %s | %.4f | %s | %.4f | %.3f |\n" % (rec["name"], pm, algo, dm, dm / pm))
    print("Wrote %s" % os.path.join(a.output, "peers.json"))


if __name__ == "__main__":
    main()
