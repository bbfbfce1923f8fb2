//! Private REDUCE primitives tuned for the saliency hot path: one REDUCE step under either
//! size rule, and a fused REDUCE of planes whose rows are produced on demand.
//!
//! Each reproduces OpenCV `pyrDown` to float32 rounding (spec §1.2); the parity tests against
//! `rocktrack-pyramid` live below and in the test suite.

use ndarray::{Array2, ArrayView2};
use rocktrack_core::Plane;

use crate::params::PyramidSize;

/// Reflect-101 index (`… 2 1 | 0 1 2 … n−1 | n−2 …`), repeated as often as needed; a
/// 1-pixel axis reflects onto itself.
#[inline]
pub(crate) fn reflect101(i: isize, n: usize) -> usize {
    let ni = n as isize;
    // One reflection covers every kernel tap on an axis longer than the radius: no division.
    if (0..ni).contains(&i) {
        return i as usize;
    }
    if n > 1 && i < 0 && -i < ni {
        return (-i) as usize;
    }
    if n > 1 && i >= ni && i < 2 * ni - 1 {
        return (2 * ni - 2 - i) as usize;
    }
    if n == 1 {
        return 0;
    }
    let period = 2 * (n as isize - 1);
    let m = i.rem_euclid(period);
    if m >= n as isize {
        (period - m) as usize
    } else {
        m as usize
    }
}

/// One REDUCE step with the size rule `rule`: `rocktrack_pyramid::pyr_down` (OpenCV
/// `pyrDown`) for `⌈n/2⌉`, `rocktrack_pyramid::reduce` with the same kernel for `⌊n/2⌋`.
pub(crate) fn reduce_step(src: ArrayView2<'_, f32>, rule: PyramidSize) -> Plane {
    match rule {
        PyramidSize::Ceil => rocktrack_pyramid::pyr_down(src),
        PyramidSize::Floor => rocktrack_pyramid::reduce(
            src,
            &rocktrack_pyramid::Kernel1d::binomial5(),
            rocktrack_pyramid::SizeRule::Floor,
        ),
    }
}

/// REDUCE of `N` planes of shape `(h, w)` whose rows are produced on demand by
/// `fill(y, rows)`: each source row is produced once (a 5-row cache), so level-0 planes that
/// are only needed for their reduction are never stored whole.
///
/// With AVX-512, when `fill` offers [`RowFill::fill_pair`], the output rows away from the
/// top and bottom borders are made two at a time from four new source rows, which go
/// straight from the producer's registers into the vertical passes; see [`PairRows`].
/// (With AVX2 the pair step spills its 16 registers and is slower than the row-by-row
/// passes, so it is not used there.) Either way gives the same results.
#[inline(always)]
pub(crate) fn pyr_down_fused<const N: usize>(
    h: usize,
    w: usize,
    fill: impl RowFill<N>,
) -> [Plane; N] {
    let pairs = rocktrack_core::simd::simd_level() >= rocktrack_core::simd::SimdLevel::Avx512;
    pyr_down_fused_in::<16, N>(h, w, fill, pairs)
}

/// [`pyr_down_fused`], with pair steps in groups of `L` (even, ≥ 2) columns if `pairs`.
#[inline(always)]
fn pyr_down_fused_in<const L: usize, const N: usize>(
    h: usize,
    w: usize,
    mut fill: impl RowFill<N>,
    pairs: bool,
) -> [Plane; N] {
    let (oh, ow) = (h.div_ceil(2), w.div_ceil(2));
    let mut fused = FusedReduce::<N>::new(h, w);
    let mut outs: [Vec<f32>; N] = std::array::from_fn(|_| Vec::with_capacity(oh * ow));
    // Rows are appended as they are produced: no zero-fill of the planes.
    let mut i = 0;
    if pairs && fill.has_pairs() && h >= 7 {
        // Output row 0 (reflected at the top) through the cache, which leaves rows 0 ..= 2
        // there for the pairs; then pairs of output rows while their window
        // `2i − 2 ..= 2i + 4` lies inside the plane.
        fused.row(0, outs.each_mut(), &mut fill);
        let simd = fused.simd;
        let call = PairCall::<L, N, _> {
            h,
            w,
            outs: &mut outs,
            fill: &mut fill,
            fused: &mut fused,
        };
        #[cfg(target_arch = "x86_64")]
        {
            i = match simd.token() {
                // Compiled once, for AVX-512, rather than inlined into every SIMD copy of
                // the caller: the never-taken copies made the AVX2 row-by-row path slower.
                Some(v4) => v4.vectorize(call),
                None => call.portable(),
            };
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = simd;
            i = call.portable();
        }
    }
    for i in i..oh {
        fused.row(i, outs.each_mut(), &mut fill);
    }
    outs.map(|o| {
        // Invariant: exactly `oh · ow` samples were appended.
        Array2::from_shape_vec((oh, ow), o).expect("oh x ow samples")
    })
}

/// The pair steps of [`pyr_down_fused`] with groups of `L` columns, after output row 0;
/// returns the first output row they leave.
#[inline(always)]
fn pair_steps<const L: usize, const N: usize>(
    h: usize,
    w: usize,
    outs: &mut [Vec<f32>; N],
    fill: &mut impl RowFill<N>,
    fused: &mut FusedReduce<N>,
) -> usize {
    let mut pairs = PairState::<L, N>::new(w);
    pairs.load([0, 1, 2].map(|r| fused.cached_row(r)));
    let mut i = 1;
    while 2 * i + 4 < h {
        pairs.step(2 * i + 1, outs.each_mut(), fill, fused);
        i += 2;
    }
    i
}

