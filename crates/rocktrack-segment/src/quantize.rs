//! 8-bit quantisation of float maps by their minimum and maximum (spec §1.7 step 2) as the
//! saliency detector does it, stored ([`u8_from_plane_minmax_f32`]) or streamed from a map
//! given by interpolated rows ([`quantize_lerp_rows`]: the frame-size upsampling of S is
//! never stored), with its histogram counted in the same pass; and the NaN-skipping minimum
//! and maximum of a map ([`min_max`]).
//!
//! The streamed kernel is explicit AVX2 (32 levels per step, counted by quads of neighbours)
//! beside its portable twin; both give the same levels and counts, bit for bit, and the
//! tests compare them at every SIMD level the host has.

use ndarray::{Array2, ArrayView2};

use crate::Histogram;

/// A map given by interpolated rows: output row `y` (of `dim().0`) is `a + (b − a)·fy`
/// element by element, with `(i0, i1, fy) = taps(y)`, `a = source_row(i0)` and
/// `b = source_row(i1)` (each `dim().1` samples). A resize consumed row by row
/// (`rocktrack_pyramid::RowResizer`) is one.
pub trait LerpRows {
    /// `(height, width)` of the map.
    fn dim(&self) -> (usize, usize);
    /// The source rows and weight of output row `y`.
    fn taps(&self, y: usize) -> (usize, usize, f32);
    /// Source row `i`.
    fn source_row(&self, i: usize) -> &[f32];
}

/// The scratch of [`quantize_lerp_rows`] a caller keeps between calls (a 128 KB table of
/// quad counters, cleared after each call), so that it is allocated once.
#[derive(Default)]
pub struct QuantizeScratch {
    quads: Option<Box<[u16; 1 << 16]>>,
}

impl std::fmt::Debug for QuantizeScratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("QuantizeScratch")
            .field("allocated", &self.quads.is_some())
            .finish()
    }
}

impl QuantizeScratch {
    /// No table yet (the first call allocates it).
    pub fn new() -> Self {
        Self::default()
    }
}

impl Clone for QuantizeScratch {
    /// Empty scratch (its table is rebuilt, cleared, on use).
    fn clone(&self) -> Self {
        Self::default()
    }
}

/// The levels of the map `rows` (raster order, `h · w` of them) quantised as
/// [`u8_from_plane_minmax_f32`] with its extrema `lo` and `k = 255/(hi − lo)` (rounded to
/// `f32`, from the `f64` difference), and their histogram.
///
/// `lo` and `hi` must be the exact extrema of the map's values (NaN skipped), so that every
/// `(v − lo)·k` lies in `[0, 255·(1 + 3u)]` and the clamp of [`u8_from_plane_minmax_f32`]
/// cannot change a level (it is left out). A NaN value's level is the low byte of its
/// payload, as the portable loop gives it.
pub fn quantize_lerp_rows<R: LerpRows + ?Sized>(
    rows: &R,
    lo: f32,
    k: f32,
    scratch: &mut QuantizeScratch,
) -> (Vec<u8>, Histogram) {
    let (h, w) = rows.dim();
    rocktrack_kernels::simd::dispatch_avx2(QuantizeRows {
        rs: rows,
        h,
        w,
        lo,
        k,
        scratch,
    })
}

/// [`quantize_lerp_rows`] through its portable loop only (the reference the AVX2 kernel is
/// tested against).
pub fn quantize_lerp_rows_portable<R: LerpRows + ?Sized>(
    rows: &R,
    lo: f32,
    k: f32,
    scratch: &mut QuantizeScratch,
) -> (Vec<u8>, Histogram) {
    let (h, w) = rows.dim();
    rocktrack_kernels::simd::dispatch_portable(QuantizeRows {
        rs: rows,
        h,
        w,
        lo,
        k,
        scratch,
    })
}

