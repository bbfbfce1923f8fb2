use thiserror::Error;

/// Errors raised when building scene or pan parameters from user-supplied values.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SynthError {
    /// A TOML document could not be parsed or does not match the parameter schema (the
    /// message names the offending key, e.g. "unknown field `foo`").
    #[error("{source_name}: {message}")]
    Toml {
        /// Where the TOML came from (a preset name, "overrides", a file path).
        source_name: String,
        /// The parser's message.
        message: String,
    },
    /// An override names a key that the parameter set does not have.
    #[error("unknown parameter key `{key}`")]
    UnknownKey {
        /// Dotted key path, e.g. `camera.pich_deg`.
        key: String,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter `{key}` = {value}: {reason}")]
    InvalidParam {
        /// Dotted key path.
        key: &'static str,
        /// The rejected value, formatted.
        value: String,
        /// The valid range or rule.
        reason: &'static str,
    },
    /// An input image or label set handed to a pan or scene builder is unusable.
    #[error("invalid input: {0}")]
    InvalidInput(String),
}