/// [`pair_steps`] as a function for `pulp::x86::V4::vectorize`.
struct PairCall<'a, const L: usize, const N: usize, F> {
    h: usize,
    w: usize,
    outs: &'a mut [Vec<f32>; N],
    fill: &'a mut F,
    fused: &'a mut FusedReduce<N>,
}

impl<const L: usize, const N: usize, F: RowFill<N>> rocktrack_core::simd::pulp::NullaryFnOnce
    for PairCall<'_, L, N, F>
{
    type Output = usize;

    #[inline(always)]
    fn call(self) -> usize {
        pair_steps::<L, N>(self.h, self.w, self.outs, self.fill, self.fused)
    }
}

impl<const L: usize, const N: usize, F: RowFill<N>> PairCall<'_, L, N, F> {
    /// [`pair_steps`] without AVX-512 (only the tests run it: [`pyr_down_fused`] makes
    /// pairs with AVX-512 only).
    #[inline(never)]
    fn portable(self) -> usize {
        use rocktrack_core::simd::pulp::NullaryFnOnce;
        self.call()
    }
}

/// Produces source row `y` of `N` planes on demand (for [`pyr_down_fused`]).
///
/// A trait rather than only closures so that hot producers can mark `fill`
/// `#[inline(always)]` and be compiled into the AVX2 copy of their caller
/// (`rocktrack_core::simd`); closures implement it too.
pub(crate) trait RowFill<const N: usize> {
    /// Writes source row `y` of every plane into `out` (each `w` samples).
    fn fill(&mut self, y: usize, out: [&mut [f32]; N]);

    /// Whether [`fill_pair`](Self::fill_pair) is implemented.
    fn has_pairs(&self) -> bool {
        false
    }

    /// Produces source rows `y ..= y + 3` through [`PairRows::run`].
    fn fill_pair<const L: usize>(&mut self, y: usize, rows: PairRows<'_, L, N>) {
        let _ = (y, rows);
        unreachable!("fill_pair without has_pairs");
    }
}

impl<const N: usize, F: FnMut(usize, [&mut [f32]; N])> RowFill<N> for F {
    fn fill(&mut self, y: usize, out: [&mut [f32]; N]) {
        self(y, out)
    }
}

/// The rows [`PairState`] keeps for `L` columns of `N` planes, by role: the cached rows
/// `a b m` of the next pair ([`A`], [`B`], [`M`]) and the vertical passes of the last pair
/// ([`V0`], [`V1`]), these with the even columns first (the split the horizontal pass
/// needs, one permutation of a vector here). Aligned to a cache line, so that no vector
/// access straddles two.
#[derive(Clone, Copy)]
#[repr(C, align(64))]
struct Group<const L: usize, const N: usize>([[[f32; L]; N]; 5]);

/// Roles in a [`Group`].
const A: usize = 0;
const B: usize = 1;
const M: usize = 2;
const V0: usize = 3;
const V1: usize = 4;

/// The state of the pair steps of [`pyr_down_fused`], column group by column group: the
/// rows of a group lie together, so the step loop walks one array (the rows of the plain
/// cache are two dozen separate arrays, more pointers than registers).
struct PairState<const L: usize, const N: usize> {
    /// Groups of `L` columns, then the last `w mod L` columns one by one.
    head: Vec<Group<L, N>>,
    tail: Vec<Group<1, N>>,
    even: Vec<f32>,
    odd: Vec<f32>,
    simd: Avx512,
}

impl<const L: usize, const N: usize> PairState<L, N> {
    fn new(w: usize) -> Self {
        Self {
            head: vec![Group([[[0.0; L]; N]; 5]); w / L],
            tail: vec![Group([[[0.0; 1]; N]; 5]); w % L],
            even: Vec::with_capacity(w.div_ceil(2) + 2 + BLOCK),
            odd: Vec::with_capacity(w.div_ceil(2) + 1),
            simd: Avx512::detect(),
        }
    }

    /// Stores rows `a b m` (`[a, b, m][k][channel]`, `w` samples each).
    fn load(&mut self, rows: [[&[f32]; N]; 3]) {
        let split = self.head.len() * L;
        for (role, planes) in [A, B, M].into_iter().zip(rows) {
            for (ch, row) in planes.into_iter().enumerate() {
                let (head, tail) = row.split_at(split);
                for (g, x) in self.head.iter_mut().zip(head.as_chunks::<L>().0) {
                    g.0[role][ch] = *x;
                }
                for (g, &x) in self.tail.iter_mut().zip(tail) {
                    g.0[role][ch] = [x];
                }
            }
        }
    }

    /// Appends output rows `i` and `i + 1` (`y = 2i + 1`) of every plane to `out` through
    /// [`RowFill::fill_pair`]; leaves the source rows `y + 1 ..= y + 3` as `a b m`, and
    /// forgets the rows of `fused`'s cache, which are now stale.
    #[inline(always)]
    fn step(
        &mut self,
        y: usize,
        out: [&mut Vec<f32>; N],
        fill: &mut impl RowFill<N>,
        fused: &mut FusedReduce<N>,
    ) {
        fill.fill_pair(
            y,
            PairRows {
                head: &mut self.head,
                tail: &mut self.tail,
            },
        );
        fused.cached = [usize::MAX; 5];
        for (ch, orow) in out.into_iter().enumerate() {
            for role in [V0, V1] {
                self.hpass(role, ch, orow);
            }
        }
    }

