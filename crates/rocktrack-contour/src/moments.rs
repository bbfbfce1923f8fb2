//! Raster and polygon (Green's theorem) image moments, with central and normalised moments.
//!
//! Spec §2.5; paper eq. 8–9; the formulas and the evaluation order follow OpenCV's
//! `cv::moments` (`imgproc/src/moments.cpp`): spatial moments `m_pq`, central moments `mu_pq`
//! formed from the spatial ones without shifting the origin, and normalised moments
//! `nu_pq = mu_pq / m00^(1 + (p + q) / 2)`.

use std::ops::Range;

use ndarray::ArrayView2;
use rocktrack_core::Point;

use crate::PixelPoint;

/// `f32::EPSILON` as OpenCV's `FLT_EPSILON`: a polygon whose doubled signed area is at most this
/// in magnitude has all-zero moments.
const FLT_EPSILON: f64 = f32::EPSILON as f64;

/// Spatial, central and normalised moments up to order 3, as OpenCV's `cv::Moments`.
///
/// Coordinates are pixel centres (`x` = column, `y` = row). The spatial moments `m_pq` are
/// `Σ x^p y^q` over foreground pixels for [`raster_moments`] and the integral `∬ x^p y^q dA`
/// over the polygon for [`polygon_moments`]; the field docs use the `Σ` form for both. All
/// values are `f64`. An empty region (or a degenerate polygon) has every field 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Moments {
    /// Zeroth spatial moment: pixel count (raster) or unsigned polygon area (contour).
    pub m00: f64,
    /// `Σ x`.
    pub m10: f64,
    /// `Σ y`.
    pub m01: f64,
    /// `Σ x²`.
    pub m20: f64,
    /// `Σ x·y`.
    pub m11: f64,
    /// `Σ y²`.
    pub m02: f64,
    /// `Σ x³`.
    pub m30: f64,
    /// `Σ x²·y`.
    pub m21: f64,
    /// `Σ x·y²`.
    pub m12: f64,
    /// `Σ y³`.
    pub m03: f64,
    /// Central moment `μ20 = m20 − x̄·m10`.
    pub mu20: f64,
    /// Central moment `μ11 = m11 − ȳ·m10`.
    pub mu11: f64,
    /// Central moment `μ02 = m02 − ȳ·m01`.
    pub mu02: f64,
    /// Central moment `μ30 = m30 − x̄(3μ20 + x̄·m10)`.
    pub mu30: f64,
    /// Central moment `μ21 = m21 − x̄(2μ11 + x̄·m01) − ȳ·μ20`.
    pub mu21: f64,
    /// Central moment `μ12 = m12 − ȳ(2μ11 + ȳ·m10) − x̄·μ02`.
    pub mu12: f64,
    /// Central moment `μ03 = m03 − ȳ(3μ02 + ȳ·m01)`.
    pub mu03: f64,
    /// Normalised `η20 = μ20 / m00²`.
    pub nu20: f64,
    /// Normalised `η11 = μ11 / m00²`.
    pub nu11: f64,
    /// Normalised `η02 = μ02 / m00²`.
    pub nu02: f64,
    /// Normalised `η30 = μ30 / m00^2.5`.
    pub nu30: f64,
    /// Normalised `η21 = μ21 / m00^2.5`.
    pub nu21: f64,
    /// Normalised `η12 = μ12 / m00^2.5`.
    pub nu12: f64,
    /// Normalised `η03 = μ03 / m00^2.5`.
    pub nu03: f64,
}

