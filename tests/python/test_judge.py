"""dvrx.judge (SPEC §11, docs/judge.md): an outside image judged from Python, from an array and
from a file, with injected defects named and the gate."""

import numpy as np
import pytest

import dvrx


@pytest.fixture(scope="module")
def scene(demo):
    return demo


def test_the_reference_itself_passes(scene):
    ref = dvrx.render(scene, "ray-exact", metrics="none").rgba
    j = dvrx.judge(scene, ref)
    assert j.passed and j.verdict == "pass"
    assert j.rms == 0.0 and j.residual_rms == 0.0
    assert j.conventions["flip_y"] is False
    assert j.conventions["sample_step"] is None
    assert j.layers["ref.chord"].shape == (32, 40)
    for key in ("reference", "rms", "max_abs", "psnr", "ssim", "flip", "conventions",
                "residual_rms", "verdict"):
        assert key in j.json


def test_flip_and_srgb_are_named(scene):
    ref = dvrx.render(scene, "ray-exact", metrics="none").rgba
    test = ref[::-1].copy()
    rgb = test[..., :3]
    test[..., :3] = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * np.power(rgb, 1 / 2.4) - 0.055)
    j = dvrx.judge(scene, test)
    assert j.conventions["flip_y"] is True
    assert j.conventions["encoding"] == "srgb"
    assert j.residual_rms < 1e-5 < j.rms


def test_a_file_and_the_gate(scene, tmp_path):
    ref = dvrx.render(scene, "ray-regular", metrics="none", step=2.0).rgba
    path = tmp_path / "outside.npy"
    np.save(path, ref.astype(np.float32))
    j = dvrx.judge(scene, str(path), fail_rms=1e-9)
    assert j.verdict == "fail"
    assert any(f.startswith("rms") for f in j.json["failures"])
    assert dvrx.judge(scene, str(path), fail_rms=1.0).passed


def test_bad_input(scene):
    with pytest.raises(dvrx.InputError) as e:
        dvrx.judge(scene, np.zeros((10, 10, 4), np.float32))
    assert "10x10" in str(e.value) and "40x32" in str(e.value)
    with pytest.raises(dvrx.InputError) as e:
        dvrx.judge(scene, np.zeros((32, 40, 3), np.float32))
    assert e.value.field == "image"
    bad = np.zeros((32, 40, 4), np.float32)
    bad[3, 4, 1] = np.nan
    with pytest.raises(dvrx.InputError) as e:
        dvrx.judge(scene, bad)
    assert "(4, 3)" in str(e.value)
    with pytest.raises(dvrx.InputError):
        dvrx.judge(scene, bad, reference="no-such-algorithm")
