//! Input channels of the Itti–Koch–Niebur model (Itti, Koch & Niebur 1998 §2.1; spec §1.1):
//! intensity, the colour-normalisation mask and the broadly tuned R, G, B, Y channels.

use ndarray::{Array2, ArrayView2, Zip};
use rocktrack_core::{Mask, Plane};

use crate::params::ColourMask;
use crate::reduce;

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
pub(crate) fn level1_opponents(
    r: ArrayView2<'_, f32>,
    g: ArrayView2<'_, f32>,
    b: ArrayView2<'_, f32>,
    mode: ColourMask,
) -> [Plane; 3] {
    let limit = mask_limit(r, g, b, mode);
    let (h, w) = r.dim();
    let (mut sr, mut sg, mut sb) = (Vec::new(), Vec::new(), Vec::new());
    reduce::pyr_down_fused(h, w, |y, out: [&mut [f32]; 3]| {
        let rr = row_slice(r, y, &mut sr);
        let gg = row_slice(g, y, &mut sg);
        let bb = row_slice(b, y, &mut sb);
        opponent_row(rr, gg, bb, limit, out);
    })
}

/// One row of `I`, `R − G`, `B − Y`. Masked pixels (`10·Σ ≤ limit`) get zero chroma; the
/// reciprocal computed there (possibly infinite for black pixels) is discarded by the select,
/// so no NaN can reach the output (the spec §1.1 guard).
fn opponent_row(r: &[f32], g: &[f32], b: &[f32], limit: f32, [oi, org, oby]: [&mut [f32]; 3]) {
    let it = r
        .iter()
        .zip(g)
        .zip(b)
        .zip(oi.iter_mut())
        .zip(org.iter_mut())
        .zip(oby.iter_mut());
    for (((((&rv, &gv), &bv), i), rg), by) in it {
        let sum = rv + gv + bv;
        *i = sum * (1.0 / 3.0);
        let keep = 10.0 * sum > limit;
        let inv = if keep { 3.0 / sum } else { 0.0 };
        let [big_r, big_g, big_b, big_y] = broadly_tuned(rv * inv, gv * inv, bv * inv);
        *rg = big_r - big_g;
        *by = big_b - big_y;
    }
}

/// Row `y` of `p` as a slice: borrowed when the row is contiguous, else copied to `scratch`.
fn row_slice<'s>(p: ArrayView2<'s, f32>, y: usize, scratch: &'s mut Vec<f32>) -> &'s [f32] {
    let row = p.index_axis_move(ndarray::Axis(0), y);
    match row.to_slice() {
        Some(s) => s,
        None => {
            scratch.clear();
            scratch.extend(row.iter().copied());
            scratch
        }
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
        ColourMask::Absolute => 765.0,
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
