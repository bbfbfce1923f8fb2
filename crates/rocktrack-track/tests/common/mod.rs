//! Helpers shared by the integration tests: synthetic detections and id extraction.
#![allow(dead_code)]

use rocktrack_core::{BBox, Detection, Point, ShapeDescriptor};
use rocktrack_track::Tracker;

/// A detection centred at `(x, y)` with pixel area `area` and a square box of that area.
pub fn det(x: f64, y: f64, area: f64) -> Detection {
    let side = area.sqrt();
    let bbox = BBox {
        x: x - side / 2.0,
        y: y - side / 2.0,
        width: side,
        height: side,
    };
    Detection::new(bbox, Point::new(x, y), area)
}

/// A detection at `(x, y)`, area 100.
pub fn pt(x: f64, y: f64) -> Detection {
    det(x, y, 100.0)
}

/// A detection at `(x, y)` with a shape whose only Hu moment above 1e-5 is `h1 = 10^(1/g)`,
/// so the I1 distance between two such shapes is `|g_a − g_b|` (`g < 0`).
pub fn shaped(x: f64, y: f64, g: f64) -> Detection {
    let mut d = pt(x, y);
    let mut hu = [0.0; 7];
    hu[0] = 10f64.powf(1.0 / g);
    d.shape = Some(ShapeDescriptor { hu });
    d
}

/// The track ids of one output frame.
pub fn ids(frame: &[Detection]) -> Vec<u64> {
    frame
        .iter()
        .map(|d| d.track_id.expect("tracker sets every id").0)
        .collect()
}

/// Runs `tracker` over `frames` and returns the ids of every frame.
pub fn run(tracker: &mut dyn Tracker, frames: &[Vec<Detection>]) -> Vec<Vec<u64>> {
    frames
        .iter()
        .map(|f| ids(&tracker.update(f.clone())))
        .collect()
}
