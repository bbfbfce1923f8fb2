//! The shape detector on small synthetic frames, and its per-blob border tracing against the
//! full-image Suzuki–Abe follower.

use proptest::prelude::*;

use rocktrack_contour::{
    BorderKind, ChainApprox, PixelPoint, RetrievalMode, find_contours, hu_moments, polygon_moments,
    raster_moments,
};
use rocktrack_core::{Frame, Plane, RgbFrame};
use rocktrack_segment::{Connectivity, MinArea, TailFraction, ThresholdMode};
use rocktrack_shape::{MomentsSource, ShapeDetector, ShapeError, ShapeParams};
use rocktrack_testkit::{arb_mask, mask_from_ascii};

/// A textured soil frame (values 110..=130) with rectangles painted at `value`.
fn soil_with(h: usize, w: usize, rocks: &[(usize, usize, usize, usize, f32)]) -> Plane {
    let mut p = Plane::from_shape_fn((h, w), |(y, x)| 110.0 + ((x * 7 + y * 3) % 21) as f32);
    for &(x, y, rw, rh, v) in rocks {
        for yy in y..y + rh {
            for xx in x..x + rw {
                p[[yy, xx]] = v;
            }
        }
    }
    p
}

fn detector(params: ShapeParams) -> ShapeDetector {
    ShapeDetector::new(params).unwrap()
}

#[track_caller]
fn assert_close(a: &[f64; 7], b: &[f64; 7]) {
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x - y).abs() <= 1e-9 * y.abs().max(1.0) + 1e-12,
            "{a:?} vs {b:?}"
        );
    }
}

#[test]
fn two_rocks_give_two_detections_with_their_boxes() {
    // 64×48 = 3072 px, k = ⌈0.05·3072⌉ = 154: each rock (14×12 = 168 px) fills one tail.
    let grey = soil_with(48, 64, &[(5, 4, 14, 12, 20.0), (40, 30, 14, 12, 240.0)]);
    let out = detector(ShapeParams {
        min_area: MinArea::Pixels(20),
        ..ShapeParams::default()
    })
    .detect(&Frame::Grey(grey));
    assert_eq!((out.levels.t0, out.levels.t1), (20, 240));
    assert_eq!(out.mask.iter().filter(|&&b| b).count(), 2 * 168);
    assert_eq!(out.detections.len(), 2);
    let boxes: Vec<_> = out
        .detections
        .iter()
        .map(|d| (d.bbox.x, d.bbox.y, d.bbox.width, d.bbox.height, d.area))
        .collect();
    assert_eq!(
        boxes,
        [
            (5.0, 4.0, 14.0, 12.0, 168.0),
            (40.0, 30.0, 14.0, 12.0, 168.0)
        ]
    );
    assert_eq!(
        (out.detections[0].centroid.x, out.detections[0].centroid.y),
        (11.5, 9.5)
    );
    // A filled block's border polygon is the (w − 1) × (h − 1) rectangle through pixel
    // centres: h1 = (a² + b²) / (12ab), h2 = ((a² − b²) / (12ab))².
    let (a, b) = (13.0f64, 11.0f64);
    let hu = out.detections[0].shape.unwrap().hu;
    assert!((hu[0] - (a * a + b * b) / (12.0 * a * b)).abs() < 1e-12);
    assert!((hu[1] - ((a * a - b * b) / (12.0 * a * b)).powi(2)).abs() < 1e-12);
    assert_eq!(out.contours[0][0], PixelPoint::new(5, 4));
    assert_eq!(out.contours[0].len(), 2 * (13 + 11));
}

#[test]
fn colour_frames_use_the_cvtcolor_grey() {
    let grey = soil_with(48, 64, &[(5, 4, 14, 12, 20.0), (40, 30, 14, 12, 240.0)]);
    let rgb = RgbFrame::from_grey(&grey);
    let d = detector(ShapeParams::default());
    let a = d.detect(&Frame::Rgb(rgb));
    let b = d.detect(&Frame::Grey(grey));
    assert_eq!(a, b);
}

