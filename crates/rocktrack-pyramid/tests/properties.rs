//! Property tests (spec §1.2–1.4 invariants): level shapes follow the size rule for every
//! input from 1×1 up (no panic on 1×1 or 1×N), constant planes stay constant, convolution is
//! linear, Gabor kernels are zero-mean with unit norm, the fast paths agree with textbook
//! definitions, and results do not depend on the number of threads.

use ndarray::Array2;
use proptest::prelude::*;
use rocktrack_core::Plane;
use rocktrack_pyramid::{
    Border, GaborPair, GaborParams, Interpolation, Kernel1d, Kernel2d, OrientationFilter, Pyramid,
    PyramidError, SizeRule, convolve_separable, filter_2d, gabor_energy, orientation_pyramids,
    pyr_down, reduce, resize,
};
use rocktrack_testkit::arb_plane;

fn config() -> ProptestConfig {
    ProptestConfig::with_cases(64)
}

fn max_abs(p: &Plane) -> f32 {
    p.iter().fold(0.0f32, |m, v| m.max(v.abs()))
}

/// Textbook reflect-101 REDUCE in f64 (explicit index reflection, 5×5 binomial).
fn reduce_reference(src: &Plane) -> Plane {
    let (h, w) = src.dim();
    let k = [1.0, 4.0, 6.0, 4.0, 1.0].map(|v: f64| v / 16.0);
    let reflect = |p: isize, n: usize| -> usize {
        if n == 1 {
            return 0;
        }
        let period = 2 * (n as isize - 1);
        let q = p.rem_euclid(period);
        (if q >= n as isize { period - q } else { q }) as usize
    };
    Plane::from_shape_fn((h.div_ceil(2), w.div_ceil(2)), |(yo, xo)| {
        let mut acc = 0.0f64;
        for (i, ki) in k.iter().enumerate() {
            for (j, kj) in k.iter().enumerate() {
                let y = reflect(2 * yo as isize + i as isize - 2, h);
                let x = reflect(2 * xo as isize + j as isize - 2, w);
                acc += ki * kj * f64::from(src[[y, x]]);
            }
        }
        acc as f32
    })
}

fn arb_kernel1d() -> impl Strategy<Value = Kernel1d> {
    (0usize..5)
        .prop_flat_map(|r| prop::collection::vec(-1.0f32..1.0, 2 * r + 1))
        .prop_map(|t| Kernel1d::new(t).unwrap())
}

