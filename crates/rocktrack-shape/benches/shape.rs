//! The shape pipeline on a procedural 640×480 rocky frame: thresholds + components +
//! contours + Hu for every blob (target ≤ 0.7 ms on one core), with and without the grey
//! conversion from an f32 plane.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ndarray::Array2;

use rocktrack_core::{Frame, Plane};
use rocktrack_segment::{Connectivity, label_runs, u8_from_plane};
use rocktrack_shape::{ShapeDetector, ShapeParams};

/// Smooth value noise (bilinear on a 32-px grid) plus 40 shaded discs, half dark and half
/// bright, of radius 4–22 px; deterministic (xorshift with a fixed seed).
fn rocky_frame() -> Plane {
    let (h, w) = (480usize, 640usize);
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let gw = w / 32 + 2;
    let grid: Vec<f64> = (0..(h / 32 + 2) * gw).map(|_| rnd()).collect();
    let discs: Vec<(f64, f64, f64, f64)> = (0..40)
        .map(|i| {
            let v = if i % 2 == 0 { -70.0 } else { 70.0 };
            (rnd() * w as f64, rnd() * h as f64, 4.0 + rnd() * 18.0, v)
        })
        .collect();
    Array2::from_shape_fn((h, w), |(y, x)| {
        let (fx, fy) = (x as f64 / 32.0, y as f64 / 32.0);
        let (ix, iy) = (fx as usize, fy as usize);
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let g = |a: usize, b: usize| grid[b * gw + a];
        let n = g(ix, iy) * (1.0 - tx) * (1.0 - ty)
            + g(ix + 1, iy) * tx * (1.0 - ty)
            + g(ix, iy + 1) * (1.0 - tx) * ty
            + g(ix + 1, iy + 1) * tx * ty;
        let mut v = 100.0 + 40.0 * n;
        for &(cx, cy, r, dv) in &discs {
            let d2 = (x as f64 - cx).powi(2) + (y as f64 - cy).powi(2);
            if d2 < r * r {
                // Shading across the disc keeps the tails from being single levels.
                v += dv * (1.0 - 0.3 * d2 / (r * r));
            }
        }
        v.clamp(0.0, 255.0) as f32
    })
}

fn bench(c: &mut Criterion) {
    let plane = rocky_frame();
    let grey = u8_from_plane(plane.view());
    let frame = Frame::Grey(plane);
    let detector = ShapeDetector::new(ShapeParams::default()).expect("default params are valid");
    let out = detector.detect_u8(grey.view());
    eprintln!(
        "rocky frame: levels {:?}, {} foreground px, {} detections, {} border points",
        out.levels,
        out.mask.iter().filter(|&&b| b).count(),
        out.detections.len(),
        out.contours.iter().map(Vec::len).sum::<usize>()
    );
    c.bench_function("shape_detect_u8_640x480", |b| {
        b.iter(|| detector.detect_u8(black_box(grey.view())))
    });
    c.bench_function("shape_detect_frame_f32_640x480", |b| {
        b.iter(|| detector.detect(black_box(&frame)))
    });
    c.bench_function("label_runs_rocky_mask", |b| {
        b.iter(|| label_runs(black_box(out.mask.view()), Connectivity::Eight))
    });
    c.bench_function("shapes_of_mask_640x480", |b| {
        b.iter(|| detector.shapes_of_mask(black_box(out.mask.view())))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