    /// [`hpass_even`] of the row `role` (a vertical pass, its groups split into even and
    /// odd columns, see [`split_even_odd`]) of plane `ch`, appended to `out`.
    #[inline(always)]
    fn hpass(&mut self, role: usize, ch: usize, out: &mut Vec<f32>) {
        assert!(role < 5 && ch < N, "role and plane");
        if self.hpass_groups(role, ch, out) {
            return;
        }
        let (even, odd) = (&mut self.even, &mut self.odd);
        let split = self.head.len() * L;
        let w = split + self.tail.len();
        let ow = w.div_ceil(2);
        resize_padded(even, odd, ow);
        let half = L / 2;
        let pairs = even[1..]
            .chunks_exact_mut(half)
            .zip(odd[1..].chunks_exact_mut(half));
        for ((e, o), g) in pairs.zip(&self.head) {
            let (ge, go) = g.0[role][ch].split_at(half);
            e.copy_from_slice(ge);
            o.copy_from_slice(go);
        }
        let k0 = 1 + split / 2;
        for ((e, o), pair) in even[k0..]
            .iter_mut()
            .zip(&mut odd[k0..])
            .zip(self.tail.chunks_exact(2))
        {
            *e = pair[0].0[role][ch][0];
            *o = pair[1].0[role][ch][0];
        }
        let (head, tail) = (&self.head, &self.tail);
        let col = |x: usize| match x.checked_sub(split) {
            None => {
                let c = x % L;
                head[x / L].0[role][ch][c / 2 + c % 2 * half]
            }
            Some(t) => tail[t].0[role][ch][0],
        };
        hpass_padded(w, col, out, even, odd, self.simd);
    }
}

impl<const L: usize, const N: usize> PairState<L, N> {
    /// [`hpass`](Self::hpass) with explicit AVX-512 straight from groups of 16 columns,
    /// without the split copy: each pair of groups gives a vector of `E` and one of `O`
    /// (`vshuff32x4` of their even and odd halves), the shifted taps come from `valignd` as
    /// in [`hpass_blocks`], whose operations and order it keeps. Outputs past the last pair
    /// of groups use the plain taps. Returns false (nothing done) without AVX-512 or for
    /// other group sizes.
    #[inline(always)]
    fn hpass_groups(&self, role: usize, ch: usize, out: &mut Vec<f32>) -> bool {
        #[cfg(target_arch = "x86_64")]
        if let (16, Some(simd)) = (L, self.simd.0) {
            use core::arch::x86_64::__m512;
            use rocktrack_core::simd::pulp::cast;
            let v = simd.avx512f;
            let (head, tail) = (&self.head, &self.tail);
            let split = head.len() * L;
            let w = split + tail.len();
            let ow = w.div_ceil(2);
            let col = |x: usize| match x.checked_sub(split) {
                None => {
                    let c = x % L;
                    head[x / L].0[role][ch][c / 2 + c % 2 * (L / 2)]
                }
                Some(t) => tail[t].0[role][ch][0],
            };
            let tap = |c: isize| col(reflect101(c, w));
            let start = out.len();
            out.resize(start + ow, 0.0);
            let out = &mut out[start..];
            // Block `q` covers outputs `16q ..` from groups `2q` and `2q + 1`.
            let nb = (head.len() / 2).min(ow / BLOCK);
            let group = |g: usize| -> __m512 {
                let a: [f32; 16] = head[g].0[role][ch][..16].try_into().expect("16 lanes");
                cast(a)
            };
            let evens = |q: usize| v._mm512_shuffle_f32x4::<0x44>(group(2 * q), group(2 * q + 1));
            let odds = |q: usize| v._mm512_shuffle_f32x4::<0xee>(group(2 * q), group(2 * q + 1));
            if nb > 0 {
                let (mut e_prev, mut o_prev) =
                    (v._mm512_set1_ps(tap(-2)), v._mm512_set1_ps(tap(-1)));
                let (mut e_cur, mut o_cur) = (evens(0), odds(0));
                for (q, o) in out[..nb * BLOCK]
                    .as_chunks_mut::<BLOCK>()
                    .0
                    .iter_mut()
                    .enumerate()
                {
                    let (e_next, o_next) = if q + 1 < nb {
                        (evens(q + 1), odds(q + 1))
                    } else {
                        // Only lane 0 of `e_next` is read.
                        let x = (BLOCK * 2 * (q + 1)) as isize;
                        (v._mm512_set1_ps(tap(x)), o_cur)
                    };
                    *o = cast(hpass_block(simd, [e_prev, e_cur, e_next], [o_prev, o_cur]));
                    (e_prev, e_cur, o_prev, o_cur) = (e_cur, e_next, o_cur, o_next);
                }
            }
            for (j, o) in out.iter_mut().enumerate().skip(nb * BLOCK) {
                let c = 2 * j as isize;
                *o = ((tap(c - 2) + tap(c + 2)) + 4.0 * (tap(c - 1) + tap(c + 1)) + 6.0 * tap(c))
                    * (1.0 / 16.0);
            }
            return true;
        }
        let _ = (role, ch, out);
        false
    }
}

