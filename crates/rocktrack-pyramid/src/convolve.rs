//! Separable and 2-D correlation of `f32` planes with OpenCV `sepFilter2D` / `filter2D`
//! semantics (correlation, anchor at the kernel centre, `delta = 0`). Used by the Gaussian
//! pyramid (spec §1.2) and the Gabor orientation filters (spec §1.3).
//!
//! Every output sample is the sum `Σ_t k_t · s_t` accumulated from `0.0` in tap order, whether
//! it lies in the interior (computed row-wise, one tap at a time, so the compiler vectorises
//! it) or on the border (computed per sample through [`Border`]); rows are processed in
//! parallel only for large planes and each row's arithmetic does not depend on the split.

use ndarray::{ArrayView2, CowArray, Ix2};
use rayon::prelude::*;
use rocktrack_core::Plane;

use crate::lanes::Taps;
use crate::{Border, Kernel1d, Kernel2d};

/// Correlates `src` with `kx` along x, then with `ky` along y (OpenCV `sepFilter2D(src,
/// CV_32F, kx, ky, anchor centred, delta 0, border)`).
///
/// Named after the OpenCV call; it does not flip the kernels (no difference for symmetric
/// kernels). For [`Border::Constant`] the outside of the image is the constant in 2-D, so
/// rows outside the image contribute `c · Σ kx` to the y pass. Output shape = input shape.
pub fn convolve_separable(
    src: ArrayView2<'_, f32>,
    kx: &Kernel1d,
    ky: &Kernel1d,
    border: Border,
) -> Plane {
    let (h, w) = src.dim();
    if h == 0 || w == 0 {
        return Plane::zeros((h, w));
    }
    let src = contiguous(src);
    let (kx, ky) = (Taps::new(kx.taps()), Taps::new(ky.taps()));
    let tmp = h_pass(as_slice(&src), h, w, &kx, border);
    let out = v_pass(&tmp, h, w, &ky, row_border(border, &kx));
    plane_from_vec(h, w, out)
}

/// Separable correlation with the same `taps` in x and y (centred, odd length), where near
/// the border the taps that fall outside are dropped and the rest rescaled to the full kernel
/// sum (the Saliency Toolbox's `sepConv2PreserveEnergy`, used by Itti & Koch 2001's iterative
/// normalisation). Each sample is accumulated in tap order, x pass then y pass; a sample with
/// no tap inside is 0. Output shape = input shape.
pub fn convolve_preserve_energy(src: ArrayView2<'_, f32>, taps: &[f32]) -> Plane {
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
    let mut tmp = Plane::zeros((h, w));
    for y in 0..h {
        for x in 0..w {
            tmp[[y, x]] = pass(&|j| src[[y, j]], w, x);
        }
    }
    let mut out = Plane::zeros((h, w));
    for y in 0..h {
        for x in 0..w {
            out[[y, x]] = pass(&|j| tmp[[j, x]], h, y);
        }
    }
    out
}

/// Correlates `src` with the 2-D kernel `k` (OpenCV `filter2D(src, CV_32F, k, anchor
/// centred, delta 0, border)`): `dst[y, x] = Σ_{i,j} k[i, j] · src[y + i - ry, x + j - rx]`
/// with out-of-image samples given by `border`. Output shape = input shape.
pub fn filter_2d(src: ArrayView2<'_, f32>, k: &Kernel2d, border: Border) -> Plane {
    let (h, w) = src.dim();
    if h == 0 || w == 0 {
        return Plane::zeros((h, w));
    }
    let taps = k.taps();
    let (kh, kw) = taps.dim();
    let (ry, rx) = (kh / 2, kw / 2);
    let src = contiguous(src);
    let s = as_slice(&src);
    // Pad once so the accumulation loop below is branch-free.
    let pw = w + 2 * rx;
    let ph = h + 2 * ry;
    let mut padded = vec![0.0f32; ph * pw];
    for (py, prow) in padded.chunks_exact_mut(pw).enumerate() {
        match border.index(py as isize - ry as isize, h) {
            Some(sy) => pad_row(&s[sy * w..(sy + 1) * w], rx, border, prow),
            None => prow.fill(constant_of(border)),
        }
    }
    let mut out = vec![0.0f32; h * w];
    for_each_row(&mut out, w, |y, drow| {
        for i in 0..kh {
            let prow = &padded[(y + i) * pw..(y + i + 1) * pw];
            for j in 0..kw {
                axpy(drow, taps[[i, j]], &prow[j..j + w]);
            }
        }
    });
    plane_from_vec(h, w, out)
}

