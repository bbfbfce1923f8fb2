use super::*;
use crate::filter_2d;

#[test]
fn kernels_are_zero_mean_unit_norm() {
    for theta in [0.0, 45.0, 90.0, 135.0, 17.0] {
        let pair = GaborPair::new(&GaborParams::with_theta(theta)).unwrap();
        for k in [pair.even(), pair.odd()] {
            let sum: f64 = k.taps().iter().map(|&v| f64::from(v)).sum();
            let l2: f64 = k.taps().iter().map(|&v| f64::from(v).powi(2)).sum();
            assert!(sum.abs() < 1e-6, "theta {theta}: sum {sum}");
            assert!((l2 - 1.0).abs() < 1e-6, "theta {theta}: l2 {l2}");
        }
    }
}

#[test]
fn invalid_parameters() {
    let mut p = GaborParams {
        size: 8,
        ..GaborParams::default()
    };
    assert!(matches!(
        GaborPair::new(&p),
        Err(PyramidError::InvalidParameter { name: "size", .. })
    ));
    p.size = 1;
    assert!(matches!(
        GaborPair::new(&p),
        Err(PyramidError::DegenerateGabor { size: 1, .. })
    ));
    p = GaborParams {
        sigma: -1.0,
        ..GaborParams::default()
    };
    assert!(matches!(
        GaborPair::new(&p),
        Err(PyramidError::InvalidParameter { name: "sigma", .. })
    ));
}

#[test]
fn plans_follow_the_pairs() {
    let src = Plane::from_shape_fn((11, 14), |(y, x)| ((y * 13 + x * 7) % 17) as f32);
    let set = |thetas: &[f32], size| -> Vec<GaborPair> {
        thetas
            .iter()
            .map(|&t| {
                GaborPair::new(&GaborParams {
                    size,
                    ..GaborParams::with_theta(t)
                })
                .unwrap()
            })
            .collect()
    };
    let (a, b, c) = (set(&[0.0, 45.0], 9), set(&[0.0, 45.0], 7), set(&[0.0], 9));
    for pairs in [&a, &b, &a, &c, &c, &a] {
        let fresh = GaborPlan::new(pairs).energies(src.view(), Border::Reflect101);
        assert_eq!(gabor_energies(src.view(), pairs, Border::Reflect101), fresh);
    }
}

#[test]
fn a_banks_kept_plan_gives_the_free_functions_energies() {
    let src = Plane::from_shape_fn((23, 31), |(y, x)| ((y * 29 + x * 11) % 37) as f32);
    let filter = crate::OrientationFilter::Gabor {
        period: 7.0,
        sigma: 7.0 / 3.0,
        size: 9,
    };
    let bank = crate::OrientationBank::new(&filter, &[0.0, 45.0, 90.0, 135.0]).unwrap();
    for border in [Border::Reflect101, Border::Replicate] {
        let kept = bank
            .gabor_energies(src.view(), border)
            .expect("a Gabor bank");
        let each_call = gabor_energies(src.view(), bank.gabor_pairs(), border);
        assert_eq!(kept.len(), 4);
        assert_eq!(kept, each_call);
    }
    let greenspan =
        crate::OrientationBank::new(&crate::OrientationFilter::Greenspan { k: 2.6 }, &[0.0])
            .unwrap();
    assert!(
        greenspan
            .gabor_energies(src.view(), Border::Reflect101)
            .is_none()
    );
}

#[test]
fn strips_of_rows_match_rows_one_by_one() {
    // The serial body runs the x passes in shared sweeps and the rows in strips (border
    // rows copied into the x planes); the parallel body runs each x pass on its own (border
    // rows filtered from their source rows) and the rows one by one: same bits, for rows
    // as wide as the pitch and narrower, images shorter than the kernel, every border.
    let pairs: Vec<GaborPair> = [0.0, 45.0, 90.0, 135.0]
        .iter()
        .map(|&t| GaborPair::new(&GaborParams::with_theta(t)).unwrap())
        .collect();
    let plan = GaborPlan::new(&pairs);
    for (h, w) in [
        (150, 32),
        (37, 21),
        (9, 16),
        (30, 48),
        (70, 160),
        (1, 5),
        (2, 3),
        (3, 40),
        (5, 17),
    ] {
        let src = Plane::from_shape_fn((h, w), |(y, x)| ((y * 29 + x * 13) % 31) as f32);
        let s = src.as_slice().expect("standard layout");
        for border in [Border::Reflect101, Border::Replicate, Border::Constant(7.0)] {
            fn body<A: Adder>(
                plan: &GaborPlan,
                s: &[f32],
                (h, w): (usize, usize),
                border: Border,
                parallel: bool,
                add: A,
            ) -> Vec<Vec<f32>> {
                let mut scratch = Scratch::default();
                plan.energies_body(s, h, w, border, parallel, parallel, &mut scratch, add)
            }
            let reference = body(&plan, s, (h, w), border, true, PlainAdd);
            let serial = body(&plan, s, (h, w), border, false, PlainAdd);
            assert_eq!(serial, reference, "{h}x{w} {border:?}");
            // Some sums as FMAs (`x · 1 + y`), here and in the dispatched copy: same bits.
            let fma = rocktrack_kernels::simd::FmaAdd::new();
            let fused = body(&plan, s, (h, w), border, false, fma);
            assert_eq!(fused, reference, "{h}x{w} {border:?} FmaAdd");
            assert_eq!(
                GaborPlan::new(&pairs).energies(src.view(), border),
                reference
                    .iter()
                    .map(|p| plane_from_vec(h, w, p.clone()))
                    .collect::<Vec<_>>(),
                "{h}x{w} {border:?} dispatched"
            );
        }
    }
}

