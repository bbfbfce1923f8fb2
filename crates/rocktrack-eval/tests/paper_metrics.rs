//! Hand-computed paper metrics (spec §3.1–§3.3) on tiny sequences, options and errors.

use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_eval::{
    EvalConfig, EvalError, MatchOrder, Normaliser, SequenceInput, SwitchCost, SwitchMemory,
    evaluate, evaluate_sequences, match_frame,
};

fn bx(id: u64, x: f64, y: f64, w: f64, h: f64) -> LabelledBox {
    LabelledBox {
        id: TrackId(id),
        bbox: BBox::new(x, y, w, h).unwrap(),
        confidence: 1.0,
    }
}

/// A 10×10 box at column `x`.
fn at(id: u64, x: f64) -> LabelledBox {
    bx(id, x, 0.0, 10.0, 10.0)
}

fn fr(n: u32, boxes: Vec<LabelledBox>) -> FrameLabels {
    FrameLabels {
        frame: FrameNumber::new(n).unwrap(),
        boxes,
    }
}

#[track_caller]
fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12, "{a} != {b}");
}

fn cfg() -> EvalConfig {
    EvalConfig::default()
}

#[test]
fn one_miss() {
    let gt = vec![fr(1, vec![at(1, 0.0), at(2, 50.0)])];
    let pred = vec![fr(1, vec![at(7, 0.0)])];
    let p = evaluate(&gt, &pred, &cfg()).unwrap().paper;
    assert_eq!((p.tp, p.fp, p.misses, p.sum_n_t), (1, 0, 1, 2));
    close(p.n_moda, 0.5);
    close(p.mota, 0.5);
    close(p.avg_fn_per_frame, 1.0);
    close(p.tpr_per_frame, 0.5);
    close(p.miss_rate_per_frame, 0.5);
}

#[test]
fn one_false_positive() {
    let gt = vec![fr(1, vec![at(1, 0.0)])];
    let pred = vec![fr(1, vec![at(7, 0.0), at(8, 200.0)])];
    let p = evaluate(&gt, &pred, &cfg()).unwrap().paper;
    assert_eq!((p.tp, p.fp, p.misses, p.sum_n_t), (1, 1, 0, 2));
    close(p.n_moda, 0.5);
    close(p.avg_fp_per_frame, 1.0);
    close(p.tpr, 1.0);
}

#[test]
fn one_switch_under_every_cost() {
    // GT 1 is tracked by label 7 in frames 1–2 and by label 8 in frame 3.
    let gt: Vec<_> = (1..=3).map(|n| fr(n, vec![at(1, 0.0)])).collect();
    let pred = vec![
        fr(1, vec![at(7, 0.0)]),
        fr(2, vec![at(7, 0.0)]),
        fr(3, vec![at(8, 0.0)]),
    ];
    let run = |switch_cost| {
        evaluate(
            &gt,
            &pred,
            &EvalConfig {
                switch_cost,
                ..cfg()
            },
        )
        .unwrap()
        .paper
    };
    let p = run(SwitchCost::Log10OnePlusN);
    assert_eq!((p.tp, p.idsw), (3, 1));
    assert_eq!(p.per_frame[2].idsw_prev_frame, 1);
    close(p.n_moda, 1.0);
    close(p.mota, 1.0 - 2f64.log10() / 3.0);
    close(run(SwitchCost::Log10N).mota, 1.0);
    close(run(SwitchCost::Linear).mota, 1.0 - 1.0 / 3.0);
    close(run(SwitchCost::SequenceTotalLog10).mota, 1.0);
}

#[test]
fn switch_memory_previous_frame_versus_last_match() {
    // Label 7 in frame 1, GT missed in frame 2, label 8 in frame 3.
    let gt: Vec<_> = (1..=3).map(|n| fr(n, vec![at(1, 0.0)])).collect();
    let pred = vec![fr(1, vec![at(7, 0.0)]), fr(3, vec![at(8, 0.0)])];
    let run = |switch_memory| {
        evaluate(
            &gt,
            &pred,
            &EvalConfig {
                switch_memory,
                switch_cost: SwitchCost::Linear,
                ..cfg()
            },
        )
        .unwrap()
        .paper
    };
    let prev = run(SwitchMemory::PrevFrame);
    assert_eq!((prev.idsw, prev.misses), (0, 1));
    close(prev.mota, 1.0 - 1.0 / 3.0);
    let last = run(SwitchMemory::LastMatch);
    assert_eq!(last.idsw, 1);
    close(last.mota, 1.0 - 2.0 / 3.0);
}

