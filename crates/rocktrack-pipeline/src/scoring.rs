//! Scores of one experiment from the evaluation crate's reports.

use rocktrack_core::FrameLabels;
use rocktrack_eval::{ApParams, ApReport, EvalConfig, EvalError};

use crate::experiment::Scores;

/// Evaluates `pred` against `gt` and collects the table columns. `is_sequence` adds the
/// tracking metrics (CLEAR MOTA, IDF1, HOTA, at `config.clear_threshold`); for stills the
/// aggregate recall at IoU 0.5 is added instead.
///
/// # Errors
/// Invalid evaluation options or inputs.
pub fn score(
    gt: &[FrameLabels],
    pred: &[FrameLabels],
    config: &EvalConfig,
    is_sequence: bool,
) -> Result<Scores, EvalError> {
    let report = rocktrack_eval::evaluate(gt, pred, config)?;
    let p = &report.paper;
    let mut s = Scores {
        n_moda: Some(p.n_moda),
        mota: Some(p.mota),
        avg_tp: Some(p.avg_tp_per_frame),
        avg_fp: Some(p.avg_fp_per_frame),
        avg_fn: Some(p.avg_fn_per_frame),
        avg_objs: Some(p.avg_objs_per_frame),
        miss_rate: Some(p.miss_rate_per_frame),
        tpr: Some(p.tpr_per_frame),
        tpr_aggregate: Some(p.tpr),
        ..Scores::default()
    };
    if is_sequence {
        s.clear_mota = Some(report.clear.mota);
        s.idf1 = Some(report.identity.idf1);
        s.hota = Some(report.hota.hota);
    } else {
        // Stills carry no identities: MOTA's switch term would compare unrelated images.
        s.mota = None;
        let strict = EvalConfig {
            iou_threshold: 0.5,
            ..*config
        };
        s.recall_05 = Some(rocktrack_eval::evaluate(gt, pred, &strict)?.paper.tpr);
    }
    Ok(s)
}

/// COCO average precision of scored detections (`ranked`: every scored detection of each frame,
/// confidences as scores; see [`crate::ranked_predictions`]) against `gt`, with
/// `rocktrack_eval::ApParams::default()`: IoU thresholds 0.2 and 0.5, at most 100 detections
/// per frame, recall also at 10 per frame. Frames are images; ids play no part.
///
/// # Errors
/// [`EvalError::InvalidConfidence`] for a non-finite confidence.
pub fn average_precision(
    gt: &[FrameLabels],
    ranked: &[FrameLabels],
) -> Result<ApReport, EvalError> {
    rocktrack_eval::evaluate_detections(gt, ranked, &ApParams::default())
}

impl Scores {
    /// These scores with AP@0.2, AP@0.5 and recall@10 (IoU 0.2) taken from `ap` (each `None`
    /// when `ap` did not evaluate it or there is no ground truth).
    pub fn with_ap(self, ap: &ApReport) -> Scores {
        Scores {
            ap_02: ap.ap_at(0.2),
            ap_05: ap.ap_at(0.5),
            recall_at_10: ap.recall_at(0.2, 10),
            ..self
        }
    }
}

#[cfg(test)]
mod tests {
    use rocktrack_core::{BBox, Detection, FrameNumber, LabelledBox, Point, TrackId};

    use super::*;
    use crate::stages::{Decision, FrameResult};

    fn boxed(x: f64, confidence: f64) -> LabelledBox {
        LabelledBox {
            id: TrackId(0),
            bbox: BBox::new(x, 0.0, 10.0, 10.0).unwrap(),
            confidence,
        }
    }

    /// Two ground-truth boxes; detections scored 0.9 (exact hit), 0.8 (nowhere) and 0.7
    /// (shifted by 4 px: IoU 6/14 = 0.43, a hit at 0.2, a miss at 0.5).
    #[test]
    fn ap_of_a_hand_computed_ranking() {
        let frame = FrameNumber::from_index(0);
        let gt = [FrameLabels {
            frame,
            boxes: vec![boxed(0.0, 1.0), boxed(100.0, 1.0)],
        }];
        let ranked = [FrameLabels {
            frame,
            boxes: vec![boxed(104.0, 0.7), boxed(0.0, 0.9), boxed(50.0, 0.8)],
        }];
        let ap = average_precision(&gt, &ranked).unwrap();
        let s = Scores::default().with_ap(&ap);
        // IoU 0.2: precision 1, 1/2, 2/3 at recall 1/2, 1/2, 1; interpolated 1 up to recall
        // 0.5 (51 of the 101 samples), 2/3 above (50 samples).
        let ap02 = (51.0 + 50.0 * 2.0 / 3.0) / 101.0;
        assert!((s.ap_02.unwrap() - ap02).abs() < 1e-9, "{:?}", s.ap_02);
        // IoU 0.5: only the first detection hits; recall never passes 0.5.
        assert!(
            (s.ap_05.unwrap() - 51.0 / 101.0).abs() < 1e-9,
            "{:?}",
            s.ap_05
        );
        assert_eq!(s.recall_at_10, Some(1.0));
        // Untouched fields stay as they were.
        assert_eq!(s.n_moda, None);
    }

    #[test]
    fn recall_at_10_keeps_the_ten_best_of_a_frame() {
        let frame = FrameNumber::from_index(0);
        let gt = [FrameLabels {
            frame,
            boxes: vec![boxed(0.0, 1.0)],
        }];
        // Ten confident false positives, then the hit with the lowest score.
        let mut boxes: Vec<LabelledBox> = (1..=10).map(|i| boxed(20.0 * i as f64, 0.9)).collect();
        boxes.push(boxed(0.0, 0.1));
        let ap = average_precision(&gt, &[FrameLabels { frame, boxes }]).unwrap();
        let s = Scores::default().with_ap(&ap);
        assert_eq!(s.recall_at_10, Some(0.0));
        // At 100 detections per frame the hit counts: precision 1/11 at recall 1.
        assert!(
            (s.ap_02.unwrap() - 1.0 / 11.0).abs() < 1e-9,
            "{:?}",
            s.ap_02
        );
    }

    #[test]
    fn without_ground_truth_ap_is_absent() {
        let frame = FrameNumber::from_index(0);
        let ranked = [FrameLabels {
            frame,
            boxes: vec![boxed(0.0, 0.5)],
        }];
        let s = Scores::default().with_ap(&average_precision(&[], &ranked).unwrap());
        assert_eq!((s.ap_02, s.ap_05, s.recall_at_10), (None, None, None));
    }

    #[test]
    fn ranked_predictions_carry_the_ranked_detections_and_confidences() {
        let det = |x: f64, c: f64| Detection {
            confidence: c,
            ..Detection::new(
                BBox::new(x, 0.0, 10.0, 10.0).unwrap(),
                Point { x: x + 5.0, y: 5.0 },
                100.0,
            )
        };
        let frames = [FrameResult {
            detections: vec![det(0.0, 0.9)],
            ranked: vec![det(0.0, 0.9), det(30.0, 0.2)],
            decision: Decision::Otsu { level: 1 },
        }];
        let p = crate::ranked_predictions(&frames);
        assert_eq!(p.len(), 1);
        let conf: Vec<f64> = p[0].boxes.iter().map(|b| b.confidence).collect();
        assert_eq!(conf, [0.9, 0.2]);
        assert_eq!(crate::predictions(&frames, false)[0].boxes.len(), 1);
    }
}
