use thiserror::Error;

/// Errors raised when constructing segmentation parameters from user-supplied values.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SegmentError {
    /// A tail fraction outside the open interval `(0, 0.5)`.
    #[error("tail fraction {value} must lie strictly between 0 and 0.5")]
    TailFractionOutOfRange {
        /// The rejected value, as written.
        value: String,
    },
    /// A decimal string that is not a plain non-negative decimal number.
    #[error("cannot read {text:?} as a decimal fraction: {reason}")]
    InvalidDecimal {
        /// The rejected text.
        text: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// A rational with a zero denominator.
    #[error("fraction {numerator}/{denominator} has a zero denominator")]
    ZeroDenominator {
        /// Numerator.
        numerator: u64,
        /// Denominator.
        denominator: u64,
    },
    /// The `k` of the mean ∓ kσ mode must be finite and positive.
    #[error("mean-std factor k = {k} must be finite and positive")]
    InvalidMeanStdFactor {
        /// The rejected factor.
        k: f64,
    },
    /// A minimum-area fraction outside `[0, 1]` or not finite.
    #[error("minimum-area fraction {fraction} must be finite and within [0, 1]")]
    InvalidAreaFraction {
        /// The rejected fraction.
        fraction: f64,
    },
    /// A scaled minimum area whose reference frame is empty.
    #[error(
        "minimum area scaled from a {width}x{height} reference frame: the frame must be non-empty"
    )]
    EmptyReferenceFrame {
        /// Reference width.
        width: u64,
        /// Reference height.
        height: u64,
    },
}
