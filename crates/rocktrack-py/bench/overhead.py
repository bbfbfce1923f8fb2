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

Instruction counts (the comparable figure on a shared host): run ``--calls PIPELINE N KIND``
under callgrind for N = 1 and N = 6 and divide the differences by 5, so that start-up, imports
and the pipeline's construction cancel::

    for n in 1 6; do RAYON_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file=cg.$n \
        target/py-venv/bin/python crates/rocktrack-py/bench/overhead.py --calls saliency $n rgb8; done
    callgrind_annotate --inclusive=yes cg.6 | grep -E "PROGRAM TOTALS|Pipeline::detect "   # and cg.1

``PROGRAM TOTALS`` per call is the whole ``rocktrack.detect`` call (Python layer, array
conversion, detection, output columns); ``Pipeline::detect`` per call is the Rust detector on
the same frame as planes (what the CLI's ``detect`` timing measures).

Measured on the 2-core AVX2 development host (no AVX-512), release builds, host loaded
(load 6-11 from other builds; wall clock is unreliable there, instruction counts are not),
one synthetic LAB frame 640×480, ``threads=1``, per call:

==========  ===================  =====================  ==========
pipeline    ``Pipeline::detect``  ``rocktrack.detect``   overhead
==========  ===================  =====================  ==========
saliency    9.79 M               10.56 M                +7.8 %
shape       12.53 M              13.47 M                +7.5 %
fused       70.34 M              72.62 M                +3.2 %
saliency,   5.88 M               6.15 M                 +4.6 %
grey uint8
saliency,   9.80 M               11.51 M                +17.4 %
RGB uint16
==========  ===================  =====================  ==========

(The inputs are uint8 RGB unless named; repeated runs differ by about 0.1 M.) Nearly all of
the overhead is the H×W×3 → three f32 planes conversion (``rocktrack_kernels::interleaved``:
0.83 M for a 640×480 uint8 frame when run alone; the CLI does this work while decoding,
outside its detect timing); the Python layer and the output columns add about 0.1 M. Before
the kernel it was 4.3-5.1 M (+43-52 %: three zero-filled planes and a scalar loop). uint16
RGB stays above 10 %: its kernel needs two registers, two shuffles and a division per plane
and step.

evaluate, 10⁴ frames × 20 objects, 3 alternating rounds (medians), the same loaded host:
py-motmetrics 114.9 s (16.3 s on a quiet host); rocktrack from files 3.70 s (31×) and from
arrays 3.13 s (37×) with every family and AP, 2.47 s and 2.71 s without AP (46×, 42×): the
file path is now within the noise of the array path (it was 0.51 s against 0.30 s, quiet:
MOT parsing was 5.6 k instructions a line, now 3.2 k, and the two files are parsed in
parallel without the GIL). The ≥ 50× of the issue was not reached under this load; MOTA and
IDF1 agree to the printed digits.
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


def bench_eval(n_frames, n_objects, rounds):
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
        # The two input paths alternate, round by round, so that load changes hit both alike.
        cases = {
            "files, all families + AP": lambda: rocktrack.evaluate(gt_file, pred_file, 0.5, "motmetrics"),
            "arrays, all families + AP": lambda: rocktrack.evaluate(gt, pred, 0.5, "motmetrics"),
            "files, no AP": lambda: rocktrack.evaluate(gt_file, pred_file, 0.5, "motmetrics", ap=False),
            "arrays, no AP": lambda: rocktrack.evaluate(gt, pred, 0.5, "motmetrics", ap=False),
        }
        runs = {label: [] for label in cases}
        for _ in range(rounds):
            for label, run in cases.items():
                t = time.perf_counter()
                r = run()
                runs[label].append(time.perf_counter() - t)
    print(f"  py-motmetrics {t_mm:8.2f} s (MOTA {summary['mota'].iloc[0]:.6f}, IDF1 {summary['idf1'].iloc[0]:.6f})")
    for label, times in runs.items():
        s = statistics.median(times)
        print(f"  rocktrack ({label}) {s:8.3f} s (median of {rounds})  -> {t_mm / s:6.1f}x faster")
    print(f"  rocktrack MOTA {r['clear']['mota']:.6f}, IDF1 {r['identity']['idf1']:.6f}")


def calls(pipeline, n, kind):
    """``n`` calls of ``rocktrack.detect`` on one synthetic LAB frame (after one warm-up call
    that builds the pipeline): the program to run under callgrind (see the module docs)."""
    image, _ = rocktrack.synth("lab", frames=1, seed=1).frame(0)
    if kind == "grey8":
        image = np.ascontiguousarray(image[:, :, 1])
    elif kind == "rgb16":
        image = image.astype(np.uint16) * 257
    rocktrack.detect(image, pipeline, threads=1)
    for _ in range(n):
        rocktrack.detect(image, pipeline, threads=1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer frames (a smoke run)")
    ap.add_argument(
        "--calls",
        nargs=3,
        metavar=("PIPELINE", "N", "KIND"),
        help="only run N detect calls (KIND rgb8, grey8 or rgb16), for callgrind",
    )
    ap.add_argument("--only", choices=("detect", "evaluate"), help="run one of the two benchmarks")
    args = ap.parse_args()
    if args.calls:
        pipeline, n, kind = args.calls
        calls(pipeline, int(n), kind)
        return
    if args.only != "evaluate":
        bench_detect(8 if args.quick else 20, 1 if args.quick else 3)
    if args.only != "detect":
        bench_eval(1000 if args.quick else 10_000, 20, 1 if args.quick else 3)


if __name__ == "__main__":
    main()
