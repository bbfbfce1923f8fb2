//! Border following and Hu descriptors on a 640×480 mask with 50 irregular blobs (some with
//! holes), the shape pipeline's per-frame contour work.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ndarray::Array2;
use rocktrack_contour::{
    ChainApprox, RetrievalMode, find_contours, hu_moments, polygon_moments, trace_outer_border,
};

/// A deterministic 640×480 mask: 50 wobbly ellipses, one per 64×96 cell of a 10×5 grid so that
/// they stay separate (every fifth has a hole).
fn blob_mask() -> Array2<bool> {
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 33) as f64 / (1u64 << 31) as f64
    };
    let blobs: Vec<[f64; 6]> = (0..50)
        .map(|k| {
            let (rx, ry) = (next() * 20.0 + 8.0, next() * 30.0 + 8.0);
            let (cell_x, cell_y) = ((k % 10) as f64 * 64.0, (k / 10) as f64 * 96.0);
            [
                cell_x + 32.0 + (next() - 0.5) * (56.0 - 2.0 * rx).max(0.0),
                cell_y + 48.0 + (next() - 0.5) * (88.0 - 2.0 * ry).max(0.0),
                rx,
                ry,
                next() * 6.0,
                next() * 3.0,
            ]
        })
        .collect();
    Array2::from_shape_fn((480, 640), |(y, x)| {
        let [cx, cy, rx, ry, ph, wob] = blobs[(x / 64) + 10 * (y / 96)];
        let k = (x / 64) + 10 * (y / 96);
        let (dx, dy) = ((x as f64 - cx) / rx, (y as f64 - cy) / ry);
        let r = (dx * dx + dy * dy).sqrt();
        let edge = 1.0 + 0.1 * (dy.atan2(dx) * (wob.ceil() + 1.0) + ph).sin();
        r * 1.1 <= edge && !(k % 5 == 0 && r < 0.35 * edge)
    })
}

fn bench(c: &mut Criterion) {
    let mask = blob_mask();
    let ext = find_contours(mask.view(), RetrievalMode::External, ChainApprox::None);
    let n_points: usize = ext.iter().map(|c| c.points.len()).sum();
    let n_fg = mask.iter().filter(|&&v| v).count();
    eprintln!(
        "bench mask: 640x480, {n_fg} foreground px, {} external contours, {n_points} points",
        ext.len()
    );

    c.bench_function("find_contours External None + Hu each (640x480)", |b| {
        b.iter(|| {
            let contours = find_contours(
                black_box(mask.view()),
                RetrievalMode::External,
                ChainApprox::None,
            );
            let hu: Vec<[f64; 7]> = contours
                .iter()
                .map(|c| hu_moments(&polygon_moments(&c.points)))
                .collect();
            black_box(hu)
        })
    });
    c.bench_function("find_contours External Simple (640x480)", |b| {
        b.iter(|| {
            find_contours(
                black_box(mask.view()),
                RetrievalMode::External,
                ChainApprox::Simple,
            )
        })
    });
    c.bench_function("find_contours Tree None (640x480)", |b| {
        b.iter(|| {
            find_contours(
                black_box(mask.view()),
                RetrievalMode::Tree,
                ChainApprox::None,
            )
        })
    });
    let starts: Vec<_> = find_contours(mask.view(), RetrievalMode::External, ChainApprox::None)
        .iter()
        .map(|c| c.points[0])
        .collect();
    c.bench_function("trace_outer_border + Hu per blob (50 blobs)", |b| {
        b.iter(|| {
            let hu: Vec<[f64; 7]> = starts
                .iter()
                .map(|&s| {
                    // Invariant: every start is the first pixel of its blob.
                    let pts =
                        trace_outer_border(black_box(mask.view()), s, ChainApprox::None).unwrap();
                    hu_moments(&polygon_moments(&pts))
                })
                .collect();
            black_box(hu)
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
