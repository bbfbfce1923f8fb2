"""rocktrack: detect and track rocks in planetary-rover camera sequences.

A Python front for the rocktrack Rust crates (Shaukat et al., ASTRA 2013): the paper's
saliency pipeline (Itti-Koch-Niebur saliency, Otsu ROIs, nearest-centroid tracking) and shape
pipeline (two-tail percentile blobs, Suzuki-Abe contours, Hu moments, I1 matching), rocktrack's
learned ``fused`` detector, the paper's N-MODA/MOTA with CLEAR MOT, IDF1 and HOTA, OpenCV-exact
contours and moments, and the built-in synthetic sequences. numpy arrays in, numpy arrays out.

Every function runs the same Rust code as the ``rocktrack`` command line, so results are
identical to the CLI's on the same input; computation releases the GIL, and ``threads=``
sets the worker count (results never depend on it).

Quick tour::

    import rocktrack
    seq = rocktrack.synth("lab", frames=30, seed=1)         # (image, gt) pairs
    frames, gt = zip(*seq)
    tracks = list(rocktrack.track(frames, pipeline="saliency"))
    report = rocktrack.evaluate(gt, tracks, iou=0.2)
    print(report["paper"]["n_moda"], report["hota"]["hota"])

Errors are ``ValueError`` (bad arguments, unreadable files), ``FileNotFoundError`` and
``rocktrack.ConfigError`` (a ``ValueError``: unknown config keys, wrong types, values out of
range), with the CLI's one-line messages. A ``RuntimeError`` is a bug in rocktrack.
"""

from __future__ import annotations

import json
import os
from collections import OrderedDict

import numpy as np

from . import _rocktrack as _rt
from ._rocktrack import (
    ConfigError,
    Pipeline,
    SynthSequence,
    contours,
    hu_moments,
    match_shapes,
    moments,
    read_image,
)

__version__ = _rt.__version__

__all__ = [
    "ConfigError",
    "Detections",
    "Pipeline",
    "SynthSequence",
    "TrackRun",
    "Tracker",
    "contours",
    "detect",
    "evaluate",
    "hu_moments",
    "match_shapes",
    "moments",
    "read_image",
    "read_mot",
    "saliency_maps",
    "synth",
    "track",
    "write_mot",
]

_COLUMNS = ("bbox", "centroid", "area", "confidence", "track_id", "hu")


