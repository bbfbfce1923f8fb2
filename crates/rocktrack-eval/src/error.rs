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
}