#[test]
fn uniform_frame_gives_nothing() {
    let d = detector(ShapeParams {
        min_area: MinArea::Pixels(0),
        ..ShapeParams::default()
    });
    let out = d.detect(&Frame::Grey(Plane::from_elem((30, 40), 97.0)));
    assert!(out.levels.is_degenerate());
    assert!(out.mask.iter().all(|&b| !b));
    assert!(out.detections.is_empty());
}

#[test]
fn tiny_blobs_are_filtered() {
    // Two 14×12 rocks and two 2×2 specks of the same values; default A_min at 64×48 is
    // ⌈100 · 3072 / 307200⌉ = 1 px, so use an absolute minimum and max_blobs.
    let rocks = [
        (5, 4, 14, 12, 20.0),
        (40, 30, 14, 12, 240.0),
        (30, 2, 2, 2, 20.0),
        (2, 40, 2, 2, 240.0),
    ];
    let grey = Frame::Grey(soil_with(48, 64, &rocks));
    let all = detector(ShapeParams {
        min_area: MinArea::Pixels(1),
        ..ShapeParams::default()
    })
    .detect(&grey);
    assert_eq!(all.detections.len(), 4);
    let big = detector(ShapeParams {
        min_area: MinArea::Pixels(5),
        ..ShapeParams::default()
    })
    .detect(&grey);
    let xs: Vec<f64> = big.detections.iter().map(|d| d.bbox.x).collect();
    assert_eq!(xs, [5.0, 40.0]);
    let one = detector(ShapeParams {
        min_area: MinArea::Pixels(1),
        max_blobs: Some(1),
        ..ShapeParams::default()
    })
    .detect(&grey);
    // Equal areas: the first in raster order wins.
    assert_eq!(one.detections.len(), 1);
    assert_eq!(one.detections[0].bbox.x, 5.0);
    // The default scaled minimum at 640×480 is 100 px.
    assert_eq!(MinArea::DEFAULT.pixels_for(640, 480), 100);
}

#[test]
fn dark_tail_mode_keeps_only_dark_rocks() {
    let grey = soil_with(48, 64, &[(5, 4, 14, 12, 20.0), (40, 30, 14, 12, 240.0)]);
    let out = detector(ShapeParams {
        mode: ThresholdMode::DarkTail,
        min_area: MinArea::Pixels(20),
        ..ShapeParams::default()
    })
    .detect(&Frame::Grey(grey));
    assert_eq!(out.detections.len(), 1);
    assert_eq!(out.detections[0].bbox.x, 5.0);
}

#[test]
fn mean_std_mode_finds_both_rocks() {
    let grey = soil_with(48, 64, &[(5, 4, 14, 12, 20.0), (40, 30, 14, 12, 240.0)]);
    let out = detector(ShapeParams {
        mode: ThresholdMode::MeanStd { k: 1.645 },
        min_area: MinArea::Pixels(20),
        ..ShapeParams::default()
    })
    .detect(&Frame::Grey(grey));
    // The rocks are far outside μ ± 1.645σ, the soil (110..=130) well inside.
    assert!(
        out.thresholds.t0 > 20 && out.thresholds.t0 < 110,
        "{:?}",
        out.thresholds
    );
    assert!(
        out.thresholds.t1 > 130 && out.thresholds.t1 < 240,
        "{:?}",
        out.thresholds
    );
    let xs: Vec<f64> = out.detections.iter().map(|d| d.bbox.x).collect();
    assert_eq!(xs, [5.0, 40.0]);
}

#[test]
fn raster_moments_source_uses_the_pixels() {
    let mask = mask_from_ascii(
        "
        ..........
        .######...
        .#....#...
        .#....#...
        .######...
        ..........
        ",
    );
    let contour_d = detector(ShapeParams {
        min_area: MinArea::Pixels(0),
        ..ShapeParams::default()
    });
    let raster_d = detector(ShapeParams {
        min_area: MinArea::Pixels(0),
        moments: MomentsSource::Raster,
        ..ShapeParams::default()
    });
    let c = contour_d.shapes_of_mask(mask.view());
    let r = raster_d.shapes_of_mask(mask.view());
    assert_eq!(c.blobs, r.blobs);
    let ring = |(x0, y0, x1, y1)| [(x0, y0), (x0, y1), (x1, y1), (x1, y0)];
    let poly: Vec<_> = ring((1, 1, 6, 4))
        .iter()
        .map(|&(x, y)| PixelPoint::new(x, y))
        .collect();
    assert_close(
        &c.detections[0].shape.unwrap().hu,
        &hu_moments(&polygon_moments(&poly)),
    );
    assert_close(
        &r.detections[0].shape.unwrap().hu,
        &hu_moments(&raster_moments(mask.view())),
    );
    assert_eq!(r.detections[0].area, 16.0);
}

