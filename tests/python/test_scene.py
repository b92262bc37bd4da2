"""dvrx.Scene: scene files, dicts and numpy volumes (every SPEC dtype, any strides)."""

from __future__ import annotations

import numpy as np
import pytest

import dvrx
from conftest import SCENES


def test_load_and_properties(demo):
    assert demo.name == "demo"
    assert demo.size == (40, 32) and demo.width == 40 and demo.height == 32
    assert demo.dims == (64, 64, 64)
    assert demo.spacing == (1.0, 1.0, 1.0) and demo.origin == (0.0, 0.0, 0.0)
    assert demo.threshold == pytest.approx(0.06)
    assert demo.compare == ("proj-gouraud", "ray-face-data")
    assert demo.source == "generator:orbital"
    assert len(demo.sha256) == 64
    assert demo.json["image"] == {"width": 40, "height": 32}
    assert "demo" in repr(demo) and "64x64x64" in repr(demo)
    lo, hi = demo.value_range
    assert lo < hi


def test_load_overrides_like_the_command_line():
    s = dvrx.Scene.load(str(SCENES / "demo.json"), size=(20, 10), view=(90, 10), threshold=0.5,
                        step=0.25, projection="perspective")
    assert s.size == (20, 10)
    assert s.threshold == 0.5 and s.step == 0.25
    assert s.json["camera"]["azimuth"] == 90
    assert s.json["camera"]["projection"] == "perspective"


def test_volume_is_a_read_only_view(demo):
    v = demo.volume
    assert v.shape == (64, 64, 64) and v.dtype == np.float32
    assert not v.flags.writeable
    assert v.base is not None  # a view of the grid, not a copy
    with pytest.raises(ValueError):
        v[0, 0, 0] = 1


def test_from_dict_is_parse_scene(tiny):
    assert tiny.dims == (12, 12, 12)
    assert tiny.name == "scene"
    with pytest.raises(dvrx.InputError, match="unknown key"):
        dvrx.Scene.from_dict({"volume": {"generator": "sphere", "dims": [4, 4, 4]},
                              "transfer_function": {"points": [[0, 1, 1, 1, 1]]}, "bogus": 1})


def _numpy_scene(volume, **kw):
    kw.setdefault("tf", [[0, 0.1, 0.2, 1.0, 0.0], [60, 1.0, 0.8, 0.2, 0.08]])
    kw.setdefault("size", (24, 20))
    return dvrx.Scene(volume=volume, **kw)


@pytest.fixture(scope="module")
def field():
    z, y, x = np.mgrid[0:9, 0:10, 0:11]
    return ((x * 3 + y * 2 + z * 5) % 61).astype(np.float64)


@pytest.mark.parametrize("dtype", ["uint8", "uint16", "int16", "float32", "float64"])
def test_every_spec_dtype_gives_the_same_render(field, dtype):
    ref = dvrx.render(_numpy_scene(field.astype(np.float32)), "ray-face-data")
    s = _numpy_scene(field.astype(dtype))
    assert s.dtype == dtype
    assert s.dims == (11, 10, 9)  # (nx, ny, nz) of an array [z][y][x]
    np.testing.assert_array_equal(s.volume, field.astype(np.float32))
    r = dvrx.render(s, "ray-face-data")
    for name, layer in ref.layers.items():
        assert np.array_equal(layer, r.layers[name]), name


def test_big_endian_is_read_by_value(field):
    a = _numpy_scene(field.astype(">u2"))
    b = _numpy_scene(field.astype("<u2"))
    np.testing.assert_array_equal(a.volume, b.volume)


def test_non_contiguous_arrays(field):
    base = np.zeros((18, 10, 22), dtype=np.float32)
    base[::2, :, ::2] = field
    view = base[::2, :, ::2]  # strided, not contiguous
    assert not view.flags.c_contiguous
    fortran = np.asfortranarray(field.astype(np.float32))
    reversed_x = field.astype(np.float32)[:, :, ::-1]
    ref = _numpy_scene(np.ascontiguousarray(view))
    for arr in (view, fortran):
        s = _numpy_scene(arr)
        np.testing.assert_array_equal(s.volume, ref.volume)
        assert s.sha256 == ref.sha256  # of the values in C order, whatever the strides
    s = _numpy_scene(reversed_x)
    np.testing.assert_array_equal(s.volume, np.ascontiguousarray(reversed_x))


def test_numpy_scene_equals_the_scene_file(demo):
    """The demo's own samples, TF and camera from Python give the scene file's render."""
    j = demo.json
    s = dvrx.Scene(volume=demo.volume, tf=j["transfer_function"], camera=j["camera"],
                   size=demo.size, threshold=demo.threshold)
    a = dvrx.render(demo, "ray-face-data")
    b = dvrx.render(s, "ray-face-data")
    for name in a.layers:
        assert np.array_equal(a.layers[name], b.layers[name]), name
    assert s.json["volume"]["source"] == "numpy"
    assert s.json["volume"]["sha256"] == s.sha256


def test_spacing_origin_and_presets(field):
    s = _numpy_scene(field.astype(np.float32), spacing=(0.5, 1, 2), origin=5, tf="grey-ramp")
    assert s.spacing == (0.5, 1.0, 2.0) and s.origin == (5.0, 5.0, 5.0)
    assert s.json["transfer_function"]["preset"] == "grey-ramp"
    assert "range" in s.json["transfer_function"]  # the array's value range, written down


@pytest.mark.parametrize(
    "kwargs, field_name",
    [
        (dict(volume=np.zeros((4, 4))), "volume"),
        (dict(volume=np.zeros((4, 4, 1))), "volume"),
        (dict(volume=np.zeros((4, 4, 4), dtype=np.int32)), "volume.dtype"),
        (dict(volume=np.zeros((4, 4, 4)), spacing=(1, 0, 1)), "spacing[1]"),
        (dict(volume=np.zeros((4, 4, 4)), size=(0, 4)), "image.width"),
        (dict(volume=np.zeros((4, 4, 4)), threshold=2), "threshold"),
        (dict(volume=np.zeros((4, 4, 4)), tf=[[1, 1, 1, 1, 1], [0, 1, 1, 1, 1]]),
         "transfer_function.points"),
        (dict(volume=np.zeros((4, 4, 4)), camera={"azimut": 3}), "camera.azimut"),
    ],
)
def test_numpy_scene_errors_name_the_field(kwargs, field_name):
    with pytest.raises(dvrx.InputError) as e:
        dvrx.Scene(**kwargs)
    assert e.value.field.startswith(field_name), str(e.value)
    assert str(e.value)  # one line
    assert "\n" not in str(e.value)


def test_nan_needs_nan_as():
    v = np.ones((3, 3, 3), dtype=np.float32)
    v[1, 2, 0] = np.nan
    with pytest.raises(dvrx.InputError, match="NaN|nan|finite"):
        dvrx.Scene(volume=v, tf="grey-ramp")
    s = dvrx.Scene(volume=v, tf="grey-ramp", nan_as=0.5)
    assert s.volume[1, 2, 0] == 0.5
