//! Evaluation speed: 10,000 frames × 20 objects, every metric family (paper, CLEAR, Identity,
//! HOTA) in one `evaluate` call, for both CLEAR conventions. The target is ≥ 50× faster than
//! py-motmetrics on the same input (tens of seconds for 200k boxes). `ap_10000x20` times
//! `evaluate_detections` (default parameters: IoU 0.2 and 0.5, recall@10) on the same scene.
//! `eval_one_frame/N` times every family on one frame of N boxes scattered over a large frame
//! with local overlaps (issue 21: the cost must grow about linearly with N).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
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

/// One frame of `n` GT boxes (10–60 px a side) scattered uniformly over a square of side
/// 100·√n px (about 12 % covered, so boxes overlap locally), and predictions that jitter them
/// by ±8 px and miss 5 %.
fn scattered_frame(n: usize) -> (Vec<FrameLabels>, Vec<FrameLabels>) {
    let mut rng = Lcg(11);
    let side = 100.0 * (n as f64).sqrt();
    let mut g = Vec::with_capacity(n);
    let mut p = Vec::with_capacity(n);
    for k in 0..n {
        let (x, y) = (rng.next_f64() * side, rng.next_f64() * side);
        let (w, h) = (10.0 + 50.0 * rng.next_f64(), 10.0 + 50.0 * rng.next_f64());
        let id = TrackId(k as u64);
        g.push(LabelledBox {
            id,
            bbox: BBox::new(x, y, w, h).expect("finite box"),
            confidence: 1.0,
        });
        let (dx, dy) = (16.0 * (rng.next_f64() - 0.5), 16.0 * (rng.next_f64() - 0.5));
        if rng.next_f64() >= 0.05 {
            p.push(LabelledBox {
                id,
                bbox: BBox::new(x + dx, y + dy, w, h).expect("finite box"),
                confidence: rng.next_f64(),
            });
        }
    }
    let frame = FrameNumber::from_index(0);
    (
        vec![FrameLabels { frame, boxes: g }],
        vec![FrameLabels { frame, boxes: p }],
    )
}

fn bench_one_frame(c: &mut Criterion) {
    let mut group = c.benchmark_group("eval_one_frame");
    group.sample_size(10);
    for n in [1_000, 5_000, 20_000] {
        let (gt, pred) = scattered_frame(n);
        for (name, convention) in [
            ("trackeval", Convention::TrackEval),
            ("motmetrics", Convention::PyMotmetrics),
        ] {
            let config = EvalConfig {
                convention,
                ..EvalConfig::default()
            };
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| evaluate(&gt, &pred, &config).expect("valid input"))
            });
        }
        group.bench_with_input(BenchmarkId::new("ap", n), &n, |b, _| {
            b.iter(|| evaluate_detections(&gt, &pred, &ApParams::default()).expect("valid input"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_eval, bench_ap, bench_one_frame);
criterion_main!(benches);
