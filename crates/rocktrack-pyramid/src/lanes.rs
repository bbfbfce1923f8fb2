//! Branch-free inner loops written so the compiler vectorises them, and the tap structures
//! they exploit.
//!
//! A [`Taps`] evaluates one output sample from the `n` input samples under the kernel with a
//! fixed formula that depends only on the kernel (symmetric kernels add mirrored samples
//! before multiplying, the all-ones box only adds). The same formula is used for interior
//! blocks (`LANES` independent outputs, vectorised), tails and border samples, so every path
//! gives the same bits for the same inputs.

/// Outputs per block: 16 `f32` keep four SSE (or two AVX) registers of accumulators busy
/// (32 measured no faster).
pub(crate) const LANES: usize = 16;

pub(crate) use rocktrack_kernels::simd::{AddKernel, Adder, PlainAdd, dispatch_add};

/// A validated 1-D kernel, classified by symmetry. `n = len()` is odd, `r = n / 2`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Taps {
    /// `k[t] == k[n-1-t]`: `acc = k[r]·s[r]; acc += k[t]·(s[t] + s[n-1-t])` for `t = 0..r`.
    Symmetric { centre: f32, half: Vec<f32> },
    /// `k[t] == -k[n-1-t]`, `k[r] == 0`: `acc = Σ_t k[t]·(s[t] − s[n-1-t])` for `t = 0..r`.
    Antisymmetric { half: Vec<f32> },
    /// All taps 1: `acc = s[0] + s[1] + … + s[n-1]`.
    Ones { n: usize },
    /// Anything else: `acc = 0; acc += k[t]·s[t]` in tap order.
    General { taps: Vec<f32> },
}

impl Taps {
    /// Classifies odd-length `taps` (exact comparisons).
    pub(crate) fn new(taps: &[f32]) -> Self {
        let n = taps.len();
        let r = n / 2;
        if n > 1 && taps.iter().all(|&k| k == 1.0) {
            return Taps::Ones { n };
        }
        if n > 1 && (0..r).all(|t| taps[t] == taps[n - 1 - t]) {
            return Taps::Symmetric {
                centre: taps[r],
                half: taps[..r].to_vec(),
            };
        }
        if n > 1 && taps[r] == 0.0 && (0..r).all(|t| taps[t] == -taps[n - 1 - t]) {
            return Taps::Antisymmetric {
                half: taps[..r].to_vec(),
            };
        }
        Taps::General {
            taps: taps.to_vec(),
        }
    }

    /// Number of taps.
    pub(crate) fn len(&self) -> usize {
        match self {
            Taps::Symmetric { half, .. } => 2 * half.len() + 1,
            Taps::Antisymmetric { half } => 2 * half.len() + 1,
            Taps::Ones { n } => *n,
            Taps::General { taps } => taps.len(),
        }
    }

    /// One output from the samples `s(0) .. s(n-1)`.
    #[inline(always)]
    pub(crate) fn eval(&self, s: impl Fn(usize) -> f32) -> f32 {
        match self {
            Taps::Symmetric { centre, half } => {
                let n = 2 * half.len();
                let mut acc = centre * s(half.len());
                for (t, &k) in half.iter().enumerate() {
                    acc += k * (s(t) + s(n - t));
                }
                acc
            }
            Taps::Antisymmetric { half } => {
                let n = 2 * half.len();
                let mut acc = 0.0f32;
                for (t, &k) in half.iter().enumerate() {
                    acc += k * (s(t) - s(n - t));
                }
                acc
            }
            Taps::Ones { n } => {
                let mut acc = s(0);
                for t in 1..*n {
                    acc += s(t);
                }
                acc
            }
            Taps::General { taps } => {
                let mut acc = 0.0f32;
                for (t, &k) in taps.iter().enumerate() {
                    acc += k * s(t);
                }
                acc
            }
        }
    }

    /// `dst[i] = eval(|t| src[i + t])` for `i < dst.len()` (`src.len() ≥ dst.len() + n − 1`).
    #[inline(always)]
    pub(crate) fn correlate_valid(&self, src: &[f32], dst: &mut [f32]) {
        match self.fixed() {
            Some(Fixed::Sym2(k)) => correlate_fixed::<_, 5>(&k, self, src, dst),
            Some(Fixed::Sym4(k)) => correlate_fixed::<_, 9>(&k, self, src, dst),
            Some(Fixed::Anti4(k)) => correlate_fixed::<_, 9>(&k, self, src, dst),
            Some(Fixed::Ones9) => correlate_fixed::<_, 9>(&Ones::<9>, self, src, dst),
            None => self.correlate_generic(src, dst),
        }
    }

