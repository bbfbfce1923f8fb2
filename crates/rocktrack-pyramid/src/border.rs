//! Border extrapolation rules (OpenCV `BORDER_REFLECT_101`, `BORDER_REPLICATE`,
//! `BORDER_CONSTANT`), spec §1.2 table ("reflect-101").

/// How samples outside the image are extrapolated by the filters of this crate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Border {
    /// OpenCV's default `BORDER_REFLECT_101`: `… 2 1 | 0 1 2 … n-1 | n-2 …`. The edge sample is
    /// not repeated; a 1-sample axis reflects onto itself, and a kernel wider than the image
    /// reflects repeatedly (period `2(n-1)`), exactly as OpenCV's `borderInterpolate`.
    #[default]
    Reflect101,
    /// `BORDER_REPLICATE`: the edge sample is repeated (`a a | a b c | c c`).
    Replicate,
    /// `BORDER_CONSTANT`: every outside sample has this value.
    Constant(f32),
}

impl Border {
    /// Maps the possibly out-of-range index `p` onto `0..n`, or `None` when the sample is the
    /// constant border value. `n` must be at least 1.
    #[inline]
    pub(crate) fn index(self, p: isize, n: usize) -> Option<usize> {
        let ni = n as isize;
        if (0..ni).contains(&p) {
            return Some(p as usize);
        }
        match self {
            Border::Reflect101 => {
                if n == 1 {
                    return Some(0);
                }
                let period = 2 * (ni - 1);
                let q = p.rem_euclid(period);
                Some(if q >= ni { period - q } else { q } as usize)
            }
            Border::Replicate => Some(p.clamp(0, ni - 1) as usize),
            Border::Constant(_) => None,
        }
    }

    /// The sample at the possibly out-of-range index `p` of `row`.
    #[inline]
    pub(crate) fn sample(self, row: &[f32], p: isize) -> f32 {
        match (self.index(p, row.len()), self) {
            (Some(i), _) => row[i],
            (None, Border::Constant(c)) => c,
            // Invariant: `index` returns `None` only for a constant border.
            (None, _) => unreachable!("non-constant border mapped outside the image"),
        }
    }
}

/// The reflect-101 index of `p` in `0..n` (`… 2 1 | 0 1 2 … n−1 | n−2 …`, repeated as often as
/// needed; a 1-sample axis reflects onto itself): [`Border::Reflect101`]'s mapping, without
/// its division for the one reflection every tap of a row of at least 3 samples needs. The
/// one reflect-101 of the workspace; `n` must be at least 1.
///
/// ```
/// use rocktrack_pyramid::reflect101;
/// let got: Vec<usize> = (-5..8).map(|i| reflect101(i, 3)).collect();
/// assert_eq!(got, [1, 0, 1, 2, 1, 0, 1, 2, 1, 0, 1, 2, 1]);
/// assert_eq!(reflect101(-3, 1), 0);
/// ```
#[inline(always)]
pub fn reflect101(p: isize, n: usize) -> usize {
    let ni = n as isize;
    if (0..ni).contains(&p) {
        p as usize
    } else if n > 2 && -ni < p && p < 0 {
        (-p) as usize
    } else if n > 2 && ni <= p && p < 2 * ni - 1 {
        (2 * ni - 2 - p) as usize
    } else {
        // Invariant: reflect-101 always maps inside.
        Border::Reflect101
            .index(p, n)
            .expect("reflect-101 maps inside")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
                assert_eq!(Border::Reflect101.index(i, n), Some(want), "i={i} n={n}");
            }
        }
    }

    #[test]
    fn reflect101_matches_opencv_border_interpolate() {
        // n = 4: ... 2 1 | 0 1 2 3 | 2 1 0 1 2 3 2 ...
        let got: Vec<usize> = (-4..10)
            .map(|p| Border::Reflect101.index(p, 4).unwrap())
            .collect();
        assert_eq!(got, vec![2, 3, 2, 1, 0, 1, 2, 3, 2, 1, 0, 1, 2, 3]);
        assert_eq!(Border::Reflect101.index(-7, 1), Some(0));
        assert_eq!(Border::Reflect101.index(5, 2), Some(1));
        assert_eq!(Border::Reflect101.index(-1, 2), Some(1));
    }

    #[test]
    fn replicate_and_constant() {
        assert_eq!(Border::Replicate.index(-3, 5), Some(0));
        assert_eq!(Border::Replicate.index(9, 5), Some(4));
        assert_eq!(Border::Constant(7.0).index(5, 5), None);
        assert_eq!(Border::Constant(7.0).sample(&[1.0, 2.0], -1), 7.0);
    }
}
