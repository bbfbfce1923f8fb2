//! The detector gives the same bits on every instruction set `rocktrack_kernels::simd` can take
//! (baseline, AVX2, AVX-512; the levels the CPU lacks fall back to the next narrower one), on
//! a parity frame with dark (colour-masked) pixels and in the authors' port preset.

use std::path::Path;

use rocktrack_io::{ReadOptions, read_frame};
use rocktrack_kernels::simd::{SimdLevel, report_levels_not_run, set_simd_cap};
use rocktrack_saliency::{SaliencyDetection, SaliencyDetector, SaliencyParams};

fn bits(d: &SaliencyDetection) -> (Vec<u32>, Vec<u8>, u8, usize) {
    let s = d.result.saliency.iter().map(|v| v.to_bits()).collect();
    (
        s,
        d.rois.u8_map.iter().copied().collect(),
        d.rois.level,
        d.rois.detections.len(),
    )
}

#[test]
fn every_simd_level_gives_the_same_detection() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/opencv/saliency/frames/terrain_640x480_000.png"
    );
    let frame = read_frame(Path::new(path), &ReadOptions::default()).expect("fixture frame");
    for params in [SaliencyParams::default(), SaliencyParams::authors_port()] {
        let det = SaliencyDetector::new(params).expect("valid preset");
        set_simd_cap(SimdLevel::Baseline);
        let base = det.detect(&frame);
        report_levels_not_run("every_simd_level_gives_the_same_detection");
        for level in SimdLevel::ALL.into_iter().filter(|l| l.is_available()) {
            set_simd_cap(level);
            let got = det.detect(&frame);
            assert_eq!(bits(&got), bits(&base), "{level:?}");
            assert_eq!(got, base, "{level:?}");
        }
        set_simd_cap(SimdLevel::Avx2);
        // Not a vacuous comparison: the frame has ROIs.
        assert!(!base.rois.detections.is_empty());
    }
}