    /// [`Self::correlate_valid`] of `h` rows: row `y` of `dst` (`pitch` samples, rows one
    /// after the other) from `src[y · stride + off..]` (each at least `pitch + n − 1` samples).
    #[inline(always)]
    pub(crate) fn correlate_rows(
        &self,
        src: &[f32],
        stride: usize,
        off: usize,
        h: usize,
        dst: &mut [f32],
        pitch: usize,
    ) {
        if pitch.is_multiple_of(LANES) {
            match self.fixed() {
                Some(Fixed::Sym2(k)) => {
                    return correlate_rows_fixed::<_, 5>(&k, src, stride, off, h, dst, pitch);
                }
                Some(Fixed::Sym4(k)) => {
                    return correlate_rows_fixed::<_, 9>(&k, src, stride, off, h, dst, pitch);
                }
                Some(Fixed::Anti4(k)) => {
                    return correlate_rows_fixed::<_, 9>(&k, src, stride, off, h, dst, pitch);
                }
                Some(Fixed::Ones9) => {
                    return correlate_rows_fixed::<_, 9>(
                        &Ones::<9>, src, stride, off, h, dst, pitch,
                    );
                }
                None => {}
            }
        }
        for (y, drow) in dst[..h * pitch].chunks_exact_mut(pitch).enumerate() {
            self.correlate_valid(&src[y * stride + off..], drow);
        }
    }

    #[inline(always)]
    fn correlate_generic(&self, src: &[f32], dst: &mut [f32]) {
        let n = self.len();
        let src = &src[..dst.len() + n - 1];
        let mut blocks = dst.chunks_exact_mut(LANES);
        let mut x = 0;
        for block in &mut blocks {
            let s = &src[x..x + LANES + n - 1];
            let mut acc = [0.0f32; LANES];
            self.block(&mut acc, |t| {
                // Invariant: t < n, so the window lies inside `s`.
                <&[f32; LANES]>::try_from(&s[t..t + LANES]).expect("window of LANES")
            });
            block.copy_from_slice(&acc);
            x += LANES;
        }
        for (i, d) in blocks.into_remainder().iter_mut().enumerate() {
            *d = self.eval(|t| src[x + i + t]);
        }
    }

    /// `dst[x] = eval(|t| rows[t][x])` (every row at least `dst.len()` long, `n` rows).
    #[inline(always)]
    pub(crate) fn dot_rows(&self, rows: &[&[f32]], dst: &mut [f32]) {
        self.dot_rows_with(PlainAdd, rows, dst);
    }

    /// [`Self::dot_rows`] with some of the sums of the unrolled shapes through `add` (same
    /// values: see [`Adder`]).
    #[inline(always)]
    pub(crate) fn dot_rows_with<A: Adder>(&self, add: A, rows: &[&[f32]], dst: &mut [f32]) {
        match (self.fixed(), rows.len()) {
            (Some(Fixed::Sym2(k)), 5) => dot_rows_fixed::<_, 5, A>(&k, add, rows, dst),
            (Some(Fixed::Sym4(k)), 9) => dot_rows_fixed::<_, 9, A>(&k, add, rows, dst),
            (Some(Fixed::Anti4(k)), 9) => dot_rows_fixed::<_, 9, A>(&k, add, rows, dst),
            (Some(Fixed::Ones9), 9) => dot_rows_fixed::<_, 9, A>(&Ones::<9>, add, rows, dst),
            _ => self.dot_rows_generic(rows, dst),
        }
    }

    #[inline(always)]
    fn dot_rows_generic(&self, rows: &[&[f32]], dst: &mut [f32]) {
        let mut blocks = dst.chunks_exact_mut(LANES);
        let mut x = 0;
        for block in &mut blocks {
            let mut acc = [0.0f32; LANES];
            self.block(&mut acc, |t| {
                // Invariant: every row holds at least `dst.len() ≥ x + LANES` samples.
                <&[f32; LANES]>::try_from(&rows[t][x..x + LANES]).expect("row of LANES")
            });
            block.copy_from_slice(&acc);
            x += LANES;
        }
        for (i, d) in blocks.into_remainder().iter_mut().enumerate() {
            *d = self.eval(|t| rows[t][x + i]);
        }
    }

