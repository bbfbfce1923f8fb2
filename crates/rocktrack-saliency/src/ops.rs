//! Private image primitives tuned for the saliency hot path: half-pixel resize and the fused
//! across-scale difference (REDUCE lives in [`crate::reduce`]).
//!
//! Each reproduces an OpenCV operation to float32 rounding (spec §1.2–§1.4); the parity
//! tests against `rocktrack-pyramid` and the OpenCV references live in the test suite.

use std::cell::RefCell;
use std::rc::Rc;

use ndarray::{Array2, ArrayView2};
use rocktrack_core::Plane;

use crate::params::AcrossScaleInterpolation;

/// Sampling table of one axis: for each output index, two source indices and the weight of
/// the second (bilinear), or one index with weight 0 (nearest).
pub(crate) struct AxisMap {
    idx0: Vec<usize>,
    idx1: Vec<usize>,
    frac: Vec<f32>,
    /// The maximal runs of outputs sharing one source pair as blocks of 8 outputs, in increasing order: `(start, i0, i1, fracs)` writes
    /// outputs `start..start + 8` from pair `(i0, i1)`. A run shorter than 8 writes into the
    /// runs after it, which later blocks overwrite; a longer one ends with a block
    /// overlapping its previous one.
    blocks: Vec<(usize, usize, usize, [f32; 8])>,
    /// The outputs after the last block start that no block covers exactly: `(d, i0, i1)`,
    /// written one by one after every block.
    tail: Vec<(usize, usize, usize)>,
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
                        // `s > 0`, so truncation is `floor` (without the libm call).
                        let i0 = s as usize;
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
                    // `s ≥ 0`: truncation is `floor`.
                    let i0 = s as usize;
                    idx0.push(i0);
                    idx1.push((i0 + 1).min(n_in - 1));
                    frac.push((s - i0 as f64) as f32);
                }
                AcrossScaleInterpolation::Nearest => {
                    // `d·scale ≥ 0`: truncation is `floor`.
                    let i0 = ((d as f64 * scale) as usize).min(n_in - 1);
                    idx0.push(i0);
                    idx1.push(i0);
                    frac.push(0.0);
                }
            }
        }
        // Maximal runs of outputs sharing one source pair: `(start, end, i0, i1)`.
        let mut runs: Vec<(usize, usize, usize, usize)> = Vec::new();
        for (d, (&i0, &i1)) in idx0.iter().zip(&idx1).enumerate() {
            match runs.last_mut() {
                Some(r) if (r.2, r.3) == (i0, i1) => r.1 = d + 1,
                _ => runs.push((d, d + 1, i0, i1)),
            }
        }
        let mut blocks = Vec::new();
        let mut tail = Vec::new();
        let block = |start: usize, a: usize, b: usize| {
            let mut f = [0.0f32; 8];
            f.copy_from_slice(&frac[start..start + 8]);
            (start, a, b, f)
        };
        for &(start, end, a, b) in &runs {
            if start + 8 > n_out {
                tail.extend((start..end).map(|d| (d, a, b)));
            } else if end - start <= 8 {
                blocks.push(block(start, a, b));
            } else {
                let mut p = start;
                while p + 8 < end {
                    blocks.push(block(p, a, b));
                    p += 8;
                }
                blocks.push(block(end - 8, a, b));
            }
        }
        Self {
            idx0,
            idx1,
            frac,
            blocks,
            tail,
        }
    }
}

/// How many axis tables [`axis_map`] keeps per thread (a frame needs about eight).
const AXIS_CACHE_SIZE: usize = 32;

/// One memoised axis table: `(n_in, n_out, interp, table)`.
type AxisCacheEntry = (usize, usize, AcrossScaleInterpolation, Rc<AxisMap>);

thread_local! {
    /// Recently built axis tables by `(n_in, n_out, interp)`: the same few sizes recur in
    /// every across-scale difference and every frame. Pure values, so caching cannot change
    /// any result.
    static AXIS_CACHE: RefCell<Vec<AxisCacheEntry>> =
        const { RefCell::new(Vec::new()) };
}

