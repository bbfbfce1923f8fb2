//! Hu-moment shape distances I1 (paper eq. 10), I2 and I3.
//!
//! Spec §2.7; definitions and the degenerate-shape rule as OpenCV's `cv::matchShapes`
//! (`imgproc/src/matchcontours.cpp`, `CONTOURS_MATCH_I1/I2/I3`).

use rocktrack_core::ShapeDescriptor;
use serde::{Deserialize, Serialize};

/// Hu moments of magnitude at most this are skipped by every metric (OpenCV's `eps = 1e-5`).
pub const HU_EPSILON: f64 = 1e-5;

/// Which Hu-moment distance to compute. With `m_i = sgn(h_i)·log10|h_i|` and only the terms where
/// both `|h_iᴬ| > 1e-5` and `|h_iᴮ| > 1e-5`:
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeMetric {
    /// `Σ |1/m_iᴬ − 1/m_iᴮ|`, the paper's eq. 10 (`CONTOURS_MATCH_I1`). The default.
    #[default]
    I1,
    /// `Σ |m_iᴬ − m_iᴮ|` (`CONTOURS_MATCH_I2`).
    I2,
    /// `max |m_iᴬ − m_iᴮ| / |m_iᴬ|` (`CONTOURS_MATCH_I3`; not symmetric).
    I3,
}

/// What to return when exactly one of the two shapes has a non-zero Hu moment.
///
/// Serialised as `"open_cv4"` / `"open_cv2"` (`"opencv4"` / `"opencv2"` are accepted too).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DegenerateRule {
    /// OpenCV ≥ 3 (`anyA != anyB`): [`ShapeDistance::Incomparable`] (OpenCV's `DBL_MAX`) when
    /// exactly one shape has some non-zero Hu moment (however small); two all-zero shapes are at
    /// distance 0. The default.
    #[default]
    #[serde(alias = "opencv4")]
    OpenCv4,
    /// OpenCV 2.4 (the paper's era): no special case, so a degenerate pair is at distance 0.
    #[serde(alias = "opencv2")]
    OpenCv2,
}

/// The result of [`shape_distance`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ShapeDistance {
    /// A finite, non-negative distance.
    Value(f64),
    /// The shapes cannot be compared: exactly one is degenerate (OpenCV's `DBL_MAX`).
    Incomparable,
}

impl ShapeDistance {
    /// The distance, or `None` for [`ShapeDistance::Incomparable`].
    pub fn value(self) -> Option<f64> {
        match self {
            Self::Value(v) => Some(v),
            Self::Incomparable => None,
        }
    }

    /// The distance as OpenCV reports it: [`ShapeDistance::Incomparable`] is `f64::MAX`.
    pub fn to_opencv(self) -> f64 {
        self.value().unwrap_or(f64::MAX)
    }
}

/// The distance between shapes `a` and `b` under `metric`, with OpenCV's `log10`, its `1e-5`
/// skip rule and the degenerate-shape `rule` (spec §2.7).
pub fn shape_distance(
    a: &ShapeDescriptor,
    b: &ShapeDescriptor,
    metric: ShapeMetric,
    rule: DegenerateRule,
) -> ShapeDistance {
    let mut result = 0.0f64;
    let mut any_a = false;
    let mut any_b = false;
    for (&ha, &hb) in a.hu.iter().zip(&b.hu) {
        let ama = ha.abs();
        let amb = hb.abs();
        any_a |= ama > 0.0;
        any_b |= amb > 0.0;
        if ama > HU_EPSILON && amb > HU_EPSILON {
            let la = sign(ha) * ama.log10();
            let lb = sign(hb) * amb.log10();
            match metric {
                ShapeMetric::I1 => result += (-(1.0 / la) + 1.0 / lb).abs(),
                ShapeMetric::I2 => result += (-la + lb).abs(),
                ShapeMetric::I3 => {
                    let mmm = ((la - lb) / la).abs();
                    if result < mmm {
                        result = mmm;
                    }
                }
            }
        }
    }
    if rule == DegenerateRule::OpenCv4 && any_a != any_b {
        ShapeDistance::Incomparable
    } else {
        ShapeDistance::Value(result)
    }
}

/// `sgn(v)` with `sgn(0) = 0` (OpenCV's `sma`/`smb`).
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}
