"""Overhead of the Python layer (a timing script, not a test).

1. ``rocktrack.detect`` on a 640×480 frame against the Rust detector itself: the release
   ``rocktrack`` binary's own per-frame ``detect`` timing (``--timings``, which excludes
   decoding) on the same frames, both on one thread. The Python figure includes the array
   conversion, the call, and building the ``Detections`` columns.
2. ``rocktrack.evaluate`` against py-motmetrics on 10⁴ frames × 20 objects (CLEAR MOT and
   IDF1 at IoU 0.5 for both; rocktrack also computes the paper metrics, HOTA and AP unless
   ``ap=False``).

Build both in release first (from the repository root)::

    cargo build --release -p rocktrack-cli
    target/py-venv/bin/maturin develop --release -m crates/rocktrack-py/Cargo.toml
    target/py-venv/bin/python crates/rocktrack-py/bench/overhead.py [--quick]

Measured on the 2-core AVX2 development host, release builds, while other builds kept the
load average at 5-6 (so wall-clock numbers are noisy; the instruction counts are not):

* detect, callgrind (one LAB frame, ``threads=1``): ``Pipeline::detect`` runs 10.8 M
  (saliency), 13.2 M (shape) and 70.5 M (fused) instructions in both the CLI and Python; the
  Python call adds 2.5 M around it (the H×W×3 uint8 → three f32 planes conversion, which the
  CLI does while decoding, and the call itself): +23 %, +19 %, +3.5 %. Wall clock (this
  script, medians, loaded host): saliency 1.25 → 3.77 ms, shape 3.67 → 4.86 ms, fused
  10.5 → 13.5 ms.
* evaluate, 10⁴ frames × 20 objects: py-motmetrics 16.3 s; rocktrack 0.30 s from arrays with
  every family and AP (54×), 0.51 s from files (32×), 0.40 s from files without AP (41×);
  MOTA and IDF1 agree to the printed digits.

To count instructions rather than time them::

    valgrind --tool=callgrind target/release/rocktrack --threads 1 detect --pipeline shape one/ -o o.txt
    valgrind --tool=callgrind python -c "import rocktrack as r; r.detect(r.read_image('one/000001.png'), 'shape', threads=1)"
    callgrind_annotate --inclusive=yes callgrind.out.<pid> | grep -E "Pipeline::detect |cfunction_with_keywords|read_image"
"""

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import rocktrack

ROOT = Path(__file__).resolve().parents[3]


def cli_path():
    env = os.environ.get("ROCKTRACK_BIN")
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    path = Path(env) if env else target / "release" / "rocktrack"
    if not path.exists():
        sys.exit(f"{path} not found: cargo build --release -p rocktrack-cli (or set ROCKTRACK_BIN)")
    return path


def cli_detect_median_ms(cli, folder, pipeline):
    with tempfile.TemporaryDirectory() as d:
        out = subprocess.run(
            [str(cli), "--quiet", "--threads", "1", "--timings", "detect", "--pipeline", pipeline, str(folder), "-o", f"{d}/o.txt"],
            check=True,
            capture_output=True,
            text=True,
        ).stderr
    m = re.search(r"^detect\s+\d+\s+([0-9.]+)", out, flags=re.M)
    if m is None:
        sys.exit(f"no detect timing in:\n{out}")
    return float(m.group(1))


def python_detect_median_ms(frames, pipeline):
    rocktrack.detect(frames[0], pipeline, threads=1)  # build and cache the pipeline
    times = []
    for f in frames:
        t = time.perf_counter()
        rocktrack.detect(f, pipeline, threads=1)
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


