//! REDUCE (blur, then keep the even samples) and dyadic Gaussian pyramids, spec §1.2
//! (Itti, Koch & Niebur 1998, "nine spatial scales"; Burt & Adelson 1983 for REDUCE).
//!
//! [`pyr_down`] is OpenCV `pyrDown` with its default size and `BORDER_REFLECT_101`: the 5×5
//! binomial `[1 4 6 4 1]ᵀ[1 4 6 4 1] / 256`, even samples kept, output `⌈h/2⌉ × ⌈w/2⌉`.
//! It is fused: for each kept row the y pass is formed over the full width (contiguous, so it
//! vectorises), then the x pass is evaluated at the kept columns only.

use std::ops::Range;

use ndarray::ArrayView2;
use rocktrack_core::Plane;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::convolve::{
    PAR_MIN_SAMPLES, as_slice, contiguous, for_each_row_scratch, plane_from_vec, with_window_rows,
};
use crate::lanes::Taps;
use crate::{Border, Kernel1d, reflect101};
use rocktrack_kernels::simd::{Kernel, dispatch};

/// How the size of a reduced axis follows from the size `n` of its source axis (spec §1.2;
/// `"ceil"` or `"floor"` in a config).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SizeRule {
    /// `⌈n/2⌉`, OpenCV `pyrDown` (the spec DEFAULT): 640×480 ends at level 8 as 3×2.
    #[default]
    Ceil,
    /// `max(1, ⌊n/2⌋)`, iNVT's `decXY` for sizes ≥ 2; a 1-sample axis stays 1 sample (iNVT
    /// would produce an empty image, which no later stage can use).
    Floor,
}

impl SizeRule {
    /// The reduced size of an axis of `n` samples (0 stays 0).
    pub fn reduced(self, n: usize) -> usize {
        match (self, n) {
            (_, 0) => 0,
            (SizeRule::Ceil, n) => n.div_ceil(2),
            (SizeRule::Floor, n) => (n / 2).max(1),
        }
    }
}

/// One OpenCV `pyrDown` step: `[1 4 6 4 1]/16` in y and x with [`Border::Reflect101`], even
/// rows and columns kept, output shape `(⌈h/2⌉, ⌈w/2⌉)`.
///
/// Each sample is formed as in OpenCV, `((a + e) + 4 (b + d) + 6 c)` per axis with integer
/// weights and one final multiplication by `1/256`, so integer-valued inputs give exact results.
/// OpenCV filters x first and y second; this filters y first, so on non-integer inputs the two
/// differ by rounding only (≤ 1e-6 relative, tested against OpenCV's vectors).
pub fn pyr_down(src: ArrayView2<'_, f32>) -> Plane {
    pyr_down_new(src, false).1
}

/// [`pyr_down`] into an existing plane (saves the allocation when called per frame).
///
/// # Panics
/// If `dst` is not of shape `(⌈h/2⌉, ⌈w/2⌉)` or not in standard (row-major) layout.
pub fn pyr_down_into(src: ArrayView2<'_, f32>, dst: &mut Plane) {
    let (h, w) = src.dim();
    let (dh, dw) = (SizeRule::Ceil.reduced(h), SizeRule::Ceil.reduced(w));
    let out = out_slice(dst, (dh, dw));
    if dh == 0 || dw == 0 {
        return;
    }
    let src = contiguous(src);
    let s = as_slice(&src);
    for_each_row_scratch(out, dw, scratch_len(w), |yo, drow, buf| {
        pyr_down_row(s, (h, w), yo, drow, buf);
    });
}

