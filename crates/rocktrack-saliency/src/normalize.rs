//! The map normalisation operator N(·): Itti, Koch & Niebur 1998 §2.2 (spec §1.5), the
//! iterative difference-of-Gaussians form of Itti & Koch 2001, and the authors' port's
//! division by the maximum (spec §4).

use ndarray::{Array2, ArrayView2};
use rocktrack_core::Plane;
use serde::{Deserialize, Serialize};

use crate::params::{NORM_RANGE, Normalization};

/// What one N(·) call saw and did; the rows of the reference's `normalization_log`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NormStats {
    /// Number of detected local maxima (Itti 1998 only; 0 otherwise).
    pub n_maxima: usize,
    /// Mean `m̄` of the maxima used for the weight, `None` with fewer than 2 maxima.
    pub mean_others: Option<f64>,
    /// Factor applied to the stretched map (`(M − m̄)²`, `M²` or 1; for division by the
    /// maximum, `1 / max`).
    pub factor: f64,
    /// Minimum of the map before N.
    pub min_in: f32,
    /// Maximum of the map before N.
    pub max_in: f32,
}

/// Applies `method` to `map`, returning the normalised map and what happened.
///
/// Negative values are rectified first; a flat map (max = min after rectification) becomes
/// all zeros for every method (spec §1.5 step 2), so the output is always finite and ≥ 0 for
/// finite input.
pub fn normalize(map: ArrayView2<'_, f32>, method: &Normalization) -> (Plane, NormStats) {
    let mut out = map.to_owned();
    let stats = normalize_in_place(&mut out, method);
    (out, stats)
}

/// In-place form of [`normalize`].
pub fn normalize_in_place(map: &mut Plane, method: &Normalization) -> NormStats {
    let (min_in, max_in) = min_max(map.view());
    match *method {
        Normalization::Itti1998 { include_global_max } => {
            itti1998(map, include_global_max, min_in, max_in, Apply::InPlace)
        }
        Normalization::Iterative { n_iterations } => {
            iterative(map, n_iterations, min_in, max_in);
            NormStats {
                n_maxima: 0,
                mean_others: None,
                factor: 1.0,
                min_in,
                max_in,
            }
        }
        Normalization::DivideByMax => {
            let factor = if max_in > 0.0 {
                1.0 / f64::from(max_in)
            } else {
                0.0
            };
            let f = factor as f32;
            map.mapv_inplace(|v| v.max(0.0) * f);
            NormStats {
                n_maxima: 0,
                mean_others: None,
                factor,
                min_in,
                max_in,
            }
        }
    }
}

/// Adds `N(map)` to `acc` (same shape): bit for bit `normalize_in_place(map, method)`
/// followed by `acc += map`, but for Itti 1998 the stretched map is never stored: the final
/// scaling is applied inside the accumulation (`acc += (v − lo)·scale`, the same two IEEE
/// operations per sample and the same addition), saving one pass over the map.
///
/// `map` is scratch: afterwards it holds either the rectified input or `N(map)`.
///
/// # Panics
/// If `acc` and `map` differ in shape.
pub(crate) fn normalize_add(map: &mut Plane, method: &Normalization, acc: &mut Plane) -> NormStats {
    assert_eq!(
        map.dim(),
        acc.dim(),
        "normalize_add needs maps of one shape"
    );
    if let (Normalization::Itti1998 { include_global_max }, Some(a)) = (method, acc.as_slice_mut())
    {
        let (min_in, max_in) = min_max(map.view());
        return itti1998(map, *include_global_max, min_in, max_in, Apply::AddTo(a));
    }
    let stats = normalize_in_place(map, method);
    *acc += &*map;
    stats
}

/// What [`itti1998`] does with the normalised map.
enum Apply<'a> {
    /// Store it in place of the input.
    InPlace,
    /// Add it to this standard-layout accumulator of the map's shape.
    AddTo(&'a mut [f32]),
}

/// Itti 1998 N(·), steps 1–5 of spec §1.5.
///
/// Local maxima are found on the rectified values (the stretch is monotone, so the
/// neighbour comparisons are the same). The `M/10` test on the stretched value is monotone
/// in the raw value too, so it becomes one comparison with the smallest raw value that
/// passes ([`raw_threshold`]); the scan is then five comparisons per pixel, and only the
/// (few) detected maxima are stretched to form `m̄`, in the same lanes and order as the
/// plain definition ([`itti1998_reference`]), so the result is bit-identical. The stretch
/// and the weight are then applied in one pass.
fn itti1998(
    map: &mut Plane,
    include_global_max: bool,
    min_in: f32,
    max_in: f32,
    apply: Apply<'_>,
) -> NormStats {
    // Rectified extremes: max(0, ·) is monotone, so they follow from the raw ones.
    let (lo, hi) = (min_in.max(0.0), max_in.max(0.0));
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        match apply {
            Apply::InPlace => map.fill(0.0),
            // Adding the all-zero map (which turns a −0.0 sum into +0.0).
            Apply::AddTo(acc) => acc.iter_mut().for_each(|a| *a += 0.0),
        }
        return NormStats {
            n_maxima: 0,
            mean_others: None,
            factor: 1.0,
            min_in,
            max_in,
        };
    }
    let range = hi - lo;
    let threshold = NORM_RANGE / 10.0;
    if !map.is_standard_layout() {
        *map = map.as_standard_layout().to_owned();
    }
    if min_in < 0.0 {
        // Rectify once so the scans below compare plain values.
        map.mapv_inplace(|v| v.max(0.0));
    }
    let (h, w) = map.dim();
    let scale = NORM_RANGE / range;
    // The boundary is near `lo + threshold/scale`.
    let v0 = raw_threshold(lo, hi, lo + threshold / scale, |v| {
        (v - lo) * scale >= threshold
    });
    let mut n_maxima = 0usize;
    let mut sum = 0.0f64;
    // Raster index of the first detected maximum equal to `hi`.
    let mut first_hi: Option<usize> = None;
    if w >= 3 && h >= 3 {
        // Invariant: the map was made standard-layout just above.
        let d = map.as_slice().expect("standard layout");
        (n_maxima, sum, first_hi) = local_maxima(LocalMaxima {
            d,
            w,
            v0,
            lo,
            hi,
            scale,
        });
    }
    // The first pixel attaining the maximum is excluded from the mean iff it is a detected
    // maximum: an interior pixel equal to `hi` always is one, so it is the first detected
    // maximum equal to `hi` unless a border pixel equal to `hi` precedes it.
    let first_global = if include_global_max || n_maxima < 2 {
        None
    } else {
        // Invariant: standard layout (above).
        let d = map.as_slice().expect("standard layout");
        first_hi
            .filter(|&g| !border_before_equals(d, w, g, hi))
            .map(|_| f64::from((hi - lo) * scale))
    };
    let m = f64::from(NORM_RANGE);
    let (mean_others, factor) = match n_maxima {
        0 => (None, 1.0),
        1 => (None, m * m),
        n => {
            let mean = match (include_global_max, first_global) {
                (false, Some(g)) => (sum - g) / (n - 1) as f64,
                _ => sum / n as f64,
            };
            (Some(mean), (m - mean) * (m - mean))
        }
    };
    let scale = (f64::from(NORM_RANGE) / f64::from(range) * factor) as f32;
    // Invariant: standard layout (above).
    let data = map.as_slice_mut().expect("standard layout");
    match apply {
        Apply::InPlace => rocktrack_core::simd::dispatch(Stretch { data, lo, scale }),
        Apply::AddTo(acc) => rocktrack_core::simd::dispatch(AddStretched {
            acc,
            data,
            lo,
            scale,
        }),
    }
    NormStats {
        n_maxima,
        mean_others,
        factor,
        min_in,
        max_in,
    }
}