/// The even columns of `v`, then its odd ones (no change for a single column).
#[inline(always)]
fn split_even_odd<const L: usize>(v: [f32; L]) -> [f32; L] {
    if L == 1 {
        return v;
    }
    std::array::from_fn(|t| {
        if t < L / 2 {
            v[2 * t]
        } else {
            v[2 * (t - L / 2) + 1]
        }
    })
}

/// The rows of [`PairState`] for [`RowFill::fill_pair`].
///
/// Output row `i` reads source rows `a b m d e` = `2i − 2 ..= 2i + 2`, output `i + 1` reads
/// `m d e d′ e′` = `2i ..= 2i + 4`; `a b m` are kept, `d e d′ e′` are new. Each column's new
/// samples are used where they are produced, so they are never stored and read back; of
/// them only `e d′ e′`, the `a b m` of the next pair, are kept.
pub(crate) struct PairRows<'a, const L: usize, const N: usize> {
    head: &'a mut [Group<L, N>],
    tail: &'a mut [Group<1, N>],
}

/// The per-pixel map of a [`RowFill::fill_pair`] producer, applied to groups of `L`
/// pixels: `N` plane samples and an integer (whose minimum and maximum per row
/// [`PairRows::run`] returns) from the `r, g, b` samples of each pixel.
pub(crate) trait PixelMap<const N: usize>: Copy {
    /// Pixel `l` of the group is `rgb[..][l]`; its samples go to `out[..][l]`.
    #[allow(clippy::type_complexity)]
    fn group<const L: usize>(self, rgb: [[f32; L]; 3]) -> ([[f32; L]; N], [i32; L]);
}

impl<const L: usize, const N: usize> PairRows<'_, L, N> {
    /// Makes the source rows `2i + 1 ..= 2i + 4` from their `[r, g, b]` rows `src` (at least
    /// `w` samples each) through `op`, straight into the two vertical passes
    /// `((a + e) + 4(b + d) + 6m)/16` (the operations of [`FusedReduce::row`]); returns each
    /// new row's smallest and largest integer from `op`.
    ///
    /// The columns go in groups of `L` (the last `w mod L` one by one through the same
    /// code), each group loaded into arrays before anything is stored, so that the
    /// compiler vectorises the group without having to prove that rows do not overlap.
    #[inline(always)]
    pub(crate) fn run(self, src: [[&[f32]; 3]; 4], op: impl PixelMap<N>) -> [(i32, i32); 4] {
        let split = self.head.len() * L;
        let w = split + self.tail.len();
        let lanes = run_groups(self.head, src.map(|rgb| rgb.map(|p| &p[..split])), op);
        let last = run_groups(self.tail, src.map(|rgb| rgb.map(|p| &p[split..w])), op);
        let mut out = [(i32::MAX, i32::MIN); 4];
        for ((o, (lo, hi)), (lo1, hi1)) in out.iter_mut().zip(lanes).zip(last) {
            let lo = lo.iter().chain(&lo1).fold(i32::MAX, |m, &v| m.min(v));
            let hi = hi.iter().chain(&hi1).fold(i32::MIN, |m, &v| m.max(v));
            *o = (lo, hi);
        }
        out
    }
}

/// [`PairRows::run`] over groups of `L` columns; returns the per-lane minima and maxima.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn run_groups<const L: usize, const N: usize>(
    groups: &mut [Group<L, N>],
    src: [[&[f32]; 3]; 4],
    op: impl PixelMap<N>,
) -> [([i32; L], [i32; L]); 4] {
    let [s0, s1, s2, s3] = src.map(|rgb| {
        let [r, g, b] = rgb.map(|p| p.as_chunks::<L>().0);
        r.iter().zip(g).zip(b)
    });
    let mut stats = [([i32::MAX; L], [i32::MIN; L]); 4];
    let it = groups.iter_mut().zip(s0).zip(s1).zip(s2).zip(s3);
    for ((((g, ((r0, g0), b0)), ((r1, g1), b1)), ((r2, g2), b2)), ((r3, g3), b3)) in it {
        // New rows `d e d′ e′`.
        let (d, sd) = op.group::<L>([*r0, *g0, *b0]);
        let (e, se) = op.group::<L>([*r1, *g1, *b1]);
        let (d1, sd1) = op.group::<L>([*r2, *g2, *b2]);
        let (e1, se1) = op.group::<L>([*r3, *g3, *b3]);
        for ((lo, hi), s) in stats.iter_mut().zip([sd, se, sd1, se1]) {
            for l in 0..L {
                lo[l] = lo[l].min(s[l]);
                hi[l] = hi[l].max(s[l]);
            }
        }
        let rows = &mut g.0;
        for ch in 0..N {
            let (ra, rb, rm) = (rows[A][ch], rows[B][ch], rows[M][ch]);
            let (mut o0, mut o1) = ([0.0f32; L], [0.0f32; L]);
            for l in 0..L {
                let (a, b, m) = (ra[l], rb[l], rm[l]);
                let (d, e, d1, e1) = (d[ch][l], e[ch][l], d1[ch][l], e1[ch][l]);
                o0[l] = ((a + e) + 4.0 * (b + d) + 6.0 * m) * (1.0 / 16.0);
                o1[l] = ((m + e1) + 4.0 * (d + d1) + 6.0 * e) * (1.0 / 16.0);
            }
            rows[V0][ch] = split_even_odd(o0);
            rows[V1][ch] = split_even_odd(o1);
            rows[A][ch] = e[ch];
            rows[B][ch] = d1[ch];
            rows[M][ch] = e1[ch];
        }
    }
    stats
}

