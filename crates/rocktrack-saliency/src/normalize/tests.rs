use super::*;

const ITTI: Normalization = Normalization::Itti1998 {
    include_global_max: false,
};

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
