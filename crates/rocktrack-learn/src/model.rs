//! The trained model: trees with raw `f64` thresholds, prediction and the JSON file format.

use serde::{Deserialize, Serialize, Serializer};

use crate::data::check_names;
use crate::{Dataset, GbdtParams, LearnError};

/// The `format` string of every model file.
pub const FORMAT_NAME: &str = "rocktrack-learn gbdt";

/// The model file version this build writes and reads. Bump it on any change of the JSON
/// layout or of what a field means.
pub const FORMAT_VERSION: u32 = 1;

/// One tree node. Children always come after their parent in the node list (nodes are
/// numbered breadth-first), which [`Model::from_json`] checks, so a walk always ends.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub(crate) enum Node {
    /// `row[feature] <= threshold` goes to `left`, a larger value to `right`, NaN to `left`
    /// when `nan_left` and to `right` otherwise.
    Split {
        feature: usize,
        threshold: f64,
        nan_left: bool,
        left: usize,
        right: usize,
    },
    /// Additive raw score (log-odds), learning rate already applied.
    Leaf(f64),
}

/// A regression tree on the log-odds scale; node 0 is the root.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub(crate) struct Tree {
    pub(crate) nodes: Vec<Node>,
}

impl Tree {
    fn eval(&self, row: &[f64]) -> f64 {
        let mut k = 0;
        loop {
            match self.nodes[k] {
                Node::Leaf(value) => return value,
                Node::Split {
                    feature,
                    threshold,
                    nan_left,
                    left,
                    right,
                } => {
                    let x = row[feature];
                    let go_left = if x.is_nan() { nan_left } else { x <= threshold };
                    k = if go_left { left } else { right };
                }
            }
        }
    }
}

/// What the model was trained on, kept in the file for provenance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingSummary {
    /// Number of training samples.
    pub n_samples: usize,
    /// Number of positive training samples.
    pub n_positive: usize,
    /// The class weight of the positives (on top of each sample's own weight; a negative's is
    /// 1.0): the given [`GbdtParams::positive_weight`] or the automatic ratio of the classes'
    /// total sample weights (`n_negative / n_positive` when every sample weighs 1).
    pub positive_weight: f64,
}

/// The serialised fields, in file order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelBody {
    format: String,
    format_version: u32,
    provenance: String,
    feature_names: Vec<String>,
    params: GbdtParams,
    training: TrainingSummary,
    base_score: f64,
    trees: Vec<Tree>,
}

/// A trained gradient-boosted-trees classifier.
///
/// Its score is `base_score + Σ tree(row)` on the log-odds scale, and [`Model::predict`] returns
/// the logistic of it. Thresholds are stored as raw `f64` values, so prediction needs no bins.
/// A `Model` is always valid: it comes from [`Model::train`] or from a file checked by
/// [`Model::from_json`] (serde deserialisation runs the same checks).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "ModelBody")]
pub struct Model {
    body: ModelBody,
}

impl Serialize for Model {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.body.serialize(serializer)
    }
}

impl TryFrom<ModelBody> for Model {
    type Error = LearnError;

    fn try_from(body: ModelBody) -> Result<Self, LearnError> {
        validate(&body)?;
        Ok(Model { body })
    }
}

impl Model {
    /// Trains a model on every sample of `data` (see the crate docs for the algorithm).
    /// The result is a pure function of `data` and `params`: training twice gives
    /// byte-identical [`Model::to_json`] output.
    ///
    /// # Errors
    ///
    /// [`LearnError::InvalidParam`], any dataset error of [`Dataset::new`] (the fields are
    /// checked again), [`LearnError::EmptyDataset`] or [`LearnError::OneClass`].
    pub fn train(data: &Dataset, params: &GbdtParams) -> Result<Model, LearnError> {
        crate::train::train(data, params)
    }

    pub(crate) fn from_parts(
        feature_names: Vec<String>,
        params: GbdtParams,
        training: TrainingSummary,
        base_score: f64,
        trees: Vec<Tree>,
    ) -> Model {
        let provenance = format!(
            "rocktrack-learn {} gbdt: {} samples ({} positive), {} features, {} trees of depth <= {}",
            env!("CARGO_PKG_VERSION"),
            training.n_samples,
            training.n_positive,
            feature_names.len(),
            trees.len(),
            params.max_depth
        );
        let body = ModelBody {
            format: FORMAT_NAME.to_string(),
            format_version: FORMAT_VERSION,
            provenance,
            feature_names,
            params,
            training,
            base_score,
            trees,
        };
        debug_assert_eq!(validate(&body), Ok(()));
        Model { body }
    }

