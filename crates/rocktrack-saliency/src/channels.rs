//! Input channels of the Itti–Koch–Niebur model (Itti, Koch & Niebur 1998 §2.1; spec §1.1):
//! intensity, the colour-normalisation mask and the broadly tuned R, G, B, Y channels.

use ndarray::{Array2, ArrayView2, Zip};
use rocktrack_core::{Mask, Plane, row_slice};

use crate::params::ColourMask;
use rocktrack_pyramid::{RowFill, pyr_down_rows, reflect101};

/// The broadly tuned colour channels `R, G, B, Y` of one pixel, each clamped at 0, from
/// intensity-normalised `r, g, b` (Itti 1998 §2.1):
/// `R = r − (g+b)/2`, `G = g − (r+b)/2`, `B = b − (r+g)/2`, `Y = (r+g)/2 − |r−g|/2 − b`.
#[inline(always)]
pub fn broadly_tuned(r: f32, g: f32, b: f32) -> [f32; 4] {
    let big_r = r - (g + b) * 0.5;
    let big_g = g - (r + b) * 0.5;
    let big_b = b - (r + g) * 0.5;
    let big_y = (r + g) * 0.5 - (r - g).abs() * 0.5 - b;
    [
        big_r.max(0.0),
        big_g.max(0.0),
        big_b.max(0.0),
        big_y.max(0.0),
    ]
}

/// The colour-normalisation mask: `true` where colour is divided by intensity.
///
/// Decided on the channel sum `Σ = r + g + b`: relative keeps `10·Σ > max(Σ)` (max over the
/// whole frame), absolute keeps `10·Σ > 765` (`I > 25.5`). Evaluated in `f32`, which is exact
/// for integer-valued samples up to 255 (8-bit input): spec §1.1 warns that the float form
/// `I > max(I)/10` flips pixels lying exactly on the threshold.
///
/// # Panics
/// If the three planes differ in shape.
pub fn colour_mask(
    r: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    b: ArrayView2<'_, f32>,
    mode: ColourMask,
) -> Mask {
    let limit = mask_limit(r, g, b, mode);
    let mut mask = Mask::from_elem(r.dim(), false);
    Zip::from(&mut mask)
        .and(r)
        .and(g)
        .and(b)
        .for_each(|m, &r, &g, &b| *m = 10.0 * (r + g + b) > limit);
    mask
}

/// Intensity of an RGB frame, `(r + g + b) / 3`.
pub fn intensity(r: ArrayView2<'_, f32>, g: ArrayView2<'_, f32>, b: ArrayView2<'_, f32>) -> Plane {
    let mut out = Array2::<f32>::zeros(r.dim());
    Zip::from(&mut out)
        .and(r)
        .and(g)
        .and(b)
        .for_each(|o, &r, &g, &b| *o = (r + g + b) / 3.0);
    out
}

/// Level-0 intensity `I = (r + g + b)/3` and the opponent planes `R − G` and `B − Y` (the
/// only colour quantities the model needs: pyramids are linear, so the pyramid of `R − G` is
/// the difference of the pyramids of `R` and `G`).
pub(crate) struct Opponents {
    pub(crate) intensity: Plane,
    pub(crate) red_green: Plane,
    pub(crate) blue_yellow: Plane,
}

/// Computes intensity and the opponent planes at level 0.
pub(crate) fn opponents(
    r: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    b: ArrayView2<'_, f32>,
    mode: ColourMask,
) -> Opponents {
    let limit = mask_limit(r, g, b, mode);
    let (h, w) = r.dim();
    let mut planes: [Plane; 3] = std::array::from_fn(|_| Array2::<f32>::zeros((h, w)));
    let (mut sr, mut sg, mut sb) = (Vec::new(), Vec::new(), Vec::new());
    for y in 0..h {
        let rr = row_slice(r, y, &mut sr);
        let gg = row_slice(g, y, &mut sg);
        let bb = row_slice(b, y, &mut sb);
        let [pi, prg, pby] = &mut planes;
        let mut ri = pi.row_mut(y);
        let mut rrg = prg.row_mut(y);
        let mut rby = pby.row_mut(y);
        // Invariant: rows of freshly allocated planes are contiguous.
        opponent_row(
            rr,
            gg,
            bb,
            limit,
            [
                ri.as_slice_mut().expect("contiguous"),
                rrg.as_slice_mut().expect("contiguous"),
                rby.as_slice_mut().expect("contiguous"),
            ],
        );
    }
    let [intensity, red_green, blue_yellow] = planes;
    Opponents {
        intensity,
        red_green,
        blue_yellow,
    }
}

