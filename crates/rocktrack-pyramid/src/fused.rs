//! REDUCE of planes whose rows are produced on demand ([`pyr_down_rows`]), for callers that
//! compute a level-0 plane only to reduce it (saliency's colour opponents): each source row is
//! produced once into a 5-row cache, so the level-0 planes are never stored whole.
//!
//! The arithmetic is the `[1 4 6 4 1]/16` REDUCE of spec §1.2 with reflect-101 borders, as a
//! vertical pass then a horizontal pass, each `((a + e) + 4·(b + d) + 6·m) · (1/16)`: on
//! integer-valued inputs it equals [`crate::pyr_down`] exactly (both are exact), elsewhere the
//! two differ by rounding only ([`crate::pyr_down`] multiplies once by `1/256`, as OpenCV).

use ndarray::Array2;
use rocktrack_core::Plane;

use crate::reflect101;

/// Produces source row `y` of `N` planes on demand (for [`pyr_down_rows`]).
///
/// A trait rather than only closures so that hot producers can mark `fill`
/// `#[inline(always)]` and be compiled into the AVX2 copy of their caller
/// (`rocktrack_kernels::simd`); closures implement it too.
pub trait RowFill<const N: usize> {
    /// Writes source row `y` of every plane into `out` (each `w` samples).
    fn fill(&mut self, y: usize, out: [&mut [f32]; N]);
}

impl<const N: usize, F: FnMut(usize, [&mut [f32]; N])> RowFill<N> for F {
    fn fill(&mut self, y: usize, out: [&mut [f32]; N]) {
        self(y, out)
    }
}

/// REDUCE (`⌈h/2⌉ × ⌈w/2⌉`, see the module docs) of `N` planes of shape `(h, w)` whose rows
/// are produced by `fill(y, rows)`, each source row once.
///
/// ```
/// use rocktrack_core::Plane;
/// use rocktrack_pyramid::{pyr_down, pyr_down_rows};
///
/// let p = Plane::from_shape_fn((9, 14), |(y, x)| ((x * 37 + y * 91) % 256) as f32);
/// let [q] = pyr_down_rows(9, 14, |y: usize, [row]: [&mut [f32]; 1]| {
///     row.iter_mut().zip(p.row(y)).for_each(|(d, &v)| *d = v);
/// });
/// assert_eq!(q, pyr_down(p.view())); // integer inputs: both exact
/// ```
#[inline(always)]
pub fn pyr_down_rows<const N: usize>(h: usize, w: usize, mut fill: impl RowFill<N>) -> [Plane; N] {
    let (oh, ow) = (h.div_ceil(2), w.div_ceil(2));
    let mut fused = FusedReduce::<N>::new(h, w);
    let mut outs: [Vec<f32>; N] = std::array::from_fn(|_| Vec::with_capacity(oh * ow));
    // Rows are appended as they are produced: no zero-fill of the planes.
    for i in 0..oh {
        fused.row(i, outs.each_mut(), &mut fill);
    }
    outs.map(|o| {
        // Invariant: exactly `oh · ow` samples were appended.
        Array2::from_shape_vec((oh, ow), o).expect("oh x ow samples")
    })
}

/// Row-by-row REDUCE of `N` planes of shape `(h, w)` with a 5-row cache of source rows
/// (see [`pyr_down_rows`]); output rows can be computed in any increasing order.
struct FusedReduce<const N: usize> {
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
    fn new(h: usize, w: usize) -> Self {
        Self {
            h,
            cache: (0..5)
                .map(|_| std::array::from_fn(|_| vec![0.0f32; w]))
                .collect(),
            cached: [usize::MAX; 5],
            tmp: vec![0.0f32; w],
            even: Vec::with_capacity(w.div_ceil(2) + 2),
            odd: Vec::with_capacity(w.div_ceil(2) + 1),
        }
    }