/// Row-by-row REDUCE of `N` planes of shape `(h, w)` with a 5-row cache of source rows
/// (see [`pyr_down_fused`]); output rows can be computed in any increasing order.
pub(crate) struct FusedReduce<const N: usize> {
    h: usize,
    /// `cache[slot][channel]`: the source row `cached[slot]`; the rows of one 5-row window
    /// are distinct modulo 5.
    cache: Vec<[Vec<f32>; N]>,
    cached: [usize; 5],
    tmp: Vec<f32>,
    even: Vec<f32>,
    odd: Vec<f32>,
    simd: Avx512,
}

impl<const N: usize> FusedReduce<N> {
    pub(crate) fn new(h: usize, w: usize) -> Self {
        Self {
            simd: Avx512::detect(),
            h,
            cache: (0..5)
                .map(|_| std::array::from_fn(|_| vec![0.0f32; w]))
                .collect(),
            cached: [usize::MAX; 5],
            tmp: vec![0.0f32; w],
            even: Vec::with_capacity(w.div_ceil(2) + 2 + BLOCK),
            odd: Vec::with_capacity(w.div_ceil(2) + 1),
        }
    }

    /// The source rows output row `i` reads (reflect-101), in kernel order.
    pub(crate) fn window(&self, i: usize) -> [usize; 5] {
        let c = 2 * i as isize;
        [-2, -1, 0, 1, 2].map(|d| reflect101(c + d, self.h))
    }

    /// The cached source row `r` of every plane.
    ///
    /// # Panics
    /// If row `r` is not cached.
    fn cached_row(&self, r: usize) -> [&[f32]; N] {
        assert_eq!(self.cached[r % 5], r, "row {r} cached");
        self.cache[r % 5].each_ref().map(Vec::as_slice)
    }

    /// Appends output row `i` of every plane to `out` (`⌈w/2⌉` samples each).
    #[inline(always)]
    pub(crate) fn row(&mut self, i: usize, out: [&mut Vec<f32>; N], fill: &mut impl RowFill<N>) {
        let rows = self.window(i);
        for &r in &rows {
            let slot = r % 5;
            if self.cached[slot] != r {
                fill.fill(r, self.cache[slot].each_mut().map(Vec::as_mut_slice));
                self.cached[slot] = r;
            }
        }
        let s = rows.map(|r| r % 5);
        for (ch, orow) in out.into_iter().enumerate() {
            let (a, b, m, d, e) = (
                &self.cache[s[0]][ch],
                &self.cache[s[1]][ch],
                &self.cache[s[2]][ch],
                &self.cache[s[3]][ch],
                &self.cache[s[4]][ch],
            );
            let it = self.tmp.iter_mut().zip(a).zip(b).zip(m).zip(d).zip(e);
            for (((((t, &a), &b), &m), &d), &e) in it {
                *t = ((a + e) + 4.0 * (b + d) + 6.0 * m) * (1.0 / 16.0);
            }
            hpass_even(&self.tmp, orow, &mut self.even, &mut self.odd, self.simd);
        }
    }
}

/// Horizontal `[1 4 6 4 1]/16` at the even columns of `row`, reflect-101, appended to `out`
/// (`⌈w/2⌉` samples).
///
/// The even and odd samples are split into `even`/`odd` with one reflected sample of padding
/// on each side (`even[k] = row[2(k−1)]`, `odd[k] = row[2(k−1)+1]`, reflect-101 outside the
/// row), so every output, the border ones included, is the same contiguous expression
/// `((E[j−1] + E[j+1]) + 4·(O[j−1] + O[j]) + 6·E[j])/16`: one loop that vectorises, with the
/// taps and operations of the reflect-101 definition.
#[inline(always)]
fn hpass_even(
    row: &[f32],
    out: &mut Vec<f32>,
    even: &mut Vec<f32>,
    odd: &mut Vec<f32>,
    simd: Avx512,
) {
    let w = row.len();
    let ow = w.div_ceil(2);
    resize_padded(even, odd, ow);
    for ((e, o), pair) in even[1..]
        .iter_mut()
        .zip(odd[1..].iter_mut())
        .zip(row.chunks_exact(2))
    {
        *e = pair[0];
        *o = pair[1];
    }
    hpass_padded(w, |x| row[x], out, even, odd, simd);
}

/// Sizes the split rows of `ow` outputs: `even` has `ow + 2` samples (and [`BLOCK`] more,
/// read but unused by the last block of [`hpass_blocks`]), `odd` has `ow + 1`.
fn resize_padded(even: &mut Vec<f32>, odd: &mut Vec<f32>, ow: usize) {
    even.resize(ow + 2 + BLOCK, 0.0);
    odd.resize(ow + 1, 0.0);
}