/// Spec §1.7 step 2 as the saliency detector computes it: `(v − min)·k` with the `f32`
/// factor `k = 255/(max − min)` (formed in `f64`), clamped to `[0, 255]` and rounded half to
/// even; NaN is skipped by [`min_max`], which also keeps infinite extrema. A flat map (or
/// one whose range is not finite) gives all zeros. It differs from
/// [`crate::u8_from_plane_minmax`] (the exact `f64` quotient, finite extrema) by one level
/// where the quotient lies within an `f32` rounding of a half-integer; [`quantize_lerp_rows`]
/// gives these levels for a map given by its rows.
pub fn u8_from_plane_minmax_f32(p: ArrayView2<'_, f32>) -> Array2<u8> {
    let (lo, hi) = min_max(p);
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || !(hi - lo).is_finite() {
        return Array2::zeros(p.dim());
    }
    // f32 product with the magic-number rounding (exact below 2^22): vectorises, and differs
    // from the f64 quotient only for values within an ulp of a half-integer.
    const MAGIC: f32 = 12_582_912.0;
    let k = (255.0 / (f64::from(hi) - f64::from(lo))) as f32;
    p.map(|&v| {
        let q = ((v - lo) * k).clamp(0.0, 255.0);
        ((q + MAGIC) - MAGIC) as u8
    })
}

/// Minimum and maximum of a map (`(0, 0)` for an empty one); NaN values are skipped.
///
/// The defining order is eight lanes ([`min_max_lanes8`]); it only matters for the sign of a
/// zero extremum (equal non-zero floats are the same bits, NaN is skipped in any order), so
/// a contiguous map is first scanned with 32 lanes (four independent vector chains, AVX2
/// when available) and only a zero extremum is recomputed in the defining order.
pub fn min_max(map: ArrayView2<'_, f32>) -> (f32, f32) {
    if let Some(s) = map.as_slice() {
        let (lo, hi) = rocktrack_kernels::simd::dispatch_avx2(WideMinMax(s));
        if lo != 0.0 && hi != 0.0 {
            return if lo > hi { (0.0, 0.0) } else { (lo, hi) };
        }
    }
    min_max_lanes8(map)
}

/// Minimum and maximum of a slice in 32 lanes (`(∞, −∞)` if empty or all NaN).
///
/// The AVX2 loop takes both in one pass (one load per vector for the two; the compiler keeps
/// the portable selects in separate loops to turn them into `minps`/`maxps`).
struct WideMinMax<'a>(&'a [f32]);

impl rocktrack_kernels::simd::Avx2Kernel for WideMinMax<'_> {
    type Output = (f32, f32);

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: rocktrack_kernels::simd::pulp::x86::V3) -> (f32, f32) {
        use core::arch::x86_64::__m256;
        use rocktrack_kernels::simd::pulp::cast;
        let s = self.0;
        let avx = simd.avx;
        // `minps(v, a)` is `v < a ? v : a` and `maxps(v, a)` is `v > a ? v : a`: the selects
        // of the portable loop (a NaN `v` keeps the accumulator, which is never NaN).
        let mut lo: [__m256; 4] = [avx._mm256_set1_ps(f32::INFINITY); 4];
        let mut hi: [__m256; 4] = [avx._mm256_set1_ps(f32::NEG_INFINITY); 4];
        let (chunks, rest) = s.as_chunks::<32>();
        for c in chunks {
            let vs: [[f32; 8]; 4] = cast(*c);
            for k in 0..4 {
                let v: __m256 = cast(vs[k]);
                lo[k] = avx._mm256_min_ps(v, lo[k]);
                hi[k] = avx._mm256_max_ps(v, hi[k]);
            }
        }
        // Any order gives the same non-NaN extremes (and only a zero one's sign depends on
        // the order, which the caller recomputes).
        let lo: [f32; 8] = cast(avx._mm256_min_ps(
            avx._mm256_min_ps(lo[0], lo[1]),
            avx._mm256_min_ps(lo[2], lo[3]),
        ));
        let hi: [f32; 8] = cast(avx._mm256_max_ps(
            avx._mm256_max_ps(hi[0], hi[1]),
            avx._mm256_max_ps(hi[2], hi[3]),
        ));
        let (mut l, mut h) = (f32::INFINITY, f32::NEG_INFINITY);
        for &v in lo.iter().chain(rest) {
            l = if v < l { v } else { l };
        }
        for &v in hi.iter().chain(rest) {
            h = if v > h { v } else { h };
        }
        (l, h)
    }

    fn portable(self) -> (f32, f32) {
        const L: usize = 32;
        let s = self.0;
        let mut lo = [f32::INFINITY; L];
        for c in s.chunks_exact(L) {
            for (l, &v) in lo.iter_mut().zip(c) {
                *l = if v < *l { v } else { *l };
            }
        }
        let mut hi = [f32::NEG_INFINITY; L];
        for c in s.chunks_exact(L) {
            for (h, &v) in hi.iter_mut().zip(c) {
                *h = if v > *h { v } else { *h };
            }
        }
        for &v in s.chunks_exact(L).remainder() {
            lo[0] = if v < lo[0] { v } else { lo[0] };
            hi[0] = if v > hi[0] { v } else { hi[0] };
        }
        (
            lo.iter()
                .fold(f32::INFINITY, |a, &b| if b < a { b } else { a }),
            hi.iter()
                .fold(f32::NEG_INFINITY, |a, &b| if b > a { b } else { a }),
        )
    }
}

