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

use crate::convolve::{
    PAR_MIN_SAMPLES, as_slice, contiguous, for_each_row_scratch, plane_from_vec, with_window_rows,
};
use crate::lanes::Taps;
use crate::{Border, Kernel1d};
use rocktrack_core::simd::{Kernel, dispatch};

/// How the size of a reduced axis follows from the size `n` of its source axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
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
    for_each_row_scratch(out, dw, w + w % 2, |yo, drow, buf| {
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
    let scratch = w + w % 2;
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
        let (level0, out) = dispatch(PyrDownSerial { s, h, w, copy });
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
}

impl Kernel for PyrDownSerial<'_> {
    type Output = (Vec<f32>, Vec<f32>);

    #[inline(always)]
    fn run(self) -> (Vec<f32>, Vec<f32>) {
        let PyrDownSerial { s, h, w, copy } = self;
        let (dh, dw) = (SizeRule::Ceil.reduced(h), SizeRule::Ceil.reduced(w));
        let scratch = w + w % 2;
        let pair = |yo: usize| &s[2 * yo * w..(2 * yo + 2).min(h) * w];
        let mut out = Vec::with_capacity(dh * dw);
        let mut level0 = Vec::with_capacity(if copy { h * w } else { 0 });
        let mut buf = vec![0.0f32; 2 * scratch];
        let (buf0, buf1) = buf.split_at_mut(scratch);
        // Two output rows per step: their y passes share three of their five source rows.
        // Outputs are appended (no zero-fill); each copied source row pair follows the y
        // pass that loaded it (measured faster than copying ahead of it).
        for yo in (0..dh).step_by(2) {
            if yo + 1 < dh {
                y_pass_pair(s, (h, w), yo, [&mut *buf0, &mut *buf1]);
                if copy {
                    level0.extend_from_slice(pair(yo));
                }
                x_pass_append(w, dw, &mut out, buf0);
                if copy {
                    level0.extend_from_slice(pair(yo + 1));
                }
                x_pass_append(w, dw, &mut out, buf1);
            } else {
                if copy {
                    level0.extend_from_slice(pair(yo));
                }
                // Zero-filling one row (hot in L1) is cheaper than the whole plane.
                out.resize((yo + 1) * dw, 0.0);
                pyr_down_row(s, (h, w), yo, &mut out[yo * dw..], buf0);
            }
        }
        (level0, out)
    }
}

/// Output row `yo` of [`pyr_down`] of the `(h, w)` row-major `s` into `drow` (`buf`: at least
/// `w + w % 2` samples of scratch).
#[inline(always)]
fn pyr_down_row(s: &[f32], (h, w): (usize, usize), yo: usize, drow: &mut [f32], buf: &mut [f32]) {
    let row = |t: isize| source_row(s, (h, w), 2 * yo as isize + t);
    let (r0, r1, r2, r3, r4) = (row(-2), row(-1), row(0), row(1), row(2));
    let rows = r0.iter().zip(r1).zip(r2).zip(r3).zip(r4);
    for (b, ((((a0, a1), a2), a3), a4)) in buf[..w].iter_mut().zip(rows) {
        *b = (a0 + a4) + 4.0 * (a1 + a3) + 6.0 * a2;
    }
    x_pass(w, drow, buf);
}

/// The y-filtered rows of output rows `yo` and `yo + 1` of [`pyr_down`] (as in two
/// [`pyr_down_row`] calls) into `buf0` and `buf1`: one sweep over the seven source rows,
/// each row by the same formula.
#[inline(always)]
fn y_pass_pair(s: &[f32], (h, w): (usize, usize), yo: usize, [buf0, buf1]: [&mut [f32]; 2]) {
    let row = |t: isize| source_row(s, (h, w), 2 * yo as isize + t);
    // (No `array::map` here: in the AVX2 copy it may stay an out-of-line call, and the
    // lengths it fixes would be lost to the loop below.)
    let (r0, r1, r2, r3) = (&row(-2)[..w], &row(-1)[..w], &row(0)[..w], &row(1)[..w]);
    let (r4, r5, r6) = (&row(2)[..w], &row(3)[..w], &row(4)[..w]);
    let (b0, b1) = (&mut buf0[..w], &mut buf1[..w]);
    for x in 0..w {
        let (a0, a1, a2, a3, a4, a5, a6) = (r0[x], r1[x], r2[x], r3[x], r4[x], r5[x], r6[x]);
        b0[x] = (a0 + a4) + 4.0 * (a1 + a3) + 6.0 * a2;
        b1[x] = (a2 + a6) + 4.0 * (a3 + a5) + 6.0 * a4;
    }
}

