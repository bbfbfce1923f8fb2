//! The map normalisation operator N(·): Itti, Koch & Niebur 1998 §2.2 (spec §1.5), the
//! iterative difference-of-Gaussians form of Itti & Koch 2001, and the authors' port's
//! division by the maximum (spec §4).

use ndarray::ArrayView2;
use rocktrack_core::Plane;
use rocktrack_kernels::maxima::{LocalMaxima, local_maxima, smallest_passing};
use rocktrack_segment::min_max;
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
            itti1998(map, include_global_max, min_in, max_in, Apply::InPlace)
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

/// Adds `N(map)` to `acc` (same shape): bit for bit `normalize_in_place(map, method)`
/// followed by `acc += map`, but for Itti 1998 the stretched map is never stored: the final
/// scaling is applied inside the accumulation (`acc += (v − lo)·scale`, the same two IEEE
/// operations per sample and the same addition), saving one pass over the map.
///
/// `map` is scratch: afterwards it holds either the rectified input or `N(map)`.
///
/// # Panics
/// If `acc` and `map` differ in shape.
pub(crate) fn normalize_add(map: &mut Plane, method: &Normalization, acc: &mut Plane) -> NormStats {
    assert_eq!(
        map.dim(),
        acc.dim(),
        "normalize_add needs maps of one shape"
    );
    if let (Normalization::Itti1998 { include_global_max }, Some(a)) = (method, acc.as_slice_mut())
    {
        let (min_in, max_in) = min_max(map.view());
        return itti1998(map, *include_global_max, min_in, max_in, Apply::AddTo(a));
    }
    let stats = normalize_in_place(map, method);
    *acc += &*map;
    stats
}

/// What [`itti1998`] does with the normalised map.
enum Apply<'a> {
    /// Store it in place of the input.
    InPlace,
    /// Add it to this standard-layout accumulator of the map's shape.
    AddTo(&'a mut [f32]),
}

/// Itti 1998 N(·), steps 1–5 of spec §1.5.
///
/// Local maxima are found on the rectified values (the stretch is monotone, so the
/// neighbour comparisons are the same). The `M/10` test on the stretched value is monotone
/// in the raw value too, so it becomes one comparison with the smallest raw value that
/// passes ([`smallest_passing`]); the scan is then five comparisons per pixel, and only the
/// (few) detected maxima are stretched to form `m̄`, in the same lanes and order as the
/// plain definition ([`itti1998_reference`]), so the result is bit-identical. The stretch
/// and the weight are then applied in one pass.
fn itti1998(
    map: &mut Plane,
    include_global_max: bool,
    min_in: f32,
    max_in: f32,
    apply: Apply<'_>,
) -> NormStats {
    // Rectified extremes: max(0, ·) is monotone, so they follow from the raw ones.
    let (lo, hi) = (min_in.max(0.0), max_in.max(0.0));
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        match apply {
            Apply::InPlace => map.fill(0.0),
            // Adding the all-zero map (which turns a −0.0 sum into +0.0).
            Apply::AddTo(acc) => acc.iter_mut().for_each(|a| *a += 0.0),
        }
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
    let scale = NORM_RANGE / range;
    // The boundary is near `lo + threshold/scale`.
    let v0 = smallest_passing(lo, hi, lo + threshold / scale, |v| {
        (v - lo) * scale >= threshold
    });
    let mut n_maxima = 0usize;
    let mut sum = 0.0f64;
    // Raster index of the first detected maximum equal to `hi`.
    let mut first_hi: Option<usize> = None;
    if w >= 3 && h >= 3 {
        // Invariant: the map was made standard-layout just above.
        let d = map.as_slice().expect("standard layout");
        (n_maxima, sum, first_hi) = local_maxima(LocalMaxima {
            d,
            w,
            v0,
            lo,
            hi,
            scale,
        });
    }
    // The first pixel attaining the maximum is excluded from the mean iff it is a detected
    // maximum: an interior pixel equal to `hi` always is one, so it is the first detected
    // maximum equal to `hi` unless a border pixel equal to `hi` precedes it.
    let first_global = if include_global_max || n_maxima < 2 {
        None
    } else {
        // Invariant: standard layout (above).
        let d = map.as_slice().expect("standard layout");
        first_hi
            .filter(|&g| !border_before_equals(d, w, g, hi))
            .map(|_| f64::from((hi - lo) * scale))
    };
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
    // Invariant: standard layout (above).
    let data = map.as_slice_mut().expect("standard layout");
    match apply {
        Apply::InPlace => rocktrack_kernels::arith::stretch(data, lo, scale),
        Apply::AddTo(acc) => rocktrack_kernels::arith::add_stretched(acc, data, lo, scale),
    }
    NormStats {
        n_maxima,
        mean_others,
        factor,
        min_in,
        max_in,
    }
}

/// Whether a border pixel before raster index `g` (an interior pixel) of the standard-layout
/// map `d` of width `w` equals `hi`: all of row 0, both end columns of the rows above `g`'s,
/// and column 0 of its row.
fn border_before_equals(d: &[f32], w: usize, g: usize, hi: f32) -> bool {
    let gy = g / w;
    // Branch-free per group of eight, so that it vectorises.
    let row0 = d[..w]
        .chunks(8)
        .any(|c| c.iter().fold(false, |a, &v| a | (v == hi)));
    row0 || d[w..gy * w + 1]
        .chunks(w)
        .any(|row| row[0] == hi || (row.len() == w && row[w - 1] == hi))
}

/// The plain single-pass Itti 1998 N(·) the fast [`itti1998`] must reproduce bit for bit.
#[cfg(test)]
fn itti1998_reference(
    map: &mut Plane,
    include_global_max: bool,
    min_in: f32,
    max_in: f32,
) -> NormStats {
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
    map.mapv_inplace(|v| v.max(0.0));
    let (h, w) = map.dim();
    let scale = NORM_RANGE / range;
    let mut n_maxima = 0usize;
    let mut sum = 0.0f64;
    if w >= 3 && h >= 3 {
        let n = w - 2;
        let n8 = n / 8 * 8;
        for y in 1..h - 1 {
            let mut lane_n = [0u32; 8];
            let mut lane_sum = [0.0f32; 8];
            for i in 0..n {
                let x = i + 1;
                let v = map[[y, x]];
                let sv = (v - lo) * scale;
                let ok = (v >= map[[y - 1, x]])
                    & (v >= map[[y + 1, x]])
                    & (v >= map[[y, x - 1]])
                    & (v >= map[[y, x + 1]])
                    & (sv >= threshold);
                let k = if i < n8 { i % 8 } else { 0 };
                lane_n[k] += u32::from(ok);
                lane_sum[k] += if ok { sv } else { 0.0 };
            }
            n_maxima += lane_n.iter().sum::<u32>() as usize;
            sum += lane_sum.iter().map(|&v| f64::from(v)).sum::<f64>();
        }
    }
    let first_global = if include_global_max || n_maxima < 2 {
        None
    } else {
        let g = map.iter().position(|&v| v == hi);
        g.filter(|&g| {
            let (gy, gx) = (g / w, g % w);
            gy > 0 && gy + 1 < h && gx > 0 && gx + 1 < w
        })
        .map(|_| f64::from((hi - lo) * scale))
    };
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
        let e = rocktrack_pyramid::convolve_preserve_energy(map.view(), &ex);
        let i = rocktrack_pyramid::convolve_preserve_energy(map.view(), &inh);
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

fn max_of(map: ArrayView2<'_, f32>) -> f32 {
    map.iter().fold(0.0f32, |m, &v| m.max(v))
}

#[cfg(test)]
mod tests;
