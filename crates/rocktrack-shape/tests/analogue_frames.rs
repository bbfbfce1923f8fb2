//! The detector on frames like the users': two LAB analogue frames (`rocktrack synth --preset
//! lab`, thousands of speckle blobs) and a real Mastcam still, against the plain composition of
//! the spec's stages (`binarize`, full `label_runs`, `filter_blobs`, per-blob border, polygon
//! moments) that the detector's fast path replaces. Every field must be equal, bit for bit.

use std::path::Path;

use ndarray::ArrayView2;
use rocktrack_contour::{
    ChainApprox, PixelPoint, polygon_moments, shape_descriptor, trace_outer_border,
};
use rocktrack_core::Detection;
use rocktrack_segment::{
    Connectivity, Histogram, binarize, filter_blobs, grey_u8_from_frame, label_runs,
    percentile_levels, thresholds_for,
};
use rocktrack_shape::{ShapeDetector, ShapeParams};

const FRAMES: [&str; 3] = [
    "bench/lab/lab_seed1_000001.png",
    "bench/lab/lab_seed1_000031.png",
    "datasets/marsdata/images/img_1101.png",
];

fn fixture_grey(name: &str) -> ndarray::Array2<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name);
    let frame = rocktrack_io::read_frame(&path, &Default::default()).expect("fixture decodes");
    grey_u8_from_frame(&frame)
}

/// The stages one after the other, as the detector ran them before the fast path.
fn reference(p: &ShapeParams, grey: ArrayView2<'_, u8>) -> (Vec<Vec<PixelPoint>>, Vec<Detection>) {
    let hist = Histogram::from_u8(grey);
    let t = thresholds_for(&hist, p.tail, p.mode);
    let mask = binarize(grey, t, p.mode);
    let comps = label_runs(mask.view(), p.connectivity);
    let (h, w) = grey.dim();
    let blobs = filter_blobs(&comps.blobs, p.min_area.pixels_for(w, h), p.max_blobs);
    let mut contours = Vec::new();
    let mut dets = Vec::new();
    for b in &blobs {
        let start = PixelPoint::new(b.first_pixel.x as i32, b.first_pixel.y as i32);
        let c = trace_outer_border(mask.view(), start, ChainApprox::None).unwrap();
        let mut d = b.to_detection();
        d.shape = Some(shape_descriptor(&polygon_moments(&c)));
        dets.push(d);
        contours.push(c);
    }
    (contours, dets)
}

#[test]
fn fast_path_equals_the_composed_stages_on_analogue_frames_and_a_still() {
    for name in FRAMES {
        let grey = fixture_grey(name);
        for max_blobs in [None, Some(8)] {
            let p = ShapeParams {
                max_blobs,
                ..ShapeParams::default()
            };
            let d = ShapeDetector::new(p).unwrap();
            let out = d.detect_u8(grey.view());
            let (contours, dets) = reference(&p, grey.view());
            assert!(!dets.is_empty(), "{name}: the frame has rocks");
            assert_eq!(out.contours, contours, "{name} {max_blobs:?}");
            assert_eq!(out.detections, dets, "{name} {max_blobs:?}");
            let hist = Histogram::from_u8(grey.view());
            assert_eq!(out.levels, percentile_levels(&hist, p.tail), "{name}");
            assert_eq!(
                out.mask,
                binarize(grey.view(), out.thresholds, p.mode),
                "{name}"
            );
            // The mask-level entry point takes the same path.
            let s = d.shapes_of_mask(out.mask.view());
            assert_eq!(s.detections, dets, "{name} {max_blobs:?}");
            assert_eq!(s.blobs, out.blobs, "{name} {max_blobs:?}");
        }
        // The LAB frames are speckle: most components are far below the area filter.
        let mask = binarize(
            grey.view(),
            thresholds_for(
                &Histogram::from_u8(grey.view()),
                ShapeParams::default().tail,
                ShapeParams::default().mode,
            ),
            ShapeParams::default().mode,
        );
        let all = label_runs(mask.view(), Connectivity::Eight).blobs.len();
        assert!(all > 1000, "{name}: {all} components");
    }
}
