"""dvrx.compare, dvrx.crossval, dvrx.probe_pixel, dvrx.probe_cell against the CLI's outputs."""

from __future__ import annotations

import importlib.util
import json

import numpy as np
import pytest

import dvrx
from conftest import SCENES, run_cli
from test_render import bits_equal


@pytest.fixture(scope="module")
def comparison(demo):
    return dvrx.compare(demo, "proj-face-data", "ray-face-data", reference=True)


def test_comparison_layers(comparison):
    c = comparison
    assert (c.a, c.b) == ("proj-face-data", "ray-face-data")
    assert c.image_a.shape == (32, 40, 4) and c.image_b.shape == (32, 40, 4)
    names = set(c.layers)
    for prefix in ("a.", "b."):
        assert {prefix + x for x in "RGBA"} <= names
        assert prefix + "ncells" in names
    assert {"diff.R", "diff.A", "diff.ncells", "sim.jaccard", "sim.corr", "sim.std"} <= names
    assert {"agree.cells", "agree.tie", "agree.depth", "agree.rgba"} <= names  # reciprocal
    assert {"a.err", "b.err"} <= names  # reference=True
    assert np.array_equal(c.layers["diff.A"], c.layers["a.A"] - c.layers["b.A"])
    assert np.array_equal(c.image_a[..., 3], c.layers["a.A"])


def test_summary_verdict_and_json(comparison):
    c = comparison
    assert "diff.A" in c.summary and "diff.ncells" in c.summary and "a.err" in c.summary
    row = c.summary["diff.A"]
    assert set(row) >= {"rms", "mean_abs", "max_abs", "max_pixel", "psnr", "over_tolerance"}
    assert c.verdict in ("pass", "fail") and c.passed == (c.verdict == "pass")
    assert c.json["a"] == "proj-face-data"
    assert [r["channel"] for r in c.json["layers"]] == list(c.summary)
    assert set(c.seconds) == {"a", "b", "reference"}
    assert "proj-face-data vs ray-face-data" in repr(c)


def test_dataframe(comparison):
    if importlib.util.find_spec("pandas") is None:
        with pytest.raises(ImportError, match="pandas"):
            comparison.dataframe
    else:
        df = comparison.dataframe
        assert list(df.index) == list(comparison.summary)
        assert df.loc["diff.A", "rms"] == comparison.summary["diff.A"]["rms"]


def test_compare_equals_the_cli_exr(cli, demo, tmp_path):
    out = tmp_path / "cmp.exr"
    p = run_cli("compare", SCENES / "demo.json", "--size", "40x32", "--quiet", "-o", out,
                check=False)
    assert p.returncode in (0, 1), p.stderr
    exr = dvrx.read_exr(out)
    c = dvrx.compare(demo)  # the scene's pair, as the CLI
    assert (c.a, c.b) == demo.compare
    assert set(exr) == set(c.layers)
    for name in exr:
        assert bits_equal(exr[name], c.layers[name]), name
    assert c.verdict == ("pass" if p.returncode == 0 else "fail")
    c.save(str(tmp_path / "py.exr"))
    again = dvrx.read_exr(tmp_path / "py.exr")
    assert all(bits_equal(again[n], exr[n]) for n in exr)
    assert json.loads(again.attributes["dvrx:summary"]) == json.loads(exr.attributes["dvrx:summary"])


def test_compare_probes(demo):
    c = dvrx.compare(demo, "ray-face-data", "proj-face-data", probe_pixel=(20, 16),
                     probe_cell=(30, 30, 30), similarity=False, agreement=False)
    assert "sim.jaccard" not in c.layers and "agree.cells" not in c.layers
    assert c.pixel_probe["pixel"] == [20, 16]
    assert c.cell_probe["cell"] == (30, 30, 30)
    assert c.cell_probe["a.w"].shape == (32, 40)
    with pytest.raises(dvrx.InputError) as e:
        dvrx.compare(demo, probe_pixel=(400, 1))
    assert e.value.field == "probe_pixel" and "outside the image" in str(e.value)


def test_crossval(demo):
    res = dvrx.crossval(demo, "face-data")
    assert len(res) == 1 and res.passed
    v = res[0]
    assert (v.a, v.b, v.pair) == ("ray-face-data", "proj-face-data", "face-data")
    assert v.json["pass"] is True and v.json["pixels"] == 40 * 32
    assert "agree.cells" in v.comparison.layers
    assert np.all(v.comparison.layers["agree.cells"] == 1)
    assert "agree" in repr(res)


def test_crossval_every_pair_and_a_bad_pair(tiny):
    res = dvrx.crossval(tiny)
    assert [v.pair for v in res] == ["face-data", "face-color", "regular-color"]
    assert res.passed
    bad = dvrx.crossval(tiny, a="ray-face-data", b="proj-gouraud")
    assert not bad.passed and bad[0].pair == "ray-face-data_vs_proj-gouraud"
    with pytest.raises(dvrx.InputError) as e:
        dvrx.crossval(tiny, "no-such-pair")
    assert e.value.field == "pair" and "face-data" in e.value.reason


def test_probe_pixel_matches_the_cli(cli, demo):
    # As crossval replays a pixel: every segment, no early exit, no skipping.
    p = dvrx.probe_pixel(demo, "ray-face-data", "proj-face-data", 20, 16, threads=1,
                         early_exit=False, empty_space_skipping=False)
    assert p.pixel == (20, 16) and p.identical and p.same_cells
    assert len(p.segments_a) == len(p.segments_b) > 0
    out = run_cli("probe", SCENES / "demo.json", "--a", "ray-face-data", "--b", "proj-face-data",
                  "--pixel", "20,16", "--size", "40x32", "--threads", "1", "--no-early-exit",
                  "--no-empty-skip", "--json")
    j = json.loads(out.stdout)
    assert j["algorithms"][0]["segments"] == p.segments_a
    assert j["algorithms"][1]["segments"] == p.segments_b
    arr = p.to_numpy("a")
    assert arr.dtype == dvrx.SEGMENT_DTYPE and len(arr) == len(p.segments_a)
    assert arr["cell"][0] == p.segments_a[0]["cell"]
    assert np.allclose(arr["A"], [s["A"] for s in p.segments_a])
    with pytest.raises(dvrx.InputError, match="outside the image"):
        dvrx.probe_pixel(demo, x=40, y=0)


def test_probe_cell_matches_the_cli(cli, demo, tmp_path):
    # (40, 35, 44): the cell of the largest w at pixel (20, 16).
    p = dvrx.probe_cell(demo, "ray-face-data", "proj-face-data", cell=(40, 35, 44))
    assert p.cell == (40, 35, 44) and p.layers["a.w"].shape == (32, 40)
    assert p.sum_w_a > 0.05 and p.sum_w_a == pytest.approx(p.sum_w_b)
    assert np.array_equal(p.layers["diff.w"], p.layers["a.w"] - p.layers["b.w"])
    out = tmp_path / "cell.exr"
    run_cli("probe", SCENES / "demo.json", "--a", "ray-face-data", "--b", "proj-face-data",
            "--cell", "40,35,44", "--size", "40x32", "--quiet", "-o", out)
    exr = dvrx.read_exr(out)
    for name in ("a.w", "b.w", "diff.w"):
        assert bits_equal(exr[name], p.layers[name]), name
    with pytest.raises(dvrx.InputError, match="outside the grid"):
        dvrx.probe_cell(demo, cell=(63, 0, 0))
