//! The public API: parameters, the static mask, masked fractions, filtering and depth.

// Pixel loops index several planes by (x, y); iterators would hide that.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Spec, frame_with_horizon};
use ndarray::{Array2, array};
use rocktrack_core::{BBox, Detection, Point};
use rocktrack_scene::{SceneAnalyzer, SceneError, SceneMask, SceneParams, SkyMode};

fn mask_only(masked: Array2<bool>) -> SceneMask {
    SceneMask {
        masked,
        horizon: None,
        sky_fraction: 0.0,
    }
}

fn det(x: f64, y: f64, w: f64, h: f64) -> Detection {
    Detection::new(
        BBox::new(x, y, w, h).unwrap(),
        Point::new(x + w / 2.0, y + h / 2.0),
        w * h,
    )
}

#[test]
fn defaults_are_the_documented_ones() {
    let p = SceneParams::default();
    assert_eq!(p.sky, SkyMode::Auto);
    assert_eq!(p.max_masked_fraction, 0.5);
    assert_eq!(p.smooth_ratio, 0.5);
    assert_eq!(p.noise_floor, 2.0);
    assert_eq!(p.min_sky_columns, 0.6);
    assert_eq!(p.max_horizon_fraction, 0.75);
    assert_eq!(p.min_contrast, 16.0);
    assert_eq!(p.distinct_texture_ratio, 0.1);
    assert!(SceneAnalyzer::new(p).is_ok());
}

#[test]
fn params_read_from_toml_with_defaults_and_reject_unknown_keys() {
    let p: SceneParams = toml::from_str("sky = \"off\"\nmin_contrast = 30.0").unwrap();
    assert_eq!(p.sky, SkyMode::Off);
    assert_eq!(p.min_contrast, 30.0);
    assert_eq!(p.smooth_ratio, SceneParams::default().smooth_ratio);
    assert!(toml::from_str::<SceneParams>("min_contrst = 3.0").is_err());
    assert!(toml::from_str::<SceneParams>("sky = \"sometimes\"").is_err());
    let back: SceneParams = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
    assert_eq!(back, p);
}