// ---------------------------------------------------------------------------------------------
// Crate-internal building blocks, shared with the pyramid and Gabor modules.

/// Rows with at least this many output samples in total are split over rayon threads.
pub(crate) const PAR_MIN_SAMPLES: usize = 1 << 15;

/// A standard-layout (row-major, contiguous) view of `src`, copying only when needed.
pub(crate) fn contiguous(src: ArrayView2<'_, f32>) -> CowArray<'_, f32, Ix2> {
    if src.is_standard_layout() {
        CowArray::from(src)
    } else {
        CowArray::from(src.as_standard_layout().into_owned())
    }
}

/// The contiguous row-major data of a standard-layout array.
pub(crate) fn as_slice<'a>(a: &'a CowArray<'_, f32, Ix2>) -> &'a [f32] {
    // Invariant: `contiguous` always returns a standard-layout array.
    a.as_slice().expect("standard layout arrays are contiguous")
}

/// Wraps row-major data of length `h * w` as a plane.
pub(crate) fn plane_from_vec(h: usize, w: usize, data: Vec<f32>) -> Plane {
    // Invariant: every caller allocates exactly `h * w` samples.
    Plane::from_shape_vec((h, w), data).expect("buffer length equals height * width")
}

/// Runs `f(row_index, row)` over the `w`-wide rows of `dst`, in parallel for large outputs.
/// Rows are independent, so the result does not depend on the thread count.
pub(crate) fn for_each_row<F>(dst: &mut [f32], w: usize, f: F)
where
    F: Fn(usize, &mut [f32]) + Sync + Send,
{
    if w == 0 {
        return;
    }
    if dst.len() >= PAR_MIN_SAMPLES {
        dst.par_chunks_mut(w)
            .enumerate()
            .for_each(|(y, row)| f(y, row));
    } else {
        dst.chunks_mut(w).enumerate().for_each(|(y, row)| f(y, row));
    }
}

/// Like [`for_each_row`], with a scratch buffer of `scratch_len` samples per worker, reused
/// across rows (its contents on entry are unspecified).
pub(crate) fn for_each_row_scratch<F>(dst: &mut [f32], w: usize, scratch_len: usize, f: F)
where
    F: Fn(usize, &mut [f32], &mut [f32]) + Sync + Send,
{
    if w == 0 {
        return;
    }
    if dst.len() >= PAR_MIN_SAMPLES {
        dst.par_chunks_mut(w)
            .enumerate()
            .for_each_init(|| vec![0.0f32; scratch_len], |buf, (y, row)| f(y, row, buf));
    } else {
        let mut buf = vec![0.0f32; scratch_len];
        dst.chunks_mut(w)
            .enumerate()
            .for_each(|(y, row)| f(y, row, &mut buf));
    }
}

/// A new row-major `h × w` buffer whose row `y` is written by `f(y, row, scratch)` (as in
/// [`for_each_row_scratch`]; `f` must write every sample of its row). On one thread, or for
/// small outputs, rows are appended one by one, so the buffer is never zero-filled as a whole.
pub(crate) fn collect_rows<F>(h: usize, w: usize, scratch_len: usize, f: F) -> Vec<f32>
where
    F: Fn(usize, &mut [f32], &mut [f32]) + Sync + Send,
{
    if w == 0 || h == 0 {
        return vec![0.0; h * w];
    }
    if h * w >= PAR_MIN_SAMPLES && rayon::current_num_threads() > 1 {
        let mut out = vec![0.0f32; h * w];
        for_each_row_scratch(&mut out, w, scratch_len, f);
        out
    } else {
        let mut out = Vec::with_capacity(h * w);
        let mut buf = vec![0.0f32; scratch_len];
        for y in 0..h {
            // Zero-filling one row (hot in L1) is cheaper than zero-filling the whole buffer.
            out.resize((y + 1) * w, 0.0);
            f(y, &mut out[y * w..], &mut buf);
        }
        out
    }
}

/// `dst += k · src` element-wise (equal lengths); the vectorised inner loop of every pass.
#[inline]
pub(crate) fn axpy(dst: &mut [f32], k: f32, src: &[f32]) {
    for (d, &s) in dst.iter_mut().zip(src) {
        *d += k * s;
    }
}

/// The constant of a constant border (0 for the others, where it is never read).
pub(crate) fn constant_of(border: Border) -> f32 {
    match border {
        Border::Constant(c) => c,
        _ => 0.0,
    }
}

/// The border of the y pass of a separable filter: a constant border becomes the x-filtered
/// constant row, formed by the same formula as every other x-filtered sample.
pub(crate) fn row_border(border: Border, kx: &Taps) -> Border {
    match border {
        Border::Constant(c) => Border::Constant(kx.eval(|_| c)),
        other => other,
    }
}

/// Correlates every row of the `h x w` plane `src` with `taps` along x. Each row is first
/// extended by `r` samples per side through `border` into a scratch row, so the whole output
/// row, borders included, runs through the vectorised interior loop.
pub(crate) fn h_pass(src: &[f32], h: usize, w: usize, taps: &Taps, border: Border) -> Vec<f32> {
    let r = taps.len() / 2;
    let mut out = vec![0.0f32; h * w];
    for_each_row_scratch(&mut out, w, w + 2 * r, |y, drow, padded| {
        pad_row(&src[y * w..(y + 1) * w], r, border, padded);
        taps.correlate_valid(padded, drow);
    });
    out
}

/// Correlates every column of the `h x w` plane `src` with `taps` along y, row-wise. Rows
/// outside the image are `border`'s constant for [`Border::Constant`].
pub(crate) fn v_pass(src: &[f32], h: usize, w: usize, taps: &Taps, border: Border) -> Vec<f32> {
    let const_row = vec![constant_of(border); w];
    let mut out = vec![0.0f32; h * w];
    for_each_row(&mut out, w, |y, drow| {
        with_window_rows(src, h, w, y, taps.len(), border, &const_row, |rows| {
            taps.dot_rows(rows, drow)
        });
    });
    out
}

/// Calls `f` with the `n` rows `y - n/2 ..= y + n/2` of the `h x w` plane `src` through
/// `border` (`const_row` for rows outside a constant border), without allocating for `n ≤ 15`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn with_window_rows<'a, R>(
    src: &'a [f32],
    h: usize,
    w: usize,
    y: usize,
    n: usize,
    border: Border,
    const_row: &'a [f32],
    f: impl FnOnce(&[&'a [f32]]) -> R,
) -> R {
    let r = (n / 2) as isize;
    let row = |t: usize| match border.index(y as isize + t as isize - r, h) {
        Some(sy) => &src[sy * w..(sy + 1) * w],
        None => const_row,
    };
    const STACK: usize = 15;
    if n <= STACK {
        let mut rows: [&[f32]; STACK] = [&[]; STACK];
        for (t, slot) in rows[..n].iter_mut().enumerate() {
            *slot = row(t);
        }
        f(&rows[..n])
    } else {
        let rows: Vec<&[f32]> = (0..n).map(row).collect();
        f(&rows)
    }
}

/// Writes `row` extended by `r` samples on each side through `border` into `dst`
/// (length `row.len() + 2r`).
#[inline(always)]
pub(crate) fn pad_row(row: &[f32], r: usize, border: Border, dst: &mut [f32]) {
    let n = row.len();
    dst[r..r + n].copy_from_slice(row);
    for i in 0..r {
        dst[i] = border.sample(row, i as isize - r as isize);
        dst[r + n + i] = border.sample(row, (n + i) as isize);
    }
}

#[cfg(test)]
mod tests {
    use ndarray::{Array2, array};

    use super::*;

    /// Textbook 2-D correlation with explicit border mapping, for cross-checking.
    fn naive(src: &Plane, k: &Array2<f32>, border: Border) -> Plane {
        let (h, w) = src.dim();
        let (kh, kw) = k.dim();
        Plane::from_shape_fn((h, w), |(y, x)| {
            let mut acc = 0.0f64;
            for i in 0..kh {
                for j in 0..kw {
                    let yy = border.index(y as isize + i as isize - (kh / 2) as isize, h);
                    let xx = border.index(x as isize + j as isize - (kw / 2) as isize, w);
                    let v = match (yy, xx) {
                        (Some(a), Some(b)) => src[[a, b]],
                        _ => constant_of(border),
                    };
                    acc += f64::from(k[[i, j]]) * f64::from(v);
                }
            }
            acc as f32
        })
    }

    #[test]
    fn separable_and_2d_agree_with_naive_on_every_border() {
        let src = Plane::from_shape_fn((5, 3), |(y, x)| (y * 7 + x * 3) as f32 % 11.0);
        let kx = Kernel1d::new(vec![1.0, -2.0, 0.5, 3.0, 1.0]).unwrap();
        let ky = Kernel1d::new(vec![0.25, 0.5, 0.25]).unwrap();
        let k2 = Array2::from_shape_fn((3, 5), |(i, j)| ky.taps()[i] * kx.taps()[j]);
        for border in [Border::Reflect101, Border::Replicate, Border::Constant(4.0)] {
            let want = naive(&src, &k2, border);
            let sep = convolve_separable(src.view(), &kx, &ky, border);
            let two = filter_2d(src.view(), &Kernel2d::new(k2.clone()).unwrap(), border);
            for ((a, b), c) in sep.iter().zip(&two).zip(&want) {
                assert!((a - c).abs() < 1e-4 && (b - c).abs() < 1e-4, "{border:?}");
            }
        }
    }

    #[test]
    fn one_pixel_reflects_onto_itself() {
        let src = array![[3.0f32]];
        let out = convolve_separable(
            src.view(),
            &Kernel1d::binomial9(),
            &Kernel1d::binomial9(),
            Border::Reflect101,
        );
        assert_eq!(out, array![[3.0f32]]);
    }

    #[test]
    fn preserve_energy_keeps_a_constant_map_and_weights_the_inside_taps() {
        let taps = [1.0f32, 2.0, 1.0];
        // A constant map is scaled by the kernel sum squared (4²) everywhere, borders
        // included (zero padding would darken them).
        let flat = Plane::from_elem((4, 5), 3.0);
        let out = convolve_preserve_energy(flat.view(), &taps);
        assert!(out.iter().all(|&v| v == 3.0 * 16.0), "{out:?}");
        // One row: at x = 0 only taps 2 and 1 fall inside, rescaled by 4/3.
        let row = array![[0.0f32, 3.0, 6.0]];
        let out = convolve_preserve_energy(row.view(), &taps);
        // y pass on one row: only the centre tap (2) is inside, rescaled by 4/2.
        let want_x = [
            (2.0 * 0.0 + 3.0) * 4.0 / 3.0,
            0.0 + 6.0 + 6.0,
            (3.0 + 12.0) * 4.0 / 3.0,
        ];
        for (x, w) in want_x.iter().enumerate() {
            assert!(
                (out[[0, x]] - w * 2.0 * 2.0).abs() < 1e-4,
                "x={x}: {}",
                out[[0, x]]
            );
        }
    }
}
