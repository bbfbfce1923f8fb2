//! The crate's error type.

use thiserror::Error;

/// Errors raised when constructing kernels, filters and pyramid requests from parameters.
///
/// Every computation that takes an already validated value (a [`crate::Kernel1d`], a
/// [`crate::GaborPair`], a [`crate::Pyramid`]) cannot fail; only construction returns this.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PyramidError {
    /// A kernel has no taps.
    #[error("kernel has no taps")]
    EmptyKernel,
    /// A 1-D kernel has an even number of taps, so it has no centre tap.
    #[error("kernel length {len} is even, expected an odd length")]
    EvenKernelLength {
        /// The number of taps given.
        len: usize,
    },
    /// A 2-D kernel has an even height or width, so it has no centre tap.
    #[error("kernel shape {height}x{width} (height x width) has an even side, expected odd sides")]
    EvenKernelShape {
        /// Rows of the kernel.
        height: usize,
        /// Columns of the kernel.
        width: usize,
    },
    /// A kernel tap is NaN or infinite.
    #[error("kernel tap {index} is not finite: {value}")]
    NonFiniteTap {
        /// Row-major index of the offending tap.
        index: usize,
        /// Its value.
        value: f32,
    },
    /// A numeric parameter is outside its valid range.
    #[error("parameter {name} = {value} is invalid: {reason}")]
    InvalidParameter {
        /// Parameter name as it appears in the API.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is required of it.
        reason: &'static str,
    },
    /// A Gabor kernel is identically zero after mean subtraction, so it cannot be normalised.
    #[error(
        "gabor kernel (theta {theta_deg} deg, phase {phase_deg} deg, size {size}) is zero after mean subtraction"
    )]
    DegenerateGabor {
        /// Orientation in degrees.
        theta_deg: f32,
        /// Carrier phase in degrees.
        phase_deg: f32,
        /// Kernel side length.
        size: usize,
    },
    /// A requested pyramid level does not exist.
    #[error("pyramid level {level} requested, the pyramid has levels 0..={max_level}")]
    LevelOutOfRange {
        /// The level asked for.
        level: usize,
        /// The pyramid's last level.
        max_level: usize,
    },
}
