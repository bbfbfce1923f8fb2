use thiserror::Error;

/// Everything that can go wrong in this crate: invalid data or parameters given to
/// [`crate::Model::train`] and [`crate::cross_validate`], and invalid model files given to
/// [`crate::Model::from_json`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LearnError {
    /// A dataset needs at least one feature.
    #[error("a dataset needs at least one feature name")]
    NoFeatures,
    /// Two features share a name, so [`crate::Model::check_features`] could not tell them apart.
    #[error("feature name {name:?} appears twice (positions {first} and {second})")]
    DuplicateFeatureName {
        /// The repeated name.
        name: String,
        /// Position of its first occurrence.
        first: usize,
        /// Position of its second occurrence.
        second: usize,
    },
    /// The feature matrix, labels, groups and weights do not describe the same number of
    /// samples.
    #[error(
        "dataset shape mismatch: {n_values} feature values for {n_features} features, {n_labels} labels, {n_groups} groups and {n_weights} weights"
    )]
    ShapeMismatch {
        /// Length of the row-major feature vector.
        n_values: usize,
        /// Number of feature names.
        n_features: usize,
        /// Number of labels.
        n_labels: usize,
        /// Number of group ids.
        n_groups: usize,
        /// Number of weights.
        n_weights: usize,
    },
    /// A sample weight is not finite and positive.
    #[error("weight of sample {row} is {value}; weights must be finite and > 0")]
    InvalidWeight {
        /// Sample index.
        row: usize,
        /// The weight.
        value: f64,
    },
    /// A row given to [`crate::Dataset::push`] has the wrong length.
    #[error("row has {found} values but the dataset has {expected} features")]
    RowLength {
        /// Number of features of the dataset.
        expected: usize,
        /// Length of the row.
        found: usize,
    },
    /// A feature value is infinite (NaN is allowed and means "missing").
    #[error(
        "feature {feature:?} of sample {row} is {value}; only finite values and NaN (missing) are allowed"
    )]
    InfiniteFeature {
        /// Sample index.
        row: usize,
        /// Feature name.
        feature: String,
        /// The value (`inf` or `-inf`).
        value: f64,
    },
    /// Training needs at least one sample.
    #[error("the dataset has no samples")]
    EmptyDataset,
    /// Training needs both classes.
    #[error("all {n_samples} samples are {class}; training needs both positives and negatives")]
    OneClass {
        /// Number of samples.
        n_samples: usize,
        /// `"positive"` or `"negative"`.
        class: &'static str,
    },
    /// A [`crate::GbdtParams`] field is out of range.
    #[error("gbdt parameter {name} = {value} is invalid: it must be {expected}")]
    InvalidParam {
        /// Field name.
        name: &'static str,
        /// The value given, printed.
        value: String,
        /// The allowed range.
        expected: &'static str,
    },
    /// Cross-validation needs `2 <= k <= number of groups`.
    #[error("{k}-fold cross-validation needs 2 <= k <= the number of groups ({n_groups})")]
    InvalidFolds {
        /// Requested number of folds.
        k: usize,
        /// Number of distinct groups in the dataset.
        n_groups: usize,
    },
    /// Training one fold of a cross-validation failed (typically: its training part has one class).
    #[error("cross-validation fold {fold}: {source}")]
    Fold {
        /// Fold index (0-based).
        fold: usize,
        /// Why training failed.
        source: Box<LearnError>,
    },
    /// A model file is not JSON, or not a model's JSON shape.
    #[error("model file is not valid at line {line}, column {column}: {message}")]
    Json {
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// serde_json's description.
        message: String,
    },
    /// A model file has another format version than the one this build reads.
    #[error(
        "model file has format_version {found}, but this build of rocktrack-learn reads version {expected}"
    )]
    UnsupportedVersion {
        /// The version found, printed (`missing` when absent).
        found: String,
        /// [`crate::FORMAT_VERSION`].
        expected: u32,
    },
    /// A model file is well-formed JSON of the right version but describes an impossible model.
    #[error("invalid model: {0}")]
    InvalidModel(String),
    /// The features a caller computes are not the features a model was trained on.
    #[error("model expects features [{}] but the detector computes [{}]{detail}", expected.join(", "), found.join(", "))]
    FeatureMismatch {
        /// The model's feature names, in order.
        expected: Vec<String>,
        /// The caller's feature names, in order.
        found: Vec<String>,
        /// Where they first differ, e.g. `" (first difference at position 1: b vs c)"`.
        detail: String,
    },
}
