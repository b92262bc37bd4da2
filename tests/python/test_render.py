"""dvrx.render, dvrx.Render, dvrx.read_exr: the arrays are the CLI's EXR channels, bit for bit."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import dvrx
from conftest import SCENES, run_cli

METRICS = ["ncells", "vdist", "pdepth", "nsamples", "reached", "vmax", "vmin", "first"]


def bits_equal(a: np.ndarray, b: np.ndarray) -> bool:
    a = np.ascontiguousarray(a, dtype=np.float32)
    b = np.ascontiguousarray(b, dtype=np.float32)
    return a.shape == b.shape and np.array_equal(a.view(np.uint32), b.view(np.uint32))


def test_version_and_algorithms():
    assert dvrx.version == dvrx.__version__
    assert dvrx.version.count(".") == 2
    algos = dvrx.algorithms()
    names = [a["name"] for a in algos]
    assert names[0] == "ray-exact" and "proj-texture" in names and len(names) == 9
    pairs = {a["pair"] for a in algos if a["pair"]}
    assert pairs == {"face-data", "face-color", "regular-color"}
    assert all(a["built"] for a in algos)


def test_render_result(demo):
    r = dvrx.render(demo, "ray-face-data")
    assert r.algorithm == "ray-face-data"
    assert (r.width, r.height) == (40, 32)
    assert r.rgba.shape == (32, 40, 4) and r.rgba.dtype == np.float32
    assert set(r.layers) == {"R", "G", "B", "A"} | {"metrics." + m for m in METRICS}
    for c, name in enumerate("RGBA"):
        assert np.array_equal(r.rgba[..., c], r.layers[name])
    assert r.rgba[..., 3].max() > 0.1  # not blank
    assert r.seconds > 0
    assert r.stats["segments"] > 0
    assert r.attributes["dvrx:algorithm"] == "ray-face-data"
    assert not r.layers["R"].flags.writeable
    assert "ray-face-data" in repr(r) and "40x32" in repr(r)


def test_metrics_option(demo):
    assert set(dvrx.render(demo, "ray-face-data", metrics="none").layers) == set("RGBA")
    r = dvrx.render(demo, "ray-face-data", metrics=["ncells", "vdist"])
    assert set(r.layers) == set("RGBA") | {"metrics.ncells", "metrics.vdist"}
    assert set(dvrx.render(demo, "ray-face-data", metrics="pdepth").layers) == set("RGBA") | {
        "metrics.pdepth"}


def test_threads_are_honoured_and_give_the_same_bits(demo):
    one = dvrx.render(demo, "ray-face-data", threads=1)
    two = dvrx.render(demo, "ray-face-data", threads=2)
    assert one.attributes["dvrx:threads"] == "1"
    assert two.attributes["dvrx:threads"] == "2"
    for name in one.layers:
        assert bits_equal(one.layers[name], two.layers[name]), name


def test_per_render_threshold_and_step(demo):
    low = dvrx.render(demo, "ray-face-data", threshold=0.01)
    high = dvrx.render(demo, "ray-face-data", threshold=0.9)
    assert low.layers["metrics.ncells"].sum() < high.layers["metrics.ncells"].sum()
    coarse = dvrx.render(demo, "ray-regular", step=2.0, metrics="nsamples")
    fine = dvrx.render(demo, "ray-regular", step=0.5, metrics="nsamples")
    assert coarse.layers["metrics.nsamples"].sum() < fine.layers["metrics.nsamples"].sum()


@pytest.mark.parametrize("algo", ["ray-exact", "ray-face-data", "proj-gouraud", "proj-texture"])
def test_arrays_equal_the_cli_exr_bit_for_bit(cli, tmp_path, algo):
    out = tmp_path / f"{algo}.exr"
    run_cli("render", SCENES / "demo.json", "--algo", algo, "--size", "40x32", "--quiet",
            "--no-png", "-o", out)
    exr = dvrx.read_exr(out)
    r = dvrx.render(dvrx.Scene.load(str(SCENES / "demo.json"), size=(40, 32)), algo)
    assert set(exr) == set(r.layers)
    for name in exr:
        assert bits_equal(exr[name], r.layers[name]), name
    for key in ("dvrx:scene", "dvrx:camera", "dvrx:transferFunction", "dvrx:volumeSha256",
                "dvrx:dims", "dvrx:threshold", "dvrx:metrics", "dvrx:parameters"):
        assert exr.attributes[key] == r.attributes[key], key


def test_save_writes_the_cli_exr(cli, demo, tmp_path):
    r = dvrx.render(demo, "ray-face-color")
    r.save(str(tmp_path / "py.exr"), preview=True)
    assert (tmp_path / "py.png").stat().st_size > 0
    run_cli("render", SCENES / "demo.json", "--algo", "ray-face-color", "--size", "40x32",
            "--quiet", "--no-png", "-o", tmp_path / "cli.exr")
    a, b = dvrx.read_exr(tmp_path / "py.exr"), dvrx.read_exr(tmp_path / "cli.exr")
    assert set(a) == set(b)
    for name in a:
        assert bits_equal(a[name], b[name]), name
    assert set(b.attributes) - {"dvrx:command"} <= set(a.attributes)
    assert a.attributes["dvrx:command"].startswith("python: dvrx.render(")
    with pytest.raises(dvrx.InputError, match="ending in .exr"):
        r.save(str(tmp_path / "x.png"))
    with pytest.raises(dvrx.InputError) as e:
        r.save(str(tmp_path / "no" / "such" / "x.exr"))
    assert e.value.field == "path"


def test_read_exr_of_another_program(tmp_path):
    oiiotool = shutil.which("oiiotool")
    if not oiiotool:
        pytest.skip("oiiotool (openimageio-tools) is not installed")
    out = tmp_path / "other.exr"
    subprocess.run([oiiotool, "--pattern", "constant:color=0.25,0.5,0.75,1", "8x4", "4",
                    "-d", "half", "--attrib", "Artist", "someone", "-o", str(out)], check=True)
    exr = dvrx.read_exr(out)
    assert (exr.width, exr.height) == (8, 4)
    assert set(exr) == {"R", "G", "B", "A"}
    assert exr["G"].dtype == np.float32 and np.all(exr["G"] == 0.5)
    assert exr.rgba().shape == (4, 8, 4)
    assert exr.attributes.get("Artist") == "someone"
    with pytest.raises(dvrx.InputError, match="not a valid OpenEXR"):
        (tmp_path / "bad.exr").write_bytes(b"not an exr")
        dvrx.read_exr(tmp_path / "bad.exr")


def test_progress_callback(demo):
    calls = []
    dvrx.render(demo, "ray-exact", progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1] == (40 * 32, 40 * 32)
    assert all(d <= t for d, t in calls)
    dvrx.render(demo, "ray-face-data", progress=True)  # no TTY here: silent, no error
    with pytest.raises(dvrx.InputError, match="progress"):
        dvrx.render(demo, "ray-face-data", progress="yes")


def test_progress_callback_exception_stops_the_render(long_scene):
    def boom(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        dvrx.render(long_scene, "ray-exact", threads=1, progress=boom)


def test_nothing_is_printed(demo, capfd):
    dvrx.render(demo, "ray-face-data")
    dvrx.compare(demo, "ray-face-data", "proj-face-data")
    out, err = capfd.readouterr()
    assert out == "" and err == ""
