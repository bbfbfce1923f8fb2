//! Runs the benchmark scene once per convention (for `valgrind --tool=callgrind`):
//! `cargo run --release -p rocktrack-eval --example profile_scene -- 1000 [out.json|-]
//! [trackeval|motmetrics]`. With an output path, writes every report (both conventions, CLEAR
//! thresholds 0.2 and 0.5) as JSON, to compare builds bit for bit; a third argument keeps one
//! convention.

use rocktrack_eval::{Convention, EvalConfig, evaluate};

include!("../benches/support/scene.rs");

fn main() {
    let n_frames = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000);
    let out = std::env::args().nth(2).filter(|p| p != "-");
    let only = std::env::args().nth(3);
    let (gt, pred) = scene(n_frames, 20);
    let mut reports = Vec::new();
    for (name, convention) in [
        ("trackeval", Convention::TrackEval),
        ("motmetrics", Convention::PyMotmetrics),
    ] {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let thresholds: &[f64] = if out.is_some() { &[0.2, 0.5] } else { &[0.5] };
        for &clear_threshold in thresholds {
            let config = EvalConfig {
                convention,
                clear_threshold,
                ..EvalConfig::default()
            };
            let r = evaluate(&gt, &pred, &config).expect("valid input");
            println!(
                "{convention:?} {clear_threshold}: mota {} idf1 {} hota {}",
                r.clear.mota, r.identity.idf1, r.hota.hota
            );
            reports.push(r);
        }
    }
    if let Some(path) = out {
        let json = serde_json::to_string(&reports).expect("serialisable");
        std::fs::write(path, json).expect("writable output");
    }
}