    /// The kernel as one of the unrolled shapes, if it is one.
    #[inline(always)]
    fn fixed(&self) -> Option<Fixed> {
        match self {
            Taps::Symmetric { centre, half } => match *half.as_slice() {
                [a, b] => Some(Fixed::Sym2(Sym {
                    centre: *centre,
                    half: [a, b],
                })),
                [a, b, c, d] => Some(Fixed::Sym4(Sym {
                    centre: *centre,
                    half: [a, b, c, d],
                })),
                _ => None,
            },
            Taps::Antisymmetric { half } => match *half.as_slice() {
                [a, b, c, d] => Some(Fixed::Anti4(Anti { half: [a, b, c, d] })),
                _ => None,
            },
            Taps::Ones { n: 9 } => Some(Fixed::Ones9),
            _ => None,
        }
    }

    /// [`Self::eval`] on `B` outputs at once; `win(t)` is sample `t` of every lane. Each lane
    /// is computed by the formula of [`Self::eval`], so the width does not change any bit.
    #[inline(always)]
    pub(crate) fn block<'a, const B: usize>(
        &self,
        acc: &mut [f32; B],
        win: impl Fn(usize) -> &'a [f32; B],
    ) {
        match self {
            // The 5- and 9-tap kernels (binomials, Gabor factors) get fully unrolled loops.
            Taps::Symmetric { centre, half } if half.len() == 2 => {
                sym_block::<2, B>(*centre, half, acc, win);
            }
            Taps::Symmetric { centre, half } if half.len() == 4 => {
                sym_block::<4, B>(*centre, half, acc, win);
            }
            Taps::Antisymmetric { half } if half.len() == 4 => {
                antisym_block::<4, B>(half, acc, win);
            }
            // The 9-tap box (the mean term of the Gabor kernels).
            Taps::Ones { n: 9 } => ones_block::<9, B>(acc, win),
            Taps::Symmetric { centre, half } => {
                let n = 2 * half.len();
                let c = win(half.len());
                for l in 0..B {
                    acc[l] = centre * c[l];
                }
                for (t, &k) in half.iter().enumerate() {
                    let (a, b) = (win(t), win(n - t));
                    for l in 0..B {
                        acc[l] += k * (a[l] + b[l]);
                    }
                }
            }
            Taps::Antisymmetric { half } => {
                let n = 2 * half.len();
                *acc = [0.0; B];
                for (t, &k) in half.iter().enumerate() {
                    let (a, b) = (win(t), win(n - t));
                    for l in 0..B {
                        acc[l] += k * (a[l] - b[l]);
                    }
                }
            }
            Taps::Ones { n } => {
                *acc = *win(0);
                for t in 1..*n {
                    let a = win(t);
                    for l in 0..B {
                        acc[l] += a[l];
                    }
                }
            }
            Taps::General { taps } => {
                *acc = [0.0; B];
                for (t, &k) in taps.iter().enumerate() {
                    let a = win(t);
                    for l in 0..B {
                        acc[l] += k * a[l];
                    }
                }
            }
        }
    }
}

/// A symmetric and an antisymmetric kernel of `2R + 1` taps applied to the same rows in one
/// sweep (each window loaded once): `dst_s` gets exactly the values of
/// `sym.dot_rows(rows, dst_s)`, `dst_a` those of `anti.dot_rows(rows, dst_a)` up to the sign
/// of a zero (its sum starts at the first term instead of adding that to `0`, which only
/// turns a `−0` into `+0`: for callers whose results go through an `abs`, such as the Gabor
/// energies). `None` when the pair is not of that shape (then the caller runs the two passes
/// separately).
#[inline(always)]
pub(crate) fn dot_rows_sym_anti<A: Adder>(
    add: A,
    sym: &Taps,
    anti: &Taps,
    rows: &[&[f32]],
    dst_s: &mut [f32],
    dst_a: &mut [f32],
) -> Option<()> {
    match (sym, anti) {
        (Taps::Symmetric { centre, half: hs }, Taps::Antisymmetric { half: ha })
            if hs.len() == 4 && ha.len() == 4 && rows.len() == 9 =>
        {
            // Invariant: lengths checked by the guard.
            let hs: &[f32; 4] = hs.as_slice().try_into().expect("4 half taps");
            let ha: &[f32; 4] = ha.as_slice().try_into().expect("4 half taps");
            let rows: &[&[f32]; 9] = rows.try_into().expect("9 rows");
            dual_rows::<4, 9, A>(add, *centre, hs, ha, rows, dst_s, dst_a);
            Some(())
        }
        _ => None,
    }
}

