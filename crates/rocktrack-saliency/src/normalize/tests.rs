use super::*;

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

/// The defining-order extrema (eight lanes), from `rocktrack-segment`.
fn min_max_reference(map: ArrayView2<'_, f32>) -> (f32, f32) {
    rocktrack_segment::min_max_lanes8(map)
}

/// Pseudo-random maps with plateaus (values on a coarse grid), of shape `(h, w)`.
fn plateau_map(h: usize, w: usize, seed: u64, levels: u64, offset: f32) -> Plane {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    Plane::from_shape_fn((h, w), |_| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % levels) as f32 * 0.75 + offset
    })
}

fn bits(p: &Plane) -> Vec<u32> {
    p.iter().map(|v| v.to_bits()).collect()
}

fn assert_itti_matches_reference(m: &Plane) {
    for include_global_max in [false, true] {
        let method = Normalization::Itti1998 { include_global_max };
        let (fast, fast_stats) = normalize(m.view(), &method);
        let mut slow = m.clone();
        let (lo, hi) = min_max_reference(m.view());
        let slow_stats = itti1998_reference(&mut slow, include_global_max, lo, hi);
        assert_eq!(
            bits(&fast),
            bits(&slow),
            "{:?} {include_global_max}",
            m.dim()
        );
        assert_eq!(fast_stats.n_maxima, slow_stats.n_maxima);
        assert_eq!(
            fast_stats.mean_others.map(f64::to_bits),
            slow_stats.mean_others.map(f64::to_bits)
        );
        assert_eq!(fast_stats.factor.to_bits(), slow_stats.factor.to_bits());
        assert_eq!(fast_stats.min_in.to_bits(), slow_stats.min_in.to_bits());
        assert_eq!(fast_stats.max_in.to_bits(), slow_stats.max_in.to_bits());
    }
}

#[test]
fn fast_itti_matches_the_plain_definition() {
    let shapes = [
        (1, 1),
        (1, 9),
        (9, 1),
        (2, 2),
        (3, 3),
        (3, 10),
        (5, 17),
        (30, 40),
        (24, 32),
        (60, 80),
        (13, 27),
        // Interior widths below, at and just past one group of eight.
        (4, 9),
        (6, 11),
        (5, 12),
        (7, 18),
        (3, 4),
    ];
    for (k, &(h, w)) in shapes.iter().enumerate() {
        for (levels, offset) in [(3, 0.0), (40, 0.5), (1000, -2.0), (7, -1.0e-3)] {
            assert_itti_matches_reference(&plateau_map(h, w, k as u64 + 1, levels, offset));
        }
        assert_itti_matches_reference(&Plane::from_elem((h, w), 4.0));
        // Every interior pixel a maximum but one (full groups of eight set bits).
        let mut m = Plane::from_elem((h, w), 4.0);
        m[[h - 1, w - 1]] = 1.0;
        assert_itti_matches_reference(&m);
        assert_itti_matches_reference(&Plane::zeros((h, w)));
        // Global maximum first reached on the border, then again inside.
        let mut m = plateau_map(h, w, 99, 5, 0.0);
        m[[0, w - 1]] = 50.0;
        if h >= 3 && w >= 3 {
            m[[h / 2, w / 2]] = 50.0;
            m[[h - 2, 1]] = 50.0;
        }
        assert_itti_matches_reference(&m);
        // Only inside, twice.
        if h >= 3 && w >= 3 {
            let mut m = plateau_map(h, w, 7, 5, 0.0);
            m[[1, w - 2]] = 60.0;
            m[[h - 2, 1]] = 60.0;
            assert_itti_matches_reference(&m);
        }
    }
    // A non-standard layout.
    let m = plateau_map(17, 11, 5, 9, 0.0);
    let t = m.t().to_owned();
    let (fast, _) = normalize(m.t(), &ITTI);
    let mut slow = t.clone();
    let (lo, hi) = min_max_reference(t.view());
    itti1998_reference(&mut slow, false, lo, hi);
    assert_eq!(bits(&fast), bits(&slow));
}