/// [`x_pass`] appending the `dw` outputs to `out` (no zero-fill of the row first).
#[inline(always)]
fn x_pass_append(w: usize, dw: usize, out: &mut Vec<f32>, buf: &mut [f32]) {
    let inner = interior(dw, w, 2);
    if inner.is_empty() {
        let start = out.len();
        out.resize(start + dw, 0.0);
        x_pass(w, &mut out[start..], buf);
        return;
    }
    let padded_w = w + w % 2;
    let buf = &mut buf[..padded_w];
    if padded_w > w {
        buf[w] = 0.0; // never read: only the even half of the last pair is used
    }
    let b = &buf[..w];
    let tap = |p: isize| Border::Reflect101.sample(b, p);
    let edge = |xo: usize| {
        let c = 2 * xo as isize;
        ((tap(c - 2) + tap(c + 2)) + 4.0 * (tap(c - 1) + tap(c + 1)) + 6.0 * tap(c)) * (1.0 / 256.0)
    };
    out.extend((0..inner.start).map(edge));
    // Output xo reads pairs xo-1 (both), xo (both) and the even half of xo+1. (In the
    // AVX2 copy of the caller this `extend` stays an out-of-line SSE loop, which measured
    // faster than the AVX2 versions of it the compiler produced.)
    let (pairs, _) = buf.as_chunks::<2>();
    let p = &pairs[inner.start - 1..inner.end + 1];
    let triples = p.iter().zip(&p[1..]).zip(&p[2..]);
    out.extend(
        triples
            .map(|((l, m), r)| ((l[0] + r[0]) + 4.0 * (l[1] + m[1]) + 6.0 * m[0]) * (1.0 / 256.0)),
    );
    out.extend((inner.end..dw).map(edge));
}

/// Source row `y` (any index, mapped by reflect-101) of the `(h, w)` row-major `s`.
#[inline(always)]
fn source_row(s: &[f32], (h, w): (usize, usize), y: isize) -> &[f32] {
    // Invariant: reflect-101 always maps into 0..h.
    let sy = Border::Reflect101
        .index(y, h)
        .expect("reflect-101 maps inside");
    &s[sy * w..(sy + 1) * w]
}

/// The x pass of [`pyr_down`]: `drow[xo]` from the y-filtered row `buf[..w]` (`buf` holds at
/// least `w + w % 2` samples).
#[inline(always)]
fn x_pass(w: usize, drow: &mut [f32], buf: &mut [f32]) {
    let dw = drow.len();
    // The interior of the x pass: kept columns whose five taps all lie inside the row.
    let inner = interior(dw, w, 2);
    // The y-filtered row, padded to an even length so it splits into (even, odd) pairs.
    let padded_w = w + w % 2;
    let buf = &mut buf[..padded_w];
    if padded_w > w {
        buf[w] = 0.0; // never read: only the even half of the last pair is used
    }
    let b = &buf[..w];
    let tap = |p: isize| Border::Reflect101.sample(b, p);
    for xo in (0..inner.start).chain(inner.end..dw) {
        let c = 2 * xo as isize;
        drow[xo] = ((tap(c - 2) + tap(c + 2)) + 4.0 * (tap(c - 1) + tap(c + 1)) + 6.0 * tap(c))
            * (1.0 / 256.0);
    }
    if !inner.is_empty() {
        // Output xo reads pairs xo-1 (both), xo (both) and the even half of xo+1.
        let (pairs, _) = buf.as_chunks::<2>();
        let p = &pairs[inner.start - 1..inner.end + 1];
        let triples = p.iter().zip(&p[1..]).zip(&p[2..]);
        for (d, ((l, m), r)) in drow[inner.clone()].iter_mut().zip(triples) {
            *d = ((l[0] + r[0]) + 4.0 * (l[1] + m[1]) + 6.0 * m[0]) * (1.0 / 256.0);
        }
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
/// construction. Levels are indexed like Itti's scales σ (0-based, spec conventions).
#[derive(Debug, Clone, PartialEq)]
pub struct Pyramid {
    levels: Vec<Plane>,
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

    /// Level `k` (level 0 is the input).
    ///
    /// # Panics
    /// If `k >= self.n_levels()`.
    pub fn level(&self, k: usize) -> ArrayView2<'_, f32> {
        assert!(
            k < self.levels.len(),
            "pyramid level {k} requested, the pyramid has {} levels",
            self.levels.len()
        );
        self.levels[k].view()
    }

    /// Number of levels, at least 1.
    pub fn n_levels(&self) -> usize {
        self.levels.len()
    }

    /// All levels, finest first.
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
        if src.dim() != self.levels[0].dim() {
            *self = Self::build(
                src,
                self.levels.len(),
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
