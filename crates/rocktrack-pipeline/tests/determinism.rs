//! Same input and config, same output bit for bit, on any thread count.

use std::path::Path;

use rocktrack_core::Frame;
use rocktrack_pipeline::{MemoryFrames, Pipeline, PipelineConfig, render_synthetic};

fn frames() -> MemoryFrames {
    let params = rocktrack_synth::Preset::Seeker.params();
    let seq = render_synthetic(&params, 5, 6, &|_| {}).unwrap();
    MemoryFrames(seq.frames.into_iter().map(Frame::Rgb).collect())
}

fn run_on(
    threads: usize,
    detector: &str,
    source: &MemoryFrames,
) -> Vec<rocktrack_pipeline::FrameResult> {
    let config =
        PipelineConfig::from_toml_str(&format!("detector = \"{detector}\""), Path::new("t.toml"))
            .unwrap();
    let pipeline = Pipeline::new(config, Path::new("t.toml")).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| pipeline.run(source, &|_| {}).unwrap().frames)
}

#[test]
fn one_and_two_threads_agree() {
    let source = frames();
    for detector in ["saliency", "shape"] {
        let a = run_on(1, detector, &source);
        let b = run_on(2, detector, &source);
        assert_eq!(a, b, "{detector}");
        assert!(
            a.iter().any(|f| !f.detections.is_empty()),
            "{detector} found nothing"
        );
    }
}

#[test]
fn rendering_is_thread_independent() {
    let params = rocktrack_synth::Preset::Lab.params();
    let render = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| render_synthetic(&params, 9, 3, &|_| {}).unwrap())
    };
    let (a, b) = (render(1), render(2));
    assert_eq!(a.frames, b.frames);
    assert_eq!(a.gt, b.gt);
}
