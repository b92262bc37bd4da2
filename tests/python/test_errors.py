"""Every SPEC §10 class of bad input raises dvrx.InputError with the CLI's one-line message."""

from __future__ import annotations

import gzip
import json

import pytest

import dvrx
from conftest import run_cli

TF = {"points": [[0, 0, 0, 0, 0], [255, 1, 1, 1, 0.5]]}


def scene(volume, **extra):
    d = {"volume": volume, "transfer_function": TF, "image": {"width": 8, "height": 8}}
    d.update(extra)
    return d


def raw_volume(tmp_path, nbytes, dims=(4, 4, 4), dtype="uint8", gz=False):
    data = bytes(range(256)) * (nbytes // 256 + 1)
    data = data[:nbytes]
    path = tmp_path / ("v.raw.gz" if gz else "v.raw")
    path.write_bytes(gzip.compress(data) if gz else data)
    return {"file": path.name, "dims": list(dims), "dtype": dtype}


def truncated_gzip(tmp_path):
    v = raw_volume(tmp_path, 64, gz=True)
    p = tmp_path / v["file"]
    p.write_bytes(p.read_bytes()[:20])
    return v


CASES = {
    "missing scene file": None,
    "missing volume file": lambda t: scene({"file": "nope.raw", "dims": [4, 4, 4],
                                            "dtype": "uint8"}),
    "truncated file": lambda t: scene(truncated_gzip(t)),
    "dims do not match the byte size": lambda t: scene(raw_volume(t, 60)),
    "overflowing dims": lambda t: scene({"generator": "sphere",
                                         "dims": [100000, 100000, 100000]}),
    "unknown dtype": lambda t: scene(dict(raw_volume(t, 64), dtype="int128")),
    "malformed JSON": "{\"volume\": {\"generator\": ",
    "unknown key": lambda t: scene({"generator": "sphere", "dims": [4, 4, 4]}, colour=1),
    "unsorted TF points": lambda t: dict(
        scene({"generator": "sphere", "dims": [4, 4, 4]}),
        transfer_function={"points": [[5, 1, 1, 1, 1], [1, 1, 1, 1, 1]]}),
    "negative TF points": lambda t: dict(
        scene({"generator": "sphere", "dims": [4, 4, 4]}),
        transfer_function={"points": [[0, 1, 1, 1, -1]]}),
    "degenerate camera": lambda t: scene({"generator": "sphere", "dims": [4, 4, 4]},
                                         camera={"eye": [0, 0, 5], "center": [0, 0, 0],
                                                 "up": [0, 0, 1]}),
    "zero image size": lambda t: scene({"generator": "sphere", "dims": [4, 4, 4]},
                                       image={"width": 0, "height": 8}),
    "threshold outside (0, 1]": lambda t: scene({"generator": "sphere", "dims": [4, 4, 4]},
                                                threshold=1.5),
}


@pytest.mark.parametrize("case", list(CASES))
def test_message_equals_the_cli(cli, tmp_path, case):
    make = CASES[case]
    path = tmp_path / "scene.json"
    if make is not None:
        content = make if isinstance(make, str) else json.dumps(make(tmp_path))
        path.write_text(content)
    out = tmp_path / "out.exr"
    p = run_cli("render", path, "--algo", "ray-face-data", "--quiet", "-o", out, check=False)
    assert p.returncode == 2, p.stderr
    assert not out.exists()
    cli_message = p.stderr.strip().splitlines()[-1]
    assert cli_message.startswith("dvrx: error: ")
    with pytest.raises(dvrx.InputError) as e:
        dvrx.Scene.load(str(path))
    assert str(e.value) == cli_message[len("dvrx: error: "):]
    assert isinstance(e.value, ValueError)
    err = e.value
    assert err.reason and err.file  # every scene error names its file
    parts = [x for x in (err.file, err.field, err.value) if x]
    assert all(x in str(err) for x in parts)


def test_option_errors_name_the_keyword(demo):
    cases = [
        (dict(algo="ray-nothing"), "algo", "unknown algorithm"),
        (dict(threshold=0), "threshold", "(0, 1]"),
        (dict(step=-1), "step", "> 0"),
        (dict(threads=-2), "threads", ">= 0"),
        (dict(metrics="ncells,colour"), "metrics", ""),
        (dict(traversal="zigzag"), "traversal", "cell-walk"),
        (dict(order="sideways"), "order", "front-to-back"),
        (dict(cancel=3), "cancel", "CancelToken"),
    ]
    for kwargs, field, reason in cases:
        with pytest.raises(dvrx.InputError) as e:
            dvrx.render(demo, **kwargs)
        assert e.value.field == field, (kwargs, str(e.value))
        assert reason in str(e.value)


def test_load_override_errors(tmp_path):
    from conftest import SCENES

    for kwargs, field in [(dict(size=(0, 3)), "size"), (dict(view=(1,)), "view"),
                          (dict(threshold=3), "threshold"), (dict(projection="fish"),
                                                             "projection")]:
        with pytest.raises(dvrx.InputError) as e:
            dvrx.Scene.load(str(SCENES / "demo.json"), **kwargs)
        assert e.value.field == field


def test_unknown_keyword_is_a_type_error(demo):
    with pytest.raises(TypeError):
        dvrx.render(demo, "ray-exact", colour=1)
