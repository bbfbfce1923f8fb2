//! Decode and encode throughput on the real fixture images (640×640 JPEG, 560×500 PNG) and
//! on the LAB analogue frame the whole-sequence runs read (640×480 8-bit RGB PNG, ≈ 530 KB;
//! targets ≤ 3.5 ms per PNG, ≤ 2 ms per baseline JPEG of it, one core).

use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use rocktrack_core::Frame;
use rocktrack_io::{
    BitDepth, ReadOptions, decode_frame, encode_frame, encode_png_rgb, list_frames, read_frame,
    read_sequence,
};

fn fixture(rel: &str) -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/datasets/"
    ))
    .join(rel)
}

fn bench(c: &mut Criterion) {
    let opts = ReadOptions::default();
    let jpeg = list_frames(&fixture("roboflow/images")).unwrap();
    let png = fixture("marsdata/images/img_538.png");
    let lab_path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/bench/lab/lab_seed1_000001.png"
    ));
    let lab_png = std::fs::read(lab_path).unwrap();
    c.bench_function("decode_frame png lab 640x480", |b| {
        b.iter(|| decode_frame(&lab_png, lab_path, &opts).unwrap())
    });
    // The same frame as a baseline JPEG (quality 95, as `write_frame` writes it).
    let lab = decode_frame(&lab_png, lab_path, &opts).unwrap();
    let jpg_path = Path::new("lab.jpg");
    let lab_jpg = encode_frame(&lab, jpg_path, BitDepth::Eight).unwrap();
    c.bench_function("decode_frame jpeg lab 640x480", |b| {
        b.iter(|| decode_frame(&lab_jpg, jpg_path, &opts).unwrap())
    });
    c.bench_function("read_frame jpeg 640x640", |b| {
        b.iter(|| read_frame(&jpeg[0], &opts).unwrap())
    });
    c.bench_function("read_frame png 560x500", |b| {
        b.iter(|| read_frame(&png, &opts).unwrap())
    });
    c.bench_function("read_sequence 4 jpeg 640x640", |b| {
        b.iter(|| read_sequence(&jpeg, &opts).unwrap())
    });
    let Frame::Rgb(rgb) = read_frame(&png, &opts).unwrap() else {
        panic!("fixture is colour")
    };
    c.bench_function("encode_png_rgb 560x500", |b| {
        b.iter(|| encode_png_rgb(&rgb).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
