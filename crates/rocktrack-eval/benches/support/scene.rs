// The benchmark scene, shared by `benches/eval.rs` and `tests/bench_scene.rs` (`include!`d).

use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};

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
