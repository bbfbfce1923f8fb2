//! Conversions to 8-bit grey: OpenCV's `cvtColor(COLOR_BGR2GRAY)` fixed-point formula (spec
//! §2.1), `convertTo(CV_8U)` rounding, and the min–max quantisation of a saliency map (spec
//! §1.7 step 2).

use ndarray::{Array2, ArrayView2, Zip};

use rocktrack_core::{Frame, RgbFrame};

/// 8-bit grey of a colour frame, exactly as OpenCV's `cvtColor(COLOR_BGR2GRAY)` on 8-bit data:
/// `Y = (9798 R + 19235 G + 3735 B + 16384) >> 15` (spec §2.1).
///
/// Each plane value is first converted to 8 bits as by [`u8_from_plane`] (round half to even,
/// saturate), so frames decoded from 8-bit files are converted exactly.
pub fn grey_u8_from_rgb(frame: &RgbFrame) -> Array2<u8> {
    let mut out = Array2::<u8>::zeros(frame.dim());
    Zip::from(&mut out)
        .and(&frame.r())
        .and(&frame.g())
        .and(&frame.b())
        .for_each(|o, &r, &g, &b| {
            *o = grey_u8_from_rgb8(u8_from_f32(r), u8_from_f32(g), u8_from_f32(b));
        });
    out
}

/// 8-bit grey of one 8-bit colour, OpenCV's fixed-point `COLOR_BGR2GRAY` formula.
pub fn grey_u8_from_rgb8(r: u8, g: u8, b: u8) -> u8 {
    let y = (9798 * u32::from(r) + 19235 * u32::from(g) + 3735 * u32::from(b) + 16384) >> 15;
    // The weights sum to 2^15, so y ≤ 255.
    y as u8
}

/// 8-bit grey of any frame: [`grey_u8_from_rgb`] for colour, [`u8_from_plane`] for grey.
pub fn grey_u8_from_frame(frame: &Frame) -> Array2<u8> {
    match frame {
        Frame::Grey(p) => u8_from_plane(p.view()),
        Frame::Rgb(f) => grey_u8_from_rgb(f),
    }
}

/// An intensity plane as 8 bits with OpenCV `convertTo(CV_8U)` semantics: `cvRound` (round
/// half to **even**), then saturation to `0 ..= 255`; NaN becomes 0.
pub fn u8_from_plane(p: ArrayView2<'_, f32>) -> Array2<u8> {
    p.map(|&v| u8_from_f32(v))
}

/// Spec §1.7 step 2: the plane stretched to `[0, 255]` by its minimum and maximum and rounded,
/// `rint(255 · (v − min) / (max − min))` (round half to even, in f64); a flat plane (or one
/// with no finite value) gives all zeros. NaN pixels are ignored for min/max and become 0.
pub fn u8_from_plane_minmax(p: ArrayView2<'_, f32>) -> Array2<u8> {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for &v in p.iter() {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    // Both bounds are finite or both are infinite (no finite value at all).
    if hi <= lo || !hi.is_finite() {
        return Array2::zeros(p.dim());
    }
    let (lo, range) = (f64::from(lo), f64::from(hi) - f64::from(lo));
    p.map(|&v| {
        if v.is_nan() {
            0
        } else {
            // As in `u8_from_f32`: 1.5 · 2^52 rounds half to even into the low mantissa bits.
            const MAGIC: f64 = 6_755_399_441_055_744.0;
            let s = (255.0 * (f64::from(v) - lo) / range).clamp(0.0, 255.0);
            ((s + MAGIC).to_bits() & 0xFF) as u8
        }
    })
}

// `max` then `min` rather than `clamp`: `clamp` keeps NaN, `max` maps it to 0.
#[allow(clippy::manual_clamp)]
fn u8_from_f32(v: f32) -> u8 {
    // Adding 1.5 · 2^23 to a float in [0, 255] rounds it to an integer with the default
    // rounding mode, round half to even (the same as `round_ties_even`), and leaves that
    // integer in the low mantissa bits; unlike a rounding call and a saturating cast this
    // vectorises. `max` maps NaN to 0.
    const MAGIC: f32 = 12_582_912.0;
    let c = v.max(0.0).min(255.0);
    ((c + MAGIC).to_bits() & 0xFF) as u8
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;
    use rocktrack_core::Plane;

    #[test]
    fn convert_to_rounds_half_to_even_and_saturates() {
        let p = array![[0.5f32, 1.5, 2.5, -3.0, 300.0, f32::NAN, 254.5, 127.4999]];
        assert_eq!(
            u8_from_plane(p.view()),
            array![[0u8, 2, 2, 0, 255, 0, 254, 127]]
        );
    }

    #[test]
    fn minmax_stretch() {
        let p = array![[1.0f32, 2.0, 3.0], [5.0, 1.5, 3.0]];
        // 255 · (v − 1) / 4: 0, 63.75, 127.5, 255, 31.875, 127.5.
        assert_eq!(
            u8_from_plane_minmax(p.view()),
            array![[0u8, 64, 128], [255, 32, 128]]
        );
        let flat = Plane::from_elem((2, 2), 7.0);
        assert_eq!(
            u8_from_plane_minmax(flat.view()),
            Array2::<u8>::zeros((2, 2))
        );
    }

    #[test]
    fn grey_formula() {
        assert_eq!(grey_u8_from_rgb8(255, 255, 255), 255);
        assert_eq!(grey_u8_from_rgb8(255, 0, 0), 76);
        let f = RgbFrame::new(
            array![[255.0f32, 0.4]],
            array![[0.0f32, 0.0]],
            array![[0.0f32, 0.0]],
        )
        .unwrap();
        assert_eq!(grey_u8_from_rgb(&f), array![[76u8, 0]]);
        let g = grey_u8_from_frame(&Frame::Grey(array![[12.5f32, 13.5]]));
        assert_eq!(g, array![[12u8, 14]]);
    }
}