#[test]
fn invalid_params_are_rejected_naming_the_field() {
    let cases: [(&str, SceneParams); 8] = [
        (
            "max_masked_fraction",
            SceneParams {
                max_masked_fraction: 1.5,
                ..Default::default()
            },
        ),
        (
            "max_masked_fraction",
            SceneParams {
                max_masked_fraction: f64::NAN,
                ..Default::default()
            },
        ),
        (
            "smooth_ratio",
            SceneParams {
                smooth_ratio: 0.0,
                ..Default::default()
            },
        ),
        (
            "noise_floor",
            SceneParams {
                noise_floor: -1.0,
                ..Default::default()
            },
        ),
        (
            "min_sky_columns",
            SceneParams {
                min_sky_columns: 0.0,
                ..Default::default()
            },
        ),
        (
            "max_horizon_fraction",
            SceneParams {
                max_horizon_fraction: 1.01,
                ..Default::default()
            },
        ),
        (
            "min_contrast",
            SceneParams {
                min_contrast: f64::INFINITY,
                ..Default::default()
            },
        ),
        (
            "distinct_texture_ratio",
            SceneParams {
                distinct_texture_ratio: 0.6,
                ..Default::default()
            },
        ),
    ];
    for (name, p) in cases {
        match SceneAnalyzer::new(p) {
            Err(SceneError::InvalidParam { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{name}: expected an error, got {other:?}"),
        }
    }
    let msg = SceneAnalyzer::new(SceneParams {
        smooth_ratio: 2.0,
        ..Default::default()
    })
    .unwrap_err()
    .to_string();
    assert_eq!(
        msg,
        "scene parameter smooth_ratio = 2 must be within (0, 1)"
    );
}

#[test]
fn static_mask_of_the_wrong_shape_names_both_shapes() {
    let analyzer = SceneAnalyzer::new(SceneParams::default()).unwrap();
    let grey = Array2::from_elem((48, 64), 100.0f32);
    let wrong = Array2::from_elem((64, 48), false);
    let err = analyzer.analyze(grey.view(), Some(&wrong)).unwrap_err();
    assert_eq!(
        err,
        SceneError::MaskShape {
            frame_height: 48,
            frame_width: 64,
            mask_height: 64,
            mask_width: 48
        }
    );
    let msg = err.to_string();
    assert!(msg.contains("64x48") && msg.contains("48x64"), "{msg}");
}

#[test]
fn static_mask_is_ored_in() {
    let (img, truth) = frame_with_horizon(&Spec::default(), |_| 70.0);
    let mut hardware = Array2::from_elem(img.dim(), false);
    // A mast in the top-right corner and a deck along the bottom.
    for y in 0..120 {
        for x in 280..320 {
            hardware[[y, x]] = true;
        }
    }
    for y in 200..240 {
        for x in 0..320 {
            hardware[[y, x]] = true;
        }
    }
    let analyzer = SceneAnalyzer::new(SceneParams::default()).unwrap();
    let scene = analyzer.analyze(img.view(), Some(&hardware)).unwrap();
    assert!(
        scene.horizon.is_some(),
        "the sky is still found beside the hardware"
    );
    for ((y, x), &m) in scene.masked.indexed_iter() {
        if hardware[[y, x]] {
            assert!(m, "hardware pixel ({x}, {y}) not masked");
        } else if y >= truth[x] {
            assert!(!m, "ground pixel ({x}, {y}) masked");
        }
    }
    // Away from the mast the sky is masked down to near the horizon.
    for x in 0..270 {
        assert!(scene.masked[[66, x]], "sky pixel ({x}, 66) not masked");
    }
    // The sky fraction counts the sky only.
    let sky_px = (0..320)
        .map(|x| (0..240).take_while(|&y| scene.masked[[y, x]]).count())
        .sum::<usize>();
    assert!(scene.sky_fraction > 0.0 && scene.sky_fraction < sky_px as f64 / (240.0 * 320.0));

    let off = SceneAnalyzer::new(SceneParams {
        sky: SkyMode::Off,
        ..Default::default()
    })
    .unwrap();
    let scene = off.analyze(img.view(), Some(&hardware)).unwrap();
    assert_eq!(scene.masked, hardware);
    assert_eq!(scene.sky_fraction, 0.0);
}

#[test]
fn masked_fraction_is_exact_on_small_cases() {
    let m = mask_only(array![
        [true, true, false, false],
        [true, false, false, false],
        [false, false, false, true],
    ]);
    let b = |x, y, w, h| BBox::new(x, y, w, h).unwrap();
    assert_eq!(m.masked_fraction(&b(0.0, 0.0, 4.0, 3.0)), 4.0 / 12.0);
    assert_eq!(m.masked_fraction(&b(0.0, 0.0, 2.0, 2.0)), 3.0 / 4.0);
    assert_eq!(m.masked_fraction(&BBox::from_pixel_range(0, 0, 0, 1)), 1.0);
    assert_eq!(m.masked_fraction(&BBox::from_pixel_range(1, 1, 2, 2)), 0.0);
    // Clipped to the frame: only the corner pixel (3, 2) is inside.
    assert_eq!(m.masked_fraction(&b(3.0, 2.0, 5.0, 5.0)), 1.0);
    assert_eq!(m.masked_fraction(&b(-2.0, -2.0, 3.0, 3.0)), 1.0);
    // Fractional boxes weigh pixels by overlap: [0.5, 1.5) × [0, 1) covers half of (0, 0)
    // and half of (1, 0), both masked; [1.5, 2.5) × [0, 2) covers halves of (1,0), (2,0),
    // (1,1), (2,1), of which only (1, 0) is masked.
    assert_eq!(m.masked_fraction(&b(0.5, 0.0, 1.0, 1.0)), 1.0);
    assert_eq!(m.masked_fraction(&b(1.5, 0.0, 1.0, 2.0)), 0.25);
    assert_eq!(m.masked_fraction(&b(1.0, 0.5, 1.0, 1.0)), 0.5);
    assert_eq!(m.masked_fraction(&b(0.0, 0.5, 1.0, 1.0)), 1.0);
    // Nothing inside the frame, or an empty box.
    assert_eq!(m.masked_fraction(&b(10.0, 10.0, 2.0, 2.0)), 0.0);
    assert_eq!(m.masked_fraction(&b(1.0, 1.0, 0.0, 0.0)), 0.0);
}

#[test]
fn masked_fraction_matches_a_pixel_count_on_a_larger_mask() {
    let masked = Array2::from_shape_fn((37, 53), |(y, x)| {
        common::hash(5, x as u64, y as u64).is_multiple_of(3)
    });
    let m = mask_only(masked.clone());
    for k in 0..200u64 {
        let r = |j| (common::hash(k, j, 1) % 60) as usize;
        let (x0, y0, x1, y1) = (r(1).min(52), r(2).min(36), r(3).min(52), r(4).min(36));
        let (x0, x1, y0, y1) = (x0.min(x1), x0.max(x1), y0.min(y1), y0.max(y1));
        let count = (y0..=y1)
            .flat_map(|y| (x0..=x1).map(move |x| (x, y)))
            .filter(|&(x, y)| masked[[y, x]])
            .count();
        let area = (x1 - x0 + 1) * (y1 - y0 + 1);
        let got = m.masked_fraction(&BBox::from_pixel_range(x0, y0, x1, y1));
        assert!((got - count as f64 / area as f64).abs() < 1e-12, "box {k}");
    }
}

#[test]
fn filter_keeps_order_and_drops_boxes_mostly_masked() {
    // The top 10 rows are masked.
    let m = mask_only(Array2::from_shape_fn((40, 40), |(y, _)| y < 10));
    let dets = vec![
        det(0.0, 20.0, 5.0, 5.0),  // ground
        det(5.0, 0.0, 5.0, 5.0),   // sky: dropped
        det(10.0, 6.0, 4.0, 8.0),  // half masked: kept at 0.5
        det(20.0, 5.0, 4.0, 8.0),  // 5/8 masked: dropped
        det(30.0, 30.0, 5.0, 5.0), // ground
    ];
    let kept = m.filter(dets.clone(), 0.5);
    assert_eq!(
        kept,
        vec![dets[0].clone(), dets[2].clone(), dets[4].clone()]
    );
    assert!(m.keeps(&dets[2].bbox, 0.5) && !m.keeps(&dets[2].bbox, 0.49));
    assert_eq!(m.filter(dets.clone(), 1.0), dets);
    assert_eq!(m.filter(dets.clone(), 0.0).len(), 2);
}

#[test]
fn depth_below_horizon() {
    let (img, _) = frame_with_horizon(&Spec::default(), |_| 60.0);
    let scene = SceneAnalyzer::new(SceneParams::default())
        .unwrap()
        .analyze(img.view(), None)
        .unwrap();
    let hz = scene.horizon.clone().unwrap();
    let at = |x: f64, y: f64| scene.depth_below_horizon(Point::new(x, y));
    assert_eq!(at(100.0, f64::from(hz[100])), 0.0);
    assert!((at(100.0, f64::from(hz[100]) + 24.0) - 0.1).abs() < 1e-9);
    assert!(at(100.0, 0.0) < 0.0);
    // Points off the frame use the nearest column.
    assert_eq!(at(-50.0, 200.0), (200.0 - f64::from(hz[0])) / 240.0);
    assert_eq!(at(1e6, 200.0), (200.0 - f64::from(hz[319])) / 240.0);

    let none = mask_only(Array2::from_elem((100, 50), false));
    assert_eq!(none.depth_below_horizon(Point::new(10.0, 0.0)), 1.0);
    assert_eq!(none.depth_below_horizon(Point::new(10.0, 50.0)), 1.5);
    assert_eq!(
        mask_only(Array2::from_elem((0, 0), false)).depth_below_horizon(Point::new(1.0, 1.0)),
        0.0
    );
}

#[test]
fn horizon_is_interpolated_across_columns_without_sky() {
    // A tall textured rock rises through the sky at columns 144..176.
    let (mut img, truth) = frame_with_horizon(&Spec::default(), |_| 80.0);
    for y in 0..80 {
        for x in 144..176 {
            img[[y, x]] = common::ground(4, x, y, 90.0, 60.0).clamp(0.0, 255.0);
        }
    }
    let scene = SceneAnalyzer::new(SceneParams::default())
        .unwrap()
        .analyze(img.view(), None)
        .unwrap();
    let hz = scene.horizon.as_ref().expect("a sky");
    for x in 146..174 {
        assert!(!scene.masked[[0, x]], "the rock's column {x} is not sky");
        assert!(
            (hz[x] - (truth[x] as f32 - 0.5)).abs() <= 4.0,
            "column {x}: {}",
            hz[x]
        );
    }
    for x in 0..320 {
        for y in truth[x]..240 {
            assert!(!scene.masked[[y, x]]);
        }
    }
}