/// Runs `kernel` with AVX-512 when the CPU has it (and [`rocktrack_core::simd::simd_cap`]
/// allows it), else through [`rocktrack_core::simd::dispatch_avx2`].
fn local_maxima(kernel: LocalMaxima<'_>) -> (usize, f64, Option<usize>) {
    #[cfg(target_arch = "x86_64")]
    {
        use rocktrack_core::simd::{SimdLevel, pulp::x86, simd_cap};
        if simd_cap() >= SimdLevel::Avx512
            && let (Some(simd), Some(v3)) = (x86::V4::try_new(), x86::V3::try_new())
        {
            return simd.vectorize(Avx512Call { kernel, simd, v3 });
        }
    }
    rocktrack_core::simd::dispatch_avx2(kernel)
}

/// The local maxima of the interior of a standard-layout map `d` of width `w` (pixels ≥ their
/// four neighbours and ≥ `v0`): their number, the f64 sum of their stretched values
/// `(v − lo)·scale`, and the raster index of the first one equal to `hi`.
///
/// The plain definition ([`itti1998_reference`]) sums the stretched maxima of each row in
/// eight f32 lanes (interior index mod 8, the tail in lane 0) and adds the lanes in f64.
/// Adding the zeros of non-maxima changes nothing (the lane sums are ≥ `+0`), so the portable
/// loop flags the maxima in one vectorised pass and visits only the flagged ones, while the
/// AVX2 loop adds every pixel's stretched value or `+0` to its lane of one `f32x8`, in the
/// same order and without branches (maxima are a few percent of the pixels, too many to visit
/// one by one cheaply).
#[derive(Clone, Copy)]
struct LocalMaxima<'a> {
    d: &'a [f32],
    w: usize,
    v0: f32,
    lo: f32,
    hi: f32,
    scale: f32,
}

impl rocktrack_core::simd::Avx2Kernel for LocalMaxima<'_> {
    type Output = (usize, f64, Option<usize>);

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: rocktrack_core::simd::pulp::x86::V3) -> (usize, f64, Option<usize>) {
        use rocktrack_core::simd::pulp::cast;
        let Self {
            d,
            w,
            v0,
            lo,
            scale,
            ..
        } = self;
        let n = w - 2;
        if n < 8 {
            // No full group of eight: nothing to vectorise.
            return self.portable();
        }
        let h = d.len() / w;
        let k = Avx2Groups::new(simd, v0, lo, scale);
        let mut acc = Avx2Acc::new(simd);
        let mut scan = RowScan::new(n);
        for y in 1..h - 1 {
            let row = Row::new(d, w, y);
            let Row { c, u, dn, l, r, .. } = row;
            acc.start_row();
            // Two groups per iteration (the loop overhead is a sixth of a group's work).
            let pairs = |s| group_pairs(s, scan.n16);
            for (((c16, u16), d16), (l16, r16)) in pairs(c)
                .zip(pairs(u))
                .zip(pairs(dn))
                .zip(pairs(l).zip(pairs(r)))
            {
                let [c0, c1] = halves(c16);
                let [u0, u1] = halves(u16);
                let [d0, d1] = halves(d16);
                let [l0, l1] = halves(l16);
                let [r0, r1] = halves(r16);
                k.step(&mut acc, c0, u0, d0, l0, r0);
                k.step(&mut acc, c1, u1, d1, l1, r1);
            }
            k.finish_row(&self, &mut acc, &row, &mut scan);
        }
        let counts: [u32; 8] = cast(acc.count);
        let n_maxima = counts.iter().map(|&k| k as usize).sum::<usize>() + scan.tail_count;
        (n_maxima, scan.sum, scan.first_hi)
    }

    fn portable(self) -> (usize, f64, Option<usize>) {
        let Self {
            d,
            w,
            v0,
            lo,
            hi,
            scale,
        } = self;
        let h = d.len() / w;
        let n = w - 2;
        let n8 = n / 8 * 8;
        let (mut n_maxima, mut sum, mut first_hi) = (0usize, 0.0f64, None);
        FLAGS.with(|cell| {
            let mut flags = cell.borrow_mut();
            let len = (h - 2) * w - 2;
            if flags.len() < len {
                flags.resize(len, 0);
            }
            let flags = &mut flags[..len];
            rocktrack_core::simd::dispatch(FlagMaxima { d, w, v0, flags });
            for yi in 0..h - 2 {
                let y = yi + 1;
                // `flags[p − (w + 1)]` belongs to pixel `p`: the interior of row `y` starts at
                // `y·w + 1`.
                let frow = &flags[yi * w..yi * w + n];
                let c = &d[y * w + 1..(y + 1) * w - 1];
                // The plain definition sums the stretched maxima in eight f32 lanes (interior
                // index mod 8, the tail in lane 0), lanes summed in f64 per row; adding the
                // zeros of non-maxima changes nothing, so only maxima are visited.
                let mut lane_sum = [0.0f32; 8];
                let mut row_n = 0usize;
                let mut visit = |i: usize| {
                    let lane = if i < n8 { i % 8 } else { 0 };
                    lane_sum[lane] += (c[i] - lo) * scale;
                    row_n += 1;
                    if first_hi.is_none() && c[i] == hi {
                        first_hi = Some(y * w + i + 1);
                    }
                };
                let mut words = frow.chunks_exact(8);
                for (word_idx, word) in (&mut words).enumerate() {
                    let mut bytes = [0u8; 8];
                    bytes.copy_from_slice(word);
                    let mut bits = u64::from_le_bytes(bytes);
                    while bits != 0 {
                        visit(word_idx * 8 + (bits.trailing_zeros() / 8) as usize);
                        bits &= bits - 1;
                    }
                }
                for (k, &f) in words.remainder().iter().enumerate() {
                    if f != 0 {
                        visit(n8 + k);
                    }
                }
                if row_n > 0 {
                    n_maxima += row_n;
                    sum += lane_sum.iter().map(|&v| f64::from(v)).sum::<f64>();
                }
            }
        });
        (n_maxima, sum, first_hi)
    }
}

/// The first `n16` values of `s` as groups of sixteen (a slice of them).
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn sixteens(s: &[f32], n16: usize) -> &[[f32; 16]] {
    s[..n16].as_chunks::<16>().0
}

/// The first `n16` values of `s` as groups of sixteen.
#[inline(always)]
fn group_pairs(s: &[f32], n16: usize) -> core::slice::Iter<'_, [f32; 16]> {
    s[..n16].as_chunks::<16>().0.iter()
}

/// The eight values of `s` from `at`.
#[inline(always)]
fn group_at(s: &[f32], at: usize) -> &[f32; 8] {
    s[at..].first_chunk().expect("eight values from `at`")
}

#[inline(always)]
fn halves(p: &[f32; 16]) -> [&[f32; 8]; 2] {
    let (a, b) = p.as_chunks::<8>().0.split_at(1);
    [&a[0], &b[0]]
}

/// The per-group work of [`LocalMaxima`]'s AVX2 loop. Methods rather than closures, so that
/// they are certainly inlined into the AVX2 copy.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx2Groups {
    simd: rocktrack_core::simd::pulp::x86::V3,
    v0: core::arch::x86_64::__m256,
    lo: core::arch::x86_64::__m256,
    scale: core::arch::x86_64::__m256,
}

/// What [`Avx2Groups::step`] accumulates: the row's eight lane sums and lane maxima (it holds
/// `hi` iff some pixel of the row's groups is `hi`), and the per-lane maxima counts of all
/// rows (the order of integer sums is free).
#[cfg(target_arch = "x86_64")]
struct Avx2Acc {
    simd: rocktrack_core::simd::pulp::x86::V3,
    lanes: core::arch::x86_64::__m256,
    row_max: core::arch::x86_64::__m256,
    count: core::arch::x86_64::__m256i,
}

#[cfg(target_arch = "x86_64")]
impl Avx2Acc {
    #[inline(always)]
    fn new(simd: rocktrack_core::simd::pulp::x86::V3) -> Self {
        Self {
            simd,
            lanes: simd.avx._mm256_setzero_ps(),
            row_max: simd.avx._mm256_setzero_ps(),
            count: simd.avx._mm256_setzero_si256(),
        }
    }

