//! The shape pipeline (thresholds + components + contours + Hu for every blob; target ≤ 0.7 ms
//! per 640×480 frame on one core) on frames like the users' and on the testkit's procedural
//! frame:
//!
//! - two LAB analogue frames (`rocktrack synth --preset lab`, seed 1, frames 1 and 31): about
//!   16,000 components of speckle, a dozen kept;
//! - a real Mastcam still (`fixtures/datasets/marsdata/images/img_1101.png`, 560×500);
//! - the procedural 640×480 rocky frame (few blobs), with and without the grey conversion
//!   from an f32 plane.
//!
//! Fixtures are decoded once outside the timing. Run with `RAYON_NUM_THREADS=1`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use rocktrack_core::Frame;
use rocktrack_segment::{Connectivity, grey_u8_from_frame, label_runs, u8_from_plane};
use rocktrack_shape::{ShapeDetector, ShapeParams};

const FIXTURES: [(&str, &str); 3] = [
    ("lab_000001", "bench/lab/lab_seed1_000001.png"),
    ("lab_000031", "bench/lab/lab_seed1_000031.png"),
    ("still_img_1101", "datasets/marsdata/images/img_1101.png"),
];

fn fixture(name: &str) -> Frame {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name);
    rocktrack_io::read_frame(&path, &Default::default()).expect("fixture decodes")
}

fn bench(c: &mut Criterion) {
    let detector = ShapeDetector::new(ShapeParams::default()).expect("default params are valid");
    let mut group = c.benchmark_group("shape_detect_u8");
    for (label, file) in FIXTURES {
        let frame = fixture(file);
        let grey = grey_u8_from_frame(&frame);
        let out = detector.detect_u8(grey.view());
        let comps = label_runs(out.mask.view(), Connectivity::Eight);
        eprintln!(
            "{label}: {}x{}, levels {:?}, {} foreground px, {} runs, {} components, {} detections",
            grey.ncols(),
            grey.nrows(),
            out.levels,
            out.mask.iter().filter(|&&b| b).count(),
            comps.runs.len(),
            comps.blobs.len(),
            out.detections.len(),
        );
        group.bench_function(label, |b| {
            b.iter(|| detector.detect_u8(black_box(grey.view())))
        });
        if label == "lab_000001" {
            group.bench_function("rgb_frame_lab_000001", |b| {
                b.iter(|| detector.detect(black_box(&frame)))
            });
            group.bench_function("shapes_of_mask_lab_000001", |b| {
                b.iter(|| detector.shapes_of_mask(black_box(out.mask.view())))
            });
            group.bench_function("label_runs_lab_000001", |b| {
                b.iter(|| label_runs(black_box(out.mask.view()), Connectivity::Eight))
            });
        }
    }
    group.finish();

    let plane = rocktrack_testkit::rocky_plane(480, 640);
    let grey = u8_from_plane(plane.view());
    let frame = Frame::Grey(plane);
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
