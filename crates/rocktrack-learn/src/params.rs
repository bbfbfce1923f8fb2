//! Training parameters.

use serde::{Deserialize, Serialize};

use crate::LearnError;

/// Gradient boosting parameters. Every field has a default (serde fills missing keys from
/// [`GbdtParams::default`]); unknown keys are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GbdtParams {
    /// Number of boosting rounds (trees), `>= 1`. Default 200.
    pub n_trees: usize,
    /// Depth of every tree (1 = stumps), `1..=16`. Default 3 (up to 8 leaves).
    pub max_depth: usize,
    /// Shrinkage applied to every leaf value, in `(0, 1]`. Default 0.1.
    pub learning_rate: f64,
    /// Fewest training samples a leaf may hold, `>= 1`; a node with fewer than twice this is
    /// not split. Default 20.
    pub min_samples_leaf: usize,
    /// Quantile bins per feature for the split search, `2..=255` (NaN gets a bin of its own on
    /// top). Default 64.
    pub n_bins: usize,
    /// L2 regularisation λ of the leaf values (`−G/(H+λ)`), finite and `>= 0`. Default 1.0.
    pub l2: f64,
    /// Weight of every positive sample relative to a negative's 1.0 (on top of the samples'
    /// own weights), finite and `> 0`. Default `None`: the negatives' total sample weight over
    /// the positives' (`n_negative / n_positive` when every sample weighs 1), so both classes
    /// weigh the same in total.
    pub positive_weight: Option<f64>,
}

impl Default for GbdtParams {
    fn default() -> Self {
        Self {
            n_trees: 200,
            max_depth: 3,
            learning_rate: 0.1,
            min_samples_leaf: 20,
            n_bins: 64,
            l2: 1.0,
            positive_weight: None,
        }
    }
}

impl GbdtParams {
    /// Checks every range documented on the fields.
    ///
    /// # Errors
    ///
    /// [`LearnError::InvalidParam`] naming the first bad field.
    pub fn validate(&self) -> Result<(), LearnError> {
        fn bad(name: &'static str, value: impl ToString, expected: &'static str) -> LearnError {
            LearnError::InvalidParam {
                name,
                value: value.to_string(),
                expected,
            }
        }
        if self.n_trees == 0 {
            return Err(bad("n_trees", self.n_trees, ">= 1"));
        }
        if !(1..=16).contains(&self.max_depth) {
            return Err(bad("max_depth", self.max_depth, "in 1..=16"));
        }
        if !(self.learning_rate > 0.0 && self.learning_rate <= 1.0) {
            return Err(bad("learning_rate", self.learning_rate, "in (0, 1]"));
        }
        if self.min_samples_leaf == 0 {
            return Err(bad("min_samples_leaf", self.min_samples_leaf, ">= 1"));
        }
        if !(2..=255).contains(&self.n_bins) {
            return Err(bad("n_bins", self.n_bins, "in 2..=255"));
        }
        if !(self.l2.is_finite() && self.l2 >= 0.0) {
            return Err(bad("l2", self.l2, "finite and >= 0"));
        }
        if let Some(w) = self.positive_weight
            && !(w.is_finite() && w > 0.0)
        {
            return Err(bad("positive_weight", w, "finite and > 0"));
        }
        Ok(())
    }
}