/// The `(x, y)` tables ([`AxisMap::new`], memoised per thread) of a resize from `(sh, sw)`
/// to `(h, w)`, with one cache access.
fn axis_maps(
    (sh, sw): (usize, usize),
    (h, w): (usize, usize),
    interp: AcrossScaleInterpolation,
) -> (Rc<AxisMap>, Rc<AxisMap>) {
    AXIS_CACHE.with(|cache| {
        let mut cache = cache.borrow_mut();
        let xm = cached_map(&mut cache, sw, w, interp);
        let ym = cached_map(&mut cache, sh, h, interp);
        (xm, ym)
    })
}

/// The table for `(n_in, n_out, interp)` from `cache`, built and inserted if missing.
fn cached_map(
    cache: &mut Vec<AxisCacheEntry>,
    n_in: usize,
    n_out: usize,
    interp: AcrossScaleInterpolation,
) -> Rc<AxisMap> {
    if let Some(e) = cache
        .iter()
        .find(|e| e.0 == n_in && e.1 == n_out && e.2 == interp)
    {
        return Rc::clone(&e.3);
    }
    let map = Rc::new(AxisMap::new(n_in, n_out, interp));
    if cache.len() >= AXIS_CACHE_SIZE {
        cache.remove(0);
    }
    cache.push((n_in, n_out, interp, Rc::clone(&map)));
    map
}

/// Every row of `src` resampled horizontally to `xm`'s output width `w`, row-major `sh × w`.
fn resample_rows(src: ArrayView2<'_, f32>, xm: &AxisMap) -> Vec<f32> {
    let (sh, sw) = src.dim();
    let mut rows = vec![0.0f32; sh * xm.idx0.len()];
    let mut scratch = Vec::new();
    let src = contiguous(src, &mut scratch);
    rocktrack_core::simd::dispatch(ResampleRows {
        src,
        sw,
        xm,
        rows: &mut rows,
    });
    rows
}

/// `src` as one row-major slice (copied into `scratch` unless it already is one).
fn contiguous<'a>(src: ArrayView2<'a, f32>, scratch: &'a mut Vec<f32>) -> &'a [f32] {
    match src.to_slice() {
        Some(s) => s,
        None => {
            scratch.clear();
            scratch.extend(src.iter().copied());
            scratch
        }
    }
}

/// [`resample_rows_into`] as a dispatched kernel.
struct ResampleRows<'a> {
    src: &'a [f32],
    sw: usize,
    xm: &'a AxisMap,
    rows: &'a mut [f32],
}

impl rocktrack_core::simd::Kernel for ResampleRows<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        resample_rows_into(self.src, self.sw, self.xm, self.rows);
    }
}

/// Every row of the row-major `src` (`sw` wide) resampled horizontally into `rows`
/// (`xm`'s output width `w`, row-major): output `d` of a row is `r[a] + (r[b] − r[a])·fx`.
///
/// Block by block of 8 outputs, each over every source row (the block's pair and weights
/// stay in registers); each output's final value is that of its own run.
#[inline(always)]
fn resample_rows_into(src: &[f32], sw: usize, xm: &AxisMap, rows: &mut [f32]) {
    let w = xm.idx0.len();
    if w == 0 || sw == 0 {
        return;
    }
    for &(start, a, b, fx) in &xm.blocks {
        assert!(a < sw && b < sw && start + 8 <= w);
        for (r, o) in src.chunks_exact(sw).zip(rows.chunks_exact_mut(w)) {
            let (ra, rb) = (r[a], r[b]);
            let diff = rb - ra;
            let o: &mut [f32; 8] = (&mut o[start..start + 8]).try_into().expect("8 long");
            for k in 0..8 {
                o[k] = ra + diff * fx[k];
            }
        }
    }
    for &(d, a, b) in &xm.tail {
        for (r, o) in src.chunks_exact(sw).zip(rows.chunks_exact_mut(w)) {
            let (ra, rb) = (r[a], r[b]);
            o[d] = ra + (rb - ra) * xm.frac[d];
        }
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
    let (xm, ym) = axis_maps((sh, sw), (h, w), interp);
    let rows = resample_rows(src, &xm);
    rocktrack_core::simd::dispatch(ApplyRows {
        rows: &rows,
        ym: &ym,
        out,
        f,
    });
}

/// The vertical pass of [`resize_apply`]: `out[y, x] = f(out[y, x], lerp of two rows)`.
struct ApplyRows<'a, F> {
    rows: &'a [f32],
    ym: &'a AxisMap,
    out: &'a mut Plane,
    f: F,
}

