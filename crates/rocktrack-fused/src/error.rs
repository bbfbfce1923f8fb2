//! The error type of the fused detector.

/// What can go wrong when building or running a [`crate::FusedDetector`].
#[derive(Debug, thiserror::Error)]
pub enum FusedError {
    /// A parameter is out of its range.
    #[error("fused.{name} = {value}: {reason}")]
    InvalidParam {
        /// Dotted key below `fused`.
        name: &'static str,
        /// The offending value.
        value: String,
        /// The valid range.
        reason: String,
    },
    /// The verifier model does not fit this detector (corrupt, or trained on other features).
    #[error("verifier model: {0}")]
    Model(String),
    /// The scene stage refused its input (e.g. a camera mask of the wrong size).
    #[error("scene mask: {0}")]
    Scene(String),
    /// The saliency candidate stage has invalid parameters.
    #[error("saliency candidates: {0}")]
    Saliency(String),
}