/// Level 1 of the intensity, `R − G` and `B − Y` pyramids, computed row by row from the
/// frame without storing the level-0 planes (identical to REDUCE of [`opponents`]).
///
/// The relative mask needs the frame's largest channel sum before any pixel can be decided,
/// which would take a pass of its own over the whole frame (memory bound: the frame is
/// 3.7 MB of `f32` at 640×480). Instead one pass computes every row as if no pixel were
/// masked, while collecting the largest sum and each row's smallest; afterwards only the
/// output rows whose 5-row window holds a masked pixel are computed again with the true
/// limit. Unmasked pixels get bit-for-bit the same values either way, so the result equals
/// the two-pass computation exactly; on natural terrain a few percent of rows are redone.
pub(crate) fn level1_opponents(
    r: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    b: ArrayView2<'_, f32>,
    mode: ColourMask,
) -> [Plane; 3] {
    rocktrack_kernels::simd::dispatch(Level1 { r, g, b, mode })
}

/// [`level1_opponents`] as a [`Kernel`](rocktrack_kernels::simd::Kernel), so its loops are also
/// compiled for AVX2.
struct Level1<'a> {
    r: ArrayView2<'a, f32>,
    g: ArrayView2<'a, f32>,
    b: ArrayView2<'a, f32>,
    mode: ColourMask,
}

impl rocktrack_kernels::simd::Kernel for Level1<'_> {
    type Output = [Plane; 3];

    #[inline(always)]
    fn run(self) -> [Plane; 3] {
        level1_opponents_inline(self.r, self.g, self.b, self.mode)
    }
}

/// The body of [`level1_opponents`].
#[inline(always)]
fn level1_opponents_inline(
    r: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    b: ArrayView2<'_, f32>,
    mode: ColourMask,
) -> [Plane; 3] {
    let (h, w) = r.dim();
    let rows = RgbRows::new(r, g, b);
    let limit = match mode {
        ColourMask::Absolute => ABSOLUTE_LIMIT,
        ColourMask::Relative => {
            let mut pass = Unmasked {
                rows,
                stats: SumStats::new(h),
            };
            let mut planes = pyr_down_rows(h, w, &mut pass);
            let limit = pass.stats.max();
            // Output rows whose window holds a pixel with `10·Σ ≤ limit` (or a NaN sum).
            let masked: Vec<bool> = pass
                .stats
                .row_min
                .iter()
                .map(|&lo| (10.0 * lo).partial_cmp(&limit) != Some(std::cmp::Ordering::Greater))
                .collect();
            if masked.iter().any(|&m| m) {
                redo_masked(&mut planes, &mut pass.rows, &masked, limit, (h, w));
            }
            return planes;
        }
    };
    pyr_down_rows(h, w, Masked { rows, limit })
}

