//! Resampling for the across-scale operations of the saliency model (spec §1.4, §1.6,
//! §1.7): tables per axis ([`AxisMap`]) in `f64` positions, the resize fused with a pointwise
//! combination (the across-scale difference `|c − s↑|` without an upsampled plane), and a
//! resize consumed row by row ([`RowResizer`]: the frame-size upsampling of S is never
//! stored). Three rules ([`AcrossScaleInterpolation`]): OpenCV `INTER_LINEAR` and
//! `INTER_NEAREST` and the REDUCE sample-grid bilinear.
//!
//! Positions are formed in `f64` and the weights rounded once to `f32`; [`crate::resize`]
//! forms them in `f32` as OpenCV's float path does, so the two bilinear resizes differ by
//! float32 rounding only (tested below). The tables a caller reuses (every frame needs the
//! same few) are kept in a [`Resampler`] the caller owns.

use std::sync::{Arc, Mutex};

use ndarray::{Array2, ArrayView2};
use rocktrack_core::Plane;
use serde::{Deserialize, Serialize};

/// Interpolation of a coarser map onto a finer grid (the across-scale difference of spec
/// §1.4 and the upsampling of S, §1.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AcrossScaleInterpolation {
    /// Half-pixel bilinear, OpenCV `INTER_LINEAR`. DEFAULT.
    Bilinear,
    /// OpenCV `INTER_NEAREST` (`src = floor(dst · in/out)`), pixel replication.
    Nearest,
    /// Bilinear on the REDUCE sample grid: `src = dst · in/out`, clamped. REDUCE keeps the
    /// even samples, so level-`L` pixel `j` lies on level-0 pixel `2^L·j`; the half-pixel
    /// rule instead places it at `2^L·j + (2^L − 1)/2` and shifts upsampled maps (and ROIs,
    /// by 7.5 px from level 4) towards the bottom right. Not in the spec; off by default.
    BilinearSampleGrid,
}

