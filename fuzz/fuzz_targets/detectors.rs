//! The shape and saliency detectors (and both trackers) on arbitrary small images: the first
//! two bytes give the size (1..=32 each), the rest the pixels (grey, or RGB when the size
//! byte's top bit is set).
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use rocktrack_core::{Frame, Plane, RgbFrame};
use rocktrack_saliency::{SaliencyDetector, SaliencyParams};
use rocktrack_shape::{ShapeDetector, ShapeParams};
use rocktrack_track::{CentroidParams, CentroidTracker, ShapeTracker, Tracker};

fuzz_target!(|data: &[u8]| {
    static DETECTORS: OnceLock<(SaliencyDetector, ShapeDetector)> = OnceLock::new();
    let (saliency, shape) = DETECTORS.get_or_init(|| {
        (
            SaliencyDetector::new(SaliencyParams::default()).expect("default saliency params"),
            ShapeDetector::new(ShapeParams::default()).expect("default shape params"),
        )
    });
    let [a, b, pixels @ ..] = data else {
        return;
    };
    let (w, h) = ((a & 31) as usize + 1, (b & 31) as usize + 1);
    let colour = a & 0x80 != 0;
    let at = |k: usize| f32::from(pixels.get(k % pixels.len().max(1)).copied().unwrap_or(0));
    let plane = |c: usize| Plane::from_shape_fn((h, w), |(y, x)| at((y * w + x) * 3 + c));
    let frame = if colour {
        Frame::Rgb(RgbFrame::new(plane(0), plane(1), plane(2)).expect("planes share a shape"))
    } else {
        Frame::Grey(plane(0))
    };
    let blobs = shape.detect(&frame);
    let rois = saliency.detect(&frame);
    let mut st = ShapeTracker::new(Default::default(), w).expect("default shape tracker");
    let mut ct = CentroidTracker::new(CentroidParams::default(), w).expect("default tracker");
    for _ in 0..2 {
        let out = st.update(blobs.detections.clone());
        assert_eq!(out.len(), blobs.detections.len());
        let out = ct.update(rois.rois.detections.clone());
        assert_eq!(out.len(), rois.rois.detections.len());
    }
});