/// Recomputes, with the true `limit`, the level-1 samples whose 5×5 window holds a masked
/// pixel (`!(10·Σ > limit)`, NaN included) in one of the source rows flagged in `masked`.
///
/// Masked pixels come in small clusters (shadows: a few pixels wide), so rather than whole
/// rows only the affected output columns are redone: a source pixel at column `x` is read by
/// the outputs `j` with `|2j − x| ≤ 2` (reflected border taps included). For each such output
/// row the five window rows are recomputed over the column span those outputs read and the
/// outputs are formed with the same operations, in the same order, as REDUCE's vertical
/// and horizontal passes, so every sample equals the two-pass computation bit for bit.
#[inline(always)]
fn redo_masked(
    planes: &mut [Plane; 3],
    rows: &mut RgbRows<'_>,
    masked: &[bool],
    limit: f32,
    (h, w): (usize, usize),
) {
    let ow = w.div_ceil(2);
    // Column span of the masked pixels of each flagged source row.
    let spans: Vec<Option<(usize, usize)>> = (0..h)
        .map(|y| {
            if !masked[y] {
                return None;
            }
            let [r, g, b] = rows.row(y);
            if u32::try_from(w).is_err() {
                return Some((0, w - 1));
            }
            // First and last masked column as per-lane u32 minima and maxima of selects
            // (vectorises, unlike a search or a usize reduction).
            let (mut lo, mut hi) = ([u32::MAX; 8], [0u32; 8]);
            let n8 = w / 8 * 8;
            let (rc, gc, bc) = (
                r[..n8].as_chunks::<8>().0,
                g[..n8].as_chunks::<8>().0,
                b[..n8].as_chunks::<8>().0,
            );
            for (k, ((r8, g8), b8)) in rc.iter().zip(gc).zip(bc).enumerate() {
                for l in 0..8 {
                    // Masked unless `10·Σ > limit` (so a NaN sum is masked).
                    let kept = 10.0 * (r8[l] + g8[l] + b8[l]) > limit;
                    // Lossless: `w` fits in u32 (checked above).
                    let x = (k * 8 + l) as u32;
                    lo[l] = lo[l].min(if kept { u32::MAX } else { x });
                    hi[l] = hi[l].max(if kept { 0 } else { x });
                }
            }
            for x in n8..w {
                let kept = 10.0 * (r[x] + g[x] + b[x]) > limit;
                if !kept {
                    // Lossless, as above.
                    lo[0] = lo[0].min(x as u32);
                    hi[0] = hi[0].max(x as u32);
                }
            }
            let (lo, hi) = (lo.iter().min(), hi.iter().max());
            let (lo, hi) = (*lo.unwrap_or(&u32::MAX), *hi.unwrap_or(&0));
            (lo <= hi).then_some((lo as usize, hi as usize))
        })
        .collect();
    let mut seg: [[Vec<f32>; 3]; 5] = Default::default();
    let mut vert: [Vec<f32>; 3] = Default::default();
    for i in 0..h.div_ceil(2) {
        let c = 2 * i as isize;
        let window = [-2, -1, 0, 1, 2].map(|d| reflect101(c + d, h));
        let Some((xlo, xhi)) = window
            .iter()
            .filter_map(|&y| spans[y])
            .reduce(|(a, b), (c, d)| (a.min(c), b.max(d)))
        else {
            continue;
        };
        // Outputs reading a column in `xlo ..= xhi`, and the source columns they read
        // (reflected taps at the borders fall inside this span too).
        let (jlo, jhi) = (xlo.saturating_sub(1) / 2, ((xhi + 2) / 2).min(ow - 1));
        let (xa, xb) = ((2 * jlo).saturating_sub(2), (2 * jhi + 2).min(w - 1));
        let n = xb - xa + 1;
        for (k, &y) in window.iter().enumerate() {
            let [r, g, b] = rows.row(y);
            let out = seg[k].each_mut().map(|v| {
                v.resize(n, 0.0);
                v.as_mut_slice()
            });
            opponent_row(&r[xa..=xb], &g[xa..=xb], &b[xa..=xb], limit, out);
        }
        for (ch, v) in vert.iter_mut().enumerate() {
            let [a, b, m, d, e] = [0, 1, 2, 3, 4].map(|k| &seg[k][ch][..n]);
            v.clear();
            v.extend(
                a.iter()
                    .zip(b)
                    .zip(m)
                    .zip(d)
                    .zip(e)
                    .map(|((((&a, &b), &m), &d), &e)| {
                        ((a + e) + 4.0 * (b + d) + 6.0 * m) * (1.0 / 16.0)
                    }),
            );
        }
        for (plane, v) in planes.iter_mut().zip(&vert) {
            let tap = |x: isize| v[reflect101(x, w) - xa];
            for j in jlo..=jhi {
                let c = 2 * j as isize;
                plane[[i, j]] =
                    ((tap(c - 2) + tap(c + 2)) + 4.0 * (tap(c - 1) + tap(c + 1)) + 6.0 * tap(c))
                        * (1.0 / 16.0);
            }
        }
    }
}