/// The unrolled body of [`dot_rows_sym_anti`] (`N = 2R + 1`).
#[inline(always)]
fn dual_rows<const R: usize, const N: usize, A: Adder>(
    add: A,
    centre: f32,
    hs: &[f32; R],
    ha: &[f32; R],
    rows: &[&[f32]; N],
    dst_s: &mut [f32],
    dst_a: &mut [f32],
) {
    let m = dst_s.len().min(dst_a.len());
    // (No `array::map`: in an AVX2 copy it may stay an out-of-line call, and the lengths
    // it fixes would be lost to the loops below.)
    let mut sliced: [&[f32]; N] = [&[]; N];
    for t in 0..N {
        sliced[t] = &rows[t][..m];
    }
    let rows = sliced;
    let (dst_s, dst_a) = (&mut dst_s[..m], &mut dst_a[..m]);
    // A plain loop over x: the compiler vectorises it along x (same formula in every lane).
    for x in 0..m {
        let mut s_acc = centre * rows[R][x];
        // The antisymmetric sum starts at its first term, not at `0 +` it (see the docs).
        // Of the 15 adds and 9 multiplies per sample, all mirrored sums but the last go
        // through `add` (12 and 12 per port pair with `FmaAdd`).
        let (a, b) = (rows[0][x], rows[2 * R][x]);
        s_acc += hs[0] * add.add(a, b);
        let mut a_acc = ha[0] * (a - b);
        for t in 1..R {
            let (a, b) = (rows[t][x], rows[2 * R - t][x]);
            let m = if t + 1 < R { add.add(a, b) } else { a + b };
            s_acc += hs[t] * m;
            a_acc += ha[t] * (a - b);
        }
        dst_s[x] = s_acc;
        dst_a[x] = a_acc;
    }
}

/// [`Taps::block`] of a symmetric kernel with `2R + 1` taps (same formula, unrolled).
#[inline(always)]
fn sym_block<'a, const R: usize, const B: usize>(
    centre: f32,
    half: &[f32],
    acc: &mut [f32; B],
    win: impl Fn(usize) -> &'a [f32; B],
) {
    // Invariant: the caller matched `half.len() == R`.
    let half: &[f32; R] = half.try_into().expect("R half taps");
    let c = win(R);
    for l in 0..B {
        acc[l] = centre * c[l];
    }
    for (t, &k) in half.iter().enumerate() {
        let (a, b) = (win(t), win(2 * R - t));
        for l in 0..B {
            acc[l] += k * (a[l] + b[l]);
        }
    }
}

/// [`Taps::block`] of an antisymmetric kernel with `2R + 1` taps (same formula, unrolled).
#[inline(always)]
fn antisym_block<'a, const R: usize, const B: usize>(
    half: &[f32],
    acc: &mut [f32; B],
    win: impl Fn(usize) -> &'a [f32; B],
) {
    // Invariant: the caller matched `half.len() == R`.
    let half: &[f32; R] = half.try_into().expect("R half taps");
    *acc = [0.0; B];
    for (t, &k) in half.iter().enumerate() {
        let (a, b) = (win(t), win(2 * R - t));
        for l in 0..B {
            acc[l] += k * (a[l] - b[l]);
        }
    }
}

/// [`Taps::block`] of the all-ones kernel with `N` taps (same formula, unrolled).
#[inline(always)]
fn ones_block<'a, const N: usize, const B: usize>(
    acc: &mut [f32; B],
    win: impl Fn(usize) -> &'a [f32; B],
) {
    *acc = *win(0);
    for t in 1..N {
        let a = win(t);
        for l in 0..B {
            acc[l] += a[l];
        }
    }
}

