//! Segmentation primitives of rocktrack: 256-bin histograms, Otsu's level with OpenCV's exact
//! semantics (Otsu 1979; spec §1.8), the two percentile levels of the paper's "MAT" step
//! (spec §2.2), binarisation modes, OpenCV-exact grey conversion (spec §2.1) and 8-bit
//! quantisation (spec §1.7; also streamed, with its histogram, from a map given by
//! interpolated rows), connected components with area, box and centroid, and the blob
//! area filter (spec §2.3), and grey morphology with OpenCV's elliptical element (the
//! closing of the authors' saliency port, spec §4).
//!
//! Every decision value is computed first and applied second (`otsu_level` then
//! `binarize_above`, `percentile_levels` then `binarize`), so it can be logged and compared.
//! This crate deliberately does not trace contours or compute moments (`rocktrack-contour`),
//! compose a detector (`rocktrack-shape`) or read files.
//!
//! # Example
//!
//! ```
//! use ndarray::array;
//! use rocktrack_segment::{
//!     Connectivity, Histogram, TailFraction, ThresholdMode, binarize, connected_components,
//!     otsu_level, percentile_levels,
//! };
//!
//! let img = array![[10u8, 10, 90, 200], [10, 90, 90, 200], [90, 90, 90, 90]];
//! let hist = Histogram::from_u8(img.view());
//! assert_eq!(otsu_level(&hist), 90); // the two 200s are above it
//!
//! let levels = percentile_levels(&hist, TailFraction::from_ratio(1, 6)?);
//! assert_eq!((levels.t0, levels.t1), (10, 200));
//! let mask = binarize(img.view(), levels, ThresholdMode::BothTails);
//! let comps = connected_components(mask.view(), Connectivity::Eight);
//! assert_eq!(comps.blobs.len(), 2);
//! assert_eq!(comps.blobs[1].area, 2);
//! # Ok::<(), rocktrack_segment::SegmentError>(())
//! ```

mod binarize;
mod components;
mod error;
mod filter;
mod grey;
mod histogram;
mod morphology;
mod otsu;
mod percentile;
mod quantize;

pub use binarize::{ThresholdMode, Thresholds, binarize, binarize_above, thresholds_for};
pub use components::{
    Blob, Components, Connectivity, PixelCoord, Run, RunComponents, connected_components,
    label_runs, large_blobs, threshold_large_blobs,
};
pub use error::SegmentError;
pub use filter::{MinArea, filter_blobs};
pub use grey::{
    grey_u8_from_frame, grey_u8_from_rgb, grey_u8_from_rgb8, u8_from_plane, u8_from_plane_minmax,
};
pub use histogram::Histogram;
pub use morphology::{ellipse_half_widths, grey_closing, grey_dilate, grey_erode};
pub use otsu::{OtsuSplit, otsu_level, otsu_mask};
pub use percentile::{PercentileLevels, TailFraction, percentile_levels};
pub use quantize::{
    LerpRows, QuantizeScratch, min_max, min_max_lanes8, quantize_lerp_rows,
    quantize_lerp_rows_portable, u8_from_plane_minmax_f32,
};

pub use rocktrack_core::Mask;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
