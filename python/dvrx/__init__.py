"""dvrx: data-level comparison of direct volume rendering algorithms, from Python.

The typed library API of the dvrx command (docs/python.md) with numpy arrays in and out::

    import dvrx
    scene = dvrx.Scene.load("scenes/demo.json", size=(128, 128))
    r = dvrx.render(scene, "ray-face-data")
    r.rgba.shape, r.layers["metrics.ncells"].max()
    c = dvrx.compare(scene, "proj-gouraud", "ray-face-data")
    c.verdict, c.summary["diff.A"]["rms"]

Renders release the GIL, honour ``threads`` and stop on Ctrl-C (KeyboardInterrupt) or a
:class:`CancelToken`; bad input raises :class:`InputError` with the command line's one-line
message. ``dvrx.judge(scene, image)`` judges an outside renderer's image against the exact
reference (SPEC §11, docs/judge.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from ._dvrx import (  # noqa: F401  (re-exported)
    CancelToken,
    Cancelled,
    Comparison,
    InputError,
    Judgement,
    PairVerdict,
    Render,
    Scene,
    algorithms,
    compare,
    flip,
    judge,
    render,
    riemann_sum,
    ssim,
    version,
)
from . import _dvrx

__version__ = version
__all__ = [
    "CancelToken",
    "Cancelled",
    "CellProbe",
    "Comparison",
    "CrossvalResult",
    "ExrImage",
    "InputError",
    "Judgement",
    "PairVerdict",
    "PixelProbe",
    "Render",
    "Scene",
    "algorithms",
    "compare",
    "crossval",
    "flip",
    "judge",
    "probe_cell",
    "probe_pixel",
    "read_exr",
    "render",
    "riemann_sum",
    "ssim",
    "version",
]

# --- dvrx.Comparison.dataframe ------------------------------------------------------------


def _summary_dataframe(self: Comparison):
    """The per-layer summary as a pandas DataFrame (one row per layer); needs pandas."""
    try:
        import pandas as pd
    except ImportError as e:  # pragma: no cover - depends on the machine
        raise ImportError(
            "Comparison.dataframe needs pandas (apt install python3-pandas); "
            "Comparison.summary holds the same numbers as a dict"
        ) from e
    rows = [dict(layer=name, **values) for name, values in self.summary.items()]
    return pd.DataFrame(rows).set_index("layer")


Comparison.dataframe = property(_summary_dataframe)  # type: ignore[attr-defined]

# --- dvrx.crossval --------------------------------------------------------------------------


class CrossvalResult(List[PairVerdict]):
    """The pairs dvrx.crossval checked, in catalogue order; ``passed`` when every pair agrees."""

    @property
    def passed(self) -> bool:
        return all(p.passed for p in self)

    def __repr__(self) -> str:
        pairs = ", ".join(f"{p.pair}: {'agree' if p.passed else 'DISAGREE'}" for p in self)
        return f"<dvrx.CrossvalResult {'pass' if self.passed else 'fail'} [{pairs}]>"


def crossval(
    scene: Scene,
    pair: Optional[str] = None,
    *,
    a: Optional[str] = None,
    b: Optional[str] = None,
    threads: int = 0,
    metrics: Union[str, Sequence[str]] = "none",
    threshold: Optional[float] = None,
    step: Optional[float] = None,
    rgba_tolerance: float = 1e-5,
    depth_tolerance: float = 1e-6,
    empty_skip: bool = False,
    max_segments: int = 1 << 24,
    probe_worst: bool = False,
    progress: Any = None,
    cancel: Optional[CancelToken] = None,
) -> CrossvalResult:
    """Cross-validate the reciprocal pairs of SPEC §4 on `scene`, as ``dvrx crossval`` does.

    pair: one pair (``"face-data"``, ``"face-color"``, ``"regular-color"`` or a member's name;
    default: every pair); a=, b=: an explicit pair instead. rgba_tolerance, depth_tolerance,
    empty_skip, max_segments: as the command's options; probe_worst: keep both segment lists
    of a failing pair's worst pixel (``p.comparison.pixel_probe``).
    """
    return CrossvalResult(
        _dvrx._crossval(
            scene, pair, a=a, b=b, threads=threads, metrics=metrics, threshold=threshold,
            step=step, rgba_tolerance=rgba_tolerance, depth_tolerance=depth_tolerance,
            empty_skip=empty_skip, max_segments=max_segments, probe_worst=probe_worst,
            progress=progress, cancel=cancel,
        )
    )


# --- dvrx.probe_pixel, dvrx.probe_cell ------------------------------------------------------

#: The fields of one segment row (dvrx probe --json) in PixelProbe.to_numpy's structured array.
SEGMENT_DTYPE = np.dtype(
    [
        ("cell", np.int64), ("i", np.int32), ("j", np.int32), ("k", np.int32),
        ("t_in", np.float64), ("t_out", np.float64), ("s_in", np.float64),
        ("s_out", np.float64), ("alpha", np.float64), ("color", np.float64, (3,)),
        ("w", np.float64), ("A", np.float64), ("C", np.float64, (3,)),
    ]
)


@dataclass
class PixelProbe:
    """Both algorithms' segment lists at one pixel (SPEC §6 pixel probe), front to back.

    ``segments_a``/``segments_b`` are lists of dicts with the keys of ``dvrx probe --json``
    (cell, i, j, k, t_in, t_out, s_in, s_out, alpha, color, w, A, C); ``to_numpy("a")`` gives
    the same as a structured array (SEGMENT_DTYPE).
    """

    pixel: Tuple[int, int]
    a: str
    b: str
    segments_a: List[Dict[str, Any]]
    segments_b: List[Dict[str, Any]]
    identical: bool
    same_cells: bool
    max_difference: Optional[float]  # None when the cell lists differ
    json: Dict[str, Any] = field(repr=False)

    def to_numpy(self, which: str = "a") -> np.ndarray:
        """One algorithm's segments ("a" or "b") as a structured array of SEGMENT_DTYPE."""
        if which not in ("a", "b"):
            raise ValueError(f"which must be 'a' or 'b', not {which!r}")
        rows = self.segments_a if which == "a" else self.segments_b
        out = np.zeros(len(rows), dtype=SEGMENT_DTYPE)
        for n, row in enumerate(rows):
            for name in SEGMENT_DTYPE.names:
                out[n][name] = row[name]
        return out


