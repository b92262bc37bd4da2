"""Type stubs of the compiled part of dvrx (python/*.cpp). Use the package `dvrx`."""

from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

version: str

Metrics = Union[str, Sequence[str]]
Progress = Union[None, bool, Callable[[int, int], Any]]
Vec3 = Union[float, Sequence[float]]

class InputError(ValueError):
    """Bad input (SPEC §10): str(e) is the CLI's one-line message."""

    file: str
    field: str
    value: str
    reason: str

class Cancelled(RuntimeError):
    """A render stopped by its dvrx.CancelToken."""

class CancelToken:
    def __init__(self) -> None: ...
    def cancel(self) -> None: ...
    def reset(self) -> None: ...
    @property
    def cancelled(self) -> bool: ...

class Scene:
    def __init__(
        self,
        *,
        volume: npt.NDArray[Any],
        spacing: Optional[Vec3] = None,
        origin: Optional[Vec3] = None,
        tf: Union[None, str, Dict[str, Any], Sequence[Sequence[float]], npt.NDArray[Any]] = None,
        camera: Optional[Dict[str, Any]] = None,
        size: Optional[Tuple[int, int]] = None,
        threshold: Optional[float] = None,
        step: Optional[float] = None,
        compare: Optional[Tuple[str, str]] = None,
        name: Optional[str] = None,
        nan_as: Optional[float] = None,
        max_voxels: Optional[int] = None,
    ) -> None: ...
    @staticmethod
    def load(
        path: str,
        *,
        size: Optional[Tuple[int, int]] = None,
        view: Optional[Sequence[float]] = None,
        threshold: Optional[float] = None,
        step: Optional[float] = None,
        projection: Optional[str] = None,
        nan_as: Optional[float] = None,
        max_voxels: Optional[int] = None,
        max_pixels: Optional[int] = None,
    ) -> Scene: ...
    @staticmethod
    def from_dict(
        scene: Dict[str, Any],
        path: str = "",
        *,
        size: Optional[Tuple[int, int]] = None,
        view: Optional[Sequence[float]] = None,
        threshold: Optional[float] = None,
        step: Optional[float] = None,
        projection: Optional[str] = None,
    ) -> Scene: ...
    @property
    def path(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def size(self) -> Tuple[int, int]: ...
    @property
    def dims(self) -> Tuple[int, int, int]: ...
    @property
    def spacing(self) -> Tuple[float, float, float]: ...
    @property
    def origin(self) -> Tuple[float, float, float]: ...
    @property
    def dtype(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def sha256(self) -> str: ...
    @property
    def threshold(self) -> float: ...
    @property
    def step(self) -> float: ...
    @property
    def compare(self) -> Tuple[str, str]: ...
    @property
    def value_range(self) -> Tuple[float, float]: ...
    @property
    def volume(self) -> npt.NDArray[np.float32]: ...
    @property
    def json(self) -> Dict[str, Any]: ...
    @property
    def load_seconds(self) -> float: ...

class Render:
    @property
    def algorithm(self) -> str: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def seconds(self) -> float: ...
    @property
    def stats(self) -> Dict[str, float]: ...
    @property
    def rgba(self) -> npt.NDArray[np.float32]: ...
    @property
    def layers(self) -> Dict[str, npt.NDArray[np.float32]]: ...
    @property
    def channels(self) -> List[str]: ...
    @property
    def attributes(self) -> Dict[str, str]: ...
    def save(self, path: str, *, preview: bool = False) -> None: ...

class Comparison:
    @property
    def a(self) -> str: ...
    @property
    def b(self) -> str: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def image_a(self) -> npt.NDArray[np.float32]: ...
    @property
    def image_b(self) -> npt.NDArray[np.float32]: ...
    @property
    def layers(self) -> Dict[str, npt.NDArray[np.float32]]: ...
    @property
    def summary(self) -> Dict[str, Dict[str, Any]]: ...
    @property
    def dataframe(self) -> Any: ...
    @property
    def verdict(self) -> str: ...
    @property
    def passed(self) -> bool: ...
    @property
    def notes(self) -> List[str]: ...
    @property
    def seconds(self) -> Dict[str, float]: ...
    @property
    def json(self) -> Dict[str, Any]: ...
    @property
    def attributes(self) -> Dict[str, str]: ...
    @property
    def pixel_probe(self) -> Optional[Dict[str, Any]]: ...
    @property
    def cell_probe(self) -> Optional[Dict[str, Any]]: ...
    def save(self, path: str) -> None: ...

class PairVerdict:
    @property
    def a(self) -> str: ...
    @property
    def b(self) -> str: ...
    @property
    def pair(self) -> str: ...
    @property
    def passed(self) -> bool: ...
    @property
    def compare_all(self) -> bool: ...
    @property
    def json(self) -> Dict[str, Any]: ...
    @property
    def comparison(self) -> Comparison: ...

def algorithms() -> List[Dict[str, Any]]: ...
def render(
    scene: Scene,
    algo: str = "ray-exact",
    metrics: Metrics = "all",
    threads: int = 0,
    *,
    threshold: Optional[float] = None,
    step: Optional[float] = None,
    early_exit: bool = True,
    empty_space_skipping: bool = True,
    full_stats: bool = False,
    traversal: str = "cell-walk",
    order: str = "front-to-back",
    progress: Progress = None,
    cancel: Optional[CancelToken] = None,
) -> Render: ...
def compare(
    scene: Scene,
    a: Optional[str] = None,
    b: Optional[str] = None,
    *,
    metrics: Metrics = "all",
    threads: int = 0,
    threshold: Optional[float] = None,
    step: Optional[float] = None,
    early_exit: bool = True,
    empty_space_skipping: bool = True,
    similarity: bool = True,
    agreement: bool = True,
    reference: bool = False,
    fail: float = 1e-6,
    fail_relative: float = 0.0,
    fail_percent: float = 0.0,
    hardfail: float = 0.0,
    max_segments: int = ...,
    probe_pixel: Union[None, bool, Tuple[int, int]] = None,
    probe_cell: Union[None, int, Tuple[int, int, int]] = None,
    progress: Progress = None,
    cancel: Optional[CancelToken] = None,
) -> Comparison: ...
def ssim(
    a: npt.ArrayLike,
    b: npt.ArrayLike,
    *,
    background: Tuple[float, float, float] = (0.0, 0.0, 0.0),
    threads: int = 0,
) -> Tuple[float, npt.NDArray[np.float32]]: ...
def flip(
    reference: npt.ArrayLike,
    test: npt.ArrayLike,
    *,
    background: Tuple[float, float, float] = (0.0, 0.0, 0.0),
    pixels_per_degree: float = 67.0,
    threads: int = 0,
) -> Tuple[float, npt.NDArray[np.float32]]: ...
class Judgement:
    """An outside image judged against dvrx's reference (dvrx.judge, SPEC §11)."""

    @property
    def verdict(self) -> str: ...
    @property
    def passed(self) -> bool: ...
    @property
    def summary(self) -> str: ...
    @property
    def rms(self) -> float: ...
    @property
    def ssim(self) -> float: ...
    @property
    def flip(self) -> float: ...
    @property
    def residual_rms(self) -> float: ...
    @property
    def conventions(self) -> Dict[str, Any]: ...
    @property
    def json(self) -> Dict[str, Any]: ...
    @property
    def layers(self) -> Dict[str, npt.NDArray[np.float32]]: ...

def riemann_sum(scene: Scene, step: float, *, threads: int = 0) -> npt.NDArray[np.float32]: ...
def judge(
    scene: Scene,
    image: Union[str, npt.ArrayLike],
    reference: str = "ray-exact",
    *,
    fit: bool = True,
    linear: bool = False,
    srgb: bool = False,
    straight_alpha: bool = False,
    background: Optional[Tuple[float, float, float]] = None,
    layer: str = "",
    ppd: float = 67.0,
    fail_rms: Optional[float] = None,
    fail_flip: Optional[float] = None,
    fail_max: Optional[float] = None,
    fail_residual: Optional[float] = None,
    fail_percent: Optional[float] = None,
    fail: float = 1e-6,
    worst: int = 10,
    metrics: Metrics = "all",
    threads: int = 0,
    threshold: Optional[float] = None,
    step: Optional[float] = None,
    progress: Progress = None,
    cancel: Optional[CancelToken] = None,
) -> Judgement: ...
def _crossval(scene: Scene, pair: Optional[str] = None, **kwargs: Any) -> List[PairVerdict]: ...
def _probe_pixel(
    scene: Scene, a: Optional[str], b: Optional[str], x: int, y: int, **kwargs: Any
) -> Dict[str, Any]: ...
def _probe_cell(
    scene: Scene, a: Optional[str], b: Optional[str], cell: Any, **kwargs: Any
) -> Dict[str, Any]: ...
def _read_exr(
    path: str,
) -> Tuple[int, int, Dict[str, npt.NDArray[np.float32]], Dict[str, str]]: ...
