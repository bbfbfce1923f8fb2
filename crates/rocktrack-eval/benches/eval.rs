//! Evaluation speed: 10,000 frames × 20 objects, every metric family (paper, CLEAR, Identity,
//! HOTA) in one `evaluate` call, for both CLEAR conventions. The target is ≥ 50× faster than
//! py-motmetrics on the same input (tens of seconds for 200k boxes). `ap_10000x20` times
//! `evaluate_detections` (default parameters: IoU 0.2 and 0.5, recall@10) on the same scene.

use criterion::{Criterion, criterion_group, criterion_main};
use rocktrack_eval::{ApParams, Convention, EvalConfig, evaluate, evaluate_detections};

include!("support/scene.rs");

fn bench_eval(c: &mut Criterion) {
    let (gt, pred) = scene(10_000, 20);
    let mut group = c.benchmark_group("eval_10000x20");
    group.sample_size(10);
    for (name, convention) in [
        ("trackeval_all_families", Convention::TrackEval),
        ("motmetrics_all_families", Convention::PyMotmetrics),
    ] {
        let config = EvalConfig {
            convention,
            ..EvalConfig::default()
        };
        group.bench_function(name, |b| {
            b.iter(|| evaluate(&gt, &pred, &config).expect("valid input"))
        });
    }
    group.finish();
}

fn bench_ap(c: &mut Criterion) {
    let (gt, pred) = scene(10_000, 20);
    let mut group = c.benchmark_group("ap_10000x20");
    group.sample_size(10);
    group.bench_function("default_params", |b| {
        b.iter(|| evaluate_detections(&gt, &pred, &ApParams::default()).expect("valid input"))
    });
    group.finish();
}

criterion_group!(benches, bench_eval, bench_ap);
criterion_main!(benches);