class Detections:
    """The detections of one frame, as numpy columns.

    Attributes:
        bbox: ``(N, 4)`` float64, ``x, y, w, h`` in pixels (top-left corner, half-open box).
        centroid: ``(N, 2)`` float64, ``x, y``: the mean pixel-centre coordinate of the
            object's pixels (pixel ``(x, y)`` has its centre at ``(x, y)``).
        area: ``(N,)`` float64, pixels.
        confidence: ``(N,)`` float64 in [0, 1] (1 for the paper's detectors).
        track_id: ``(N,)`` int64, -1 until a tracker sets it.
        hu: ``(N, 7)`` float64 Hu invariants (shape and fused detectors), or None.
        image_shape: ``(height, width)`` of the frame, when known.
        frame: 1-based frame number in a tracked sequence, or None.
        ranked: every scored detection best first (the fused detector's NMS survivors,
            including those below ``min_confidence``), or None.
        decision: the frame's decision value, e.g. ``{"kind": "otsu", "level": 97}``.

    ``len(dets)``, ``dets[i]`` (a dict), iteration over dicts and :meth:`to_list` work as
    expected; :meth:`to_mot` gives MOTChallenge rows.
    """

    __slots__ = _COLUMNS + ("image_shape", "frame", "ranked", "decision")

    def __init__(
        self,
        bbox,
        centroid=None,
        area=None,
        confidence=None,
        track_id=None,
        hu=None,
        *,
        image_shape=None,
        frame=None,
        ranked=None,
        decision=None,
    ):
        bbox = np.ascontiguousarray(bbox, dtype=np.float64).reshape(-1, 4)
        n = len(bbox)
        self.bbox = bbox
        self.centroid = (
            bbox[:, :2] + bbox[:, 2:] / 2.0
            if centroid is None
            else np.ascontiguousarray(centroid, dtype=np.float64).reshape(n, 2)
        )
        self.area = (
            bbox[:, 2] * bbox[:, 3]
            if area is None
            else np.ascontiguousarray(area, dtype=np.float64).reshape(n)
        )
        self.confidence = (
            np.ones(n) if confidence is None else np.ascontiguousarray(confidence, dtype=np.float64).reshape(n)
        )
        self.track_id = (
            np.full(n, -1, dtype=np.int64)
            if track_id is None
            else np.ascontiguousarray(track_id, dtype=np.int64).reshape(n)
        )
        self.hu = None if hu is None else np.ascontiguousarray(hu, dtype=np.float64).reshape(n, 7)
        self.image_shape = None if image_shape is None else tuple(int(v) for v in image_shape)
        self.frame = frame
        self.ranked = ranked
        self.decision = decision

    @classmethod
    def _from_native(cls, d, frame=None):
        # The native layer hands over columns of the right dtype and shape (contiguous,
        # owned arrays), so they are taken as they are, without the checks of __init__.
        self = cls.__new__(cls)
        self.bbox = d["bbox"]
        self.centroid = d["centroid"]
        self.area = d["area"]
        self.confidence = d["confidence"]
        self.track_id = d["track_id"]
        self.hu = d["hu"]
        self.image_shape = d.get("image_shape")
        self.frame = frame
        ranked = d.get("ranked")
        self.ranked = None if ranked is None else cls._from_native(ranked, frame)
        self.decision = d.get("decision")
        return self

    def _native(self):
        return {k: getattr(self, k) for k in _COLUMNS}

    def __len__(self):
        return len(self.bbox)

    def __getitem__(self, i):
        n = len(self)
        if not -n <= i < n:
            raise IndexError(f"detection index {i} out of range ({n} detections)")
        x, y, w, h = (float(v) for v in self.bbox[i])
        row = {
            "x": x,
            "y": y,
            "w": w,
            "h": h,
            "cx": float(self.centroid[i, 0]),
            "cy": float(self.centroid[i, 1]),
            "area": float(self.area[i]),
            "confidence": float(self.confidence[i]),
            "track_id": int(self.track_id[i]),
        }
        if self.hu is not None and not np.isnan(self.hu[i]).any():
            row["hu"] = [float(v) for v in self.hu[i]]
        else:
            row["hu"] = None
        return row

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    def to_list(self):
        """The detections as a list of dicts (``x, y, w, h, cx, cy, area, confidence,
        track_id, hu``), the fields of ``rocktrack detect -o out.jsonl``."""
        return list(self)

    def to_mot(self, frame=None):
        """MOTChallenge rows ``(N, 7)``: ``frame, id, x, y, w, h, conf`` (``frame`` defaults
        to :attr:`frame`)."""
        frame = self.frame if frame is None else frame
        if frame is None:
            raise ValueError("to_mot: no frame number (pass frame=)")
        rows = np.empty((len(self), 7))
        rows[:, 0] = frame
        rows[:, 1] = self.track_id
        rows[:, 2:6] = self.bbox
        rows[:, 6] = self.confidence
        return rows

    def __repr__(self):
        where = "" if self.frame is None else f", frame={self.frame}"
        return f"Detections(n={len(self)}{where})"


# A few validated pipelines, keyed by their arguments: building one validates the config
# and precomputes filters, so repeated `detect` calls on the same settings reuse it.
_PIPELINES: OrderedDict = OrderedDict()
_PIPELINE_CACHE_SIZE = 8


def _pipeline_key(pipeline, config, overrides):
    if config is None and not overrides:
        return (pipeline, None, None)  # the common call: no JSON to build
    if isinstance(config, (str, os.PathLike)):
        path = os.fspath(config)
        stamp = os.stat(path).st_mtime_ns if os.path.exists(path) else None
        cfg_key = ("path", os.path.abspath(path), stamp)
    else:
        cfg_key = ("dict", json.dumps(config, sort_keys=True))
    return (pipeline, cfg_key, json.dumps(list(overrides.items())))


def _pipeline(pipeline, config, overrides):
    try:
        key = _pipeline_key(pipeline, config, overrides)
    except (TypeError, ValueError):
        return Pipeline(pipeline, config, **overrides)
    p = _PIPELINES.get(key)
    if p is None:
        p = Pipeline(pipeline, config, **overrides)
        _PIPELINES[key] = p
        while len(_PIPELINES) > _PIPELINE_CACHE_SIZE:
            _PIPELINES.popitem(last=False)
    else:
        _PIPELINES.move_to_end(key)
    return p


