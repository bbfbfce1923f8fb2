//! A small driver for instruction counting (`valgrind --tool=callgrind`) of the benchmarked
//! path: `profile_detect [iterations] [size] [stage]` runs the default detector on a parity
//! frame and prints the minimum and median time per run. `stage` is `detect` (the default:
//! frame → ROIs) or `rois` (only the ROI extraction of that frame's saliency map).
//! `profile_detect N SIZE STAGE baseline,avx2` alternates the SIMD levels run by run in one
//! process (fair on a noisy machine) and prints the figures of each.

use std::hint::black_box;
use std::path::Path;

use rocktrack_io::{ReadOptions, read_frame};
use rocktrack_kernels::simd::{SimdLevel, set_simd_cap, simd_cap};
use rocktrack_saliency::{SaliencyDetector, SaliencyParams, extract_rois};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10);
    let size = args.get(2).map_or("640x480", String::as_str);
    let stage = args.get(3).map_or("detect", String::as_str);
    let levels: Vec<SimdLevel> = match args.get(4) {
        Some(list) => list
            .split(',')
            .map(|l| SimdLevel::from_name(l).expect("levels: baseline, avx2"))
            .collect(),
        None => vec![simd_cap()],
    };
    let path = format!(
        "{}/../../fixtures/opencv/saliency/frames/terrain_{size}_000.png",
        env!("CARGO_MANIFEST_DIR")
    );
    let frame = read_frame(Path::new(&path), &ReadOptions::default()).expect("fixture frame");
    let det = SaliencyDetector::new(SaliencyParams::default()).expect("defaults are valid");
    let saliency = det.saliency(&frame).saliency;
    // Per-iteration wall times: the minimum is the figure least disturbed by a noisy machine
    // (criterion's medians remain the reported numbers).
    let mut times = vec![Vec::with_capacity(n); levels.len()];
    for i in 0..n * levels.len() {
        let k = i % levels.len();
        set_simd_cap(levels[k]);
        let start = std::time::Instant::now();
        if stage == "rois" {
            black_box(extract_rois(
                black_box(saliency.view()),
                frame.dim(),
                &det.params().roi,
            ));
        } else {
            black_box(det.detect(black_box(&frame)));
        }
        times[k].push(start.elapsed().as_secs_f64() * 1e6);
    }
    for (level, times) in levels.iter().zip(&mut times) {
        times.sort_by(f64::total_cmp);
        if let (Some(min), Some(median)) = (times.first(), times.get(n / 2)) {
            let q = |f: f64| times[((n as f64 * f) as usize).min(n - 1)];
            eprintln!(
                "{size} {stage} {level:?}: min {min:.1} µs, median {median:.1} µs over {n} runs \
                 (p10 {:.1}, p25 {:.1}, p75 {:.1}, p90 {:.1})",
                q(0.1),
                q(0.25),
                q(0.75),
                q(0.9)
            );
        }
    }
}
