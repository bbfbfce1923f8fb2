//! The crate's error type.

use thiserror::Error;

/// Errors from validating the inputs of single-border tracing.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ContourError {
    /// The start pixel lies outside the mask.
    #[error("start pixel ({x}, {y}) is outside the {width}x{height} mask")]
    StartOutOfBounds {
        /// Column of the start pixel.
        x: i32,
        /// Row of the start pixel.
        y: i32,
        /// Mask width.
        width: usize,
        /// Mask height.
        height: usize,
    },
    /// The start pixel is background.
    #[error("start pixel ({x}, {y}) is background")]
    StartIsBackground {
        /// Column of the start pixel.
        x: i32,
        /// Row of the start pixel.
        y: i32,
    },
    /// The start pixel is not the first pixel of its component in raster order: one of its
    /// left, upper-left, upper or upper-right neighbours is foreground.
    #[error(
        "start pixel ({x}, {y}) is not the top-most, left-most pixel of its blob: neighbour ({nx}, {ny}) is foreground"
    )]
    StartNotFirstPixel {
        /// Column of the start pixel.
        x: i32,
        /// Row of the start pixel.
        y: i32,
        /// Column of the offending foreground neighbour.
        nx: i32,
        /// Row of the offending foreground neighbour.
        ny: i32,
    },
}
