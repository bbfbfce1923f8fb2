//! Streaming multi-object trackers for rocktrack detections: the nearest-centroid (k-NN)
//! tracker of the saliency pipeline (Shaukat et al. 2013, §3.1, eq. 4; spec §1.9) and the
//! Hu-shape tracker of the blob pipeline (§3.2, eq. 10; spec §2.8).
//!
//! A [`Tracker`] is fed one frame's detections at a time and hands them back, in the same
//! order, with [`Detection::track_id`](rocktrack_core::Detection::track_id) set. It remembers
//! only the last frame (plus frame t−2 with the t−2 fallback, and tracks surviving missed
//! frames with `max_missed > 0`), so memory stays flat over arbitrarily long sequences; ids
//! come from a per-tracker counter starting at 0 and are never reused. The association rules
//! are deterministic: same input, same ids, bit for bit.
//!
//! # Association rules
//!
//! A pair (previous track, current detection) is *admissible* when it passes every gate
//! (distance, area ratio, shape threshold, degenerate-shape rule). Then:
//!
//! * **greedy** (default) takes admissible pairs in increasing cost, one-to-one, ties broken by
//!   (lower current index, lower previous index);
//! * **Hungarian** maximises the **number** of admissible matches first and, among matchings of
//!   that size, minimises the **total** cost (minimising the total alone would be won by matching
//!   nothing). Inadmissible cells are forbidden (`+∞`) for `rocktrack_assign::
//!   linear_sum_assignment`, which replaces them by a prohibitive constant larger than any sum
//!   of admissible costs and drops the pairs that land on one. To keep that constant from
//!   swamping small costs in floating point (the "large constant" pitfall), admissible costs are
//!   first scaled to `[0, 1]`, and only rows and columns with an admissible pair enter the matrix;
//! * **paper-literal** (centroid only) gives each detection its nearest admissible previous id,
//!   with no exclusivity; **authors' port** (centroid only) lets the closest of several claimants
//!   keep an id and leaves the others unmatched.
//!
//! Unmatched detections start new tracks; unmatched tracks end, unless `max_missed > 0` keeps
//! them, at their last position, for that many frames.
//!
//! This crate does not detect anything, predict motion (no Kalman filter: a surviving track
//! waits at its last position), read files, or score tracks (that is `rocktrack-eval`).
//!
//! # Example
//!
//! ```
//! use rocktrack_core::{BBox, Detection, Point, TrackId};
//! use rocktrack_track::{CentroidParams, CentroidTracker, Tracker};
//!
//! let det = |x: f64, y: f64| {
//!     Detection::new(BBox::new(x - 5.0, y - 5.0, 10.0, 10.0).unwrap(), Point::new(x, y), 100.0)
//! };
//! // Spec DEFAULT: greedy one-to-one, 32 px gate at 640 px width, area ratio 4.
//! let mut tracker = CentroidTracker::new(CentroidParams::default(), 640).unwrap();
//! let f0 = tracker.update(vec![det(100.0, 100.0), det(300.0, 100.0)]);
//! let f1 = tracker.update(vec![det(305.0, 102.0), det(104.0, 99.0), det(500.0, 400.0)]);
//! let ids = |f: &[Detection]| f.iter().map(|d| d.track_id.unwrap().0).collect::<Vec<_>>();
//! assert_eq!(ids(&f0), [0, 1]);
//! assert_eq!(ids(&f1), [1, 0, 2]); // the far detection is a new track
//! ```

mod centroid;
mod config;
mod engine;
mod error;
mod gate;
mod shape;

pub use centroid::{AreaMeasure, CentroidAssignment, CentroidParams, CentroidTracker, TrackPoint};
pub use config::TrackerParams;
pub use error::TrackError;
pub use gate::Gate;
pub use shape::{ShapeAssignment, ShapeParams, ShapeTracker};

/// Re-exported so configurations can name the shape metric and degenerate rule.
pub use rocktrack_contour::{DegenerateRule, ShapeMetric};

use rocktrack_core::Detection;

/// A streaming tracker: one call per frame, in frame order.
pub trait Tracker {
    /// Associates one frame's detections with the tracks of the previous frame(s).
    ///
    /// Returns the same detections in the same order with every `track_id` set (any id they
    /// carried on input is overwritten). A detection that continues a track gets its id; any
    /// other gets a fresh id, issued in increasing input order. An empty frame is allowed (and
    /// ends every track unless tracks survive missed frames).
    fn update(&mut self, detections: Vec<Detection>) -> Vec<Detection>;

    /// Forgets every track, e.g. at a cut between sequences. The id counter is **not** reset,
    /// so ids stay unique over the tracker's lifetime; build a new tracker to restart at 0.
    fn reset(&mut self);

    /// Number of frames so far whose detections exceeded the tracker's cap, so that some were
    /// kept out of association (only the shape tracker has one: see
    /// [`ShapeParams::max_detections`]). Default 0.
    fn n_capped_frames(&self) -> usize {
        0
    }
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
