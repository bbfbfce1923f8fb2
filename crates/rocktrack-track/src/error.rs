use thiserror::Error;

/// Errors raised when a tracker is constructed from invalid parameters.
///
/// Tracking itself never fails: every parameter is checked once, by the tracker constructors
/// ([`crate::CentroidTracker::new`], [`crate::ShapeTracker::new`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrackError {
    /// A numeric parameter is outside its valid range.
    #[error("invalid {name} {value}: {reason}")]
    InvalidParameter {
        /// The parameter, as named in the configuration (`gate`, `area_ratio`, ...).
        name: &'static str,
        /// The value supplied.
        value: f64,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// A gate is a fraction of the frame width but the frame width is 0.
    #[error("gate is a fraction ({fraction}) of the frame width, but the frame width is 0")]
    ZeroFrameWidth {
        /// The fraction configured.
        fraction: f64,
    },
}
