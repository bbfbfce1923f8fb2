//! Labels for training the verifier: a candidate is a rock when its box overlaps a
//! ground-truth box enough.

use rocktrack_core::BBox;

use crate::Candidate;

/// The largest IoU of `b` with any box of `gt` (0 when `gt` is empty).
pub fn best_iou(b: &BBox, gt: &[BBox]) -> f64 {
    gt.iter().map(|g| b.iou(g)).fold(0.0, f64::max)
}

/// `true` for each candidate whose box reaches IoU ≥ `min_iou` with a ground-truth box.
pub fn label_candidates(candidates: &[Candidate], gt: &[BBox], min_iou: f64) -> Vec<bool> {
    candidates
        .iter()
        .map(|c| best_iou(&c.bbox, gt) >= min_iou)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn best_iou_takes_the_closest_box() {
        let b = BBox::new(0.0, 0.0, 10.0, 10.0).unwrap();
        let gt = [
            BBox::new(50.0, 50.0, 10.0, 10.0).unwrap(),
            BBox::new(5.0, 0.0, 10.0, 10.0).unwrap(),
        ];
        assert!((best_iou(&b, &gt) - 50.0 / 150.0).abs() < 1e-12);
        assert_eq!(best_iou(&b, &[]), 0.0);
    }
}
