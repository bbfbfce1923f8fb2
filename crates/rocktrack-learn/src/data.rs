//! The training table: named features, labels and group ids.

use crate::LearnError;

/// Labelled samples for training and cross-validation: `n` rows of `d` named `f64` features
/// (row-major), one label, one group id and one weight per row.
///
/// Features may be NaN (missing); infinite values are rejected (a threshold between a finite
/// value and infinity could not be stored in JSON). The group id ties samples that must stay
/// together in cross-validation, e.g. all candidates of one image or one sequence.
///
/// The fields are public for convenience; [`Dataset::new`] and [`Dataset::push`] check them,
/// and [`crate::Model::train`] checks them again, so a dataset edited by hand cannot make
/// training misbehave.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// One name per feature (non-empty, unique).
    pub feature_names: Vec<String>,
    /// Row-major `n × d` values: sample `i`'s features are `features[i·d .. (i+1)·d]`.
    pub features: Vec<f64>,
    /// `true` = positive (rock).
    pub labels: Vec<bool>,
    /// Group id of each sample (image or sequence id) for grouped folds.
    pub groups: Vec<u64>,
    /// Weight of each sample in training (finite, `> 0`; 1 unless given to
    /// [`Dataset::push_weighted`]): a sample of weight 2 counts as two copies of it in the
    /// gradients, the hessians and the base score. Cross-validation scores are unweighted.
    pub weights: Vec<f64>,
}

impl Dataset {
    /// A checked dataset, every sample of weight 1.
    ///
    /// # Errors
    ///
    /// [`LearnError::NoFeatures`], [`LearnError::DuplicateFeatureName`],
    /// [`LearnError::ShapeMismatch`] (lengths disagree) or [`LearnError::InfiniteFeature`].
    pub fn new(
        feature_names: Vec<String>,
        features: Vec<f64>,
        labels: Vec<bool>,
        groups: Vec<u64>,
    ) -> Result<Self, LearnError> {
        let weights = vec![1.0; labels.len()];
        let data = Self {
            feature_names,
            features,
            labels,
            groups,
            weights,
        };
        data.validate()?;
        Ok(data)
    }

    /// An empty dataset with these features, to fill with [`Dataset::push`].
    ///
    /// # Errors
    ///
    /// [`LearnError::NoFeatures`] or [`LearnError::DuplicateFeatureName`].
    pub fn with_features(feature_names: Vec<String>) -> Result<Self, LearnError> {
        Self::new(feature_names, Vec::new(), Vec::new(), Vec::new())
    }

    /// Checks every invariant listed on [`Dataset::new`].
    pub(crate) fn validate(&self) -> Result<(), LearnError> {
        check_names(&self.feature_names)?;
        let d = self.feature_names.len();
        let n = self.labels.len();
        if self.features.len() != n * d || self.groups.len() != n || self.weights.len() != n {
            return Err(LearnError::ShapeMismatch {
                n_values: self.features.len(),
                n_features: d,
                n_labels: n,
                n_groups: self.groups.len(),
                n_weights: self.weights.len(),
            });
        }
        if let Some(row) = self.weights.iter().position(|w| !valid_weight(*w)) {
            return Err(LearnError::InvalidWeight {
                row,
                value: self.weights[row],
            });
        }
        if let Some(at) = self.features.iter().position(|v| v.is_infinite()) {
            return Err(LearnError::InfiniteFeature {
                row: at / d,
                feature: self.feature_names[at % d].clone(),
                value: self.features[at],
            });
        }
        Ok(())
    }

    /// Number of samples `n`.
    pub fn n_samples(&self) -> usize {
        self.labels.len()
    }

    /// Number of features `d`.
    pub fn n_features(&self) -> usize {
        self.feature_names.len()
    }

    /// Sample `i`'s features.
    ///
    /// # Panics
    ///
    /// If `i >= n_samples()`.
    pub fn row(&self, i: usize) -> &[f64] {
        let d = self.n_features();
        &self.features[i * d..(i + 1) * d]
    }

    /// Appends one sample of weight 1.
    ///
    /// # Errors
    ///
    /// [`LearnError::RowLength`] or [`LearnError::InfiniteFeature`]; the dataset is unchanged
    /// on error.
    pub fn push(&mut self, row: &[f64], label: bool, group: u64) -> Result<(), LearnError> {
        self.push_weighted(row, label, group, 1.0)
    }

    /// Appends one sample of weight `weight`.
    ///
    /// # Errors
    ///
    /// [`LearnError::RowLength`], [`LearnError::InfiniteFeature`] or
    /// [`LearnError::InvalidWeight`]; the dataset is unchanged on error.
    pub fn push_weighted(
        &mut self,
        row: &[f64],
        label: bool,
        group: u64,
        weight: f64,
    ) -> Result<(), LearnError> {
        if !valid_weight(weight) {
            return Err(LearnError::InvalidWeight {
                row: self.n_samples(),
                value: weight,
            });
        }
        if row.len() != self.n_features() {
            return Err(LearnError::RowLength {
                expected: self.n_features(),
                found: row.len(),
            });
        }
        if let Some(j) = row.iter().position(|v| v.is_infinite()) {
            return Err(LearnError::InfiniteFeature {
                row: self.n_samples(),
                feature: self.feature_names[j].clone(),
                value: row[j],
            });
        }
        self.features.extend_from_slice(row);
        self.labels.push(label);
        self.groups.push(group);
        self.weights.push(weight);
        Ok(())
    }

    /// The samples at `rows`, in that order (same feature names).
    ///
    /// # Panics
    ///
    /// If an index is out of range.
    pub fn select(&self, rows: &[usize]) -> Dataset {
        let mut features = Vec::with_capacity(rows.len() * self.n_features());
        for &i in rows {
            features.extend_from_slice(self.row(i));
        }
        Dataset {
            feature_names: self.feature_names.clone(),
            features,
            labels: rows.iter().map(|&i| self.labels[i]).collect(),
            groups: rows.iter().map(|&i| self.groups[i]).collect(),
            weights: rows.iter().map(|&i| self.weights[i]).collect(),
        }
    }
}

/// Finite and `> 0`.
fn valid_weight(w: f64) -> bool {
    w.is_finite() && w > 0.0
}

/// Non-empty and unique.
pub(crate) fn check_names(names: &[String]) -> Result<(), LearnError> {
    if names.is_empty() {
        return Err(LearnError::NoFeatures);
    }
    let mut sorted: Vec<(&str, usize)> = names.iter().map(String::as_str).zip(0..).collect();
    sorted.sort();
    for pair in sorted.windows(2) {
        if pair[0].0 == pair[1].0 {
            return Err(LearnError::DuplicateFeatureName {
                name: pair[0].0.to_string(),
                first: pair[0].1,
                second: pair[1].1,
            });
        }
    }
    Ok(())
}
