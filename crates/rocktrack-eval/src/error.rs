use rocktrack_core::{FrameNumber, TrackId};
use thiserror::Error;

/// Why an evaluation could not start (inputs and options are checked before any metric runs).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EvalError {
    /// An id occurs twice in one frame of one side (ground truth or predictions).
    #[error("{side} frame {} contains id {} more than once", frame.get(), id.0)]
    DuplicateId {
        /// `"ground truth"` or `"predictions"`.
        side: &'static str,
        /// The frame.
        frame: FrameNumber,
        /// The repeated id.
        id: TrackId,
    },
    /// A threshold is not a finite number in `[0, 1]`.
    #[error("{name} must be a finite number in [0, 1], got {value}")]
    InvalidThreshold {
        /// Option name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// A cost weight (`miss_weight`, `fp_weight`) is negative or not finite.
    #[error("{name} must be a finite number >= 0, got {value}")]
    InvalidWeight {
        /// Option name.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// [`crate::ApParams::iou_thresholds`] is empty.
    #[error("iou_thresholds must hold at least one threshold, got none")]
    NoApIouThreshold,
    /// An AP IoU threshold is not a finite number in `(0, 1]`.
    #[error("iou_thresholds entries must be finite numbers in (0, 1], got {value}")]
    InvalidApIouThreshold {
        /// The value given.
        value: f64,
    },
    /// [`crate::ApParams::max_dets`] is 0.
    #[error("max_dets must be at least 1, got {value}")]
    InvalidMaxDets {
        /// The value given.
        value: usize,
    },
    /// A [`crate::ApParams::recall_at`] entry is 0 or above `max_dets`.
    #[error("recall_at entries must be between 1 and max_dets = {max_dets}, got {value}")]
    InvalidRecallAt {
        /// The value given.
        value: usize,
        /// `max_dets` of the same parameters.
        max_dets: usize,
    },
    /// A prediction's confidence (its AP score) is NaN or infinite.
    #[error("predictions frame {} box {index} has confidence {value}, which is not a finite number", frame.get())]
    InvalidConfidence {
        /// The frame.
        frame: FrameNumber,
        /// Position of the box among the frame's predictions (0-based, input order).
        index: usize,
        /// The value given.
        value: f64,
    },
}