/// [`min_max`] in its defining order (the reference [`min_max`] is tested against): eight lanes of `f32::min`/`max`, the tail in lane 0,
/// lanes folded in order.
pub fn min_max_lanes8(map: ArrayView2<'_, f32>) -> (f32, f32) {
    let mut lo = [f32::INFINITY; 8];
    let mut hi = [f32::NEG_INFINITY; 8];
    let mut scan = |s: &[f32]| {
        // Eight independent lanes. The accumulators are never NaN, so `lo.min(v)` is the
        // select `v < lo ? v : lo` (NaN `v` skipped, ties keep `lo`: how x86 lowers
        // `minnum`); written as selects, one pass each for the minimum and the maximum,
        // they compile to plain `minps`/`maxps`.
        let mut chunks = s.chunks_exact(8);
        for c in &mut chunks {
            for (l, &v) in lo.iter_mut().zip(c) {
                *l = if v < *l { v } else { *l };
            }
        }
        let mut chunks = s.chunks_exact(8);
        for c in &mut chunks {
            for (h, &v) in hi.iter_mut().zip(c) {
                *h = if v > *h { v } else { *h };
            }
        }
        for &v in chunks.remainder() {
            lo[0] = if v < lo[0] { v } else { lo[0] };
            hi[0] = if v > hi[0] { v } else { hi[0] };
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

/// The quantisation loop of [`quantize_lerp_rows`]: every output row interpolated,
/// quantised and counted.
struct QuantizeRows<'a, R: ?Sized> {
    rs: &'a R,
    h: usize,
    w: usize,
    lo: f32,
    k: f32,
    scratch: &'a mut QuantizeScratch,
}

/// `q + 1.5·2^23` holds round-half-even(q) in its low mantissa bits (|q| < 2^22).
const MAGIC: f32 = 12_582_912.0;

/// The level of one interpolated value `a + d·fy` (`d = b − a`), as [`quantize_minmax`]
/// rounds it.
///
/// `lo` and `hi` are the exact extrema of these very values, so `(v − lo)·k` lies in
/// `[0, 255·(1 + 3u)]` (NaN aside, which stays NaN either way): the clamp to `[0, 255]` of
/// `quantize_minmax` cannot change the rounded level and is left out.
#[inline(always)]
fn level_of(a: f32, d: f32, fy: f32, lo: f32, k: f32) -> u8 {
    let v = a + d * fy;
    let q = (v - lo) * k;
    ((q + MAGIC).to_bits() & 0xff) as u8
}

impl<R: LerpRows + ?Sized> QuantizeRows<'_, R> {
    /// Every output row through `row(a, d, fy, out, hist)`, which appends the row's levels
    /// to `out` and counts them; `a` is the first source row, `d = b − a` (shared by the
    /// rows of one band).
    #[inline(always)]
    fn rows(self, mut row: impl RowLevels) -> (Vec<u8>, Histogram) {
        let Self {
            rs, h, w, scratch, ..
        } = self;
        let mut data: Vec<u8> = Vec::with_capacity(h * w);
        let mut hist = LaneHistogram::new(scratch.quads.take());
        let mut diff = vec![0.0f32; w];
        let mut diff_of = None;
        let mut finite = true;
        for y in 0..h {
            let (i0, i1, fy) = rs.taps(y);
            let r0 = rs.source_row(i0);
            if diff_of != Some((i0, i1)) {
                finite = true;
                for ((d, &a), &b) in diff.iter_mut().zip(r0).zip(rs.source_row(i1)) {
                    *d = b - a;
                    finite &= d.is_finite();
                }
                diff_of = Some((i0, i1));
            }
            hist.reserve(w);
            row.row(r0, &diff, fy, finite, &mut data, &mut hist);
        }
        row.finish(&mut hist);
        // Here rather than in `finish`, so that the flush runs with the kernel's vectors.
        hist.flush();
        // Invariant: flushed, the table is all zeros again.
        let (hist, table) = hist.finish();
        scratch.quads = Some(table);
        (data, hist)
    }
}

/// One row of [`QuantizeRows::rows`].
trait RowLevels {
    /// `finite`: every `d` (and so every `a`) is finite, so no level is NaN.
    fn row(
        &mut self,
        a: &[f32],
        d: &[f32],
        fy: f32,
        finite: bool,
        out: &mut Vec<u8>,
        hist: &mut LaneHistogram,
    );

    /// Counts what the rows left uncounted.
    fn finish(&mut self, _hist: &mut LaneHistogram) {}
}

/// The plain loop: the compiler vectorises the levels, then they are counted from memory.
struct PlainRow {
    lo: f32,
    k: f32,
}

impl RowLevels for PlainRow {
    #[inline(always)]
    fn row(
        &mut self,
        a: &[f32],
        d: &[f32],
        fy: f32,
        _finite: bool,
        out: &mut Vec<u8>,
        hist: &mut LaneHistogram,
    ) {
        let (lo, k) = (self.lo, self.k);
        let start = out.len();
        out.extend(a.iter().zip(d).map(|(&a, &d)| level_of(a, d, fy, lo, k)));
        hist.add(&out[start..]);
    }
}

/// 32 levels at a time in AVX2 registers, counted by quads of neighbours.
///
/// Counting one level costs a counter read–modify–write plus the level's load, and that
/// loop is bound by its memory operations. A quad of levels `x = 4i .. 4i + 4` lies inside
/// one cell of the 16× bilinear upsampling (cells end at `x ≡ 8 mod 16`), where the map is
/// affine in `x`: its steps `δ₁, δ₂, δ₃` differ by at most one almost everywhere. So each
/// quad whose first step is small and whose others are within one of it is counted once in
/// a table of quads ([`LaneHistogram::quads`]), a quarter of the read–modify–writes; the
/// few other quads (3 % of a frame's, at steep edges) are counted level by level. The
/// quads of a row are counted during the next row's vector loop, where the counters'
/// memory operations overlap the vector arithmetic instead of following it.
#[cfg(target_arch = "x86_64")]
struct Avx2Row {
    simd: rocktrack_kernels::simd::pulp::x86::V3,
    lo: f32,
    k: f32,
    /// The quad indices of this row and of the previous one (`256·code + l₀`, or
    /// [`QUAD_OTHER`]).
    quads: Vec<[u32; 8]>,
    prev: Vec<[u32; 8]>,
    /// One bit per quad of the row counted level by level, eight per 32 levels.
    others: Vec<u8>,
}

#[cfg(target_arch = "x86_64")]
impl RowLevels for Avx2Row {
    #[inline(always)]
    fn row(
        &mut self,
        a: &[f32],
        d: &[f32],
        fy: f32,
        finite: bool,
        out: &mut Vec<u8>,
        hist: &mut LaneHistogram,
    ) {
        if finite {
            self.row_with::<true>(a, d, fy, out, hist);
        } else {
            self.row_with::<false>(a, d, fy, out, hist);
        }
    }

    #[inline(always)]
    fn finish(&mut self, hist: &mut LaneHistogram) {
        self.finish_quads(hist);
    }
}

#[cfg(target_arch = "x86_64")]
impl Avx2Row {
    /// The last row's quads.
    #[inline(always)]
    fn finish_quads(&mut self, hist: &mut LaneHistogram) {
        hist.add_quads(&self.prev);
        self.prev.clear();
    }

    /// [`RowLevels::row`]; `CVT`: the levels are rounded by a conversion to integers,
    /// which agrees with [`level_of`] for every value but NaN.
    #[inline(always)]
    fn row_with<const CVT: bool>(
        &mut self,
        a: &[f32],
        d: &[f32],
        fy: f32,
        out: &mut Vec<u8>,
        hist: &mut LaneHistogram,
    ) {
        use core::arch::x86_64::__m256i;
        use rocktrack_kernels::simd::pulp::{cast, f32x8, u32x8};
        let (simd, lo, k) = (self.simd, self.lo, self.k);
        let avx2 = simd.avx2;
        let (fys, los, ks, magic) = (
            simd.splat_f32x8(fy),
            simd.splat_f32x8(lo),
            simd.splat_f32x8(k),
            simd.splat_f32x8(MAGIC),
        );
        let low_byte: __m256i = cast(simd.splat_u32x8(0xff));
        // packus works within 128-bit lanes: dword j of the packed bytes holds levels
        // 8·(j mod 4) + 4·(j / 4) + (0..4) of the four vectors; this puts them in order.
        let order: __m256i = cast([0u32, 4, 1, 5, 2, 6, 3, 7]);
        // Per quad (one dword, bytes `l₀ l₁ l₂ l₃`) after the steps `δ = (l₀, δ₁, δ₂, δ₃)`:
        // `(0, 0, δ₁, δ₁)` by a byte shuffle within each 128-bit lane, the offsets of
        // `t = (l₀, δ₁ + 4, δ₂ − δ₁ + 1, δ₃ − δ₁ + 1)`, their limits (a quad fits if no
        // byte exceeds them), and the weights of `9·t₁ + 3·t₂ + t₃`.
        let first_step: __m256i = cast([
            0x0101_8080u32,
            0x0505_8080,
            0x0909_8080,
            0x0d0d_8080,
            0x0101_8080,
            0x0505_8080,
            0x0909_8080,
            0x0d0d_8080,
        ]);
        let t_offset: __m256i = cast(simd.splat_u32x8(0x0101_0400));
        let t_limit: __m256i = cast(simd.splat_u32x8(0x0202_07ff));
        let code_weights: __m256i = cast(simd.splat_u32x8(0x0103_0900));
        let code_shift: __m256i = cast(simd.splat_u32x8(0x0100_0100));
        let other: __m256i = cast(simd.splat_u32x8(QUAD_OTHER as u32));
        let zero: __m256i = cast(simd.splat_u32x8(0));
        let (a32, a_tail) = a.as_chunks::<32>();
        let (d32, d_tail) = d.as_chunks::<32>();
        self.quads.resize(a32.len(), [0; 8]);
        // The previous row's quads are counted in this row's loop, chunk by chunk, so that
        // the counters' read–modify–writes overlap the vector work (first row: none).
        self.prev.resize(a32.len(), [QUAD_OTHER as u32; 8]);
        hist.reserve_quads(8 * a32.len());
        let table: &mut [u16; 1 << 16] = &mut hist.quads;
        self.others.resize(a32.len().next_multiple_of(8), 0);
        let start = out.len();
        // Sized up front (a row's worth of zeros, in the L1 cache): with no possible
        // reallocation inside the loop, its vectors stay in registers.
        out.resize(start + 32 * a32.len(), 0);
        let (out32, _) = out[start..].as_chunks_mut::<32>();
        for (((((ac, dc), qc), oc), bits), pc) in a32
            .iter()
            .zip(d32)
            .zip(self.quads.iter_mut())
            .zip(out32)
            .zip(self.others.iter_mut())
            .zip(&self.prev)
        {
            let pc = low_half(pc);
            for lane in 0..8 {
                table[usize::from(pc[2 * lane])] += 1;
            }
            let (ac, dc): (&[[f32; 8]; 4], &[[f32; 8]; 4]) = (cast_ref(ac), cast_ref(dc));
            let lane = |j: usize| -> __m256i {
                let av: f32x8 = cast(ac[j]);
                let dv: f32x8 = cast(dc[j]);
                let v = simd.add_f32x8(av, simd.mul_f32x8(dv, fys));
                let q = simd.mul_f32x8(simd.sub_f32x8(v, los), ks);
                if CVT {
                    simd.avx._mm256_cvtps_epi32(cast(q))
                } else {
                    let bits: u32x8 = cast(simd.add_f32x8(q, magic));
                    avx2._mm256_and_si256(cast(bits), low_byte)
                }
            };
            let p01 = avx2._mm256_packus_epi32(lane(0), lane(1));
            let p23 = avx2._mm256_packus_epi32(lane(2), lane(3));
            let levels =
                avx2._mm256_permutevar8x32_epi32(avx2._mm256_packus_epi16(p01, p23), order);
            *oc = cast(levels);
            // Steps modulo 256: the table decodes its quads modulo 256 too, so a wrapped
            // step (a jump by more than 127) still decodes to the right levels.
            let steps = avx2._mm256_sub_epi8(levels, avx2._mm256_slli_epi32::<8>(levels));
            let t = avx2._mm256_add_epi8(
                avx2._mm256_sub_epi8(steps, avx2._mm256_shuffle_epi8(steps, first_step)),
                t_offset,
            );
            let fits = avx2._mm256_cmpeq_epi32(avx2._mm256_subs_epu8(t, t_limit), zero);
            // `256·(9·t₁ + 3·t₂ + t₃) + l₀`.
            let code =
                avx2._mm256_madd_epi16(avx2._mm256_maddubs_epi16(t, code_weights), code_shift);
            let index = avx2._mm256_or_si256(code, avx2._mm256_and_si256(t, low_byte));
            *qc = cast(avx2._mm256_blendv_epi8(other, index, fits));
            *bits = !(simd.avx._mm256_movemask_ps(cast(fits)) as u8);
        }
        std::mem::swap(&mut self.quads, &mut self.prev);
        // Invariant: `others` holds whole words of eight chunks' bits.
        for (w, word) in self.others.as_chunks::<8>().0.iter().enumerate() {
            let mut bits = u64::from_le_bytes(*word);
            while bits != 0 {
                let x = 4 * (64 * w + bits.trailing_zeros() as usize);
                hist.add_quad(&out[start + x..start + x + 4]);
                bits &= bits - 1;
            }
        }
        let start = out.len();
        out.extend(
            a_tail
                .iter()
                .zip(d_tail)
                .map(|(&a, &d)| level_of(a, d, fy, lo, k)),
        );
        hist.add_tail(&out[start..]);
    }
}

/// `&[f32; 32]` as four rows of eight.
#[inline(always)]
fn cast_ref(c: &[f32; 32]) -> &[[f32; 8]; 4] {
    c.as_chunks::<8>().0.try_into().expect("32 = 4 · 8")
}

impl<R: LerpRows + ?Sized> rocktrack_kernels::simd::Avx2Kernel for QuantizeRows<'_, R> {
    type Output = (Vec<u8>, Histogram);

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: rocktrack_kernels::simd::pulp::x86::V3) -> (Vec<u8>, Histogram) {
        let (lo, k) = (self.lo, self.k);
        self.rows(Avx2Row {
            simd,
            lo,
            k,
            quads: Vec::new(),
            prev: Vec::new(),
            others: Vec::new(),
        })
    }

    fn portable(self) -> (Vec<u8>, Histogram) {
        let (lo, k) = (self.lo, self.k);
        self.rows(PlainRow { lo, k })
    }
}

