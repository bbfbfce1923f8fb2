//! From the saliency map to regions of interest (spec §1.7): upsample S to the frame, quantise
//! to 8 bits, Otsu's level (Otsu 1979, OpenCV semantics of spec §1.8), foreground `> t*`,
//! connected blobs → [`Detection`]s. Also the grey closing of the authors' port (spec §4).

use ndarray::{Array2, ArrayView2};
use rocktrack_core::{Detection, Mask, Plane, Point};
use rocktrack_segment::{Connectivity, Histogram, RunComponents, otsu_level};

use crate::ops;
use crate::params::{CentroidRule, Quantization, RoiConnectivity, RoiParams};

/// ROIs of one frame and the decision values that produced them.
#[derive(Debug, Clone, PartialEq)]
pub struct Rois {
    /// The quantised, frame-size saliency map that was thresholded.
    pub u8_map: Array2<u8>,
    /// Otsu's level `t*`; foreground is `u8_map > level`. 0 for a flat map.
    pub level: u8,
    /// Foreground mask (`u8_map > level`, empty for a flat map), frame size.
    pub mask: Mask,
    /// One detection per connected blob of `mask`, in raster order of the blobs' first
    /// pixels: box, centroid ([`RoiParams::centroid`]) and pixel area.
    pub detections: Vec<Detection>,
}

/// Extracts the ROIs of a saliency map `saliency` (any level) for a frame of
/// `frame_dim = (height, width)`.
///
/// A flat map (or one whose quantisation is constant) yields no ROI, never NaN: the Otsu
/// guard of spec §1.8 (max = min → empty mask).
///
/// # Panics
/// If `saliency` or `frame_dim` is empty, or `params.closing_size` is even (validated by
/// [`crate::SaliencyParams::validate`]).
pub fn extract_rois(
    saliency: ArrayView2<'_, f32>,
    frame_dim: (usize, usize),
    params: &RoiParams,
) -> Rois {
    assert!(
        !saliency.is_empty() && frame_dim.0 > 0 && frame_dim.1 > 0,
        "extract_rois needs a non-empty map and frame"
    );
    let (u8_map, hist) = match (params.closing_size, params.quantization) {
        // The default path: the frame-size map is produced row by row twice (min/max, then
        // quantisation and histogram) instead of being stored.
        (None, Quantization::MinMax) => quantize_streamed(saliency, frame_dim, params),
        _ => {
            let mut up = ops::resize(saliency, frame_dim, params.upsample);
            if let Some(size) = params.closing_size {
                up = grey_closing(up.view(), size);
            }
            let u8_map = match params.quantization {
                Quantization::MinMax => quantize_minmax(up.view()),
                Quantization::Scale255 => up.map(|&v| round_half_even_u8(255.0 * f64::from(v))),
            };
            let hist = Histogram::from_u8(u8_map.view());
            (u8_map, hist)
        }
    };
    let flat = hist.min_level() == hist.max_level();
    let level = if flat { 0 } else { otsu_level(&hist) };
    let conn = match params.connectivity {
        RoiConnectivity::Four => Connectivity::Four,
        RoiConnectivity::Eight => Connectivity::Eight,
    };
    // A flat map has no foreground and so no blob.
    let (mask, components) = if flat {
        (Mask::from_elem(frame_dim, false), None)
    } else {
        let (mask, rc) = RunComponents::of_levels_above(u8_map.view(), level, conn);
        (mask, Some(rc))
    };
    let detections = components
        .iter()
        .flat_map(|rc| &rc.blobs)
        .map(|b| {
            let mut d = b.to_detection();
            if params.centroid == CentroidRule::BBoxCentre {
                d.centroid = Point::new(
                    b.bbox.x + (b.bbox.width - 1.0) / 2.0,
                    b.bbox.y + (b.bbox.height - 1.0) / 2.0,
                );
            }
            d
        })
        .collect();
    Rois {
        u8_map,
        level,
        mask,
        detections,
    }
}

/// The elliptical structuring element of OpenCV `getStructuringElement(MORPH_ELLIPSE,
/// size × size)`: for each row offset `dy`, the half-width `dx = round(r·√(1 − dy²/r²))`
/// (`r = size/2`), as a list of `(dy, dx)`.
pub fn ellipse_half_widths(size: usize) -> Vec<(isize, usize)> {
    let r = (size / 2) as isize;
    let c = (size / 2) as f64;
    let inv_r2 = if r > 0 { 1.0 / (r * r) as f64 } else { 0.0 };
    (-r..=r)
        .map(|dy| {
            let dx = (c * (((r * r - dy * dy) as f64) * inv_r2).sqrt()).round_ties_even();
            (dy, dx as usize)
        })
        .collect()
}