def probe_pixel(
    scene: Scene,
    a: Optional[str] = None,
    b: Optional[str] = None,
    x: int = 0,
    y: int = 0,
    *,
    threads: int = 0,
    metrics: Union[str, Sequence[str]] = "none",
    threshold: Optional[float] = None,
    step: Optional[float] = None,
    early_exit: bool = True,
    empty_space_skipping: bool = True,
    tolerance: float = 1e-9,
    progress: Any = None,
    cancel: Optional[CancelToken] = None,
) -> PixelProbe:
    """Both segment lists of pixel (x, y) (y = 0 the top row), as ``dvrx probe --pixel x,y``.

    a, b default to the scene's pair. ``identical``: same cells and every value within
    `tolerance`. The whole image is rendered (threads= applies; 1 for a replay).
    """
    j = _dvrx._probe_pixel(
        scene, a, b, x, y, threads=threads, metrics=metrics, threshold=threshold, step=step,
        early_exit=early_exit, empty_space_skipping=empty_space_skipping, tolerance=tolerance,
        progress=progress, cancel=cancel,
    )
    algos = j["algorithms"]
    return PixelProbe(
        pixel=(int(j["pixel"][0]), int(j["pixel"][1])),
        a=algos[0]["name"],
        b=algos[1]["name"],
        segments_a=algos[0]["segments"],
        segments_b=algos[1]["segments"],
        identical=bool(j["identical"]),
        same_cells=bool(j["same_cells"]),
        max_difference=None if j["max_difference"] is None else float(j["max_difference"]),
        json=j,
    )


@dataclass
class CellProbe:
    """One cell's contribution w = T_before·alpha_k to every pixel, per algorithm (SPEC §6).

    ``layers`` holds "a.w", "b.w" and "diff.w" (a − b) as float32 (height, width) arrays, the
    layers of ``dvrx probe --cell i,j,k -o OUT.exr``.
    """

    cell: Tuple[int, int, int]
    cell_id: int
    a: str
    b: str
    layers: Dict[str, np.ndarray] = field(repr=False)
    sum_w_a: float
    sum_w_b: float


def probe_cell(
    scene: Scene,
    a: Optional[str] = None,
    b: Optional[str] = None,
    cell: Union[int, Tuple[int, int, int]] = (0, 0, 0),
    *,
    threads: int = 0,
    metrics: Union[str, Sequence[str]] = "none",
    threshold: Optional[float] = None,
    step: Optional[float] = None,
    early_exit: bool = True,
    empty_space_skipping: bool = True,
    progress: Any = None,
    cancel: Optional[CancelToken] = None,
) -> CellProbe:
    """The data probe of cell (i, j, k) (or a cell id), as ``dvrx probe --cell i,j,k``."""
    d = _dvrx._probe_cell(
        scene, a, b, cell, threads=threads, metrics=metrics, threshold=threshold, step=step,
        early_exit=early_exit, empty_space_skipping=empty_space_skipping, progress=progress,
        cancel=cancel,
    )
    return CellProbe(**d)


# --- dvrx.read_exr --------------------------------------------------------------------------


class ExrImage(Dict[str, np.ndarray]):
    """Every channel of an EXR file by name (float32 (height, width) arrays), with the header's
    attributes (``attributes``: name → text; numbers as text) and the size."""

    def __init__(self, layers: Dict[str, np.ndarray], attributes: Dict[str, str],
                 width: int, height: int, path: str) -> None:
        super().__init__(layers)
        self.attributes = attributes
        self.width = width
        self.height = height
        self.path = path

    def rgba(self, prefix: str = "") -> np.ndarray:
        """(height, width, 4) float32 of prefix+R, G, B, A (missing channels are 0)."""
        out = np.zeros((self.height, self.width, 4), dtype=np.float32)
        for c, name in enumerate("RGBA"):
            if prefix + name in self:
                out[..., c] = self[prefix + name]
        return out

    def __repr__(self) -> str:
        return (f"<dvrx.ExrImage {self.path!r} {self.width}x{self.height}: "
                f"{len(self)} channels, {len(self.attributes)} attributes>")


def read_exr(path: str) -> ExrImage:
    """Read any OpenEXR file (dvrx's or another program's; the first part of a multi-part file):
    every channel as float32 (half and uint converted), and its string and number attributes."""
    width, height, layers, attributes = _dvrx._read_exr(str(path))
    return ExrImage(layers, attributes, width, height, str(path))
