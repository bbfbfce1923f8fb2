//! Private image primitives tuned for the saliency hot path: half-pixel resize and the fused
//! across-scale difference (REDUCE lives in [`crate::reduce`]).
//!
//! Each reproduces an OpenCV operation to float32 rounding (spec §1.2–§1.4); the parity
//! tests against `rocktrack-pyramid` and the OpenCV references live in the test suite.

use ndarray::{Array2, ArrayView2};
use rocktrack_core::Plane;

use crate::params::AcrossScaleInterpolation;

/// Sampling table of one axis: for each output index, two source indices and the weight of
/// the second (bilinear), or one index with weight 0 (nearest).
pub(crate) struct AxisMap {
    idx0: Vec<usize>,
    idx1: Vec<usize>,
    frac: Vec<f32>,
}

impl AxisMap {
    /// OpenCV `INTER_LINEAR` (`src = (dst + 0.5)·in/out − 0.5`, clamped) or `INTER_NEAREST`
    /// (`src = floor(dst·in/out)`).
    pub(crate) fn new(n_in: usize, n_out: usize, interp: AcrossScaleInterpolation) -> Self {
        let scale = n_in as f64 / n_out as f64;
        let mut idx0 = Vec::with_capacity(n_out);
        let mut idx1 = Vec::with_capacity(n_out);
        let mut frac = Vec::with_capacity(n_out);
        for d in 0..n_out {
            match interp {
                AcrossScaleInterpolation::Bilinear => {
                    let s = (d as f64 + 0.5) * scale - 0.5;
                    let (i0, f) = if s <= 0.0 {
                        (0, 0.0)
                    } else {
                        let i0 = s.floor() as usize;
                        if i0 >= n_in - 1 {
                            (n_in - 1, 0.0)
                        } else {
                            (i0, s - i0 as f64)
                        }
                    };
                    idx0.push(i0);
                    idx1.push((i0 + 1).min(n_in - 1));
                    frac.push(f as f32);
                }
                AcrossScaleInterpolation::BilinearSampleGrid => {
                    let s = (d as f64 * scale).min((n_in - 1) as f64);
                    let i0 = s.floor() as usize;
                    idx0.push(i0);
                    idx1.push((i0 + 1).min(n_in - 1));
                    frac.push((s - i0 as f64) as f32);
                }
                AcrossScaleInterpolation::Nearest => {
                    let i0 = ((d as f64 * scale).floor() as usize).min(n_in - 1);
                    idx0.push(i0);
                    idx1.push(i0);
                    frac.push(0.0);
                }
            }
        }
        Self { idx0, idx1, frac }
    }
}

/// Resizes `src` to `(h, w)` with OpenCV's `INTER_LINEAR` or `INTER_NEAREST` rule.
pub(crate) fn resize(
    src: ArrayView2<'_, f32>,
    (h, w): (usize, usize),
    interp: AcrossScaleInterpolation,
) -> Plane {
    let mut out = Array2::<f32>::zeros((h, w));
    resize_apply(src, &mut out, interp, |_, v| v);
    out
}

/// `out[y, x] = f(out[y, x], resized_src[y, x])`: resizing fused with a pointwise operation so
/// that the across-scale difference needs no intermediate plane.
///
/// Every source row is first resampled horizontally once (sources are the coarser maps, so
/// this is cheap); each output row is then one vectorisable lerp between two of them.
pub(crate) fn resize_apply(
    src: ArrayView2<'_, f32>,
    out: &mut Plane,
    interp: AcrossScaleInterpolation,
    f: impl Fn(f32, f32) -> f32,
) {
    let (h, w) = out.dim();
    let (sh, sw) = src.dim();
    let xm = AxisMap::new(sw, w, interp);
    let ym = AxisMap::new(sh, h, interp);
    // Horizontally resampled source rows, row-major `sh × w`.
    let mut rows = vec![0.0f32; sh * w];
    for (sy, dst) in rows.chunks_exact_mut(w).enumerate() {
        let r = src.row(sy);
        for (x, d) in dst.iter_mut().enumerate() {
            let (a, b, fx) = (xm.idx0[x], xm.idx1[x], xm.frac[x]);
            *d = r[a] + (r[b] - r[a]) * fx;
        }
    }
    for y in 0..h {
        let r0 = &rows[ym.idx0[y] * w..(ym.idx0[y] + 1) * w];
        let r1 = &rows[ym.idx1[y] * w..(ym.idx1[y] + 1) * w];
        let fy = ym.frac[y];
        let mut orow = out.row_mut(y);
        match orow.as_slice_mut() {
            Some(o) => {
                for ((o, &a), &b) in o.iter_mut().zip(r0).zip(r1) {
                    *o = f(*o, a + (b - a) * fy);
                }
            }
            None => {
                for ((o, &a), &b) in orow.iter_mut().zip(r0).zip(r1) {
                    *o = f(*o, a + (b - a) * fy);
                }
            }
        }
    }
}

