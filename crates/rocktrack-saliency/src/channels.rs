//! Input channels of the Itti–Koch–Niebur model (Itti, Koch & Niebur 1998 §2.1; spec §1.1):
//! intensity, the colour-normalisation mask and the broadly tuned R, G, B, Y channels.

use ndarray::{Array2, ArrayView2, Zip};
use rocktrack_core::{Mask, Plane};

use crate::params::ColourMask;

/// The broadly tuned colour channels `R, G, B, Y` of one pixel, each clamped at 0, from
/// intensity-normalised `r, g, b` (Itti 1998 §2.1):
/// `R = r − (g+b)/2`, `G = g − (r+b)/2`, `B = b − (r+g)/2`, `Y = (r+g)/2 − |r−g|/2 − b`.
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
/// whole frame), absolute keeps `10·Σ > 765` (`I > 25.5`). The comparison is evaluated in
/// `f64` on sums of `f32` samples, which is exact for 8-bit inputs (spec §1.1: a float32
/// `I > max(I)/10` flips pixels lying exactly on the threshold).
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
        .for_each(|m, &r, &g, &b| *m = 10.0 * channel_sum(r, g, b) > limit);
    mask
}

/// Level-0 opponent planes `R − G` and `B − Y` (the only colour quantities the model needs:
/// pyramids are linear, so the pyramid of `R − G` is the difference of the pyramids of `R`
/// and `G`) and intensity `I = (r + g + b)/3`.
pub(crate) struct Opponents {
    pub(crate) intensity: Plane,
    pub(crate) red_green: Plane,
    pub(crate) blue_yellow: Plane,
}

/// Computes intensity and the opponent planes in two passes (frame maximum, then pixels);
/// masked pixels are never divided (spec §1.1 guard).
pub(crate) fn opponents(
    r: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    b: ArrayView2<'_, f32>,
    mode: ColourMask,
) -> Opponents {
    let limit = mask_limit(r, g, b, mode);
    let dim = r.dim();
    let mut intensity = Array2::<f32>::zeros(dim);
    let mut red_green = Array2::<f32>::zeros(dim);
    let mut blue_yellow = Array2::<f32>::zeros(dim);
    Zip::from(&mut intensity)
        .and(&mut red_green)
        .and(&mut blue_yellow)
        .and(r)
        .and(g)
        .and(b)
        .for_each(|i, rg, by, &r, &g, &b| {
            let sum = r + g + b;
            let lum = sum / 3.0;
            *i = lum;
            if 10.0 * channel_sum(r, g, b) > limit {
                let [big_r, big_g, big_b, big_y] = broadly_tuned(r / lum, g / lum, b / lum);
                *rg = big_r - big_g;
                *by = big_b - big_y;
            }
        });
    Opponents {
        intensity,
        red_green,
        blue_yellow,
    }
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

fn channel_sum(r: f32, g: f32, b: f32) -> f64 {
    f64::from(r) + f64::from(g) + f64::from(b)
}

/// Right-hand side of `10·Σ > limit`.
fn mask_limit(
    r: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    b: ArrayView2<'_, f32>,
    mode: ColourMask,
) -> f64 {
    match mode {
        ColourMask::Absolute => 765.0,
        ColourMask::Relative => {
            let mut max = f64::NEG_INFINITY;
            Zip::from(r).and(g).and(b).for_each(|&r, &g, &b| {
                max = max.max(channel_sum(r, g, b));
            });
            max
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn broadly_tuned_primaries() {
        // Pure red after normalisation (r = 3, g = b = 0).
        assert_eq!(broadly_tuned(3.0, 0.0, 0.0), [3.0, 0.0, 0.0, 0.0]);
        // Yellow: r = g = 1.5 gives Y = 1.5, R = G = 0.75, B = 0.
        assert_eq!(broadly_tuned(1.5, 1.5, 0.0), [0.75, 0.75, 0.0, 1.5]);
        // Grey: every channel 0.
        assert_eq!(broadly_tuned(1.0, 1.0, 1.0), [0.0, 0.0, 0.0, 0.0]);
    }

    #[test]
    fn relative_mask_is_strict_and_exact() {
        // Sums 300 (max), 30 (exactly on the threshold: 10·30 = 300, dropped), 31 (kept).
        let r = ndarray::arr2(&[[100.0f32, 10.0, 11.0]]);
        let g = ndarray::arr2(&[[100.0f32, 10.0, 10.0]]);
        let b = ndarray::arr2(&[[100.0f32, 10.0, 10.0]]);
        let m = colour_mask(r.view(), g.view(), b.view(), ColourMask::Relative);
        assert_eq!(m, ndarray::arr2(&[[true, false, true]]));
        let a = colour_mask(r.view(), g.view(), b.view(), ColourMask::Absolute);
        assert_eq!(a, ndarray::arr2(&[[true, false, false]]));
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
}