#[test]
fn four_connectivity_traces_each_blob_alone() {
    let mask = mask_from_ascii(
        "
        ##..
        ##..
        ..##
        ..##
        ",
    );
    let d = detector(ShapeParams {
        connectivity: Connectivity::Four,
        min_area: MinArea::Pixels(0),
        ..ShapeParams::default()
    });
    let s = d.shapes_of_mask(mask.view());
    assert_eq!(s.blobs.len(), 2);
    let p = |x, y| PixelPoint::new(x, y);
    assert_eq!(s.contours[0], [p(0, 0), p(0, 1), p(1, 1), p(1, 0)]);
    assert_eq!(s.contours[1], [p(2, 2), p(2, 3), p(3, 3), p(3, 2)]);
    let d8 = detector(ShapeParams {
        min_area: MinArea::Pixels(0),
        ..ShapeParams::default()
    });
    assert_eq!(d8.shapes_of_mask(mask.view()).contours.len(), 1);
}

#[test]
fn invalid_parameters_are_errors() {
    let bad = ShapeDetector::new(ShapeParams {
        mode: ThresholdMode::MeanStd { k: f64::NAN },
        ..ShapeParams::default()
    });
    assert!(matches!(bad, Err(ShapeError::Segment(_))));
    let bad = ShapeDetector::new(ShapeParams {
        min_area: MinArea::FractionOfFrame(-0.1),
        ..ShapeParams::default()
    });
    assert!(bad.is_err());
    let params: ShapeParams =
        serde_json::from_str(r#"{"tail": 0.1, "mode": {"mode": "dark_tail"}, "max_blobs": 8}"#)
            .unwrap();
    assert_eq!(params.tail, TailFraction::from_ratio(1, 10).unwrap());
    assert_eq!(params.max_blobs, Some(8));
    assert!(serde_json::from_str::<ShapeParams>(r#"{"tail": 0.6}"#).is_err());
    assert!(serde_json::from_str::<ShapeParams>(r#"{"colour": 1}"#).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Each blob's border traced in place is exactly the outer border the full-image
    /// Suzuki–Abe follower (RETR_TREE, CHAIN_APPROX_NONE) finds for that component.
    #[test]
    fn per_blob_borders_equal_full_image_borders(mask in arb_mask(32, 32)) {
        let d = detector(ShapeParams { min_area: MinArea::Pixels(0), ..ShapeParams::default() });
        let s = d.shapes_of_mask(mask.view());
        let mut ours = s.contours.clone();
        let mut full: Vec<Vec<PixelPoint>> = find_contours(
            mask.view(),
            RetrievalMode::Tree,
            ChainApprox::None,
        )
        .into_iter()
        .filter(|c| c.kind == BorderKind::Outer)
        .map(|c| c.points)
        .collect();
        let key = |c: &Vec<PixelPoint>| (c[0].y, c[0].x);
        ours.sort_by_key(key);
        full.sort_by_key(key);
        prop_assert_eq!(ours, full);
    }

    /// With 4-connectivity every border point is a pixel of its own blob.
    #[test]
    fn four_connected_borders_stay_on_their_blob(mask in arb_mask(32, 32)) {
        let d = detector(ShapeParams {
            connectivity: Connectivity::Four,
            min_area: MinArea::Pixels(0),
            ..ShapeParams::default()
        });
        let s = d.shapes_of_mask(mask.view());
        let labels = rocktrack_segment::connected_components(mask.view(), Connectivity::Four).labels;
        for (b, c) in s.blobs.iter().zip(&s.contours) {
            for q in c {
                prop_assert_eq!(labels[[q.y as usize, q.x as usize]], b.label);
            }
        }
    }
}