/// Per-lane histograms of 8-bit levels, `LANES` interleaved tables so that runs of equal
/// levels (the upsampled map is smooth) do not chain read–modify–writes of one counter.
struct LaneHistogram {
    sub: Box<[[u32; 256]; LANES]>,
    /// Quads of neighbours `(l₀, l₁, l₂, l₃)` with steps (modulo 256) `−4 ≤ δ₁ < 4`,
    /// `|δ₂ − δ₁| ≤ 1`, `|δ₃ − δ₁| ≤ 1`, at index `256·(9·t₁ + 3·t₂ + t₃) + l₀` with
    /// `t = (δ₁ + 4, δ₂ − δ₁ + 1, δ₃ − δ₁ + 1)`, in 16-bit counters (37 KB, of which a
    /// frame's rows touch a small part at a time), plus the slot [`QUAD_OTHER`] of the
    /// quads counted level by level. The table has a counter for every 16-bit index, so
    /// that counting needs no bounds checks (only the first `QUAD_BINS + 1` are used), and
    /// is kept between calls in the caller's [`QuantizeScratch`] (cleared), so that it is
    /// allocated once.
    quads: Box<[u16; 1 << 16]>,
    /// Quads added to `quads` since its last flush.
    quads_pending: usize,
    /// Pixels added since the last flush (a u32 counter cannot overflow before `u32::MAX`).
    pending: u64,
    counts: [u64; 256],
}