/// Grey dilation (`max`) of `src` over the elliptical element of side `size`; pixels outside
/// the image are ignored (OpenCV's default border for dilation).
///
/// # Panics
/// If `size` is even.
pub fn grey_dilate(src: ArrayView2<'_, f32>, size: usize) -> Plane {
    morph(src, size, f32::max, f32::NEG_INFINITY)
}

/// Grey erosion (`min`) of `src` over the elliptical element of side `size`; pixels outside
/// the image are ignored (OpenCV's default border for erosion).
///
/// # Panics
/// If `size` is even.
pub fn grey_erode(src: ArrayView2<'_, f32>, size: usize) -> Plane {
    morph(src, size, f32::min, f32::INFINITY)
}

/// Grey closing: dilation then erosion with the same elliptical element (spec §1.7 step 4).
///
/// # Panics
/// If `size` is even.
pub fn grey_closing(src: ArrayView2<'_, f32>, size: usize) -> Plane {
    grey_erode(grey_dilate(src, size).view(), size)
}

/// The upsampled map quantised as [`quantize_minmax`] and its histogram, without storing the
/// frame-size float map: its extrema come from the few pixels that can attain them
/// ([`ops::RowResizer::extrema`]), then each row is interpolated, quantised and counted in
/// one pass.
fn quantize_streamed(
    saliency: ArrayView2<'_, f32>,
    frame_dim: (usize, usize),
    params: &RoiParams,
) -> (Array2<u8>, Histogram) {
    let (h, w) = frame_dim;
    let rs = ops::RowResizer::new(saliency, frame_dim, params.upsample);
    let (lo, hi) = rs.extrema();
    let mut counts = [0u64; 256];
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || !(hi - lo).is_finite() {
        counts[0] = (h * w) as u64;
        return (Array2::zeros(frame_dim), Histogram::from_counts(counts));
    }
    let k = (255.0 / (f64::from(hi) - f64::from(lo))) as f32;
    let (data, hist) = rocktrack_core::simd::dispatch_avx2(QuantizeRows {
        rs: &rs,
        h,
        w,
        lo,
        k,
    });
    // Invariant: `data` holds exactly `h · w` levels.
    let u8_map = Array2::from_shape_vec(frame_dim, data).expect("h · w levels");
    (u8_map, hist.finish())
}

/// The quantisation loop of [`quantize_streamed`]: every output row interpolated,
/// quantised and counted.
#[derive(Clone, Copy)]
struct QuantizeRows<'a> {
    rs: &'a ops::RowResizer,
    h: usize,
    w: usize,
    lo: f32,
    k: f32,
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

