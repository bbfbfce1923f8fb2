//! The map normalisation operator N(·): Itti, Koch & Niebur 1998 §2.2 (spec §1.5), the
//! iterative difference-of-Gaussians form of Itti & Koch 2001, and the authors' port's
//! division by the maximum (spec §4).

use ndarray::{Array2, ArrayView2};
use rocktrack_core::Plane;
use serde::{Deserialize, Serialize};

use crate::params::{NORM_RANGE, Normalization};

/// What one N(·) call saw and did; the rows of the reference's `normalization_log`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NormStats {
    /// Number of detected local maxima (Itti 1998 only; 0 otherwise).
    pub n_maxima: usize,
    /// Mean `m̄` of the maxima used for the weight, `None` with fewer than 2 maxima.
    pub mean_others: Option<f64>,
    /// Factor applied to the stretched map (`(M − m̄)²`, `M²` or 1; for division by the
    /// maximum, `1 / max`).
    pub factor: f64,
    /// Minimum of the map before N.
    pub min_in: f32,
    /// Maximum of the map before N.
    pub max_in: f32,
}

/// Applies `method` to `map`, returning the normalised map and what happened.
///
/// Negative values are rectified first; a flat map (max = min after rectification) becomes
/// all zeros for every method (spec §1.5 step 2), so the output is always finite and ≥ 0 for
/// finite input.
pub fn normalize(map: ArrayView2<'_, f32>, method: &Normalization) -> (Plane, NormStats) {
    let mut out = map.to_owned();
    let stats = normalize_in_place(&mut out, method);
    (out, stats)
}

/// In-place form of [`normalize`].
pub fn normalize_in_place(map: &mut Plane, method: &Normalization) -> NormStats {
    let (min_in, max_in) = min_max(map.view());
    match *method {
        Normalization::Itti1998 { include_global_max } => {
            itti1998(map, include_global_max, min_in, max_in)
        }
        Normalization::Iterative { n_iterations } => {
            iterative(map, n_iterations, min_in, max_in);
            NormStats {
                n_maxima: 0,
                mean_others: None,
                factor: 1.0,
                min_in,
                max_in,
            }
        }
        Normalization::DivideByMax => {
            let factor = if max_in > 0.0 {
                1.0 / f64::from(max_in)
            } else {
                0.0
            };
            let f = factor as f32;
            map.mapv_inplace(|v| v.max(0.0) * f);
            NormStats {
                n_maxima: 0,
                mean_others: None,
                factor,
                min_in,
                max_in,
            }
        }
    }
}

