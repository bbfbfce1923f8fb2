//! The shape-pipeline rock detector of rocktrack (paper §3.2, spec pipeline B): an 8-bit grey
//! frame is split by two percentile levels (the paper's "MAT" step, both histogram tails by
//! default), the foreground is labelled into 8-connected blobs, small blobs are dropped, and
//! every remaining blob becomes a [`rocktrack_core::Detection`] with its raster box, centroid
//! and area and the Hu invariants of its outer border (Suzuki–Abe, Green's-theorem moments).
//!
//! It composes `rocktrack-segment` and `rocktrack-contour` and adds no image processing of its
//! own. It deliberately does not match blobs across frames (Hu distances and labelling are in
//! `rocktrack-track`), read files or draw.
//!
//! # Example
//!
//! ```
//! use rocktrack_core::{Frame, Plane};
//! use rocktrack_shape::{ShapeDetector, ShapeParams};
//! use rocktrack_segment::MinArea;
//!
//! // Mid-grey soil with a dark 10×9 rock and a sun-lit 10×9 rock (each over 5 % of the frame).
//! let mut grey = Plane::from_elem((40, 40), 120.0);
//! for y in 5..14 {
//!     for x in 4..14 {
//!         grey[[y, x]] = 30.0;
//!         grey[[y + 20, x + 22]] = 220.0;
//!     }
//! }
//! let params = ShapeParams { min_area: MinArea::Pixels(10), ..ShapeParams::default() };
//! let detector = ShapeDetector::new(params)?;
//! let out = detector.detect(&Frame::Grey(grey));
//! assert_eq!((out.levels.t0, out.levels.t1), (30, 220));
//! assert_eq!(out.detections.len(), 2);
//! let b = out.detections[1].bbox;
//! assert_eq!((b.x, b.y, b.width, b.height), (26.0, 25.0, 10.0, 9.0));
//! assert!(out.detections[1].shape.is_some());
//! # Ok::<(), rocktrack_shape::ShapeError>(())
//! ```

mod detector;
mod error;

pub use detector::{BlobShapes, MomentsSource, ShapeDetector, ShapeFrame, ShapeParams};
pub use error::ShapeError;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
