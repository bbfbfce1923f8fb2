//! Itti–Koch–Niebur saliency (Itti, Koch & Niebur 1998) and Otsu ROI extraction: pipeline A
//! of the rock detector (spec §1, paper §3.1). A frame becomes intensity and colour-opponent
//! Gaussian pyramids, 42 centre–surround feature maps (intensity, RG/BY double opponency,
//! Gabor orientation), the normalisation operator N(·), three conspicuity maps and the
//! saliency map S at level 4; S is upsampled to the frame, quantised to 8 bits, thresholded
//! with Otsu's level and split into 8-connected blobs, each a [`rocktrack_core::Detection`].
//! Every ambiguity of spec §6 that touches saliency is a typed option of [`SaliencyParams`]
//! with the spec default, and [`SaliencyParams::authors_port`] reproduces the authors' ROS
//! port (spec §4) for comparison runs.
//!
//! This crate does not track ROIs over time (`rocktrack-track`), read frames
//! (`rocktrack-io`) or filter ROIs by size; it never fails at compute time: parameters are
//! validated when a [`SaliencyDetector`] is built.
//!
//! # Example
//!
//! ```
//! use rocktrack_core::{Frame, Plane};
//! use rocktrack_saliency::{SaliencyDetector, SaliencyParams};
//!
//! // A bright disc on a flat field.
//! let img = Plane::from_shape_fn((128, 160), |(y, x)| {
//!     let d2 = (x as f32 - 100.0).powi(2) + (y as f32 - 60.0).powi(2);
//!     if d2 < 100.0 { 200.0 } else { 50.0 }
//! });
//! let detector = SaliencyDetector::new(SaliencyParams::default())?;
//! let out = detector.detect(&Frame::Grey(img));
//! assert_eq!(out.result.saliency.dim(), (8, 10)); // level 4 = 1/16
//! assert_eq!(out.rois.detections.len(), 1);
//! let roi = &out.rois.detections[0];
//! assert!(roi.bbox.x < 100.0 && roi.bbox.right() > 100.0);
//! assert!(roi.bbox.y < 60.0 && roi.bbox.bottom() > 60.0);
//! # Ok::<(), rocktrack_saliency::SaliencyError>(())
//! ```

mod channels;
mod detector;
mod error;
mod model;
mod normalize;
mod params;
pub mod reference;
mod roi;

pub use channels::{broadly_tuned, colour_mask, intensity};
pub use detector::{SaliencyDetection, SaliencyDetector};
pub use error::SaliencyError;
pub use model::{FeatureKind, FeatureMap, NormRecord, NormTarget, SaliencyResult, saliency};
pub use normalize::{NormStats, normalize, normalize_in_place};
pub use params::{
    CentroidRule, ColourMask, NORM_RANGE, Normalization, NormalizationOrder, Opponency,
    PyramidSize, Quantization, Rescale, RoiConnectivity, RoiParams, SaliencyParams,
};
/// The orientation filters, size rules and across-scale interpolations are
/// `rocktrack-pyramid`'s own (one definition each).
pub use rocktrack_pyramid::{AcrossScaleInterpolation, OrientationFilter, SizeRule};
/// Grey morphology (the closing of the authors' port) is `rocktrack-segment`'s own.
pub use rocktrack_segment::{ellipse_half_widths, grey_closing, grey_dilate, grey_erode};
pub use roi::{Rois, extract_rois};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
