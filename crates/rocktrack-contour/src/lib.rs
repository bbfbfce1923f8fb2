//! Border following, image moments, Hu invariants and Hu-moment shape distances for the
//! shape pipeline (spec §2.4–2.7), reproducing OpenCV bit for bit where OpenCV is exact:
//! Suzuki–Abe border following as `cv::findContours` (OpenCV ≥ 3.2: the image is implicitly
//! surrounded by background), polygon (Green's theorem) and raster moments as `cv::moments`,
//! Hu's invariants as `cv::HuMoments` and the distances I1/I2/I3 as `cv::matchShapes`.
//!
//! This crate does not threshold, label components or filter blobs (`rocktrack-segment`), and it
//! does not decide which blobs match across frames (`rocktrack-shape`, `rocktrack-track`).
//!
//! # Example
//!
//! ```
//! use rocktrack_contour::{
//!     hu_moments, polygon_moments, shape_distance, DegenerateRule, PixelPoint, ShapeDistance,
//!     ShapeMetric,
//! };
//! use rocktrack_core::ShapeDescriptor;
//!
//! let p = |x, y| PixelPoint::new(x, y);
//! let rect = polygon_moments(&[p(0, 0), p(0, 40), p(60, 40), p(60, 0)]);
//! let tri = polygon_moments(&[p(0, 0), p(0, 30), p(40, 0)]);
//! assert_eq!(rect.m00, 2400.0);
//! let (a, b) = (ShapeDescriptor { hu: hu_moments(&rect) }, ShapeDescriptor { hu: hu_moments(&tri) });
//! let d = shape_distance(&a, &b, ShapeMetric::I1, DegenerateRule::OpenCv4);
//! assert!(matches!(d, ShapeDistance::Value(v) if (v - 0.358161).abs() < 1e-6));
//! ```

mod border;
mod distance;
mod error;
mod hu;
mod moments;
mod point;

pub use border::{
    BorderKind, ChainApprox, Contour, RetrievalMode, find_contours, outer_contours,
    trace_outer_border,
};
pub use distance::{DegenerateRule, HU_EPSILON, ShapeDistance, ShapeMetric, shape_distance};
pub use error::ContourError;
pub use hu::{hu_moments, shape_descriptor};
pub use moments::{Moments, polygon_moments, polygon_moments_f64, raster_moments};
pub use point::PixelPoint;
