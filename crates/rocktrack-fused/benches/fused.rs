//! The fused detector, frame → scored detections, on one core: the three procedural analogues
//! (LAB 640×480, PANGU 512×512, SEEKER at its native size) rendered by `rocktrack-synth`, a
//! real 640×640 roboflow still decoded by `rocktrack-io`, and the testkit's procedural rocky
//! 640×480 plane; plus the candidate stage alone (scene mask, candidates, features; no
//! verifier) on the same frames.
//!
//! `RAYON_NUM_THREADS=1 cargo bench -p rocktrack-fused --bench fused -- --warm-up-time 1 --measurement-time 5`

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use rocktrack_core::Frame;
use rocktrack_fused::{FusedDetector, FusedParams};
use rocktrack_scene::SceneParams;
use rocktrack_synth::{Preset, Scene};

/// The benchmark frames, named by source and size.
fn frames() -> Vec<(String, Frame)> {
    let mut out = Vec::new();
    for preset in Preset::ALL {
        let scene = Scene::generate(&preset.params(), 1).expect("preset is valid");
        let frame = Frame::Rgb(scene.render_frame(scene.n_frames() / 2).image);
        let (h, w) = frame.dim();
        out.push((format!("{}_{w}x{h}", preset.name()), frame));
    }
    let still = Path::new(env!("CARGO_MANIFEST_DIR")).join(
        "../../fixtures/datasets/roboflow/images/rock_503_jpg.rf.de8720a86648661c3a0f9af00101a66c.jpg",
    );
    let frame = rocktrack_io::read_frame(&still, &rocktrack_io::ReadOptions::default())
        .expect("fixture decodes");
    let (h, w) = frame.dim();
    out.push((format!("roboflow_{w}x{h}"), frame));
    out.push((
        "procedural_640x480".to_string(),
        Frame::Grey(rocktrack_testkit::rocky_plane(480, 640)),
    ));
    out
}

fn bench(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("one-thread pool");
    let detector =
        FusedDetector::with_default_model(FusedParams::default(), SceneParams::default())
            .expect("default parameters and model are valid");
    let frames = frames();
    for (name, frame) in &frames {
        let out = detector.detect(frame, None).expect("no static mask");
        eprintln!(
            "{name}: {} candidates, {} kept after NMS, {} reported, sigma {:.2}",
            out.scored.len(),
            out.ranked.len(),
            out.detections.len(),
            out.sigma
        );
    }
    let mut group = c.benchmark_group("fused_detect");
    group.sample_size(10);
    for (name, frame) in &frames {
        group.bench_function(name.as_str(), |b| {
            pool.install(|| b.iter(|| detector.detect(black_box(frame), None)))
        });
    }
    group.finish();
    let stage = detector.stage();
    let mut group = c.benchmark_group("fused_candidates");
    group.sample_size(10);
    for (name, frame) in &frames {
        group.bench_function(name.as_str(), |b| {
            pool.install(|| b.iter(|| stage.candidates(black_box(frame), None)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