/// [`pyr_down`] of `src` as a new plane, and a copy of `src` if `copy` (level 0 of
/// [`Pyramid::gaussian`]): each source row pair is copied while it is hot from the y pass, so
/// the input is streamed once. On one thread both outputs are appended row by row, so no
/// large buffer is zero-filled only to be overwritten.
fn pyr_down_new(src: ArrayView2<'_, f32>, copy: bool) -> (Option<Plane>, Plane) {
    let (h, w) = src.dim();
    let (dh, dw) = (SizeRule::Ceil.reduced(h), SizeRule::Ceil.reduced(w));
    if dh == 0 || dw == 0 {
        return (copy.then(|| src.to_owned()), Plane::zeros((dh, dw)));
    }
    let src = contiguous(src);
    let s = as_slice(&src);
    let scratch = scratch_len(w);
    let pair = |yo: usize| &s[2 * yo * w..(2 * yo + 2).min(h) * w];
    let (level0, out) = if dh * dw >= PAR_MIN_SAMPLES && rayon::current_num_threads() > 1 {
        let mut out = vec![0.0f32; dh * dw];
        let mut level0 = if copy {
            vec![0.0f32; h * w]
        } else {
            Vec::new()
        };
        let job = |buf: &mut Vec<f32>, yo: usize, drow: &mut [f32], crow: Option<&mut [f32]>| {
            if let Some(crow) = crow {
                crow.copy_from_slice(pair(yo));
            }
            pyr_down_row(s, (h, w), yo, drow, buf);
        };
        if copy {
            out.par_chunks_mut(dw)
                .zip(level0.par_chunks_mut(2 * w))
                .enumerate()
                .for_each_init(
                    || vec![0.0f32; scratch],
                    |buf, (yo, (drow, crow))| job(buf, yo, drow, Some(crow)),
                );
        } else {
            out.par_chunks_mut(dw).enumerate().for_each_init(
                || vec![0.0f32; scratch],
                |buf, (yo, drow)| job(buf, yo, drow, None),
            );
        }
        (copy.then_some(level0), out)
    } else {
        let mut scratch = Vec::new();
        let (level0, out) = dispatch(PyrDownSerial {
            s,
            h,
            w,
            copy,
            scratch: &mut scratch,
        });
        (copy.then_some(level0), out)
    };
    (
        level0.map(|v| plane_from_vec(h, w, v)),
        plane_from_vec(dh, dw, out),
    )
}

/// The one-thread body of [`pyr_down_new`], run through [`dispatch`] (AVX2 when the CPU has
/// it; the same operations in the same order either way, so the same bits).
struct PyrDownSerial<'a> {
    s: &'a [f32],
    h: usize,
    w: usize,
    copy: bool,
    /// Scratch rows, grown to [`scratch_len`]`(w)` samples (a fresh buffer per call: a few
    /// KiB, about 1 % of a saliency frame's instructions; no state between calls).
    scratch: &'a mut Vec<f32>,
}

/// Samples of scratch [`pyr_down_row`] and the one-thread kernel need for rows of `w`: two
/// y-filtered rows plus their padded even and odd samples ([`split_padded`]).
fn scratch_len(w: usize) -> usize {
    4 * w + 8
}

impl Kernel for PyrDownSerial<'_> {
    type Output = (Vec<f32>, Vec<f32>);

    #[inline(always)]
    fn run(self) -> (Vec<f32>, Vec<f32>) {
        let PyrDownSerial {
            s,
            h,
            w,
            copy,
            scratch,
        } = self;
        let (dh, dw) = (SizeRule::Ceil.reduced(h), SizeRule::Ceil.reduced(w));
        let pair = |yo: usize| &s[2 * yo * w..(2 * yo + 2).min(h) * w];
        let mut out = Vec::with_capacity(dh * dw);
        let mut level0 = Vec::with_capacity(if copy { h * w } else { 0 });
        if scratch.len() < scratch_len(w) {
            scratch.resize(scratch_len(w), 0.0);
        }
        let (buf0, rest) = scratch.split_at_mut(w);
        let (buf1, rest) = rest.split_at_mut(w);
        let (even0, rest) = rest.split_at_mut(dw + 2);
        let (odd0, rest) = rest.split_at_mut(dw + 1);
        let (even1, rest) = rest.split_at_mut(dw + 2);
        let odd1 = &mut rest[..dw + 1];
        let edge = XBorder::new(w);
        // Two output rows per step: their y passes share three of their five source rows.
        // Output rows are appended as they are formed (no zero-fill: filling each row pair
        // first, even hot in L1, was 5-7 % of the time of the saliency chain of calls); each
        // copied source row pair follows the y pass that loaded it (measured faster than
        // copying ahead of it).
        for yo in (0..dh).step_by(2) {
            if yo + 1 < dh {
                y_pass_pair(s, (h, w), yo, buf0, buf1);
                if copy {
                    level0.extend_from_slice(pair(yo));
                    level0.extend_from_slice(pair(yo + 1));
                }
                split_padded2(buf0, buf1, even0, odd0, even1, odd1, edge);
                x_pass_append(&mut out, even0, odd0, dw);
                x_pass_append(&mut out, even1, odd1, dw);
            } else {
                if copy {
                    level0.extend_from_slice(pair(yo));
                }
                y_pass_row(s, (h, w), yo, buf0);
                split_padded(buf0, even0, odd0, edge);
                x_pass_append(&mut out, even0, odd0, dw);
            }
        }
        (level0, out)
    }
}