/// The unrolled kernel shapes, with their taps by value (so loops specialise on them).
enum Fixed {
    Sym2(Sym<2>),
    Sym4(Sym<4>),
    Anti4(Anti<4>),
    Ones9,
}

/// A kernel evaluated on a block of `LANES` outputs by the formula of [`Taps::eval`].
trait BlockKernel {
    fn apply<'a>(&self, acc: &mut [f32; LANES], win: impl Fn(usize) -> &'a [f32; LANES]);
    /// One output, by the formula of [`Taps::eval`] (some of its sums through `add`, same
    /// values).
    fn eval<A: Adder>(&self, add: A, s: impl Fn(usize) -> f32) -> f32;
}

/// [`Taps::Symmetric`] with `R` half taps.
struct Sym<const R: usize> {
    centre: f32,
    half: [f32; R],
}

/// [`Taps::Antisymmetric`] with `R` half taps.
struct Anti<const R: usize> {
    half: [f32; R],
}

/// [`Taps::Ones`] with `N` taps.
struct Ones<const N: usize>;

impl<const R: usize> BlockKernel for Sym<R> {
    #[inline(always)]
    fn apply<'a>(&self, acc: &mut [f32; LANES], win: impl Fn(usize) -> &'a [f32; LANES]) {
        sym_block::<R, LANES>(self.centre, &self.half, acc, win);
    }
    #[inline(always)]
    fn eval<A: Adder>(&self, add: A, s: impl Fn(usize) -> f32) -> f32 {
        let mut acc = self.centre * s(R);
        for t in 0..R {
            let (a, b) = (s(t), s(2 * R - t));
            // Half the mirrored sums through `add`: 2R + 1 multiplies and 2R adds.
            let m = if t < R / 2 { add.add(a, b) } else { a + b };
            acc += self.half[t] * m;
        }
        acc
    }
}

impl<const R: usize> BlockKernel for Anti<R> {
    #[inline(always)]
    fn apply<'a>(&self, acc: &mut [f32; LANES], win: impl Fn(usize) -> &'a [f32; LANES]) {
        antisym_block::<R, LANES>(&self.half, acc, win);
    }
    #[inline(always)]
    fn eval<A: Adder>(&self, _add: A, s: impl Fn(usize) -> f32) -> f32 {
        let mut acc = 0.0f32;
        for t in 0..R {
            acc += self.half[t] * (s(t) - s(2 * R - t));
        }
        acc
    }
}

impl<const N: usize> BlockKernel for Ones<N> {
    #[inline(always)]
    fn apply<'a>(&self, acc: &mut [f32; LANES], win: impl Fn(usize) -> &'a [f32; LANES]) {
        ones_block::<N, LANES>(acc, win);
    }
    #[inline(always)]
    fn eval<A: Adder>(&self, add: A, s: impl Fn(usize) -> f32) -> f32 {
        let mut acc = s(0);
        // Every other add through `add` (the box has no multiplies).
        for t in 1..N {
            acc = if t % 2 == 1 {
                add.add(acc, s(t))
            } else {
                acc + s(t)
            };
        }
        acc
    }
}

/// `LANES` outputs of the `N`-tap kernel `k` correlated with `win` (`LANES + N − 1` samples).
#[inline(always)]
fn correlate_block<K: BlockKernel, const N: usize>(k: &K, win: &[f32]) -> [f32; LANES] {
    let mut acc = [0.0f32; LANES];
    k.apply(&mut acc, |t| {
        // Invariant: t < N, so the window lies inside `win`.
        <&[f32; LANES]>::try_from(&win[t..t + LANES]).expect("window of LANES")
    });
    acc
}

/// [`Taps::correlate_valid`] for a kernel of `N` taps of fixed shape `k` (`taps` is the same
/// kernel, for the tail).
#[inline(always)]
fn correlate_fixed<K: BlockKernel, const N: usize>(
    k: &K,
    taps: &Taps,
    src: &[f32],
    dst: &mut [f32],
) {
    let m = dst.len();
    let src = &src[..m + N - 1];
    let full = m - m % LANES;
    for x in (0..full).step_by(LANES) {
        dst[x..x + LANES].copy_from_slice(&correlate_block::<K, N>(k, &src[x..x + LANES + N - 1]));
    }
    for (i, d) in dst[full..].iter_mut().enumerate() {
        *d = taps.eval(|t| src[full + i + t]);
    }
}

