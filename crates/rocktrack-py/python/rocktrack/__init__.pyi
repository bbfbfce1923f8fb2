"""Type stubs of the rocktrack package (see the docstrings in rocktrack/__init__.py)."""

from __future__ import annotations

import os
from typing import Any, Iterable, Iterator, Literal, Mapping, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
Image = npt.NDArray[Union[np.uint8, np.uint16, np.float32, np.float64, np.bool_]]
Config = Union[PathLike, Mapping[str, Any], None]
PipelineName = Literal["saliency", "shape", "fused"]
Labels = Union[PathLike, npt.NDArray[np.float64], Sequence[npt.NDArray[np.float64]], Sequence["Detections"], Any]

class ConfigError(ValueError):
    """A configuration that does not parse or holds an invalid value."""

class Detections:
    """The detections of one frame, as numpy columns."""

    bbox: npt.NDArray[np.float64]
    centroid: npt.NDArray[np.float64]
    area: npt.NDArray[np.float64]
    confidence: npt.NDArray[np.float64]
    track_id: npt.NDArray[np.int64]
    hu: npt.NDArray[np.float64] | None
    image_shape: tuple[int, int] | None
    frame: int | None
    ranked: Detections | None
    decision: dict[str, Any] | None
    def __init__(
        self,
        bbox: npt.ArrayLike,
        centroid: npt.ArrayLike | None = ...,
        area: npt.ArrayLike | None = ...,
        confidence: npt.ArrayLike | None = ...,
        track_id: npt.ArrayLike | None = ...,
        hu: npt.ArrayLike | None = ...,
        *,
        image_shape: tuple[int, int] | None = ...,
        frame: int | None = ...,
        ranked: Detections | None = ...,
        decision: dict[str, Any] | None = ...,
    ) -> None: ...
    def __len__(self) -> int: ...
    def __getitem__(self, i: int) -> dict[str, Any]: ...
    def __iter__(self) -> Iterator[dict[str, Any]]: ...
    def to_list(self) -> list[dict[str, Any]]: ...
    def to_mot(self, frame: int | None = ...) -> npt.NDArray[np.float64]: ...

class Pipeline:
    """A validated pipeline (detector and tracker), built once."""

    def __init__(self, pipeline: PipelineName | None = ..., config: Config = ..., **overrides: Any) -> None: ...
    @property
    def config(self) -> dict[str, Any]: ...
    @property
    def detector(self) -> PipelineName: ...
    def detect(self, image: Image, threads: int | None = ...) -> dict[str, Any]: ...
    def sequence(self) -> Any: ...

class Tracker:
    """A streaming centroid or Hu-shape tracker."""

    def __init__(self, kind: Literal["centroid", "shape"] = ..., *, frame_width: int | None = ..., **params: Any) -> None: ...
    @property
    def kind(self) -> Literal["centroid", "shape"]: ...
    def update(self, detections: Detections) -> Detections: ...
    def reset(self) -> None: ...

class TrackRun:
    """Per-frame tracked detections of a sequence, computed lazily in batches."""

    def __init__(
        self,
        frames: PathLike | Iterable[Image | PathLike],
        pipeline: PipelineName | None = ...,
        config: Config = ...,
        *,
        threads: int | None = ...,
        batch_size: int | None = ...,
        max_pixels: int | None = ...,
        **overrides: Any,
    ) -> None: ...
    def __len__(self) -> int: ...
    def __iter__(self) -> Iterator[Detections]: ...

class SynthSequence:
    """A seeded synthetic sequence of (image, gt) pairs."""

    def __init__(
        self, preset: str = ..., frames: int | None = ..., seed: int = ..., overrides: Mapping[str, Any] | None = ...
    ) -> None: ...
    def __len__(self) -> int: ...
    def __getitem__(self, idx: int) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float64]]: ...
    def __iter__(self) -> Iterator[tuple[npt.NDArray[np.uint8], npt.NDArray[np.float64]]]: ...
    def frame(self, idx: int) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.float64]]: ...
    @property
    def preset(self) -> str: ...
    @property
    def seed(self) -> int: ...

def read_image(path: PathLike, max_pixels: int | None = ...) -> npt.NDArray[Any]: ...
def detect(
    image: Image, pipeline: PipelineName | None = ..., config: Config = ..., *, threads: int | None = ..., **overrides: Any
) -> Detections: ...
def saliency_maps(
    image: Image, config: Config = ..., *, feature_maps: bool = ..., threads: int | None = ..., **params: Any
) -> dict[str, Any]: ...
def track(
    frames: PathLike | Iterable[Image | PathLike],
    pipeline: PipelineName | None = ...,
    config: Config = ...,
    *,
    threads: int | None = ...,
    batch_size: int | None = ...,
    max_pixels: int | None = ...,
    **overrides: Any,
) -> TrackRun: ...
def contours(
    mask: npt.ArrayLike, mode: str | int | None = ..., method: str | int | None = ...
) -> tuple[tuple[npt.NDArray[np.int32], ...], npt.NDArray[np.int32] | None]: ...
def moments(array: npt.ArrayLike) -> dict[str, float]: ...
def hu_moments(array: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
def match_shapes(a: npt.ArrayLike, b: npt.ArrayLike, method: str | int | None = ..., degenerate: str = ...) -> float: ...
def evaluate(
    gt: Labels,
    pred: Labels,
    iou: float = ...,
    convention: Literal["trackeval", "motmetrics", "paper"] = ...,
    *,
    clear_iou: float | None = ...,
    ap: bool = ...,
    details: bool = ...,
    threads: int | None = ...,
    **options: Any,
) -> dict[str, Any]: ...
def read_mot(path: PathLike, *, dataframe: bool = ...) -> Any: ...
def write_mot(path: PathLike, rows: Labels) -> None: ...
def synth(preset: str = ..., frames: int | None = ..., seed: int = ..., *, overrides: Mapping[str, Any] | None = ...) -> SynthSequence: ...