/// Output row `yo` of [`pyr_down`] of the `(h, w)` row-major `s` into `drow` (`buf`: at least
/// [`scratch_len`]`(w)` samples of scratch).
#[inline(always)]
fn pyr_down_row(s: &[f32], (h, w): (usize, usize), yo: usize, drow: &mut [f32], buf: &mut [f32]) {
    let (row, rest) = buf.split_at_mut(w);
    let (even, odd) = rest.split_at_mut(drow.len() + 2);
    y_pass_row(s, (h, w), yo, row);
    split_padded(row, even, odd, XBorder::new(w));
    x_pass_padded(drow, even, odd);
}

/// The source rows `2yo − 2 .. 2yo − 2 + N` (mapped by reflect-101) of an image of `h` rows:
/// consecutive inside the image, where the per-row mapping is skipped.
#[inline(always)]
fn window_rows<const N: usize>(h: usize, yo: usize) -> [usize; N] {
    let y0 = 2 * yo as isize - 2;
    let mut ys = [0; N];
    if y0 >= 0 && y0 as usize + N <= h {
        for (k, y) in ys.iter_mut().enumerate() {
            *y = y0 as usize + k;
        }
    } else {
        for (k, y) in ys.iter_mut().enumerate() {
            // Invariant: reflect-101 always maps into 0..h.
            *y = Border::Reflect101
                .index(y0 + k as isize, h)
                .expect("reflect-101 maps inside");
        }
    }
    ys
}

/// The y-filtered row of output row `yo` of [`pyr_down`] into `buf[..w]`.
#[inline(always)]
fn y_pass_row(s: &[f32], (h, w): (usize, usize), yo: usize, buf: &mut [f32]) {
    let ys = window_rows::<5>(h, yo);
    let row = |k: usize| &s[ys[k] * w..][..w];
    let (r0, r1, r2, r3, r4) = (row(0), row(1), row(2), row(3), row(4));
    let rows = r0.iter().zip(r1).zip(r2).zip(r3).zip(r4);
    for (b, ((((a0, a1), a2), a3), a4)) in buf[..w].iter_mut().zip(rows) {
        *b = (a0 + a4) + 4.0 * (a1 + a3) + 6.0 * a2;
    }
}

/// The y-filtered rows of output rows `yo` and `yo + 1` of [`pyr_down`] (as in two
/// [`y_pass_row`] calls) into `buf0` and `buf1`: one sweep over the seven source rows,
/// each row by the same formula.
///
/// The rows are separate `&mut` arguments (not an array of them): only then does the inlined
/// loop know that they alias neither each other nor `s`, and skip a runtime overlap check of
/// nine slices (~120 instructions per row pair).
#[inline(always)]
fn y_pass_pair(s: &[f32], (h, w): (usize, usize), yo: usize, buf0: &mut [f32], buf1: &mut [f32]) {
    let ys = window_rows::<7>(h, yo);
    let row = |k: usize| &s[ys[k] * w..][..w];
    // (No `array::map` here: in the AVX2 copy it may stay an out-of-line call, and the
    // lengths it fixes would be lost to the loop below.)
    let (r0, r1, r2, r3) = (row(0), row(1), row(2), row(3));
    let (r4, r5, r6) = (row(4), row(5), row(6));
    let (b0, b1) = (&mut buf0[..w], &mut buf1[..w]);
    for x in 0..w {
        let (a0, a1, a2, a3, a4, a5, a6) = (r0[x], r1[x], r2[x], r3[x], r4[x], r5[x], r6[x]);
        b0[x] = (a0 + a4) + 4.0 * (a1 + a3) + 6.0 * a2;
        b1[x] = (a2 + a6) + 4.0 * (a3 + a5) + 6.0 * a4;
    }
}

