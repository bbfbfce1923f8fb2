//! Sky and horizon on synthetic frames with a known horizon, and frames without a sky.

// Pixel loops index several planes by (x, y); iterators would hide that.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{Spec, frame_with_horizon, gauss, ground};
use ndarray::Array2;
use rocktrack_scene::{SceneAnalyzer, SceneMask, SceneParams};

fn analyze(img: &Array2<f32>) -> SceneMask {
    SceneAnalyzer::new(SceneParams::default())
        .unwrap()
        .analyze(img.view(), None)
        .unwrap()
}

/// No ground pixel is masked, and the horizon is at most `tol` pixels above the truth in at
/// least `share` of the columns (it is never below it).
fn assert_sky(scene: &SceneMask, first_ground: &[usize], tol: f32, share: f64) {
    let horizon = scene.horizon.as_ref().expect("a sky is found");
    let (h, w) = scene.masked.dim();
    assert_eq!(horizon.len(), w);
    for x in 0..w {
        for y in first_ground[x]..h {
            assert!(!scene.masked[[y, x]], "ground pixel ({x}, {y}) masked");
        }
    }
    let mut close = 0;
    for x in 0..w {
        let sky_rows = (0..h).take_while(|&y| scene.masked[[y, x]]).count();
        // The horizon is the upper edge of the first ground pixel of the mask.
        assert!(
            sky_rows == 0 || horizon[x] == sky_rows as f32 - 0.5,
            "column {x}: horizon {} vs {sky_rows} sky rows",
            horizon[x]
        );
        let truth = first_ground[x] as f32 - 0.5;
        assert!(
            horizon[x] <= truth + 1e-3 || sky_rows == 0,
            "column {x} below the truth"
        );
        if sky_rows > 0 && truth - horizon[x] <= tol {
            close += 1;
        }
    }
    assert!(
        close as f64 >= share * w as f64,
        "only {close} of {w} columns within {tol} px"
    );
    let expected: usize = (0..w)
        .map(|x| (0..h).take_while(|&y| scene.masked[[y, x]]).count())
        .sum();
    assert!((scene.sky_fraction - expected as f64 / (h * w) as f64).abs() < 1e-12);
}

fn assert_no_sky(scene: &SceneMask) {
    assert_eq!(scene.sky_fraction, 0.0);
    assert!(scene.horizon.is_none());
    assert!(scene.masked.iter().all(|&m| !m));
}

#[test]
fn bright_smooth_sky_over_textured_ground() {
    let (img, truth) = frame_with_horizon(&Spec::default(), |_| 70.0);
    let scene = analyze(&img);
    assert_sky(&scene, &truth, 3.0, 0.95);
    assert!(scene.sky_fraction > 0.25 && scene.sky_fraction <= 70.0 / 240.0);
}

#[test]
fn black_sky_over_textured_ground() {
    let spec = Spec {
        sky_top: 0.0,
        noise: 2.0,
        ..Spec::default()
    };
    let (img, truth) = frame_with_horizon(&spec, |_| 90.0);
    let scene = analyze(&img);
    assert_sky(&scene, &truth, 3.0, 0.95);
}

#[test]
fn tilted_horizon() {
    let spec = Spec {
        height: 480,
        width: 640,
        ..Spec::default()
    };
    let (img, truth) = frame_with_horizon(&spec, |x| 80.0 + 0.25 * x as f32);
    let scene = analyze(&img);
    assert_sky(&scene, &truth, 3.0, 0.9);
    let hz = scene.horizon.as_ref().unwrap();
    assert!(hz[600] - hz[40] > 120.0, "the horizon follows the tilt");
}

#[test]
fn bumpy_horizon() {
    let (img, truth) = frame_with_horizon(&Spec::default(), |x| {
        90.0 + 12.0 * (x as f32 * std::f32::consts::TAU / 80.0).sin()
    });
    let scene = analyze(&img);
    assert_sky(&scene, &truth, 3.0, 0.85);
}

#[test]
fn faint_gradient_sky_of_the_grounds_brightness() {
    // The sky brightens from 100 to 124 towards the horizon: no brightness contrast with the
    // ground (mean 110), only its far lower texture tells it apart.
    let spec = Spec {
        sky_top: 100.0,
        sky_gradient: 0.3,
        ..Spec::default()
    };
    let (img, truth) = frame_with_horizon(&spec, |_| 80.0);
    let scene = analyze(&img);
    assert_sky(&scene, &truth, 8.0, 0.95);
}

#[test]
fn noisy_sensor() {
    let spec = Spec {
        noise: 4.0,
        seed: 9,
        ..Spec::default()
    };
    let (img, truth) = frame_with_horizon(&spec, |x| 60.0 + 0.05 * x as f32);
    let scene = analyze(&img);
    assert_sky(&scene, &truth, 3.0, 0.9);
}

