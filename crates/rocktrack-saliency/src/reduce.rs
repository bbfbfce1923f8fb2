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
#[inline(always)]
pub(crate) fn pyr_down_fused<const N: usize>(
    h: usize,
    w: usize,
    mut fill: impl RowFill<N>,
) -> [Plane; N] {
    let (oh, ow) = (h.div_ceil(2), w.div_ceil(2));
    let mut fused = FusedReduce::<N>::new(h, w);
    let mut outs: [Vec<f32>; N] = std::array::from_fn(|_| Vec::with_capacity(oh * ow));
    for i in 0..oh {
        // Rows are appended as they are produced: no zero-fill of whole planes.
        let rows: [&mut [f32]; N] = outs.each_mut().map(|o| {
            o.resize((i + 1) * ow, 0.0);
            &mut o[i * ow..]
        });
        fused.row(i, rows, &mut fill);
    }
    outs.map(|o| {
        // Invariant: exactly `oh · ow` samples were appended.
        Array2::from_shape_vec((oh, ow), o).expect("oh x ow samples")
    })
}

/// Produces source row `y` of `N` planes on demand (for [`pyr_down_fused`]).
///
/// A trait rather than only closures so that hot producers can mark `fill`
/// `#[inline(always)]` and be compiled into the AVX2 copy of their caller
/// (`rocktrack_core::simd`); closures implement it too.
pub(crate) trait RowFill<const N: usize> {
    /// Writes source row `y` of every plane into `out` (each `w` samples).
    fn fill(&mut self, y: usize, out: [&mut [f32]; N]);
}

impl<const N: usize, F: FnMut(usize, [&mut [f32]; N])> RowFill<N> for F {
    fn fill(&mut self, y: usize, out: [&mut [f32]; N]) {
        self(y, out)
    }
}

/// Row-by-row REDUCE of `N` planes of shape `(h, w)` with a 5-row cache of source rows
/// (see [`pyr_down_fused`]); output rows can be computed in any increasing order, and again
/// after [`FusedReduce::forget`] with a different `fill`.
pub(crate) struct FusedReduce<const N: usize> {
    h: usize,
    /// `cache[slot][channel]`: the source row `cached[slot]`; the rows of one 5-row window
    /// are distinct modulo 5.
    cache: Vec<[Vec<f32>; N]>,
    cached: [usize; 5],
    tmp: Vec<f32>,
    even: Vec<f32>,
    odd: Vec<f32>,
}

impl<const N: usize> FusedReduce<N> {
    pub(crate) fn new(h: usize, w: usize) -> Self {
        Self {
            h,
            cache: (0..5)
                .map(|_| std::array::from_fn(|_| vec![0.0f32; w]))
                .collect(),
            cached: [usize::MAX; 5],
            tmp: vec![0.0f32; w],
            even: Vec::with_capacity(w / 2 + 1),
            odd: Vec::with_capacity(w / 2 + 1),
        }
    }

    /// The source rows output row `i` reads (reflect-101), in kernel order.
    pub(crate) fn window(&self, i: usize) -> [usize; 5] {
        let c = 2 * i as isize;
        [-2, -1, 0, 1, 2].map(|d| reflect101(c + d, self.h))
    }

    /// Output row `i` of every plane into `out` (each `⌈w/2⌉` samples).
    #[inline(always)]
    pub(crate) fn row(&mut self, i: usize, out: [&mut [f32]; N], fill: &mut impl RowFill<N>) {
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
            hpass_even(&self.tmp, orow, &mut self.even, &mut self.odd);
        }
    }
}

/// Horizontal `[1 4 6 4 1]/16` at the even columns of `row`, reflect-101.
#[inline(always)]
fn hpass_even(row: &[f32], out: &mut [f32], even: &mut Vec<f32>, odd: &mut Vec<f32>) {
    let w = row.len();
    let tap = |c: isize| row[reflect101(c, w)];
    let at = |j: usize| {
        let c = 2 * j as isize;
        ((tap(c - 2) + tap(c + 2)) + 4.0 * (tap(c - 1) + tap(c + 1)) + 6.0 * tap(c)) * (1.0 / 16.0)
    };
    let ow = out.len();
    // Interior columns 2j − 2 ≥ 0 and 2j + 2 ≤ w − 1 read the row directly.
    let j_lo = 1.min(ow);
    let j_hi = if w >= 3 {
        ((w - 3) / 2 + 1).clamp(j_lo, ow)
    } else {
        j_lo
    };
    for (j, o) in out.iter_mut().enumerate().take(j_lo) {
        *o = at(j);
    }
    if j_hi > j_lo {
        // out[j] = (E[j−1] + E[j+1]) + 4·(O[j−1] + O[j]) + 6·E[j] with E, O the even and odd
        // samples: contiguous slices, so the loop vectorises.
        let n = j_hi - j_lo;
        even.resize(row.len().div_ceil(2), 0.0);
        odd.resize(row.len() / 2, 0.0);
        for ((e, o), pair) in even.iter_mut().zip(odd.iter_mut()).zip(row.chunks_exact(2)) {
            *e = pair[0];
            *o = pair[1];
        }
        if row.len() % 2 == 1 {
            even[row.len() / 2] = row[row.len() - 1];
        }
        let (em, e0, ep) = (&even[j_lo - 1..], &even[j_lo..], &even[j_lo + 1..]);
        let (om, o0) = (&odd[j_lo - 1..], &odd[j_lo..]);
        let it = out[j_lo..j_hi]
            .iter_mut()
            .zip(em)
            .zip(e0)
            .zip(ep)
            .zip(om)
            .zip(o0)
            .take(n);
        for (((((o, &em), &e0), &ep), &om), &o0) in it {
            *o = ((em + ep) + 4.0 * (om + o0) + 6.0 * e0) * (1.0 / 16.0);
        }
    }
    for (j, o) in out.iter_mut().enumerate().skip(j_hi) {
        *o = at(j);
    }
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
}