def bench_detect(n_frames, rounds):
    cli = cli_path()
    with tempfile.TemporaryDirectory() as d:
        folder = Path(d) / "lab"
        subprocess.run([str(cli), "--quiet", "synth", "--preset", "lab", "--frames", str(n_frames), "-o", str(folder)], check=True)
        frames = [rocktrack.read_image(p) for p in sorted((folder / "img1").glob("*.png"))]
        print(f"detect on {len(frames)} LAB frames 640x480, one thread, {rounds} alternating rounds (median ms/frame)")
        for pipeline in ("saliency", "shape", "fused"):
            rust, py = [], []
            for _ in range(rounds):
                rust.append(cli_detect_median_ms(cli, folder, pipeline))
                py.append(python_detect_median_ms(frames, pipeline))
            r, p = statistics.median(rust), statistics.median(py)
            print(f"  {pipeline:9s} rust {r:8.3f}  python {p:8.3f}  overhead {100 * (p / r - 1):+6.1f} %")


def sequence(n_frames, n_objects, seed=0):
    rng = np.random.default_rng(seed)
    start = rng.uniform(0, 1800, size=(n_objects, 2))
    vel = rng.uniform(-1, 1, size=(n_objects, 2))
    size = rng.uniform(20, 80, size=(n_objects, 2))
    f = np.repeat(np.arange(1, n_frames + 1), n_objects)
    k = np.tile(np.arange(n_objects), n_frames)
    xy = start[k] + vel[k] * f[:, None]
    gt = np.column_stack([f, k + 1, xy, size[k], np.ones(len(f))])
    keep = rng.random(len(f)) > 0.05
    pred = gt[keep].copy()
    pred[:, 2:4] += rng.normal(0, 3, (len(pred), 2))
    pred[:, 1] += 1000 * (pred[:, 0] > n_frames // 2) * (pred[:, 1] % 5 == 0)  # some new ids
    pred[:, 6] = rng.uniform(0.2, 1, len(pred))
    return np.round(gt, 2), np.round(pred, 2)


def bench_eval(n_frames, n_objects):
    if not hasattr(np, "asfarray"):  # py-motmetrics 1.4.0 still calls it; NumPy 2.0 removed it
        np.asfarray = lambda a, dtype=np.float64: np.asarray(a, dtype=dtype)
    import motmetrics as mm

    gt, pred = sequence(n_frames, n_objects)
    with tempfile.TemporaryDirectory() as d:
        gt_file, pred_file = Path(d) / "gt.txt", Path(d) / "pred.txt"
        rocktrack.write_mot(gt_file, gt)
        rocktrack.write_mot(pred_file, pred)
        print(f"evaluate on {n_frames} frames x {n_objects} objects ({len(gt)} GT, {len(pred)} predicted boxes), IoU 0.5")
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            g = mm.io.loadtxt(str(gt_file), fmt="mot15-2D", min_confidence=-1)
            p = mm.io.loadtxt(str(pred_file), fmt="mot15-2D", min_confidence=-1)
            acc = mm.utils.compare_to_groundtruth(g, p, "iou", distth=0.5)
            summary = mm.metrics.create().compute(acc, metrics=mm.metrics.motchallenge_metrics, name="s")
        t_mm = time.perf_counter() - t
        runs = {}
        for label, kwargs in (("files, all families + AP", {}), ("files, no AP", {"ap": False})):
            t = time.perf_counter()
            r = rocktrack.evaluate(gt_file, pred_file, 0.5, "motmetrics", **kwargs)
            runs[label] = time.perf_counter() - t
        t = time.perf_counter()
        rocktrack.evaluate(gt, pred, 0.5, "motmetrics")
        runs["arrays, all families + AP"] = time.perf_counter() - t
    print(f"  py-motmetrics {t_mm:8.2f} s (MOTA {summary['mota'].iloc[0]:.6f}, IDF1 {summary['idf1'].iloc[0]:.6f})")
    for label, s in runs.items():
        print(f"  rocktrack ({label}) {s:8.3f} s  -> {t_mm / s:6.1f}x faster")
    print(f"  rocktrack MOTA {r['clear']['mota']:.6f}, IDF1 {r['identity']['idf1']:.6f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer frames (a smoke run)")
    args = ap.parse_args()
    bench_detect(8 if args.quick else 20, 1 if args.quick else 3)
    bench_eval(1000 if args.quick else 10_000, 20)


if __name__ == "__main__":
    main()
