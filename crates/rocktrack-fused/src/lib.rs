//! The fused rock detector of rocktrack (issue #17): built from the paper's two cues and what
//! they lack on real terrain. Per frame:
//!
//! 1. **Scene mask** ([`rocktrack_scene`]): sky above the horizon and an optional static camera
//!    mask (rover or lander hardware) are excluded; candidates mostly inside them are dropped.
//! 2. **Candidates**: the grey frame is *detrended* by a robust large-scale background (block
//!    medians), so thresholds are relative to the local soil, and thresholded at a few
//!    multiples of its robust noise scale σ into bright regions (lit faces), dark regions
//!    (shaded faces, cast shadows) and merged regions (a lit face with its shadow); on colour
//!    frames the chromaticity `(R − B) / (R + G + B)`, detrended the same way, adds regions
//!    of another colour than the local soil (a grey rock on reddish dust can have the dust's
//!    brightness); saliency ROIs (Itti–Koch–Niebur, Otsu on S combined at a fine level) add
//!    the paper's first cue.
//! 3. **Features** ([`FEATURE_NAMES`]): size, fill, contrast to a surrounding ring, texture,
//!    edge strength, local Otsu separability, eccentricity, solidity, Hu invariants, agreement of
//!    the lit → shadow vector with the frame's shading direction, saliency, height below the
//!    horizon, colour contrast to the ring — all dimensionless.
//! 4. **Verifier**: a gradient-boosted-trees model ([`rocktrack_learn`]) scores each candidate
//!    in `[0, 1]`; greedy non-maximum suppression keeps the best of overlapping candidates; the
//!    score is [`rocktrack_core::Detection::confidence`].
//!
//! The shipped model ([`DEFAULT_MODEL_JSON`]) is trained reproducibly by `cargo xtask train`.
//! This crate does not read files (the pipeline loads models and masks through
//! `rocktrack-io`) and does not track.
//!
//! # Example
//!
//! ```
//! use rocktrack_core::{Frame, Plane};
//! use rocktrack_fused::{FusedDetector, FusedParams};
//! use rocktrack_scene::SceneParams;
//!
//! // Textured soil with a sun-lit rock and its shadow.
//! let mut grey = Plane::from_shape_fn((120, 160), |(y, x)| 110.0 + ((x * 7 + y * 13) % 9) as f32);
//! for y in 50..70 {
//!     for x in 60..80 {
//!         grey[[y, x]] = 200.0;
//!     }
//!     for x in 80..92 {
//!         grey[[y, x]] = 35.0;
//!     }
//! }
//! let detector = FusedDetector::with_default_model(FusedParams::default(), SceneParams::default())?;
//! let out = detector.detect(&Frame::Grey(grey), None)?;
//! for d in &out.ranked {
//!     assert!((0.0..=1.0).contains(&d.confidence));
//! }
//! assert!(out.ranked.iter().any(|d| d.bbox.x >= 55.0 && d.bbox.right() <= 97.0));
//! # Ok::<(), rocktrack_fused::FusedError>(())
//! ```

mod candidates;
mod detector;
mod error;
mod features;
mod integral;
mod params;
mod training;

pub use candidates::{Candidate, CandidateKind, Prepared};
pub use detector::{
    CandidateStage, DEFAULT_MODEL_JSON, FrameCandidates, FusedDetector, FusedFrame,
    ScoredCandidate, default_model, rank,
};
pub use error::FusedError;
pub use features::{FEATURE_NAMES, N_FEATURES, ShadingDirection};
pub use params::FusedParams;
pub use training::{best_iou, label_candidates};

#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