impl Moments {
    /// Completes the central and normalised moments from the ten spatial moments given in the
    /// order `[m00, m10, m01, m20, m11, m02, m30, m21, m12, m03]` (OpenCV's
    /// `completeMomentState`: when `|m00| ≤ f64::EPSILON` the centroid is taken as the origin and
    /// every `nu_pq` is 0).
    pub fn from_spatial(s: [f64; 10]) -> Self {
        let [m00, m10, m01, m20, m11, m02, m30, m21, m12, m03] = s;
        let (mut cx, mut cy, mut inv_m00) = (0.0, 0.0, 0.0);
        if m00.abs() > f64::EPSILON {
            inv_m00 = 1.0 / m00;
            cx = m10 * inv_m00;
            cy = m01 * inv_m00;
        }
        let mu20 = m20 - m10 * cx;
        let mu11 = m11 - m10 * cy;
        let mu02 = m02 - m01 * cy;
        let mu30 = m30 - cx * (3.0 * mu20 + cx * m10);
        let mu11_2 = mu11 + mu11;
        let mu21 = m21 - cx * (mu11_2 + cx * m01) - cy * mu20;
        let mu12 = m12 - cy * (mu11_2 + cy * m10) - cx * mu02;
        let mu03 = m03 - cy * (3.0 * mu02 + cy * m01);
        let inv_sqrt_m00 = inv_m00.abs().sqrt();
        let s2 = inv_m00 * inv_m00;
        let s3 = s2 * inv_sqrt_m00;
        Self {
            m00,
            m10,
            m01,
            m20,
            m11,
            m02,
            m30,
            m21,
            m12,
            m03,
            mu20,
            mu11,
            mu02,
            mu30,
            mu21,
            mu12,
            mu03,
            nu20: mu20 * s2,
            nu11: mu11 * s2,
            nu02: mu02 * s2,
            nu30: mu30 * s3,
            nu21: mu21 * s3,
            nu12: mu12 * s3,
            nu03: mu03 * s3,
        }
    }

    /// All 24 values in OpenCV's dictionary order: `m00 m10 m01 m20 m11 m02 m30 m21 m12 m03`,
    /// `mu20 mu11 mu02 mu30 mu21 mu12 mu03`, `nu20 nu11 nu02 nu30 nu21 nu12 nu03`.
    pub fn to_array(&self) -> [f64; 24] {
        [
            self.m00, self.m10, self.m01, self.m20, self.m11, self.m02, self.m30, self.m21,
            self.m12, self.m03, self.mu20, self.mu11, self.mu02, self.mu30, self.mu21, self.mu12,
            self.mu03, self.nu20, self.nu11, self.nu02, self.nu30, self.nu21, self.nu12, self.nu03,
        ]
    }

    /// The centroid `(m10 / m00, m01 / m00)`, or `None` when `m00` is 0.
    pub fn centroid(&self) -> Option<Point> {
        (self.m00 != 0.0).then(|| Point::new(self.m10 / self.m00, self.m01 / self.m00))
    }
}

/// Moments of the closed polygon through `points` (integer pixel centres), by Green's theorem,
/// as OpenCV's `cv::moments` of an `int32` point array (spec §2.5).
///
/// The polygon is closed from the last point back to the first. The result does not depend on
/// orientation (a negative signed area negates all sums, so `m00` is the unsigned area), and
/// when the doubled signed area is at most `FLT_EPSILON` in magnitude (fewer than three points,
/// collinear points, a back-and-forth path, a self-intersecting figure of zero net area) every
/// moment is 0. A contour traced through pixel centres encloses less than the pixel count: a
/// filled `w × h` block has polygon area `(w − 1)(h − 1)`.
pub fn polygon_moments(points: &[PixelPoint]) -> Moments {
    polygon_moments_by(points.len(), |i| {
        (f64::from(points[i].x), f64::from(points[i].y))
    })
}

/// [`polygon_moments`] for real-valued vertices (OpenCV's `float32` contour input; pass the
/// `f32` values widened to `f64` for parity).
pub fn polygon_moments_f64(points: &[Point]) -> Moments {
    polygon_moments_by(points.len(), |i| (points[i].x, points[i].y))
}

/// Raster moments of the `true` pixels of `mask` (indexed `[y, x]`), as OpenCV's
/// `cv::moments(img, binaryImage = true)`: `m_pq = Σ x^p y^q` over foreground pixel centres
/// (paper eq. 8–9; `m00` is the pixel count).
///
/// The spatial sums are exact: each row is split into foreground runs whose power sums have
/// closed forms, accumulated in 128-bit integers and rounded to `f64` once, so they equal
/// OpenCV's whenever its `f64` sums are exact (any image with `m30`, `m03` < 2^53).
pub fn raster_moments(mask: ArrayView2<'_, bool>) -> Moments {
    let width = mask.ncols();
    let mut spans = Vec::new();
    for (y, row) in mask.rows().into_iter().enumerate() {
        let mut run_start = None;
        for (x, &v) in row.iter().enumerate() {
            match (v, run_start) {
                (true, None) => run_start = Some(x),
                (false, Some(x0)) => {
                    spans.push((y, x0..x));
                    run_start = None;
                }
                _ => {}
            }
        }
        if let Some(x0) = run_start {
            spans.push((y, x0..width));
        }
    }
    span_moments(spans)
}

