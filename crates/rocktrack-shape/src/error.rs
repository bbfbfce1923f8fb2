use thiserror::Error;

use rocktrack_segment::SegmentError;

/// Errors raised when constructing a [`crate::ShapeDetector`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ShapeError {
    /// A segmentation parameter (tail fraction, threshold mode, minimum area) is invalid.
    #[error("invalid shape detector parameter: {0}")]
    Segment(#[from] SegmentError),
}
