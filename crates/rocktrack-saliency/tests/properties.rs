//! Invariants of the saliency pipeline on arbitrary small frames (≤ 32 px).

use proptest::prelude::*;
use rocktrack_core::{Frame, Plane, RgbFrame};
use rocktrack_saliency::{Normalization, SaliencyDetector, SaliencyParams};
use rocktrack_testkit::arb_rgb_frame;

fn detectors() -> Vec<SaliencyDetector> {
    [
        SaliencyParams::default(),
        SaliencyParams {
            normalization: Normalization::Iterative { n_iterations: 2 },
            ..SaliencyParams::default()
        },
        SaliencyParams::authors_port(),
    ]
    .into_iter()
    .map(|p| SaliencyDetector::new(p).expect("valid"))
    .collect()
}

/// A scale set for ≤ 32 px frames: centres 1 and 2, deltas 1 and 2, maps at level 2 (up to
/// 8×8), so S is not a 1- or 2-pixel map.
fn small_image_params() -> SaliencyParams {
    SaliencyParams {
        centre_levels: vec![1, 2],
        deltas: vec![1, 2],
        map_level: 2,
        ..SaliencyParams::default()
    }
}

/// 8-bit images of `min ..= max` pixels per side: large enough for level 2 to be a map.
fn u8_image_at_least(min: usize, max: usize) -> impl Strategy<Value = ndarray::Array2<u8>> {
    (min..=max, min..=max).prop_flat_map(|(h, w)| {
        prop::collection::vec(any::<u8>(), h * w)
            .prop_map(move |v| ndarray::Array2::from_shape_vec((h, w), v).expect("h*w values"))
    })
}

fn grey_frame(img: &ndarray::Array2<u8>, offset: f32) -> Frame {
    Frame::Grey(img.mapv(|v| f32::from(v) + offset))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn saliency_is_finite_and_non_negative(rgb in arb_rgb_frame(32, 32)) {
        let grey = Frame::Grey(rocktrack_saliency::intensity(rgb.r(), rgb.g(), rgb.b()));
        for frame in [Frame::Rgb(rgb), grey] {
            for det in detectors() {
                let out = det.detect(&frame);
                let maps = [Some(&out.result.saliency), Some(&out.result.intensity),
                    out.result.colour.as_ref(), Some(&out.result.orientation)];
                for m in maps.into_iter().flatten() {
                    prop_assert!(m.iter().all(|v| v.is_finite() && *v >= 0.0));
                }
                // The ROIs partition the foreground mask.
                let fg = out.rois.mask.iter().filter(|m| **m).count() as f64;
                let area: f64 = out.rois.detections.iter().map(|d| d.area).sum();
                prop_assert_eq!(fg, area);
                prop_assert!(out.rois.u8_map.iter().zip(out.rois.mask.iter())
                    .all(|(&v, &m)| m == (v > out.rois.level) || fg == 0.0));
            }
        }
    }

    /// Adding a constant to every channel leaves intensity contrasts and the zero-mean Gabor
    /// responses unchanged; with grey frames, or grey-valued colour frames (whose normalised
    /// chroma is 0 wherever the colour mask lets it through), the ROIs must not move.
    /// (For chromatic frames `r/I` itself changes with the offset, so no such invariance
    /// exists.)
    #[test]
    fn rois_are_invariant_to_a_constant_offset(img in u8_image_at_least(16, 32), k in 1u8..64) {
        let det = SaliencyDetector::new(small_image_params()).expect("valid");
        let max = img.iter().copied().max().unwrap_or(0);
        let k = f32::from(k.min(255 - max));
        let base = det.detect(&grey_frame(&img, 0.0));
        let shifted = det.detect(&grey_frame(&img, k));
        prop_assert_eq!(&base.rois.detections, &shifted.rois.detections);
        let as_rgb = |offset: f32| {
            let p: Plane = img.mapv(|v| f32::from(v) + offset);
            Frame::Rgb(RgbFrame::from_grey(&p))
        };
        let rgb_base = det.detect(&as_rgb(0.0));
        let rgb_shifted = det.detect(&as_rgb(k));
        prop_assert_eq!(&rgb_base.rois.detections, &rgb_shifted.rois.detections);
    }
}