/// [`Taps::correlate_rows`] for a kernel of `N` taps of fixed shape `k`, `pitch` a multiple
/// of [`LANES`] (whole blocks only).
#[inline(always)]
fn correlate_rows_fixed<K: BlockKernel, const N: usize>(
    k: &K,
    src: &[f32],
    stride: usize,
    off: usize,
    h: usize,
    dst: &mut [f32],
    pitch: usize,
) {
    for (y, drow) in dst[..h * pitch].chunks_exact_mut(pitch).enumerate() {
        let s = &src[y * stride + off..][..pitch + N - 1];
        for x in (0..pitch).step_by(LANES) {
            drow[x..x + LANES]
                .copy_from_slice(&correlate_block::<K, N>(k, &s[x..x + LANES + N - 1]));
        }
    }
}

/// [`Taps::dot_rows_with`] for a kernel of `N` taps of fixed shape `k`; `rows.len() == N`.
#[inline(always)]
fn dot_rows_fixed<K: BlockKernel, const N: usize, A: Adder>(
    k: &K,
    add: A,
    rows: &[&[f32]],
    dst: &mut [f32],
) {
    let m = dst.len();
    // Invariant: the caller matched `rows.len() == N`.
    let rows: &[&[f32]; N] = rows.try_into().expect("N rows");
    // (No `array::map`: in an AVX2 copy it may stay an out-of-line call, and the lengths
    // it fixes would be lost to the loops below.)
    let mut sliced: [&[f32]; N] = [&[]; N];
    for t in 0..N {
        sliced[t] = &rows[t][..m];
    }
    let rows = sliced;
    // A plain loop over x: the compiler vectorises it along x (same formula in every lane).
    for x in 0..m {
        dst[x] = k.eval(add, |t| rows[t][x]);
    }
}

/// How [`correlate_rows_grouped`] sweeps a list of kernels over the same rows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum RowGroup {
    /// 9-tap kernels run in one sweep (see [`correlate_rows_grouped`]): at most one box and
    /// [`MAX_SHARED_SYM`] symmetric and [`MAX_SHARED_ANTI`] antisymmetric kernels, by index.
    Shared9 {
        ones: Option<usize>,
        sym: Vec<usize>,
        anti: Vec<usize>,
    },
    /// One kernel alone ([`Taps::correlate_rows`]).
    Single(usize),
}

/// Most symmetric kernels of one [`RowGroup::Shared9`] sweep.
const MAX_SHARED_SYM: usize = 3;
/// Most antisymmetric kernels of one [`RowGroup::Shared9`] sweep.
const MAX_SHARED_ANTI: usize = 2;

/// Groups `taps` for [`correlate_rows_grouped`]: the 9-tap box, symmetric and antisymmetric
/// kernels into shared sweeps (in index order, as many per sweep as it takes), every other
/// kernel alone.
pub(crate) fn row_groups(taps: &[Taps]) -> Vec<RowGroup> {
    let (mut ones, mut sym, mut anti, mut single) = (vec![], vec![], vec![], vec![]);
    for (i, t) in taps.iter().enumerate() {
        match t.fixed() {
            Some(Fixed::Ones9) => ones.push(i),
            Some(Fixed::Sym4(_)) => sym.push(i),
            Some(Fixed::Anti4(_)) => anti.push(i),
            _ => single.push(i),
        }
    }
    let mut groups = Vec::new();
    let (mut ones, mut sym, mut anti) = (&ones[..], &sym[..], &anti[..]);
    while !(ones.is_empty() && sym.is_empty() && anti.is_empty()) {
        let take = |v: &mut &[usize], n: usize| -> Vec<usize> {
            let (a, b) = v.split_at(n.min(v.len()));
            *v = b;
            a.to_vec()
        };
        let (o, s, a) = (
            take(&mut ones, 1),
            take(&mut sym, MAX_SHARED_SYM),
            take(&mut anti, MAX_SHARED_ANTI),
        );
        if o.len() + s.len() + a.len() == 1 {
            single.extend(o.iter().chain(&s).chain(&a));
        } else {
            groups.push(RowGroup::Shared9 {
                ones: o.first().copied(),
                sym: s,
                anti: a,
            });
        }
    }
    groups.extend(single.into_iter().map(RowGroup::Single));
    groups
}

