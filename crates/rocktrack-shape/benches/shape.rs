//! The shape pipeline on a procedural 640×480 rocky frame: thresholds + components +
//! contours + Hu for every blob (target ≤ 0.7 ms on one core), with and without the grey
//! conversion from an f32 plane.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rocktrack_core::Frame;
use rocktrack_segment::{Connectivity, label_runs, u8_from_plane};
use rocktrack_shape::{ShapeDetector, ShapeParams};

fn bench(c: &mut Criterion) {
    let plane = rocktrack_testkit::rocky_plane(480, 640);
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