/// The x-pass taps of a row of `w` samples that lie outside it, mapped by reflect-101: the
/// padding of [`split_padded`], the same for every row of a plane.
#[derive(Debug, Clone, Copy)]
struct XBorder {
    /// Samples for taps `−2`, `−1`, `2⌈w/2⌉` and `2⌈w/2⌉ − 1`.
    left_even: usize,
    left_odd: usize,
    right_even: usize,
    right_odd: usize,
}

impl XBorder {
    #[inline(always)]
    fn new(w: usize) -> Self {
        let dw = w.div_ceil(2) as isize;
        Self {
            left_even: reflect101(-2, w),
            left_odd: reflect101(-1, w),
            right_even: reflect101(2 * dw, w),
            right_odd: reflect101(2 * dw - 1, w),
        }
    }
}

/// The even and odd samples of the y-filtered row `b` (`w ≥ 1` samples) for
/// [`x_pass_padded`], padded by reflect-101: `even[k + 1] = b[2k]` for `k` in `−1..=⌈w/2⌉` and
/// `odd[k + 1] = b[2k + 1]` for `k` in `−1..⌈w/2⌉`, each index mapped into the row.
///
/// (Separate `&mut` arguments, as in [`y_pass_pair`], so that the inlined loop needs no
/// overlap checks.)
#[inline(always)]
fn split_padded(b: &[f32], even: &mut [f32], odd: &mut [f32], edge: XBorder) {
    let dw = b.len().div_ceil(2);
    let (even, odd) = (&mut even[..dw + 2], &mut odd[..dw + 1]);
    let (pairs, _) = b.as_chunks::<2>();
    let n = pairs.len();
    for ((e, o), p) in even[1..][..n].iter_mut().zip(&mut odd[1..][..n]).zip(pairs) {
        *e = p[0];
        *o = p[1];
    }
    pad_split(b, even, odd, edge);
}

/// The samples of [`split_padded`] outside its pair loop: the last even sample (the unpaired
/// one of an odd `w`) and the reflect-101 padding.
#[inline(always)]
fn pad_split(b: &[f32], even: &mut [f32], odd: &mut [f32], edge: XBorder) {
    let dw = b.len().div_ceil(2);
    even[dw] = b[2 * dw - 2];
    even[0] = b[edge.left_even];
    even[dw + 1] = b[edge.right_even];
    odd[0] = b[edge.left_odd];
    odd[dw] = b[edge.right_odd];
}

/// The x pass of [`pyr_down`]: `d[j]` (all `⌈w/2⌉` of them, border columns included) from the
/// padded even samples `E` and odd samples `O` of [`split_padded`] as
/// `((E[j−1] + E[j+1]) + 4 (O[j−1] + O[j]) + 6 E[j]) / 256`, which is
/// `((b[c−2] + b[c+2]) + 4 (b[c−1] + b[c+1]) + 6 b[c]) / 256` at `c = 2j` with reflect-101
/// taps, operation for operation; as a plain loop over contiguous slices it vectorises.
#[inline(always)]
fn x_pass_padded(d: &mut [f32], even: &[f32], odd: &[f32]) {
    let n = d.len();
    let (em, e0, ep) = (&even[..n], &even[1..][..n], &even[2..][..n]);
    let (om, o0) = (&odd[..n], &odd[1..][..n]);
    for j in 0..n {
        d[j] = ((em[j] + ep[j]) + 4.0 * (om[j] + o0[j]) + 6.0 * e0[j]) * (1.0 / 256.0);
    }
}

/// [`x_pass_padded`] of `n` outputs appended to `out` (the same formula; as an `extend` of
/// a zip of the five slices it vectorises like the plain loop).
#[inline(always)]
fn x_pass_append(out: &mut Vec<f32>, even: &[f32], odd: &[f32], n: usize) {
    let (em, e0, ep) = (&even[..n], &even[1..][..n], &even[2..][..n]);
    let (om, o0) = (&odd[..n], &odd[1..][..n]);
    let it = em.iter().zip(ep).zip(om).zip(o0).zip(e0);
    out.extend(it.map(|((((&em, &ep), &om), &o0), &e0)| {
        ((em + ep) + 4.0 * (om + o0) + 6.0 * e0) * (1.0 / 256.0)
    }));
}