#[test]
fn normalize_add_is_normalize_then_add() {
    let methods = [
        ITTI,
        Normalization::Itti1998 {
            include_global_max: true,
        },
        Normalization::Iterative { n_iterations: 2 },
        Normalization::DivideByMax,
    ];
    let mut maps = vec![
        plateau_map(30, 40, 3, 40, 0.5),
        plateau_map(13, 27, 4, 1000, -2.0),
        plateau_map(1, 9, 5, 7, 0.0),
        plateau_map(9, 1, 6, 7, 0.0),
        Plane::from_elem((5, 6), 2.0),
        Plane::zeros((1, 1)),
    ];
    let mut single = Plane::zeros((5, 5));
    single[[2, 2]] = 4.0;
    maps.push(single);
    for m in &maps {
        for method in &methods {
            // Accumulators with −0.0, +0.0 and ordinary sums.
            let mut acc0 = plateau_map(m.dim().0, m.dim().1, 9, 5, -1.0);
            acc0.iter_mut().step_by(3).for_each(|a| *a = -0.0);
            let mut want_acc = acc0.clone();
            let mut want = m.clone();
            let want_stats = normalize_in_place(&mut want, method);
            want_acc += &want;
            let mut got_acc = acc0.clone();
            let mut scratch = m.clone();
            let got_stats = normalize_add(&mut scratch, method, &mut got_acc);
            assert_eq!(bits(&got_acc), bits(&want_acc), "{:?} {method:?}", m.dim());
            assert_eq!(got_stats, want_stats);
            // A non-standard accumulator takes the plain path.
            let mut t_acc = acc0.t().to_owned().reversed_axes();
            let mut scratch = m.clone();
            normalize_add(&mut scratch, method, &mut t_acc);
            assert_eq!(bits(&t_acc), bits(&want_acc));
        }
    }
}

#[test]
fn raw_threshold_is_the_first_passing_value() {
    let (lo, hi) = (0.3f32, 7.9f32);
    let scale = NORM_RANGE / (hi - lo);
    let pass = |v: f32| (v - lo) * scale >= 1.0;
    let t = raw_threshold(lo, hi, f32::NAN, pass);
    assert!(pass(t));
    assert!(!pass(f32::from_bits(t.to_bits() - 1)));
    assert_eq!(raw_threshold(0.0, 1.0, 0.5, |_| true), 0.0);
    assert_eq!(raw_threshold(0.0, 1.0, 0.5, |_| false), f32::INFINITY);
    assert_eq!(raw_threshold(-0.0, 1.0, 0.3, |v| v >= 0.5), 0.5);
    // Any guess (exact, a few ulps either side, far off, outside the range, not a number)
    // gives the result of the plain bisection.
    let mut state = 0x853c_49e6_748f_ea9bu64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % 1_000_000) as f32 / 1000.0
    };
    for _ in 0..300 {
        let (a, b) = (next(), next());
        let (lo, hi) = if a < b { (a, b) } else { (b, a + 1.0) };
        let scale = NORM_RANGE / (hi - lo);
        let pass = |v: f32| (v - lo) * scale >= 1.0;
        let want = raw_threshold(lo, hi, f32::NAN, pass);
        let near = lo + 1.0 / scale;
        let ulps = |k: i32| f32::from_bits(near.to_bits().wrapping_add_signed(k));
        for guess in [
            near,
            ulps(1),
            ulps(-1),
            ulps(3),
            ulps(-5),
            ulps(40),
            ulps(-1000),
            want,
            lo,
            hi,
            (lo + hi) / 2.0,
            -1.0,
            hi + 5.0,
            f32::INFINITY,
        ] {
            assert_eq!(
                raw_threshold(lo, hi, guess, pass).to_bits(),
                want.to_bits(),
                "{lo} {hi} {guess}"
            );
        }
    }
}

#[test]
fn border_before_equals_matches_its_definition() {
    for (h, w) in [(3, 3), (4, 9), (7, 5), (6, 12)] {
        let m = plateau_map(h, w, 11, 4, 0.0);
        let d = m.as_slice().expect("standard layout");
        for hi in [0.0, 0.75, 1.5, 2.25, 9.0] {
            for gy in 1..h - 1 {
                for gx in 1..w - 1 {
                    let want = m.row(0).iter().any(|&v| v == hi)
                        || (1..gy).any(|y| m[[y, 0]] == hi || m[[y, w - 1]] == hi)
                        || m[[gy, 0]] == hi;
                    let got = border_before_equals(d, w, gy * w + gx, hi);
                    assert_eq!(got, want, "{h}x{w} ({gy}, {gx}) {hi}");
                }
            }
        }
    }
}
