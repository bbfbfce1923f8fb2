//! The local-maxima scan of the saliency model's N(·) (spec §1.5; Itti, Koch & Niebur 1998):
//! the count and the sum of the stretched values of the interior local maxima of a map, in
//! eight `f32` lanes, with an explicit AVX2 kernel beside the portable loop (same bits).

/// Runs `kernel` through [`crate::simd::dispatch_avx2`].
pub fn local_maxima(kernel: LocalMaxima<'_>) -> (usize, f64, Option<usize>) {
    crate::simd::dispatch_avx2(kernel)
}

/// The local maxima of the interior of a standard-layout map `d` of width `w` (pixels ≥ their
/// four neighbours and ≥ `v0`): their number, the f64 sum of their stretched values
/// `(v − lo)·scale`, and the raster index of the first one equal to `hi`.
///
/// The plain definition (`rocktrack_saliency`'s `itti1998_reference`) sums the stretched
/// maxima of each row in
/// eight f32 lanes (interior index mod 8, the tail in lane 0) and adds the lanes in f64.
/// Adding the zeros of non-maxima changes nothing (the lane sums are ≥ `+0`), so the portable
/// loop flags the maxima in one vectorised pass and visits only the flagged ones, while the
/// AVX2 loop adds every pixel's stretched value or `+0` to its lane of one `f32x8`, in the
/// same order and without branches (maxima are a few percent of the pixels, too many to visit
/// one by one cheaply).
///
/// `d` holds `h ≥ 3` rows of `w ≥ 3` samples (a NaN neighbour fails the comparisons);
/// `lo ≤ hi` are the map's extrema and `v0` the smallest raw value
/// that passes N(·)'s `M/10` test.
#[derive(Clone, Copy)]
pub struct LocalMaxima<'a> {
    /// The map, row-major.
    pub d: &'a [f32],
    /// Its width.
    pub w: usize,
    /// Maxima must be at least this.
    pub v0: f32,
    /// The stretch `(v − lo)·scale`.
    pub lo: f32,
    /// The value whose first maximum's raster index is returned.
    pub hi: f32,
    /// The stretch factor.
    pub scale: f32,
}

impl crate::simd::Avx2Kernel for LocalMaxima<'_> {
    type Output = (usize, f64, Option<usize>);

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: crate::simd::pulp::x86::V3) -> (usize, f64, Option<usize>) {
        use crate::simd::pulp::cast;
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
        {
            let len = (h - 2) * w - 2;
            let mut flags = vec![0u8; len];
            let flags = &mut flags[..];
            crate::simd::dispatch(FlagMaxima { d, w, v0, flags });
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
        }
        (n_maxima, sum, first_hi)
    }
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
    simd: crate::simd::pulp::x86::V3,
    v0: core::arch::x86_64::__m256,
    lo: core::arch::x86_64::__m256,
    scale: core::arch::x86_64::__m256,
}

/// What [`Avx2Groups::step`] accumulates: the row's eight lane sums and lane maxima (it holds
/// `hi` iff some pixel of the row's groups is `hi`), and the per-lane maxima counts of all
/// rows (the order of integer sums is free).
#[cfg(target_arch = "x86_64")]
struct Avx2Acc {
    simd: crate::simd::pulp::x86::V3,
    lanes: core::arch::x86_64::__m256,
    row_max: core::arch::x86_64::__m256,
    count: core::arch::x86_64::__m256i,
}

#[cfg(target_arch = "x86_64")]
impl Avx2Acc {
    #[inline(always)]
    fn new(simd: crate::simd::pulp::x86::V3) -> Self {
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
        use crate::simd::pulp::cast;
        let simd = self.simd;
        let eq = simd.cmp_eq_f32x8(cast(self.row_max), simd.splat_f32x8(hi));
        simd.avx._mm256_movemask_ps(cast(eq)) != 0
    }
}

#[cfg(target_arch = "x86_64")]
impl Avx2Groups {
    #[inline(always)]
    fn new(simd: crate::simd::pulp::x86::V3, v0: f32, lo: f32, scale: f32) -> Self {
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
        use crate::simd::pulp::cast;
        use core::arch::x86_64::{__m256, _CMP_GE_OQ};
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
        use crate::simd::pulp::cast;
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
        use crate::simd::pulp::cast;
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
        use crate::simd::pulp::cast;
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

/// `flags[p − (w + 1)] = 1` where pixel `p` (raster index in the standard-layout map `d`
/// of width `w`, `w + 1 ≤ p < (h − 1)·w − 1`) is ≥ its four neighbours and ≥ `v0`, else 0.
/// The flags of the border columns inside that range compare with pixels of the adjacent
/// rows and are meaningless; the scan never reads them.
struct FlagMaxima<'a> {
    d: &'a [f32],
    w: usize,
    v0: f32,
    flags: &'a mut [u8],
}

impl crate::simd::Kernel for FlagMaxima<'_> {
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

/// The raw threshold of a scan ([`LocalMaxima::v0`]): the smallest `v` in `[lo, hi]` with `pass(v)` (`∞` if none), for a `pass` that is
/// monotone on `[lo, hi]`, `hi ≥ lo ≥ 0` finite: binary search over the bit patterns, which
/// order non-negative floats. Then `v ≥ result ⇔ pass(v)` for every `v` in `[lo, hi]`.
///
/// `guess` (any float) only narrows the search: the bracket is first shrunk around it with
/// steps of 1, 2, 4, … patterns, so a guess a few ulps off takes a handful of `pass` calls
/// instead of some thirty. The smallest passing pattern is unique, so the result does not
/// depend on the guess.
pub fn smallest_passing(lo: f32, hi: f32, guess: f32, pass: impl Fn(f32) -> bool) -> f32 {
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

#[cfg(test)]
mod tests;
