"""Archive runs on a Dask cluster: the sequences of a manifest, one task each.

``track_archive`` is the Python twin of ``rocktrack track --manifest M ROOT -o OUT``: the
manifest comes from ``rocktrack manifest ROOT``, each sequence is tracked by
:func:`rocktrack.track` in a task of a ``dask.distributed`` client, and its predictions
``OUT/<id>.txt`` and record ``OUT/<id>.done`` are written exactly as the command line writes
them (same bytes, same records for the same resolved config, written through a scratch
folder and renamed into place). So a Dask run, a Slurm array and a plain CLI run share one
output folder: each skips what another finished, and ``rocktrack eval --manifest`` scores
the result. A task whose worker dies is run again by Dask (``retries`` more times after an
error); a rerun finds finished sequences and skips them.

Example::

    from dask.distributed import Client, LocalCluster
    import rocktrack.dask

    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        summary = rocktrack.dask.track_archive(
            "manifest.jsonl", client, "out", pipeline="saliency", root="archive", gt="archive"
        )
    print(summary[["id", "frames", "detections", "tracks", "seconds", "hota"]])

``dask[distributed]`` and ``pandas`` are needed only for this module.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np

import rocktrack
from rocktrack import _rocktrack as _rt

__all__ = ["track_archive", "track_sequence"]

_METRICS = (
    ("n_moda", ("paper", "n_moda")),
    ("mota", ("clear", "mota")),
    ("idf1", ("identity", "idf1")),
    ("hota", ("hota", "hota")),
)


def track_sequence(root, manifest, line, entry, out_dir, pipeline=None, config=None, *, threads=1, gt=None, before=None, overrides=None):
    """Runs one manifest entry (what each task of :func:`track_archive` does).

    Args:
        root: the archive root.
        manifest: the manifest's path (named in errors with ``line``).
        line: the entry's line in the manifest.
        entry: the entry's JSON line.
        out_dir: the output folder.
        pipeline, config, overrides: as for :func:`rocktrack.track`.
        threads: worker threads for this sequence.
        gt: ground-truth root: score ``gt/<id>/gt/gt.txt`` where it exists.
        before: called with the sequence id before anything is done (logging, fault
            injection in tests).

    Returns:
        A dict: ``id``, ``frames``, ``detections``, ``tracks``, ``seconds`` (of this task),
        ``skipped`` (already finished), and the metrics ``n_moda``, ``mota``, ``idf1``,
        ``hota`` (``None`` without ground truth).
    """
    start = time.perf_counter()
    overrides = dict(overrides or {})
    e = json.loads(entry)
    if before is not None:
        before(e["id"])
    p = rocktrack.Pipeline(pipeline, config, **overrides)
    record = _rt._archive_record(entry, p, True)
    predictions, _ = _rt._archive_outputs(os.fspath(out_dir), entry)
    skipped = _rt._archive_finished(os.fspath(out_dir), entry, record)
    if skipped:
        rows = rocktrack.read_mot(predictions)
    else:
        frames = [os.fspath(f) for f in _rt._archive_frames(os.fspath(root), entry, os.fspath(manifest), line)]
        blocks = [d.to_mot(k + 1) for k, d in enumerate(rocktrack.track(frames, pipeline, config, threads=threads, **overrides))]
        rows = np.vstack(blocks) if blocks else np.empty((0, 7))
        _rt._archive_write(os.fspath(out_dir), entry, rows, record)
    out = {
        "id": e["id"],
        "frames": e["frames"],
        "detections": int(len(rows)),
        "tracks": int(len(np.unique(rows[:, 1][rows[:, 1] >= 0]))) if len(rows) else 0,
        "skipped": bool(skipped),
    }
    gt_file = os.path.join(os.fspath(gt), e["id"], "gt", "gt.txt") if gt is not None else None
    report = rocktrack.evaluate(gt_file, predictions, ap=False) if gt_file and os.path.isfile(gt_file) else None
    for name, (family, key) in _METRICS:
        out[name] = report[family][key] if report is not None else None
    out["seconds"] = time.perf_counter() - start
    return out


def track_archive(manifest, client, out_dir, pipeline=None, config=None, *, root, gt=None, retries=3, threads=1, before=None, **overrides):
    """Tracks every sequence of a manifest on a Dask cluster, one task per sequence.

    Args:
        manifest: a manifest written by ``rocktrack manifest ROOT`` (checked here: a
            malformed line or repeated id is a ``ValueError`` before any task starts).
        client: a ``dask.distributed.Client``.
        out_dir: the output folder (created), shared by the workers: ``OUT/<id>.txt`` and
            ``OUT/<id>.done`` per sequence, as ``rocktrack track --manifest`` writes them.
        pipeline, config, **overrides: the detector and its settings, as for
            :func:`rocktrack.track` (checked here before any task starts).
        root: the archive root the manifest was made from (as the workers see it).
        gt: ground-truth root (usually ``root``): sequences with ``<id>/gt/gt.txt`` get
            metrics.
        retries: how many more times Dask runs a task that raised (a task whose worker died
            is rescheduled by Dask itself, up to its ``allowed-failures``).
        threads: worker threads per task (results never depend on it).
        before: passed to :func:`track_sequence`.

    Returns:
        A pandas DataFrame, one row per sequence in manifest order: ``id``, ``frames``,
        ``detections``, ``tracks``, ``seconds``, ``skipped``, ``n_moda``, ``mota``, ``idf1``,
        ``hota``. Raises the first failed task's error (its sequence's message).
    """
    import pandas as pd

    entries = _rt._archive_entries(os.fspath(manifest))
    rocktrack.Pipeline(pipeline, config, **overrides)  # a bad config fails here, not in every task
    os.makedirs(out_dir, exist_ok=True)
    futures = [
        client.submit(
            track_sequence,
            os.fspath(root),
            os.fspath(manifest),
            line,
            entry,
            os.fspath(out_dir),
            pipeline,
            config,
            threads=threads,
            gt=None if gt is None else os.fspath(gt),
            before=before,
            overrides=overrides,
            retries=retries,
            pure=False,
        )
        for line, entry in entries
    ]
    rows = client.gather(futures)
    columns = ["id", "frames", "detections", "tracks", "seconds", "skipped"] + [m for m, _ in _METRICS]
    return pd.DataFrame(rows, columns=columns)