/// Itti 1998 N(·), steps 1–5 of spec §1.5.
///
/// Local maxima are found on the rectified values (the stretch is monotone, so the
/// neighbour comparisons are the same) and only the candidates are stretched to test the
/// `M/10` threshold and form `m̄`; the stretch and the weight are then applied in one pass.
fn itti1998(map: &mut Plane, include_global_max: bool, min_in: f32, max_in: f32) -> NormStats {
    // Rectified extremes: max(0, ·) is monotone, so they follow from the raw ones.
    let (lo, hi) = (min_in.max(0.0), max_in.max(0.0));
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        map.fill(0.0);
        return NormStats {
            n_maxima: 0,
            mean_others: None,
            factor: 1.0,
            min_in,
            max_in,
        };
    }
    let range = hi - lo;
    let threshold = NORM_RANGE / 10.0;
    if !map.is_standard_layout() {
        *map = map.as_standard_layout().to_owned();
    }
    if min_in < 0.0 {
        // Rectify once so the scans below compare plain values.
        map.mapv_inplace(|v| v.max(0.0));
    }
    let (h, w) = map.dim();
    let mut n_maxima = 0usize;
    let mut sum = 0.0f64;
    // The stretched value of the first pixel in raster order attaining the maximum, if that
    // pixel is a detected local maximum.
    let mut first_global: Option<f64> = None;
    {
        // Invariant: the map was made standard-layout just above.
        let d = map.as_slice().expect("standard layout");
        let scale = NORM_RANGE / range;
        let rows = if w >= 3 { 1..h.saturating_sub(1) } else { 0..0 };
        for y in rows {
            let (up, row, down) = (
                &d[(y - 1) * w..y * w],
                &d[y * w..(y + 1) * w],
                &d[(y + 1) * w..(y + 2) * w],
            );
            // Branch-free: count and sum in eight f32 lanes per row (fixed order), rows
            // summed in f64.
            let mut lane_n = [0u32; 8];
            let mut lane_sum = [0.0f32; 8];
            let n = w - 2;
            let (c, l, r, u, dn) = (
                &row[1..w - 1],
                &row[..w - 2],
                &row[2..],
                &up[1..w - 1],
                &down[1..w - 1],
            );
            let mut test = |k: usize, v: f32, l: f32, r: f32, u: f32, dn: f32| {
                let sv = (v - lo) * scale;
                let ok = (v >= u) & (v >= dn) & (v >= l) & (v >= r) & (sv >= threshold);
                lane_n[k] += u32::from(ok);
                lane_sum[k] += if ok { sv } else { 0.0 };
            };
            let n8 = n / 8 * 8;
            for base in (0..n8).step_by(8) {
                let arr = |s: &[f32]| -> [f32; 8] {
                    // Invariant: `base + 8 ≤ n8 ≤ n = s.len()`.
                    s[base..base + 8].try_into().expect("8 values")
                };
                let (cv, lv, rv, uv, dv) = (arr(c), arr(l), arr(r), arr(u), arr(dn));
                for k in 0..8 {
                    test(k, cv[k], lv[k], rv[k], uv[k], dv[k]);
                }
            }
            for i in n8..n {
                test(0, c[i], l[i], r[i], u[i], dn[i]);
            }
            n_maxima += lane_n.iter().sum::<u32>() as usize;
            sum += lane_sum.iter().map(|&v| f64::from(v)).sum::<f64>();
        }
        // The first pixel attaining the maximum is a detected maximum iff it is interior,
        // ≥ its neighbours (it is the maximum) and above the threshold (M ≥ M/10).
        // Only needed when it would be excluded from the mean.
        let global_idx = if include_global_max || n_maxima < 2 {
            None
        } else {
            first_index_of(d, hi)
        };
        if let Some(g) = global_idx {
            let (gy, gx) = (g / w, g % w);
            if gy > 0 && gy + 1 < h && gx > 0 && gx + 1 < w {
                first_global = Some(f64::from((hi - lo) * scale));
            }
        }
    }
    let m = f64::from(NORM_RANGE);
    let (mean_others, factor) = match n_maxima {
        0 => (None, 1.0),
        1 => (None, m * m),
        n => {
            let mean = match (include_global_max, first_global) {
                (false, Some(g)) => (sum - g) / (n - 1) as f64,
                _ => sum / n as f64,
            };
            (Some(mean), (m - mean) * (m - mean))
        }
    };
    let scale = (f64::from(NORM_RANGE) / f64::from(range) * factor) as f32;
    map.mapv_inplace(|v| (v - lo) * scale);
    NormStats {
        n_maxima,
        mean_others,
        factor,
        min_in,
        max_in,
    }
}

/// Itti & Koch 2001 iterative normalisation (spec §1.5, "Iterative alternative"): stretch to
/// `[0, M]`, then `X ← max(0, X + X∗DoG − C_inh)` `n` times.
fn iterative(map: &mut Plane, n_iterations: u32, min_in: f32, max_in: f32) {
    let (lo, hi) = (min_in.max(0.0), max_in.max(0.0));
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        map.fill(0.0);
        return;
    }
    let range = hi - lo;
    map.mapv_inplace(|v| (v.max(0.0) - lo) / range * NORM_RANGE);
    let (h, w) = map.dim();
    let size = h.max(w) as f64;
    let cap = (h.min(w) / 2).saturating_sub(1);
    let ex = gaussian_taps(0.02 * size, 0.5, cap);
    let inh = gaussian_taps(0.25 * size, 1.5, cap);
    for _ in 0..n_iterations {
        let e = separable_preserve_energy(map.view(), &ex);
        let i = separable_preserve_energy(map.view(), &inh);
        let global = 0.02 * max_of(map.view());
        ndarray::Zip::from(&mut *map)
            .and(&e)
            .and(&i)
            .for_each(|x, &e, &i| *x = (*x + e - i - global).max(0.0));
    }
}

