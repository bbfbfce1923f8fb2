//! Resampling with OpenCV `resize` semantics and the across-scale difference `A ⊖ B` of
//! Itti, Koch & Niebur 1998 (spec §1.4 interpolation DEFAULT, §1.6).

use ndarray::{ArrayView2, Zip};
use rocktrack_core::Plane;

use crate::convolve::{as_slice, contiguous, for_each_row, plane_from_vec};

/// Interpolation rule of [`resize`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// OpenCV `INTER_LINEAR`: per axis `src = (dst + 0.5) · in/out − 0.5`, positions left of 0
    /// clamped to 0 and right of `in − 1` clamped to `in − 1` (weight 1 on the edge sample).
    /// Positions and weights are `f32` as in OpenCV's float path. The spec DEFAULT for ⊖.
    #[default]
    Bilinear,
    /// OpenCV `INTER_NEAREST`: `src = min(⌊dst · (1 / (out/in))⌋, in − 1)`, no half-pixel shift
    /// (it leans to the top-left); the scale is formed as OpenCV forms it, in `f64`.
    Nearest,
}

/// Resamples `src` to `(height, width)` with `interp` (OpenCV `cv2.resize(src, (width,
/// height), interpolation)`), up or down, each axis independently.
///
/// An empty `src` or an empty target gives a zero-filled plane of the target shape.
pub fn resize(
    src: ArrayView2<'_, f32>,
    (height, width): (usize, usize),
    interp: Interpolation,
) -> Plane {
    let (sh, sw) = src.dim();
    if sh == 0 || sw == 0 || height == 0 || width == 0 {
        return Plane::zeros((height, width));
    }
    if (sh, sw) == (height, width) {
        return src.to_owned();
    }
    let src = contiguous(src);
    let s = as_slice(&src);
    let mut out = vec![0.0f32; height * width];
    match interp {
        Interpolation::Nearest => {
            let xs = nearest_table(sw, width);
            let ys = nearest_table(sh, height);
            for_each_row(&mut out, width, |y, drow| {
                let srow = &s[ys[y] * sw..(ys[y] + 1) * sw];
                for (d, &x) in drow.iter_mut().zip(&xs) {
                    *d = srow[x];
                }
            });
        }
        Interpolation::Bilinear => {
            let xs = linear_table(sw, width);
            let ys = linear_table(sh, height);
            // x pass over every source row that some output row reads.
            let mut tmp = vec![0.0f32; sh * width];
            for_each_row(&mut tmp, width, |y, trow| {
                let srow = &s[y * sw..(y + 1) * sw];
                for (t, tap) in trow.iter_mut().zip(&xs) {
                    *t = srow[tap.i0] * tap.w0 + srow[tap.i1] * tap.w1;
                }
            });
            for_each_row(&mut out, width, |y, drow| {
                let tap = ys[y];
                let r0 = &tmp[tap.i0 * width..(tap.i0 + 1) * width];
                let r1 = &tmp[tap.i1 * width..(tap.i1 + 1) * width];
                for ((d, &a), &b) in drow.iter_mut().zip(r0).zip(r1) {
                    *d = a * tap.w0 + b * tap.w1;
                }
            });
        }
    }
    plane_from_vec(height, width, out)
}

/// `|A ⊖ B|` (spec §1.4): `surround` resized to the shape of `centre` with `interp`, then the
/// point-wise absolute difference `|centre − surround'|`. Output shape = `centre`'s shape.
pub fn across_scale_diff(
    centre: ArrayView2<'_, f32>,
    surround: ArrayView2<'_, f32>,
    interp: Interpolation,
) -> Plane {
    let up = resize(surround, centre.dim(), interp);
    let mut out = up;
    Zip::from(&mut out)
        .and(&centre)
        .for_each(|o, &c| *o = (c - *o).abs());
    out
}

/// Two source indices and their weights for one output sample.
#[derive(Debug, Clone, Copy)]
struct LinearTap {
    i0: usize,
    i1: usize,
    w0: f32,
    w1: f32,
}

/// OpenCV's `INTER_LINEAR` coefficients for one axis (`resize.cpp`, float path): the
/// position is rounded to `f32`, split into `floor` and fraction, and clamped at both ends.
fn linear_table(n_in: usize, n_out: usize) -> Vec<LinearTap> {
    let scale = 1.0 / (n_out as f64 / n_in as f64);
    (0..n_out)
        .map(|d| {
            let f = ((d as f64 + 0.5) * scale - 0.5) as f32;
            let mut i = f.floor() as isize;
            let mut frac = f - i as f32;
            if i < 0 {
                i = 0;
                frac = 0.0;
            }
            if i >= n_in as isize - 1 {
                i = n_in as isize - 1;
                frac = 0.0;
            }
            let i0 = i as usize;
            LinearTap {
                i0,
                i1: (i0 + 1).min(n_in - 1),
                w0: 1.0 - frac,
                w1: frac,
            }
        })
        .collect()
}

/// OpenCV's `INTER_NEAREST` source indices for one axis (`resizeNN`).
fn nearest_table(n_in: usize, n_out: usize) -> Vec<usize> {
    let ifx = 1.0 / (n_out as f64 / n_in as f64);
    (0..n_out)
        .map(|d| ((d as f64 * ifx).floor() as usize).min(n_in - 1))
        .collect()
}

#[cfg(test)]
mod tests {
    use ndarray::array;

    use super::*;

    #[test]
    fn exact_2x_upsample_of_a_ramp() {
        let src = array![[0.0f32, 4.0]];
        let out = resize(src.view(), (1, 4), Interpolation::Bilinear);
        // Positions -0.25, 0.25, 0.75, 1.25 → clamped 0, 1, 3, clamped 4.
        assert_eq!(out, array![[0.0f32, 1.0, 3.0, 4.0]]);
        let nn = resize(src.view(), (2, 4), Interpolation::Nearest);
        assert_eq!(nn, array![[0.0f32, 0.0, 4.0, 4.0], [0.0, 0.0, 4.0, 4.0]]);
    }

    #[test]
    fn across_scale_diff_is_absolute() {
        let c = array![[1.0f32, 5.0], [3.0, 0.0]];
        let s = array![[2.0f32]];
        let d = across_scale_diff(c.view(), s.view(), Interpolation::Bilinear);
        assert_eq!(d, array![[1.0f32, 3.0], [1.0, 2.0]]);
    }
}