/// The raster moments of a region given as horizontal spans `(y, x_start..x_end)` of pixels
/// (any order, no pixel twice): the same exact sums as [`raster_moments`] of its mask.
pub fn span_moments(spans: impl IntoIterator<Item = (usize, Range<usize>)>) -> Moments {
    let mut acc = [0u128; 10];
    for (y, xs) in spans {
        // Power sums Σ x^k over the span, k = 0..=3.
        let (a, b) = (power_sums(xs.start as u128), power_sums(xs.end as u128));
        let [s0, s1, s2, s3] = [b[0] - a[0], b[1] - a[1], b[2] - a[2], b[3] - a[3]];
        let y = y as u128;
        acc[0] += s0;
        acc[1] += s1;
        acc[2] += s0 * y;
        acc[3] += s2;
        acc[4] += s1 * y;
        acc[5] += s0 * y * y;
        acc[6] += s3;
        acc[7] += s2 * y;
        acc[8] += s1 * y * y;
        acc[9] += s0 * y * y * y;
    }
    Moments::from_spatial(acc.map(|v| v as f64))
}

/// `[Σ x^0, Σ x^1, Σ x^2, Σ x^3]` over `x in 0..n` (Faulhaber's formulas, exact).
fn power_sums(n: u128) -> [u128; 4] {
    if n == 0 {
        return [0; 4];
    }
    let s1 = n * (n - 1) / 2;
    [n, s1, (n - 1) * n * (2 * n - 1) / 6, s1 * s1]
}

/// Green's-theorem accumulation in OpenCV's evaluation order (`contourMoments`).
fn polygon_moments_by(n: usize, pt: impl Fn(usize) -> (f64, f64)) -> Moments {
    if n == 0 {
        return Moments::default();
    }
    let (mut a00, mut a10, mut a01, mut a20, mut a11) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut a02, mut a30, mut a21, mut a12, mut a03) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut xi_1, mut yi_1) = pt(n - 1);
    let mut xi_12 = xi_1 * xi_1;
    let mut yi_12 = yi_1 * yi_1;
    for i in 0..n {
        let (xi, yi) = pt(i);
        let xi2 = xi * xi;
        let yi2 = yi * yi;
        let dxy = xi_1 * yi - xi * yi_1;
        let xii_1 = xi_1 + xi;
        let yii_1 = yi_1 + yi;
        a00 += dxy;
        a10 += dxy * xii_1;
        a01 += dxy * yii_1;
        a20 += dxy * (xi_1 * xii_1 + xi2);
        a11 += dxy * (xi_1 * (yii_1 + yi_1) + xi * (yii_1 + yi));
        a02 += dxy * (yi_1 * yii_1 + yi2);
        a30 += dxy * xii_1 * (xi_12 + xi2);
        a03 += dxy * yii_1 * (yi_12 + yi2);
        a21 +=
            dxy * (xi_12 * (3.0 * yi_1 + yi) + 2.0 * xi * xi_1 * yii_1 + xi2 * (yi_1 + 3.0 * yi));
        a12 +=
            dxy * (yi_12 * (3.0 * xi_1 + xi) + 2.0 * yi * yi_1 * xii_1 + yi2 * (xi_1 + 3.0 * xi));
        xi_1 = xi;
        yi_1 = yi;
        xi_12 = xi2;
        yi_12 = yi2;
    }
    if a00.abs() <= FLT_EPSILON {
        return Moments::default();
    }
    let sign = if a00 > 0.0 { 1.0 } else { -1.0 };
    let (d2, d6, d12, d24, d20, d60) = (
        sign * 0.5,
        sign * (1.0 / 6.0),
        sign * (1.0 / 12.0),
        sign * (1.0 / 24.0),
        sign * 0.05,
        sign * (1.0 / 60.0),
    );
    Moments::from_spatial([
        a00 * d2,
        a10 * d6,
        a01 * d6,
        a20 * d12,
        a11 * d24,
        a02 * d12,
        a30 * d20,
        a21 * d60,
        a12 * d60,
        a03 * d20,
    ])
}
