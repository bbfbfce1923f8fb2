use super::*;
use crate as pyr;

/// The single-surround form of [`Resampler::combine_each`].
fn resize_combine(
    centre: ArrayView2<'_, f32>,
    surround: ArrayView2<'_, f32>,
    interp: AcrossScaleInterpolation,
    f: impl Fn(f32, f32) -> f32,
) -> Plane {
    let mut planes = Resampler::new().combine_each(centre, &[surround], interp, f);
    planes.pop().expect("one plane")
}

fn sample(h: usize, w: usize) -> Plane {
    Plane::from_shape_fn((h, w), |(y, x)| ((x * 37 + y * 91 + x * y) % 256) as f32)
}

fn max_abs_diff(a: &Plane, b: &Plane) -> f32 {
    assert_eq!(a.dim(), b.dim());
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max)
}

#[test]
fn resize_matches_rocktrack_pyramid() {
    for ((h, w), (oh, ow)) in [((2, 3), (7, 5)), ((5, 4), (40, 30)), ((30, 40), (480, 640))] {
        let s = sample(h, w);
        for (ours, theirs) in [
            (
                AcrossScaleInterpolation::Bilinear,
                pyr::Interpolation::Bilinear,
            ),
            (
                AcrossScaleInterpolation::Nearest,
                pyr::Interpolation::Nearest,
            ),
        ] {
            let a = resample(s.view(), (oh, ow), ours);
            let b = pyr::resize(s.view(), (oh, ow), theirs);
            let d = max_abs_diff(&a, &b);
            assert!(d <= 1e-3, "{h}x{w} -> {oh}x{ow} {ours:?}: {d}");
        }
    }
}

/// A deterministic pseudo-random map; `spread` sets how far values are from `base`.
fn noisy(h: usize, w: usize, seed: u64, base: f32, spread: f32) -> Plane {
    let mut state = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
    Plane::from_shape_fn((h, w), |_| {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let u = (state >> 40) as f32 / (1u64 << 24) as f32;
        base + spread * (u - 0.5)
    })
}

const INTERPS: [AcrossScaleInterpolation; 3] = [
    AcrossScaleInterpolation::Bilinear,
    AcrossScaleInterpolation::BilinearSampleGrid,
    AcrossScaleInterpolation::Nearest,
];

