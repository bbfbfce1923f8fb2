//! A small, deterministic gradient-boosted-trees classifier for rocktrack's learned candidate
//! verifier: a vector of a few dozen `f64` features per candidate region in, the probability
//! that the region is a rock out.
//!
//! It does binary classification only: no regression, multiclass, ranking, feature
//! engineering, early stopping or file IO (models travel as JSON strings; the caller reads
//! and writes files).
//!
//! # Why hand-written
//!
//! linfa and smartcore pull large dependency trees (BLAS / ndarray-linalg, or many crates)
//! for what is a few hundred lines here, and we need models that are byte-identical across
//! machines and thread counts and fit in a small JSON file. Training is single-threaded and
//! every floating-point sum runs in a fixed order, so a model is a pure function of its data
//! and parameters. Dependencies: serde, serde_json, thiserror.
//!
//! # Algorithm
//!
//! Second-order gradient boosting of the binary log loss with histogram split search (as
//! XGBoost's and LightGBM's histogram methods):
//!
//! * **Bins**: once per training run, each feature's non-NaN values are cut into at most
//!   [`GbdtParams::n_bins`] quantile bins (exact integer quantiles over the sorted distinct
//!   values; a feature with at most `n_bins` distinct values gets one bin per value). Edges
//!   sit halfway between neighbouring training values. NaN has a bin of its own. A feature
//!   with fewer than two distinct non-NaN values is never split on.
//! * **Weights and base score**: every sample has a weight `sᵢ` ([`Dataset::weights`], 1
//!   unless given); positives weigh `sᵢ ·` [`GbdtParams::positive_weight`] (by default
//!   `S₋ / S₊`, the ratio of the classes' total sample weights, balancing them), negatives
//!   `sᵢ`. The base score is the log-odds of the weighted prior, `ln(Σw₊ / Σw₋)` (0 when
//!   balanced).
//! * **Trees**: each round computes `gᵢ = wᵢ(pᵢ − yᵢ)`, `hᵢ = wᵢ pᵢ(1 − pᵢ)` and grows a tree
//!   depth-wise to [`GbdtParams::max_depth`]. A node splits on the (feature, edge, NaN side)
//!   of highest gain `G_L²/(H_L+λ) + G_R²/(H_R+λ) − G²/(H+λ) > 0` that leaves at least
//!   [`GbdtParams::min_samples_leaf`] samples on each side; equal gains go to the lowest
//!   feature index, then the lowest edge, then NaN-left. Leaves hold
//!   `−G/(H+λ) · learning_rate`. `min_samples_leaf` counts samples, not weight.
//! * **Splits** are stored as raw `f64` thresholds: `x <= threshold` goes left, NaN goes to
//!   the side learned for it (left when training saw no NaN there), so prediction needs no
//!   bins. [`Model::predict`] is the logistic of `base_score + Σ leaf values`.
//!
//! [`cross_validate`] runs grouped k-fold cross-validation (whole groups — images, sequences —
//! in one fold) with out-of-fold predictions; [`roc_auc`], [`average_precision`] and
//! [`log_loss`] score them.
//!
//! # Example
//!
//! ```
//! use rocktrack_learn::{Dataset, GbdtParams, Model};
//!
//! // Rocks are dark and large: positive when contrast > 0.5 and area > 30.
//! let names = vec!["contrast".to_string(), "area".to_string()];
//! let mut data = Dataset::with_features(names).unwrap();
//! for i in 0..400u32 {
//!     let contrast = f64::from(i % 20) / 20.0;
//!     let area = f64::from(i / 20 * 3);
//!     data.push(&[contrast, area], contrast > 0.5 && area > 30.0, u64::from(i / 40)).unwrap();
//! }
//! let params = GbdtParams { n_trees: 50, min_samples_leaf: 5, ..GbdtParams::default() };
//! let model = Model::train(&data, &params).unwrap();
//! assert!(model.predict(&[0.9, 50.0]) > 0.9);
//! assert!(model.predict(&[0.1, 50.0]) < 0.1);
//!
//! // Models travel as JSON and come back with identical predictions.
//! let loaded = Model::from_json(&model.to_json()).unwrap();
//! loaded.check_features(&["contrast", "area"]).unwrap();
//! assert_eq!(loaded.predict(&[0.7, 40.0]), model.predict(&[0.7, 40.0]));
//! ```

mod cv;
mod data;
mod error;
mod metrics;
mod model;
mod params;
mod rng;
mod train;

pub use cv::{CvReport, FoldScore, cross_validate, grouped_folds};
pub use data::Dataset;
pub use error::LearnError;
pub use metrics::{average_precision, log_loss, roc_auc};
pub use model::{FORMAT_NAME, FORMAT_VERSION, Model, TrainingSummary};
pub use params::GbdtParams;
pub use rng::SplitMix64;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