    /// Probability in `[0, 1]` that `row` is a positive: the logistic of [`Model::raw_score`].
    ///
    /// A NaN feature is "missing" and follows the side each split learned for missing values
    /// during training (the side with the better gain; left when no training sample at that
    /// node was missing it). Infinite values are ordinary values (`-inf` goes left of every
    /// threshold, `+inf` right).
    ///
    /// # Panics
    ///
    /// If `row.len()` differs from the number of features (a caller bug: check the feature
    /// list once with [`Model::check_features`]).
    pub fn predict(&self, row: &[f64]) -> f64 {
        let z = self.raw_score(row);
        1.0 / (1.0 + (-z).exp())
    }

    /// The log-odds score `base_score + Σ tree(row)`, summed in tree order.
    ///
    /// # Panics
    ///
    /// As [`Model::predict`].
    pub fn raw_score(&self, row: &[f64]) -> f64 {
        assert_eq!(
            row.len(),
            self.body.feature_names.len(),
            "row has {} features but the model expects {}",
            row.len(),
            self.body.feature_names.len()
        );
        let mut z = self.body.base_score;
        for tree in &self.body.trees {
            z += tree.eval(row);
        }
        z
    }

    /// The feature names, in the order rows must follow.
    pub fn feature_names(&self) -> &[String] {
        &self.body.feature_names
    }

    /// `Ok` when `names` are exactly the model's feature names, in order.
    ///
    /// # Errors
    ///
    /// [`LearnError::FeatureMismatch`], whose message lists both name lists and the first
    /// position where they differ.
    pub fn check_features(&self, names: &[&str]) -> Result<(), LearnError> {
        let expected = &self.body.feature_names;
        if expected.len() == names.len() && expected.iter().zip(names).all(|(a, b)| a == b) {
            return Ok(());
        }
        let detail = match expected.iter().zip(names).position(|(a, b)| a != b) {
            Some(at) => format!(
                " (first difference at position {at}: {} vs {})",
                expected[at], names[at]
            ),
            None => format!(
                " ({} names expected, {} given)",
                expected.len(),
                names.len()
            ),
        };
        Err(LearnError::FeatureMismatch {
            expected: expected.clone(),
            found: names.iter().map(|s| s.to_string()).collect(),
            detail,
        })
    }

    /// The model as compact JSON (one line, no trailing newline). Deterministic: fields in a
    /// fixed order, every `f64` in serde_json's shortest round-trip form, so
    /// [`Model::from_json`] gives back a model with bit-identical predictions.
    pub fn to_json(&self) -> String {
        // Invariant: a ModelBody holds only strings, integers, bools and finite f64 values,
        // which serde_json always serialises.
        serde_json::to_string(&self.body).expect("a model always serialises")
    }

    /// Reads and checks a model file written by [`Model::to_json`].
    ///
    /// Checks: JSON syntax and shape (unknown fields are errors), `format` and
    /// `format_version`, non-empty unique feature names, valid parameters, as many trees as
    /// `params.n_trees`, finite base score, thresholds and leaf values, feature indices in
    /// range, child indices in range and after their parent, every node but the root the
    /// child of exactly one split (so each tree is a tree: no cycles, no shared or orphan
    /// nodes).
    ///
    /// # Errors
    ///
    /// [`LearnError::Json`] (with line and column), [`LearnError::UnsupportedVersion`] or
    /// [`LearnError::InvalidModel`] saying which tree and node is wrong.
    pub fn from_json(text: &str) -> Result<Model, LearnError> {
        let json_error = |e: serde_json::Error| LearnError::Json {
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        };
        // The version first, so a file of another version gets a version error rather than
        // a complaint about some field that version added or dropped.
        let value: serde_json::Value = serde_json::from_str(text).map_err(json_error)?;
        let version = value.get("format_version");
        if version.and_then(serde_json::Value::as_u64) != Some(u64::from(FORMAT_VERSION)) {
            return Err(LearnError::UnsupportedVersion {
                found: version.map_or_else(|| "missing".to_string(), ToString::to_string),
                expected: FORMAT_VERSION,
            });
        }
        let body: ModelBody = serde_json::from_str(text).map_err(json_error)?;
        Model::try_from(body)
    }