    /// Appends output row `i` of every plane to `out` (`⌈w/2⌉` samples each).
    #[inline(always)]
    fn row(&mut self, i: usize, out: [&mut Vec<f32>; N], fill: &mut impl RowFill<N>) {
        let c = 2 * i as isize;
        let rows = [-2, -1, 0, 1, 2].map(|d| reflect101(c + d, self.h));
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

/// Horizontal `[1 4 6 4 1]/16` at the even columns of `row`, reflect-101, appended to `out`
/// (`⌈w/2⌉` samples).
///
/// The even and odd samples are split into `even`/`odd` with one reflected sample of padding
/// on each side (`even[k] = row[2(k−1)]`, `odd[k] = row[2(k−1)+1]`, reflect-101 outside the
/// row), so every output, the border ones included, is the same contiguous expression
/// `((E[j−1] + E[j+1]) + 4·(O[j−1] + O[j]) + 6·E[j])/16`: one loop that vectorises, with the
/// taps and operations of the reflect-101 definition.
#[inline(always)]
fn hpass_even(row: &[f32], out: &mut Vec<f32>, even: &mut Vec<f32>, odd: &mut Vec<f32>) {
    let w = row.len();
    let ow = w.div_ceil(2);
    if w == 0 {
        return;
    }
    even.resize(ow + 2, 0.0);
    odd.resize(ow + 1, 0.0);
    for ((e, o), pair) in even[1..]
        .iter_mut()
        .zip(odd[1..].iter_mut())
        .zip(row.chunks_exact(2))
    {
        *e = pair[0];
        *o = pair[1];
    }
    let tap = |c: isize| row[reflect101(c, w)];
    if w % 2 == 1 {
        even[ow] = row[w - 1];
        // Odd column w lies past the end: reflects to w − 2.
        odd[ow] = tap(w as isize);
    }
    even[0] = tap(-2);
    odd[0] = tap(-1);
    even[ow + 1] = tap(2 * ow as isize);
    // Extended: no zero-fill (the AVX2 copy inlines this loop).
    let (em, e0, ep) = (&even[..ow], &even[1..=ow], &even[2..ow + 2]);
    let (om, o0) = (&odd[..ow], &odd[1..=ow]);
    let it = em.iter().zip(e0).zip(ep).zip(om).zip(o0);
    out.extend(it.map(|((((&em, &e0), &ep), &om), &o0)| {
        ((em + ep) + 4.0 * (om + o0) + 6.0 * e0) * (1.0 / 16.0)
    }));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(h: usize, w: usize) -> Plane {
        Plane::from_shape_fn((h, w), |(y, x)| ((x * 37 + y * 91 + x * y) % 256) as f32)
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
            let mut out = vec![-1.0f32];
            hpass_even(&row, &mut out, &mut even, &mut odd);
            assert_eq!(out.remove(0), -1.0, "appends");
            let got: Vec<u32> = out.iter().map(|v| v.to_bits()).collect();
            assert_eq!(got, want, "w={w}");
        }
    }

    #[test]
    fn row_fed_reduce_matches_pyr_down_on_integers() {
        for (h, w) in [(1, 1), (1, 5), (2, 3), (7, 4), (13, 22), (48, 64)] {
            let s = sample(h, w);
            let [ours] = pyr_down_rows(h, w, |y, [dst]: [&mut [f32]; 1]| {
                dst.iter_mut()
                    .zip(s.row(y).iter())
                    .for_each(|(d, &v)| *d = v);
            });
            // Integer inputs: both are exact.
            assert_eq!(ours, crate::pyr_down(s.view()), "{h}x{w}");
        }
    }

    /// Non-integer planes (where a tap or an operation out of order would change bits)
    /// against the plain definition: vertical pass, then horizontal pass, reflect-101.
    #[test]
    fn row_fed_reduce_matches_the_plain_definition() {
        let k = |a: f32, b: f32, m: f32, d: f32, e: f32| {
            ((a + e) + 4.0 * (b + d) + 6.0 * m) * (1.0 / 16.0)
        };
        for h in [1usize, 2, 3, 6, 7, 12, 13] {
            for w in [1usize, 2, 3, 5, 16, 17, 33] {
                let src = Plane::from_shape_fn((h, w), |(y, x)| {
                    ((x * 7 + y * 13 + 3) as f32 * 0.731).sin() * 9.1
                });
                let v = Plane::from_shape_fn((h.div_ceil(2), w), |(i, x)| {
                    let t = |d: isize| src[[reflect101(2 * i as isize + d, h), x]];
                    k(t(-2), t(-1), t(0), t(1), t(2))
                });
                let want = Plane::from_shape_fn((h.div_ceil(2), w.div_ceil(2)), |(i, j)| {
                    let t = |d: isize| v[[i, reflect101(2 * j as isize + d, w)]];
                    k(t(-2), t(-1), t(0), t(1), t(2))
                });
                let [a, b] = pyr_down_rows(h, w, |y, [p, q]: [&mut [f32]; 2]| {
                    p.iter_mut().zip(src.row(y)).for_each(|(d, &v)| *d = v);
                    q.iter_mut().zip(src.row(y)).for_each(|(d, &v)| *d = -v);
                });
                let bits = |p: &Plane| p.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&want), "{h}x{w}");
                assert_eq!(bits(&b), bits(&want.mapv(|v| -v)), "{h}x{w} second plane");
            }
        }
    }
}
