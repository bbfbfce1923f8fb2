"""Other tools on rocktrack's files, unchanged (issue 22 item 2): pycocotools' COCOeval on
`detect --format coco` gives `rocktrack eval`'s AP; TrackEval with its default MOT17
preprocessing reads synth's ground truth and `track`'s output and gives `rocktrack eval`'s
numbers; py-motmetrics reads the MOT files; pandas and `json` read the CSV, JSON Lines and
JSON outputs."""

import configparser
import contextlib
import io
import json
import shutil
import warnings

import numpy as np
import pandas as pd
import pytest

from conftest import import_motmetrics, mot_rows


def coco_ground_truth(seq, path):
    """A COCO dataset of a MOT sequence's ground truth: image id = frame number, file name
    the frame's, category 1 "rock"."""
    ini = configparser.ConfigParser()
    ini.read(seq / "seqinfo.ini")
    s = ini["Sequence"]
    w, h, n = int(s["imWidth"]), int(s["imHeight"]), int(s["seqLength"])
    rows = mot_rows(seq / "gt" / "gt.txt")
    images = [{"id": f, "file_name": f"{f:06d}.png", "width": w, "height": h} for f in range(1, n + 1)]
    anns = [
        {"id": k + 1, "image_id": int(r[0]), "category_id": 1, "bbox": [float(v) for v in r[2:6]],
         "area": float(r[4] * r[5]), "iscrowd": 0}
        for k, r in enumerate(rows)
    ]
    path.write_text(json.dumps({"images": images, "annotations": anns, "categories": [{"id": 1, "name": "rock"}]}))
    return path


def cocoeval(gt_file, res_file, ious):
    with contextlib.redirect_stdout(io.StringIO()):
        from pycocotools.coco import COCO
        from pycocotools.cocoeval import COCOeval

        gt = COCO(str(gt_file))
        dt = gt.loadRes(str(res_file))
        e = COCOeval(gt, dt, "bbox")
        e.params.iouThrs = np.array(ious, dtype=float)
        e.evaluate()
        e.accumulate()
    out = {}
    for t, iou in enumerate(ious):
        # _summarize: precision[T, R, K, A, M] at area "all", maxDets 100; -1 means undefined.
        p = e.eval["precision"][t, :, :, 0, 2]
        r = e.eval["recall"][t, :, 0, 1]  # maxDets 10
        out[iou] = (float(np.mean(p[p > -1])), float(np.mean(r[r > -1])))
    return out, len(dt.anns)


@pytest.mark.parametrize("pipeline", ["saliency", "shape", "fused"])
def test_cocoeval_ap_equals_rocktrack_eval(cli, lab_dir, tmp_path, pipeline):
    gt = coco_ground_truth(lab_dir, tmp_path / "instances.json")
    res = tmp_path / "res.json"
    cli("detect", "--pipeline", pipeline, lab_dir, "--format", "coco", "--coco-gt", gt, "-o", res)
    results = json.loads(res.read_text())
    assert results and {"image_id", "category_id", "bbox", "score"} <= set(results[0])
    theirs, n_loaded = cocoeval(gt, res, [0.2, 0.5])
    assert n_loaded == len(results)
    report = json.loads(cli("eval", "--gt", gt, "--pred", res, "--iou", 0.2, "--format", "json").stdout)
    per_iou = {a["iou"]: a for a in report["ap"]["combined"]["per_iou"]}
    for iou, (ap, ar10) in theirs.items():
        assert per_iou[iou]["n_pred"] == len(results)
        assert per_iou[iou]["ap"] == pytest.approx(ap, abs=1e-12), (iou, pipeline)
        assert dict(per_iou[iou]["recall_at"])[10] == pytest.approx(ar10, abs=1e-12), (iou, pipeline)
    # The same AP from the MOT ground truth and detect's MOT and CSV output.
    for out in ("dets.txt", "dets.csv"):
        cli("detect", "--pipeline", pipeline, lab_dir, "-o", tmp_path / out)
        again = json.loads(cli("eval", "--gt", lab_dir, "--pred", tmp_path / out, "--iou", 0.2, "--format", "json").stdout)
        for a in again["ap"]["combined"]["per_iou"]:
            assert a["ap"] == per_iou[a["iou"]]["ap"], out


