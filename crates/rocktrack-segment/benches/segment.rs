//! Speed of the segmentation stages on a 640×480 frame: histogram, percentile levels,
//! binarisation and connected components (target for components: well under 0.2 ms).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ndarray::Array2;

use rocktrack_segment::{
    Connectivity, Histogram, TailFraction, ThresholdMode, binarize, connected_components,
    label_runs, otsu_level, percentile_levels,
};

/// The shared rocky benchmark frame of `rocktrack-testkit`, as 8-bit.
fn frame() -> Array2<u8> {
    rocktrack_testkit::rocky_plane(480, 640).mapv(|v| v as u8)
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
