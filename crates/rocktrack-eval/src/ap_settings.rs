//! The AP settings `rocktrack eval` reports (and the Python package's `evaluate` with it), in
//! one place.

use crate::ApParams;

impl ApParams {
    /// The AP settings of `rocktrack eval --iou iou`: average precision at `iou` and at
    /// COCO's 0.5 (once when `iou` is 0.5, within 1e-12), 100 detections per frame, recall
    /// also at 10 detections. `ApParams::at_iou(0.2)` is [`ApParams::default`].
    ///
    /// ```
    /// use rocktrack_eval::ApParams;
    ///
    /// assert_eq!(ApParams::at_iou(0.3).iou_thresholds, [0.3, 0.5]);
    /// assert_eq!(ApParams::at_iou(0.5).iou_thresholds, [0.5]);
    /// assert_eq!(ApParams::at_iou(0.2), ApParams::default());
    /// ```
    pub fn at_iou(iou: f64) -> Self {
        let iou_thresholds = if (iou - 0.5).abs() <= 1e-12 {
            vec![0.5]
        } else {
            vec![iou, 0.5]
        };
        Self {
            iou_thresholds,
            max_dets: 100,
            recall_at: vec![10],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_settings_are_valid_and_list_each_threshold_once() {
        for iou in [0.05, 0.2, 0.5 - 1e-13, 0.5, 0.75, 1.0] {
            let p = ApParams::at_iou(iou);
            p.validate().unwrap();
            assert_eq!(p.max_dets, 100);
            assert_eq!(p.recall_at, [10]);
            let mut t = p.iou_thresholds.clone();
            t.dedup();
            assert_eq!(t, p.iou_thresholds, "iou {iou}");
            assert_eq!(p.iou_thresholds.last(), Some(&0.5));
        }
        assert_eq!(ApParams::at_iou(0.4).iou_thresholds, [0.4, 0.5]);
        assert_eq!(ApParams::at_iou(0.5 + 1e-13).iou_thresholds, [0.5]);
    }
}
