//! Spatial gates shared by both trackers (spec §1.9 DEFAULT, §2.8 optional spatial gate).

use serde::{Deserialize, Serialize};

use crate::TrackError;

/// A maximum distance between the points of a previous track and a current detection.
///
/// A pair is admissible when its distance is `≤` the gate radius (spec §1.9 DEFAULT; the
/// authors' ROS port uses a strict `< 32 px`, which differs only on exact equality).
///
/// In TOML: `gate = { kind = "none" }`, `gate = { kind = "pixels", value = 32.0 }` or
/// `gate = { kind = "fraction_of_width", value = 0.05 }`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "kind",
    content = "value",
    rename_all = "snake_case",
    deny_unknown_fields
)]
pub enum Gate {
    /// No spatial gate (the paper's eq. 4 has none).
    None,
    /// A radius in pixels, `≥ 0` (`+∞` allowed and equivalent to [`Gate::None`]).
    Pixels(f64),
    /// A radius as a fraction of the frame width, `≥ 0`: the spec DEFAULT is 32 px at a
    /// width of 640 px, i.e. `0.05`, scaling linearly with the width.
    FractionOfWidth(f64),
}

impl Gate {
    /// The spec §1.9 default: `FractionOfWidth(0.05)` (32 px at 640 px width).
    pub const DEFAULT: Gate = Gate::FractionOfWidth(0.05);

    /// The gate radius in pixels for a frame `frame_width` pixels wide (`+∞` for
    /// [`Gate::None`]).
    ///
    /// # Errors
    /// [`TrackError::InvalidParameter`] for a negative or NaN value,
    /// [`TrackError::ZeroFrameWidth`] for a fractional gate with `frame_width == 0`.
    pub fn radius_px(&self, frame_width: usize) -> Result<f64, TrackError> {
        match *self {
            Gate::None => Ok(f64::INFINITY),
            Gate::Pixels(px) => {
                check_non_negative("gate", px)?;
                Ok(px)
            }
            Gate::FractionOfWidth(fraction) => {
                check_non_negative("gate", fraction)?;
                if frame_width == 0 {
                    return Err(TrackError::ZeroFrameWidth { fraction });
                }
                Ok(fraction * frame_width as f64)
            }
        }
    }
}

impl Default for Gate {
    fn default() -> Self {
        Gate::DEFAULT
    }
}

/// `value ≥ 0` and not NaN (`+∞` allowed).
pub(crate) fn check_non_negative(name: &'static str, value: f64) -> Result<(), TrackError> {
    if value.is_nan() || value < 0.0 {
        Err(TrackError::InvalidParameter {
            name,
            value,
            reason: "must be non-negative and not NaN",
        })
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn radius_scales_with_width() {
        assert_eq!(Gate::DEFAULT.radius_px(640), Ok(32.0));
        assert_eq!(Gate::DEFAULT.radius_px(1280), Ok(64.0));
        assert_eq!(Gate::Pixels(7.5).radius_px(0), Ok(7.5));
        assert_eq!(Gate::None.radius_px(0), Ok(f64::INFINITY));
    }

    #[test]
    fn invalid_gates_are_errors() {
        assert!(matches!(
            Gate::Pixels(-1.0).radius_px(640),
            Err(TrackError::InvalidParameter { name: "gate", .. })
        ));
        assert!(Gate::Pixels(f64::NAN).radius_px(640).is_err());
        assert!(Gate::FractionOfWidth(f64::NAN).radius_px(640).is_err());
        assert_eq!(
            Gate::FractionOfWidth(0.05).radius_px(0),
            Err(TrackError::ZeroFrameWidth { fraction: 0.05 })
        );
    }
}
