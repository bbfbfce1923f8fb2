//! The model file: exact round trip and validation with clear messages.

mod common;

use common::{dataset, uniform};
use rocktrack_learn::{FORMAT_VERSION, GbdtParams, LearnError, Model, SplitMix64};
use serde_json::{Value, json};

fn model() -> Model {
    let data = dataset(1500, 3, 21, uniform, |rng, row| {
        row[0] * row[1] + 0.1 * rng.normal() > 0.0 || row[2].is_nan()
    });
    let mut data = data;
    for i in (0..data.n_samples()).step_by(7) {
        data.features[i * 3 + 2] = f64::NAN;
    }
    let params = GbdtParams {
        n_trees: 40,
        ..GbdtParams::default()
    };
    Model::train(&data, &params).unwrap()
}

/// The model's JSON with `edit` applied.
fn edited(edit: impl FnOnce(&mut Value)) -> String {
    let mut value: Value = serde_json::from_str(&model().to_json()).unwrap();
    edit(&mut value);
    value.to_string()
}

fn error_of(text: &str) -> String {
    Model::from_json(text).unwrap_err().to_string()
}

#[test]
fn round_trip_gives_identical_predictions_and_text() {
    let model = model();
    let json = model.to_json();
    let loaded = Model::from_json(&json).unwrap();
    assert_eq!(loaded, model);
    assert_eq!(loaded.to_json(), json);
    let mut rng = SplitMix64::new(22);
    for _ in 0..2000 {
        let row: Vec<f64> = (0..3)
            .map(|_| {
                if rng.below(10) == 0 {
                    f64::NAN
                } else {
                    rng.normal()
                }
            })
            .collect();
        assert_eq!(
            loaded.raw_score(&row).to_bits(),
            model.raw_score(&row).to_bits()
        );
    }
    // serde's own entry point runs the same checks.
    let via_serde: Model = serde_json::from_str(&json).unwrap();
    assert_eq!(via_serde, model);
}