    #[inline(always)]
    fn start_row(&mut self) {
        self.lanes = self.simd.avx._mm256_setzero_ps();
        self.row_max = self.lanes;
    }

    /// Whether some pixel of the row's groups equals `hi` (> 0).
    #[inline(always)]
    fn row_reached(&self, hi: f32) -> bool {
        use rocktrack_core::simd::pulp::cast;
        let simd = self.simd;
        let eq = simd.cmp_eq_f32x8(cast(self.row_max), simd.splat_f32x8(hi));
        simd.avx._mm256_movemask_ps(cast(eq)) != 0
    }
}

#[cfg(target_arch = "x86_64")]
impl Avx2Groups {
    #[inline(always)]
    fn new(simd: rocktrack_core::simd::pulp::x86::V3, v0: f32, lo: f32, scale: f32) -> Self {
        let avx = simd.avx;
        Self {
            simd,
            v0: avx._mm256_set1_ps(v0),
            lo: avx._mm256_set1_ps(lo),
            scale: avx._mm256_set1_ps(scale),
        }
    }

    /// Lanes of the pixels `c` that are ≥ their four neighbours and ≥ `v0`, all ones.
    ///
    /// `v ≥ max(v0, l)` is `v ≥ v0 && v ≥ l`: `maxps` returns its second operand when either
    /// is NaN, so a NaN `l` still fails (`v0` is never NaN).
    #[inline(always)]
    fn mask(
        &self,
        v: core::arch::x86_64::__m256,
        u: &[f32; 8],
        dn: &[f32; 8],
        l: &[f32; 8],
        r: &[f32; 8],
    ) -> core::arch::x86_64::__m256 {
        use core::arch::x86_64::{__m256, _CMP_GE_OQ};
        use rocktrack_core::simd::pulp::cast;
        let avx = self.simd.avx;
        let ge = |b: __m256| avx._mm256_cmp_ps::<_CMP_GE_OQ>(v, b);
        let l0 = avx._mm256_max_ps(self.v0, cast(*l));
        avx._mm256_and_ps(
            avx._mm256_and_ps(ge(cast(*u)), ge(cast(*dn))),
            avx._mm256_and_ps(ge(l0), ge(cast(*r))),
        )
    }

    /// The [`mask`](Self::mask) of eight pixels as bits (pixel `i` in bit `i`).
    #[inline(always)]
    fn max_bits(
        &self,
        c: &[f32; 8],
        u: &[f32; 8],
        dn: &[f32; 8],
        l: &[f32; 8],
        r: &[f32; 8],
    ) -> u32 {
        use rocktrack_core::simd::pulp::cast;
        let m = self.mask(cast(*c), u, dn, l, r);
        self.simd.avx._mm256_movemask_ps(m) as u32
    }

    /// One group of eight pixels: each maximum's stretched value `(v − lo)·scale` (or +0) into
    /// its lane of the row's sums, in index order.
    #[inline(always)]
    fn step(
        &self,
        acc: &mut Avx2Acc,
        c: &[f32; 8],
        u: &[f32; 8],
        dn: &[f32; 8],
        l: &[f32; 8],
        r: &[f32; 8],
    ) {
        use rocktrack_core::simd::pulp::cast;
        let (avx, avx2) = (self.simd.avx, self.simd.avx2);
        let v = cast(*c);
        let m = self.mask(v, u, dn, l, r);
        let stretched = avx._mm256_mul_ps(avx._mm256_sub_ps(v, self.lo), self.scale);
        // A true mask lane is all ones: `m & stretched` is the stretched value or +0.
        acc.lanes = avx._mm256_add_ps(acc.lanes, avx._mm256_and_ps(m, stretched));
        // A true mask lane is −1.
        acc.count = avx2._mm256_sub_epi32(acc.count, cast(m));
        // `maxps` keeps its second operand, never NaN, when `v` is NaN.
        acc.row_max = avx._mm256_max_ps(v, acc.row_max);
    }
}

/// One interior row of [`LocalMaxima`]: its index and the interior pixels `c` with their
/// neighbours above, below, left and right (all `w − 2` long).
#[cfg(target_arch = "x86_64")]
struct Row<'a> {
    y: usize,
    c: &'a [f32],
    u: &'a [f32],
    dn: &'a [f32],
    l: &'a [f32],
    r: &'a [f32],
}

#[cfg(target_arch = "x86_64")]
impl<'a> Row<'a> {
    /// Interior row `y` of the map `d` of width `w`.
    #[inline(always)]
    fn new(d: &'a [f32], w: usize, y: usize) -> Self {
        let n = w - 2;
        let rows = &d[(y - 1) * w..(y + 2) * w];
        let (up, rest) = rows.split_at(w);
        let (mid, down) = rest.split_at(w);
        Self {
            y,
            c: &mid[1..=n],
            u: &up[1..=n],
            dn: &down[1..=n],
            l: &mid[..n],
            r: &mid[2..],
        }
    }
}

/// The first interior index of `row` that is a maximum (≥ `v0`) equal to `hi`: looked for
/// once per map, out of line so that it takes no registers from the scan it is called from;
/// only groups of eight holding `hi` are examined pixel by pixel.
#[cfg(target_arch = "x86_64")]
#[inline(never)]
fn first_max_equal(row: &Row<'_>, v0: f32, hi: f32) -> Option<usize> {
    let Row { c, u, dn, l, r, .. } = *row;
    let is_max = |i: usize| {
        let v = c[i];
        (v >= u[i]) & (v >= dn[i]) & (v >= l[i]) & (v >= r[i]) & (v >= v0) & (v == hi)
    };
    c.chunks(8).enumerate().find_map(|(k, g)| {
        if !g.iter().fold(false, |a, &v| a | (v == hi)) {
            return None;
        }
        (k * 8..k * 8 + g.len()).find(|&i| is_max(i))
    })
}

/// What the vector scans of [`LocalMaxima`] carry from row to row besides the lane counts.
#[cfg(target_arch = "x86_64")]
struct RowScan {
    /// Interior width `n` and its whole groups of eight and sixteen.
    n: usize,
    n8: usize,
    n16: usize,
    /// The lanes of the tail group (the last eight interior pixels) that are not in a whole
    /// group of eight.
    tail_bits: u32,
    tail_count: usize,
    sum: f64,
    first_hi: Option<usize>,
}

