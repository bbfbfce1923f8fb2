use super::*;

/// Pseudo-random maps with plateaus (values on a coarse grid), `h · w` samples row-major.
fn plateau_map(h: usize, w: usize, seed: u64, levels: u64, offset: f32) -> Vec<f32> {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..h * w)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % levels) as f32 * 0.75 + offset
        })
        .collect()
}

/// NaN-skipping minimum and maximum.
fn min_max(m: &[f32]) -> (f32, f32) {
    let lo = m
        .iter()
        .filter(|v| !v.is_nan())
        .fold(f32::INFINITY, |a, &b| a.min(b));
    let hi = m
        .iter()
        .filter(|v| !v.is_nan())
        .fold(f32::NEG_INFINITY, |a, &b| a.max(b));
    (lo, hi)
}

/// The plain definition: pixels ≥ their four neighbours and ≥ `v0`; stretched values summed
/// per row in eight `f32` lanes (interior index mod 8, the tail in lane 0), lanes added in
/// `f64`; the raster index of the first maximum equal to `hi`.
fn plain(k: &LocalMaxima<'_>) -> (usize, f64, Option<usize>) {
    let (d, w) = (k.d, k.w);
    let h = d.len() / w;
    let n = w - 2;
    let n8 = n / 8 * 8;
    let (mut count, mut sum, mut first) = (0, 0.0f64, None);
    for y in 1..h - 1 {
        let mut lanes = [0.0f32; 8];
        let mut row_n = 0;
        for i in 0..n {
            let p = y * w + i + 1;
            let v = d[p];
            let max = v >= d[p - w] && v >= d[p + w] && v >= d[p - 1] && v >= d[p + 1];
            if max && v >= k.v0 {
                lanes[if i < n8 { i % 8 } else { 0 }] += (v - k.lo) * k.scale;
                row_n += 1;
                if first.is_none() && v == k.hi {
                    first = Some(p);
                }
            }
        }
        if row_n > 0 {
            count += row_n;
            sum += lanes.iter().map(|&v| f64::from(v)).sum::<f64>();
        }
    }
    (count, sum, first)
}

#[test]
fn local_maxima_paths_agree() {
    use crate::simd::{dispatch_avx2, dispatch_portable, report_levels_not_run};
    report_levels_not_run("local_maxima_paths_agree");
    for (k, &(h, w)) in [
        (3, 3),
        (3, 10),
        (5, 17),
        (13, 27),
        (30, 40),
        (7, 18),
        (9, 11),
        // Interior widths for the groups of sixteen: exactly one, one and a group of
        // eight, two and a tail, several with both; even and odd interior row counts.
        (4, 18),
        (6, 26),
        (3, 26),
        (8, 35),
        (5, 42),
        (11, 57),
        (12, 162),
    ]
    .iter()
    .enumerate()
    {
        for (levels, offset) in [(3, 0.0), (40, 0.5), (1000, 2.0)] {
            let mut m = plateau_map(h, w, k as u64 + 3, levels, offset);
            let (lo, hi) = min_max(&m);
            // The maximum reached again inside, in the tail columns too.
            m[(h / 2) * w + w / 2] = hi;
            m[(h - 2) * w + w - 2] = hi;
            // NaN neighbours (a NaN `l` must fail `v ≥ max(v0, l)`) and a NaN pixel.
            let mut with_nan = m.clone();
            with_nan[(h / 2) * w + w / 2 - 1] = f32::NAN;
            with_nan[(h - 2) * w + w - 3] = f32::NAN;
            with_nan[w + w - 2] = f32::NAN;
            with_nan[(h - 2) * w + 1] = f32::NAN;
            for m in [&m, &with_nan] {
                let d = &m[..];
                for v0 in [lo, (lo + hi) / 2.0, hi, f32::INFINITY] {
                    let kernel = || LocalMaxima {
                        d,
                        w,
                        v0,
                        lo,
                        hi,
                        scale: 10.0 / (hi - lo),
                    };
                    let (n_p, sum_p, first_p) = dispatch_portable(kernel());
                    let (n_d, sum_d, first_d) = plain(&kernel());
                    assert_eq!((n_p, first_p), (n_d, first_d), "{h}x{w} v0 {v0}");
                    assert_eq!(sum_p.to_bits(), sum_d.to_bits(), "{h}x{w} v0 {v0}");
                    // AVX2 where the CPU has it (else the portable loop again: reported).
                    for (n_a, sum_a, first_a) in [dispatch_avx2(kernel()), local_maxima(kernel())] {
                        assert_eq!((n_a, first_a), (n_p, first_p), "{h}x{w} v0 {v0}");
                        assert_eq!(sum_a.to_bits(), sum_p.to_bits(), "{h}x{w} v0 {v0}");
                    }
                }
            }
        }
    }
}

#[test]
fn smallest_passing_is_the_first_passing_value() {
    let (lo, hi) = (0.3f32, 7.9f32);
    let scale = 10.0 / (hi - lo);
    let pass = |v: f32| (v - lo) * scale >= 1.0;
    let t = smallest_passing(lo, hi, f32::NAN, pass);
    assert!(pass(t));
    assert!(!pass(f32::from_bits(t.to_bits() - 1)));
    assert_eq!(smallest_passing(0.0, 1.0, 0.5, |_| true), 0.0);
    assert_eq!(smallest_passing(0.0, 1.0, 0.5, |_| false), f32::INFINITY);
    assert_eq!(smallest_passing(-0.0, 1.0, 0.3, |v| v >= 0.5), 0.5);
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
        let scale = 10.0 / (hi - lo);
        let pass = |v: f32| (v - lo) * scale >= 1.0;
        let want = smallest_passing(lo, hi, f32::NAN, pass);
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
                smallest_passing(lo, hi, guess, pass).to_bits(),
                want.to_bits(),
                "{lo} {hi} {guess}"
            );
        }
    }
}
