//! What the classifier learns, and how it treats NaN and constant features.

mod common;

use common::{dataset, predictions, sigmoid, uniform};
use proptest::prelude::*;
use rocktrack_learn::{Dataset, GbdtParams, LearnError, Model, roc_auc};

#[test]
fn learns_an_axis_aligned_rule_exactly_with_stumps() {
    // f0 takes 50 distinct values (each gap is a bin edge), f1 and f2 are noise.
    let data = dataset(
        2000,
        3,
        1,
        |rng, j| {
            if j == 0 {
                rng.below(50) as f64 / 50.0
            } else {
                rng.next_f64()
            }
        },
        |_, row| row[0] > 0.3,
    );
    let params = GbdtParams {
        n_trees: 50,
        max_depth: 1,
        ..GbdtParams::default()
    };
    let model = Model::train(&data, &params).unwrap();
    // Every stump splits f0 (once separated, no noise split has positive gain).
    assert_eq!(model.split_counts(), vec![50, 0, 0]);
    for i in 0..data.n_samples() {
        let p = model.predict(data.row(i));
        if data.labels[i] {
            assert!(p > 0.95, "positive row {:?} scored {p}", data.row(i));
        } else {
            assert!(p < 0.05, "negative row {:?} scored {p}", data.row(i));
        }
    }
    // The threshold sits halfway between 0.30 and 0.32.
    assert!(model.predict(&[0.309, 0.5, 0.5]) < 0.05);
    assert!(model.predict(&[0.311, 0.5, 0.5]) > 0.95);
}

#[test]
fn learns_xor_of_two_features() {
    let xor = |_: &mut _, row: &[f64]| (row[0] > 0.0) != (row[1] > 0.0);
    let train = dataset(4000, 4, 2, uniform, xor);
    let test = dataset(2000, 4, 3, uniform, xor);
    for max_depth in [2, 3] {
        let params = GbdtParams {
            n_trees: 100,
            max_depth,
            ..GbdtParams::default()
        };
        let model = Model::train(&train, &params).unwrap();
        let auc = roc_auc(&predictions(&model, &test), &test.labels);
        assert!(auc > 0.99, "depth {max_depth}: held-out AUC {auc}");
    }
}

#[test]
fn noisy_linear_data_reaches_nearly_the_bayes_auc() {
    let truth = |row: &[f64]| sigmoid(1.5 * row[0] - row[1]);
    let label = |rng: &mut rocktrack_learn::SplitMix64, row: &[f64]| rng.next_f64() < truth(row);
    let normal = |rng: &mut rocktrack_learn::SplitMix64, _| rng.normal();
    let train = dataset(6000, 3, 4, normal, label);
    let test = dataset(6000, 3, 5, normal, label);
    let model = Model::train(&train, &GbdtParams::default()).unwrap();
    let auc = roc_auc(&predictions(&model, &test), &test.labels);
    let bayes: Vec<f64> = (0..test.n_samples()).map(|i| truth(test.row(i))).collect();
    let bayes_auc = roc_auc(&bayes, &test.labels);
    assert!(bayes_auc > 0.75 && bayes_auc < 0.9, "Bayes AUC {bayes_auc}");
    assert!(
        auc > bayes_auc - 0.015 && auc < bayes_auc + 0.005,
        "model AUC {auc}, Bayes AUC {bayes_auc}"
    );
}

#[test]
fn training_is_a_pure_function_of_the_data() {
    let data = dataset(3000, 5, 6, uniform, |rng, row| {
        row[0] + 0.3 * rng.normal() > row[2]
    });
    let params = GbdtParams {
        n_trees: 30,
        ..GbdtParams::default()
    };
    let a = Model::train(&data, &params).unwrap().to_json();
    let b = Model::train(&data.clone(), &params).unwrap().to_json();
    assert_eq!(a, b);
}

#[test]
fn nan_follows_the_side_it_was_trained_on() {
    // f0 is missing for 80 % of positives and 10 % of negatives; otherwise uninformative.
    let data = dataset(
        3000,
        2,
        7,
        |rng, _| rng.next_f64(),
        |rng, _| rng.next_f64() < 0.5,
    );
    let mut data = data;
    let mut rng = rocktrack_learn::SplitMix64::new(8);
    for i in 0..data.n_samples() {
        let missing = if data.labels[i] { 0.8 } else { 0.1 };
        if rng.next_f64() < missing {
            data.features[i * 2] = f64::NAN;
        }
    }
    let model = Model::train(&data, &GbdtParams::default()).unwrap();
    let p_nan = model.predict(&[f64::NAN, 0.5]);
    let p_value = model.predict(&[0.5, 0.5]);
    assert!(
        p_nan > 0.75 && p_value < 0.3,
        "NaN {p_nan}, value {p_value}"
    );
    let auc = roc_auc(&predictions(&model, &data), &data.labels);
    assert!(auc > 0.8, "training AUC {auc}");
}