/// Rows of the three input planes as slices (copied to scratch rows when not contiguous).
struct RgbRows<'a> {
    planes: [ArrayView2<'a, f32>; 3],
    scratch: [Vec<f32>; 3],
}

impl<'a> RgbRows<'a> {
    fn new(r: ArrayView2<'a, f32>, g: ArrayView2<'a, f32>, b: ArrayView2<'a, f32>) -> Self {
        Self {
            planes: [r, g, b],
            scratch: Default::default(),
        }
    }

    #[inline(always)]
    fn row(&mut self, y: usize) -> [&[f32]; 3] {
        let [sr, sg, sb] = &mut self.scratch;
        let [r, g, b] = self.planes;
        [
            row_slice(r, y, sr),
            row_slice(g, y, sg),
            row_slice(b, y, sb),
        ]
    }
}

/// Rows of `I`, `R − G`, `B − Y` under a known mask limit.
struct Masked<'a> {
    rows: RgbRows<'a>,
    limit: f32,
}

impl RowFill<3> for Masked<'_> {
    #[inline(always)]
    fn fill(&mut self, y: usize, out: [&mut [f32]; 3]) {
        let [r, g, b] = self.rows.row(y);
        opponent_row(r, g, b, self.limit, out);
    }
}

/// Rows computed as if unmasked, collecting the sum statistics on the way.
struct Unmasked<'a> {
    rows: RgbRows<'a>,
    stats: SumStats,
}

impl RowFill<3> for &mut Unmasked<'_> {
    #[inline(always)]
    fn fill(&mut self, y: usize, out: [&mut [f32]; 3]) {
        let [r, g, b] = self.rows.row(y);
        let bits = opponent_row_unmasked(r, g, b, out);
        self.stats.add_row(y, bits, [r, g, b]);
    }
}

/// Right-hand side of `10·Σ > limit` for [`ColourMask::Absolute`] (`I > 25.5`).
const ABSOLUTE_LIMIT: f32 = 765.0;

/// The largest channel sum of a frame (NaN skipped, exactly as [`mask_limit`]) and each
/// row's smallest (NaN counted as −∞, so a row with a NaN sum counts as masked).
struct SumStats {
    max: f32,
    row_min: Vec<f32>,
}

/// Bit pattern of `+∞`: non-negative floats above it are NaN.
const INF_BITS: i32 = 0x7f80_0000;

impl SumStats {
    fn new(h: usize) -> Self {
        Self {
            max: f32::NEG_INFINITY,
            row_min: vec![f32::INFINITY; h],
        }
    }

    /// Adds row `y` from the smallest and largest bit pattern of its sums (as `i32`, see
    /// [`opponent_row_unmasked`]); `rgb` is the row itself, read again only in the rare case
    /// that those do not decide.
    ///
    /// For floats from `+0` to `+∞` the `i32` order of the bit patterns is the numeric order,
    /// so a row whose patterns all lie in `0 ..= INF_BITS` has its float minimum and maximum
    /// exactly at those patterns. A negative sum, `−0`, or a NaN falls outside; such a row
    /// is scanned again with the float comparisons.
    #[inline(always)]
    fn add_row(&mut self, y: usize, (lo, hi): (i32, i32), [r, g, b]: [&[f32]; 3]) {
        let (min, max) = if lo >= 0 && hi <= INF_BITS {
            (f32::from_bits(lo as u32), f32::from_bits(hi as u32))
        } else {
            let (mut min, mut max) = (f32::INFINITY, f32::NEG_INFINITY);
            for ((&r, &g), &b) in r.iter().zip(g).zip(b) {
                let s = r + g + b;
                max = if s > max { s } else { max };
                let v = if s.is_nan() { f32::NEG_INFINITY } else { s };
                min = if v < min { v } else { min };
            }
            (min, max)
        };
        self.max = if max > self.max { max } else { self.max };
        self.row_min[y] = min;
    }

    /// The largest sum; only compared with (`10·Σ > limit`), where the sign of a zero
    /// cannot matter.
    fn max(&self) -> f32 {
        self.max
    }
}

