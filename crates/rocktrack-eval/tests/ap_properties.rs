//! Properties of `evaluate_detections`: AP in [0, 1]; predictions equal to the ground truth
//! score AP 1 (up to pycocotools' 2⁻⁵² precision guard) whatever their scores; AP depends on
//! the order of scores only; a zero-IoU detection below every score never raises AP.

use proptest::prelude::*;
use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_eval::{ApParams, ApReport, evaluate_detections};

/// Boxes of up to 5 frames in a 60×30 area (overlapping freely), with scores on a coarse grid
/// (so ties are common).
fn arb_side() -> impl Strategy<Value = Vec<FrameLabels>> {
    proptest::collection::vec(
        (
            1u32..6,
            proptest::collection::vec((0u32..50, 0u32..20, 2u32..12, 2u32..12, 0u32..5), 0..6),
        ),
        0..5,
    )
    .prop_map(|frames| {
        frames
            .into_iter()
            .map(|(n, boxes)| FrameLabels {
                frame: FrameNumber::new(n).unwrap(),
                boxes: boxes
                    .into_iter()
                    .map(|(x, y, w, h, s)| LabelledBox {
                        id: TrackId(0),
                        bbox: BBox::new(f64::from(x), f64::from(y), f64::from(w), f64::from(h))
                            .unwrap(),
                        confidence: f64::from(s) / 4.0,
                    })
                    .collect(),
            })
            .collect()
    })
}

fn params() -> ApParams {
    ApParams {
        iou_thresholds: vec![0.2, 0.5, 0.9],
        max_dets: 4,
        recall_at: vec![1, 4],
    }
}

fn aps(r: &ApReport) -> Vec<Option<f64>> {
    r.per_iou.iter().map(|a| a.ap).collect()
}

fn rescore(side: &[FrameLabels], mut f: impl FnMut(f64) -> f64) -> Vec<FrameLabels> {
    side.iter()
        .map(|fl| FrameLabels {
            frame: fl.frame,
            boxes: fl
                .boxes
                .iter()
                .map(|b| LabelledBox {
                    confidence: f(b.confidence),
                    ..*b
                })
                .collect(),
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn rates_are_in_range_and_counts_add_up(gt in arb_side(), pred in arb_side()) {
        let r = evaluate_detections(&gt, &pred, &params()).unwrap();
        let n_gt: usize = gt.iter().map(|f| f.boxes.len()).sum();
        for a in &r.per_iou {
            prop_assert_eq!(a.n_gt, n_gt);
            prop_assert!(a.n_tp <= a.n_gt.min(a.n_pred));
            prop_assert_eq!(a.ap.is_some(), n_gt > 0);
            if let Some(ap) = a.ap {
                prop_assert!((0.0..=1.0).contains(&ap), "AP {}", ap);
            }
            prop_assert!((0.0..=1.0).contains(&a.recall));
            prop_assert!(a.precision.iter().all(|p| (0.0..=1.0).contains(p)));
            prop_assert!(a.precision.windows(2).all(|w| w[0] >= w[1]));
            prop_assert!(a.curve.iter().all(|p| p.precision.is_finite() && p.recall.is_finite()));
            prop_assert!(a.curve.windows(2).all(|w| w[0].score >= w[1].score));
            // Recall grows with the number of detections allowed per frame.
            prop_assert!(a.recall_at[0].1 <= a.recall_at[1].1);
            prop_assert_eq!(a.recall_at[1].1, a.recall);
        }
        // A stricter threshold never finds more true positives.
        prop_assert!(r.per_iou.windows(2).all(|w| w[0].n_tp >= w[1].n_tp));
    }

    #[test]
    fn predicting_the_ground_truth_scores_one(gt in arb_side(), seed in any::<u64>()) {
        // Any scores: a per-box hash of the seed.
        let mut k = 0u64;
        let pred: Vec<FrameLabels> = rescore(&gt, |_| {
            k += 1;
            ((seed ^ k).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 11) as f64 / (1u64 << 53) as f64
        });
        let p = ApParams { max_dets: 100, ..params() };
        let r = evaluate_detections(&gt, &pred, &p).unwrap();
        for a in &r.per_iou {
            if let Some(ap) = a.ap {
                prop_assert!((ap - 1.0).abs() < 1e-12, "AP {}", ap);
                prop_assert_eq!(a.n_tp, a.n_gt);
            }
        }
    }

    #[test]
    fn only_the_order_of_scores_matters(gt in arb_side(), pred in arb_side()) {
        let base = evaluate_detections(&gt, &pred, &params()).unwrap();
        // Strictly increasing maps, applied to every score.
        for f in [
            (|s: f64| 0.001 + 0.5 * s) as fn(f64) -> f64,
            |s| s * s * s,
            |s| (s + 1.0).ln() * 7.0 - 3.0,
        ] {
            let r = evaluate_detections(&gt, &rescore(&pred, f), &params()).unwrap();
            prop_assert_eq!(aps(&r), aps(&base));
            for (a, b) in r.per_iou.iter().zip(&base.per_iou) {
                prop_assert_eq!(&a.precision, &b.precision);
                prop_assert_eq!(&a.recall_at, &b.recall_at);
            }
        }
    }

    #[test]
    fn a_lowest_scored_miss_never_raises_ap(gt in arb_side(), pred in arb_side()) {
        let base = evaluate_detections(&gt, &pred, &params()).unwrap();
        let mut worse = rescore(&pred, |s| s);
        // Far from every box (IoU 0) and below every score.
        worse.push(FrameLabels {
            frame: FrameNumber::new(3).unwrap(),
            boxes: vec![LabelledBox {
                id: TrackId(0),
                bbox: BBox::new(500.0, 500.0, 5.0, 5.0).unwrap(),
                confidence: -1.0,
            }],
        });
        let r = evaluate_detections(&gt, &worse, &params()).unwrap();
        for (a, b) in r.per_iou.iter().zip(&base.per_iou) {
            prop_assert_eq!(a.ap.is_some(), b.ap.is_some());
            if let (Some(x), Some(y)) = (a.ap, b.ap) {
                prop_assert!(x <= y, "AP {} > {}", x, y);
            }
            prop_assert_eq!(a.n_tp, b.n_tp);
        }
    }
}