/// The rest of [`hpass_even`] once `even[1 ..= w/2]` and `odd[1 ..= w/2]` hold the column
/// pairs of the row whose column `x` is `col(x)`: the padding, then the outputs (with
/// explicit AVX-512 where `simd` allows, see [`hpass_blocks`]).
#[inline(always)]
fn hpass_padded(
    w: usize,
    col: impl Fn(usize) -> f32,
    out: &mut Vec<f32>,
    even: &mut [f32],
    odd: &mut [f32],
    simd: Avx512,
) {
    let ow = w.div_ceil(2);
    if w == 0 {
        return;
    }
    let tap = |c: isize| col(reflect101(c, w));
    if w % 2 == 1 {
        even[ow] = col(w - 1);
        // Odd column w lies past the end: reflects to w − 2.
        odd[ow] = tap(w as isize);
    }
    even[0] = tap(-2);
    odd[0] = tap(-1);
    even[ow + 1] = tap(2 * ow as isize);
    if simd.available() {
        // Resized and written rather than extended (the AVX-512 blocks write into it).
        let start = out.len();
        out.resize(start + ow, 0.0);
        let out = &mut out[start..];
        let done = hpass_blocks(simd, even, odd, out);
        hpass_portable(even, odd, out, done);
    } else {
        // Extended: no zero-fill (the AVX2 copy inlines this loop).
        let (em, e0, ep) = (&even[..ow], &even[1..=ow], &even[2..ow + 2]);
        let (om, o0) = (&odd[..ow], &odd[1..=ow]);
        let it = em.iter().zip(e0).zip(ep).zip(om).zip(o0);
        out.extend(it.map(|((((&em, &e0), &ep), &om), &o0)| {
            ((em + ep) + 4.0 * (om + o0) + 6.0 * e0) * (1.0 / 16.0)
        }));
    }
}

/// Outputs `j0..` of the horizontal pass from the split rows (see [`hpass_even`]): the
/// portable twin of [`hpass_blocks`].
#[inline(always)]
fn hpass_portable(even: &[f32], odd: &[f32], out: &mut [f32], j0: usize) {
    let ow = out.len();
    let (em, e0, ep) = (&even[j0..ow], &even[j0 + 1..=ow], &even[j0 + 2..ow + 2]);
    let (om, o0) = (&odd[j0..ow], &odd[j0 + 1..=ow]);
    let it = out[j0..].iter_mut().zip(em).zip(e0).zip(ep).zip(om).zip(o0);
    for (((((o, &em), &e0), &ep), &om), &o0) in it {
        *o = ((em + ep) + 4.0 * (om + o0) + 6.0 * e0) * (1.0 / 16.0);
    }
}

/// Outputs per block of [`hpass_blocks`]: one AVX-512 vector.
const BLOCK: usize = 16;

/// The explicit AVX-512 capability of [`pyr_down_fused`]'s horizontal passes: pulp's
/// `x86::V4` token when the CPU has AVX-512 and the cap of `rocktrack_core::simd` allows
/// it.
#[derive(Clone, Copy)]
pub(crate) struct Avx512(
    #[cfg(target_arch = "x86_64")] Option<rocktrack_core::simd::pulp::x86::V4>,
);

impl Avx512 {
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            use rocktrack_core::simd::{SimdLevel, pulp::x86::V4, simd_cap};
            Self(
                (simd_cap() >= SimdLevel::Avx512)
                    .then(V4::try_new)
                    .flatten(),
            )
        }
        #[cfg(not(target_arch = "x86_64"))]
        Self()
    }

    /// The AVX-512 token, if explicit AVX-512 is used.
    #[cfg(target_arch = "x86_64")]
    fn token(self) -> Option<rocktrack_core::simd::pulp::x86::V4> {
        self.0
    }

    /// Whether explicit AVX-512 is used.
    fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            self.0.is_some()
        }
        #[cfg(not(target_arch = "x86_64"))]
        false
    }

    /// No explicit AVX-512 (the portable twin only).
    #[cfg(test)]
    fn none() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            Self(None)
        }
        #[cfg(not(target_arch = "x86_64"))]
        Self()
    }
}

/// The horizontal pass from the split rows (see [`hpass_even`]; `even` padded by [`BLOCK`],
/// see [`resize_padded`]) in whole blocks of [`BLOCK`] outputs with explicit AVX-512;
/// returns how many outputs it wrote (none without AVX-512).
///
/// The compiler's loop loads `E[j−1]`, `E[j]`, `E[j+1]`, `O[j−1]`, `O[j]` from memory: five
/// loads per vector of outputs, of which at least three straddle two cache lines. Here each
/// vector of `E` and `O` is loaded once and the shifted ones are formed in registers
/// (`valignd`). The operations and their order are those of [`hpass_portable`].
#[inline(always)]
fn hpass_blocks(simd: Avx512, even: &[f32], odd: &[f32], out: &mut [f32]) -> usize {
    #[cfg(target_arch = "x86_64")]
    if let Some(simd) = simd.0 {
        use core::arch::x86_64::__m512;
        use rocktrack_core::simd::pulp::cast;
        let v = simd.avx512f;
        let nb = out.len() / BLOCK;
        if nb == 0 {
            return 0;
        }
        let load = |s: &[f32], i: usize| -> __m512 {
            let a: [f32; BLOCK] = s[i..i + BLOCK].try_into().expect("a block");
            cast(a)
        };
        // `E[j]` of the block before the first: only its last lane, `E[0]`, is read.
        let (mut e_prev, mut o_prev) = (v._mm512_set1_ps(even[0]), v._mm512_set1_ps(odd[0]));
        let mut e_cur = load(even, 1);
        for (q, o) in out[..nb * BLOCK]
            .as_chunks_mut::<BLOCK>()
            .0
            .iter_mut()
            .enumerate()
        {
            let e_next = load(even, 1 + BLOCK * (q + 1));
            let o_cur = load(odd, 1 + BLOCK * q);
            *o = cast(hpass_block(simd, [e_prev, e_cur, e_next], [o_prev, o_cur]));
            (e_prev, e_cur, o_prev) = (e_cur, e_next, o_cur);
        }
        return nb * BLOCK;
    }
    let _ = (simd, even, odd, out);
    0
}