impl QuantizeRows<'_> {
    /// Every output row through `row(a, d, fy, out, hist)`, which appends the row's levels
    /// to `out` and counts them; `a` is the first source row, `d = b − a` (shared by the
    /// rows of one band).
    #[inline(always)]
    fn rows(self, mut row: impl RowLevels) -> (Vec<u8>, LaneHistogram) {
        let Self { rs, h, w, .. } = self;
        let mut data: Vec<u8> = Vec::with_capacity(h * w);
        let mut hist = LaneHistogram::new();
        let mut diff = vec![0.0f32; w];
        let mut diff_of = None;
        let mut finite = true;
        for y in 0..h {
            let (i0, i1, fy) = rs.source_rows(y);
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
    simd: rocktrack_core::simd::pulp::x86::V3,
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
        use rocktrack_core::simd::pulp::{cast, f32x8, u32x8};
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

impl rocktrack_core::simd::Avx2Kernel for QuantizeRows<'_> {
    type Output = (Vec<u8>, LaneHistogram);

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: rocktrack_core::simd::pulp::x86::V3) -> (Vec<u8>, LaneHistogram) {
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

    fn portable(self) -> (Vec<u8>, LaneHistogram) {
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
    /// is kept between calls in [`QUAD_TABLE`] (cleared), so that it is allocated once.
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

thread_local! {
    /// A cleared quad table of [`LaneHistogram`] for the thread's next frame.
    static QUAD_TABLE: std::cell::Cell<Option<Box<[u16; 1 << 16]>>> =
        const { std::cell::Cell::new(None) };
}

impl LaneHistogram {
    fn new() -> Self {
        Self {
            sub: Box::new([[0u32; 256]; LANES]),
            quads: QUAD_TABLE.take().unwrap_or_else(|| {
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

    fn finish(mut self) -> Histogram {
        self.flush();
        // Invariant: flushed, the table is all zeros again.
        QUAD_TABLE.set(Some(self.quads));
        Histogram::from_counts(self.counts)
    }
}

/// Quad indices as 16-bit halves: the even halves are the indices (all below 2^16).
#[inline(always)]
fn low_half(c: &[u32; 8]) -> [u16; 16] {
    rocktrack_core::simd::pulp::cast(*c)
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

/// Spec §1.7 step 2: `rint(255·(v − min)/(max − min))`, round half to even; a flat map gives
/// all zeros. Same contract as `rocktrack_segment::u8_from_plane_minmax` (f64 division),
/// which the tests compare it with.
fn quantize_minmax(p: ArrayView2<'_, f32>) -> Array2<u8> {
    let (lo, hi) = crate::normalize::min_max(p);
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

/// `round(v)` half to even, saturated to `0 ..= 255` (OpenCV `saturate_cast<uchar>`); NaN → 0.
fn round_half_even_u8(v: f64) -> u8 {
    // Adding and subtracting 1.5·2^52 rounds half to even in the default rounding mode for
    // |v| < 2^51, without the libm call `round_ties_even` compiles to on baseline x86-64.
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    if v.is_nan() {
        0
    } else {
        let c = v.clamp(0.0, 255.0);
        ((c + MAGIC) - MAGIC) as u8
    }
}

/// Flat morphology over an element given by row half-widths: one horizontal running
/// extremum per distinct half-width, then the extremum over the element's rows.
fn morph(src: ArrayView2<'_, f32>, size: usize, op: fn(f32, f32) -> f32, id: f32) -> Plane {
    assert!(
        size % 2 == 1,
        "structuring element side must be odd, got {size}"
    );
    let (h, w) = src.dim();
    let rows = ellipse_half_widths(size);
    let mut widths: Vec<usize> = rows.iter().map(|&(_, dx)| dx).collect();
    widths.sort_unstable();
    widths.dedup();
    // horiz[k][y, x] = op over src[y, x − d ..= x + d] (clipped), d = widths[k].
    let horiz: Vec<Plane> = widths
        .iter()
        .map(|&d| {
            let mut out = Array2::from_elem((h, w), id);
            let mut row = vec![id; w];
            let mut scratch = (Vec::new(), Vec::new());
            for y in 0..h {
                for (r, &v) in row.iter_mut().zip(src.row(y).iter()) {
                    *r = v;
                }
                let mut orow = out.row_mut(y);
                // Invariant: rows of a freshly allocated plane are contiguous.
                running_extremum(
                    &row,
                    d,
                    op,
                    id,
                    orow.as_slice_mut().expect("contiguous row"),
                    &mut scratch,
                );
            }
            out
        })
        .collect();
    let mut out = Array2::from_elem((h, w), id);
    for &(dy, dx) in &rows {
        // Invariant: every half-width of `rows` is in `widths`.
        let k = widths.binary_search(&dx).expect("half-width present");
        let hp = &horiz[k];
        for y in 0..h {
            let sy = y as isize + dy;
            if sy < 0 || sy >= h as isize {
                continue;
            }
            let srow = hp.row(sy as usize);
            let mut orow = out.row_mut(y);
            for x in 0..w {
                orow[x] = op(orow[x], srow[x]);
            }
        }
    }
    out
}

/// `out[x] = op` over `row[x − d ..= x + d]` (clipped to the row) in O(1) per pixel (van Herk
/// 1992 / Gil & Werman 1993): prefix and suffix extrema over blocks of `2d + 1`.
fn running_extremum(
    row: &[f32],
    d: usize,
    op: fn(f32, f32) -> f32,
    id: f32,
    out: &mut [f32],
    (prefix, suffix): &mut (Vec<f32>, Vec<f32>),
) {
    let w = row.len();
    let k = 2 * d + 1;
    // Pad by d identity elements each side so every window is a full block span.
    let n = w + 2 * d;
    let padded = |i: usize| if i < d || i >= d + w { id } else { row[i - d] };
    prefix.clear();
    suffix.clear();
    prefix.resize(n, id);
    suffix.resize(n, id);
    for i in 0..n {
        let v = padded(i);
        prefix[i] = if i % k == 0 { v } else { op(prefix[i - 1], v) };
    }
    for i in (0..n).rev() {
        let v = padded(i);
        suffix[i] = if i % k == k - 1 || i == n - 1 {
            v
        } else {
            op(suffix[i + 1], v)
        };
    }
    // The window of output x covers padded[x ..= x + 2d].
    for (x, o) in out.iter_mut().enumerate() {
        *o = op(suffix[x], prefix[x + 2 * d]);
    }
}

#[cfg(test)]
mod tests;
