//! Parameter handling (serde, validation, presets) and every option of spec §6 running end to
//! end without NaN.

use std::path::Path;

use rocktrack_core::{Frame, Plane, RgbFrame};
use rocktrack_io::{ReadOptions, read_frame};
use rocktrack_saliency::{
    AcrossScaleInterpolation, ColourMask, NormTarget, Normalization, NormalizationOrder, Opponency,
    OrientationFilter, PyramidSize, Rescale, SaliencyDetector, SaliencyError, SaliencyParams,
};

const FRAME: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/opencv/saliency/frames/terrain_512x384_000.png"
);

fn fixture_frame() -> Frame {
    read_frame(Path::new(FRAME), &ReadOptions::default()).expect("fixture frame")
}

fn small_rgb() -> Frame {
    let (h, w) = (96, 128);
    let r = Plane::from_shape_fn((h, w), |(y, x)| ((x * 7 + y * 3) % 200) as f32);
    let g = Plane::from_shape_fn((h, w), |(y, x)| ((x * 2 + y * 5) % 180) as f32 + 20.0);
    let b = Plane::from_shape_fn((h, w), |(y, x)| {
        if (x / 16 + y / 16) % 2 == 0 {
            30.0
        } else {
            160.0
        }
    });
    Frame::Rgb(RgbFrame::new(r, g, b).expect("same shapes"))
}

