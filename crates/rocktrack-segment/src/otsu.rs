//! Otsu's threshold (Otsu 1979, "A threshold selection method from gray-level histograms"),
//! exactly as OpenCV's `THRESH_OTSU` computes it (spec §1.7 step 3 and §1.8).

use ndarray::ArrayView2;

use crate::{Histogram, Mask, binarize_above};

/// The level `t` maximising the between-class variance σ_B²(t) = ω₁ω₂(μ₁ − μ₂)², with
/// OpenCV's exact floating-point recurrence (`imgproc/src/thresh.cpp`, spec §1.8).
///
/// * levels are visited in increasing order and the maximum is tracked with a strict `>`
///   starting from 0, so ties resolve to the **lowest** level;
/// * a level is skipped when `min(ω₁, ω₂) < FLT_EPSILON` or `max(ω₁, ω₂) > 1 − FLT_EPSILON`;
///   as in OpenCV the running class mean is not advanced on a skipped level;
/// * if no level is valid (constant image, empty histogram) the level is 0.
///
/// Apply it with [`binarize_above`] (`src > t`); note that a constant non-zero image then
/// becomes all foreground, as in OpenCV: use [`otsu_mask`] for the spec's guard.
pub fn otsu_level(hist: &Histogram) -> u8 {
    let n = hist.total();
    if n == 0 {
        return 0;
    }
    let h = hist.counts();
    let scale = 1.0 / n as f64;
    let mut mu = 0.0f64;
    for (i, &c) in h.iter().enumerate() {
        mu += i as f64 * c as f64;
    }
    mu *= scale;
    let eps = f64::from(f32::EPSILON);
    let (mut mu1, mut q1) = (0.0f64, 0.0f64);
    let (mut max_sigma, mut max_val) = (0.0f64, 0usize);
    for (i, &c) in h.iter().enumerate() {
        let p_i = c as f64 * scale;
        mu1 *= q1;
        q1 += p_i;
        let q2 = 1.0 - q1;
        if q1.min(q2) < eps || q1.max(q2) > 1.0 - eps {
            continue;
        }
        mu1 = (mu1 + i as f64 * p_i) / q1;
        let mu2 = (mu - q1 * mu1) / q2;
        let sigma = q1 * q2 * (mu1 - mu2) * (mu1 - mu2);
        if sigma > max_sigma {
            max_sigma = sigma;
            max_val = i;
        }
    }
    // Invariant: `max_val` is an index into a 256-bin histogram.
    u8::try_from(max_val).expect("level below 256")
}

/// An Otsu split of an 8-bit image: the level and the foreground `src > level`.
#[derive(Debug, Clone, PartialEq)]
pub struct OtsuSplit {
    /// The Otsu level ([`otsu_level`]).
    pub level: u8,
    /// Foreground pixels `src > level`; empty when the image is constant (spec §1.8 guard).
    pub mask: Mask,
}

/// Otsu level and foreground of `img` with the spec §1.8 guard: a constant (or empty) image
/// gives an empty mask instead of OpenCV's all-foreground answer for non-zero constants.
pub fn otsu_mask(img: ArrayView2<'_, u8>) -> OtsuSplit {
    let hist = Histogram::from_u8(img);
    let level = otsu_level(&hist);
    let mask = if hist.is_flat() {
        Mask::from_elem(img.dim(), false)
    } else {
        binarize_above(img, level)
    };
    OtsuSplit { level, mask }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    fn level_of(values: &[u8]) -> u8 {
        let mut c = [0u64; 256];
        for &v in values {
            c[v as usize] += 1;
        }
        otsu_level(&Histogram::from_counts(c))
    }

    #[test]
    fn spec_check_values() {
        assert_eq!(level_of(&[10, 10, 20, 20]), 10);
        assert_eq!(level_of(&[0, 0, 255, 255]), 0);
        assert_eq!(level_of(&[7; 9]), 0);
        assert_eq!(level_of(&[]), 0);
    }

    #[test]
    fn guard_empties_constant_images() {
        let img = array![[7u8, 7], [7, 7]];
        let split = otsu_mask(img.view());
        assert_eq!(split.level, 0);
        assert!(split.mask.iter().all(|&b| !b));
        // Without the guard OpenCV's rule makes every pixel foreground.
        assert!(binarize_above(img.view(), split.level).iter().all(|&b| b));
        let img = array![[10u8, 20], [10, 20]];
        let split = otsu_mask(img.view());
        assert_eq!(split.mask, array![[false, true], [false, true]]);
    }
}