#[test]
fn miss_and_false_positive_in_one_frame_separate_the_normalisers() {
    // Frame 1: GT 2 missed and a false positive, so max(N_G, N_D) = 2 but TP+FP+FN = 3.
    // Frame 2: one TP and one false positive: max = 2, N_G = 1, union = 2.
    let gt = vec![
        fr(1, vec![at(1, 0.0), at(2, 50.0)]),
        fr(2, vec![at(1, 0.0)]),
    ];
    let pred = vec![
        fr(1, vec![at(7, 0.0), at(8, 200.0)]),
        fr(2, vec![at(7, 0.0), at(9, 300.0)]),
    ];
    let run = |normaliser| {
        evaluate(
            &gt,
            &pred,
            &EvalConfig {
                normaliser,
                ..cfg()
            },
        )
        .unwrap()
        .paper
    };
    let max = run(Normaliser::MaxGtDet);
    assert_eq!((max.tp, max.fp, max.misses), (2, 2, 1));
    assert_eq!(max.per_frame[0].n_t, 2);
    assert_eq!(max.sum_n_t, 4);
    close(max.n_moda, 1.0 - 3.0 / 4.0);
    close(max.avg_objs_per_frame, 2.0);
    let gt_norm = run(Normaliser::Gt);
    assert_eq!(gt_norm.sum_n_t, 3);
    close(gt_norm.n_moda, 0.0);
    let union = run(Normaliser::Union);
    assert_eq!(union.per_frame[0].n_t, 3);
    assert_eq!(union.sum_n_t, 5);
    close(union.n_moda, 1.0 - 3.0 / 5.0);
    close(union.avg_objs_per_frame, 2.5);
    // Per-frame TPR averages 1/2 and 1/1; the aggregate is 2/3.
    close(max.tpr_per_frame, 0.75);
    close(max.tpr, 2.0 / 3.0);
    close(max.miss_rate_per_frame, 0.25);
}

#[test]
fn assignment_order_matters_when_a_sub_threshold_pair_steers_the_optimum() {
    // IoU(A,X) = 0.818, IoU(A,Y) = 0.778, IoU(B,X) = 0.2, IoU(B,Y) = 0.167.
    let gt = [bx(1, 12.0, 0.0, 9.0, 10.0), bx(2, 18.0, 0.0, 7.0, 10.0)];
    let pred = [bx(7, 10.0, 0.0, 11.0, 10.0), bx(8, 13.0, 0.0, 7.0, 10.0)];
    let assign_first = match_frame(&gt, &pred, &cfg());
    assert_eq!(assign_first.len(), 1);
    assert_eq!((assign_first[0].gt_idx, assign_first[0].pred_idx), (0, 0));
    let threshold_first = match_frame(
        &gt,
        &pred,
        &EvalConfig {
            matching: MatchOrder::ThresholdThenAssign,
            ..cfg()
        },
    );
    let pairs: Vec<_> = threshold_first
        .iter()
        .map(|p| (p.gt_idx, p.pred_idx))
        .collect();
    assert_eq!(pairs, vec![(0, 1), (1, 0)]);
    close(threshold_first[1].iou, 0.2);
}

#[test]
fn empty_inputs_give_zero_not_nan() {
    let r = evaluate(&[], &[], &cfg()).unwrap();
    assert_eq!(r.paper.n_frames, 0);
    assert_eq!((r.paper.n_moda, r.paper.mota), (0.0, 0.0));
    assert_eq!(
        (r.paper.tpr_per_frame, r.paper.avg_objs_per_frame),
        (0.0, 0.0)
    );
    // TrackEval convention: no NaN anywhere.
    assert_eq!(
        (r.clear.mota, r.identity.idf1, r.hota.hota),
        (0.0, 0.0, 0.0)
    );
    // Frames present only as empty entries are still evaluated frames.
    let r = evaluate(&[fr(1, vec![])], &[fr(2, vec![])], &cfg()).unwrap();
    assert_eq!(r.paper.n_frames, 2);
    assert_eq!(r.paper.n_moda, 0.0);
}

