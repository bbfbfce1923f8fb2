//! Decode and encode throughput on the real fixture images (640×640 JPEG, 560×500 PNG).

use std::path::{Path, PathBuf};

use criterion::{Criterion, criterion_group, criterion_main};
use rocktrack_core::Frame;
use rocktrack_io::{ReadOptions, encode_png_rgb, list_frames, read_frame, read_sequence};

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