def trackeval_mot17(tmp_path, seq, pred_file):
    """TrackEval's MotChallenge2DBox with its default config (BENCHMARK MOT17, DO_PREPROC on)
    over a MOTChallenge layout holding `seq` and the tracker file unchanged."""
    with contextlib.redirect_stdout(io.StringIO()):
        import trackeval
    name = "lab-01"
    gt_root = tmp_path / "gt"
    shutil.copytree(seq, gt_root / name, ignore=shutil.ignore_patterns("img1"))
    (tmp_path / "seqmap.txt").write_text(f"name\n{name}\n")
    data = tmp_path / "trackers" / "rocktrack" / "data"
    data.mkdir(parents=True)
    shutil.copy(pred_file, data / f"{name}.txt")
    ds_config = trackeval.datasets.MotChallenge2DBox.get_default_dataset_config()
    assert ds_config["BENCHMARK"] == "MOT17" and ds_config["DO_PREPROC"]
    ds_config.update(
        GT_FOLDER=str(gt_root), TRACKERS_FOLDER=str(tmp_path / "trackers"), SEQMAP_FILE=str(tmp_path / "seqmap.txt"),
        SKIP_SPLIT_FOL=True, TRACKERS_TO_EVAL=["rocktrack"], PRINT_CONFIG=False,
    )
    ev_config = trackeval.Evaluator.get_default_eval_config()
    ev_config.update(USE_PARALLEL=False, PRINT_RESULTS=False, PRINT_CONFIG=False, OUTPUT_SUMMARY=False,
                     OUTPUT_DETAILED=False, PLOT_CURVES=False, TIME_PROGRESS=False, BREAK_ON_ERROR=True,
                     RETURN_ON_ERROR=False, DISPLAY_LESS_PROGRESS=True)
    metrics = [trackeval.metrics.HOTA({"PRINT_CONFIG": False}), trackeval.metrics.CLEAR({"PRINT_CONFIG": False}),
               trackeval.metrics.Identity({"PRINT_CONFIG": False})]
    with contextlib.redirect_stdout(io.StringIO()):
        res, msg = trackeval.Evaluator(ev_config).evaluate([trackeval.datasets.MotChallenge2DBox(ds_config)], metrics)
    assert msg["MotChallenge2DBox"]["rocktrack"] == "Success", msg
    return res["MotChallenge2DBox"]["rocktrack"][name]["pedestrian"]


def test_trackeval_default_preprocessing_reads_synth_gt_and_track_output(cli, lab_dir, tmp_path):
    # synth's gt.txt: the MOT17 ground-truth columns, class 1 (TrackEval refuses -1).
    gt_rows = [line.split(",") for line in (lab_dir / "gt" / "gt.txt").read_text().split()]
    assert all(len(r) == 9 and r[6:] == ["1", "1", "1"] for r in gt_rows)
    pred = tmp_path / "pred.txt"
    cli("track", "--pipeline", "shape", lab_dir, "-o", pred)
    te = trackeval_mot17(tmp_path, lab_dir, pred)
    r = json.loads(cli("eval", "--gt", lab_dir, "--pred", pred, "--iou", 0.5, "--convention", "trackeval",
                       "--format", "json").stdout)["sequences"][0]
    c, i, h = r["clear"], r["identity"], r["hota"]
    assert te["CLEAR"]["CLR_TP"] > 0
    for k, ours in {"CLR_TP": c["tp"], "CLR_FN": c["fn"], "CLR_FP": c["fp"], "IDSW": c["idsw"],
                    "MT": c["mt"], "ML": c["ml"], "Frag": c["frag"], "IDTP": i["idtp"]}.items():
        theirs = te["CLEAR"].get(k, te["Identity"].get(k))
        assert ours == theirs, k
    for k, ours in {"MOTA": c["mota"], "MOTP": c["motp"]}.items():
        assert ours == pytest.approx(te["CLEAR"][k], abs=1e-12), k
    assert i["idf1"] == pytest.approx(te["Identity"]["IDF1"], abs=1e-12)
    for k, ours in {"HOTA": h["hota"], "DetA": h["det_a"], "AssA": h["ass_a"], "LocA": h["loc_a"]}.items():
        assert ours == pytest.approx(float(np.mean(te["HOTA"][k])), abs=1e-12), k