#[cfg(target_arch = "x86_64")]
impl RowScan {
    /// For interior width `n ≥ 8`.
    #[inline(always)]
    fn new(n: usize) -> Self {
        let n8 = n / 8 * 8;
        Self {
            n,
            n8,
            n16: n8 / 16 * 16,
            // The tail `n8..n` is scanned as the last eight interior pixels `n − 8..n`, of
            // which only these lanes are new.
            tail_bits: (0xffu32 << (8 - (n - n8))) & 0xff,
            tail_count: 0,
            sum: 0.0,
            first_hi: None,
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl Avx2Groups {
    /// The end of a row whose groups of sixteen are in `acc`: the group of eight after them
    /// (if any), the tail, the row's lane sum into `scan.sum` and its first maximum equal to
    /// `hi` into `scan.first_hi` (if it is the first).
    #[inline(always)]
    fn finish_row(
        &self,
        m: &LocalMaxima<'_>,
        acc: &mut Avx2Acc,
        row: &Row<'_>,
        scan: &mut RowScan,
    ) {
        use rocktrack_core::simd::pulp::cast;
        let Row { y, c, u, dn, l, r } = *row;
        let (n, n8, n16) = (scan.n, scan.n8, scan.n16);
        let (lo, hi, scale) = (m.lo, m.hi, m.scale);
        if n16 < n8 {
            let g = |s| group_at(s, n16);
            self.step(acc, g(c), g(u), g(dn), g(l), g(r));
        }
        let avx = self.simd.avx;
        let mut lanes = acc.lanes;
        let mut hit = acc.row_reached(hi);
        if n8 < n {
            let t = n - 8;
            let g = |s| group_at(s, t);
            let mut bits = self.max_bits(g(c), g(u), g(dn), g(l), g(r)) & scan.tail_bits;
            scan.tail_count += bits.count_ones() as usize;
            if bits != 0 {
                // In index order into lane 0, as the plain definition adds the tail. Lane 0
                // goes back by a blend: a scalar store into the lanes in memory, reloaded
                // whole, would stall store forwarding on every row.
                let mut lane0 = avx._mm256_cvtss_f32(lanes);
                while bits != 0 {
                    let v = c[t + bits.trailing_zeros() as usize];
                    lane0 += (v - lo) * scale;
                    hit |= v == hi;
                    bits &= bits - 1;
                }
                lanes = avx._mm256_blend_ps::<1>(lanes, avx._mm256_set1_ps(lane0));
            }
        }
        // A row without maxima adds +0 to the non-negative sum: no change, no test. The
        // lanes are widened two vectors at a time (exact), then added in lane order.
        let (l4, h4) = (
            avx._mm256_castps256_ps128(lanes),
            avx._mm256_extractf128_ps::<1>(lanes),
        );
        let wide: [f64; 8] = cast([avx._mm256_cvtps_pd(l4), avx._mm256_cvtps_pd(h4)]);
        scan.sum += wide.iter().sum::<f64>();
        if hit && scan.first_hi.is_none() {
            scan.first_hi = first_max_equal(row, m.v0, hi).map(|i| y * m.w + i + 1);
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl LocalMaxima<'_> {
    /// [`Avx2Kernel::avx2`] with AVX-512 for the groups of sixteen: the five comparisons
    /// straight into a mask register (no `and`s), the stretched maxima zero-masked, and each
    /// group of sixteen added to the row's eight lanes as its two groups of eight, in index
    /// order (so the lanes hold the same sums, bit for bit). Those additions are one chain
    /// per row, the bound of the loop; two rows are scanned side by side so that two chains
    /// overlap. The rest of each row goes through the AVX2 code.
    #[inline(always)]
    fn avx512(
        self,
        simd: rocktrack_core::simd::pulp::x86::V4,
        v3: rocktrack_core::simd::pulp::x86::V3,
    ) -> (usize, f64, Option<usize>) {
        use rocktrack_core::simd::pulp::cast;
        let Self {
            d,
            w,
            v0,
            lo,
            scale,
            ..
        } = self;
        let n = w - 2;
        if n < 16 {
            // No full group of sixteen.
            return rocktrack_core::simd::Avx2Kernel::avx2(self, v3);
        }
        let h = d.len() / w;
        let k3 = Avx2Groups::new(v3, v0, lo, scale);
        let k5 = Avx512Groups::new(simd, v0, lo, scale);
        let mut scan = RowScan::new(n);
        let mut acc = [Avx2Acc::new(v3), Avx2Acc::new(v3)];
        let mut count = 0usize;
        let mut y = 1;
        while y + 1 < h - 1 {
            let rows = [Row::new(d, w, y), Row::new(d, w, y + 1)];
            k5.row_pair(&rows[0], &rows[1], &mut acc, &mut count, scan.n16);
            for (a, row) in acc.iter_mut().zip(&rows) {
                k3.finish_row(&self, a, row, &mut scan);
            }
            y += 2;
        }
        if y < h - 1 {
            let row = Row::new(d, w, y);
            k5.row(&row, &mut acc[0], &mut count, scan.n16);
            k3.finish_row(&self, &mut acc[0], &row, &mut scan);
        }
        // Maxima of the groups of sixteen, then of the groups of eight after them.
        let [c0, c1]: [[u32; 8]; 2] = [cast(acc[0].count), cast(acc[1].count)];
        let n_maxima =
            count + c0.iter().chain(&c1).map(|&k| k as usize).sum::<usize>() + scan.tail_count;
        (n_maxima, scan.sum, scan.first_hi)
    }
}

/// [`LocalMaxima::avx512`] as the function [`pulp::x86::V4::vectorize`] compiles with AVX-512.
#[cfg(target_arch = "x86_64")]
struct Avx512Call<'a> {
    kernel: LocalMaxima<'a>,
    simd: rocktrack_core::simd::pulp::x86::V4,
    v3: rocktrack_core::simd::pulp::x86::V3,
}

#[cfg(target_arch = "x86_64")]
impl rocktrack_core::simd::pulp::NullaryFnOnce for Avx512Call<'_> {
    type Output = (usize, f64, Option<usize>);

    #[inline(always)]
    fn call(self) -> Self::Output {
        self.kernel.avx512(self.simd, self.v3)
    }
}

/// The groups of sixteen of [`LocalMaxima::avx512`].
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Avx512Groups {
    simd: rocktrack_core::simd::pulp::x86::V4,
    v0: core::arch::x86_64::__m512,
    lo: core::arch::x86_64::__m512,
    scale: core::arch::x86_64::__m512,
}

#[cfg(target_arch = "x86_64")]
impl Avx512Groups {
    #[inline(always)]
    fn new(simd: rocktrack_core::simd::pulp::x86::V4, v0: f32, lo: f32, scale: f32) -> Self {
        let f = simd.avx512f;
        Self {
            simd,
            v0: f._mm512_set1_ps(v0),
            lo: f._mm512_set1_ps(lo),
            scale: f._mm512_set1_ps(scale),
        }
    }

    /// One group of sixteen pixels `c`: each maximum's stretched value `(v − lo)·scale` (or
    /// +0) into its lane of the row's eight sums, the first eight before the second eight
    /// (index order), its pixels into the row's maxima and its maxima into `count`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn step(
        &self,
        lanes: &mut core::arch::x86_64::__m256,
        row_max: &mut core::arch::x86_64::__m512,
        count: &mut usize,
        c: &[f32; 16],
        u: &[f32; 16],
        dn: &[f32; 16],
        l: &[f32; 16],
        r: &[f32; 16],
    ) {
        use core::arch::x86_64::{__m512, _CMP_GE_OQ};
        use rocktrack_core::simd::pulp::cast;
        let (f, dq, avx) = (self.simd.avx512f, self.simd.avx512dq, self.simd.avx);
        let v: __m512 = cast(*c);
        // `maxps` returns its second operand when either is NaN, so a NaN `l` fails.
        let l0 = f._mm512_max_ps(self.v0, cast(*l));
        let mut m = f._mm512_cmp_ps_mask::<_CMP_GE_OQ>(v, cast(*u));
        m = f._mm512_mask_cmp_ps_mask::<_CMP_GE_OQ>(m, v, cast(*dn));
        m = f._mm512_mask_cmp_ps_mask::<_CMP_GE_OQ>(m, v, l0);
        m = f._mm512_mask_cmp_ps_mask::<_CMP_GE_OQ>(m, v, cast(*r));
        // The stretched maxima, +0 elsewhere (`+0·scale = +0`).
        let s = f._mm512_mul_ps(f._mm512_maskz_sub_ps(m, v, self.lo), self.scale);
        *lanes = avx._mm256_add_ps(*lanes, f._mm512_castps512_ps256(s));
        *lanes = avx._mm256_add_ps(*lanes, dq._mm512_extractf32x8_ps::<1>(s));
        // On scalar ports: the vector ones are the loop's bound.
        *count += m.count_ones() as usize;
        // `maxps` keeps its second operand, never NaN, when `v` is NaN.
        *row_max = f._mm512_max_ps(v, *row_max);
    }

    /// The row's eight lane sums and lane maxima into `acc`.
    #[inline(always)]
    fn store(
        &self,
        lanes: core::arch::x86_64::__m256,
        row_max: core::arch::x86_64::__m512,
        acc: &mut Avx2Acc,
    ) {
        let (f, dq, avx) = (self.simd.avx512f, self.simd.avx512dq, self.simd.avx);
        acc.lanes = lanes;
        let top = dq._mm512_extractf32x8_ps::<1>(row_max);
        acc.row_max = avx._mm256_max_ps(f._mm512_castps512_ps256(row_max), top);
    }

    /// The groups of sixteen (`..n16`) of one row into `acc` (started afresh), its maxima
    /// into `count`.
    #[inline(always)]
    fn row(&self, a: &Row<'_>, acc: &mut Avx2Acc, count: &mut usize, n16: usize) {
        let (f, avx) = (self.simd.avx512f, self.simd.avx);
        let (mut lanes, mut row_max) = (avx._mm256_setzero_ps(), f._mm512_setzero_ps());
        let g = |s| sixteens(s, n16);
        for (((c, u), dn), (l, r)) in g(a.c)
            .iter()
            .zip(g(a.u))
            .zip(g(a.dn))
            .zip(g(a.l).iter().zip(g(a.r)))
        {
            self.step(&mut lanes, &mut row_max, count, c, u, dn, l, r);
        }
        self.store(lanes, row_max, acc);
    }

    /// [`Self::row`] for two consecutive rows `a` and `b` side by side (so that their chains
    /// of additions overlap): `a`'s pixels are `b`'s upper neighbours and `b`'s are `a`'s
    /// lower ones, eight streams in all.
    #[inline(always)]
    fn row_pair(
        &self,
        a: &Row<'_>,
        b: &Row<'_>,
        acc: &mut [Avx2Acc; 2],
        count: &mut usize,
        n16: usize,
    ) {
        debug_assert!(core::ptr::eq(a.dn, b.c) && core::ptr::eq(b.u, a.c));
        let (f, avx) = (self.simd.avx512f, self.simd.avx);
        let (mut lanes_a, mut max_a) = (avx._mm256_setzero_ps(), f._mm512_setzero_ps());
        let (mut lanes_b, mut max_b) = (lanes_a, max_a);
        let g = |s| sixteens(s, n16);
        for (((ca, ua), (la, ra)), ((cb, db), (lb, rb))) in g(a.c)
            .iter()
            .zip(g(a.u))
            .zip(g(a.l).iter().zip(g(a.r)))
            .zip(g(b.c).iter().zip(g(b.dn)).zip(g(b.l).iter().zip(g(b.r))))
        {
            self.step(&mut lanes_a, &mut max_a, count, ca, ua, cb, la, ra);
            self.step(&mut lanes_b, &mut max_b, count, cb, ca, db, lb, rb);
        }
        let [acc_a, acc_b] = acc;
        self.store(lanes_a, max_a, acc_a);
        self.store(lanes_b, max_b, acc_b);
    }
}

thread_local! {
    /// Scratch flags of [`itti1998`], reused across calls (every used byte is rewritten).
    static FLAGS: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// `flags[p − (w + 1)] = 1` where pixel `p` (raster index in the standard-layout map `d`
/// of width `w`, `w + 1 ≤ p < (h − 1)·w − 1`) is ≥ its four neighbours and ≥ `v0`, else 0.
/// The flags of the border columns inside that range compare with pixels of the adjacent
/// rows and are meaningless; [`itti1998`] never reads them.
struct FlagMaxima<'a> {
    d: &'a [f32],
    w: usize,
    v0: f32,
    flags: &'a mut [u8],
}

impl rocktrack_core::simd::Kernel for FlagMaxima<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let Self { d, w, v0, flags } = self;
        let len = flags.len();
        let (c, l, r) = (
            &d[w + 1..w + 1 + len],
            &d[w..w + len],
            &d[w + 2..w + 2 + len],
        );
        let (u, dn) = (&d[1..1 + len], &d[2 * w + 1..2 * w + 1 + len]);
        for ((((f, &v), &u), &dn), (&l, &r)) in
            flags.iter_mut().zip(c).zip(u).zip(dn).zip(l.iter().zip(r))
        {
            *f = u8::from((v >= u) & (v >= dn) & (v >= l) & (v >= r) & (v >= v0));
        }
    }
}

