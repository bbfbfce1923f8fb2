//! Unit tests of the crate's public building blocks (N(·), the colour channels, ROI
//! extraction) through its public API; the tests of private kernels stay beside them in
//! `src/`.

use rocktrack_core::Plane;
use rocktrack_saliency::{
    ColourMask, Normalization, RoiParams, broadly_tuned, colour_mask, extract_rois, normalize,
};

const ITTI: Normalization = Normalization::Itti1998 {
    include_global_max: false,
};

#[test]
fn flat_map_becomes_zero() {
    let (out, stats) = normalize(Plane::from_elem((4, 4), 3.0).view(), &ITTI);
    assert!(out.iter().all(|v| *v == 0.0));
    assert_eq!(stats.n_maxima, 0);
}

#[test]
fn single_peak_is_multiplied_by_m_squared() {
    let mut m = Plane::zeros((5, 5));
    m[[2, 2]] = 4.0;
    let (out, stats) = normalize(m.view(), &ITTI);
    assert_eq!(stats.n_maxima, 1);
    assert_eq!(stats.factor, 100.0);
    assert_eq!(out[[2, 2]], 1000.0);
}

#[test]
fn other_maxima_mean_excludes_the_global_maximum() {
    // Peaks 10 (global) and 5 after stretching: m̄ = 5 excluding, 7.5 including.
    let mut m = Plane::zeros((5, 7));
    m[[2, 1]] = 2.0;
    m[[2, 5]] = 1.0;
    let (_, ex) = normalize(m.view(), &ITTI);
    assert_eq!(
        (ex.n_maxima, ex.mean_others, ex.factor),
        (2, Some(5.0), 25.0)
    );
    let inc = Normalization::Itti1998 {
        include_global_max: true,
    };
    let (_, inc) = normalize(m.view(), &inc);
    assert_eq!((inc.mean_others, inc.factor), (Some(7.5), 6.25));
}

#[test]
fn border_global_maximum_is_not_excluded() {
    // The global maximum sits on the border: both detected maxima enter the mean.
    let mut m = Plane::zeros((5, 7));
    m[[0, 0]] = 10.0;
    m[[2, 2]] = 4.0;
    m[[2, 5]] = 6.0;
    let (_, s) = normalize(m.view(), &ITTI);
    assert_eq!(s.n_maxima, 2);
    assert_eq!(s.mean_others, Some(5.0));
}

#[test]
fn iterative_and_divide_stay_finite_and_non_negative() {
    let m = Plane::from_shape_fn((12, 16), |(y, x)| ((x * 7 + y * 3) % 11) as f32 - 2.0);
    for method in [
        Normalization::Iterative { n_iterations: 3 },
        Normalization::DivideByMax,
    ] {
        let (out, _) = normalize(m.view(), &method);
        assert!(out.iter().all(|v| v.is_finite() && *v >= 0.0), "{method:?}");
        assert!(out.iter().any(|v| *v > 0.0), "{method:?}");
    }
}

#[test]
fn broadly_tuned_primaries() {
    // Pure red after normalisation (r = 3, g = b = 0).
    assert_eq!(broadly_tuned(3.0, 0.0, 0.0), [3.0, 0.0, 0.0, 0.0]);
    // Yellow: r = g = 1.5 gives Y = 1.5, R = G = 0.75, B = 0.
    assert_eq!(broadly_tuned(1.5, 1.5, 0.0), [0.75, 0.75, 0.0, 1.5]);
    // Grey: every channel 0.
    assert_eq!(broadly_tuned(1.0, 1.0, 1.0), [0.0, 0.0, 0.0, 0.0]);
}

#[test]
fn relative_mask_is_strict_and_exact() {
    // Sums 300 (max), 30 (exactly on the threshold: 10·30 = 300, dropped), 31 (kept).
    let r = ndarray::arr2(&[[100.0f32, 10.0, 11.0]]);
    let g = ndarray::arr2(&[[100.0f32, 10.0, 10.0]]);
    let b = ndarray::arr2(&[[100.0f32, 10.0, 10.0]]);
    let m = colour_mask(r.view(), g.view(), b.view(), ColourMask::Relative);
    assert_eq!(m, ndarray::arr2(&[[true, false, true]]));
    let a = colour_mask(r.view(), g.view(), b.view(), ColourMask::Absolute);
    assert_eq!(a, ndarray::arr2(&[[true, false, false]]));
}

#[test]
fn flat_map_gives_no_roi() {
    let s = Plane::from_elem((4, 5), 2.5);
    let r = extract_rois(s.view(), (16, 20), &RoiParams::default());
    assert!(r.detections.is_empty());
    assert!(r.mask.iter().all(|m| !m));
    assert_eq!(r.level, 0);
}