/// [`opponent_row`] with every pixel unmasked; returns the smallest and largest bit pattern
/// of the channel sums read as `i32` (for [`SumStats::add_row`]: integer minima and maxima
/// vectorise inside this loop, float ones would not).
#[inline(always)]
fn opponent_row_unmasked(
    r: &[f32],
    g: &[f32],
    b: &[f32],
    [oi, org, oby]: [&mut [f32]; 3],
) -> (i32, i32) {
    let it = r
        .iter()
        .zip(g)
        .zip(b)
        .zip(oi.iter_mut())
        .zip(org.iter_mut())
        .zip(oby.iter_mut());
    let (mut lo, mut hi) = (i32::MAX, i32::MIN);
    for (((((&rv, &gv), &bv), i), rg), by) in it {
        let ([vi, vrg, vby], bits) = opponent_unmasked(rv, gv, bv);
        lo = lo.min(bits);
        hi = hi.max(bits);
        (*i, *rg, *by) = (vi, vrg, vby);
    }
    (lo, hi)
}

/// Intensity, `R − G` and `B − Y` of one pixel as if unmasked, and the bit pattern of its
/// channel sum read as `i32`.
/// Pixels with a zero or non-finite sum get non-finite chroma here: they are always masked
/// (`10·Σ ≤ limit` or NaN), so their rows are recomputed.
#[inline(always)]
fn opponent_unmasked(r: f32, g: f32, b: f32) -> ([f32; 3], i32) {
    let sum = r + g + b;
    let inv = 3.0 / sum;
    let [big_r, big_g, big_b, big_y] = broadly_tuned(r * inv, g * inv, b * inv);
    (
        [sum * (1.0 / 3.0), big_r - big_g, big_b - big_y],
        sum.to_bits() as i32,
    )
}

/// Intensity, `R − G` and `B − Y` of one pixel. A masked pixel (`10·Σ ≤ limit`) gets zero
/// chroma; the reciprocal computed there (possibly infinite for black pixels) is discarded by
/// the select, so no NaN can reach the output (the spec §1.1 guard).
#[inline(always)]
fn opponent(r: f32, g: f32, b: f32, limit: f32) -> [f32; 3] {
    let sum = r + g + b;
    let keep = 10.0 * sum > limit;
    let inv = if keep { 3.0 / sum } else { 0.0 };
    let [big_r, big_g, big_b, big_y] = broadly_tuned(r * inv, g * inv, b * inv);
    [sum * (1.0 / 3.0), big_r - big_g, big_b - big_y]
}

/// One row of `I`, `R − G`, `B − Y` ([`opponent`] of each pixel).
#[inline(always)]
fn opponent_row(r: &[f32], g: &[f32], b: &[f32], limit: f32, [oi, org, oby]: [&mut [f32]; 3]) {
    let it = r
        .iter()
        .zip(g)
        .zip(b)
        .zip(oi.iter_mut())
        .zip(org.iter_mut())
        .zip(oby.iter_mut());
    for (((((&rv, &gv), &bv), i), rg), by) in it {
        [*i, *rg, *by] = opponent(rv, gv, bv, limit);
    }
}