impl<F: Fn(f32, f32) -> f32> rocktrack_core::simd::Kernel for ApplyRows<'_, F> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let Self { rows, ym, out, f } = self;
        let w = out.ncols();
        for y in 0..out.nrows() {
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
}

/// `f(centre[y, x], resized_surround[y, x])` as a new plane of `centre`'s shape: the same
/// values as [`resize_apply`] on a copy of `centre`, without the copy (for the across-scale
/// difference `|c − s↑|`, where the copy of the centre level is pure overhead).
#[cfg(test)]
pub(crate) fn resize_combine(
    centre: ArrayView2<'_, f32>,
    surround: ArrayView2<'_, f32>,
    interp: AcrossScaleInterpolation,
    f: impl Fn(f32, f32) -> f32,
) -> Plane {
    let mut planes = resize_combine_each(centre, &[surround], interp, f);
    // Invariant: one plane per surround.
    planes.pop().expect("one plane")
}

/// [`resize_combine`] of one centre with each of `surrounds`, row by row: each centre row is
/// read once for all of them (it stays in L1 between them), where one call per surround
/// would stream the centre level from memory once per surround.
pub(crate) fn resize_combine_each(
    centre: ArrayView2<'_, f32>,
    surrounds: &[ArrayView2<'_, f32>],
    interp: AcrossScaleInterpolation,
    f: impl Fn(f32, f32) -> f32,
) -> Vec<Plane> {
    let (h, w) = centre.dim();
    let mut maps = Vec::with_capacity(surrounds.len());
    let mut total = 0;
    for s in surrounds {
        let (sh, sw) = s.dim();
        let (xm, ym) = axis_maps((sh, sw), (h, w), interp);
        maps.push((*s, sh, sw, xm, ym));
        total += sh * w;
    }
    let data = COMBINE_ROWS.with(|buf| {
        let mut buf = buf.borrow_mut();
        if buf.len() < total {
            buf.resize(total, 0.0);
        }
        // The surround rows resampled horizontally, one block of `sh × w` per surround.
        let mut rest = &mut buf[..total];
        let mut rows: Vec<(&[f32], &AxisMap)> = Vec::with_capacity(maps.len());
        for (s, sh, sw, xm, ym) in &maps {
            let (block, tail) = rest.split_at_mut(sh * w);
            let mut copy = Vec::new();
            let src = contiguous(*s, &mut copy);
            rocktrack_core::simd::dispatch(ResampleRows {
                src,
                sw: *sw,
                xm,
                rows: block,
            });
            rows.push((block, ym));
            rest = tail;
        }
        rocktrack_core::simd::dispatch(CombineRows {
            centre,
            rows: &rows,
            f,
        })
    });
    let mut planes = Vec::with_capacity(data.len());
    for d in data {
        // Invariant: one value per centre pixel, in standard order.
        planes.push(Plane::from_shape_vec((h, w), d).expect("h · w values"));
    }
    planes
}

thread_local! {
    /// The horizontally resampled surround rows of [`resize_combine_each`], reused: every
    /// value is written before it is read.
    static COMBINE_ROWS: RefCell<Vec<f32>> = const { RefCell::new(Vec::new()) };
}

/// The vertical pass of [`resize_combine_each`]: each output row of each surround combined
/// with the lerp of two of its horizontally resampled rows.
struct CombineRows<'a, 'b, F> {
    centre: ArrayView2<'a, f32>,
    /// Per surround, its resampled rows (row-major, the centre's width) and vertical table.
    rows: &'b [(&'b [f32], &'b AxisMap)],
    f: F,
}

impl<F: Fn(f32, f32) -> f32> rocktrack_core::simd::Kernel for CombineRows<'_, '_, F> {
    type Output = Vec<Vec<f32>>;

    #[inline(always)]
    fn run(self) -> Vec<Vec<f32>> {
        let Self { centre, rows, f } = self;
        let (h, w) = centre.dim();
        let mut data: Vec<Vec<f32>> = Vec::with_capacity(rows.len());
        for _ in rows {
            data.push(Vec::with_capacity(h * w));
        }
        let mut scratch = Vec::new();
        for y in 0..h {
            let c = rocktrack_core::row_slice(centre, y, &mut scratch);
            for (out, &(rows, ym)) in data.iter_mut().zip(rows) {
                let r0 = &rows[ym.idx0[y] * w..(ym.idx0[y] + 1) * w];
                let r1 = &rows[ym.idx1[y] * w..(ym.idx1[y] + 1) * w];
                let fy = ym.frac[y];
                out.extend(
                    c.iter()
                        .zip(r0)
                        .zip(r1)
                        .map(|((&c, &a), &b)| f(c, a + (b - a) * fy)),
                );
            }
        }
        data
    }
}

/// A resize that is never stored: calls `f(y, row)` with each output row in order, so a
/// frame-size upsampling can be consumed row by row (spec §1.7) without a frame-size plane.
pub(crate) struct RowResizer {
    ym: Rc<AxisMap>,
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
        let (xm, ym) = axis_maps((sh, sw), (h, w), interp);
        let rows = resample_rows(src, &xm);
        Self { ym, rows, w }
    }

    /// The two horizontally resampled source rows output row `y` interpolates and the weight
    /// of the second: output row `y` is `a + (b − a)·fy` element by element.
    pub(crate) fn pair(&self, y: usize) -> (&[f32], &[f32], f32) {
        let w = self.w;
        let (i0, i1) = (self.ym.idx0[y], self.ym.idx1[y]);
        (
            &self.rows[i0 * w..(i0 + 1) * w],
            &self.rows[i1 * w..(i1 + 1) * w],
            self.ym.frac[y],
        )
    }

    /// The source rows output row `y` interpolates, `(i0, i1, fy)`: the row is
    /// `a + (b − a)·fy` with `a`, `b` from [`Self::source_row`] `i0`, `i1`.
    #[inline(always)]
    pub(crate) fn source_rows(&self, y: usize) -> (usize, usize, f32) {
        (self.ym.idx0[y], self.ym.idx1[y], self.ym.frac[y])
    }

    /// Horizontally resampled source row `i` (`w` long).
    #[inline(always)]
    pub(crate) fn source_row(&self, i: usize) -> &[f32] {
        &self.rows[i * self.w..(i + 1) * self.w]
    }

    /// Output row `y` into `out` (`w` long).
    #[cfg(test)]
    pub(crate) fn row(&self, y: usize, out: &mut [f32]) {
        let (r0, r1, fy) = self.pair(y);
        for ((o, &a), &b) in out.iter_mut().zip(r0).zip(r1) {
            *o = a + (b - a) * fy;
        }
    }

    /// Minimum and maximum of output row `y` without storing it (NaN samples skipped).
    fn row_extrema(&self, y: usize) -> (f32, f32) {
        let (r0, r1, fy) = self.pair(y);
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

    /// Minimum and maximum over every output pixel, evaluating every pixel (NaN skipped;
    /// `(∞, −∞)` if all are NaN). The reference for [`Self::extrema`].
    pub(crate) fn extrema_brute_force(&self) -> (f32, f32) {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for y in 0..self.ym.idx0.len() {
            let (l, u) = self.row_extrema(y);
            lo = lo.min(l);
            hi = hi.max(u);
        }
        (lo, hi)
    }

    /// The same minimum and maximum as [`Self::extrema_brute_force`], evaluating only the
    /// pixels that can attain them.
    ///
    /// An output pixel is `v = a + (b − a)·fy` in f32 with `fy ∈ [0, 1]`: its exact value lies
    /// between `a` and `b`, and three roundings move it by at most `6u·max(|a|, |b|)`
    /// (`u = 2⁻²⁴`, plus an underflow term). So a column of a row pair whose bound
    /// `max(a, b) + 6u·max(|a|, |b|)` is below a value already evaluated cannot hold the
    /// maximum (likewise for the minimum), and only the few columns near the extreme
    /// source samples are evaluated, with the very expression of the brute force, so the
    /// result is bit-identical (the order of `min`/`max` does not matter for NaN-free data
    /// up to the sign of a zero extremum, which the callers' quantisation ignores).
    /// Non-finite or huge samples fall back to the brute force.
    pub(crate) fn extrema(&self) -> (f32, f32) {
        rocktrack_core::simd::dispatch(Extrema(self))
    }

    /// The body of [`Self::extrema`], inlined into its dispatched kernel.
    #[inline(always)]
    fn extrema_body(&self) -> (f32, f32) {
        let w = self.w;
        let h = self.ym.idx0.len();
        if h == 0 || w == 0 {
            return (f32::INFINITY, f32::NEG_INFINITY);
        }
        let src = |i: usize| &self.rows[i * w..(i + 1) * w];
        // Per source row: minimum, maximum and whether it holds a NaN.
        let n_src = self.rows.len() / w;
        let mut row_lo = Vec::with_capacity(n_src);
        let mut row_hi = Vec::with_capacity(n_src);
        for i in 0..n_src {
            let (l, u, nan) = plain_extrema(src(i));
            // Huge values could overflow inside the lerp; NaN/∞ break the bounds.
            if nan || !(l >= -HUGE && u <= HUGE) {
                return self.extrema_brute_force();
            }
            row_lo.push(l);
            row_hi.push(u);
        }
        // Row bands sharing one source pair: `(i0, i1, y_start, y_end)`, with the pair's
        // bounds `(min, max, max |·|)`.
        let mut bands: Vec<(usize, usize, usize, usize)> = Vec::new();
        for y in 0..h {
            let key = (self.ym.idx0[y], self.ym.idx1[y]);
            match bands.last_mut() {
                Some(b) if (b.0, b.1) == key => b.3 = y + 1,
                _ => bands.push((key.0, key.1, y, y + 1)),
            }
        }
        let band_hi = |b: &(usize, usize, usize, usize)| row_hi[b.0].max(row_hi[b.1]);
        let band_lo = |b: &(usize, usize, usize, usize)| row_lo[b.0].min(row_lo[b.1]);
        let band_slack = |b: &(usize, usize, usize, usize)| {
            let abs = band_hi(b).abs().max(band_lo(b).abs());
            f64::from(abs) * REL + ABS
        };
        let eval = |y: usize, x: usize| {
            let (r0, r1, fy) = self.pair(y);
            let (a, b) = (r0[x], r1[x]);
            a + (b - a) * fy
        };
        // Seeds: the band with the largest (smallest) source value, at the column of its
        // largest `max(a, b)` (smallest `min(a, b)`).
        let mut hi_band = 0;
        let mut lo_band = 0;
        for (k, b) in bands.iter().enumerate() {
            if band_hi(b) > band_hi(&bands[hi_band]) {
                hi_band = k;
            }
            if band_lo(b) < band_lo(&bands[lo_band]) {
                lo_band = k;
            }
        }
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        {
            let (i0, i1, y0, y1) = bands[hi_band];
            let x = argbest(src(i0), src(i1), |a, b| a.max(b), |v, m| v > m);
            for y in y0..y1 {
                hi = hi.max(eval(y, x));
            }
            let (i0, i1, y0, y1) = bands[lo_band];
            let x = argbest(src(i0), src(i1), |a, b| a.min(b), |v, m| v < m);
            for y in y0..y1 {
                lo = lo.min(eval(y, x));
            }
        }
        // Columns whose bounds reach the seeds' values are evaluated exactly; bands whose
        // bounds cannot reach them are skipped whole.
        let (hi_cut, lo_cut) = (f64::from(hi), f64::from(lo));
        for b in &bands {
            let &(i0, i1, y0, y1) = b;
            let slack = band_slack(b);
            if f64::from(band_hi(b)) + slack >= hi_cut {
                for (x, (&p, &q)) in src(i0).iter().zip(src(i1)).enumerate() {
                    if f64::from(p.max(q)) + slack >= hi_cut {
                        for y in y0..y1 {
                            hi = hi.max(eval(y, x));
                        }
                    }
                }
            }
            if f64::from(band_lo(b)) - slack <= lo_cut {
                for (x, (&p, &q)) in src(i0).iter().zip(src(i1)).enumerate() {
                    if f64::from(p.min(q)) - slack <= lo_cut {
                        for y in y0..y1 {
                            lo = lo.min(eval(y, x));
                        }
                    }
                }
            }
        }
        (lo, hi)
    }
}

/// Samples above this magnitude send [`RowResizer::extrema`] to the brute force.
const HUGE: f32 = 1.0e37;
/// Relative rounding bound of `a + (b − a)·f` against its exact value: `6u`, `u = 2⁻²⁴`
/// (the proven bound is `(5u + O(u²))·max(|a|, |b|)`).
const REL: f64 = 6.0 / 16_777_216.0;
/// Absolute bound of the underflow in the product (far above 2⁻¹⁴⁹).
const ABS: f64 = 1.0e-40;

/// [`RowResizer::extrema`] as a dispatched kernel.
struct Extrema<'a>(&'a RowResizer);