/// [`split_padded`] of two rows in one loop.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn split_padded2(
    b0: &[f32],
    b1: &[f32],
    even0: &mut [f32],
    odd0: &mut [f32],
    even1: &mut [f32],
    odd1: &mut [f32],
    edge: XBorder,
) {
    let w = b0.len();
    let dw = w.div_ceil(2);
    let (pairs0, _) = b0.as_chunks::<2>();
    let (pairs1, _) = b1[..w].as_chunks::<2>();
    let n = pairs0.len();
    let (e0, o0) = (&mut even0[1..][..n], &mut odd0[1..][..n]);
    let (e1, o1) = (&mut even1[1..][..n], &mut odd1[1..][..n]);
    let (p0, p1) = (&pairs0[..n], &pairs1[..n]);
    for k in 0..n {
        e0[k] = p0[k][0];
        o0[k] = p0[k][1];
        e1[k] = p1[k][0];
        o1[k] = p1[k][1];
    }
    for (b, even, odd) in [(b0, even0, odd0), (b1, even1, odd1)] {
        pad_split(&b[..w], &mut even[..dw + 2], &mut odd[..dw + 1], edge);
    }
}

/// One REDUCE step with the 5-tap binomial under `rule`: [`pyr_down`] (OpenCV `pyrDown`) for
/// [`SizeRule::Ceil`], [`reduce`] with [`Kernel1d::binomial5`] for [`SizeRule::Floor`] (iNVT's
/// sizes; reflect-101 borders, iNVT's border renormalisation is not reproduced).
pub fn reduce_step(src: ArrayView2<'_, f32>, rule: SizeRule) -> Plane {
    match rule {
        SizeRule::Ceil => pyr_down(src),
        SizeRule::Floor => reduce(src, &Kernel1d::binomial5(), SizeRule::Floor),
    }
}

/// One general REDUCE step: correlate with `kernel` in y and x ([`Border::Reflect101`]), keep
/// the even rows and columns, output size by `rule`. Only the kept samples are computed.
///
/// `reduce(src, &Kernel1d::binomial5(), SizeRule::Ceil)` equals [`pyr_down`] up to rounding
/// (the taps are multiplied one by one instead of being grouped by symmetry).
pub fn reduce(src: ArrayView2<'_, f32>, kernel: &Kernel1d, rule: SizeRule) -> Plane {
    let (h, w) = src.dim();
    let mut dst = Plane::zeros((rule.reduced(h), rule.reduced(w)));
    reduce_into(src, kernel, rule, &mut dst);
    dst
}

/// [`reduce`] into an existing plane.
///
/// # Panics
/// If `dst` does not have the reduced shape or is not in standard (row-major) layout.
pub fn reduce_into(src: ArrayView2<'_, f32>, kernel: &Kernel1d, rule: SizeRule, dst: &mut Plane) {
    let (h, w) = src.dim();
    let (dh, dw) = (rule.reduced(h), rule.reduced(w));
    let out = out_slice(dst, (dh, dw));
    if dh == 0 || dw == 0 {
        return;
    }
    let src = contiguous(src);
    let s = as_slice(&src);
    let taps = Taps::new(kernel.taps());
    let r = kernel.radius();
    let inner = interior(dw, w, r);
    for_each_row_scratch(out, dw, w, |yo, drow, buf| {
        // Reflect-101 never reads the constant row.
        with_window_rows(
            s,
            h,
            w,
            2 * yo,
            taps.len(),
            Border::Reflect101,
            &[],
            |rows| taps.dot_rows(rows, buf),
        );
        let buf = &*buf;
        for (xo, d) in drow.iter_mut().enumerate() {
            let first = (2 * xo) as isize - r as isize;
            *d = if inner.contains(&xo) {
                taps.eval(|t| buf[first as usize + t])
            } else {
                taps.eval(|t| Border::Reflect101.sample(buf, first + t as isize))
            };
        }
    });
}

