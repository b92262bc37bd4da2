"""Fixtures of the Python module's tests (docs/python.md, scripts/test-python.sh).

The module under test is the one on PYTHONPATH (scripts/test-python.sh sets BUILD/python); the
dvrx command of the same build (BUILD/dvrx) is the reference for the EXR and message tests.
"""

from __future__ import annotations

import os
import pathlib
import subprocess
from typing import List

import pytest

import dvrx

ROOT = pathlib.Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"


def _build_dir() -> pathlib.Path:
    env = os.environ.get("DVRX_BUILD_DIR")
    if env:
        return pathlib.Path(env).resolve()
    # BUILD/python/dvrx/__init__.py → BUILD
    return pathlib.Path(dvrx.__file__).resolve().parents[2]


BUILD = _build_dir()
CLI = BUILD / "dvrx"


@pytest.fixture(scope="session")
def cli() -> pathlib.Path:
    if not CLI.exists():
        pytest.skip(f"the dvrx command is not built at {CLI}")
    return CLI


def run_cli(*args: object, check: bool = True) -> subprocess.CompletedProcess:
    """Run the dvrx command of this build; returns the finished process (text output)."""
    cmd: List[str] = [str(CLI)] + [str(a) for a in args]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if check and p.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} exited {p.returncode}:\n{p.stderr}")
    return p


@pytest.fixture(scope="session")
def demo() -> dvrx.Scene:
    """The demo scene (64³ orbital) at a small image size: quick renders."""
    return dvrx.Scene.load(str(SCENES / "demo.json"), size=(40, 32))


@pytest.fixture(scope="session")
def tiny() -> dvrx.Scene:
    """A 12³ generated volume at 24×24: for the many-render tests."""
    return dvrx.Scene.from_dict(
        {
            "volume": {"generator": "sphere", "dims": [12, 12, 12], "params": {"radius": 5}},
            "transfer_function": {"points": [[0, 1, 1, 1, 0.5], [8, 0.2, 0.4, 1, 0.0]]},
            "camera": {"azimuth": 30, "elevation": 20},
            "image": {"width": 24, "height": 24},
        }
    )


@pytest.fixture(scope="session")
def long_scene() -> dvrx.Scene:
    """A render of several seconds on one thread (ray-exact at 512²): for cancellation."""
    return dvrx.Scene.load(str(SCENES / "demo.json"), size=(512, 512))
