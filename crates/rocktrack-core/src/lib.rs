//! The shared vocabulary of rocktrack: planes, masks, frames, points, boxes, detections and
//! labelled boxes. Every other rocktrack crate speaks in these types; this crate does no IO,
//! no image processing and holds no algorithm beyond box geometry (IoU).
//!
//! # Conventions (stated once, used everywhere)
//!
//! * **Arrays are `[y, x]`.** A [`Plane`] is an `Array2<f32>` and a [`Mask`] an `Array2<bool>`,
//!   both indexed `[y, x]` (row, column) with shape `(height, width)`. Read-only inputs are
//!   passed as [`ndarray::ArrayView2`]; functions return owned arrays.
//! * **Value range.** Intensity planes hold values in `[0, 255]` whatever the source bit depth
//!   (16-bit samples are divided by 257 when decoded), so 8-bit inputs are represented exactly.
//! * **Pixel centres.** Pixel `(x, y)` (column `x`, row `y`) has its centre at the continuous
//!   coordinate `(x, y)`: the origin is the centre of the top-left pixel and `y` grows
//!   downwards, as in OpenCV. Centroids ([`Point`]) are means of pixel-centre coordinates.
//! * **Boxes are half-open.** A [`BBox`] `{ x, y, width, height }` covers `[x, x + width) ×
//!   [y, y + height)`; an integer box of a blob covers columns `x ..= x + width - 1` and rows
//!   `y ..= y + height - 1`, so its area is `width · height` pixels. This is the MOTChallenge
//!   `x,y,w,h` convention without the old "+1" rule.
//! * **Frames are numbered from 1** ([`FrameNumber`]), as in MOTChallenge files.
//!
//! # Example
//!
//! ```
//! use rocktrack_core::{BBox, Detection, Point};
//!
//! let a = BBox::new(0.0, 0.0, 10.0, 10.0).unwrap();
//! let b = BBox::new(5.0, 0.0, 10.0, 10.0).unwrap();
//! assert!((a.iou(&b) - 50.0 / 150.0).abs() < 1e-12);
//!
//! let det = Detection::new(a, Point::new(4.5, 4.5), 100.0);
//! assert_eq!(det.track_id, None);
//! ```

mod detection;
mod error;
mod frame;
mod geom;

pub use detection::{Detection, FrameLabels, FrameNumber, LabelledBox, ShapeDescriptor, TrackId};
pub use error::CoreError;
pub use frame::{Frame, Mask, Plane, RgbFrame, row_slice};
pub use geom::{BBox, Point};

/// Re-exported so downstream crates name one `ndarray` version.
pub use ndarray;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