const LANES: usize = 8;
/// Quad codes `9·t₁ + 3·t₂ + t₃`: `t₁ < 8`, `t₂, t₃ < 3`.
const QUAD_CODES: usize = 72;
const QUAD_BINS: usize = 256 * QUAD_CODES;
/// The table slot of quads that do not fit a code (never decoded).
const QUAD_OTHER: usize = QUAD_BINS;

impl LaneHistogram {
    /// Counts with the cleared quad table `quads` (a new one if `None`).
    fn new(quads: Option<Box<[u16; 1 << 16]>>) -> Self {
        Self {
            sub: Box::new([[0u32; 256]; LANES]),
            quads: quads.unwrap_or_else(|| {
                vec![0u16; 1 << 16]
                    .into_boxed_slice()
                    .try_into()
                    .expect("2^16 counters")
            }),
            quads_pending: 0,
            pending: 0,
            counts: [0; 256],
        }
    }

    /// Makes room for `n` more pixels in the sub-tables' counters.
    #[inline(always)]
    fn reserve(&mut self, n: usize) {
        if self.pending + n as u64 > u64::from(u32::MAX) {
            self.flush();
        }
        self.pending += n as u64;
    }

    /// Counts `row` (after [`Self::reserve`]).
    #[inline(always)]
    fn add(&mut self, row: &[u8]) {
        let mut chunks = row.chunks_exact(LANES);
        let sub: &mut [[u32; 256]; LANES] = &mut self.sub;
        for c in &mut chunks {
            for (k, &q) in c.iter().enumerate() {
                sub[k][q as usize] += 1;
            }
        }
        self.add_tail(chunks.remainder());
    }