fn assert_extrema_agree(src: &Plane, out: (usize, usize)) {
    for interp in INTERPS {
        let rs = RowResizer::new(src.view(), out, interp);
        let fast = rs.extrema();
        let slow = rs.extrema_brute_force();
        // `==` identifies ±0, the only freedom `extrema` takes.
        assert!(
            fast.0 == slow.0 && fast.1 == slow.1,
            "{:?} -> {out:?} {interp:?}: {fast:?} vs {slow:?}",
            src.dim()
        );
        // And both are the extrema of the stored resize.
        let mut lo = f32::INFINITY;
        let mut hi = f32::NEG_INFINITY;
        let mut row = vec![0.0; out.1];
        for y in 0..out.0 {
            rs.row(y, &mut row);
            for &v in &row {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        assert!(lo == fast.0 && hi == fast.1);
    }
}

#[test]
fn upsample_extrema_match_brute_force() {
    let shapes = [
        ((1, 1), (1, 1)),
        ((1, 1), (7, 9)),
        ((1, 5), (3, 80)),
        ((6, 1), (95, 2)),
        ((2, 2), (32, 32)),
        ((30, 40), (480, 640)),
        ((24, 32), (384, 512)),
        ((7, 9), (5, 4)),
        ((13, 11), (13, 11)),
        ((19, 15), (301, 239)),
    ];
    for (k, &(src, out)) in shapes.iter().enumerate() {
        let seed = k as u64;
        // Plain, large offset (rounding in every lerp), tiny spread, and negative values.
        for (base, spread) in [(100.0, 200.0), (1.0e6, 3.0), (5.0, 1.0e-5), (-3.0, 4.0)] {
            assert_extrema_agree(&noisy(src.0, src.1, seed, base, spread), out);
        }
        // Flat maps and a single spike.
        assert_extrema_agree(&Plane::from_elem(src, 2.5), out);
        assert_extrema_agree(&Plane::zeros(src), out);
        let mut spike = Plane::zeros(src);
        spike[[src.0 / 2, src.1 / 2]] = 1.0;
        assert_extrema_agree(&spike, out);
    }
}

/// `plain_extrema` against the plain definition, with a NaN (either sign, quiet or
/// signalling) at every position of the vector chunks and of the tail.
#[test]
fn plain_extrema_flags_every_nan() {
    let naive = |s: &[f32]| {
        let lo = s
            .iter()
            .filter(|v| !v.is_nan())
            .fold(f32::INFINITY, |m, &v| m.min(v));
        let hi = s
            .iter()
            .filter(|v| !v.is_nan())
            .fold(f32::NEG_INFINITY, |m, &v| m.max(v));
        (lo, hi, s.iter().any(|v| v.is_nan()))
    };
    let nans = [
        f32::NAN,
        -f32::NAN,
        f32::from_bits(0x7f80_0001),
        f32::from_bits(0xff80_0001),
    ];
    for len in 0..27 {
        let base: Vec<f32> = (0..len).map(|i| ((i * 7) % 11) as f32 - 5.0).collect();
        assert_eq!(plain_extrema(&base), naive(&base), "len {len}");
        let mut inf = base.clone();
        if let Some(v) = inf.last_mut() {
            *v = f32::NEG_INFINITY;
            assert_eq!(plain_extrema(&inf), naive(&inf), "len {len}, -inf");
        }
        for at in 0..len {
            for &nan in &nans {
                let mut s = base.clone();
                s[at] = nan;
                let (lo, hi, flag) = plain_extrema(&s);
                let want = naive(&s);
                assert!(flag, "len {len}, NaN {:#x} at {at}", nan.to_bits());
                assert_eq!((lo, hi), (want.0, want.1), "len {len}, NaN at {at}");
            }
        }
    }
}

#[test]
fn upsample_extrema_with_non_finite_samples_fall_back() {
    let mut m = noisy(5, 6, 3, 10.0, 5.0);
    m[[2, 3]] = f32::NAN;
    let rs = RowResizer::new(m.view(), (40, 48), AcrossScaleInterpolation::Bilinear);
    let (fast, slow) = (rs.extrema(), rs.extrema_brute_force());
    assert!(fast.0 == slow.0 && fast.1 == slow.1);
    m[[2, 3]] = f32::INFINITY;
    let rs = RowResizer::new(m.view(), (40, 48), AcrossScaleInterpolation::Bilinear);
    let (fast, slow) = (rs.extrema(), rs.extrema_brute_force());
    assert_eq!(fast.1.to_bits(), slow.1.to_bits());
    assert_eq!(fast.0.is_nan(), slow.0.is_nan());
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
    #[test]
    fn upsample_extrema_match_brute_force_prop(
        sh in 1usize..8, sw in 1usize..8, oh in 1usize..32, ow in 1usize..32,
        seed in 0u64..1000, base in -1.0e4f32..1.0e4, spread in 1.0e-4f32..1.0e3,
    ) {
        assert_extrema_agree(&noisy(sh, sw, seed, base, spread), (oh, ow));
    }
}

#[test]
fn resample_rows_equals_per_output_lerp() {
    for sw in [1usize, 2, 3, 5, 10, 20, 40] {
        for w in [1usize, 3, 7, 8, 9, 15, 16, 17, 40, 80, 160, 13] {
            let src = noisy(3, sw, (sw * 1000 + w) as u64, 1.0, 30.0);
            for interp in INTERPS {
                let xm = AxisMap::new(sw, w, interp);
                let rows = resample_rows(src.view(), &xm);
                for y in 0..3 {
                    for d in 0..w {
                        let (ra, rb) = (src[[y, xm.idx0[d]]], src[[y, xm.idx1[d]]]);
                        let want = ra + (rb - ra) * xm.frac[d];
                        assert_eq!(
                            rows[y * w + d].to_bits(),
                            want.to_bits(),
                            "{sw} -> {w} {interp:?} at ({y}, {d})"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn combine_each_equals_one_call_per_surround() {
    let c = noisy(30, 41, 21, 3.0, 50.0);
    let ss = [
        noisy(4, 6, 22, 2.0, 40.0),
        noisy(2, 3, 23, 1.0, 9.0),
        noisy(30, 41, 24, 0.0, 5.0),
    ];
    let views: Vec<_> = ss.iter().map(|s| s.view()).collect();
    let bits = |p: &Plane| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    for interp in INTERPS {
        for k in 0..=views.len() {
            let got =
                Resampler::new().combine_each(c.view(), &views[..k], interp, |c, s| (c - s).abs());
            assert_eq!(got.len(), k);
            for (g, s) in got.iter().zip(&views) {
                let want = resize_combine(c.view(), *s, interp, |c, s| (c - s).abs());
                assert_eq!(bits(g), bits(&want), "{interp:?} {:?}", s.dim());
            }
        }
    }
}

#[test]
fn combine_equals_resize_apply_on_a_copy() {
    for (centre, surround) in [((120, 160), (15, 20)), ((7, 5), (2, 3)), ((1, 9), (1, 2))] {
        let c = noisy(centre.0, centre.1, 11, 3.0, 50.0);
        let s = noisy(surround.0, surround.1, 12, 2.0, 40.0);
        for interp in INTERPS {
            let mut want = c.clone();
            Resampler::new().resize_apply(s.view(), &mut want, interp, |c, s| (c - s).abs());
            let got = resize_combine(c.view(), s.view(), interp, |c, s| (c - s).abs());
            let bits = |p: &Plane| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&got), bits(&want), "{centre:?} {interp:?}");
            // A non-contiguous centre.
            let ct = c.t().to_owned();
            let mut want = ct.t().to_owned();
            Resampler::new().resize_apply(s.view(), &mut want, interp, |c, s| (c + s).abs());
            let got = resize_combine(ct.t(), s.view(), interp, |c, s| (c + s).abs());
            assert_eq!(bits(&got), bits(&want));
        }
    }
}