def _as_array(image):
    if isinstance(image, np.ndarray):
        return image
    return np.asarray(image)


def detect(image, pipeline=None, config=None, *, threads=None, **overrides):
    """Detects rocks in one image.

    Args:
        image: a numpy array, H×W (grey) or H×W×3 / H×W×4 (RGB, RGBA; alpha ignored), of
            uint8, uint16 (divided by 257, as a 16-bit file is decoded), float32/float64
            (values in [0, 255]) or bool; any strides.
        pipeline: "saliency" (paper pipeline A), "shape" (pipeline B) or "fused"; default
            the config's ``detector`` (saliency).
        config: a dict or a TOML file path with the keys of configs/README.md
            (``{"detector": "shape", "shape": {"tail": 0.025}}``).
        threads: worker threads (default: all cores); results do not depend on it.
        **overrides: dotted keys applied after ``config``, like the CLI's ``--set``:
            ``detect(img, "shape", **{"shape.tail": 0.025})``.

    Returns:
        Detections without track ids, with ``ranked`` and ``decision`` filled in.

    Raises:
        ConfigError: unknown key, wrong type or out-of-range value.
        ValueError: an image of the wrong dtype, shape or with non-finite values.
    """
    p = _pipeline(pipeline, config, overrides)
    return Detections._from_native(p.detect(_as_array(image), threads))


def saliency_maps(image, config=None, *, feature_maps=False, threads=None, **params):
    """The Itti-Koch-Niebur maps of one image (spec §1), as ``rocktrack saliency`` draws them.

    Args:
        image: as for :func:`detect`.
        config: a pipeline config (dict or TOML path) whose ``saliency`` table is used.
        feature_maps: also return the 42 raw centre-surround feature maps.
        threads: worker threads.
        **params: saliency keys (``map_level=2``, ``**{"roi.closing_size": 19}``); a key
            starting with ``saliency.`` is taken as given.

    Returns:
        A dict: ``S`` (saliency map at the map level), ``intensity``, ``colour`` (None for
        grey input) and ``orientation`` conspicuity maps (float32), ``map_level``,
        ``level_dims``, ``feature_maps`` (None, or a list of dicts ``kind, c, s, theta_deg,
        map``), ``otsu_level``, ``roi_mask`` (bool, frame size) and ``rois`` (Detections).
    """
    out = _rt.saliency_maps(_as_array(image), config, feature_maps, threads, **params)
    out["rois"] = Detections._from_native(out["rois"])
    return out


class Tracker:
    """A streaming tracker: the paper's nearest-centroid tracker (eq. 4) or its Hu-shape
    tracker (§3.2).

    Args:
        kind: "centroid" or "shape".
        frame_width: width of the frames in pixels, which scales the default gate (5 % of the
            width); default: taken from the first detections' ``image_shape``.
        **params: the keys of ``[pipeline.centroid_tracker]`` or
            ``[pipeline.shape_tracker]`` (configs/README.md), e.g.
            ``Tracker("centroid", gate={"kind": "pixels", "value": 40.0}, max_missed=2)``.

    ``update`` hands back the same detections, in the same order, with ``track_id`` set. Ids
    start at 0 and are never reused.
    """

    def __init__(self, kind="centroid", *, frame_width=None, **params):
        self._native = _rt.Tracker(kind, frame_width, **params)

    @property
    def kind(self):
        """"centroid" or "shape"."""
        return self._native.kind

    def update(self, detections):
        """Tracks one frame's :class:`Detections`; returns them with ``track_id`` set."""
        if not isinstance(detections, Detections):
            raise TypeError(f"update: expected Detections, found {type(detections).__name__}")
        width = None if detections.image_shape is None else detections.image_shape[1]
        out = Detections._from_native(self._native.update(detections._native(), width))
        out.image_shape = detections.image_shape
        out.frame = detections.frame
        out.ranked = detections.ranked
        out.decision = detections.decision
        return out

    def reset(self):
        """Forgets every track (new ids keep counting up)."""
        self._native.reset()

    def __repr__(self):
        return f"Tracker(kind={self.kind!r})"