def test_py_motmetrics_reads_rocktrack_mot_files(cli, lab_dir, tmp_path):
    mm = import_motmetrics()
    pred = tmp_path / "pred.txt"
    cli("track", "--pipeline", "shape", lab_dir, "-o", pred)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gt = mm.io.loadtxt(str(lab_dir / "gt" / "gt.txt"), fmt="mot15-2D")
        ts = mm.io.loadtxt(str(pred), fmt="mot15-2D")
        acc = mm.utils.compare_to_groundtruth(gt, ts, "iou", distth=0.5)
        s = mm.metrics.create().compute(acc, metrics=["mota", "idf1", "num_switches", "num_false_positives",
                                                      "num_misses", "num_objects"], name="s")
    assert (gt["ClassId"] == 1).all() and (gt["Visibility"] == 1).all()
    assert int(s["num_objects"].iloc[0]) == len(gt)
    r = json.loads(cli("eval", "--gt", lab_dir, "--pred", pred, "--iou", 0.5, "--convention", "motmetrics",
                       "--format", "json").stdout)["sequences"][0]
    c, i = r["clear"], r["identity"]
    assert c["idsw"] == int(s["num_switches"].iloc[0])
    assert c["fp"] == int(s["num_false_positives"].iloc[0]) and c["fn"] == int(s["num_misses"].iloc[0])
    assert c["mota"] == pytest.approx(float(s["mota"].iloc[0]), abs=1e-12)
    assert i["idf1"] == pytest.approx(float(s["idf1"].iloc[0]), abs=1e-12)


def test_pandas_and_json_read_every_detect_output(cli, tmp_path, lab_dir):
    stills = tmp_path / "stills"
    stills.mkdir()
    frames = sorted((lab_dir / "img1").glob("*.png"))
    names = ["rock 10.png", "rock 2.png", "a,b.png"]
    for n, f in zip(names, frames):
        shutil.copy(f, stills / n)
    outs = {}
    for ext in ("csv", "jsonl", "json", "txt"):
        outs[ext] = tmp_path / f"dets.{ext}"
        cli("detect", "--pipeline", "shape", stills, "-o", outs[ext])
    # Every number is written in shortest round-trip form: read exactly with round_trip.
    csv = pd.read_csv(outs["csv"], float_precision="round_trip")
    assert list(csv.columns) == ["file", "frame", "id", "x", "y", "w", "h", "conf", "area", "cx", "cy",
                                 *[f"hu{k}" for k in range(1, 8)]]
    assert csv["frame"].dtype == np.int64 and csv["hu1"].dtype == np.float64
    # Natural order: "a,b.png" (frame 1), "rock 2.png", "rock 10.png".
    by_frame = dict(zip(csv["frame"], csv["file"]))
    assert by_frame == {1: "a,b.png", 2: "rock 2.png", 3: "rock 10.png"}
    lines = pd.read_json(outs["jsonl"], lines=True)
    doc = pd.DataFrame(json.loads(outs["json"].read_text()))
    mot = pd.read_csv(outs["txt"], header=None)
    assert len(csv) == len(lines) == len(doc) == len(mot) > 0
    for col in ("file", "frame", "x", "y", "w", "h", "conf", "area"):
        assert list(lines[col]) == list(csv[col]) == list(doc[col]), col
    np.testing.assert_array_equal(np.stack(doc["hu"].to_numpy()), csv[[f"hu{k}" for k in range(1, 8)]].to_numpy())
    np.testing.assert_array_equal(mot[[2, 3, 4, 5]].to_numpy(), csv[["x", "y", "w", "h"]].to_numpy())