fn arb_border() -> impl Strategy<Value = Border> {
    prop_oneof![
        Just(Border::Reflect101),
        Just(Border::Replicate),
        (-50.0f32..50.0).prop_map(Border::Constant),
    ]
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn level_shapes_follow_the_size_rule(src in arb_plane(32, 32, 0.0, 255.0), floor in any::<bool>()) {
        let (rule, pyr) = if floor {
            let k = Kernel1d::binomial9();
            (SizeRule::Floor, Pyramid::with_kernel(src.view(), 9, &k, SizeRule::Floor))
        } else {
            (SizeRule::Ceil, Pyramid::gaussian(src.view(), 9))
        };
        prop_assert_eq!(pyr.n_levels(), 9);
        let (mut h, mut w) = src.dim();
        for k in 0..9 {
            prop_assert_eq!(pyr.level(k).dim(), (h, w), "level {}", k);
            (h, w) = (rule.reduced(h), rule.reduced(w));
            prop_assert!(h >= 1 && w >= 1);
        }
    }

    #[test]
    fn one_by_n_and_n_by_one_never_panic(n in 1usize..=32, v in 0.0f32..255.0) {
        for shape in [(1, n), (n, 1)] {
            let src = Plane::from_elem(shape, v);
            let pyr = Pyramid::gaussian(src.view(), 9);
            prop_assert_eq!(pyr.level(8).dim(), (1, 1));
            let o = orientation_pyramids(&pyr, &OrientationFilter::default(), &[0.0, 45.0], 0..=8).unwrap();
            prop_assert_eq!(o[1].level(8).dim(), (1, 1));
            let g = orientation_pyramids(&pyr, &OrientationFilter::Greenspan { k: 2.6 }, &[90.0], 0..=8).unwrap();
            prop_assert_eq!(g[0].level(0).dim(), shape);
        }
    }

    #[test]
    fn constant_plane_stays_constant(h in 1usize..=32, w in 1usize..=32, c in 0.0f32..255.0) {
        let src = Plane::from_elem((h, w), c);
        let tol = 1e-6 * c.max(1.0);
        for lev in Pyramid::gaussian(src.view(), 9).levels() {
            prop_assert!(lev.iter().all(|v| (v - c).abs() <= tol), "{:?}", lev);
        }
        let k = Kernel1d::binomial9();
        for lev in Pyramid::with_kernel(src.view(), 9, &k, SizeRule::Floor).levels() {
            prop_assert!(lev.iter().all(|v| (v - c).abs() <= tol));
        }
        for interp in [Interpolation::Bilinear, Interpolation::Nearest] {
            let r = resize(src.view(), (h * 2 + 1, w.div_ceil(2)), interp);
            prop_assert!(r.iter().all(|v| (v - c).abs() <= tol));
        }
        // Zero-mean Gabor kernels give (almost) no energy on a flat plane.
        let pair = GaborPair::new(&GaborParams::with_theta(45.0)).unwrap();
        let e = gabor_energy(src.view(), &pair, Border::Reflect101);
        prop_assert!(max_abs(&e) <= 1e-4 * c.max(1.0), "{}", max_abs(&e));
    }

    #[test]
    fn pyr_down_matches_the_textbook_definition(src in arb_plane(32, 32, 0.0, 255.0)) {
        let want = reduce_reference(&src);
        let got = pyr_down(src.view());
        let generic = reduce(src.view(), &Kernel1d::binomial5(), SizeRule::Ceil);
        prop_assert_eq!(got.dim(), want.dim());
        for ((a, b), c) in got.iter().zip(&generic).zip(&want) {
            prop_assert!((a - c).abs() <= 1e-6 * c.abs().max(1.0), "{} vs {}", a, c);
            prop_assert!((b - c).abs() <= 1e-6 * c.abs().max(1.0), "{} vs {}", b, c);
        }
    }

    #[test]
    fn convolution_is_linear(
        x in arb_plane(24, 24, -100.0, 100.0),
        kx in arb_kernel1d(),
        ky in arb_kernel1d(),
        a in -3.0f32..3.0,
        b in -3.0f32..3.0,
        border in arb_border(),
    ) {
        // y: a second plane of the same shape, derived deterministically from x.
        let y = x.mapv(|v| (v * 0.37).sin() * 80.0);
        let combo = &x * a + &y * b;
        let k2 = Array2::from_shape_fn((ky.taps().len(), kx.taps().len()), |(i, j)| ky.taps()[i] * kx.taps()[j]);
        let k2 = Kernel2d::new(k2).unwrap();
        // Linearity holds for the zero border only (a constant c ≠ 0 is affine).
        let border = match border { Border::Constant(_) => Border::Constant(0.0), other => other };
        let s = |k: &Kernel1d| k.taps().iter().map(|t| t.abs()).sum::<f32>();
        let tol = 1e-5 * s(&kx) * s(&ky) * (a.abs() + b.abs() + 1.0) * 100.0;
        for filt in [0, 1] {
            let f = |p: &Plane| if filt == 0 { convolve_separable(p.view(), &kx, &ky, border) } else { filter_2d(p.view(), &k2, border) };
            let lhs = f(&combo);
            let rhs = &f(&x) * a + &f(&y) * b;
            for (l, r) in lhs.iter().zip(&rhs) {
                prop_assert!((l - r).abs() <= tol, "{} vs {} (tol {})", l, r, tol);
            }
        }
    }

    #[test]
    fn gabor_kernels_are_zero_mean_and_unit_norm(
        theta in 0.0f32..360.0,
        period in 2.0f32..20.0,
        sigma in 0.5f32..6.0,
        half in 1usize..=7,
    ) {
        let p = GaborParams { period, sigma, theta_deg: theta, size: 2 * half + 1 };
        match GaborPair::new(&p) {
            Ok(pair) => {
                for k in [pair.even(), pair.odd()] {
                    let sum: f64 = k.taps().iter().map(|&v| f64::from(v)).sum();
                    let l2: f64 = k.taps().iter().map(|&v| f64::from(v).powi(2)).sum();
                    prop_assert!(sum.abs() < 1e-5, "sum {}", sum);
                    prop_assert!((l2 - 1.0).abs() < 1e-5, "l2 {}", l2);
                }
            }
            // Only a kernel that mean subtraction annihilates may be refused.
            Err(e) => prop_assert!(matches!(e, PyramidError::DegenerateGabor { .. }), "{:?}", e),
        }
    }

    #[test]
    fn fast_gabor_energy_equals_direct_filtering(
        src in arb_plane(32, 32, 0.0, 255.0),
        theta in 0.0f32..180.0,
        border in arb_border(),
    ) {
        let pair = GaborPair::new(&GaborParams::with_theta(theta)).unwrap();
        let e = filter_2d(src.view(), pair.even(), border);
        let o = filter_2d(src.view(), pair.odd(), border);
        let fast = gabor_energy(src.view(), &pair, border);
        let x = max_abs(&src).max(50.0);
        for ((f, a), b) in fast.iter().zip(&e).zip(&o) {
            prop_assert!((f - (a.abs() + b.abs())).abs() <= 4e-6 * 15.0 * x);
        }
    }

    #[test]
    fn resampled_values_stay_within_the_source_range(
        src in arb_plane(32, 32, 0.0, 255.0),
        h in 1usize..=40,
        w in 1usize..=40,
    ) {
        let (lo, hi) = src.iter().fold((f32::MAX, f32::MIN), |(l, u), &v| (l.min(v), u.max(v)));
        let lin = resize(src.view(), (h, w), Interpolation::Bilinear);
        prop_assert!(lin.iter().all(|&v| v >= lo - 1e-4 && v <= hi + 1e-4));
        let nn = resize(src.view(), (h, w), Interpolation::Nearest);
        prop_assert!(nn.iter().all(|v| src.iter().any(|s| s == v)));
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // 300×280 is large enough for the row-parallel paths (≥ 2^15 samples per pass).
    let src = Plane::from_shape_fn((280, 300), |(y, x)| ((x * 31 + y * 17) % 251) as f32);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let pyr = Pyramid::gaussian(src.view(), 9);
            let o = orientation_pyramids(
                &pyr,
                &OrientationFilter::default(),
                &[0.0, 45.0, 90.0, 135.0],
                0..=8,
            )
            .unwrap();
            let g = orientation_pyramids(
                &pyr,
                &OrientationFilter::Greenspan { k: 2.6 },
                &[45.0],
                0..=3,
            )
            .unwrap();
            let k9 = Kernel1d::binomial9();
            let sep = convolve_separable(src.view(), &k9, &k9, Border::Reflect101);
            let up = resize(pyr.level(2), (280, 300), Interpolation::Bilinear);
            (pyr, o, g, sep, up)
        })
    };
    let one = run(1);
    let two = run(2);
    let bits = |p: &Plane| p.iter().map(|v| v.to_bits()).collect::<Vec<u32>>();
    for (a, b) in one.0.levels().iter().zip(two.0.levels()) {
        assert_eq!(bits(a), bits(b));
    }
    for (a, b) in one.1.iter().zip(&two.1) {
        for (x, y) in a.maps().iter().zip(b.maps()) {
            assert_eq!(bits(x), bits(y));
        }
    }
    assert_eq!(
        bits(&one.2[0].level(3).to_owned()),
        bits(&two.2[0].level(3).to_owned())
    );
    assert_eq!(bits(&one.3), bits(&two.3));
    assert_eq!(bits(&one.4), bits(&two.4));
}