impl rocktrack_core::simd::Kernel for Extrema<'_> {
    type Output = (f32, f32);

    #[inline(always)]
    fn run(self) -> (f32, f32) {
        self.0.extrema_body()
    }
}

/// Minimum, maximum (NaN skipped) and whether a NaN occurred, in vectorisable lanes.
///
/// NaN is detected from the largest magnitude bit pattern (`|v|` as an integer above that of
/// `+∞`), in a loop of its own: a `bool` lane OR of `is_nan()` beside the float lanes
/// compiled to scalar compares in the AVX-512 copy (about 10 µs of a 640×480 frame's ROI
/// extraction).
#[inline(always)]
fn plain_extrema(s: &[f32]) -> (f32, f32, bool) {
    const MAGNITUDE: u32 = 0x7fff_ffff;
    const INF_BITS: u32 = 0x7f80_0000;
    let mut lo = [f32::INFINITY; 8];
    let mut hi = [f32::NEG_INFINITY; 8];
    let mut mag = [0u32; 8];
    let (chunks, rest) = s.as_chunks::<8>();
    // Two loops: with the float and the integer lanes in one, LLVM's SLP vectoriser mixed
    // scalar and 128-bit code in the AVX-512 copy.
    for c in chunks {
        for k in 0..8 {
            let v = c[k];
            lo[k] = if v < lo[k] { v } else { lo[k] };
            hi[k] = if v > hi[k] { v } else { hi[k] };
        }
    }
    for c in chunks {
        for k in 0..8 {
            mag[k] = mag[k].max(c[k].to_bits() & MAGNITUDE);
        }
    }
    for &v in rest {
        lo[0] = if v < lo[0] { v } else { lo[0] };
        hi[0] = if v > hi[0] { v } else { hi[0] };
        mag[0] = mag[0].max(v.to_bits() & MAGNITUDE);
    }
    (
        lo.iter().fold(f32::INFINITY, |m, &v| m.min(v)),
        hi.iter().fold(f32::NEG_INFINITY, |m, &v| m.max(v)),
        mag.iter().any(|&m| m > INF_BITS),
    )
}