/// `v ← (v − lo)·scale` over `data`.
struct Stretch<'a> {
    data: &'a mut [f32],
    lo: f32,
    scale: f32,
}

impl rocktrack_core::simd::Kernel for Stretch<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let (lo, scale) = (self.lo, self.scale);
        for v in self.data.iter_mut() {
            *v = (*v - lo) * scale;
        }
    }
}

/// `a ← a + (v − lo)·scale` over `acc` and `data` (same length).
struct AddStretched<'a> {
    acc: &'a mut [f32],
    data: &'a [f32],
    lo: f32,
    scale: f32,
}

impl rocktrack_core::simd::Kernel for AddStretched<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let (lo, scale) = (self.lo, self.scale);
        for (a, &v) in self.acc.iter_mut().zip(self.data) {
            *a += (v - lo) * scale;
        }
    }
}

/// The smallest `v` in `[lo, hi]` with `pass(v)` (`∞` if none), for a `pass` that is
/// monotone on `[lo, hi]`, `hi ≥ lo ≥ 0` finite: binary search over the bit patterns, which
/// order non-negative floats. Then `v ≥ result ⇔ pass(v)` for every `v` in `[lo, hi]`.
///
/// `guess` (any float) only narrows the search: the bracket is first shrunk around it with
/// steps of 1, 2, 4, … patterns, so a guess a few ulps off takes a handful of `pass` calls
/// instead of some thirty. The smallest passing pattern is unique, so the result does not
/// depend on the guess.
fn raw_threshold(lo: f32, hi: f32, guess: f32, pass: impl Fn(f32) -> bool) -> f32 {
    if pass(lo) {
        return lo;
    }
    if !pass(hi) {
        return f32::INFINITY;
    }
    // Invariant: `pass` fails at `fail` and holds at `ok`. A zero `lo` may be -0.0; +0.0 has
    // the smallest pattern.
    let (mut fail, mut ok) = (if lo == 0.0 { 0 } else { lo.to_bits() }, hi.to_bits());
    let pass_bits = |b: u32| pass(f32::from_bits(b));
    let g = guess.to_bits();
    if guess >= 0.0 && fail < g && g < ok {
        let mut step = 1;
        if pass_bits(g) {
            ok = g;
            while ok - fail > step {
                if !pass_bits(ok - step) {
                    fail = ok - step;
                    break;
                }
                ok -= step;
                step *= 2;
            }
        } else {
            fail = g;
            while ok - fail > step {
                if pass_bits(fail + step) {
                    ok = fail + step;
                    break;
                }
                fail += step;
                step *= 2;
            }
        }
    }
    while ok - fail > 1 {
        let mid = fail + (ok - fail) / 2;
        if pass_bits(mid) {
            ok = mid;
        } else {
            fail = mid;
        }
    }
    f32::from_bits(ok)
}

/// Whether a border pixel before raster index `g` (an interior pixel) of the standard-layout
/// map `d` of width `w` equals `hi`: all of row 0, both end columns of the rows above `g`'s,
/// and column 0 of its row.
fn border_before_equals(d: &[f32], w: usize, g: usize, hi: f32) -> bool {
    let gy = g / w;
    // Branch-free per group of eight, so that it vectorises.
    let row0 = d[..w]
        .chunks(8)
        .any(|c| c.iter().fold(false, |a, &v| a | (v == hi)));
    row0 || d[w..gy * w + 1]
        .chunks(w)
        .any(|row| row[0] == hi || (row.len() == w && row[w - 1] == hi))
}