/// A resize that is never stored: calls `f(y, row)` with each output row in order, so a
/// frame-size upsampling can be consumed row by row (spec §1.7) without a frame-size plane.
pub(crate) struct RowResizer {
    xm: AxisMap,
    ym: AxisMap,
    /// Horizontally resampled source rows, row-major `sh × w`.
    rows: Vec<f32>,
    w: usize,
}

impl RowResizer {
    pub(crate) fn new(
        src: ArrayView2<'_, f32>,
        (h, w): (usize, usize),
        interp: AcrossScaleInterpolation,
    ) -> Self {
        let (sh, sw) = src.dim();
        let xm = AxisMap::new(sw, w, interp);
        let ym = AxisMap::new(sh, h, interp);
        let mut rows = vec![0.0f32; sh * w];
        for (sy, dst) in rows.chunks_exact_mut(w).enumerate() {
            let r = src.row(sy);
            for (x, d) in dst.iter_mut().enumerate() {
                let (a, b, fx) = (xm.idx0[x], xm.idx1[x], xm.frac[x]);
                *d = r[a] + (r[b] - r[a]) * fx;
            }
        }
        Self { xm, ym, rows, w }
    }

    /// Output row `y` into `out` (`w` long).
    pub(crate) fn row(&self, y: usize, out: &mut [f32]) {
        let w = self.w;
        let (i0, i1) = (self.ym.idx0[y], self.ym.idx1[y]);
        let (r0, r1) = (
            &self.rows[i0 * w..(i0 + 1) * w],
            &self.rows[i1 * w..(i1 + 1) * w],
        );
        let fy = self.ym.frac[y];
        for ((o, &a), &b) in out.iter_mut().zip(r0).zip(r1) {
            *o = a + (b - a) * fy;
        }
        debug_assert_eq!(self.xm.idx0.len(), w);
    }

    /// Minimum and maximum of output row `y` without storing it (NaN samples skipped).
    pub(crate) fn row_extrema(&self, y: usize) -> (f32, f32) {
        let w = self.w;
        let (i0, i1) = (self.ym.idx0[y], self.ym.idx1[y]);
        let (r0, r1) = (
            &self.rows[i0 * w..(i0 + 1) * w],
            &self.rows[i1 * w..(i1 + 1) * w],
        );
        let fy = self.ym.frac[y];
        let mut lo = [f32::INFINITY; 8];
        let mut hi = [f32::NEG_INFINITY; 8];
        let (c0, c1) = (r0.chunks_exact(8), r1.chunks_exact(8));
        let (t0, t1) = (c0.remainder(), c1.remainder());
        for (a, b) in c0.zip(c1) {
            for k in 0..8 {
                let v = a[k] + (b[k] - a[k]) * fy;
                lo[k] = lo[k].min(v);
                hi[k] = hi[k].max(v);
            }
        }
        for (&a, &b) in t0.iter().zip(t1) {
            let v = a + (b - a) * fy;
            lo[0] = lo[0].min(v);
            hi[0] = hi[0].max(v);
        }
        (
            lo.iter().fold(f32::INFINITY, |m, &v| m.min(v)),
            hi.iter().fold(f32::NEG_INFINITY, |m, &v| m.max(v)),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rocktrack_pyramid as pyr;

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
                let a = resize(s.view(), (oh, ow), ours);
                let b = pyr::resize(s.view(), (oh, ow), theirs);
                let d = max_abs_diff(&a, &b);
                assert!(d <= 1e-3, "{h}x{w} -> {oh}x{ow} {ours:?}: {d}");
            }
        }
    }
}
