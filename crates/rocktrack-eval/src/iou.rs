//! Box overlap in the arithmetic of each reference tool (paper eq. 11, spec §3.1).

use rocktrack_core::BBox;

use crate::IouArithmetic;

/// Machine epsilon as TrackEval uses it (`np.finfo('float').eps`).
pub(crate) const EPS: f64 = f64::EPSILON;

/// IoU of two boxes computed with `arith`; always in `[0, 1]`.
pub fn iou_with(a: &BBox, b: &BBox, arith: IouArithmetic) -> f64 {
    match arith {
        // Disjoint boxes (most pairs of a frame) skip the division; `BBox::iou` is 0 for them.
        IouArithmetic::Core if a.intersection_area(b) == 0.0 => 0.0,
        IouArithmetic::Core => a.iou(b),
        IouArithmetic::Corners => iou_corners(a, b),
        IouArithmetic::MotmetricsShifted => iou_motmetrics(a, b),
    }
}

/// TrackEval `_calculate_box_ious(box_format = 'xywh')`, operation for operation.
fn iou_corners(a: &BBox, b: &BBox) -> f64 {
    let (ax0, ay0, ax1, ay1) = (a.x, a.y, a.x + a.width, a.y + a.height);
    let (bx0, by0, bx1, by1) = (b.x, b.y, b.x + b.width, b.y + b.height);
    let (iw, ih) = (ax1.min(bx1) - ax0.max(bx0), ay1.min(by1) - ay0.max(by0));
    if iw <= 0.0 || ih <= 0.0 {
        // The intersection is 0, so the result is 0 whatever the union guards do.
        return 0.0;
    }
    let mut inter = iw * ih;
    let area_a = (ax1 - ax0) * (ay1 - ay0);
    let area_b = (bx1 - bx0) * (by1 - by0);
    let mut union = area_a + area_b - inter;
    if area_a <= EPS || area_b <= EPS || union <= EPS {
        inter = 0.0;
    }
    if union <= EPS {
        union = 1.0;
    }
    inter / union
}

/// py-motmetrics `mot15-2D` loader shift (x − 1, y − 1) followed by `boxiou`.
fn iou_motmetrics(a: &BBox, b: &BBox) -> f64 {
    let (ax0, ay0) = (a.x - 1.0, a.y - 1.0);
    let (bx0, by0) = (b.x - 1.0, b.y - 1.0);
    let (ax1, ay1) = (ax0 + a.width, ay0 + a.height);
    let (bx1, by1) = (bx0 + b.width, by0 + b.height);
    let iw = (ax1.min(bx1) - ax0.max(bx0)).max(0.0);
    let ih = (ay1.min(by1) - ay0.max(by0)).max(0.0);
    let i_vol = iw * ih;
    if i_vol == 0.0 {
        return 0.0;
    }
    let a_vol = (ax1 - ax0).max(0.0) * (ay1 - ay0).max(0.0);
    let b_vol = (bx1 - bx0).max(0.0) * (by1 - by0).max(0.0);
    let u_vol = a_vol + b_vol - i_vol;
    i_vol / u_vol
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(x: f64, y: f64, w: f64, h: f64) -> BBox {
        BBox::new(x, y, w, h).unwrap()
    }

    #[test]
    fn formulas_differ_only_in_the_last_bits() {
        // `iou_threshold_boundary` frame 4 of the parity suite: 0.5 in decimal.
        let (g, d) = (b(55.0, 233.1, 7.4, 27.1), b(55.6, 233.1, 13.0, 27.1));
        assert_eq!(
            iou_with(&g, &d, IouArithmetic::Corners),
            0.49999999999999994
        );
        assert_eq!(
            iou_with(&g, &d, IouArithmetic::MotmetricsShifted),
            0.49999999999999994
        );
        assert_eq!(iou_with(&g, &g, IouArithmetic::Corners), 1.0);
        let core = iou_with(&g, &d, IouArithmetic::Core);
        assert!((core - 0.5).abs() < 1e-14);
        for arith in [
            IouArithmetic::Core,
            IouArithmetic::Corners,
            IouArithmetic::MotmetricsShifted,
        ] {
            // Core computes the intersection from edges and the areas from sizes, so a
            // fractional box overlaps itself by 1 − O(ulp) only.
            assert!((iou_with(&g, &g, arith) - 1.0).abs() < 1e-12);
            assert_eq!(iou_with(&g, &b(0.0, 0.0, 1.0, 1.0), arith), 0.0);
        }
    }

    #[test]
    fn empty_boxes_have_zero_overlap() {
        let e = b(3.0, 3.0, 0.0, 0.0);
        assert_eq!(iou_with(&e, &e, IouArithmetic::Corners), 0.0);
        assert_eq!(iou_with(&e, &e, IouArithmetic::MotmetricsShifted), 0.0);
    }
}