#[test]
fn defaults_round_trip_and_unknown_fields_are_rejected() {
    let d = SaliencyParams::default();
    let json = serde_json::to_string(&d).expect("serialises");
    let back: SaliencyParams = serde_json::from_str(&json).expect("deserialises");
    assert_eq!(back, d);
    let empty: SaliencyParams = serde_json::from_str("{}").expect("all fields default");
    assert_eq!(empty, d);
    assert!(serde_json::from_str::<SaliencyParams>(r#"{"map_levle": 3}"#).is_err());
    assert!(serde_json::from_str::<SaliencyParams>(r#"{"roi": {"closing": 3}}"#).is_err());
    let port = SaliencyParams::authors_port();
    let back: SaliencyParams =
        serde_json::from_str(&serde_json::to_string(&port).expect("ser")).expect("de");
    assert_eq!(back, port);
}

#[test]
fn tagged_choices_read_with_their_defaults() {
    let p: SaliencyParams = serde_json::from_str(
        r#"{"normalization": {"method": "iterative"}, "orientation": {"filter": "greenspan"},
            "opponency": "literal", "colour_mask": "absolute", "order": "reduce_then_n",
            "across_scale": "nearest", "rescale": "bilinear"}"#,
    )
    .expect("valid config");
    assert_eq!(
        p.normalization,
        Normalization::Iterative { n_iterations: 3 }
    );
    assert_eq!(p.orientation, OrientationFilter::Greenspan { k: 2.6 });
    assert_eq!(p.opponency, Opponency::Literal);
    assert_eq!(p.colour_mask, ColourMask::Absolute);
    assert_eq!(p.order, NormalizationOrder::ReduceThenN);
    assert_eq!(p.across_scale, AcrossScaleInterpolation::Nearest);
    assert_eq!(p.rescale, Rescale::Bilinear);
    let p: SaliencyParams = serde_json::from_str(
        r#"{"normalization": {"method": "itti1998", "include_global_max": true}}"#,
    )
    .expect("valid config");
    assert_eq!(
        p.normalization,
        Normalization::Itti1998 {
            include_global_max: true
        }
    );
}

#[test]
fn invalid_parameters_are_errors_with_context() {
    let bad = |p: SaliencyParams| SaliencyDetector::new(p).expect_err("must be rejected");
    let e = bad(SaliencyParams {
        deltas: vec![3, 5],
        ..SaliencyParams::default()
    });
    assert_eq!(
        e,
        SaliencyError::SurroundOutOfPyramid {
            centre: 4,
            delta: 5,
            surround: 9,
            last: 8
        }
    );
    assert!(e.to_string().contains("4 + 5 = 9"));
    let e = bad(SaliencyParams {
        map_level: 9,
        ..SaliencyParams::default()
    });
    assert!(matches!(
        e,
        SaliencyError::InvalidParameter {
            name: "map_level",
            ..
        }
    ));
    let e = bad(SaliencyParams {
        orientation: OrientationFilter::Gabor {
            period: 7.0,
            sigma: 2.0,
            size: 8,
        },
        ..SaliencyParams::default()
    });
    assert!(matches!(
        e,
        SaliencyError::InvalidParameter {
            name: "orientation.size",
            ..
        }
    ));
    let mut p = SaliencyParams::default();
    p.roi.closing_size = Some(4);
    assert!(matches!(
        bad(p),
        SaliencyError::InvalidParameter {
            name: "roi.closing_size",
            ..
        }
    ));
    let e = bad(SaliencyParams {
        centre_levels: vec![],
        ..SaliencyParams::default()
    });
    assert!(e.to_string().contains("centre_levels"));
}

#[test]
fn every_option_runs_finite_and_non_negative() {
    let frame = small_rgb();
    let base = SaliencyParams::default();
    let variants = [
        SaliencyParams {
            orientation: OrientationFilter::Greenspan { k: 2.6 },
            ..base.clone()
        },
        SaliencyParams {
            normalization: Normalization::Iterative { n_iterations: 3 },
            ..base.clone()
        },
        SaliencyParams {
            normalization: Normalization::Itti1998 {
                include_global_max: true,
            },
            ..base.clone()
        },
        SaliencyParams {
            normalization: Normalization::DivideByMax,
            ..base.clone()
        },
        SaliencyParams {
            opponency: Opponency::Literal,
            colour_mask: ColourMask::Absolute,
            ..base.clone()
        },
        SaliencyParams {
            order: NormalizationOrder::ReduceThenN,
            across_scale: AcrossScaleInterpolation::Nearest,
            rescale: Rescale::Bilinear,
            ..base.clone()
        },
        SaliencyParams {
            centre_levels: vec![1, 2],
            deltas: vec![2],
            map_level: 3,
            across_scale: AcrossScaleInterpolation::BilinearSampleGrid,
            ..base.clone()
        },
        SaliencyParams {
            centre_levels: vec![0, 2],
            deltas: vec![3],
            map_level: 0,
            ..base.clone()
        },
        SaliencyParams {
            pyramid_size: PyramidSize::Floor,
            orientation: OrientationFilter::Greenspan { k: 2.6 },
            ..base.clone()
        },
        SaliencyParams::authors_port(),
    ];
    for p in variants {
        let det = SaliencyDetector::new(p.clone()).expect("valid variant");
        let out = det.detect(&frame);
        let s = &out.result.saliency;
        assert_eq!(s.dim(), out.result.level_dims[p.map_level], "{p:?}");
        assert!(s.iter().all(|v| v.is_finite() && *v >= 0.0), "{p:?}");
        assert!(s.iter().any(|v| *v > 0.0), "{p:?}");
        assert_eq!(out.rois.mask.dim(), frame.dim());
        let n_feature_rows = out
            .result
            .normalization_log
            .iter()
            .filter(|r| matches!(r.target, NormTarget::Feature { .. }))
            .count();
        let pairs = p.centre_levels.len() * p.deltas.len();
        assert_eq!(
            n_feature_rows,
            pairs * (1 + 2 + p.orientations_deg.len()),
            "{p:?}"
        );
    }
}

#[test]
fn authors_port_runs_at_level_1_with_max_normalised_maps() {
    let frame = fixture_frame();
    let det = SaliencyDetector::new(SaliencyParams::authors_port()).expect("preset is valid");
    let out = det.detect(&frame);
    assert_eq!(out.result.saliency.dim(), (192, 256));
    // Divide-by-max: every normalised map peaks at 1, so S ≤ 1.
    let s_max = out.result.saliency.iter().fold(0.0f32, |m, &v| m.max(v));
    assert!(s_max <= 1.0 + 1e-6 && s_max > 0.0, "{s_max}");
    for r in &out.result.normalization_log {
        if r.stats.max_in > 0.0 {
            let want = 1.0 / f64::from(r.stats.max_in);
            assert!((r.stats.factor - want).abs() <= 1e-9 * want, "{r:?}");
        }
    }
    assert!(!out.rois.detections.is_empty());
    // Box-centre centroids.
    for d in &out.rois.detections {
        assert_eq!(d.centroid.x, d.bbox.x + (d.bbox.width - 1.0) / 2.0);
    }
    // The default pipeline on the same frame differs (another level, another N).
    let default = SaliencyDetector::new(SaliencyParams::default())
        .expect("valid")
        .detect(&frame);
    assert_ne!(default.rois.detections.len(), 0);
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let frame = fixture_frame();
    let det = SaliencyDetector::new(SaliencyParams {
        keep_feature_maps: true,
        ..SaliencyParams::default()
    })
    .expect("valid");
    let run = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .expect("pool")
            .install(|| det.detect(&frame))
    };
    let (one, three) = (run(1), run(3));
    assert_eq!(one, three);
}

#[test]
fn pyramid_size_rule_is_selectable() {
    let frame = Frame::Grey(Plane::from_shape_fn((100, 130), |(y, x)| {
        ((x * y) % 97) as f32
    }));
    let dims = |rule| {
        SaliencyDetector::new(SaliencyParams {
            pyramid_size: rule,
            ..SaliencyParams::default()
        })
        .expect("valid")
        .saliency(&frame)
        .level_dims
    };
    let ceil = dims(PyramidSize::Ceil);
    let floor = dims(PyramidSize::Floor);
    assert_eq!(ceil[5], (4, 5));
    assert_eq!(floor[5], (3, 4));
    assert_eq!((ceil[8], floor[8]), ((1, 1), (1, 1)));
}

#[test]
fn grey_frames_omit_colour() {
    let grey = Frame::Grey(Plane::from_shape_fn((64, 64), |(y, x)| {
        ((x ^ y) % 64) as f32 * 4.0
    }));
    let out = SaliencyDetector::new(SaliencyParams::default())
        .expect("valid")
        .saliency(&grey);
    assert!(out.colour.is_none());
    assert!(
        out.normalization_log
            .iter()
            .all(|r| !matches!(r.target, NormTarget::ColourConspicuity))
    );
}