/// [`Taps::correlate_rows`] of every kernel of `taps` over the same `h` rows of `src`
/// (`stride` apart, each padded by `r_max ≥` every kernel's radius): kernel `k` writes row
/// `y` to `planes[k][base + y · pitch..][..pitch]` from `src[y · stride + r_max − r_k..]`,
/// `pitch` a multiple of [`LANES`]. The kernels of a [`RowGroup::Shared9`] group are run in
/// one sweep: each window is loaded once, and the mirrored sums (differences) of a window
/// are formed once for all its symmetric (antisymmetric) kernels. Every output is the value
/// of [`Taps::eval`] as in a separate pass: the same operations on the same operands, in the
/// same order.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn correlate_rows_grouped<Ad: Adder>(
    add: Ad,
    groups: &[RowGroup],
    taps: &[Taps],
    src: &[f32],
    stride: usize,
    r_max: usize,
    h: usize,
    planes: &mut [Vec<f32>],
    base: usize,
    pitch: usize,
) {
    for group in groups {
        match group {
            RowGroup::Single(k) => {
                let t = &taps[*k];
                let dst = &mut planes[*k][base..base + h * pitch];
                t.correlate_rows(src, stride, r_max - t.len() / 2, h, dst, pitch);
            }
            RowGroup::Shared9 { ones, sym, anti } => {
                let rows = SharedRows {
                    src: &src[..(h - 1) * stride + pitch + 2 * r_max],
                    stride,
                    off: r_max - 4,
                    h,
                    base,
                    pitch,
                };
                macro_rules! shared {
                    ($($b:literal, $s:literal, $a:literal);*) => {
                        match (usize::from(ones.is_some()), sym.len(), anti.len()) {
                            $(($b, $s, $a) => rows.run::<$b, $s, $a, SHARED_LANES, Ad>(
                                add, taps, *ones, sym, anti, planes
                            ),)*
                            // Invariant: `row_groups` forms only the shapes above.
                            _ => unreachable!("shared sweep of an unplanned shape"),
                        }
                    };
                }
                shared!(
                    1, 3, 2; 1, 3, 1; 1, 3, 0; 1, 2, 2; 1, 2, 1; 1, 2, 0; 1, 1, 2; 1, 1, 1;
                    1, 1, 0; 1, 0, 2; 1, 0, 1; 0, 3, 2; 0, 3, 1; 0, 3, 0; 0, 2, 2; 0, 2, 1;
                    0, 2, 0; 0, 1, 2; 0, 1, 1; 0, 0, 2
                )
            }
        }
    }
}

/// The rows of one [`RowGroup::Shared9`] sweep of [`correlate_rows_grouped`].
struct SharedRows<'a> {
    src: &'a [f32],
    stride: usize,
    /// Offset of each kernel's window in a source row.
    off: usize,
    h: usize,
    base: usize,
    pitch: usize,
}

/// Outputs per block of a shared sweep: one AVX register (the window of a block, its sums
/// and differences stay in registers; blocks of [`LANES`] would not fit in AVX2's 16
/// registers).
const SHARED_LANES: usize = 8;

