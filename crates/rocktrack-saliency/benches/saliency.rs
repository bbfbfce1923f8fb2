//! One RGB frame → saliency → ROIs, at the three frame sizes of the paper's datasets
//! (640×480 Lab, 512×512 PANGU, 512×384 SEEKER). Target: ≤ 1.0 ms for 640×480 on one core
//! (`RAYON_NUM_THREADS=1`).
//!
//! Frames are the parity fixtures when their size matches, decoded once outside the timing.

use std::hint::black_box;
use std::path::Path;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rocktrack_io::{ReadOptions, read_frame};
use rocktrack_saliency::{
    SaliencyDetector, SaliencyParams, extract_rois, normalize, normalize_in_place,
};

const DIR: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/opencv/saliency/frames"
);

fn bench(c: &mut Criterion) {
    let det = SaliencyDetector::new(SaliencyParams::default()).expect("defaults are valid");
    let mut group = c.benchmark_group("saliency_rois");
    for size in ["640x480", "512x512", "512x384"] {
        let path = format!("{DIR}/terrain_{size}_000.png");
        let frame = read_frame(Path::new(&path), &ReadOptions::default()).expect("fixture frame");
        group.bench_function(size, |b| {
            b.iter(|| black_box(det.detect(black_box(&frame))))
        });
    }
    group.finish();
    let port = SaliencyDetector::new(SaliencyParams::authors_port()).expect("preset is valid");
    let path = format!("{DIR}/terrain_640x480_000.png");
    let frame = read_frame(Path::new(&path), &ReadOptions::default()).expect("fixture frame");
    c.bench_function("authors_port_640x480", |b| {
        b.iter(|| black_box(port.detect(black_box(&frame))))
    });
}

/// The stages after the model on their own: ROI extraction of the fixture's 40×30 saliency
/// map at 640×480, and one N(·) call on a 160×120 feature map (the largest of the 42).
fn stages(c: &mut Criterion) {
    let params = SaliencyParams {
        keep_feature_maps: true,
        ..SaliencyParams::default()
    };
    let det = SaliencyDetector::new(params.clone()).expect("defaults are valid");
    let path = format!("{DIR}/terrain_640x480_000.png");
    let frame = read_frame(Path::new(&path), &ReadOptions::default()).expect("fixture frame");
    let out = det.detect(&frame);
    let s = out.result.saliency.clone();
    c.bench_function("extract_rois/40x30_to_640x480", |b| {
        b.iter(|| black_box(extract_rois(black_box(s.view()), (480, 640), &params.roi)))
    });
    let maps = out.result.feature_maps.expect("kept");
    let big = maps
        .iter()
        .find(|m| m.map.dim() == (120, 160))
        .expect("a level-2 map");
    c.bench_function("normalize/160x120", |b| {
        b.iter(|| black_box(normalize(black_box(big.map.view()), &params.normalization)))
    });
    // The N(·) work of one frame: the 42 feature maps and the conspicuity maps (the four
    // orientation sums, which are not exposed, are like the latter: 40×30).
    let mut all: Vec<_> = maps.iter().map(|m| m.map.clone()).collect();
    all.push(out.result.intensity.clone());
    all.extend(out.result.colour.clone());
    all.push(out.result.orientation.clone());
    // In place, as the model calls it; the copies are made outside the timing.
    c.bench_function("normalize/all_maps_640x480", |b| {
        b.iter_batched_ref(
            || all.clone(),
            |maps| {
                for m in maps.iter_mut() {
                    black_box(normalize_in_place(m, &params.normalization));
                }
            },
            BatchSize::SmallInput,
        )
    });
}

criterion_group!(benches, bench, stages);
criterion_main!(benches);
