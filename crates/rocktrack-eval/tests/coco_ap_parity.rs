//! `evaluate_detections` against pycocotools' COCOeval on every case of
//! `fixtures/metrics/coco_ap/cases.json` (written by its `generate.py`): counts exact; AP, the
//! 101 interpolated precisions, recall at 100 detections per frame and recall@1 / @10 within
//! 1e-6 (the implementation follows pycocotools' float operations, so they agree to 1e-12).

use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_eval::{ApParams, N_RECALL_THRESHOLDS, evaluate_detections};
use serde_json::Value;

const CASES: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/metrics/coco_ap/cases.json"
);

fn boxes(v: &Value, with_score: bool) -> Vec<LabelledBox> {
    let rows = v.as_array().unwrap();
    rows.iter()
        .enumerate()
        .map(|(k, r)| {
            let n: Vec<f64> = r
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert_eq!(n.len(), if with_score { 5 } else { 4 });
            LabelledBox {
                id: TrackId(k as u64),
                bbox: BBox::new(n[0], n[1], n[2], n[3]).unwrap(),
                confidence: if with_score { n[4] } else { 1.0 },
            }
        })
        .collect()
}

fn inputs(case: &Value) -> (Vec<FrameLabels>, Vec<FrameLabels>) {
    let (mut gt, mut pred) = (Vec::new(), Vec::new());
    for f in case["frames"].as_array().unwrap() {
        let frame = FrameNumber::new(f["frame"].as_u64().unwrap() as u32).unwrap();
        let g = boxes(&f["gt"], false);
        let p = boxes(&f["pred"], true);
        // Frames with only one side are left out of the other, as a MOT file would.
        if !g.is_empty() {
            gt.push(FrameLabels { frame, boxes: g });
        }
        if !p.is_empty() {
            pred.push(FrameLabels { frame, boxes: p });
        }
    }
    (gt, pred)
}

fn close(name: &str, what: &str, got: f64, want: f64, worst: &mut f64) {
    let d = (got - want).abs();
    *worst = worst.max(d);
    assert!(d <= 1e-6, "{name}: {what} = {got}, pycocotools {want}");
}

#[test]
fn every_case_matches_pycocotools() {
    let text = std::fs::read_to_string(CASES).unwrap();
    let doc: Value = serde_json::from_str(&text).unwrap();
    let cases = doc["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 21);
    let params = ApParams {
        iou_thresholds: vec![0.2, 0.5],
        max_dets: 100,
        recall_at: vec![1, 10],
    };
    let mut worst = 0.0f64;
    let mut checked = 0;
    for case in cases {
        let name = case["name"].as_str().unwrap();
        let (gt, pred) = inputs(case);
        let report = evaluate_detections(&gt, &pred, &params).unwrap();
        let expected = case["expected"].as_array().unwrap();
        assert_eq!(report.per_iou.len(), expected.len());
        for (a, e) in report.per_iou.iter().zip(expected) {
            let iou = e["iou"].as_f64().unwrap();
            assert_eq!(a.iou, iou);
            let count = |k: &str| e[k].as_u64().unwrap() as usize;
            assert_eq!(
                (a.n_gt, a.n_pred, a.n_tp),
                (count("n_gt"), count("n_pred"), count("n_tp")),
                "{name} @ {iou}: counts"
            );
            assert_eq!(a.curve.len(), a.n_pred);
            assert_eq!(a.precision.len(), N_RECALL_THRESHOLDS);
            if a.n_gt == 0 {
                // pycocotools reports -1 for everything; we report no AP and zero rates.
                assert!(e["ap"].is_null(), "{name}");
                assert_eq!(a.ap, None);
                assert_eq!(e["recall"].as_f64(), Some(-1.0));
                assert_eq!(a.recall, 0.0);
                assert!(a.precision.iter().all(|&p| p == 0.0));
                assert_eq!(report.recall_at(iou, 10), None);
                continue;
            }
            let tag = format!("{name} @ {iou}");
            close(
                &tag,
                "AP",
                a.ap.unwrap(),
                e["ap"].as_f64().unwrap(),
                &mut worst,
            );
            close(
                &tag,
                "recall",
                a.recall,
                e["recall"].as_f64().unwrap(),
                &mut worst,
            );
            for (k, key) in [(1, "recall_at_1"), (10, "recall_at_10")] {
                let got = report.recall_at(iou, k).unwrap();
                close(&tag, key, got, e[key].as_f64().unwrap(), &mut worst);
            }
            let want = e["precision"].as_array().unwrap();
            assert_eq!(want.len(), N_RECALL_THRESHOLDS);
            for (i, (p, w)) in a.precision.iter().zip(want).enumerate() {
                close(
                    &tag,
                    &format!("precision[{i}]"),
                    *p,
                    w.as_f64().unwrap(),
                    &mut worst,
                );
            }
            checked += 1;
        }
    }
    // 19 cases with GT × 2 thresholds.
    assert_eq!(checked, 38);
    println!("largest deviation from pycocotools: {worst:e}");
    assert!(worst <= 1e-12, "largest deviation {worst:e}");
}