#[test]
fn many_random_skies_lose_no_ground() {
    for seed in 0..24u64 {
        let u = |k: u64| (common::hash(seed, k, 77) >> 11) as f32 / (1u64 << 53) as f32;
        let spec = Spec {
            seed,
            sky_top: if seed % 2 == 0 {
                190.0 + 60.0 * u(1)
            } else {
                5.0 * u(1)
            },
            sky_gradient: 0.2 * u(2) - 0.1,
            ground_mean: 80.0 + 60.0 * u(3),
            ground_amp: 30.0 + 60.0 * u(4),
            noise: 3.0 * u(5),
            ..Spec::default()
        };
        let (base, slope, amp, period) = (
            40.0 + 100.0 * u(6),
            u(7) - 0.5,
            10.0 * u(8),
            40.0 + 100.0 * u(9),
        );
        let (img, truth) = frame_with_horizon(&spec, |x| {
            base + slope * (x as f32 - 160.0) * 0.3
                + amp * (x as f32 * std::f32::consts::TAU / period).sin()
        });
        let scene = analyze(&img);
        assert!(
            scene.horizon.is_some(),
            "seed {seed}: no sky found ({spec:?})"
        );
        for x in 0..spec.width {
            for y in truth[x]..spec.height {
                assert!(
                    !scene.masked[[y, x]],
                    "seed {seed}: ground pixel ({x}, {y}) masked"
                );
            }
        }
    }
}

#[test]
fn textured_everywhere_has_no_sky() {
    for seed in 0..4 {
        let img = Array2::from_shape_fn((240, 320), |(y, x)| {
            (ground(seed, x, y, 120.0, 60.0) + gauss(seed + 5, x as u64, y as u64))
                .clamp(0.0, 255.0)
        });
        assert_no_sky(&analyze(&img));
    }
}

#[test]
fn smoother_patch_touching_the_top_is_not_sky() {
    // The top 80 rows of 70 % of the columns carry a quarter of the ground's texture at the
    // same brightness (a dune face, a smooth slab): smoother, but neither far smoother nor
    // brighter.
    let img = Array2::from_shape_fn((240, 320), |(y, x)| {
        let amp = if y < 80 && x < 224 { 15.0 } else { 60.0 };
        (ground(3, x, y, 120.0, amp) + gauss(8, x as u64, y as u64)).clamp(0.0, 255.0)
    });
    assert_no_sky(&analyze(&img));
}

#[test]
fn bright_flat_patch_over_a_third_of_the_top_is_not_sky() {
    // Flat and bright like a sky, but over only 35 % of the columns (a sunlit slab in a
    // close-up): not coherent enough to be a sky.
    let img = Array2::from_shape_fn((240, 320), |(y, x)| {
        let clean = if y < 100 && x < 112 {
            220.0
        } else {
            ground(4, x, y, 110.0, 60.0)
        };
        (clean + gauss(9, x as u64, y as u64)).clamp(0.0, 255.0)
    });
    assert_no_sky(&analyze(&img));
}

#[test]
fn uniformly_smooth_sand_has_no_sky() {
    // Faint texture everywhere (amplitude 4 grey levels, sensor noise σ = 1): the ground is as
    // smooth as any sky could be, and nothing at the top differs from it, so nothing is
    // masked (the documented choice: no sky without a distinct region above a horizon).
    for seed in 0..3 {
        let img = Array2::from_shape_fn((240, 320), |(y, x)| {
            (ground(seed, x, y, 150.0, 4.0) + gauss(seed + 11, x as u64, y as u64))
                .clamp(0.0, 255.0)
        });
        assert_no_sky(&analyze(&img));
    }
}

#[test]
fn sky_reaching_almost_the_bottom_is_rejected() {
    // A smooth band over 85 % of the frame leaves too little ground to compare with.
    let (img, _) = frame_with_horizon(&Spec::default(), |_| 205.0);
    assert_no_sky(&analyze(&img));
}

#[test]
fn sky_mode_off_masks_nothing() {
    let (img, _) = frame_with_horizon(&Spec::default(), |_| 70.0);
    let params = SceneParams {
        sky: rocktrack_scene::SkyMode::Off,
        ..SceneParams::default()
    };
    let scene = SceneAnalyzer::new(params)
        .unwrap()
        .analyze(img.view(), None)
        .unwrap();
    assert_no_sky(&scene);
}

#[test]
fn tiny_and_empty_frames_have_no_sky() {
    for (h, w) in [(0, 0), (0, 10), (10, 0), (20, 200), (200, 20)] {
        let img = Array2::from_elem((h, w), 128.0f32);
        let scene = analyze(&img);
        assert_eq!(scene.masked.dim(), (h, w));
        assert_no_sky(&scene);
    }
}

#[test]
fn analysis_is_deterministic() {
    let (img, _) = frame_with_horizon(
        &Spec {
            noise: 3.0,
            ..Spec::default()
        },
        |x| 60.0 + 0.1 * x as f32,
    );
    assert_eq!(analyze(&img), analyze(&img));
}
