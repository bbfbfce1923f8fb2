//! Real Mars frames (fixtures, no sky), real ground under a pasted synthetic sky, and the
//! procedural analogues of `rocktrack-synth` with their ground-truth rock boxes.

// Pixel loops index several planes by (x, y); iterators would hide that.
#![allow(clippy::needless_range_loop)]

mod common;

use std::path::{Path, PathBuf};

use ndarray::Array2;
use rocktrack_core::Frame;
use rocktrack_scene::{SceneAnalyzer, SceneMask, SceneParams};
use rocktrack_synth::{Preset, Scene};

fn fixture(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(rel)
}

fn grey_of(frame: &Frame) -> Array2<f32> {
    rocktrack_segment::grey_u8_from_frame(frame).mapv(f32::from)
}

fn read_grey(rel: &str) -> Array2<f32> {
    grey_of(&rocktrack_io::read_frame(&fixture(rel), &Default::default()).unwrap())
}

fn analyze(grey: &Array2<f32>) -> SceneMask {
    SceneAnalyzer::new(SceneParams::default())
        .unwrap()
        .analyze(grey.view(), None)
        .unwrap()
}

const REAL: [&str; 7] = [
    "datasets/roboflow/images/rock_503_jpg.rf.de8720a86648661c3a0f9af00101a66c.jpg",
    "datasets/roboflow/images/rock_548_jpg.rf.89d28d10965c2c764c7b43a7bfabd5bf.jpg",
    "datasets/roboflow/images/rock_582_jpg.rf.452c41df31ef7102e15dbe260fa462cf.jpg",
    "datasets/roboflow/images/rock_600_jpg.rf.c6f3df36fac3870d20857f1767862c52.jpg",
    "datasets/marsdata/images/1044_1044MR0045730180204466E01_DXXX.jpg",
    "datasets/marsdata/images/img_1101.png",
    "datasets/marsdata/images/img_538.png",
];

#[test]
fn real_mars_frames_without_sky_lose_no_pixel() {
    // Close-up and oblique ground views: smooth sand, a bright slab at the top border
    // (rock_582), a smooth dune face touching the top border (img_538).
    for rel in REAL {
        let scene = analyze(&read_grey(rel));
        assert_eq!(scene.sky_fraction, 0.0, "{rel}");
        assert!(scene.horizon.is_none(), "{rel}");
        assert!(scene.masked.iter().all(|&m| !m), "{rel}");
    }
}

/// Pastes a sky over the top of a real ground image: rows above `horizon(x)` become
/// `sky(x, y)`. Returns the first ground row of each column.
fn paste_sky(
    grey: &mut Array2<f32>,
    horizon: impl Fn(usize) -> f32,
    sky: impl Fn(usize, usize) -> f32,
) -> Vec<usize> {
    let (h, w) = grey.dim();
    let first: Vec<usize> = (0..w)
        .map(|x| (horizon(x).ceil() as usize).min(h))
        .collect();
    for x in 0..w {
        for y in 0..first[x] {
            grey[[y, x]] = sky(x, y).clamp(0.0, 255.0);
        }
    }
    first
}

fn assert_ground_kept(scene: &SceneMask, first: &[usize], tol: f32, share: f64, what: &str) {
    let hz = scene
        .horizon
        .as_ref()
        .unwrap_or_else(|| panic!("{what}: no sky found"));
    let (h, w) = scene.masked.dim();
    let mut close = 0;
    for x in 0..w {
        for y in first[x]..h {
            assert!(
                !scene.masked[[y, x]],
                "{what}: ground pixel ({x}, {y}) masked"
            );
        }
        if (first[x] as f32 - 0.5 - hz[x]).abs() <= tol {
            close += 1;
        }
    }
    assert!(
        close as f64 >= share * w as f64,
        "{what}: {close} of {w} columns within {tol} px"
    );
}

#[test]
fn real_ground_under_a_pasted_bright_haze_sky() {
    // A Martian haze: bright, a faint vertical gradient, sensor noise; a bumpy horizon.
    let mut grey = read_grey(REAL[1]);
    let first = paste_sky(
        &mut grey,
        |x| 150.0 + 15.0 * (x as f32 / 45.0).sin() + 0.05 * x as f32,
        |x, y| 205.0 + 0.05 * y as f32 + 1.5 * common::gauss(3, x as u64, y as u64),
    );
    let scene = analyze(&grey);
    assert_ground_kept(&scene, &first, 3.0, 0.9, "bright sky over rock_548");
}

#[test]
fn real_ground_under_a_pasted_black_sky() {
    // A lunar sky: black with read noise clipped at 0; a tilted horizon.
    for rel in [REAL[0], REAL[3], REAL[5]] {
        let mut grey = read_grey(rel);
        let first = paste_sky(
            &mut grey,
            |x| 60.0 + 0.1 * x as f32,
            |x, y| 3.0 * common::gauss(4, x as u64, y as u64),
        );
        let scene = analyze(&grey);
        assert_ground_kept(&scene, &first, 3.0, 0.9, rel);
    }
}

/// Renders frames of a preset (with TOML overrides) and checks that no ground-truth rock box
/// is more than 10 % masked; returns the sky fractions.
fn check_preset(preset: Preset, overrides: &str, frames: &[usize]) -> Vec<f64> {
    let params = preset.params().with_overrides(overrides).unwrap();
    let scene = Scene::generate(&params, 1).unwrap();
    let analyzer = SceneAnalyzer::new(SceneParams::default()).unwrap();
    let mut fractions = Vec::new();
    for &i in frames {
        let frame = scene.render_frame(i);
        let grey = grey_of(&Frame::Rgb(frame.image));
        let mask = analyzer.analyze(grey.view(), None).unwrap();
        assert!(!frame.gt.boxes.is_empty(), "{preset:?} frame {i} has rocks");
        for b in &frame.gt.boxes {
            let f = mask.masked_fraction(&b.bbox);
            assert!(
                f <= 0.1,
                "{preset:?} {overrides:?} frame {i}: rock {:?} {f:.3} masked",
                b.id
            );
        }
        fractions.push(mask.sky_fraction);
    }
    fractions
}

#[test]
fn procedural_analogues_keep_their_rocks() {
    // The presets as used by the paper's experiments: LAB and PANGU look down at the ground
    // (no sky in view); SEEKER shows a thin hazy sky whose grey level equals the far ground's
    // (142 against 135-141) and whose texture is sensor noise (0.5× the ground's), which this
    // stage leaves unmasked (see the README's limits).
    for preset in [Preset::Lab, Preset::Pangu, Preset::Seeker] {
        let fractions = check_preset(preset, "", &[0, 25]);
        assert!(
            fractions.iter().all(|&f| f == 0.0),
            "{preset:?}: {fractions:?}"
        );
    }
}

#[test]
fn pangu_raised_to_the_horizon_has_a_black_sky() {
    // PANGU with the camera pitched up: a black, noisy sky over smooth grey regolith.
    for pitch in [15.0, 22.0] {
        let overrides = format!("[camera]\npitch_deg = {pitch}");
        let fractions = check_preset(Preset::Pangu, &overrides, &[0, 30]);
        for f in fractions {
            assert!(f > 0.05, "pitch {pitch}: sky fraction {f}");
        }
    }
}