/// Sampling table of one axis: for each output index, two source indices and the weight of
/// the second (bilinear), or one index with weight 0 (nearest).
pub struct AxisMap {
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
    ///
    /// # Panics
    /// If `n_in` is 0.
    pub fn new(n_in: usize, n_out: usize, interp: AcrossScaleInterpolation) -> Self {
        assert!(n_in > 0, "an axis table needs a non-empty source axis");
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

/// The axis tables of the resamplings a caller repeats, built on first use and kept: the same
/// few sizes recur in every across-scale difference and every frame. Owned by the caller (a
/// detector holds one), shared between threads behind a lock taken only to look a table up.
/// Tables are pure values, so keeping them cannot change any result.
#[derive(Default)]
pub struct Resampler {
    tables: Mutex<Vec<AxisCacheEntry>>,
}

/// One kept axis table: `(n_in, n_out, interp, table)`.
type AxisCacheEntry = (usize, usize, AcrossScaleInterpolation, Arc<AxisMap>);

/// How many axis tables a [`Resampler`] keeps (a frame needs about twenty).
const AXIS_CACHE_SIZE: usize = 64;

impl std::fmt::Debug for Resampler {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Resampler").finish_non_exhaustive()
    }
}

impl Clone for Resampler {
    /// A resampler with no tables yet (they are rebuilt on use, to the same values).
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl Resampler {
    /// A resampler with no tables yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The `(x, y)` tables of a resize from `(sh, sw)` to `(h, w)`, with one lock.
    fn axis_maps(
        &self,
        (sh, sw): (usize, usize),
        (h, w): (usize, usize),
        interp: AcrossScaleInterpolation,
    ) -> (Arc<AxisMap>, Arc<AxisMap>) {
        // A poisoned lock only means another thread panicked while holding it; the tables
        // in it are complete values either way.
        let mut cache = self.tables.lock().unwrap_or_else(|e| e.into_inner());
        let xm = cached_map(&mut cache, sw, w, interp);
        let ym = cached_map(&mut cache, sh, h, interp);
        (xm, ym)
    }

    /// Resizes `src` to `(h, w)` with `interp` ([`resample`]).
    pub fn resize(
        &self,
        src: ArrayView2<'_, f32>,
        dim: (usize, usize),
        interp: AcrossScaleInterpolation,
    ) -> Plane {
        let mut out = Array2::<f32>::zeros(dim);
        self.resize_apply(src, &mut out, interp, |_, v| v);
        out
    }

    /// `out[y, x] = f(out[y, x], resized_src[y, x])`: resizing fused with a pointwise
    /// operation so that the across-scale difference needs no intermediate plane.
    ///
    /// Every source row is first resampled horizontally once (sources are the coarser
    /// maps, so this is cheap); each output row is then one vectorisable lerp between two of
    /// them.
    pub fn resize_apply(
        &self,
        src: ArrayView2<'_, f32>,
        out: &mut Plane,
        interp: AcrossScaleInterpolation,
        f: impl Fn(f32, f32) -> f32,
    ) {
        let (xm, ym) = self.axis_maps(src.dim(), out.dim(), interp);
        let rows = resample_rows(src, &xm);
        rocktrack_kernels::simd::dispatch(ApplyRows {
            rows: &rows,
            ym: &ym,
            out,
            f,
        });
    }

    /// `f(centre[y, x], resized_surround[y, x])` as a new plane of `centre`'s shape for each
    /// of `surrounds`, row by row: each centre row is read once for all of them (it stays in
    /// L1 between them), where one call per surround would stream the centre level from
    /// memory once per surround. The values of [`Resampler::resize_apply`] on a copy of
    /// `centre`, without the copy.
    pub fn combine_each(
        &self,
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
            let (xm, ym) = self.axis_maps((sh, sw), (h, w), interp);
            maps.push((*s, sh, sw, xm, ym));
            total += sh * w;
        }
        // The surround rows resampled horizontally, one block of `sh × w` per surround.
        let mut buf = vec![0.0f32; total];
        let mut rest = &mut buf[..];
        let mut rows: Vec<(&[f32], &AxisMap)> = Vec::with_capacity(maps.len());
        for (s, sh, sw, xm, ym) in &maps {
            let (block, tail) = rest.split_at_mut(sh * w);
            let mut copy = Vec::new();
            let src = contiguous(*s, &mut copy);
            rocktrack_kernels::simd::dispatch(ResampleRows {
                src,
                sw: *sw,
                xm,
                rows: block,
            });
            rows.push((block, ym));
            rest = tail;
        }
        let data = rocktrack_kernels::simd::dispatch(CombineRows {
            centre,
            rows: &rows,
            f,
        });
        let mut planes = Vec::with_capacity(data.len());
        for d in data {
            // Invariant: one value per centre pixel, in standard order.
            planes.push(Plane::from_shape_vec((h, w), d).expect("h · w values"));
        }
        planes
    }

