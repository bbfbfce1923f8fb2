//! Element-wise `f32` arithmetic over slices, each loop compiled for AVX2 through
//! [`dispatch`]: the same IEEE operations in the same order on every level, so the same bits
//! as the plain loop (Rust never contracts `a + b·c` into a fused multiply-add).

use crate::simd::{Kernel, dispatch};

/// `acc[i] += x[i]`, the same additions as ndarray's `+=`.
///
/// # Panics
/// If the slices differ in length.
pub fn add_assign(acc: &mut [f32], x: &[f32]) {
    assert_eq!(acc.len(), x.len(), "add_assign needs slices of one length");
    dispatch(AddAssign(acc, x));
}

/// `data[i] ← (data[i] − lo)·scale`: the affine stretch of a map onto a new range.
pub fn stretch(data: &mut [f32], lo: f32, scale: f32) {
    dispatch(Stretch { data, lo, scale });
}

/// `acc[i] += (data[i] − lo)·scale`: [`stretch`] of `data` added to `acc`, without storing
/// the stretched map.
///
/// # Panics
/// If the slices differ in length.
pub fn add_stretched(acc: &mut [f32], data: &[f32], lo: f32, scale: f32) {
    assert_eq!(
        acc.len(),
        data.len(),
        "add_stretched needs slices of one length"
    );
    dispatch(AddStretched {
        acc,
        data,
        lo,
        scale,
    });
}

struct AddAssign<'a>(&'a mut [f32], &'a [f32]);

impl Kernel for AddAssign<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        for (a, &b) in self.0.iter_mut().zip(self.1) {
            *a += b;
        }
    }
}

struct Stretch<'a> {
    data: &'a mut [f32],
    lo: f32,
    scale: f32,
}

impl Kernel for Stretch<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let (lo, scale) = (self.lo, self.scale);
        for v in self.data.iter_mut() {
            *v = (*v - lo) * scale;
        }
    }
}

struct AddStretched<'a> {
    acc: &'a mut [f32],
    data: &'a [f32],
    lo: f32,
    scale: f32,
}

impl Kernel for AddStretched<'_> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let (lo, scale) = (self.lo, self.scale);
        for (a, &v) in self.acc.iter_mut().zip(self.data) {
            *a += (v - lo) * scale;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simd::report_levels_not_run;

    fn samples(n: usize, k: u32) -> Vec<f32> {
        (0..n as u32)
            .map(|i| ((i.wrapping_mul(2_654_435_761) ^ k) % 10_007) as f32 * 0.37 - 900.0)
            .collect()
    }

    /// The dispatched loops (AVX2 where the host has it) give the plain loop's bits, on
    /// lengths around the lane widths (tails included).
    #[test]
    fn dispatched_loops_equal_the_plain_loop() {
        report_levels_not_run("arith::dispatched_loops_equal_the_plain_loop");
        let level = crate::simd::simd_level();
        for n in [0, 1, 7, 8, 9, 31, 33, 1000] {
            let (x, y) = (samples(n, 1), samples(n, 2));
            let (lo, scale) = (-3.25f32, 0.0123f32);

            let mut got = x.clone();
            add_assign(&mut got, &y);
            let want: Vec<f32> = x.iter().zip(&y).map(|(a, b)| a + b).collect();
            assert_eq!(bits(&got), bits(&want), "add_assign n={n} {level:?}");

            let mut got = x.clone();
            stretch(&mut got, lo, scale);
            let want: Vec<f32> = x.iter().map(|v| (v - lo) * scale).collect();
            assert_eq!(bits(&got), bits(&want), "stretch n={n} {level:?}");

            let mut got = x.clone();
            add_stretched(&mut got, &y, lo, scale);
            let want: Vec<f32> = x
                .iter()
                .zip(&y)
                .map(|(a, v)| a + (v - lo) * scale)
                .collect();
            assert_eq!(bits(&got), bits(&want), "add_stretched n={n} {level:?}");
        }
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }
}