/// A 1-D Gaussian with peak `c/(σ√(2π))`, truncated where it drops below 1 % of the peak and
/// at half-width `cap`.
fn gaussian_taps(sigma: f64, c: f64, cap: usize) -> Vec<f32> {
    let sigma = sigma.max(1e-6);
    let peak = c / (sigma * (2.0 * std::f64::consts::PI).sqrt());
    let mut half = 0usize;
    while half < cap {
        let d = (half + 1) as f64;
        if (-(d * d) / (2.0 * sigma * sigma)).exp() < 0.01 {
            break;
        }
        half += 1;
    }
    (0..=2 * half)
        .map(|k| {
            let d = k as f64 - half as f64;
            (peak * (-(d * d) / (2.0 * sigma * sigma)).exp()) as f32
        })
        .collect()
}

/// Separable correlation with `taps` in x and y; near the border the taps that fall outside
/// are dropped and the rest rescaled to the full kernel sum (STB `sepConv2PreserveEnergy`).
fn separable_preserve_energy(src: ArrayView2<'_, f32>, taps: &[f32]) -> Plane {
    let (h, w) = src.dim();
    let half = taps.len() / 2;
    let total: f32 = taps.iter().sum();
    let pass = |get: &dyn Fn(usize) -> f32, n: usize, i: usize| -> f32 {
        let mut acc = 0.0f32;
        let mut used = 0.0f32;
        for (k, &t) in taps.iter().enumerate() {
            let j = i as isize + k as isize - half as isize;
            if j >= 0 && (j as usize) < n {
                acc += t * get(j as usize);
                used += t;
            }
        }
        if used > 0.0 {
            acc * (total / used)
        } else {
            0.0
        }
    };
    let mut tmp = Array2::<f32>::zeros((h, w));
    for y in 0..h {
        for x in 0..w {
            tmp[[y, x]] = pass(&|j| src[[y, j]], w, x);
        }
    }
    let mut out = Array2::<f32>::zeros((h, w));
    for y in 0..h {
        for x in 0..w {
            out[[y, x]] = pass(&|j| tmp[[j, x]], h, y);
        }
    }
    out
}

/// Index of the first element equal to `target`, scanning 16-element chunks with a
/// vectorisable test first.
fn first_index_of(d: &[f32], target: f32) -> Option<usize> {
    let chunk = d
        .chunks(16)
        .position(|c| c.iter().fold(false, |acc, &v| acc | (v == target)))?;
    let start = chunk * 16;
    d[start..]
        .iter()
        .position(|&v| v == target)
        .map(|i| start + i)
}

/// Minimum and maximum of a map (`(0, 0)` for an empty one); NaN values are skipped.
pub(crate) fn min_max(map: ArrayView2<'_, f32>) -> (f32, f32) {
    let mut lo = [f32::INFINITY; 8];
    let mut hi = [f32::NEG_INFINITY; 8];
    let mut scan = |s: &[f32]| {
        // Eight independent lanes of `f32::min`/`max` (NaN-ignoring) vectorise.
        let mut chunks = s.chunks_exact(8);
        for c in &mut chunks {
            for k in 0..8 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        for &v in chunks.remainder() {
            lo[0] = lo[0].min(v);
            hi[0] = hi[0].max(v);
        }
    };
    match map.as_slice() {
        Some(s) => scan(s),
        None => {
            for row in map.rows() {
                scan(&row.to_vec());
            }
        }
    }
    let lo = lo.iter().fold(f32::INFINITY, |a, &b| a.min(b));
    let hi = hi.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
    if lo > hi { (0.0, 0.0) } else { (lo, hi) }
}

fn max_of(map: ArrayView2<'_, f32>) -> f32 {
    map.iter().fold(0.0f32, |m, &v| m.max(v))
}

#[cfg(test)]
mod tests {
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
}