#[test]
fn fast_border_paths_match_the_border_module() {
    for border in [Border::Reflect101, Border::Replicate, Border::Constant(3.5)] {
        for n in 1..12usize {
            for p in -30..30isize {
                assert_eq!(border_index(border, p, n), border.index(p, n), "{border:?}");
            }
            let row: Vec<f32> = (0..n).map(|i| i as f32 * 1.5 - 2.0).collect();
            for r in 0..6 {
                let (mut want, mut got) = (vec![0.0; n + 2 * r], vec![1.0; n + 2 * r]);
                pad_row(&row, r, border, &mut want);
                pad_row_fast(&row, r, border, &mut got);
                assert_eq!(got, want, "{border:?} n {n} r {r}");
            }
        }
    }
}

#[test]
fn separable_energy_matches_direct_filtering() {
    let src = Plane::from_shape_fn((13, 17), |(y, x)| ((y * 31 + x * 17) % 23) as f32 * 10.0);
    for theta in [0.0, 45.0, 90.0, 135.0, 30.0] {
        let pair = GaborPair::new(&GaborParams::with_theta(theta)).unwrap();
        for border in [
            Border::Reflect101,
            Border::Replicate,
            Border::Constant(50.0),
        ] {
            let e = filter_2d(src.view(), pair.even(), border);
            let o = filter_2d(src.view(), pair.odd(), border);
            let fast = gabor_energy(src.view(), &pair, border);
            for ((f, a), b) in fast.iter().zip(&e).zip(&o) {
                let want = a.abs() + b.abs();
                assert!(
                    (f - want).abs() < 2e-3,
                    "theta {theta} {border:?}: {f} vs {want}"
                );
            }
        }
    }
}

#[test]
fn mirrored_combines_match_pair_by_pair() {
    // The default orientations pair 45° with 135°, nothing else.
    let pairs: Vec<GaborPair> = [0.0, 45.0, 90.0, 135.0]
        .iter()
        .map(|&t| GaborPair::new(&GaborParams::with_theta(t)).unwrap())
        .collect();
    let plan = GaborPlan::new(&pairs);
    use CombineStep::{Mirror, Single};
    assert_eq!(plan.combine_steps, [Single(0), Mirror(1, 3), Single(2)]);
    // `combine_mirror` gives both pairs' `combine` bit for bit, for 1 to 3 even terms,
    // rows of whole and partial blocks, NaNs and signed zeros among the products.
    let pitch = 48;
    let prods: Vec<Vec<f32>> = (0..6)
        .map(|j| {
            (0..pitch)
                .map(|x| match (j * 7 + x) % 23 {
                    _ if x % 11 == 2 && (j == 0 || j >= 4) => f32::NAN,
                    0 => -0.0,
                    1 => 0.0,
                    v => (v as f32 - 11.0) * 0.37 + j as f32,
                })
                .collect()
        })
        .collect();
    for e in 1..=3 {
        let even_a: Vec<(usize, f32)> = (0..e).map(|k| (k, 0.3 - k as f32 * 0.7)).collect();
        let mut even_b = even_a.clone();
        even_b[e - 1].1 = -even_b[e - 1].1;
        let a = [even_a, vec![(4, 0.45), (5, -1.3)]];
        let b = [even_b, vec![(4, -0.45), (5, -1.3)]];
        assert_eq!(
            plan_combines(&[a.clone(), b.clone()]),
            [Mirror(0, 1)],
            "{e} even terms"
        );
        for w in [48, 37, 16, 5] {
            let (mut got_a, mut got_b) = (vec![1.0; w], vec![1.0; w]);
            combine_mirror(&prods, 0, &a, &mut got_a, &mut got_b);
            let (mut want_a, mut want_b) = (vec![0.0; w], vec![0.0; w]);
            combine(&prods, 0, &a, &mut want_a);
            combine(&prods, 0, &b, &mut want_b);
            // Bits, every NaN as one (Rust does not fix NaN payloads).
            let bits = |v: &[f32]| {
                v.iter()
                    .map(|x| if x.is_nan() { u32::MAX } else { x.to_bits() })
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&got_a), bits(&want_a), "{e} even terms, width {w}");
            assert_eq!(bits(&got_b), bits(&want_b), "{e} even terms, width {w}");
        }
    }
}
