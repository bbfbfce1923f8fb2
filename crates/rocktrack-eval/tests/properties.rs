//! Invariants of the metrics (style rule 10): N-MODA ≤ 1 and MOTA ≤ N-MODA under every
//! option, invariance to renaming ids, perfect predictions score 1.

use proptest::prelude::*;
use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_eval::{
    Convention, EvalConfig, MatchOrder, Normaliser, SequenceReport, SwitchCost, SwitchMemory,
    evaluate,
};

/// Boxes of one frame: up to 4 distinct ids out of 6, each placed anywhere in a 64×32 area
/// (so boxes overlap freely). `slotted` confines id k to its own column band instead, so the
/// boxes of one frame never overlap.
fn arb_frame(slotted: bool) -> impl Strategy<Value = Vec<LabelledBox>> {
    proptest::sample::subsequence((0u64..6).collect::<Vec<_>>(), 0..=4).prop_flat_map(move |ids| {
        let n = ids.len();
        (
            Just(ids),
            proptest::collection::vec((0u32..40, 0u32..20, 4u32..12, 4u32..12), n),
        )
            .prop_map(move |(ids, geo)| {
                ids.into_iter()
                    .zip(geo)
                    .map(|(id, (x, y, w, h))| {
                        let x = if slotted {
                            f64::from(x % 6) + 20.0 * id as f64
                        } else {
                            f64::from(x)
                        };
                        LabelledBox {
                            id: TrackId(id),
                            bbox: BBox::new(x, f64::from(y), f64::from(w), f64::from(h)).unwrap(),
                            confidence: 1.0,
                        }
                    })
                    .collect()
            })
    })
}

fn arb_side(slotted: bool) -> impl Strategy<Value = Vec<FrameLabels>> {
    proptest::collection::vec(arb_frame(slotted), 1..=5).prop_map(|frames| {
        frames
            .into_iter()
            .enumerate()
            .map(|(k, boxes)| FrameLabels {
                frame: FrameNumber::from_index(k),
                boxes,
            })
            .collect()
    })
}

fn rename(side: &[FrameLabels], perm: &[u64]) -> Vec<FrameLabels> {
    side.iter()
        .map(|f| FrameLabels {
            frame: f.frame,
            boxes: f
                .boxes
                .iter()
                .map(|b| LabelledBox {
                    id: TrackId(1000 + perm[b.id.0 as usize]),
                    ..*b
                })
                .collect(),
        })
        .collect()
}

fn all_configs() -> Vec<EvalConfig> {
    let mut out = Vec::new();
    for matching in [
        MatchOrder::AssignThenThreshold,
        MatchOrder::ThresholdThenAssign,
    ] {
        for normaliser in [Normaliser::MaxGtDet, Normaliser::Gt, Normaliser::Union] {
            for switch_memory in [SwitchMemory::PrevFrame, SwitchMemory::LastMatch] {
                for switch_cost in [
                    SwitchCost::Log10OnePlusN,
                    SwitchCost::Log10N,
                    SwitchCost::Linear,
                    SwitchCost::SequenceTotalLog10,
                ] {
                    out.push(EvalConfig {
                        matching,
                        normaliser,
                        switch_memory,
                        switch_cost,
                        ..EvalConfig::default()
                    });
                }
            }
        }
    }
    out
}

fn same_f64(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 1e-12
}

/// Every scalar of two reports, pairs excluded (they name the ids).
fn scalars(r: &SequenceReport) -> Vec<f64> {
    let p = &r.paper;
    let c = &r.clear;
    let i = &r.identity;
    let h = &r.hota;
    let mut v = vec![
        p.tp as f64,
        p.fp as f64,
        p.misses as f64,
        p.sum_n_t as f64,
        p.idsw as f64,
        p.n_moda,
        p.mota,
        p.tpr_per_frame,
        p.iou_sum,
        c.tp as f64,
        c.fp as f64,
        c.fn_ as f64,
        c.idsw as f64,
        c.mt as f64,
        c.pt as f64,
        c.ml as f64,
        c.frag as f64,
        c.transfers as f64,
        c.ascends as f64,
        c.migrates as f64,
        c.mota,
        c.motp,
        i.idtp as f64,
        i.idf1,
    ];
    v.extend(&h.hota_per_alpha);
    v.extend(&h.ass_a_per_alpha);
    v.extend(&h.loc_a_per_alpha);
    v.extend(h.tp_per_alpha.iter().map(|&x| x as f64));
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn n_moda_at_most_one_and_mota_at_most_n_moda(gt in arb_side(false), pred in arb_side(false)) {
        for config in all_configs() {
            let p = evaluate(&gt, &pred, &config).unwrap().paper;
            prop_assert!(p.n_moda <= 1.0);
            prop_assert!(p.mota <= p.n_moda);
            prop_assert_eq!(p.tp + p.misses, p.n_gt);
            prop_assert_eq!(p.tp + p.fp, p.n_det);
        }
    }

    #[test]
    fn metrics_are_invariant_to_renaming_ids(
        gt in arb_side(false),
        pred in arb_side(false),
        gt_perm in Just((0u64..6).collect::<Vec<_>>()).prop_shuffle(),
        pred_perm in Just((0u64..6).collect::<Vec<_>>()).prop_shuffle(),
    ) {
        let (gt2, pred2) = (rename(&gt, &gt_perm), rename(&pred, &pred_perm));
        for convention in [Convention::TrackEval, Convention::PyMotmetrics] {
            for switch_memory in [SwitchMemory::PrevFrame, SwitchMemory::LastMatch] {
                let config = EvalConfig { convention, switch_memory, ..EvalConfig::default() };
                let a = scalars(&evaluate(&gt, &pred, &config).unwrap());
                let b = scalars(&evaluate(&gt2, &pred2, &config).unwrap());
                for (k, (x, y)) in a.iter().zip(&b).enumerate() {
                    prop_assert!(same_f64(*x, *y), "scalar {} differs: {} vs {}", k, x, y);
                }
            }
        }
    }

    #[test]
    fn perfect_predictions_score_one(
        gt in arb_side(true),
        perm in Just((0u64..6).collect::<Vec<_>>()).prop_shuffle(),
    ) {
        prop_assume!(gt.iter().any(|f| !f.boxes.is_empty()));
        let pred = rename(&gt, &perm);
        for convention in [Convention::TrackEval, Convention::PyMotmetrics] {
            let config = EvalConfig { convention, ..EvalConfig::default() };
            let r = evaluate(&gt, &pred, &config).unwrap();
            prop_assert_eq!(r.paper.n_moda, 1.0);
            prop_assert_eq!(r.paper.mota, 1.0);
            prop_assert!((r.hota.hota - 1.0).abs() < 1e-12, "HOTA {}", r.hota.hota);
            prop_assert_eq!(r.identity.idf1, 1.0);
            prop_assert_eq!(r.clear.mota, 1.0);
            prop_assert_eq!(r.clear.idsw, 0);
        }
    }
}