class TrackRun:
    """Detection and tracking over a sequence, one :class:`Detections` per frame (with
    ``frame`` and ``track_id`` set), computed lazily in batches. ``len()`` is the number of
    frames when known, so ``tqdm(rocktrack.track(...))`` shows progress.
    """

    def __init__(self, frames, pipeline=None, config=None, *, threads=None, batch_size=None, max_pixels=None, **overrides):
        self._pipeline = _pipeline(pipeline, config, overrides)
        if isinstance(frames, (str, os.PathLike)):
            frames = [os.fspath(p) for p in _rt.input_frames(os.fspath(frames))]
        self._frames = frames
        self._threads = threads
        self._max_pixels = max_pixels
        if batch_size is None:
            batch_size = max(8, 4 * (threads or os.cpu_count() or 1))
        if batch_size < 1:
            raise ValueError("batch_size must be at least 1")
        self._batch_size = batch_size

    def __len__(self):
        return len(self._frames)

    def __iter__(self):
        seq = self._pipeline.sequence()
        batch = []
        frame = 0
        for item in self._frames:
            batch.append(item if isinstance(item, (str, os.PathLike)) else _as_array(item))
            if len(batch) == self._batch_size:
                for d in seq.push(batch, self._threads, self._max_pixels):
                    frame += 1
                    yield Detections._from_native(d, frame)
                batch = []
        if batch:
            for d in seq.push(batch, self._threads, self._max_pixels):
                frame += 1
                yield Detections._from_native(d, frame)


def track(frames, pipeline=None, config=None, *, threads=None, batch_size=None, max_pixels=None, **overrides):
    """Detects and tracks rocks through a sequence, as ``rocktrack track`` does.

    Args:
        frames: an iterable of images (numpy arrays, one size) or image paths, or a path: an
            image, a folder of frames (natural order) or a MOTChallenge sequence folder.
        pipeline, config, threads, **overrides: as for :func:`detect`; the tracker is the
            config's (``tracker = "auto"``: centroid for saliency and fused, shape for shape).
        batch_size: frames detected in parallel per batch (default ``max(8, 4·threads)``).
        max_pixels: pixel limit per decoded file (decompression-bomb guard).

    Returns:
        A :class:`TrackRun`: iterate it for one :class:`Detections` per frame.
    """
    return TrackRun(
        frames, pipeline, config, threads=threads, batch_size=batch_size, max_pixels=max_pixels, **overrides
    )


_DF_COLUMNS = {
    "frame": ("frame", "frameid", "frame_id"),
    "id": ("id", "track_id", "trackid", "object_id"),
    "x": ("x", "bb_left", "left"),
    "y": ("y", "bb_top", "top"),
    "w": ("w", "width", "bb_width"),
    "h": ("h", "height", "bb_height"),
    "conf": ("conf", "confidence", "score"),
}


def _rows_from_dataframe(df, name):
    if any(n is not None for n in getattr(df.index, "names", [None])):
        df = df.reset_index()
    lower = {str(c).lower(): c for c in df.columns}
    cols = []
    for key, names in _DF_COLUMNS.items():
        found = next((lower[n] for n in names if n in lower), None)
        if found is None:
            if key == "conf":
                continue
            raise ValueError(
                f"{name}: the DataFrame has no {key!r} column (accepted names: {', '.join(names)}; "
                f"found {list(df.columns)})"
            )
        cols.append(found)
    return np.ascontiguousarray(df[cols].to_numpy(dtype=np.float64))


def _rows(x, name):
    """MOT rows or a path from any accepted label input."""
    if isinstance(x, (str, os.PathLike)):
        return os.fspath(x)
    if hasattr(x, "columns") and hasattr(x, "to_numpy"):
        return _rows_from_dataframe(x, name)
    if isinstance(x, Detections):
        x = [x]
    if isinstance(x, np.ndarray):
        return np.ascontiguousarray(x, dtype=np.float64)
    items = list(x)
    if items and all(isinstance(d, Detections) for d in items):
        blocks = []
        for k, d in enumerate(items):
            if len(d) and (d.track_id < 0).any():
                raise ValueError(
                    f"{name}: frame {d.frame or k + 1} has untracked detections (track_id -1); "
                    "track them first (rocktrack.track or rocktrack.Tracker)"
                )
            blocks.append(d.to_mot(d.frame or k + 1))
        return np.vstack(blocks) if blocks else np.empty((0, 7))
    arrays = [np.asarray(a, dtype=np.float64) for a in items]
    arrays = [a.reshape(-1, a.shape[-1]) if a.ndim else a for a in arrays]
    if not arrays:
        return np.empty((0, 7))
    widths = {a.shape[-1] for a in arrays if a.size}
    if len(widths) > 1:
        raise ValueError(f"{name}: rows of different widths {sorted(widths)}")
    width = widths.pop() if widths else 7
    return np.vstack([a.reshape(-1, width) for a in arrays])


