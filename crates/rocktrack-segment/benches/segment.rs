//! Speed of the segmentation stages on a 640×480 frame: histogram, percentile levels,
//! binarisation and connected components (target for components: well under 0.2 ms).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ndarray::Array2;

use rocktrack_segment::{
    Connectivity, Histogram, TailFraction, ThresholdMode, binarize, connected_components,
    label_runs, otsu_level, percentile_levels,
};

/// A deterministic rocky-looking 8-bit frame: smooth value noise plus dark and bright discs.
fn frame() -> Array2<u8> {
    let (h, w) = (480usize, 640usize);
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let grid: Vec<f64> = (0..(h / 32 + 2) * (w / 32 + 2)).map(|_| rnd()).collect();
    let gw = w / 32 + 2;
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
            if (x as f64 - cx).powi(2) + (y as f64 - cy).powi(2) < r * r {
                v += dv;
            }
        }
        v.clamp(0.0, 255.0) as u8
    })
}

fn bench(c: &mut Criterion) {
    let img = frame();
    let hist = Histogram::from_u8(img.view());
    let levels = percentile_levels(&hist, TailFraction::DEFAULT);
    let mask = binarize(img.view(), levels, ThresholdMode::BothTails);
    c.bench_function("histogram_640x480", |b| {
        b.iter(|| Histogram::from_u8(black_box(img.view())))
    });
    c.bench_function("otsu_level", |b| b.iter(|| otsu_level(black_box(&hist))));
    c.bench_function("binarize_both_tails_640x480", |b| {
        b.iter(|| binarize(black_box(img.view()), levels, ThresholdMode::BothTails))
    });
    c.bench_function("label_runs_8_640x480", |b| {
        b.iter(|| label_runs(black_box(mask.view()), Connectivity::Eight))
    });
    c.bench_function("connected_components_8_640x480", |b| {
        b.iter(|| connected_components(black_box(mask.view()), Connectivity::Eight))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