#[test]
fn nan_goes_left_when_training_saw_none() {
    let data = dataset(2000, 2, 9, uniform, |_, row| row[0] > 0.2 || row[1] < -0.5);
    let model = Model::train(&data, &GbdtParams::default()).unwrap();
    for x1 in [-0.9, -0.2, 0.4] {
        let nan = model.predict(&[f64::NAN, x1]);
        assert_eq!(nan, model.predict(&[f64::NEG_INFINITY, x1]));
        assert_eq!(nan, model.predict(&[-1e300, x1]));
    }
}

#[test]
fn constant_and_all_missing_features_are_never_split_on() {
    let data = dataset(
        2000,
        4,
        10,
        |rng, j| match j {
            1 => 3.0,
            2 => f64::NAN,
            _ => rng.next_f64(),
        },
        |rng, row| row[0] + 0.2 * rng.normal() > row[3],
    );
    let model = Model::train(&data, &GbdtParams::default()).unwrap();
    let counts = model.split_counts();
    assert_eq!((counts[1], counts[2]), (0, 0), "split counts {counts:?}");
    assert!(counts[0] > 0 && counts[3] > 0, "split counts {counts:?}");
}

#[test]
fn min_samples_leaf_bounds_every_leaf() {
    // With min_samples_leaf = n / 2 only a split into exact halves is allowed.
    let data = dataset(100, 1, 11, |rng, _| rng.next_f64(), |_, row| row[0] > 0.8);
    let params = GbdtParams {
        n_trees: 5,
        min_samples_leaf: 60,
        ..GbdtParams::default()
    };
    let model = Model::train(&data, &params).unwrap();
    assert_eq!(model.split_counts(), vec![0]);
    // Every prediction is the same: no tree split.
    let p0 = model.predict(&[0.0]);
    assert_eq!(model.predict(&[0.99]), p0);
}

#[test]
fn class_weights_set_the_base_score() {
    let data = dataset(1000, 1, 12, |rng, _| rng.next_f64(), |_, row| row[0] > 0.75);
    let n_pos = data.labels.iter().filter(|&&y| y).count() as f64;
    let n_neg = data.n_samples() as f64 - n_pos;
    let balanced = Model::train(&data, &GbdtParams::default()).unwrap();
    assert_eq!(balanced.base_score(), 0.0);
    assert_eq!(balanced.training().positive_weight, n_neg / n_pos);
    let unweighted = GbdtParams {
        positive_weight: Some(1.0),
        ..GbdtParams::default()
    };
    let model = Model::train(&data, &unweighted).unwrap();
    assert_eq!(model.base_score(), (n_pos / n_neg).ln());
}

#[test]
fn a_sample_of_weight_two_counts_as_two_copies() {
    // Stumps on one feature with one bin per distinct value and leaves of one sample: the
    // split search sees the same gradient and hessian sums either way.
    let base = dataset(
        60,
        1,
        13,
        |rng, _| (rng.next_f64() * 8.0).floor(),
        |_, row| row[0] >= 5.0,
    );
    let params = GbdtParams {
        n_trees: 20,
        max_depth: 1,
        min_samples_leaf: 1,
        n_bins: 16,
        ..GbdtParams::default()
    };
    let mut weighted = Dataset::with_features(base.feature_names.clone()).unwrap();
    let mut copied = weighted.clone();
    for i in 0..base.n_samples() {
        let (row, y, g) = (base.row(i), base.labels[i], base.groups[i]);
        let twice = i % 3 == 0;
        weighted
            .push_weighted(row, y, g, if twice { 2.0 } else { 1.0 })
            .unwrap();
        copied.push(row, y, g).unwrap();
        if twice {
            copied.push(row, y, g).unwrap();
        }
    }
    let a = Model::train(&weighted, &params).unwrap();
    let b = Model::train(&copied, &params).unwrap();
    assert!((a.base_score() - b.base_score()).abs() < 1e-12);
    for v in 0..8 {
        let x = [f64::from(v)];
        assert!((a.predict(&x) - b.predict(&x)).abs() < 1e-9, "{v}");
    }
}