/// Right-hand side of `10·Σ > limit`.
fn mask_limit(
    r: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    b: ArrayView2<'_, f32>,
    mode: ColourMask,
) -> f32 {
    match mode {
        ColourMask::Absolute => ABSOLUTE_LIMIT,
        ColourMask::Relative => {
            let mut max = [f32::NEG_INFINITY; 8];
            let w = r.ncols();
            let (mut sr, mut sg, mut sb) = (Vec::new(), Vec::new(), Vec::new());
            for y in 0..r.nrows() {
                let rr = row_slice(r, y, &mut sr);
                let gg = row_slice(g, y, &mut sg);
                let bb = row_slice(b, y, &mut sb);
                // Eight lanes with a plain compare-select vectorise; NaN samples are skipped.
                let n8 = w / 8 * 8;
                // Fixed-size chunks: no per-sample bounds checks, so the loop vectorises.
                let (rc, gc, bc) = (
                    rr[..n8].as_chunks::<8>().0,
                    gg[..n8].as_chunks::<8>().0,
                    bb[..n8].as_chunks::<8>().0,
                );
                for ((r8, g8), b8) in rc.iter().zip(gc).zip(bc) {
                    for k in 0..8 {
                        let s = r8[k] + g8[k] + b8[k];
                        max[k] = if s > max[k] { s } else { max[k] };
                    }
                }
                for x in n8..w {
                    let s = rr[x] + gg[x] + bb[x];
                    max[0] = if s > max[0] { s } else { max[0] };
                }
            }
            max.iter().fold(f32::NEG_INFINITY, |m, &v| m.max(v))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The plain two-pass definition: the frame's limit first, then every row masked.
    fn level1_two_pass(
        r: ArrayView2<'_, f32>,
        g: ArrayView2<'_, f32>,
        b: ArrayView2<'_, f32>,
        mode: ColourMask,
    ) -> [Plane; 3] {
        let limit = mask_limit(r, g, b, mode);
        pyr_down_rows(r.nrows(), r.ncols(), |y, out: [&mut [f32]; 3]| {
            let row = |p: ArrayView2<'_, f32>| p.row(y).to_vec();
            opponent_row(&row(r), &row(g), &row(b), limit, out);
        })
    }

    fn assert_bits_equal(a: &[Plane; 3], b: &[Plane; 3]) {
        for (pa, pb) in a.iter().zip(b) {
            assert_eq!(pa.dim(), pb.dim());
            for (x, y) in pa.iter().zip(pb.iter()) {
                assert_eq!(x.to_bits(), y.to_bits(), "{x} vs {y}");
            }
        }
    }

    /// Sets pixel `(y, x)` to a dark orange `(v, v/2, 0)`: coloured, so masking it changes
    /// its chroma.
    fn darken(planes: &mut [Plane; 3], y: usize, x: usize, v: f32) {
        for (p, k) in planes.iter_mut().zip([1.0, 0.5, 0.0]) {
            p[[y, x]] = k * v;
        }
    }

    /// A textured frame with dark pixels (masked under the relative rule) at `dark`.
    fn frame_with_dark(h: usize, w: usize, dark: &[(usize, usize, f32)]) -> [Plane; 3] {
        let mut planes = [17usize, 5, 13].map(|k| {
            Plane::from_shape_fn((h, w), |(y, x)| {
                (40 + (x * k + y * 31 + x * y) % 200) as f32
            })
        });
        for &(y, x, v) in dark {
            darken(&mut planes, y, x, v);
        }
        planes
    }

    #[test]
    fn single_pass_level1_equals_the_two_pass_definition() {
        // (height, width, dark pixels `(y, x, level)`).
        type Case = (usize, usize, Vec<(usize, usize, f32)>);
        let cases: Vec<Case> = vec![
            (1, 1, vec![]),
            (1, 1, vec![(0, 0, 0.0)]),
            (1, 9, vec![(0, 4, 8.0)]),
            (9, 1, vec![(8, 0, 4.0)]),
            (2, 2, vec![(1, 1, 0.0)]),
            (48, 64, vec![]),
            // Black pixels, a near-threshold one, at the borders and inside.
            (
                48,
                64,
                vec![(0, 0, 0.0), (47, 63, 6.0), (20, 30, 2.0), (21, 30, 20.0)],
            ),
            // Odd width, dark pixels next to both borders (the reflected taps).
            (
                13,
                21,
                vec![
                    (5, 20, 3.0),
                    (6, 1, 3.0),
                    (7, 2, 3.0),
                    (12, 19, 3.0),
                    (0, 0, 3.0),
                ],
            ),
            // A whole dark row and a NaN pixel.
            (
                37,
                53,
                (0..53)
                    .map(|x| (12, x, 9.0))
                    .chain([(30, 7, f32::NAN)])
                    .collect(),
            ),
            // Every pixel black: everything masked.
            (
                7,
                11,
                (0..7)
                    .flat_map(|y| (0..11).map(move |x| (y, x, 0.0)))
                    .collect(),
            ),
            // Rows the bit-pattern statistics cannot decide, each holding the frame's
            // brightest pixel (sum 900), so a wrong maximum moves the limit and flips the
            // pixel of sum 79.5: a NaN; a negative sample; −0 and +∞ (sums stay +0 and +∞).
            (
                20,
                33,
                vec![(5, 3, f32::NAN), (5, 20, 600.0), (11, 4, 53.0)],
            ),
            (20, 33, vec![(5, 3, -3.0), (5, 20, 600.0), (11, 4, 53.0)]),
            (
                20,
                33,
                vec![(9, 0, -0.0), (14, 32, -f32::NAN), (17, 16, f32::INFINITY)],
            ),
            // Every sum negative: the largest is the one nearest zero (pixel (0, 0)), which
            // is the only pixel a wrong limit would keep.
            (
                6,
                10,
                (0..6)
                    .flat_map(|y| (0..10).map(move |x| (y, x, -((y * 10 + x) as f32) - 0.5)))
                    .collect(),
            ),
        ];
        for (h, w, dark) in cases {
            let [r, g, b] = frame_with_dark(h, w, &dark);
            for mode in [ColourMask::Relative, ColourMask::Absolute] {
                let fast = level1_opponents(r.view(), g.view(), b.view(), mode);
                let plain = level1_two_pass(r.view(), g.view(), b.view(), mode);
                assert_bits_equal(&fast, &plain);
                // Transposed: rows that are not contiguous (no pair steps, scratch rows).
                let fast = level1_opponents(r.t(), g.t(), b.t(), mode);
                let plain = level1_two_pass(r.t(), g.t(), b.t(), mode);
                assert_bits_equal(&fast, &plain);
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn single_pass_level1_matches_on_random_frames(
            frame in rocktrack_testkit::arb_rgb_frame(24, 24),
            dark in proptest::collection::vec((0usize..24, 0usize..24, 0.0f32..30.0), 0..6),
        ) {
            let (h, w) = frame.dim();
            let mut planes = [frame.r().to_owned(), frame.g().to_owned(), frame.b().to_owned()];
            for (y, x, v) in dark {
                darken(&mut planes, y % h, x % w, v);
            }
            let [r, g, b] = planes;
            let fast = level1_opponents(r.view(), g.view(), b.view(), ColourMask::Relative);
            let plain = level1_two_pass(r.view(), g.view(), b.view(), ColourMask::Relative);
            assert_bits_equal(&fast, &plain);
        }
    }

    #[test]
    fn black_pixels_never_divide() {
        let z = Plane::zeros((2, 2));
        let o = opponents(z.view(), z.view(), z.view(), ColourMask::Relative);
        assert!(
            o.red_green
                .iter()
                .chain(o.blue_yellow.iter())
                .all(|v| *v == 0.0)
        );
    }

    #[test]
    fn fused_level1_equals_reduce_of_level0() {
        let (h, w) = (13, 22);
        let r = Plane::from_shape_fn((h, w), |(y, x)| ((x * 37 + y * 11) % 256) as f32);
        let g = Plane::from_shape_fn((h, w), |(y, x)| ((x * 5 + y * 71) % 256) as f32);
        let b = Plane::from_shape_fn((h, w), |(y, x)| ((x * 13 + y * 3 + 40) % 256) as f32);
        let o = opponents(r.view(), g.view(), b.view(), ColourMask::Relative);
        let fused = level1_opponents(r.view(), g.view(), b.view(), ColourMask::Relative);
        // Same REDUCE up to float rounding (the planes are not integer-valued).
        for (f, level0) in fused
            .iter()
            .zip([&o.intensity, &o.red_green, &o.blue_yellow])
        {
            let reference = rocktrack_pyramid::pyr_down(level0.view());
            let scale = reference.iter().fold(1.0f32, |m, v| m.max(v.abs()));
            let d = f
                .iter()
                .zip(reference.iter())
                .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
            assert!(d <= 1e-6 * scale, "{d}");
        }
        // The mask agrees with the public helper.
        let m = colour_mask(r.view(), g.view(), b.view(), ColourMask::Relative);
        let zero = m
            .indexed_iter()
            .filter(|(_, k)| !**k)
            .all(|((y, x), _)| o.red_green[[y, x]] == 0.0 && o.blue_yellow[[y, x]] == 0.0);
        assert!(zero);
    }
}