#[test]
fn sequences_pool_their_frames_and_reset_switch_memory() {
    let gt_a: Vec<_> = (1..=2).map(|n| fr(n, vec![at(1, 0.0)])).collect();
    let pred_a = vec![fr(1, vec![at(7, 0.0)]), fr(2, vec![at(7, 0.0)])];
    // Same GT id, a different label: a new sequence, so no switch.
    let pred_b = vec![fr(1, vec![at(8, 0.0)]), fr(2, vec![at(9, 200.0)])];
    let inputs = [
        SequenceInput {
            name: "a",
            gt: &gt_a,
            pred: &pred_a,
        },
        SequenceInput {
            name: "b",
            gt: &gt_a,
            pred: &pred_b,
        },
    ];
    let r = evaluate_sequences(&inputs, &cfg()).unwrap();
    let c = &r.combined.paper;
    assert_eq!((c.n_frames, c.tp, c.fp, c.misses, c.idsw), (4, 3, 1, 1, 0));
    close(c.n_moda, 1.0 - 2.0 / 4.0);
    let table = r.table();
    assert!(table.starts_with("Sequence"));
    assert!(table.contains("N-MODA") && table.contains("Avg Objs/Img") && table.contains("TPR"));
    assert_eq!(table.lines().count(), 2 + 3);
    assert!(table.lines().last().unwrap().starts_with("COMBINED"));
    let json: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    assert_eq!(json["combined"]["paper"]["tp"], 3);
    assert_eq!(json["config"]["normaliser"], "max_gt_det");
}

#[test]
fn invalid_inputs_are_errors() {
    let dup = vec![fr(1, vec![at(1, 0.0), at(1, 50.0)])];
    assert_eq!(
        evaluate(&dup, &[], &cfg()).unwrap_err(),
        EvalError::DuplicateId {
            side: "ground truth",
            frame: FrameNumber::new(1).unwrap(),
            id: TrackId(1)
        }
    );
    let bad = EvalConfig {
        iou_threshold: 1.5,
        ..cfg()
    };
    assert!(matches!(
        evaluate(&[], &[], &bad),
        Err(EvalError::InvalidThreshold {
            name: "iou_threshold",
            ..
        })
    ));
}

#[test]
fn config_serde_defaults_and_strictness() {
    let c: EvalConfig = serde_json::from_str("{}").unwrap();
    assert_eq!(c, EvalConfig::default());
    assert_eq!(c.iou_threshold, 0.2);
    assert_eq!(c.switch_cost, SwitchCost::Log10OnePlusN);
    let c: EvalConfig =
        serde_json::from_str(r#"{"normaliser": "union", "convention": "py_motmetrics"}"#).unwrap();
    assert_eq!(c.normaliser, Normaliser::Union);
    assert!(serde_json::from_str::<EvalConfig>(r#"{"normalizer": "gt"}"#).is_err());
    assert!(serde_json::from_str::<EvalConfig>(r#"{"normaliser": "median"}"#).is_err());
}

#[test]
fn miss_and_false_positive_weights() {
    // Frame 1: one miss; frame 2: one false positive. N = max(N_G, N_D) = 2 + 2.
    let gt = vec![
        fr(1, vec![at(1, 0.0), at(2, 50.0)]),
        fr(2, vec![at(1, 0.0)]),
    ];
    let pred = vec![
        fr(1, vec![at(7, 0.0)]),
        fr(2, vec![at(7, 0.0), at(8, 200.0)]),
    ];
    let with = |miss_weight, fp_weight| {
        let c = EvalConfig {
            miss_weight,
            fp_weight,
            ..cfg()
        };
        evaluate(&gt, &pred, &c).unwrap().paper
    };
    close(with(1.0, 1.0).n_moda, 1.0 - 2.0 / 4.0);
    close(with(2.0, 1.0).n_moda, 1.0 - 3.0 / 4.0);
    close(with(1.0, 0.0).n_moda, 1.0 - 1.0 / 4.0);
    close(with(0.0, 0.5).mota, 1.0 - 0.5 / 4.0);
    // The defaults are the paper's c_ms = c_f = 1, bit for bit.
    assert_eq!(with(1.0, 1.0), evaluate(&gt, &pred, &cfg()).unwrap().paper);
    let bad = EvalConfig {
        fp_weight: -1.0,
        ..cfg()
    };
    assert_eq!(
        evaluate(&gt, &pred, &bad).unwrap_err(),
        EvalError::InvalidWeight {
            name: "fp_weight",
            value: -1.0
        }
    );
}
