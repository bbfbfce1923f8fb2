use thiserror::Error;

/// Errors raised when validating saliency or ROI parameters.
///
/// Computation never fails: every check happens when a [`crate::SaliencyDetector`] (or a
/// validated parameter set) is built.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SaliencyError {
    /// A numeric parameter is out of its range.
    #[error("invalid saliency parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name as it appears in the config.
        name: &'static str,
        /// The offending value, formatted.
        value: String,
        /// What the valid range is.
        reason: &'static str,
    },
    /// A centre level plus a delta reaches beyond the pyramid.
    #[error(
        "surround level {centre} + {delta} = {surround} is beyond the last pyramid level {last}"
    )]
    SurroundOutOfPyramid {
        /// Centre level `c`.
        centre: usize,
        /// Delta `δ`.
        delta: usize,
        /// `c + δ`.
        surround: usize,
        /// Last level `n_levels - 1`.
        last: usize,
    },
    /// A filter or kernel could not be built from the parameters.
    #[error("invalid {what} for the orientation filter: {detail}")]
    Filter {
        /// Which filter.
        what: &'static str,
        /// The underlying error, formatted.
        detail: String,
    },
}