def evaluate(gt, pred, iou=0.2, convention="trackeval", *, clear_iou=None, ap=True, details=False, threads=None, **options):
    """Scores tracker output against ground truth, as ``rocktrack eval --format json`` does.

    Args:
        gt, pred: MOTChallenge file paths, pandas DataFrames with MOT columns (``frame, id,
            x, y, w, h[, conf]``, or py-motmetrics' ``FrameId, Id, X, Y, Width, Height,
            Confidence``), ``(N, 6..10)`` arrays of MOT rows, lists of per-frame row arrays
            (what :func:`synth` yields as ``gt``), or lists of tracked :class:`Detections`
            (what :func:`track` yields; frame ``k`` is the k-th).
        iou: the paper's true-positive IoU threshold, also CLEAR MOT's and IDF1's unless
            ``clear_iou`` is given (the CLI's ``--iou``).
        convention: "trackeval" (default; the CLI's "paper"), or "motmetrics" for
            py-motmetrics' rules where the tools differ.
        ap: also compute COCO average precision at ``iou`` and 0.5 from ``pred``'s conf.
        details: keep the per-frame tables and raw precision-recall curves.
        threads: worker threads.
        **options: other ``[eval]`` keys of configs/README.md: ``matching``,
            ``normaliser``, ``switch_memory``, ``switch_cost``, ``iou_arithmetic`` (the
            config's ``iou``).

    Returns:
        A dict: ``paper`` (N-MODA, MOTA and the Table 1-2 columns), ``clear`` (CLEAR MOT),
        ``identity`` (IDF1, IDP, IDR), ``hota`` (HOTA, DetA, AssA, LocA, per-alpha values),
        ``ap`` (or None), ``config``, ``name``, ``n_gt_ids``, ``n_pred_ids``.
    """
    return _rt.evaluate(
        _rows(gt, "gt"), _rows(pred, "pred"), iou, convention, clear_iou, ap, details, threads, **options
    )


def read_mot(path, *, dataframe=False):
    """Reads a MOTChallenge text file: an ``(N, 7)`` float64 array ``frame, id, x, y, w, h,
    conf`` (frames ascending, rows in file order), or a pandas DataFrame with those columns."""
    rows = _rt.read_mot(os.fspath(path))
    if not dataframe:
        return rows
    import pandas as pd

    df = pd.DataFrame(rows, columns=["frame", "id", "x", "y", "w", "h", "conf"])
    return df.astype({"frame": np.int64, "id": np.int64})


def write_mot(path, rows):
    """Writes MOT rows (anything :func:`evaluate` accepts except a path) as a MOTChallenge
    text file ``frame,id,x,y,w,h,conf,-1,-1,-1``, atomically."""
    data = _rows(rows, "rows")
    if isinstance(data, str):
        raise ValueError("rows: expected rows, found a path")
    _rt.write_mot(os.fspath(path), data)


def synth(preset="lab", frames=None, seed=1, *, overrides=None):
    """A built-in synthetic sequence (the LAB, PANGU and SEEKER analogues), rendered lazily.

    Args:
        preset: "lab" (640×480, 230 frames), "pangu" (512×512, 111) or "seeker" (512×384, 54).
        frames: the first ``frames`` frames (default: all of the preset's).
        seed: the scene's seed; output is a pure function of (preset, overrides, seed).
        overrides: a dict merged over the preset's scene parameters (``rocktrack synth
            --params``).

    Returns:
        A :class:`SynthSequence`: ``len()`` frames; iterating yields ``(image, gt)`` with
        ``image`` an H×W×3 uint8 array (exactly the PNG ``rocktrack synth`` writes) and ``gt``
        a ``(K, 6)`` float64 array ``frame, id, x, y, w, h``.
    """
    return SynthSequence(preset, frames, seed, overrides)
