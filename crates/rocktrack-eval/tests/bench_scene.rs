//! The 200,000-box benchmark scene against py-motmetrics 1.4.0 (run on the same boxes written
//! as MOTChallenge text; `fixtures/metrics/bench_scene/motmetrics_iou0.5.json`): every summary
//! field, counts exact and ratios within 1e-9. A large, crowded input in which nearly every
//! frame needs the full assignment solver.

use rocktrack_eval::{Convention, EvalConfig, evaluate};
use serde_json::Value;

include!("../benches/support/scene.rs");

const FIXTURE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/metrics/bench_scene/motmetrics_iou0.5.json"
);

#[test]
fn bench_scene_matches_py_motmetrics() {
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(FIXTURE).unwrap()).unwrap();
    let e = &doc["summary"];
    let (gt, pred) = scene(10_000, 20);
    let config = EvalConfig {
        convention: Convention::PyMotmetrics,
        clear_threshold: 0.5,
        ..EvalConfig::default()
    };
    let r = evaluate(&gt, &pred, &config).unwrap();
    let (c, i) = (&r.clear, &r.identity);
    for (k, v) in [
        ("num_frames", c.n_frames),
        ("num_matches", c.matches),
        ("num_switches", c.idsw),
        ("num_transfer", c.transfers),
        ("num_ascend", c.ascends),
        ("num_migrate", c.migrates),
        ("num_false_positives", c.fp),
        ("num_misses", c.fn_),
        ("num_detections", c.tp),
        ("num_objects", c.n_gt),
        ("num_predictions", c.n_pred),
        ("num_unique_objects", r.n_gt_ids),
        ("mostly_tracked", c.mt),
        ("partially_tracked", c.pt),
        ("mostly_lost", c.ml),
        ("num_fragmentations", c.frag),
        ("idfp", i.idfp),
        ("idfn", i.idfn),
        ("idtp", i.idtp),
    ] {
        assert_eq!(v as f64, e[k].as_f64().unwrap(), "{k}");
    }
    for (k, v) in [
        ("motp", c.motp_distance),
        ("mota", c.mota),
        ("precision", c.precision),
        ("recall", c.recall),
        ("idp", i.idp),
        ("idr", i.idr),
        ("idf1", i.idf1),
    ] {
        let x = e[k].as_f64().unwrap();
        assert!((v - x).abs() <= 1e-9 * x.abs().max(1.0), "{k}: {v} vs {x}");
    }
}
