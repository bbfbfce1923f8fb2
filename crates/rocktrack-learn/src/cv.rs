//! Grouped k-fold cross-validation.

use std::collections::BTreeMap;

use crate::{
    Dataset, GbdtParams, LearnError, Model, SplitMix64, average_precision, log_loss, roc_auc,
};

/// Scores of one fold's model on the fold's held-out samples (unweighted).
#[derive(Debug, Clone, PartialEq)]
pub struct FoldScore {
    /// Fold index, `0..k`.
    pub fold: usize,
    /// Training samples (all other folds).
    pub n_train: usize,
    /// Held-out samples.
    pub n_test: usize,
    /// Held-out groups.
    pub n_test_groups: usize,
    /// Held-out positives.
    pub n_test_positive: usize,
    /// [`roc_auc`] on the held-out samples (NaN when they hold one class only).
    pub auc: f64,
    /// [`log_loss`] on the held-out samples.
    pub log_loss: f64,
    /// [`average_precision`] on the held-out samples (NaN without positives).
    pub average_precision: f64,
}

/// The result of [`cross_validate`].
#[derive(Debug, Clone, PartialEq)]
pub struct CvReport {
    /// Number of folds.
    pub k: usize,
    /// The shuffle seed.
    pub seed: u64,
    /// One score per fold, in fold order.
    pub folds: Vec<FoldScore>,
    /// Fold of every sample (the fold whose model predicted it).
    pub fold_of_sample: Vec<usize>,
    /// Prediction of every sample by the model trained without its group.
    pub out_of_fold: Vec<f64>,
    /// Mean of the fold AUCs that are defined (NaN if none is).
    pub mean_auc: f64,
    /// Mean of the fold log losses.
    pub mean_log_loss: f64,
    /// Mean of the fold average precisions that are defined (NaN if none is).
    pub mean_average_precision: f64,
    /// [`roc_auc`] of `out_of_fold` over all samples at once.
    pub pooled_auc: f64,
}

/// Fold of every sample such that all samples of a group share a fold.
///
/// The distinct group ids are sorted, shuffled by Fisher–Yates with [`SplitMix64`]`::new(seed)`
/// (`j = below(i + 1)` for `i` from the last position down to 1), and then taken in that order,
/// each group going to the fold that holds the fewest samples so far (lowest fold index on a
/// tie). Every fold gets at least one group and fold sizes differ by at most the largest
/// group's size. A pure function of `(groups, k, seed)`.
///
/// # Errors
///
/// [`LearnError::InvalidFolds`] unless `2 <= k <= number of distinct groups`.
///
/// ```
/// use rocktrack_learn::grouped_folds;
///
/// let folds = grouped_folds(&[7, 7, 3, 9, 3, 9], 3, 1).unwrap();
/// assert_eq!(folds[0], folds[1]);
/// assert_eq!(folds[2], folds[4]);
/// assert_ne!(folds[0], folds[2]);
/// ```
pub fn grouped_folds(groups: &[u64], k: usize, seed: u64) -> Result<Vec<usize>, LearnError> {
    let mut sizes: BTreeMap<u64, usize> = BTreeMap::new();
    for &g in groups {
        *sizes.entry(g).or_default() += 1;
    }
    if k < 2 || k > sizes.len() {
        return Err(LearnError::InvalidFolds {
            k,
            n_groups: sizes.len(),
        });
    }
    let mut order: Vec<(u64, usize)> = sizes.into_iter().collect();
    let mut rng = SplitMix64::new(seed);
    for i in (1..order.len()).rev() {
        let j = rng.below(i + 1);
        order.swap(i, j);
    }
    let mut fill = vec![0usize; k];
    let mut fold_of_group = BTreeMap::new();
    for (group, size) in order {
        let mut fold = 0;
        for f in 1..k {
            if fill[f] < fill[fold] {
                fold = f;
            }
        }
        fill[fold] += size;
        fold_of_group.insert(group, fold);
    }
    Ok(groups.iter().map(|g| fold_of_group[g]).collect())
}

fn finite_mean(values: impl Iterator<Item = f64>) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for v in values.filter(|v| v.is_finite()) {
        sum += v;
        count += 1;
    }
    if count == 0 {
        f64::NAN
    } else {
        sum / count as f64
    }
}

/// Grouped k-fold cross-validation: folds from [`grouped_folds`]`(data.groups, k, seed)`; for
/// each fold a model trained with `params` on the other folds predicts the fold's samples.
/// Deterministic for a given `(data, params, k, seed)`.
///
/// # Errors
///
/// What [`Model::train`] returns for the whole dataset, [`LearnError::InvalidFolds`], or
/// [`LearnError::Fold`] when one fold's training part cannot be trained (e.g. it holds one
/// class only).
pub fn cross_validate(
    data: &Dataset,
    params: &GbdtParams,
    k: usize,
    seed: u64,
) -> Result<CvReport, LearnError> {
    crate::train::check_trainable(data, params)?;
    let n = data.n_samples();
    let fold_of_sample = grouped_folds(&data.groups, k, seed)?;
    let mut out_of_fold = vec![f64::NAN; n];
    let mut folds = Vec::with_capacity(k);
    for fold in 0..k {
        let (test, train): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| fold_of_sample[i] == fold);
        let model = Model::train(&data.select(&train), params).map_err(|e| LearnError::Fold {
            fold,
            source: Box::new(e),
        })?;
        let scores: Vec<f64> = test.iter().map(|&i| model.predict(data.row(i))).collect();
        let labels: Vec<bool> = test.iter().map(|&i| data.labels[i]).collect();
        for (&i, &p) in test.iter().zip(&scores) {
            out_of_fold[i] = p;
        }
        let mut test_groups: Vec<u64> = test.iter().map(|&i| data.groups[i]).collect();
        test_groups.sort_unstable();
        test_groups.dedup();
        folds.push(FoldScore {
            fold,
            n_train: train.len(),
            n_test: test.len(),
            n_test_groups: test_groups.len(),
            n_test_positive: labels.iter().filter(|&&y| y).count(),
            auc: roc_auc(&scores, &labels),
            log_loss: log_loss(&scores, &labels),
            average_precision: average_precision(&scores, &labels),
        });
    }
    Ok(CvReport {
        k,
        seed,
        mean_auc: finite_mean(folds.iter().map(|f| f.auc)),
        mean_log_loss: finite_mean(folds.iter().map(|f| f.log_loss)),
        mean_average_precision: finite_mean(folds.iter().map(|f| f.average_precision)),
        pooled_auc: roc_auc(&out_of_fold, &data.labels),
        folds,
        fold_of_sample,
        out_of_fold,
    })
}
