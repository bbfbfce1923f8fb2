//! The training table: named features, labels and group ids.

use crate::LearnError;

/// Labelled samples for training and cross-validation: `n` rows of `d` named `f64` features
/// (row-major), one label and one group id per row.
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
}

impl Dataset {
    /// A checked dataset.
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
        let data = Self {
            feature_names,
            features,
            labels,
            groups,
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
        if self.features.len() != n * d || self.groups.len() != n {
            return Err(LearnError::ShapeMismatch {
                n_values: self.features.len(),
                n_features: d,
                n_labels: n,
                n_groups: self.groups.len(),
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

    /// Appends one sample.
    ///
    /// # Errors
    ///
    /// [`LearnError::RowLength`] or [`LearnError::InfiniteFeature`]; the dataset is unchanged
    /// on error.
    pub fn push(&mut self, row: &[f64], label: bool, group: u64) -> Result<(), LearnError> {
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
        }
    }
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