impl SharedRows<'_> {
    /// The sweep of `B` (0 or 1) box, `S` symmetric and `A` antisymmetric kernels, in blocks
    /// of `V` outputs (8 or 16; `pitch` is a multiple of both).
    #[inline(always)]
    fn run<const B: usize, const S: usize, const A: usize, const V: usize, Ad: Adder>(
        &self,
        add: Ad,
        taps: &[Taps],
        ones: Option<usize>,
        sym: &[usize],
        anti: &[usize],
        planes: &mut [Vec<f32>],
    ) {
        let mut ks: [Sym<4>; S] = [const {
            Sym {
                centre: 0.0,
                half: [0.0; 4],
            }
        }; S];
        let mut ka: [Anti<4>; A] = [const { Anti { half: [0.0; 4] } }; A];
        for (k, &i) in ks.iter_mut().zip(sym) {
            if let Some(Fixed::Sym4(t)) = taps[i].fixed() {
                *k = t;
            }
        }
        for (k, &i) in ka.iter_mut().zip(anti) {
            if let Some(Fixed::Anti4(t)) = taps[i].fixed() {
                *k = t;
            }
        }
        // The output planes of the group, rows `base..` of `h · pitch` samples.
        let len = self.h * self.pitch;
        let mut db: [&mut [f32]; B] = std::array::from_fn(|_| <&mut [f32]>::default());
        let mut ds: [&mut [f32]; S] = std::array::from_fn(|_| <&mut [f32]>::default());
        let mut da: [&mut [f32]; A] = std::array::from_fn(|_| <&mut [f32]>::default());
        for (i, plane) in planes.iter_mut().enumerate() {
            let slot = if ones == Some(i) {
                db.first_mut()
            } else if let Some(k) = sym.iter().position(|&j| j == i) {
                ds.get_mut(k)
            } else if let Some(k) = anti.iter().position(|&j| j == i) {
                da.get_mut(k)
            } else {
                None
            };
            if let Some(slot) = slot {
                *slot = &mut plane[self.base..self.base + len];
            }
        }
        let nb = self.pitch / V;
        for y in 0..self.h {
            let s = &self.src[y * self.stride + self.off..][..self.pitch + 8];
            let o = y * self.pitch;
            // This row of every output, as blocks (exactly `nb` each).
            let mut rb: [&mut [[f32; V]]; B] = std::array::from_fn(|_| <&mut [_]>::default());
            let mut rs: [&mut [[f32; V]]; S] = std::array::from_fn(|_| <&mut [_]>::default());
            let mut ra: [&mut [[f32; V]]; A] = std::array::from_fn(|_| <&mut [_]>::default());
            for (r, d) in rb.iter_mut().zip(db.iter_mut()) {
                *r = d[o..o + nb * V].as_chunks_mut().0;
            }
            for (r, d) in rs.iter_mut().zip(ds.iter_mut()) {
                *r = d[o..o + nb * V].as_chunks_mut().0;
            }
            for (r, d) in ra.iter_mut().zip(da.iter_mut()) {
                *r = d[o..o + nb * V].as_chunks_mut().0;
            }
            for b in 0..nb {
                let x = b * V;
                // Invariant: x + V ≤ pitch, and the row holds pitch + 8 samples.
                let wnd = &s[x..x + V + 8];
                // Window row `t` borrowed in place (copied into an array of windows, the loads
                // became shuffles of one wide load).
                let win = |t: usize| -> &[f32; V] {
                    // Invariant: t ≤ 8.
                    wnd[t..t + V].try_into().expect("window of V")
                };
                if let Some(r) = rb.first_mut() {
                    // `Ones::<9>` (`s0 + s1 + … + s8`), every other add through `add` (see
                    // [`Adder`]: the sweep has 36 adds and 23 multiplies per sample; 7 of the
                    // adds go through it).
                    let mut acc = *win(0);
                    for t in 1..9 {
                        let w = win(t);
                        for l in 0..V {
                            acc[l] = if t % 2 == 1 {
                                add.add(acc[l], w[l])
                            } else {
                                acc[l] + w[l]
                            };
                        }
                    }
                    r[b] = acc;
                }
                // The mirrored sums and differences of `Sym`'s and `Anti`'s formulas.
                let (mut sum, mut dif) = ([[0.0f32; V]; 4], [[0.0f32; V]; 4]);
                for t in 0..4 {
                    let (a, c) = (win(t), win(8 - t));
                    for l in 0..V {
                        sum[t][l] = if t < 3 {
                            add.add(a[l], c[l])
                        } else {
                            a[l] + c[l]
                        };
                        dif[t][l] = a[l] - c[l];
                    }
                }
                let centre = win(4);
                for (k, r) in ks.iter().zip(rs.iter_mut()) {
                    let mut acc = [0.0f32; V];
                    for l in 0..V {
                        acc[l] = k.centre * centre[l];
                    }
                    for (&kt, st) in k.half.iter().zip(&sum) {
                        for l in 0..V {
                            acc[l] += kt * st[l];
                        }
                    }
                    r[b] = acc;
                }
                for (k, r) in ka.iter().zip(ra.iter_mut()) {
                    let mut acc = [0.0f32; V];
                    for (&kt, dt) in k.half.iter().zip(&dif) {
                        for l in 0..V {
                            acc[l] += kt * dt[l];
                        }
                    }
                    r[b] = acc;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests;
