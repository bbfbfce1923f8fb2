//! Evaluation speed: 10,000 frames × 20 objects, every metric family (paper, CLEAR, Identity,
//! HOTA) in one `evaluate` call, for both CLEAR conventions. The target is ≥ 50× faster than
//! py-motmetrics on the same input (tens of seconds for 200k boxes).

use criterion::{Criterion, criterion_group, criterion_main};
use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_eval::{Convention, EvalConfig, evaluate};

/// A small deterministic generator (64-bit LCG, upper bits).
struct Lcg(u64);

impl Lcg {
    fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// 20 objects drifting over a 640×480 frame; predictions jitter them, miss 5 %, add a false
/// positive in 10 % of frames and relabel one track every 500 frames.
fn scene(n_frames: usize, n_objects: usize) -> (Vec<FrameLabels>, Vec<FrameLabels>) {
    let mut rng = Lcg(7);
    let mut gt = Vec::with_capacity(n_frames);
    let mut pred = Vec::with_capacity(n_frames);
    for f in 0..n_frames {
        let frame = FrameNumber::from_index(f);
        let mut g_boxes = Vec::with_capacity(n_objects);
        let mut p_boxes = Vec::with_capacity(n_objects + 1);
        for k in 0..n_objects {
            let x = ((k * 31 + f) % 600) as f64;
            let y = ((k * 23) % 440) as f64;
            let bbox = BBox::new(x, y, 30.0, 30.0).expect("finite box");
            g_boxes.push(LabelledBox {
                id: TrackId(k as u64),
                bbox,
                confidence: 1.0,
            });
            if rng.next_f64() < 0.05 {
                continue;
            }
            let jitter = BBox::new(
                x + 6.0 * (rng.next_f64() - 0.5),
                y + 6.0 * (rng.next_f64() - 0.5),
                30.0,
                30.0,
            )
            .expect("finite box");
            let epoch = f / 500;
            let relabel = (1..=epoch).filter(|e| e % n_objects == k).count() as u64 * 100;
            p_boxes.push(LabelledBox {
                id: TrackId(k as u64 + relabel),
                bbox: jitter,
                confidence: 1.0,
            });
        }
        if rng.next_f64() < 0.1 {
            let bbox =
                BBox::new(rng.next_f64() * 600.0, rng.next_f64() * 440.0, 25.0, 25.0).expect("box");
            p_boxes.push(LabelledBox {
                id: TrackId(1_000_000 + f as u64),
                bbox,
                confidence: 1.0,
            });
        }
        gt.push(FrameLabels {
            frame,
            boxes: g_boxes,
        });
        pred.push(FrameLabels {
            frame,
            boxes: p_boxes,
        });
    }
    (gt, pred)
}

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

criterion_group!(benches, bench_eval);
criterion_main!(benches);
