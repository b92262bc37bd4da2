"""Scene.load(stop="KIND:T"): the command line's --stop (SPEC §6, docs/conventions.md)."""

from __future__ import annotations

import pytest

import dvrx
from conftest import SCENES

ML = str(SCENES / "marschner-lobb.json")


def test_stop_intensity_changes_where_the_metrics_stop():
    opac = dvrx.Scene.load(ML, size=(24, 24), stop="opacity:0.2")
    inten = dvrx.Scene.load(ML, size=(24, 24), stop="intensity:0.2")
    assert "stop intensity:0.2" in repr(inten)
    a = dvrx.render(opac, "ray-face-data")
    b = dvrx.render(inten, "ray-face-data")
    assert (a.layers["A"] == b.layers["A"]).all()  # the image does not depend on the stop
    assert (a.layers["metrics.pdepth"] != b.layers["metrics.pdepth"]).any()
    # The reciprocal partner stops at the same depths.
    c = dvrx.render(inten, "proj-face-data")
    assert (b.layers["metrics.pdepth"] == c.layers["metrics.pdepth"]).all()
    assert (b.layers["metrics.reached"] == c.layers["metrics.reached"]).all()


@pytest.mark.parametrize("bad", ["intensity:-1", "nope:1", "intensity", 3])
def test_bad_stop_names_the_keyword(bad):
    with pytest.raises(dvrx.InputError) as e:
        dvrx.Scene.load(ML, stop=bad)
    assert "stop" in str(e.value)


def test_stop_and_threshold_together_are_refused():
    with pytest.raises(dvrx.InputError, match="not both"):
        dvrx.Scene.load(ML, stop="intensity:0.2", threshold=0.1)
