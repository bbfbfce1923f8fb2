"""Evaluation: equal to `rocktrack eval --format json`, to py-motmetrics and to TrackEval on a
generated sequence; every input form; MOT files; errors."""

import json
import math
import warnings

import numpy as np
import pandas as pd
import pytest

import rocktrack
from conftest import import_motmetrics


def generated_sequence(seed=7, n_frames=40, n_objects=6):
    """Ground truth of objects drifting across a 640×480 frame, and a tracker output with
    jitter, misses, false positives, an id swap and a fragmented track."""
    rng = np.random.default_rng(seed)
    start = rng.uniform([20, 20], [560, 400], size=(n_objects, 2))
    vel = rng.uniform(-3, 3, size=(n_objects, 2))
    size = rng.uniform(15, 60, size=(n_objects, 2))
    gt, pred = [], []
    for f in range(1, n_frames + 1):
        for k in range(n_objects):
            if (k + f) % 11 == 0:
                continue  # the object is not annotated in this frame
            x, y = start[k] + vel[k] * f
            w, h = size[k]
            gt.append([f, k + 1, round(x, 2), round(y, 2), round(w, 2), round(h, 2), 1])
            if rng.random() < 0.1:
                continue  # missed
            tid = 100 + k
            if k in (0, 1) and f > n_frames // 2:
                tid = 100 + (1 - k)  # ids 0 and 1 swap half-way
            if k == 2 and f > 25:
                tid = 300  # fragmented: a new id for the same object
            jx, jy, jw, jh = rng.normal(0, 2.5, 4)
            pred.append([f, tid, round(x + jx, 2), round(y + jy, 2), round(w + jw, 2), round(h + jh, 2), round(rng.uniform(0.3, 1), 3)])
        for j in range(rng.integers(0, 3)):
            pred.append([f, 500 + j, *np.round(rng.uniform([0, 0, 10, 10], [600, 440, 40, 40]), 2), 0.2])
    return np.array(gt, float), np.array(pred, float)


def write(path, rows):
    rocktrack.write_mot(path, rows)
    return path


