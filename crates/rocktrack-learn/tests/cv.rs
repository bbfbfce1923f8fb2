//! Grouped cross-validation.

mod common;

use std::collections::BTreeMap;

use common::{dataset, uniform};
use proptest::prelude::*;
use rocktrack_learn::{
    GbdtParams, LearnError, Model, SplitMix64, cross_validate, grouped_folds, roc_auc,
};

proptest! {
    #[test]
    fn groups_never_straddle_folds(
        groups in proptest::collection::vec(0u64..25, 1..300),
        k in 2usize..7,
        seed in any::<u64>(),
    ) {
        let mut sizes: BTreeMap<u64, usize> = BTreeMap::new();
        for &g in &groups {
            *sizes.entry(g).or_default() += 1;
        }
        match grouped_folds(&groups, k, seed) {
            Err(e) => {
                prop_assert!(k > sizes.len());
                prop_assert_eq!(e, LearnError::InvalidFolds { k, n_groups: sizes.len() });
            }
            Ok(folds) => {
                prop_assert!(k <= sizes.len());
                let mut fold_of_group = BTreeMap::new();
                for (&g, &f) in groups.iter().zip(&folds) {
                    prop_assert!(f < k);
                    prop_assert_eq!(*fold_of_group.entry(g).or_insert(f), f, "group {} in two folds", g);
                }
                let mut fill = vec![0usize; k];
                for &f in &folds {
                    fill[f] += 1;
                }
                let largest = sizes.values().copied().max().unwrap();
                let (min, max) = (*fill.iter().min().unwrap(), *fill.iter().max().unwrap());
                prop_assert!(min > 0, "empty fold: {:?}", fill);
                prop_assert!(max - min <= largest, "fills {:?}, largest group {}", fill, largest);
                prop_assert_eq!(grouped_folds(&groups, k, seed).unwrap(), folds);
            }
        }
    }
}

#[test]
fn seeds_shuffle_the_groups() {
    let groups: Vec<u64> = (0..100).collect();
    let a = grouped_folds(&groups, 5, 1).unwrap();
    let b = grouped_folds(&groups, 5, 2).unwrap();
    assert_ne!(a, b);
    assert_eq!(a.iter().filter(|&&f| f == 0).count(), 20);
}

#[test]
fn out_of_fold_predictions_come_from_the_model_that_did_not_see_the_group() {
    let data = dataset(1200, 3, 31, uniform, |rng, row| {
        row[0] + 0.3 * rng.normal() > row[1]
    });
    let params = GbdtParams {
        n_trees: 20,
        ..GbdtParams::default()
    };
    let report = cross_validate(&data, &params, 4, 9).unwrap();
    assert_eq!(
        report.fold_of_sample,
        grouped_folds(&data.groups, 4, 9).unwrap()
    );
    assert_eq!(report.folds.len(), 4);
    for fold in &report.folds {
        let test: Vec<usize> = (0..data.n_samples())
            .filter(|&i| report.fold_of_sample[i] == fold.fold)
            .collect();
        let train: Vec<usize> = (0..data.n_samples())
            .filter(|&i| report.fold_of_sample[i] != fold.fold)
            .collect();
        assert_eq!((fold.n_train, fold.n_test), (train.len(), test.len()));
        // No group on both sides.
        for &i in &test {
            assert!(train.iter().all(|&j| data.groups[j] != data.groups[i]));
        }
        let model = Model::train(&data.select(&train), &params).unwrap();
        for &i in &test {
            assert_eq!(
                report.out_of_fold[i].to_bits(),
                model.predict(data.row(i)).to_bits()
            );
        }
        assert!(fold.auc > 0.85, "fold {} AUC {}", fold.fold, fold.auc);
        assert_eq!(fold.n_test_groups * 10, fold.n_test);
    }
    let mean = report.folds.iter().map(|f| f.auc).sum::<f64>() / 4.0;
    assert!((report.mean_auc - mean).abs() < 1e-12);
    assert_eq!(
        report.pooled_auc,
        roc_auc(&report.out_of_fold, &data.labels)
    );
    assert_eq!(cross_validate(&data, &params, 4, 9).unwrap(), report);
}

#[test]
fn cross_validation_errors_are_clear() {
    let data = dataset(50, 2, 32, uniform, |_, row| row[0] > 0.0);
    let params = GbdtParams::default();
    assert_eq!(
        cross_validate(&data, &params, 6, 0)
            .unwrap_err()
            .to_string(),
        "6-fold cross-validation needs 2 <= k <= the number of groups (5)"
    );
    assert!(cross_validate(&data, &params, 1, 0).is_err());
    // A fold whose training part has one class: positives only in group 0.
    let mut data = data;
    for i in 0..data.n_samples() {
        data.labels[i] = data.groups[i] == 0;
    }
    let err = cross_validate(&data, &params, 5, 0).unwrap_err();
    assert!(
        matches!(&err, LearnError::Fold { source, .. } if matches!(**source, LearnError::OneClass { .. })),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("training needs both positives and negatives")
    );
}

#[test]
fn splitmix64_matches_the_reference_sequence() {
    // First outputs of Vigna's splitmix64.c seeded with 0.
    let mut rng = SplitMix64::new(0);
    assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
    assert_eq!(rng.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    assert_eq!(rng.next_u64(), 0x06C4_5D18_8009_454F);
    let mut rng = SplitMix64::new(3);
    for n in [1, 2, 3, 1000] {
        for _ in 0..100 {
            assert!(rng.below(n) < n);
        }
        let x = rng.next_f64();
        assert!((0.0..1.0).contains(&x));
    }
}