/// A Gaussian pyramid: level 0 is the input, level `k + 1` is REDUCE of level `k`.
///
/// The levels are private and only built by the constructors, so the invariant holds by
/// construction. Levels are indexed like Itti's scales σ (0-based, spec conventions). A
/// pyramid built by [`Pyramid::from_level1`] does not hold level 0 (its caller computed level
/// 1 without storing level 0); [`Pyramid::first_level`] says which is the finest it holds.
#[derive(Debug, Clone, PartialEq)]
pub struct Pyramid {
    /// Levels `first ..`.
    levels: Vec<Plane>,
    /// 0, or 1 for [`Pyramid::from_level1`].
    first: usize,
    kernel: Kernel1d,
    rule: SizeRule,
    step: Step,
}

/// Which REDUCE implementation built the levels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Step {
    PyrDown,
    Reduce,
}

impl Pyramid {
    /// The spec-default pyramid (§1.2): `n_levels` levels (9 for Itti's σ = 0..8) built with
    /// [`pyr_down`] (OpenCV `buildPyramid` with `maxlevel = n_levels - 1`).
    ///
    /// # Panics
    /// If `n_levels == 0` (a pyramid always has its input as level 0).
    pub fn gaussian(src: ArrayView2<'_, f32>, n_levels: usize) -> Self {
        Self::build(
            src,
            n_levels,
            Kernel1d::binomial5(),
            SizeRule::Ceil,
            Step::PyrDown,
        )
    }

    /// [`Pyramid::gaussian`] taking ownership of level 0, which saves copying the input.
    ///
    /// # Panics
    /// If `n_levels == 0`.
    pub fn gaussian_from_plane(src: Plane, n_levels: usize) -> Self {
        Self::build_owned(
            src,
            n_levels,
            Kernel1d::binomial5(),
            SizeRule::Ceil,
            Step::PyrDown,
        )
    }

    /// A pyramid whose REDUCE step is [`reduce`] with `kernel` and `rule` (for example the
    /// 9-tap binomial with [`SizeRule::Floor`] for iNVT-like pyramids).
    ///
    /// # Panics
    /// If `n_levels == 0`.
    pub fn with_kernel(
        src: ArrayView2<'_, f32>,
        n_levels: usize,
        kernel: &Kernel1d,
        rule: SizeRule,
    ) -> Self {
        Self::build(src, n_levels, kernel.clone(), rule, Step::Reduce)
    }

    /// The pyramid of the 5-tap binomial under `rule` ([`reduce_step`]: [`pyr_down`] for
    /// [`SizeRule::Ceil`], which makes it [`Pyramid::gaussian_from_plane`]; [`reduce`] with
    /// [`Kernel1d::binomial5`] for [`SizeRule::Floor`]), taking ownership of level 0.
    ///
    /// # Panics
    /// If `n_levels == 0`.
    pub fn binomial5(src: Plane, n_levels: usize, rule: SizeRule) -> Self {
        let step = match rule {
            SizeRule::Ceil => Step::PyrDown,
            SizeRule::Floor => Step::Reduce,
        };
        Self::build_owned(src, n_levels, Kernel1d::binomial5(), rule, step)
    }

    /// [`Pyramid::binomial5`] from its level 1 (levels `1 .. n_levels`), for callers that
    /// form level 1 without storing level 0; the pyramid holds no level 0
    /// ([`Pyramid::first_level`] is 1).
    ///
    /// # Panics
    /// If `n_levels < 2`.
    pub fn from_level1(level1: Plane, n_levels: usize, rule: SizeRule) -> Self {
        assert!(
            n_levels >= 2,
            "a pyramid from level 1 needs at least two levels"
        );
        let mut p = Self::binomial5(level1, n_levels - 1, rule);
        p.first = 1;
        p
    }