/// The first column whose `pick(a, b)` is best under `better` (`a`, `b` non-empty).
#[inline(always)]
fn argbest(
    a: &[f32],
    b: &[f32],
    pick: impl Fn(f32, f32) -> f32,
    better: impl Fn(f32, f32) -> bool,
) -> usize {
    let mut best = 0;
    let mut m = pick(a[0], b[0]);
    for (x, (&p, &q)) in a.iter().zip(b).enumerate().skip(1) {
        let v = pick(p, q);
        if better(v, m) {
            best = x;
            m = v;
        }
    }
    best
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

    /// A deterministic pseudo-random map; `spread` sets how far values are from `base`.
    fn noisy(h: usize, w: usize, seed: u64, base: f32, spread: f32) -> Plane {
        let mut state = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        Plane::from_shape_fn((h, w), |_| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let u = (state >> 40) as f32 / (1u64 << 24) as f32;
            base + spread * (u - 0.5)
        })
    }

    const INTERPS: [AcrossScaleInterpolation; 3] = [
        AcrossScaleInterpolation::Bilinear,
        AcrossScaleInterpolation::BilinearSampleGrid,
        AcrossScaleInterpolation::Nearest,
    ];

    fn assert_extrema_agree(src: &Plane, out: (usize, usize)) {
        for interp in INTERPS {
            let rs = RowResizer::new(src.view(), out, interp);
            let fast = rs.extrema();
            let slow = rs.extrema_brute_force();
            // `==` identifies ±0, the only freedom `extrema` takes.
            assert!(
                fast.0 == slow.0 && fast.1 == slow.1,
                "{:?} -> {out:?} {interp:?}: {fast:?} vs {slow:?}",
                src.dim()
            );
            // And both are the extrema of the stored resize.
            let mut lo = f32::INFINITY;
            let mut hi = f32::NEG_INFINITY;
            let mut row = vec![0.0; out.1];
            for y in 0..out.0 {
                rs.row(y, &mut row);
                for &v in &row {
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
            assert!(lo == fast.0 && hi == fast.1);
        }
    }

    #[test]
    fn upsample_extrema_match_brute_force() {
        let shapes = [
            ((1, 1), (1, 1)),
            ((1, 1), (7, 9)),
            ((1, 5), (3, 80)),
            ((6, 1), (95, 2)),
            ((2, 2), (32, 32)),
            ((30, 40), (480, 640)),
            ((24, 32), (384, 512)),
            ((7, 9), (5, 4)),
            ((13, 11), (13, 11)),
            ((19, 15), (301, 239)),
        ];
        for (k, &(src, out)) in shapes.iter().enumerate() {
            let seed = k as u64;
            // Plain, large offset (rounding in every lerp), tiny spread, and negative values.
            for (base, spread) in [(100.0, 200.0), (1.0e6, 3.0), (5.0, 1.0e-5), (-3.0, 4.0)] {
                assert_extrema_agree(&noisy(src.0, src.1, seed, base, spread), out);
            }
            // Flat maps and a single spike.
            assert_extrema_agree(&Plane::from_elem(src, 2.5), out);
            assert_extrema_agree(&Plane::zeros(src), out);
            let mut spike = Plane::zeros(src);
            spike[[src.0 / 2, src.1 / 2]] = 1.0;
            assert_extrema_agree(&spike, out);
        }
    }

    /// `plain_extrema` against the plain definition, with a NaN (either sign, quiet or
    /// signalling) at every position of the vector chunks and of the tail.
    #[test]
    fn plain_extrema_flags_every_nan() {
        let naive = |s: &[f32]| {
            let lo = s
                .iter()
                .filter(|v| !v.is_nan())
                .fold(f32::INFINITY, |m, &v| m.min(v));
            let hi = s
                .iter()
                .filter(|v| !v.is_nan())
                .fold(f32::NEG_INFINITY, |m, &v| m.max(v));
            (lo, hi, s.iter().any(|v| v.is_nan()))
        };
        let nans = [
            f32::NAN,
            -f32::NAN,
            f32::from_bits(0x7f80_0001),
            f32::from_bits(0xff80_0001),
        ];
        for len in 0..27 {
            let base: Vec<f32> = (0..len).map(|i| ((i * 7) % 11) as f32 - 5.0).collect();
            assert_eq!(plain_extrema(&base), naive(&base), "len {len}");
            let mut inf = base.clone();
            if let Some(v) = inf.last_mut() {
                *v = f32::NEG_INFINITY;
                assert_eq!(plain_extrema(&inf), naive(&inf), "len {len}, -inf");
            }
            for at in 0..len {
                for &nan in &nans {
                    let mut s = base.clone();
                    s[at] = nan;
                    let (lo, hi, flag) = plain_extrema(&s);
                    let want = naive(&s);
                    assert!(flag, "len {len}, NaN {:#x} at {at}", nan.to_bits());
                    assert_eq!((lo, hi), (want.0, want.1), "len {len}, NaN at {at}");
                }
            }
        }
    }

    #[test]
    fn upsample_extrema_with_non_finite_samples_fall_back() {
        let mut m = noisy(5, 6, 3, 10.0, 5.0);
        m[[2, 3]] = f32::NAN;
        let rs = RowResizer::new(m.view(), (40, 48), AcrossScaleInterpolation::Bilinear);
        let (fast, slow) = (rs.extrema(), rs.extrema_brute_force());
        assert!(fast.0 == slow.0 && fast.1 == slow.1);
        m[[2, 3]] = f32::INFINITY;
        let rs = RowResizer::new(m.view(), (40, 48), AcrossScaleInterpolation::Bilinear);
        let (fast, slow) = (rs.extrema(), rs.extrema_brute_force());
        assert_eq!(fast.1.to_bits(), slow.1.to_bits());
        assert_eq!(fast.0.is_nan(), slow.0.is_nan());
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]
        #[test]
        fn upsample_extrema_match_brute_force_prop(
            sh in 1usize..8, sw in 1usize..8, oh in 1usize..32, ow in 1usize..32,
            seed in 0u64..1000, base in -1.0e4f32..1.0e4, spread in 1.0e-4f32..1.0e3,
        ) {
            assert_extrema_agree(&noisy(sh, sw, seed, base, spread), (oh, ow));
        }
    }

    #[test]
    fn resample_rows_equals_per_output_lerp() {
        for sw in [1usize, 2, 3, 5, 10, 20, 40] {
            for w in [1usize, 3, 7, 8, 9, 15, 16, 17, 40, 80, 160, 13] {
                let src = noisy(3, sw, (sw * 1000 + w) as u64, 1.0, 30.0);
                for interp in INTERPS {
                    let xm = AxisMap::new(sw, w, interp);
                    let rows = resample_rows(src.view(), &xm);
                    for y in 0..3 {
                        for d in 0..w {
                            let (ra, rb) = (src[[y, xm.idx0[d]]], src[[y, xm.idx1[d]]]);
                            let want = ra + (rb - ra) * xm.frac[d];
                            assert_eq!(
                                rows[y * w + d].to_bits(),
                                want.to_bits(),
                                "{sw} -> {w} {interp:?} at ({y}, {d})"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn resize_combine_each_equals_one_call_per_surround() {
        let c = noisy(30, 41, 21, 3.0, 50.0);
        let ss = [
            noisy(4, 6, 22, 2.0, 40.0),
            noisy(2, 3, 23, 1.0, 9.0),
            noisy(30, 41, 24, 0.0, 5.0),
        ];
        let views: Vec<_> = ss.iter().map(|s| s.view()).collect();
        let bits = |p: &Plane| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        for interp in INTERPS {
            for k in 0..=views.len() {
                let got = resize_combine_each(c.view(), &views[..k], interp, |c, s| (c - s).abs());
                assert_eq!(got.len(), k);
                for (g, s) in got.iter().zip(&views) {
                    let want = resize_combine(c.view(), *s, interp, |c, s| (c - s).abs());
                    assert_eq!(bits(g), bits(&want), "{interp:?} {:?}", s.dim());
                }
            }
        }
    }

    #[test]
    fn resize_combine_equals_resize_apply_on_a_copy() {
        for (centre, surround) in [((120, 160), (15, 20)), ((7, 5), (2, 3)), ((1, 9), (1, 2))] {
            let c = noisy(centre.0, centre.1, 11, 3.0, 50.0);
            let s = noisy(surround.0, surround.1, 12, 2.0, 40.0);
            for interp in INTERPS {
                let mut want = c.clone();
                resize_apply(s.view(), &mut want, interp, |c, s| (c - s).abs());
                let got = resize_combine(c.view(), s.view(), interp, |c, s| (c - s).abs());
                let bits = |p: &Plane| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "{centre:?} {interp:?}");
                // A non-contiguous centre.
                let ct = c.t().to_owned();
                let mut want = ct.t().to_owned();
                resize_apply(s.view(), &mut want, interp, |c, s| (c + s).abs());
                let got = resize_combine(ct.t(), s.view(), interp, |c, s| (c + s).abs());
                assert_eq!(bits(&got), bits(&want));
            }
        }
    }
}