    /// Counts the four levels of one quad (after [`Self::reserve`]).
    #[inline(always)]
    fn add_quad(&mut self, quad: &[u8]) {
        for (s, &q) in self.sub.iter_mut().zip(quad) {
            s[q as usize] += 1;
        }
    }

    /// Makes room for `n` more quads in the quad table's counters.
    #[inline(always)]
    fn reserve_quads(&mut self, n: usize) {
        if self.quads_pending + n > usize::from(u16::MAX) {
            self.flush_quads();
        }
        self.quads_pending += n;
    }

    /// Counts quads by their indices in the quad table (after [`Self::reserve`] of their
    /// levels; the quads at [`QUAD_OTHER`] are counted by the caller).
    #[inline(always)]
    fn add_quads(&mut self, quads: &[[u32; 8]]) {
        let n = 8 * quads.len();
        if self.quads_pending + n > usize::from(u16::MAX) {
            self.flush_quads();
        }
        self.quads_pending += n;
        let table: &mut [u16; 1 << 16] = &mut self.quads;
        // Lane by lane: consecutive increments are 32 pixels apart, so they seldom hit the
        // same counter (in order, runs of equal quads would chain read–modify–writes of one
        // counter through memory).
        for lane in 0..8 {
            for c in quads {
                table[usize::from(low_half(c)[2 * lane])] += 1;
            }
        }
    }