/// The plain single-pass Itti 1998 N(·) the fast [`itti1998`] must reproduce bit for bit.
#[cfg(test)]
fn itti1998_reference(
    map: &mut Plane,
    include_global_max: bool,
    min_in: f32,
    max_in: f32,
) -> NormStats {
    let (lo, hi) = (min_in.max(0.0), max_in.max(0.0));
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        map.fill(0.0);
        return NormStats {
            n_maxima: 0,
            mean_others: None,
            factor: 1.0,
            min_in,
            max_in,
        };
    }
    let range = hi - lo;
    let threshold = NORM_RANGE / 10.0;
    map.mapv_inplace(|v| v.max(0.0));
    let (h, w) = map.dim();
    let scale = NORM_RANGE / range;
    let mut n_maxima = 0usize;
    let mut sum = 0.0f64;
    if w >= 3 && h >= 3 {
        let n = w - 2;
        let n8 = n / 8 * 8;
        for y in 1..h - 1 {
            let mut lane_n = [0u32; 8];
            let mut lane_sum = [0.0f32; 8];
            for i in 0..n {
                let x = i + 1;
                let v = map[[y, x]];
                let sv = (v - lo) * scale;
                let ok = (v >= map[[y - 1, x]])
                    & (v >= map[[y + 1, x]])
                    & (v >= map[[y, x - 1]])
                    & (v >= map[[y, x + 1]])
                    & (sv >= threshold);
                let k = if i < n8 { i % 8 } else { 0 };
                lane_n[k] += u32::from(ok);
                lane_sum[k] += if ok { sv } else { 0.0 };
            }
            n_maxima += lane_n.iter().sum::<u32>() as usize;
            sum += lane_sum.iter().map(|&v| f64::from(v)).sum::<f64>();
        }
    }
    let first_global = if include_global_max || n_maxima < 2 {
        None
    } else {
        let g = map.iter().position(|&v| v == hi);
        g.filter(|&g| {
            let (gy, gx) = (g / w, g % w);
            gy > 0 && gy + 1 < h && gx > 0 && gx + 1 < w
        })
        .map(|_| f64::from((hi - lo) * scale))
    };
    let m = f64::from(NORM_RANGE);
    let (mean_others, factor) = match n_maxima {
        0 => (None, 1.0),
        1 => (None, m * m),
        n => {
            let mean = match (include_global_max, first_global) {
                (false, Some(g)) => (sum - g) / (n - 1) as f64,
                _ => sum / n as f64,
            };
            (Some(mean), (m - mean) * (m - mean))
        }
    };
    let scale = (f64::from(NORM_RANGE) / f64::from(range) * factor) as f32;
    map.mapv_inplace(|v| (v - lo) * scale);
    NormStats {
        n_maxima,
        mean_others,
        factor,
        min_in,
        max_in,
    }
}

/// Itti & Koch 2001 iterative normalisation (spec §1.5, "Iterative alternative"): stretch to
/// `[0, M]`, then `X ← max(0, X + X∗DoG − C_inh)` `n` times.
fn iterative(map: &mut Plane, n_iterations: u32, min_in: f32, max_in: f32) {
    let (lo, hi) = (min_in.max(0.0), max_in.max(0.0));
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
        map.fill(0.0);
        return;
    }
    let range = hi - lo;
    map.mapv_inplace(|v| (v.max(0.0) - lo) / range * NORM_RANGE);
    let (h, w) = map.dim();
    let size = h.max(w) as f64;
    let cap = (h.min(w) / 2).saturating_sub(1);
    let ex = gaussian_taps(0.02 * size, 0.5, cap);
    let inh = gaussian_taps(0.25 * size, 1.5, cap);
    for _ in 0..n_iterations {
        let e = separable_preserve_energy(map.view(), &ex);
        let i = separable_preserve_energy(map.view(), &inh);
        let global = 0.02 * max_of(map.view());
        ndarray::Zip::from(&mut *map)
            .and(&e)
            .and(&i)
            .for_each(|x, &e, &i| *x = (*x + e - i - global).max(0.0));
    }
}

/// A 1-D Gaussian with peak `c/(σ√(2π))`, truncated where it drops below 1 % of the peak and
/// at half-width `cap`.
fn gaussian_taps(sigma: f64, c: f64, cap: usize) -> Vec<f32> {
    let sigma = sigma.max(1e-6);
    let peak = c / (sigma * (2.0 * std::f64::consts::PI).sqrt());
    let mut half = 0usize;
    while half < cap {
        let d = (half + 1) as f64;
        if (-(d * d) / (2.0 * sigma * sigma)).exp() < 0.01 {
            break;
        }
        half += 1;
    }
    (0..=2 * half)
        .map(|k| {
            let d = k as f64 - half as f64;
            (peak * (-(d * d) / (2.0 * sigma * sigma)).exp()) as f32
        })
        .collect()
}

/// Separable correlation with `taps` in x and y; near the border the taps that fall outside
/// are dropped and the rest rescaled to the full kernel sum (STB `sepConv2PreserveEnergy`).
fn separable_preserve_energy(src: ArrayView2<'_, f32>, taps: &[f32]) -> Plane {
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
    let mut tmp = Array2::<f32>::zeros((h, w));
    for y in 0..h {
        for x in 0..w {
            tmp[[y, x]] = pass(&|j| src[[y, j]], w, x);
        }
    }
    let mut out = Array2::<f32>::zeros((h, w));
    for y in 0..h {
        for x in 0..w {
            out[[y, x]] = pass(&|j| tmp[[j, x]], h, y);
        }
    }
    out
}

