use thiserror::Error;

/// Errors raised when constructing core values from user-supplied data.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// The colour planes of a frame have different shapes.
    #[error("colour planes differ in shape: r {r:?}, g {g:?}, b {b:?} (height, width)")]
    PlaneShapeMismatch {
        /// Shape of the red plane.
        r: (usize, usize),
        /// Shape of the green plane.
        g: (usize, usize),
        /// Shape of the blue plane.
        b: (usize, usize),
    },
    /// A box has a negative or non-finite coordinate or size.
    #[error("invalid box x={x} y={y} width={width} height={height}: {reason}")]
    InvalidBox {
        /// Left edge.
        x: f64,
        /// Top edge.
        y: f64,
        /// Width.
        width: f64,
        /// Height.
        height: f64,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// Frame numbers start at 1.
    #[error("frame number must be at least 1, got {0}")]
    ZeroFrameNumber(u32),
}
