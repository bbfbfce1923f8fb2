//! One configuration type for "some tracker", for pipelines that choose the tracker in TOML.

use serde::{Deserialize, Serialize};

use crate::{CentroidParams, CentroidTracker, ShapeParams, ShapeTracker, TrackError, Tracker};

/// Either tracker's parameters, tagged by `method`.
///
/// In TOML: `method = "centroid"` followed by any [`CentroidParams`] fields, or
/// `method = "shape"` followed by any [`ShapeParams`] fields. The default is the centroid
/// tracker with its defaults.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum TrackerParams {
    /// The nearest-centroid tracker (spec §1.9).
    Centroid(CentroidParams),
    /// The Hu-shape tracker (spec §2.8).
    Shape(ShapeParams),
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams::Centroid(CentroidParams::default())
    }
}

impl TrackerParams {
    /// Builds the tracker for frames `frame_width` pixels wide.
    ///
    /// # Errors
    /// As [`CentroidTracker::new`] and [`ShapeTracker::new`].
    pub fn build(&self, frame_width: usize) -> Result<Box<dyn Tracker + Send>, TrackError> {
        Ok(match *self {
            TrackerParams::Centroid(p) => Box::new(CentroidTracker::new(p, frame_width)?),
            TrackerParams::Shape(p) => Box::new(ShapeTracker::new(p, frame_width)?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CentroidAssignment, Gate, ShapeAssignment};

    #[test]
    fn parses_either_tracker_from_toml() {
        let p: TrackerParams = toml::from_str("method = \"centroid\"").unwrap();
        assert_eq!(p, TrackerParams::default());
        let p: TrackerParams =
            toml::from_str("method = \"centroid\"\nassignment = \"hungarian\"\n").unwrap();
        let TrackerParams::Centroid(c) = p else {
            panic!("centroid expected")
        };
        assert_eq!(c.assignment, CentroidAssignment::Hungarian);
        let p: TrackerParams = toml::from_str(
            "method = \"shape\"\nassignment = \"hungarian\"\ngate = { kind = \"pixels\", value = 9.0 }\n",
        )
        .unwrap();
        assert_eq!(
            p,
            TrackerParams::Shape(ShapeParams {
                assignment: ShapeAssignment::Hungarian,
                gate: Gate::Pixels(9.0),
                ..ShapeParams::default()
            })
        );
        assert!(toml::from_str::<TrackerParams>("method = \"shape\"\nbogus = 1\n").is_err());
        assert!(toml::from_str::<TrackerParams>("method = \"kalman\"").is_err());
    }

    #[test]
    fn builds_and_validates() {
        let mut tr = TrackerParams::default().build(640).unwrap();
        assert_eq!(tr.update(Vec::new()), Vec::new());
        let bad = TrackerParams::Shape(ShapeParams {
            max_cost: -1.0,
            ..ShapeParams::default()
        });
        assert!(bad.build(640).is_err());
    }
}
