//! Metrics against hand-computed values, and dataset checks.

use proptest::prelude::*;
use rocktrack_learn::{
    Dataset, GbdtParams, LearnError, Model, average_precision, log_loss, roc_auc,
};

#[test]
fn roc_auc_hand_computed() {
    let labels = [false, false, true, true];
    assert_eq!(roc_auc(&[0.1, 0.4, 0.35, 0.8], &labels), 0.75);
    assert_eq!(roc_auc(&[0.1, 0.2, 0.3, 0.4], &labels), 1.0);
    assert_eq!(roc_auc(&[0.4, 0.3, 0.2, 0.1], &labels), 0.0);
    // Ties: positive 0.5 ties both negatives (2 × ½), positive 0.9 beats both: 3 / 4.
    assert_eq!(roc_auc(&[0.5, 0.5, 0.5, 0.9], &labels), 0.75);
    assert_eq!(roc_auc(&[0.5; 4], &labels), 0.5);
    // 3 negatives, 2 positives; pairs won: 0.7 beats 3, 0.3 beats 1 and ties 1: 4.5 / 6.
    assert_eq!(
        roc_auc(
            &[0.1, 0.3, 0.5, 0.7, 0.3],
            &[false, false, false, true, true]
        ),
        0.75
    );
    assert!(roc_auc(&[0.1, 0.2], &[true, true]).is_nan());
    assert!(roc_auc(&[f64::NAN, 0.2], &[true, false]).is_nan());
}

proptest! {
    #[test]
    fn roc_auc_is_the_pairwise_win_rate(
        pairs in proptest::collection::vec((0u8..6, any::<bool>()), 2..60)
    ) {
        let scores: Vec<f64> = pairs.iter().map(|p| f64::from(p.0)).collect();
        let labels: Vec<bool> = pairs.iter().map(|p| p.1).collect();
        let (mut wins, mut total) = (0.0, 0.0);
        for (i, &si) in scores.iter().enumerate() {
            for (j, &sj) in scores.iter().enumerate() {
                if labels[i] && !labels[j] {
                    total += 1.0;
                    wins += if si > sj { 1.0 } else if si == sj { 0.5 } else { 0.0 };
                }
            }
        }
        let auc = roc_auc(&scores, &labels);
        if total == 0.0 {
            prop_assert!(auc.is_nan());
        } else {
            prop_assert!((auc - wins / total).abs() < 1e-12, "{} vs {}", auc, wins / total);
        }
    }
}

#[test]
fn average_precision_hand_computed() {
    // sklearn's documented example: 0.8333…
    let ap = average_precision(&[0.1, 0.4, 0.35, 0.8], &[false, false, true, true]);
    assert!((ap - 5.0 / 6.0).abs() < 1e-15, "{ap}");
    // One tie group holding everything: precision 1/2 at recall 1.
    assert_eq!(
        average_precision(&[0.5; 4], &[false, true, false, true]),
        0.5
    );
    assert!(average_precision(&[0.5], &[false]).is_nan());
}

#[test]
fn log_loss_hand_computed() {
    let l = log_loss(&[0.9, 0.2], &[true, false]);
    assert!((l - (-(0.9f64.ln()) - 0.8f64.ln()) / 2.0).abs() < 1e-15);
    // Clipped: a certain mistake costs -ln(1e-15).
    assert!((log_loss(&[0.0], &[true]) - 1e-15f64.ln().abs()).abs() < 1e-9);
}

#[test]
fn dataset_checks_its_shape_and_values() {
    let names = || vec!["a".to_string(), "b".to_string()];
    let data = Dataset::new(
        names(),
        vec![1.0, 2.0, 3.0, f64::NAN],
        vec![true, false],
        vec![4, 4],
    )
    .unwrap();
    assert_eq!((data.n_samples(), data.n_features()), (2, 2));
    assert_eq!(data.row(1)[0], 3.0);
    assert_eq!(
        Dataset::new(names(), vec![1.0, 2.0, 3.0], vec![true, false], vec![0, 0])
            .unwrap_err()
            .to_string(),
        "dataset shape mismatch: 3 feature values for 2 features, 2 labels, 2 groups and 2 weights"
    );
    assert_eq!(
        Dataset::new(names(), vec![1.0, f64::NEG_INFINITY], vec![true], vec![0])
            .unwrap_err()
            .to_string(),
        "feature \"b\" of sample 0 is -inf; only finite values and NaN (missing) are allowed"
    );
    assert_eq!(
        Dataset::new(vec![], vec![], vec![], vec![]).unwrap_err(),
        LearnError::NoFeatures
    );
    // Weights: 1 by default, finite and positive when given; a bad one leaves the data as
    // it was.
    let mut wd = data.clone();
    assert_eq!(wd.weights, vec![1.0, 1.0]);
    wd.push_weighted(&[5.0, 6.0], true, 7, 2.5).unwrap();
    assert_eq!(wd.weights, vec![1.0, 1.0, 2.5]);
    for (bad, shown) in [
        (0.0, "0"),
        (-1.0, "-1"),
        (f64::NAN, "NaN"),
        (f64::INFINITY, "inf"),
    ] {
        assert_eq!(
            wd.push_weighted(&[5.0, 6.0], true, 7, bad)
                .unwrap_err()
                .to_string(),
            format!("weight of sample 3 is {shown}; weights must be finite and > 0")
        );
        assert_eq!(wd.n_samples(), 3);
    }
    assert_eq!(wd.select(&[2, 0]).weights, vec![2.5, 1.0]);
    wd.weights[1] = 0.0;
    assert_eq!(
        Model::train(&wd, &GbdtParams::default())
            .unwrap_err()
            .to_string(),
        "weight of sample 1 is 0; weights must be finite and > 0"
    );
    assert_eq!(
        Dataset::with_features(vec!["x".into(), "y".into(), "x".into()])
            .unwrap_err()
            .to_string(),
        "feature name \"x\" appears twice (positions 0 and 2)"
    );
    let mut data = data;
    assert_eq!(
        data.push(&[1.0], true, 0).unwrap_err(),
        LearnError::RowLength {
            expected: 2,
            found: 1
        }
    );
    assert!(data.push(&[f64::INFINITY, 0.0], true, 0).is_err());
    assert_eq!(data.n_samples(), 2, "a refused push changes nothing");
    data.push(&[5.0, 6.0], false, 9).unwrap();
    assert_eq!(data.select(&[2, 0]).features, vec![5.0, 6.0, 1.0, 2.0]);
    assert_eq!(data.select(&[2, 0]).groups, vec![9, 4]);
}