def normalise(v):
    """JSON's view of a value: tuples are lists, non-finite floats null."""
    if isinstance(v, dict):
        return {k: normalise(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [normalise(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    gt, pred = generated_sequence()
    d = tmp_path_factory.mktemp("eval")
    return gt, pred, write(d / "gt.txt", gt), write(d / "pred.txt", pred)


@pytest.mark.parametrize("convention, cli_name", [("trackeval", "trackeval"), ("motmetrics", "motmetrics")])
@pytest.mark.parametrize("iou", [0.2, 0.5])
def test_evaluate_equals_cli(cli, files, convention, cli_name, iou):
    gt, pred, gt_file, pred_file = files
    # The CLI's CLEAR/IDF1 threshold is --clear-iou (default 0.5); evaluate()'s follows iou.
    out = cli("eval", "--gt", gt_file, "--pred", pred_file, "--iou", iou, "--clear-iou", iou, "--convention", cli_name, "--format", "json").stdout
    theirs = json.loads(out)
    ours = rocktrack.evaluate(gt_file, pred_file, iou, convention, details=True)
    seq = dict(theirs["sequences"][0])
    for key in ("paper", "clear", "identity", "hota", "name", "n_gt_ids", "n_pred_ids"):
        assert normalise(ours[key]) == seq[key], key
    assert normalise(ours["config"]) == theirs["config"]
    assert normalise(ours["ap"]["per_iou"]) == theirs["ap"]["sequences"][0]["per_iou"]
    assert normalise(ours["ap"]["params"]) == theirs["ap"]["params"]
    # Arrays, DataFrames and lists of per-frame blocks give the same numbers as the files.
    lean = rocktrack.evaluate(gt_file, pred_file, iou, convention)
    assert "per_frame" not in lean["paper"] and "curve" not in lean["ap"]["per_iou"][0]
    df = pd.DataFrame(pred, columns=["frame", "id", "x", "y", "w", "h", "conf"])
    blocks = [gt[gt[:, 0] == f] for f in np.unique(gt[:, 0])]
    for g, p in ((gt, pred), (blocks, df)):
        other = rocktrack.evaluate(g, p, iou, convention)
        for key in ("paper", "clear", "identity", "hota"):
            assert normalise(other[key]) == normalise(lean[key]), key


def motmetrics_summary(gt_file, pred_file, iou):
    mm = import_motmetrics()

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gt = mm.io.loadtxt(str(gt_file), fmt="mot15-2D", min_confidence=-1)
        ts = mm.io.loadtxt(str(pred_file), fmt="mot15-2D", min_confidence=-1)
        acc = mm.utils.compare_to_groundtruth(gt, ts, "iou", distth=1 - iou)
        mh = mm.metrics.create()
        s = mh.compute(
            acc,
            metrics=[
                "num_frames", "num_matches", "num_switches", "num_false_positives", "num_misses",
                "num_detections", "num_objects", "mostly_tracked", "partially_tracked",
                "mostly_lost", "num_fragmentations", "motp", "mota", "precision", "recall",
                "idtp", "idfp", "idfn", "idf1", "idp", "idr",
            ],
            name="s",
        )
    return {k: float(s[k].iloc[0]) for k in s.columns}


@pytest.mark.parametrize("iou", [0.3, 0.5])
def test_evaluate_equals_py_motmetrics(files, iou):
    _, _, gt_file, pred_file = files
    mm = motmetrics_summary(gt_file, pred_file, iou)
    r = rocktrack.evaluate(gt_file, pred_file, iou, "motmetrics")
    c, i = r["clear"], r["identity"]
    pairs = {
        "num_frames": c["n_frames"], "num_matches": c["matches"], "num_switches": c["idsw"],
        "num_false_positives": c["fp"], "num_misses": c["fn"], "num_detections": c["tp"],
        "num_objects": c["n_gt"], "mostly_tracked": c["mt"], "partially_tracked": c["pt"],
        "mostly_lost": c["ml"], "num_fragmentations": c["frag"], "motp": c["motp_distance"],
        "mota": c["mota"], "precision": c["precision"], "recall": c["recall"],
        "idtp": i["idtp"], "idfp": i["idfp"], "idfn": i["idfn"], "idf1": i["idf1"],
        "idp": i["idp"], "idr": i["idr"],
    }
    assert c["idsw"] > 0 and c["fp"] > 0 and c["fn"] > 0  # the sequence exercises every term
    for k, ours in pairs.items():
        assert ours == pytest.approx(mm[k], rel=1e-12, abs=1e-12), k


def trackeval_results(gt, pred, iou):
    import contextlib
    import io

    with contextlib.redirect_stdout(io.StringIO()):
        import trackeval
        from trackeval.datasets._base_dataset import _BaseDataset

    frames = np.unique(np.concatenate([gt[:, 0], pred[:, 0]]))
    gt_ids = {v: k for k, v in enumerate(np.unique(gt[:, 1]))}
    tr_ids = {v: k for k, v in enumerate(np.unique(pred[:, 1]))}
    data = {"num_timesteps": len(frames), "gt_ids": [], "tracker_ids": [], "similarity_scores": []}
    for f in frames:
        g, p = gt[gt[:, 0] == f], pred[pred[:, 0] == f]
        data["gt_ids"].append(np.array([gt_ids[v] for v in g[:, 1]], int))
        data["tracker_ids"].append(np.array([tr_ids[v] for v in p[:, 1]], int))
        data["similarity_scores"].append(_BaseDataset._calculate_box_ious(g[:, 2:6], p[:, 2:6], box_format="xywh"))
    data.update(num_gt_ids=len(gt_ids), num_tracker_ids=len(tr_ids), num_gt_dets=len(gt), num_tracker_dets=len(pred))
    with contextlib.redirect_stdout(io.StringIO()):
        clear = trackeval.metrics.CLEAR({"THRESHOLD": iou, "PRINT_CONFIG": False}).eval_sequence(data)
        ident = trackeval.metrics.Identity({"THRESHOLD": iou, "PRINT_CONFIG": False}).eval_sequence(data)
        hota = trackeval.metrics.HOTA().eval_sequence(data)
    return clear, ident, hota


@pytest.mark.parametrize("iou", [0.3, 0.5])
def test_evaluate_equals_trackeval(files, iou):
    gt, pred, gt_file, pred_file = files
    clear, ident, hota = trackeval_results(gt, pred, iou)
    r = rocktrack.evaluate(gt_file, pred_file, iou, "trackeval")
    c, i, h = r["clear"], r["identity"], r["hota"]
    exact = {
        "CLR_TP": c["tp"], "CLR_FN": c["fn"], "CLR_FP": c["fp"], "IDSW": c["idsw"],
        "MT": c["mt"], "PT": c["pt"], "ML": c["ml"], "Frag": c["frag"],
        "IDTP": i["idtp"], "IDFN": i["idfn"], "IDFP": i["idfp"],
    }
    for k, ours in exact.items():
        theirs = clear.get(k, ident.get(k))
        assert ours == theirs, k
    for k, ours in {"MOTA": c["mota"], "MOTP": c["motp"], "MODA": c["moda"], "MOTAL": c["motal"], "sMOTA": c["smota"]}.items():
        assert ours == pytest.approx(clear[k], rel=1e-12, abs=1e-12), k
    for k, ours in {"IDF1": i["idf1"], "IDP": i["idp"], "IDR": i["idr"]}.items():
        assert ours == pytest.approx(ident[k], rel=1e-12, abs=1e-12), k
    for k, ours in {"HOTA": h["hota"], "DetA": h["det_a"], "AssA": h["ass_a"], "LocA": h["loc_a"]}.items():
        assert ours == pytest.approx(float(np.mean(hota[k])), rel=1e-10, abs=1e-12), k
    np.testing.assert_allclose(h["hota_per_alpha"], hota["HOTA"], rtol=1e-10, atol=1e-12)


def test_evaluate_tracked_detections_and_synth_gt(lab_frames):
    seq = rocktrack.synth("lab", frames=6, seed=3)
    gt = [g for _, g in seq]
    tracks = list(rocktrack.track(lab_frames, "fused"))
    r = rocktrack.evaluate(gt, tracks)
    p = r["paper"]
    assert p["n_frames"] == 6 and p["tp"] + p["misses"] == sum(len(g) for g in gt)
    assert p["tp"] + p["fp"] == sum(len(d) for d in tracks)
    assert r["ap"]["per_iou"][0]["iou"] == 0.2
    with pytest.raises(ValueError, match="untracked"):
        rocktrack.evaluate(gt, [rocktrack.detect(f, "shape") for f in lab_frames])


def test_mot_files_round_trip(files, tmp_path):
    gt, pred, gt_file, _ = files
    rows = rocktrack.read_mot(gt_file)
    assert rows.shape == (len(gt), 7)
    np.testing.assert_array_equal(rows, gt)
    df = rocktrack.read_mot(gt_file, dataframe=True)
    assert list(df.columns) == ["frame", "id", "x", "y", "w", "h", "conf"]
    assert df["frame"].dtype == np.int64
    rocktrack.write_mot(tmp_path / "again.txt", df)
    assert (tmp_path / "again.txt").read_text() == gt_file.read_text()
    rocktrack.write_mot(tmp_path / "six.txt", gt[:, :6])
    np.testing.assert_array_equal(rocktrack.read_mot(tmp_path / "six.txt"), gt)


def test_evaluation_errors(files, tmp_path):
    gt, pred, gt_file, pred_file = files
    bad = gt.copy()
    bad[3, 0] = 0
    with pytest.raises(ValueError, match="gt row 3: frame"):
        rocktrack.evaluate(bad, pred)
    bad = gt.copy()
    bad[2, 4] = -1
    with pytest.raises(ValueError, match="gt row 2: box"):
        rocktrack.evaluate(bad, pred)
    with pytest.raises(ValueError, match="appears twice"):
        rocktrack.evaluate(np.vstack([gt[:1], gt[:1]]), pred)
    with pytest.raises(ValueError, match="pred: expected an"):
        rocktrack.evaluate(gt, np.zeros((3, 4)))
    with pytest.raises(FileNotFoundError):
        rocktrack.evaluate(tmp_path / "nope.txt", pred)
    (tmp_path / "broken.txt").write_text("1,1,0,0,-5,3\n")
    with pytest.raises(ValueError, match=r"broken.txt:1: column 5 \(w\)"):
        rocktrack.evaluate(tmp_path / "broken.txt", pred_file)
    with pytest.raises(ValueError, match="iou 0"):
        rocktrack.evaluate(gt, pred, iou=0.0)
    with pytest.raises(ValueError, match="convention"):
        rocktrack.evaluate(gt, pred, convention="mine")
    with pytest.raises(rocktrack.ConfigError, match="bogus"):
        rocktrack.evaluate(gt, pred, bogus=1)
    r = rocktrack.evaluate(gt, pred, normaliser="union", switch_cost="linear", ap=False)
    assert r["config"]["normaliser"] == "union" and r["ap"] is None
    with pytest.raises(ValueError, match="DataFrame has no 'w' column"):
        rocktrack.evaluate(gt, pd.DataFrame({"frame": [1], "id": [1], "x": [0], "y": [0]}))
