//! Criterion benchmarks of the issue #3 targets (one core: run with `RAYON_NUM_THREADS=1`):
//! a 9-level Gaussian pyramid of a 640×480 plane (target ≤ 0.15 ms) and the four Gabor
//! orientations on levels 2..=8 of that pyramid (target ≤ 0.3 ms). Also measured: the
//! pyramid without the copy of level 0, the Greenspan orientation set and the six
//! centre-surround differences of one feature.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rocktrack_core::Plane;
use rocktrack_pyramid::{
    Interpolation, OrientationBank, OrientationFilter, Pyramid, across_scale_diff,
};

/// A deterministic pseudo-random 8-bit-valued plane (xorshift), so runs are comparable.
fn test_plane(h: usize, w: usize) -> Plane {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    Plane::from_shape_simple_fn((h, w), || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % 256) as f32
    })
}

fn benches(c: &mut Criterion) {
    let frame = test_plane(480, 640);
    c.bench_function("gaussian_pyramid_9_levels_640x480", |b| {
        b.iter(|| Pyramid::gaussian(black_box(frame.view()), 9))
    });

    // The same without copying level 0 (the input plane is moved in; the clone is setup).
    c.bench_function("gaussian_pyramid_9_levels_640x480_owned_input", |b| {
        b.iter_batched(
            || frame.clone(),
            |f| Pyramid::gaussian_from_plane(f, 9),
            BatchSize::LargeInput,
        )
    });

    // Per-frame use: recompute an existing pyramid in place (no allocation, level 0 copied).
    let mut reused = Pyramid::gaussian(frame.view(), 9);
    c.bench_function("gaussian_pyramid_9_levels_640x480_refill", |b| {
        b.iter(|| reused.refill(black_box(frame.view())))
    });

    let gauss = Pyramid::gaussian(frame.view(), 9);
    let thetas = [0.0, 45.0, 90.0, 135.0];
    let gabor = OrientationBank::new(&OrientationFilter::default(), &thetas).unwrap();
    c.bench_function("gabor_4_orientations_levels_2_to_8_640x480", |b| {
        b.iter(|| gabor.pyramids(black_box(&gauss), 2..=8).unwrap())
    });

    let greenspan =
        OrientationBank::new(&OrientationFilter::Greenspan { k: 2.6 }, &thetas).unwrap();
    c.bench_function("greenspan_4_orientations_levels_2_to_8_640x480", |b| {
        b.iter(|| greenspan.pyramids(black_box(&gauss), 2..=8).unwrap())
    });

    c.bench_function("across_scale_diff_6_pairs_640x480", |b| {
        b.iter(|| {
            for (cl, sl) in [(2, 5), (2, 6), (3, 6), (3, 7), (4, 7), (4, 8)] {
                black_box(across_scale_diff(
                    gauss.level(cl),
                    gauss.level(sl),
                    Interpolation::Bilinear,
                ));
            }
        })
    });
}

criterion_group!(pyramid_benches, benches);
criterion_main!(pyramid_benches);