#[test]
fn weights_pull_the_model_towards_the_heavy_samples() {
    // Two sources disagree about x > 0.5: the heavier one wins.
    let mut data = Dataset::with_features(vec!["x".into()]).unwrap();
    for i in 0..400u32 {
        let x = f64::from(i % 100) / 100.0;
        let (label, weight) = if i < 200 {
            (x > 0.5, 3.0)
        } else {
            (x <= 0.5, 1.0)
        };
        data.push_weighted(&[x], label, u64::from(i / 50), weight)
            .unwrap();
    }
    let params = GbdtParams {
        n_trees: 30,
        min_samples_leaf: 5,
        ..GbdtParams::default()
    };
    let model = Model::train(&data, &params).unwrap();
    assert!(model.predict(&[0.9]) > 0.6, "{}", model.predict(&[0.9]));
    assert!(model.predict(&[0.1]) < 0.4, "{}", model.predict(&[0.1]));
    // Unweighted, the two sources cancel out.
    data.weights.fill(1.0);
    let flat = Model::train(&data, &params).unwrap();
    assert!(
        (flat.predict(&[0.9]) - 0.5).abs() < 0.1,
        "{}",
        flat.predict(&[0.9])
    );
}

#[test]
fn empty_and_one_class_datasets_are_refused() {
    let empty = Dataset::with_features(vec!["a".into()]).unwrap();
    let err = Model::train(&empty, &GbdtParams::default()).unwrap_err();
    assert_eq!(err, LearnError::EmptyDataset);
    assert_eq!(err.to_string(), "the dataset has no samples");

    let negatives = dataset(10, 2, 13, uniform, |_, _| false);
    let err = Model::train(&negatives, &GbdtParams::default()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "all 10 samples are negative; training needs both positives and negatives"
    );
    let positives = dataset(7, 2, 13, uniform, |_, _| true);
    let err = Model::train(&positives, &GbdtParams::default()).unwrap_err();
    assert!(err.to_string().starts_with("all 7 samples are positive"));
}

#[test]
fn invalid_params_are_refused_by_name() {
    let data = dataset(100, 1, 14, uniform, |_, row| row[0] > 0.0);
    let cases = [
        (
            GbdtParams {
                n_bins: 256,
                ..GbdtParams::default()
            },
            "gbdt parameter n_bins = 256 is invalid: it must be in 2..=255",
        ),
        (
            GbdtParams {
                n_trees: 0,
                ..GbdtParams::default()
            },
            "gbdt parameter n_trees = 0 is invalid: it must be >= 1",
        ),
        (
            GbdtParams {
                learning_rate: f64::NAN,
                ..GbdtParams::default()
            },
            "gbdt parameter learning_rate = NaN is invalid: it must be in (0, 1]",
        ),
        (
            GbdtParams {
                l2: -1.0,
                ..GbdtParams::default()
            },
            "gbdt parameter l2 = -1 is invalid: it must be finite and >= 0",
        ),
        (
            GbdtParams {
                positive_weight: Some(0.0),
                ..GbdtParams::default()
            },
            "gbdt parameter positive_weight = 0 is invalid: it must be finite and > 0",
        ),
        (
            GbdtParams {
                max_depth: 0,
                ..GbdtParams::default()
            },
            "gbdt parameter max_depth = 0 is invalid: it must be in 1..=16",
        ),
        (
            GbdtParams {
                min_samples_leaf: 0,
                ..GbdtParams::default()
            },
            "gbdt parameter min_samples_leaf = 0 is invalid: it must be >= 1",
        ),
    ];
    for (params, message) in cases {
        assert_eq!(
            Model::train(&data, &params).unwrap_err().to_string(),
            message
        );
    }
}

#[test]
fn params_deserialise_with_defaults_and_reject_unknown_keys() {
    let params: GbdtParams = serde_json::from_str(r#"{"n_trees": 7}"#).unwrap();
    assert_eq!(
        params,
        GbdtParams {
            n_trees: 7,
            ..GbdtParams::default()
        }
    );
    let err = serde_json::from_str::<GbdtParams>(r#"{"n_tree": 7}"#).unwrap_err();
    assert!(err.to_string().contains("unknown field `n_tree`"), "{err}");
}

fn separable_model() -> &'static Model {
    static MODEL: std::sync::OnceLock<Model> = std::sync::OnceLock::new();
    MODEL.get_or_init(|| {
        let data = dataset(1000, 3, 15, uniform, |_, row| row[0] > row[1]);
        let params = GbdtParams {
            n_trees: 300,
            learning_rate: 1.0,
            min_samples_leaf: 1,
            l2: 0.0,
            ..GbdtParams::default()
        };
        Model::train(&data, &params).unwrap()
    })
}

proptest! {
    #[test]
    fn predictions_are_probabilities(
        row in proptest::collection::vec(
            prop_oneof![
                Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY),
                Just(f64::MAX), -2.0f64..2.0,
            ],
            3,
        )
    ) {
        let model = separable_model();
        let p = model.predict(&row);
        prop_assert!((0.0..=1.0).contains(&p), "p = {}", p);
        prop_assert!(model.raw_score(&row).is_finite());
    }
}

#[test]
#[should_panic(expected = "row has 2 features but the model expects 3")]
fn predict_panics_on_a_row_of_the_wrong_length() {
    separable_model().predict(&[0.0, 1.0]);
}
