//! Border following, image moments, Hu invariants and Hu-moment shape distances for the
//! shape pipeline (spec §2.4–2.7), reproducing OpenCV bit for bit where OpenCV is exact:
//! Suzuki–Abe border following as `cv::findContours` (OpenCV ≥ 3.2: the image is implicitly
//! surrounded by background), polygon (Green's theorem) and raster moments as `cv::moments`,
//! Hu's invariants as `cv::HuMoments` and the distances I1/I2/I3 as `cv::matchShapes`.
//!
//! This crate does not threshold, label components or filter blobs (`rocktrack-segment`), and it
//! does not decide which blobs match across frames (`rocktrack-shape`, `rocktrack-track`).
//!
//! Contour points are [`PixelPoint`]s (integer pixel centres, `x` = column, `y` = row); masks
//! are `ArrayView2<'_, bool>` indexed `[y, x]`. The hierarchy is expressed with `Option`s and
//! [`BorderKind`], shape-distance degeneracy with [`ShapeDistance::Incomparable`]: no −1 or
//! `DBL_MAX` sentinels.
//!
//! # Example
//!
//! ```
//! use ndarray::array;
//! use rocktrack_contour::{
//!     ChainApprox, DegenerateRule, PixelPoint, RetrievalMode, ShapeDistance, ShapeMetric,
//!     find_contours, polygon_moments, shape_descriptor, shape_distance,
//! };
//!
//! // A 3×3 ring: one outer border (down the left side first) and one hole border.
//! let mask = array![[true, true, true], [true, false, true], [true, true, true]];
//! let contours = find_contours(mask.view(), RetrievalMode::Tree, ChainApprox::Simple);
//! assert_eq!(contours.len(), 2);
//! let p = |x, y| PixelPoint::new(x, y);
//! assert_eq!(contours[0].points, [p(0, 0), p(0, 2), p(2, 2), p(2, 0)]);
//! assert_eq!(contours[1].parent, Some(0));
//!
//! // Spec §2.7: rectangle A vs triangle B.
//! let a = shape_descriptor(&polygon_moments(&[p(0, 0), p(0, 40), p(60, 40), p(60, 0)]));
//! let b = shape_descriptor(&polygon_moments(&[p(0, 0), p(0, 30), p(40, 0)]));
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
pub use moments::{Moments, polygon_moments, polygon_moments_f64, raster_moments, span_moments};
pub use point::PixelPoint;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