    /// Replaces the provenance text (e.g. data set, commit and command that trained the
    /// model). The default says which crate version trained it on how many samples.
    pub fn set_provenance(&mut self, text: String) {
        self.body.provenance = text;
    }

    /// The provenance text.
    pub fn provenance(&self) -> &str {
        &self.body.provenance
    }

    /// The parameters the model was trained with.
    pub fn params(&self) -> &GbdtParams {
        &self.body.params
    }

    /// Sample counts and class weight of the training data.
    pub fn training(&self) -> &TrainingSummary {
        &self.body.training
    }

    /// Log-odds before the first tree: `ln(Σ positive weights / Σ negative weights)`.
    pub fn base_score(&self) -> f64 {
        self.body.base_score
    }

    /// Number of trees.
    pub fn n_trees(&self) -> usize {
        self.body.trees.len()
    }

    /// How many splits use each feature, over all trees (index = feature position): a crude
    /// importance, and a way to see that a feature is never used.
    pub fn split_counts(&self) -> Vec<usize> {
        let mut counts = vec![0; self.body.feature_names.len()];
        for tree in &self.body.trees {
            for node in &tree.nodes {
                if let Node::Split { feature, .. } = node {
                    counts[*feature] += 1;
                }
            }
        }
        counts
    }
}

fn validate(body: &ModelBody) -> Result<(), LearnError> {
    let invalid = |message: String| Err(LearnError::InvalidModel(message));
    if body.format != FORMAT_NAME {
        return invalid(format!(
            "format is {:?}, expected {FORMAT_NAME:?}",
            body.format
        ));
    }
    if body.format_version != FORMAT_VERSION {
        return Err(LearnError::UnsupportedVersion {
            found: body.format_version.to_string(),
            expected: FORMAT_VERSION,
        });
    }
    if let Err(e) = check_names(&body.feature_names) {
        return invalid(format!("feature_names: {e}"));
    }
    if let Err(e) = body.params.validate() {
        return invalid(format!("params: {e}"));
    }
    let t = &body.training;
    if t.n_positive > t.n_samples || !(t.positive_weight.is_finite() && t.positive_weight > 0.0) {
        return invalid(format!(
            "training summary is impossible: {} positives of {} samples, positive weight {}",
            t.n_positive, t.n_samples, t.positive_weight
        ));
    }
    if !body.base_score.is_finite() {
        return invalid(format!("base_score {} is not finite", body.base_score));
    }
    if body.trees.len() != body.params.n_trees {
        return invalid(format!(
            "{} trees but params.n_trees is {}",
            body.trees.len(),
            body.params.n_trees
        ));
    }
    let d = body.feature_names.len();
    for (ti, tree) in body.trees.iter().enumerate() {
        let len = tree.nodes.len();
        if len == 0 {
            return invalid(format!("tree {ti} has no nodes"));
        }
        let mut parents = vec![0usize; len];
        for (k, node) in tree.nodes.iter().enumerate() {
            match *node {
                Node::Leaf(value) => {
                    if !value.is_finite() {
                        return invalid(format!(
                            "tree {ti} node {k}: leaf value {value} is not finite"
                        ));
                    }
                }
                Node::Split {
                    feature,
                    threshold,
                    left,
                    right,
                    ..
                } => {
                    if feature >= d {
                        return invalid(format!(
                            "tree {ti} node {k}: feature index {feature} is out of range (the model has {d} features)"
                        ));
                    }
                    if !threshold.is_finite() {
                        return invalid(format!(
                            "tree {ti} node {k}: threshold {threshold} is not finite"
                        ));
                    }
                    for (side, child) in [("left", left), ("right", right)] {
                        if child >= len {
                            return invalid(format!(
                                "tree {ti} node {k}: {side} child {child} is out of range (the tree has {len} nodes)"
                            ));
                        }
                        if child <= k {
                            return invalid(format!(
                                "tree {ti} node {k}: {side} child {child} does not come after its parent (a cycle or a shared node)"
                            ));
                        }
                        parents[child] += 1;
                    }
                }
            }
        }
        if let Some(k) = (1..len).find(|&k| parents[k] != 1) {
            return invalid(format!(
                "tree {ti} node {k} is the child of {} splits (each node but the root must have exactly one parent)",
                parents[k]
            ));
        }
    }
    Ok(())
}