#[test]
fn arbitrary_f64_values_survive_the_file() {
    let mut rng = SplitMix64::new(23);
    let mut text = model().to_json();
    let mut value: Value = serde_json::from_str(&text).unwrap();
    let mut expected = Vec::new();
    for node in value["trees"][0].as_array_mut().unwrap() {
        if let Some(leaf) = node.get_mut("leaf") {
            // Random finite doubles of every magnitude.
            let x = loop {
                let x = f64::from_bits(rng.next_u64());
                if x.is_finite() {
                    break x;
                }
            };
            *leaf = json!(x);
            expected.push(x);
        }
    }
    text = value.to_string();
    let loaded = Model::from_json(&text).unwrap();
    let reloaded: Value = serde_json::from_str(&loaded.to_json()).unwrap();
    let leaves: Vec<f64> = reloaded["trees"][0]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|node| node.get("leaf").and_then(Value::as_f64))
        .collect();
    assert_eq!(
        leaves.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
        expected.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn file_records_provenance_and_settings() {
    let mut model = model();
    let value: Value = serde_json::from_str(&model.to_json()).unwrap();
    assert_eq!(value["format"], "rocktrack-learn gbdt");
    assert_eq!(value["format_version"], FORMAT_VERSION);
    assert_eq!(value["feature_names"], json!(["f0", "f1", "f2"]));
    assert_eq!(value["params"]["n_trees"], 40);
    assert_eq!(value["training"]["n_samples"], 1500);
    assert!(
        model.provenance().contains("1500 samples"),
        "{}",
        model.provenance()
    );
    model.set_provenance("trained on LAB seq 3 at abc123".into());
    let loaded = Model::from_json(&model.to_json()).unwrap();
    assert_eq!(loaded.provenance(), "trained on LAB seq 3 at abc123");
}

#[test]
fn corrupt_files_are_json_errors_with_a_position() {
    let json = model().to_json();
    let err = Model::from_json(&json[..json.len() / 2]).unwrap_err();
    assert!(
        matches!(err, LearnError::Json { line: 1, column, .. } if column > 0),
        "{err:?}"
    );
    assert!(error_of("").starts_with("model file is not valid at line 1"));
    let extra = edited(|v| v["colour"] = json!("red"));
    assert!(
        error_of(&extra).contains("unknown field `colour`"),
        "{}",
        error_of(&extra)
    );
    let huge = json.replacen("\"leaf\":", "\"leaf\":1e999,\"x\":", 1);
    assert!(
        error_of(&huge).starts_with("model file is not valid"),
        "{}",
        error_of(&huge)
    );
}

#[test]
fn other_versions_are_refused_before_anything_else() {
    let v2 = edited(|v| {
        v["format_version"] = json!(2);
        v["new_field"] = json!(true);
    });
    assert_eq!(
        error_of(&v2),
        "model file has format_version 2, but this build of rocktrack-learn reads version 1"
    );
    let missing = edited(|v| {
        v.as_object_mut().unwrap().remove("format_version");
    });
    assert!(
        error_of(&missing).contains("format_version missing"),
        "{}",
        error_of(&missing)
    );
    let other = edited(|v| v["format"] = json!("xgboost"));
    assert_eq!(
        error_of(&other),
        "invalid model: format is \"xgboost\", expected \"rocktrack-learn gbdt\""
    );
}

/// The first split node of tree 0 (the root).
fn root(v: &mut Value) -> &mut Value {
    &mut v["trees"][0][0]["split"]
}

#[test]
fn broken_trees_are_refused_with_the_node_named() {
    let n_nodes = serde_json::from_str::<Value>(&model().to_json()).unwrap()["trees"][0]
        .as_array()
        .unwrap()
        .len();
    let cases = [
        (
            edited(|v| root(v)["left"] = json!(99)),
            "invalid model: tree 0 node 0: left child 99 is out of range (the tree has N nodes)"
                .replace('N', &n_nodes.to_string()),
        ),
        (
            edited(|v| root(v)["right"] = json!(0)),
            "invalid model: tree 0 node 0: right child 0 does not come after its parent (a cycle or a shared node)".into(),
        ),
        (
            edited(|v| root(v)["right"] = root(v)["left"].clone()),
            "invalid model: tree 0 node 1 is the child of 2 splits (each node but the root must have exactly one parent)".into(),
        ),
        (
            edited(|v| root(v)["feature"] = json!(3)),
            "invalid model: tree 0 node 0: feature index 3 is out of range (the model has 3 features)".into(),
        ),
        (
            edited(|v| v["trees"][5] = json!([])),
            "invalid model: tree 5 has no nodes".into(),
        ),
        (
            edited(|v| {
                v["trees"].as_array_mut().unwrap().pop();
            }),
            "invalid model: 39 trees but params.n_trees is 40".into(),
        ),
        (
            edited(|v| v["feature_names"] = json!(["f0", "f1", "f0"])),
            "invalid model: feature_names: feature name \"f0\" appears twice (positions 0 and 2)".into(),
        ),
        (
            edited(|v| v["params"]["n_bins"] = json!(1)),
            "invalid model: params: gbdt parameter n_bins = 1 is invalid: it must be in 2..=255".into(),
        ),
    ];
    for (text, message) in cases {
        assert_eq!(error_of(&text), message);
    }
    // A null threshold (how serde_json would spell NaN) is a JSON shape error.
    let null = edited(|v| root(v)["threshold"] = Value::Null);
    assert!(
        error_of(&null).starts_with("model file is not valid"),
        "{}",
        error_of(&null)
    );
}

#[test]
fn check_features_names_the_difference() {
    let model = model();
    model.check_features(&["f0", "f1", "f2"]).unwrap();
    assert_eq!(
        model
            .check_features(&["f0", "fx", "f2"])
            .unwrap_err()
            .to_string(),
        "model expects features [f0, f1, f2] but the detector computes [f0, fx, f2] (first difference at position 1: f1 vs fx)"
    );
    assert_eq!(
        model.check_features(&["f0", "f1"]).unwrap_err().to_string(),
        "model expects features [f0, f1, f2] but the detector computes [f0, f1] (3 names expected, 2 given)"
    );
    assert!(model.check_features(&["f1", "f0", "f2"]).is_err());
}