/// One block of 16 outputs `((E[j−1] + E[j+1]) + 4·(O[j−1] + O[j]) + 6·E[j])/16` from
/// three consecutive vectors of `E` and two of `O` (only the last lane of each `…prev` and the
/// first of `e_next` are read): the shifted operands are formed in registers (`valignd`,
/// `[prev[15], cur[0..15]]` and `[cur[1..16], next[0]]`), and the operations and their order
/// are those of [`hpass_portable`].
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn hpass_block(
    simd: rocktrack_core::simd::pulp::x86::V4,
    [e_prev, e_cur, e_next]: [core::arch::x86_64::__m512; 3],
    [o_prev, o_cur]: [core::arch::x86_64::__m512; 2],
) -> core::arch::x86_64::__m512 {
    use rocktrack_core::simd::pulp::cast;
    let v = simd.avx512f;
    let em = cast(v._mm512_alignr_epi32::<15>(cast(e_cur), cast(e_prev)));
    let ep = cast(v._mm512_alignr_epi32::<1>(cast(e_next), cast(e_cur)));
    let om = cast(v._mm512_alignr_epi32::<15>(cast(o_cur), cast(o_prev)));
    let four = v._mm512_set1_ps(4.0);
    let sum = v._mm512_add_ps(
        v._mm512_add_ps(em, ep),
        v._mm512_mul_ps(four, v._mm512_add_ps(om, o_cur)),
    );
    let six_m = v._mm512_mul_ps(v._mm512_set1_ps(6.0), e_cur);
    v._mm512_mul_ps(v._mm512_add_ps(sum, six_m), v._mm512_set1_ps(1.0 / 16.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rocktrack_pyramid as pyr;

    fn sample(h: usize, w: usize) -> Plane {
        Plane::from_shape_fn((h, w), |(y, x)| ((x * 37 + y * 91 + x * y) % 256) as f32)
    }

    #[test]
    fn reflect101_fast_paths_equal_the_periodic_rule() {
        for n in 1..9usize {
            let period = 2 * (n as isize - 1);
            for i in -20..20isize {
                let want = if n == 1 {
                    0
                } else {
                    let m = i.rem_euclid(period);
                    if m >= n as isize {
                        (period - m) as usize
                    } else {
                        m as usize
                    }
                };
                assert_eq!(reflect101(i, n), want, "i={i} n={n}");
            }
        }
    }

    #[test]
    fn reflect101_repeats() {
        let got: Vec<usize> = (-5..8).map(|i| reflect101(i, 3)).collect();
        assert_eq!(got, [1, 0, 1, 2, 1, 0, 1, 2, 1, 0, 1, 2, 1]);
        assert_eq!(reflect101(-3, 1), 0);
    }

    /// The padded horizontal pass against the reflect-101 definition, on every small width
    /// (the border cases: odd and even widths, 1–3 samples) and with non-integer values, where
    /// a tap or an operation out of order would change bits.
    #[test]
    fn hpass_even_matches_the_reflect101_definition() {
        let (mut even, mut odd) = (Vec::new(), Vec::new());
        for w in 1..100usize {
            let row: Vec<f32> = (0..w)
                .map(|x| ((x * 7 + 3) as f32 * 0.731).sin() * 9.1)
                .collect();
            let tap = |c: isize| row[reflect101(c, w)];
            let want: Vec<u32> = (0..w.div_ceil(2))
                .map(|j| {
                    let c = 2 * j as isize;
                    (((tap(c - 2) + tap(c + 2)) + 4.0 * (tap(c - 1) + tap(c + 1)) + 6.0 * tap(c))
                        * (1.0 / 16.0))
                        .to_bits()
                })
                .collect();
            // The portable loop, and the AVX-512 blocks where the CPU has them.
            for simd in [Avx512::none(), Avx512::detect()] {
                let mut out = vec![-1.0f32];
                hpass_even(&row, &mut out, &mut even, &mut odd, simd);
                assert_eq!(out.remove(0), -1.0, "appends");
                let got: Vec<u32> = out.iter().map(|v| v.to_bits()).collect();
                assert_eq!(got, want, "w={w}");
            }
        }
    }

    #[test]
    fn fused_reduce_matches_rocktrack_pyramid() {
        for (h, w) in [(1, 1), (1, 5), (2, 3), (7, 4), (13, 22), (48, 64)] {
            let s = sample(h, w);
            let [ours] = pyr_down_fused(h, w, |y, [dst]: [&mut [f32]; 1]| {
                dst.iter_mut()
                    .zip(s.row(y).iter())
                    .for_each(|(d, &v)| *d = v);
            });
            // Integer inputs: both are exact.
            assert_eq!(ours, pyr::pyr_down(s.view()), "{h}x{w}");
        }
    }

    /// The plain REDUCE definition (`[1 4 6 4 1]/16`, vertical pass then horizontal pass,
    /// reflect-101), with the operations in the order every fused path keeps.
    fn reduce_plain(src: &Plane) -> Plane {
        let (h, w) = src.dim();
        let k = |a: f32, b: f32, m: f32, d: f32, e: f32| {
            ((a + e) + 4.0 * (b + d) + 6.0 * m) * (1.0 / 16.0)
        };
        let v = Plane::from_shape_fn((h.div_ceil(2), w), |(i, x)| {
            let t = |d: isize| src[[reflect101(2 * i as isize + d, h), x]];
            k(t(-2), t(-1), t(0), t(1), t(2))
        });
        Plane::from_shape_fn((h.div_ceil(2), w.div_ceil(2)), |(i, j)| {
            let t = |d: isize| v[[i, reflect101(2 * j as isize + d, w)]];
            k(t(-2), t(-1), t(0), t(1), t(2))
        })
    }

    /// A pixel map for the pair steps: the planes are `r`, `r − g` and `b · 3`, and the
    /// integer is `g`'s bit pattern.
    #[derive(Clone, Copy)]
    struct TestMap;

    impl PixelMap<3> for TestMap {
        fn group<const L: usize>(self, [r, g, b]: [[f32; L]; 3]) -> ([[f32; L]; 3], [i32; L]) {
            (
                [r, std::array::from_fn(|l| r[l] - g[l]), b.map(|b| b * 3.0)],
                g.map(|g| g.to_bits() as i32),
            )
        }
    }

    /// A producer of [`TestMap`] rows, with and without the pair steps; it records the
    /// integer range of every row the pair steps make.
    struct TestFill<'a> {
        rgb: &'a [Plane; 3],
        pairs: bool,
        ranges: Vec<Option<(i32, i32)>>,
    }

    impl RowFill<3> for &mut TestFill<'_> {
        fn fill(&mut self, y: usize, mut out: [&mut [f32]; 3]) {
            let [r, g, b] = self.rgb.each_ref().map(|p| p.row(y).to_vec());
            for x in 0..r.len() {
                let (v, _) = TestMap.group::<1>([[r[x]], [g[x]], [b[x]]]);
                for (o, [v]) in out.iter_mut().zip(v) {
                    o[x] = v;
                }
            }
        }

        fn has_pairs(&self) -> bool {
            self.pairs
        }

        fn fill_pair<const L: usize>(&mut self, y: usize, rows: PairRows<'_, L, 3>) {
            let src = [y, y + 1, y + 2, y + 3].map(|y| {
                self.rgb
                    .each_ref()
                    .map(|p| p.row(y).to_slice().expect("contiguous"))
            });
            for (k, range) in rows.run(src, TestMap).into_iter().enumerate() {
                self.ranges[y + k] = Some(range);
            }
        }
    }

    /// The pair steps (tops, bottoms and interiors of every parity, row lengths with and
    /// without a group of 8 or 16 columns and a tail) against the plain definition, with
    /// non-integer values, where a tap or an operation out of order would change bits; and
    /// the integer ranges they return against the rows'.
    #[test]
    fn pair_steps_match_the_plain_definition() {
        for h in [1usize, 2, 6, 7, 8, 9, 10, 11, 12, 13, 20] {
            for w in [
                1usize, 2, 3, 5, 15, 16, 17, 31, 32, 33, 40, 48, 50, 64, 65, 96, 111,
            ] {
                let rgb = [0.731f32, -1.37, 2.03].map(|s| {
                    Plane::from_shape_fn((h, w), |(y, x)| {
                        ((x * 7 + y * 13 + 3) as f32 * s).sin() * 9.1
                    })
                });
                let want = [rgb[0].clone(), &rgb[0] - &rgb[1], rgb[2].mapv(|b| b * 3.0)]
                    .map(|p| reduce_plain(&p));
                for (pairs, lanes) in [(false, 16), (true, 2), (true, 8), (true, 16)] {
                    let mut fill = TestFill {
                        rgb: &rgb,
                        pairs,
                        ranges: vec![None; h],
                    };
                    let got = match lanes {
                        2 => pyr_down_fused_in::<2, 3>(h, w, &mut fill, true),
                        8 => pyr_down_fused_in::<8, 3>(h, w, &mut fill, true),
                        _ => pyr_down_fused_in::<16, 3>(h, w, &mut fill, pairs),
                    };
                    for (g, want) in got.iter().zip(&want) {
                        let bits = |p: &Plane| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                        assert_eq!(bits(g), bits(want), "{h}x{w} pairs {pairs} lanes {lanes}");
                    }
                    for (y, range) in fill.ranges.iter().enumerate() {
                        if let Some(range) = range {
                            let row = rgb[1].row(y).map(|g| g.to_bits() as i32);
                            let want = (*row.iter().min().unwrap(), *row.iter().max().unwrap());
                            assert_eq!(*range, want, "{h}x{w} row {y}");
                        }
                    }
                    // The pair steps run whenever the plane has a pair window (h ≥ 7).
                    assert_eq!(fill.ranges.iter().any(Option::is_some), pairs && h >= 7);
                }
            }
        }
    }
}