    /// Level `k` (level 0 is the input).
    ///
    /// # Panics
    /// If `k >= self.n_levels()` or `k < self.first_level()`.
    pub fn level(&self, k: usize) -> ArrayView2<'_, f32> {
        assert!(
            (self.first..self.n_levels()).contains(&k),
            "pyramid level {k} requested, the pyramid holds levels {}..{}",
            self.first,
            self.n_levels()
        );
        self.levels[k - self.first].view()
    }

    /// Number of levels (level 0 counted even when not held), at least 1.
    pub fn n_levels(&self) -> usize {
        self.first + self.levels.len()
    }

    /// The finest level held: 0, or 1 for [`Pyramid::from_level1`].
    pub fn first_level(&self) -> usize {
        self.first
    }

    /// The levels held, finest ([`Pyramid::first_level`]) first.
    pub fn levels(&self) -> &[Plane] {
        &self.levels
    }

    /// The kernel of the REDUCE step.
    pub fn kernel(&self) -> &Kernel1d {
        &self.kernel
    }

    /// The size rule of the REDUCE step.
    pub fn size_rule(&self) -> SizeRule {
        self.rule
    }

    /// Recomputes every level for a new input with the same kernel and size rule, reusing the
    /// level buffers when `src` has the shape of the current level 0 (per-frame use). The
    /// result equals a freshly built pyramid bit for bit.
    pub fn refill(&mut self, src: ArrayView2<'_, f32>) {
        if self.first != 0 || src.dim() != self.levels[0].dim() {
            *self = Self::build(
                src,
                self.n_levels(),
                self.kernel.clone(),
                self.rule,
                self.step,
            );
            return;
        }
        self.levels[0].assign(&src);
        for k in 1..self.levels.len() {
            let (done, rest) = self.levels.split_at_mut(k);
            self.step
                .run(done[k - 1].view(), &self.kernel, self.rule, &mut rest[0]);
        }
    }

    fn build(
        src: ArrayView2<'_, f32>,
        n_levels: usize,
        kernel: Kernel1d,
        rule: SizeRule,
        step: Step,
    ) -> Self {
        assert!(n_levels >= 1, "a pyramid needs at least one level");
        if step != Step::PyrDown || n_levels == 1 {
            return Self::build_owned(src.to_owned(), n_levels, kernel, rule, step);
        }
        // Level 0 is copied during the first REDUCE, which streams the input once.
        let (level0, level1) = pyr_down_new(src, true);
        let mut levels = Vec::with_capacity(n_levels);
        // Invariant: `pyr_down_new(_, true)` always returns the copy.
        levels.push(level0.expect("level 0 copy requested"));
        levels.push(level1);
        Self::extend(levels, n_levels, kernel, rule, step)
    }

    fn build_owned(
        src: Plane,
        n_levels: usize,
        kernel: Kernel1d,
        rule: SizeRule,
        step: Step,
    ) -> Self {
        assert!(n_levels >= 1, "a pyramid needs at least one level");
        let mut levels = Vec::with_capacity(n_levels);
        levels.push(src);
        Self::extend(levels, n_levels, kernel, rule, step)
    }

    /// Appends REDUCE steps to `levels` (at least level 0) until it has `n_levels` levels.
    fn extend(
        mut levels: Vec<Plane>,
        n_levels: usize,
        kernel: Kernel1d,
        rule: SizeRule,
        step: Step,
    ) -> Self {
        for k in levels.len()..n_levels {
            let next = if step == Step::PyrDown {
                pyr_down_new(levels[k - 1].view(), false).1
            } else {
                let (h, w) = levels[k - 1].dim();
                let mut next = Plane::zeros((rule.reduced(h), rule.reduced(w)));
                step.run(levels[k - 1].view(), &kernel, rule, &mut next);
                next
            };
            levels.push(next);
        }
        Self {
            levels,
            first: 0,
            kernel,
            rule,
            step,
        }
    }
}

impl Step {
    fn run(self, src: ArrayView2<'_, f32>, kernel: &Kernel1d, rule: SizeRule, dst: &mut Plane) {
        match self {
            Step::PyrDown => pyr_down_into(src, dst),
            Step::Reduce => reduce_into(src, kernel, rule, dst),
        }
    }
}

/// The row-major data of `dst`, checked to have shape `dim`.
fn out_slice(dst: &mut Plane, dim: (usize, usize)) -> &mut [f32] {
    assert_eq!(
        dst.dim(),
        dim,
        "output plane has shape {:?}, expected {:?} (height, width)",
        dst.dim(),
        dim
    );
    match dst.as_slice_mut() {
        Some(s) => s,
        None => panic!("output plane must be in standard (row-major) layout"),
    }
}

/// Output columns `xo` (of `dw`) whose taps `2xo - r ..= 2xo + r` all lie inside `0..w`.
#[inline(always)]
fn interior(dw: usize, w: usize, r: usize) -> Range<usize> {
    let start = r.div_ceil(2);
    // Largest xo with 2xo + r <= w - 1.
    let end = if w > r {
        ((w - 1 - r) / 2 + 1).min(dw)
    } else {
        0
    };
    if start < end { start..end } else { 0..0 }
}