    /// A [`RowResizer`] of `src` to `(h, w)` with `interp`.
    pub fn row_resizer(
        &self,
        src: ArrayView2<'_, f32>,
        dim: (usize, usize),
        interp: AcrossScaleInterpolation,
    ) -> RowResizer {
        let (xm, ym) = self.axis_maps(src.dim(), dim, interp);
        let rows = resample_rows(src, &xm);
        RowResizer { ym, rows, w: dim.1 }
    }
}

/// Resizes `src` to `(h, w)` with `interp` (positions in `f64`, see the module docs); for
/// repeated sizes keep a [`Resampler`].
///
/// # Panics
/// If `src` is empty.
pub fn resample(
    src: ArrayView2<'_, f32>,
    dim: (usize, usize),
    interp: AcrossScaleInterpolation,
) -> Plane {
    Resampler::new().resize(src, dim, interp)
}

/// The table for `(n_in, n_out, interp)` from `cache`, built and inserted if missing.
fn cached_map(
    cache: &mut Vec<AxisCacheEntry>,
    n_in: usize,
    n_out: usize,
    interp: AcrossScaleInterpolation,
) -> Arc<AxisMap> {
    if let Some(e) = cache
        .iter()
        .find(|e| e.0 == n_in && e.1 == n_out && e.2 == interp)
    {
        return Arc::clone(&e.3);
    }
    let map = Arc::new(AxisMap::new(n_in, n_out, interp));
    if cache.len() >= AXIS_CACHE_SIZE {
        cache.remove(0);
    }
    cache.push((n_in, n_out, interp, Arc::clone(&map)));
    map
}

/// Every row of `src` resampled horizontally to `xm`'s output width `w`, row-major `sh × w`.
fn resample_rows(src: ArrayView2<'_, f32>, xm: &AxisMap) -> Vec<f32> {
    let (sh, sw) = src.dim();
    let mut rows = vec![0.0f32; sh * xm.idx0.len()];
    let mut scratch = Vec::new();
    let src = contiguous(src, &mut scratch);
    rocktrack_kernels::simd::dispatch(ResampleRows {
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

impl rocktrack_kernels::simd::Kernel for ResampleRows<'_> {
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

/// The vertical pass of [`Resampler::resize_apply`]: `out[y, x] = f(out[y, x], lerp of two rows)`.
struct ApplyRows<'a, F> {
    rows: &'a [f32],
    ym: &'a AxisMap,
    out: &'a mut Plane,
    f: F,
}

impl<F: Fn(f32, f32) -> f32> rocktrack_kernels::simd::Kernel for ApplyRows<'_, F> {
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

/// The vertical pass of [`Resampler::combine_each`]: each output row of each surround combined
/// with the lerp of two of its horizontally resampled rows.
struct CombineRows<'a, 'b, F> {
    centre: ArrayView2<'a, f32>,
    /// Per surround, its resampled rows (row-major, the centre's width) and vertical table.
    rows: &'b [(&'b [f32], &'b AxisMap)],
    f: F,
}

impl<F: Fn(f32, f32) -> f32> rocktrack_kernels::simd::Kernel for CombineRows<'_, '_, F> {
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
pub struct RowResizer {
    ym: Arc<AxisMap>,
    /// Horizontally resampled source rows, row-major `sh × w`.
    rows: Vec<f32>,
    w: usize,
}

impl RowResizer {
    /// The resize of `src` to `(h, w)` with `interp` (its tables built for this call; see
    /// [`Resampler::row_resizer`]).
    pub fn new(
        src: ArrayView2<'_, f32>,
        dim: (usize, usize),
        interp: AcrossScaleInterpolation,
    ) -> Self {
        Resampler::new().row_resizer(src, dim, interp)
    }

    /// The two horizontally resampled source rows output row `y` interpolates and the weight
    /// of the second: output row `y` is `a + (b − a)·fy` element by element.
    pub fn pair(&self, y: usize) -> (&[f32], &[f32], f32) {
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
    pub fn source_rows(&self, y: usize) -> (usize, usize, f32) {
        (self.ym.idx0[y], self.ym.idx1[y], self.ym.frac[y])
    }

    /// Horizontally resampled source row `i` (`w` long).
    #[inline(always)]
    pub fn source_row(&self, i: usize) -> &[f32] {
        &self.rows[i * self.w..(i + 1) * self.w]
    }

    /// Output row `y` into `out` (`w` long).
    pub fn row(&self, y: usize, out: &mut [f32]) {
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
    pub fn extrema_brute_force(&self) -> (f32, f32) {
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
    pub fn extrema(&self) -> (f32, f32) {
        rocktrack_kernels::simd::dispatch(Extrema(self))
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

impl rocktrack_kernels::simd::Kernel for Extrema<'_> {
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
/// compiled to scalar compares in the (since removed) AVX-512 copy.
#[inline(always)]
fn plain_extrema(s: &[f32]) -> (f32, f32, bool) {
    const MAGNITUDE: u32 = 0x7fff_ffff;
    const INF_BITS: u32 = 0x7f80_0000;
    let mut lo = [f32::INFINITY; 8];
    let mut hi = [f32::NEG_INFINITY; 8];
    let mut mag = [0u32; 8];
    let (chunks, rest) = s.as_chunks::<8>();
    // Two loops: with the float and the integer lanes in one, LLVM's SLP vectoriser mixed
    // scalar and 128-bit code (seen in the since removed AVX-512 copy).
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
mod tests;
