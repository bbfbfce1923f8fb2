//! Grey-level morphology with OpenCV's elliptical structuring element
//! (`getStructuringElement(MORPH_ELLIPSE, size × size)`): dilation, erosion and closing of an
//! `f32` plane, pixels outside the image ignored (OpenCV's default border for both). The
//! saliency pipeline's authors' port closes the upsampled saliency map with it (spec §4).

use ndarray::{Array2, ArrayView2};
use rocktrack_core::Plane;

/// The elliptical structuring element of OpenCV `getStructuringElement(MORPH_ELLIPSE,
/// size × size)`: for each row offset `dy`, the half-width `dx = round(r·√(1 − dy²/r²))`
/// (`r = size/2`), as a list of `(dy, dx)`.
pub fn ellipse_half_widths(size: usize) -> Vec<(isize, usize)> {
    let r = (size / 2) as isize;
    let c = (size / 2) as f64;
    let inv_r2 = if r > 0 { 1.0 / (r * r) as f64 } else { 0.0 };
    (-r..=r)
        .map(|dy| {
            let dx = (c * (((r * r - dy * dy) as f64) * inv_r2).sqrt()).round_ties_even();
            (dy, dx as usize)
        })
        .collect()
}

/// Grey dilation (`max`) of `src` over the elliptical element of side `size`; pixels outside
/// the image are ignored (OpenCV's default border for dilation).
///
/// # Panics
/// If `size` is even.
pub fn grey_dilate(src: ArrayView2<'_, f32>, size: usize) -> Plane {
    morph(src, size, f32::max, f32::NEG_INFINITY)
}

/// Grey erosion (`min`) of `src` over the elliptical element of side `size`; pixels outside
/// the image are ignored (OpenCV's default border for erosion).
///
/// # Panics
/// If `size` is even.
pub fn grey_erode(src: ArrayView2<'_, f32>, size: usize) -> Plane {
    morph(src, size, f32::min, f32::INFINITY)
}

/// Grey closing: dilation then erosion with the same elliptical element (spec §1.7 step 4).
///
/// # Panics
/// If `size` is even.
pub fn grey_closing(src: ArrayView2<'_, f32>, size: usize) -> Plane {
    grey_erode(grey_dilate(src, size).view(), size)
}

/// Flat morphology over an element given by row half-widths: one horizontal running
/// extremum per distinct half-width, then the extremum over the element's rows.
fn morph(src: ArrayView2<'_, f32>, size: usize, op: fn(f32, f32) -> f32, id: f32) -> Plane {
    assert!(
        size % 2 == 1,
        "structuring element side must be odd, got {size}"
    );
    let (h, w) = src.dim();
    let rows = ellipse_half_widths(size);
    let mut widths: Vec<usize> = rows.iter().map(|&(_, dx)| dx).collect();
    widths.sort_unstable();
    widths.dedup();
    // horiz[k][y, x] = op over src[y, x − d ..= x + d] (clipped), d = widths[k].
    let horiz: Vec<Plane> = widths
        .iter()
        .map(|&d| {
            let mut out = Array2::from_elem((h, w), id);
            let mut row = vec![id; w];
            let mut scratch = (Vec::new(), Vec::new());
            for y in 0..h {
                for (r, &v) in row.iter_mut().zip(src.row(y).iter()) {
                    *r = v;
                }
                let mut orow = out.row_mut(y);
                // Invariant: rows of a freshly allocated plane are contiguous.
                running_extremum(
                    &row,
                    d,
                    op,
                    id,
                    orow.as_slice_mut().expect("contiguous row"),
                    &mut scratch,
                );
            }
            out
        })
        .collect();
    let mut out = Array2::from_elem((h, w), id);
    for &(dy, dx) in &rows {
        // Invariant: every half-width of `rows` is in `widths`.
        let k = widths.binary_search(&dx).expect("half-width present");
        let hp = &horiz[k];
        for y in 0..h {
            let sy = y as isize + dy;
            if sy < 0 || sy >= h as isize {
                continue;
            }
            let srow = hp.row(sy as usize);
            let mut orow = out.row_mut(y);
            for x in 0..w {
                orow[x] = op(orow[x], srow[x]);
            }
        }
    }
    out
}

/// `out[x] = op` over `row[x − d ..= x + d]` (clipped to the row) in O(1) per pixel (van Herk
/// 1992 / Gil & Werman 1993): prefix and suffix extrema over blocks of `2d + 1`.
fn running_extremum(
    row: &[f32],
    d: usize,
    op: fn(f32, f32) -> f32,
    id: f32,
    out: &mut [f32],
    (prefix, suffix): &mut (Vec<f32>, Vec<f32>),
) {
    let w = row.len();
    let k = 2 * d + 1;
    // Pad by d identity elements each side so every window is a full block span.
    let n = w + 2 * d;
    let padded = |i: usize| if i < d || i >= d + w { id } else { row[i - d] };
    prefix.clear();
    suffix.clear();
    prefix.resize(n, id);
    suffix.resize(n, id);
    for i in 0..n {
        let v = padded(i);
        prefix[i] = if i % k == 0 { v } else { op(prefix[i - 1], v) };
    }
    for i in (0..n).rev() {
        let v = padded(i);
        suffix[i] = if i % k == k - 1 || i == n - 1 {
            v
        } else {
            op(suffix[i + 1], v)
        };
    }
    // The window of output x covers padded[x ..= x + 2d].
    for (x, o) in out.iter_mut().enumerate() {
        *o = op(suffix[x], prefix[x + 2 * d]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_extremum_matches_brute_force() {
        let row: Vec<f32> = (0..23).map(|i| ((i * 7919) % 31) as f32).collect();
        let mut scratch = (Vec::new(), Vec::new());
        for d in [0usize, 1, 3, 9, 30] {
            let mut out = vec![0.0; row.len()];
            running_extremum(&row, d, f32::max, f32::NEG_INFINITY, &mut out, &mut scratch);
            for (x, &o) in out.iter().enumerate() {
                let lo = x.saturating_sub(d);
                let hi = (x + d).min(row.len() - 1);
                let want = row[lo..=hi]
                    .iter()
                    .fold(f32::NEG_INFINITY, |m, &v| m.max(v));
                assert_eq!(o, want, "d={d} x={x}");
            }
        }
    }

    #[test]
    fn ellipse_matches_opencv_19() {
        // Row widths 2·round(√(81 − dy²)) + 1 of OpenCV's 19×19 MORPH_ELLIPSE, top to bottom.
        let widths: Vec<usize> = ellipse_half_widths(19)
            .iter()
            .map(|&(_, dx)| 2 * dx + 1)
            .collect();
        assert_eq!(
            widths,
            [
                1, 9, 13, 15, 15, 17, 17, 19, 19, 19, 19, 19, 17, 17, 15, 15, 13, 9, 1
            ]
        );
    }

    #[test]
    fn closing_fills_a_one_pixel_pit() {
        let mut p = Plane::from_elem((7, 7), 5.0);
        p[[3, 3]] = 0.0;
        let c = grey_closing(p.view(), 3);
        assert!(c.iter().all(|v| *v == 5.0));
        let d = grey_dilate(p.view(), 3);
        assert_eq!(d[[3, 3]], 5.0);
        let e = grey_erode(p.view(), 3);
        assert_eq!(
            (e[[3, 3]], e[[2, 3]], e[[2, 2]], e[[0, 0]]),
            (0.0, 0.0, 5.0, 5.0)
        );
    }
}