/// Minimum and maximum of a map (`(0, 0)` for an empty one); NaN values are skipped.
///
/// The defining order is eight lanes ([`min_max_lanes8`]); it only matters for the sign of a
/// zero extremum (equal non-zero floats are the same bits, NaN is skipped in any order), so
/// a contiguous map is first scanned with 32 lanes (four independent vector chains, AVX2
/// when available) and only a zero extremum is recomputed in the defining order.
pub(crate) fn min_max(map: ArrayView2<'_, f32>) -> (f32, f32) {
    if let Some(s) = map.as_slice() {
        let (lo, hi) = rocktrack_core::simd::dispatch_avx2(WideMinMax(s));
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

impl rocktrack_core::simd::Avx2Kernel for WideMinMax<'_> {
    type Output = (f32, f32);

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: rocktrack_core::simd::pulp::x86::V3) -> (f32, f32) {
        use core::arch::x86_64::__m256;
        use rocktrack_core::simd::pulp::cast;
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

/// [`min_max`] in its defining order: eight lanes of `f32::min`/`max`, the tail in lane 0,
/// lanes folded in order.
fn min_max_lanes8(map: ArrayView2<'_, f32>) -> (f32, f32) {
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

fn max_of(map: ArrayView2<'_, f32>) -> f32 {
    map.iter().fold(0.0f32, |m, &v| m.max(v))
}

#[cfg(test)]
mod tests {
    use super::*;

    const ITTI: Normalization = Normalization::Itti1998 {
        include_global_max: false,
    };

    #[test]
    fn flat_map_becomes_zero() {
        let (out, stats) = normalize(Plane::from_elem((4, 4), 3.0).view(), &ITTI);
        assert!(out.iter().all(|v| *v == 0.0));
        assert_eq!(stats.n_maxima, 0);
    }

    #[test]
    fn single_peak_is_multiplied_by_m_squared() {
        let mut m = Plane::zeros((5, 5));
        m[[2, 2]] = 4.0;
        let (out, stats) = normalize(m.view(), &ITTI);
        assert_eq!(stats.n_maxima, 1);
        assert_eq!(stats.factor, 100.0);
        assert_eq!(out[[2, 2]], 1000.0);
    }

    #[test]
    fn other_maxima_mean_excludes_the_global_maximum() {
        // Peaks 10 (global) and 5 after stretching: m̄ = 5 excluding, 7.5 including.
        let mut m = Plane::zeros((5, 7));
        m[[2, 1]] = 2.0;
        m[[2, 5]] = 1.0;
        let (_, ex) = normalize(m.view(), &ITTI);
        assert_eq!(
            (ex.n_maxima, ex.mean_others, ex.factor),
            (2, Some(5.0), 25.0)
        );
        let inc = Normalization::Itti1998 {
            include_global_max: true,
        };
        let (_, inc) = normalize(m.view(), &inc);
        assert_eq!((inc.mean_others, inc.factor), (Some(7.5), 6.25));
    }

    #[test]
    fn border_global_maximum_is_not_excluded() {
        // The global maximum sits on the border: both detected maxima enter the mean.
        let mut m = Plane::zeros((5, 7));
        m[[0, 0]] = 10.0;
        m[[2, 2]] = 4.0;
        m[[2, 5]] = 6.0;
        let (_, s) = normalize(m.view(), &ITTI);
        assert_eq!(s.n_maxima, 2);
        assert_eq!(s.mean_others, Some(5.0));
    }

    #[test]
    fn iterative_and_divide_stay_finite_and_non_negative() {
        let m = Plane::from_shape_fn((12, 16), |(y, x)| ((x * 7 + y * 3) % 11) as f32 - 2.0);
        for method in [
            Normalization::Iterative { n_iterations: 3 },
            Normalization::DivideByMax,
        ] {
            let (out, _) = normalize(m.view(), &method);
            assert!(out.iter().all(|v| v.is_finite() && *v >= 0.0), "{method:?}");
            assert!(out.iter().any(|v| *v > 0.0), "{method:?}");
        }
    }

    /// The former `min_max` (NaN-ignoring `f32::min`/`max` lanes), for bit-exact comparison.
    fn min_max_reference(map: ArrayView2<'_, f32>) -> (f32, f32) {
        let mut lo = [f32::INFINITY; 8];
        let mut hi = [f32::NEG_INFINITY; 8];
        let v: Vec<f32> = map.iter().copied().collect();
        let mut chunks = v.chunks_exact(8);
        for c in &mut chunks {
            for k in 0..8 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        for &x in chunks.remainder() {
            lo[0] = lo[0].min(x);
            hi[0] = hi[0].max(x);
        }
        let lo = lo.iter().fold(f32::INFINITY, |a, &b| a.min(b));
        let hi = hi.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
        if lo > hi { (0.0, 0.0) } else { (lo, hi) }
    }

    /// Pseudo-random maps with plateaus (values on a coarse grid), of shape `(h, w)`.
    fn plateau_map(h: usize, w: usize, seed: u64, levels: u64, offset: f32) -> Plane {
        let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        Plane::from_shape_fn((h, w), |_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % levels) as f32 * 0.75 + offset
        })
    }

    fn bits(p: &Plane) -> Vec<u32> {
        p.iter().map(|v| v.to_bits()).collect()
    }

    fn assert_itti_matches_reference(m: &Plane) {
        for include_global_max in [false, true] {
            let method = Normalization::Itti1998 { include_global_max };
            let (fast, fast_stats) = normalize(m.view(), &method);
            let mut slow = m.clone();
            let (lo, hi) = min_max_reference(m.view());
            let slow_stats = itti1998_reference(&mut slow, include_global_max, lo, hi);
            assert_eq!(
                bits(&fast),
                bits(&slow),
                "{:?} {include_global_max}",
                m.dim()
            );
            assert_eq!(fast_stats.n_maxima, slow_stats.n_maxima);
            assert_eq!(
                fast_stats.mean_others.map(f64::to_bits),
                slow_stats.mean_others.map(f64::to_bits)
            );
            assert_eq!(fast_stats.factor.to_bits(), slow_stats.factor.to_bits());
            assert_eq!(fast_stats.min_in.to_bits(), slow_stats.min_in.to_bits());
            assert_eq!(fast_stats.max_in.to_bits(), slow_stats.max_in.to_bits());
        }
    }

    #[test]
    fn local_maxima_paths_agree() {
        use rocktrack_core::simd::{dispatch_avx2, dispatch_portable};
        for (k, &(h, w)) in [
            (3, 3),
            (3, 10),
            (5, 17),
            (13, 27),
            (30, 40),
            (7, 18),
            (9, 11),
            // Interior widths for the groups of sixteen: exactly one, one and a group of
            // eight, two and a tail, several with both; even and odd interior row counts.
            (4, 18),
            (6, 26),
            (3, 26),
            (8, 35),
            (5, 42),
            (11, 57),
            (12, 162),
        ]
        .iter()
        .enumerate()
        {
            for (levels, offset) in [(3, 0.0), (40, 0.5), (1000, 2.0)] {
                let mut m = plateau_map(h, w, k as u64 + 3, levels, offset);
                let (lo, hi) = min_max_reference(m.view());
                // The maximum reached again inside, in the tail columns too.
                m[[h / 2, w / 2]] = hi;
                m[[h - 2, w - 2]] = hi;
                // NaN neighbours (a NaN `l` must fail `v ≥ max(v0, l)`) and a NaN pixel.
                let mut with_nan = m.clone();
                with_nan[[h / 2, w / 2 - 1]] = f32::NAN;
                with_nan[[h - 2, w - 3]] = f32::NAN;
                with_nan[[1, w - 2]] = f32::NAN;
                with_nan[[h - 2, 1]] = f32::NAN;
                for m in [&m, &with_nan] {
                    let d = m.as_slice().expect("standard layout");
                    for v0 in [lo, (lo + hi) / 2.0, hi, f32::INFINITY] {
                        let kernel = || LocalMaxima {
                            d,
                            w,
                            v0,
                            lo,
                            hi,
                            scale: NORM_RANGE / (hi - lo),
                        };
                        let (n_p, sum_p, first_p) = dispatch_portable(kernel());
                        // AVX2, and AVX-512 where the CPU has it.
                        for (n_a, sum_a, first_a) in
                            [dispatch_avx2(kernel()), local_maxima(kernel())]
                        {
                            assert_eq!((n_a, first_a), (n_p, first_p), "{h}x{w} v0 {v0}");
                            assert_eq!(sum_a.to_bits(), sum_p.to_bits(), "{h}x{w} v0 {v0}");
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn fast_itti_matches_the_plain_definition() {
        let shapes = [
            (1, 1),
            (1, 9),
            (9, 1),
            (2, 2),
            (3, 3),
            (3, 10),
            (5, 17),
            (30, 40),
            (24, 32),
            (60, 80),
            (13, 27),
            // Interior widths below, at and just past one group of eight.
            (4, 9),
            (6, 11),
            (5, 12),
            (7, 18),
            (3, 4),
        ];
        for (k, &(h, w)) in shapes.iter().enumerate() {
            for (levels, offset) in [(3, 0.0), (40, 0.5), (1000, -2.0), (7, -1.0e-3)] {
                assert_itti_matches_reference(&plateau_map(h, w, k as u64 + 1, levels, offset));
            }
            assert_itti_matches_reference(&Plane::from_elem((h, w), 4.0));
            // Every interior pixel a maximum but one (full groups of eight set bits).
            let mut m = Plane::from_elem((h, w), 4.0);
            m[[h - 1, w - 1]] = 1.0;
            assert_itti_matches_reference(&m);
            assert_itti_matches_reference(&Plane::zeros((h, w)));
            // Global maximum first reached on the border, then again inside.
            let mut m = plateau_map(h, w, 99, 5, 0.0);
            m[[0, w - 1]] = 50.0;
            if h >= 3 && w >= 3 {
                m[[h / 2, w / 2]] = 50.0;
                m[[h - 2, 1]] = 50.0;
            }
            assert_itti_matches_reference(&m);
            // Only inside, twice.
            if h >= 3 && w >= 3 {
                let mut m = plateau_map(h, w, 7, 5, 0.0);
                m[[1, w - 2]] = 60.0;
                m[[h - 2, 1]] = 60.0;
                assert_itti_matches_reference(&m);
            }
        }
        // A non-standard layout.
        let m = plateau_map(17, 11, 5, 9, 0.0);
        let t = m.t().to_owned();
        let (fast, _) = normalize(m.t(), &ITTI);
        let mut slow = t.clone();
        let (lo, hi) = min_max_reference(t.view());
        itti1998_reference(&mut slow, false, lo, hi);
        assert_eq!(bits(&fast), bits(&slow));
    }

    #[test]
    fn normalize_add_is_normalize_then_add() {
        let methods = [
            ITTI,
            Normalization::Itti1998 {
                include_global_max: true,
            },
            Normalization::Iterative { n_iterations: 2 },
            Normalization::DivideByMax,
        ];
        let mut maps = vec![
            plateau_map(30, 40, 3, 40, 0.5),
            plateau_map(13, 27, 4, 1000, -2.0),
            plateau_map(1, 9, 5, 7, 0.0),
            plateau_map(9, 1, 6, 7, 0.0),
            Plane::from_elem((5, 6), 2.0),
            Plane::zeros((1, 1)),
        ];
        let mut single = Plane::zeros((5, 5));
        single[[2, 2]] = 4.0;
        maps.push(single);
        for m in &maps {
            for method in &methods {
                // Accumulators with −0.0, +0.0 and ordinary sums.
                let mut acc0 = plateau_map(m.dim().0, m.dim().1, 9, 5, -1.0);
                acc0.iter_mut().step_by(3).for_each(|a| *a = -0.0);
                let mut want_acc = acc0.clone();
                let mut want = m.clone();
                let want_stats = normalize_in_place(&mut want, method);
                want_acc += &want;
                let mut got_acc = acc0.clone();
                let mut scratch = m.clone();
                let got_stats = normalize_add(&mut scratch, method, &mut got_acc);
                assert_eq!(bits(&got_acc), bits(&want_acc), "{:?} {method:?}", m.dim());
                assert_eq!(got_stats, want_stats);
                // A non-standard accumulator takes the plain path.
                let mut t_acc = acc0.t().to_owned().reversed_axes();
                let mut scratch = m.clone();
                normalize_add(&mut scratch, method, &mut t_acc);
                assert_eq!(bits(&t_acc), bits(&want_acc));
            }
        }
    }

    #[test]
    fn min_max_matches_the_nan_ignoring_definition() {
        let cases: Vec<Vec<f32>> = vec![
            vec![0.0, -0.0, 0.0, -0.0, 1.0, -0.0, 0.0, 0.0, -0.0],
            vec![-0.0; 11],
            vec![
                0.0,
                -0.0,
                f32::NAN,
                3.0,
                -0.0,
                0.0,
                0.0,
                -0.0,
                0.0,
                f32::NAN,
            ],
            vec![f32::NAN; 3],
            vec![
                f32::NAN,
                2.0,
                -1.0,
                f32::INFINITY,
                0.5,
                -0.0,
                0.0,
                7.0,
                1.0,
                -5.0,
                0.0,
            ],
            vec![3.0],
            // Long enough for the 32-lane scan: a zero minimum (both signs) and a
            // non-zero one.
            (0..77)
                .map(|i| if i % 5 == 0 { -0.0 } else { (i % 7) as f32 })
                .collect(),
            (0..77).map(|i| ((i * 13) % 17) as f32 - 3.5).collect(),
            (0..70).map(|i| -((i % 4) as f32)).collect(),
        ];
        for c in cases {
            for w in [1, c.len()] {
                let m = Plane::from_shape_vec((c.len() / w, w), c[..c.len() / w * w].to_vec())
                    .expect("shape");
                let (a, b) = min_max(m.view());
                let (ra, rb) = min_max_reference(m.view());
                assert_eq!(
                    (a.to_bits(), b.to_bits()),
                    (ra.to_bits(), rb.to_bits()),
                    "{c:?}"
                );
            }
        }
        let p = plateau_map(23, 19, 3, 50, -3.0);
        let (a, b) = min_max(p.view());
        assert_eq!((a, b), min_max_reference(p.view()));
        let (a, b) = min_max(p.t());
        assert_eq!((a, b), min_max_reference(p.t()));
    }

    #[test]
    fn wide_min_max_paths_agree() {
        use rocktrack_core::simd::{dispatch_avx2, dispatch_portable};
        for len in [0, 1, 7, 31, 32, 33, 64, 100, 131] {
            let base: Vec<f32> = (0..len).map(|i| ((i * 37) % 23) as f32 - 11.5).collect();
            let mut cases = vec![base.clone()];
            // NaN first, last and in every vector lane position; infinities; all NaN.
            let mut v = base.clone();
            for i in (0..len).step_by(5) {
                v[i] = f32::NAN;
            }
            if let Some(x) = v.last_mut() {
                *x = f32::NAN;
            }
            cases.push(v);
            let mut v = base.clone();
            if len > 2 {
                v[len / 2] = f32::INFINITY;
                v[len / 3] = f32::NEG_INFINITY;
            }
            cases.push(v);
            cases.push(vec![f32::NAN; len]);
            // The extremes only in the tail after the 32-lane blocks.
            let mut v = vec![1.0; len];
            if let Some(x) = v.last_mut() {
                *x = 9.0;
            }
            if len > 1 {
                v[len - 2] = -9.0;
            }
            cases.push(v);
            for c in &cases {
                let (a, b) = dispatch_avx2(WideMinMax(c));
                let (pa, pb) = dispatch_portable(WideMinMax(c));
                assert_eq!(
                    (a.to_bits(), b.to_bits()),
                    (pa.to_bits(), pb.to_bits()),
                    "{c:?}"
                );
            }
        }
    }

    #[test]
    fn raw_threshold_is_the_first_passing_value() {
        let (lo, hi) = (0.3f32, 7.9f32);
        let scale = NORM_RANGE / (hi - lo);
        let pass = |v: f32| (v - lo) * scale >= 1.0;
        let t = raw_threshold(lo, hi, f32::NAN, pass);
        assert!(pass(t));
        assert!(!pass(f32::from_bits(t.to_bits() - 1)));
        assert_eq!(raw_threshold(0.0, 1.0, 0.5, |_| true), 0.0);
        assert_eq!(raw_threshold(0.0, 1.0, 0.5, |_| false), f32::INFINITY);
        assert_eq!(raw_threshold(-0.0, 1.0, 0.3, |v| v >= 0.5), 0.5);
        // Any guess (exact, a few ulps either side, far off, outside the range, not a number)
        // gives the result of the plain bisection.
        let mut state = 0x853c_49e6_748f_ea9bu64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % 1_000_000) as f32 / 1000.0
        };
        for _ in 0..300 {
            let (a, b) = (next(), next());
            let (lo, hi) = if a < b { (a, b) } else { (b, a + 1.0) };
            let scale = NORM_RANGE / (hi - lo);
            let pass = |v: f32| (v - lo) * scale >= 1.0;
            let want = raw_threshold(lo, hi, f32::NAN, pass);
            let near = lo + 1.0 / scale;
            let ulps = |k: i32| f32::from_bits(near.to_bits().wrapping_add_signed(k));
            for guess in [
                near,
                ulps(1),
                ulps(-1),
                ulps(3),
                ulps(-5),
                ulps(40),
                ulps(-1000),
                want,
                lo,
                hi,
                (lo + hi) / 2.0,
                -1.0,
                hi + 5.0,
                f32::INFINITY,
            ] {
                assert_eq!(
                    raw_threshold(lo, hi, guess, pass).to_bits(),
                    want.to_bits(),
                    "{lo} {hi} {guess}"
                );
            }
        }
    }

    #[test]
    fn border_before_equals_matches_its_definition() {
        for (h, w) in [(3, 3), (4, 9), (7, 5), (6, 12)] {
            let m = plateau_map(h, w, 11, 4, 0.0);
            let d = m.as_slice().expect("standard layout");
            for hi in [0.0, 0.75, 1.5, 2.25, 9.0] {
                for gy in 1..h - 1 {
                    for gx in 1..w - 1 {
                        let want = m.row(0).iter().any(|&v| v == hi)
                            || (1..gy).any(|y| m[[y, 0]] == hi || m[[y, w - 1]] == hi)
                            || m[[gy, 0]] == hi;
                        let got = border_before_equals(d, w, gy * w + gx, hi);
                        assert_eq!(got, want, "{h}x{w} ({gy}, {gx}) {hi}");
                    }
                }
            }
        }
    }
}