    /// Counts a few levels into the totals (after [`Self::reserve`]).
    #[inline(always)]
    fn add_tail(&mut self, levels: &[u8]) {
        for &q in levels {
            self.counts[q as usize] += 1;
        }
    }

    #[inline(always)]
    fn flush(&mut self) {
        for (i, c) in self.counts.iter_mut().enumerate() {
            *c += self.sub.iter().map(|s| u64::from(s[i])).sum::<u64>();
        }
        for s in self.sub.iter_mut() {
            *s = [0; 256];
        }
        self.flush_quads();
        self.pending = 0;
    }

    /// Adds the quad table to the totals and clears it.
    ///
    /// Not entry by entry (a third of the table is in use): level `k` of the quads is
    /// `l₀ + o` (modulo 256) with an offset `o` that depends on the code alone, so each
    /// code's counts over all `l₀` are added to the counts of level `k` as one rotated
    /// vector. Codes sharing an offset are summed first: level 1 depends on `t₁` alone,
    /// level 2 on `(t₁, t₂)`, level 3 on `(t₁, t₂ + t₃)`. A flush covers at most
    /// `u16::MAX` quads, so every sum of counts of one level fits in 16 bits.
    #[inline(always)]
    fn flush_quads(&mut self) {
        if self.quads_pending == 0 {
            return;
        }
        let (codes, _) = self.quads.as_chunks::<256>();
        // The quads by their level 0, and their levels 1, 2 and 3.
        let mut all = [0u16; 256];
        let mut levels = [[0u16; 256]; 3];
        let mut first = [0u16; 256];
        let mut second = [[0u16; 256]; 3];
        let mut third = [[0u16; 256]; 3];
        for t1 in 0..8 {
            // Invariant: 72 codes of 256 counters, nine per t₁.
            let r: &[[u16; 256]; 9] = codes[9 * t1..9 * t1 + 9].try_into().expect("9 codes");
            // Code 3·t₂ + t₃ of this t₁ is r[3·t₂ + t₃].
            for i in 0..256 {
                let (a, b, c) = (
                    r[0][i] + r[1][i] + r[2][i],
                    r[3][i] + r[4][i] + r[5][i],
                    r[6][i] + r[7][i] + r[8][i],
                );
                second[0][i] = a;
                second[1][i] = b;
                second[2][i] = c;
                first[i] = a + b + c;
                // t₂ + t₃ = 1, 2, 3 (0 and 4 are r[0] and r[8]).
                third[0][i] = r[1][i] + r[3][i];
                third[1][i] = r[2][i] + r[4][i] + r[6][i];
                third[2][i] = r[5][i] + r[7][i];
            }
            let d1 = t1 as i32 - 4;
            add_u16(&mut all, &first);
            add_rotated(&mut levels[0], &first, d1);
            for (t2, g) in second.iter().enumerate() {
                add_rotated(&mut levels[1], g, 2 * d1 + t2 as i32 - 1);
            }
            add_rotated(&mut levels[2], &r[0], 3 * d1 - 2);
            for (s, g) in third.iter().enumerate() {
                add_rotated(&mut levels[2], g, 3 * d1 + s as i32 - 1);
            }
            add_rotated(&mut levels[2], &r[8], 3 * d1 + 2);
        }
        for (l, c) in self.counts.iter_mut().enumerate() {
            *c += u64::from(all[l])
                + u64::from(levels[0][l])
                + u64::from(levels[1][l])
                + u64::from(levels[2][l]);
        }
        self.quads[..=QUAD_OTHER].fill(0);
        self.quads_pending = 0;
    }

    /// The histogram and the (cleared) quad table; call after [`Self::flush`].
    fn finish(self) -> (Histogram, Box<[u16; 1 << 16]>) {
        (Histogram::from_counts(self.counts), self.quads)
    }
}

/// Quad indices as 16-bit halves: the even halves are the indices (all below 2^16).
#[inline(always)]
fn low_half(c: &[u32; 8]) -> [u16; 16] {
    rocktrack_kernels::simd::pulp::cast(*c)
}

/// `acc += n`, lane by lane.
#[inline(always)]
fn add_u16(acc: &mut [u16; 256], n: &[u16; 256]) {
    for (a, &n) in acc.iter_mut().zip(n) {
        *a += n;
    }
}

/// `acc[(i + o) mod 256] += n[i]`.
#[inline(always)]
fn add_rotated(acc: &mut [u16; 256], n: &[u16; 256], o: i32) {
    let o = o.rem_euclid(256) as usize;
    let (before, after) = acc.split_at_mut(o);
    for (a, &n) in after.iter_mut().zip(n) {
        *a += n;
    }
    for (a, &n) in before.iter_mut().zip(&n[256 - o..]) {
        *a += n;
    }
}

#[cfg(test)]
mod tests;
