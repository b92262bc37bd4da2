"""Type stubs of the package dvrx (docs/python.md)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._dvrx import CancelToken as CancelToken
from ._dvrx import Cancelled as Cancelled
from ._dvrx import Comparison as Comparison
from ._dvrx import InputError as InputError
from ._dvrx import PairVerdict as PairVerdict
from ._dvrx import Render as Render
from ._dvrx import Scene as Scene
from ._dvrx import algorithms as algorithms
from ._dvrx import compare as compare
from ._dvrx import flip as flip
from ._dvrx import judge as judge
from ._dvrx import riemann_sum as riemann_sum
from ._dvrx import Judgement as Judgement
from ._dvrx import render as render
from ._dvrx import ssim as ssim
from ._dvrx import version as version
from ._dvrx import Metrics, Progress

__version__: str
SEGMENT_DTYPE: np.dtype[Any]

class CrossvalResult(List[PairVerdict]):
    @property
    def passed(self) -> bool: ...

def crossval(
    scene: Scene,
    pair: Optional[str] = None,
    *,
    a: Optional[str] = None,
    b: Optional[str] = None,
    threads: int = 0,
    metrics: Metrics = "none",
    threshold: Optional[float] = None,
    step: Optional[float] = None,
    rgba_tolerance: float = 1e-5,
    depth_tolerance: float = 1e-6,
    empty_skip: bool = False,
    max_segments: int = ...,
    probe_worst: bool = False,
    progress: Progress = None,
    cancel: Optional[CancelToken] = None,
) -> CrossvalResult: ...

class PixelProbe:
    pixel: Tuple[int, int]
    a: str
    b: str
    segments_a: List[Dict[str, Any]]
    segments_b: List[Dict[str, Any]]
    identical: bool
    same_cells: bool
    max_difference: Optional[float]
    json: Dict[str, Any]
    def to_numpy(self, which: str = "a") -> npt.NDArray[np.void]: ...

def probe_pixel(
    scene: Scene,
    a: Optional[str] = None,
    b: Optional[str] = None,
    x: int = 0,
    y: int = 0,
    *,
    threads: int = 0,
    metrics: Metrics = "none",
    threshold: Optional[float] = None,
    step: Optional[float] = None,
    early_exit: bool = True,
    empty_space_skipping: bool = True,
    tolerance: float = 1e-9,
    progress: Progress = None,
    cancel: Optional[CancelToken] = None,
) -> PixelProbe: ...

class CellProbe:
    cell: Tuple[int, int, int]
    cell_id: int
    a: str
    b: str
    layers: Dict[str, npt.NDArray[np.float32]]
    sum_w_a: float
    sum_w_b: float

def probe_cell(
    scene: Scene,
    a: Optional[str] = None,
    b: Optional[str] = None,
    cell: Union[int, Tuple[int, int, int]] = (0, 0, 0),
    *,
    threads: int = 0,
    metrics: Metrics = "none",
    threshold: Optional[float] = None,
    step: Optional[float] = None,
    early_exit: bool = True,
    empty_space_skipping: bool = True,
    progress: Progress = None,
    cancel: Optional[CancelToken] = None,
) -> CellProbe: ...

class ExrImage(Dict[str, npt.NDArray[np.float32]]):
    attributes: Dict[str, str]
    width: int
    height: int
    path: str
    def rgba(self, prefix: str = "") -> npt.NDArray[np.float32]: ...

def read_exr(path: str) -> ExrImage: ...