#[cfg(test)]
mod tests {
    use ndarray::array;

    use super::*;

    #[test]
    fn size_rules() {
        assert_eq!(
            (0..6)
                .map(|n| SizeRule::Ceil.reduced(n))
                .collect::<Vec<_>>(),
            vec![0, 1, 1, 2, 2, 3]
        );
        assert_eq!(
            (0..6)
                .map(|n| SizeRule::Floor.reduced(n))
                .collect::<Vec<_>>(),
            vec![0, 1, 1, 1, 2, 2]
        );
    }

    #[test]
    fn interior_columns() {
        assert_eq!(interior(320, 640, 2), 1..319);
        assert_eq!(interior(3, 5, 2), 1..2);
        assert!(interior(2, 4, 2).is_empty());
        assert_eq!(interior(1, 1, 2), 0..0);
    }

    #[test]
    fn pyr_down_of_small_images() {
        // 1x1 reflects onto itself.
        assert_eq!(pyr_down(array![[5.0f32]].view()), array![[5.0f32]]);
        // 1x3: [a b c] → columns 0 and 2: (6a + 8b + 2c)/16, (2a + 8b + 6c)/16.
        let out = pyr_down(array![[16.0f32, 0.0, 0.0]].view());
        assert_eq!(out, array![[6.0f32, 2.0]]);
    }

    #[test]
    fn serial_kernel_gives_the_row_by_row_bits() {
        // The one-thread kernel (two rows per sweep, outputs appended) equals `pyr_down_into`'s
        // row-by-row path, for odd and even sizes, a last unpaired row, and rows narrower than
        // the kernel; and so does `pyr_down` (dispatched).
        for (h, w) in [
            (240, 320),
            (15, 20),
            (8, 10),
            (4, 5),
            (2, 3),
            (1, 1),
            (7, 2),
            (3, 9),
        ] {
            let src = Plane::from_shape_fn((h, w), |(y, x)| {
                ((x * 37 + y * 101) % 251) as f32 * 0.731 - 40.0 + (x * y) as f32 * 1e-3
            });
            let s = src.as_slice().expect("standard layout");
            let (dh, dw) = (SizeRule::Ceil.reduced(h), SizeRule::Ceil.reduced(w));
            let mut want = Plane::zeros((dh, dw));
            pyr_down_into(src.view(), &mut want);
            let mut scratch = Vec::new();
            let (copy, got) = PyrDownSerial {
                s,
                h,
                w,
                copy: true,
                scratch: &mut scratch,
            }
            .run();
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            let want = want.as_slice().expect("standard layout");
            assert_eq!(bits(&got), bits(want), "{h}x{w}");
            assert_eq!(copy, s, "{h}x{w} level 0 copy");
            assert_eq!(pyr_down(src.view()).as_slice().map(bits), Some(bits(want)));
        }
    }

    #[test]
    fn refill_equals_a_fresh_pyramid() {
        let a = Plane::from_shape_fn((37, 23), |(y, x)| ((x * 13 + y * 7) % 97) as f32 * 1.3);
        let b = a.mapv(|v| 255.0 - v * 0.7);
        let c = Plane::from_shape_fn((9, 40), |(y, x)| (x + y) as f32);
        let k9 = Kernel1d::binomial9();
        for make in [
            &(|p: &Plane| Pyramid::gaussian(p.view(), 6)) as &dyn Fn(&Plane) -> Pyramid,
            &|p: &Plane| Pyramid::with_kernel(p.view(), 6, &k9, SizeRule::Floor),
        ] {
            let mut pyr = make(&a);
            pyr.refill(b.view());
            assert_eq!(pyr, make(&b));
            pyr.refill(c.view());
            assert_eq!(pyr, make(&c));
        }
    }

    #[test]
    fn level_sizes_of_640x480() {
        let p = Pyramid::gaussian(Plane::zeros((480, 640)).view(), 9);
        let dims: Vec<_> = p.levels().iter().map(|l| l.dim()).collect();
        assert_eq!(
            dims,
            vec![
                (480, 640),
                (240, 320),
                (120, 160),
                (60, 80),
                (30, 40),
                (15, 20),
                (8, 10),
                (4, 5),
                (2, 3)
            ]
        );
    }
}
