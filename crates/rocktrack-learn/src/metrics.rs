//! Ranking and probability metrics: ROC AUC, average precision, log loss.

/// Sample indices sorted by decreasing score, ties by index (only used for grouping equal
/// scores, so the tie order never changes a result).
fn descending(scores: &[f64]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..scores.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    order
}

/// Area under the ROC curve: the probability that a random positive scores above a random
/// negative, a tie counting one half (the Mann–Whitney U statistic with average ranks for ties,
/// as `sklearn.metrics.roc_auc_score`).
///
/// Computed exactly with integer counts over groups of equal scores, so the result does not
/// depend on the order of the samples. Returns NaN when there are no positives or no negatives
/// (AUC is undefined) or when a score is NaN.
///
/// # Panics
///
/// If `scores` and `labels` have different lengths.
///
/// ```
/// use rocktrack_learn::roc_auc;
///
/// assert_eq!(roc_auc(&[0.1, 0.4, 0.35, 0.8], &[false, false, true, true]), 0.75);
/// assert_eq!(roc_auc(&[0.5, 0.5], &[false, true]), 0.5);
/// ```
pub fn roc_auc(scores: &[f64], labels: &[bool]) -> f64 {
    assert_eq!(
        scores.len(),
        labels.len(),
        "roc_auc: {} scores but {} labels",
        scores.len(),
        labels.len()
    );
    if scores.iter().any(|s| s.is_nan()) {
        return f64::NAN;
    }
    let n_pos = labels.iter().filter(|&&l| l).count() as u128;
    let n_neg = labels.len() as u128 - n_pos;
    if n_pos == 0 || n_neg == 0 {
        return f64::NAN;
    }
    // Walk from the lowest score up; 2·U = Σ over tie groups of 2·pos·(negatives below) + pos·neg.
    let mut order = descending(scores);
    order.reverse();
    let mut twice_u: u128 = 0;
    let mut neg_below: u128 = 0;
    let mut start = 0;
    while start < order.len() {
        let mut end = start;
        let (mut pos, mut neg) = (0u128, 0u128);
        while end < order.len() && scores[order[end]] == scores[order[start]] {
            if labels[order[end]] {
                pos += 1;
            } else {
                neg += 1;
            }
            end += 1;
        }
        twice_u += 2 * pos * neg_below + pos * neg;
        neg_below += neg;
        start = end;
    }
    twice_u as f64 / (2 * n_pos * n_neg) as f64
}

/// Average precision, `Σₙ (Rₙ − Rₙ₋₁) Pₙ` over the distinct score thresholds from the highest
/// down (as `sklearn.metrics.average_precision_score`: equal scores form one threshold, no
/// interpolation). Returns NaN when there are no positives or a score is NaN.
///
/// # Panics
///
/// If `scores` and `labels` have different lengths.
///
/// ```
/// use rocktrack_learn::average_precision;
///
/// // Ranking: pos (P=1, R=1/2), neg, pos (P=2/3, R=1): AP = 1/2 + 1/2 · 2/3.
/// let ap = average_precision(&[0.9, 0.8, 0.7], &[true, false, true]);
/// assert!((ap - (0.5 + 1.0 / 3.0)).abs() < 1e-15);
/// ```
pub fn average_precision(scores: &[f64], labels: &[bool]) -> f64 {
    assert_eq!(
        scores.len(),
        labels.len(),
        "average_precision: {} scores but {} labels",
        scores.len(),
        labels.len()
    );
    if scores.iter().any(|s| s.is_nan()) {
        return f64::NAN;
    }
    let n_pos = labels.iter().filter(|&&l| l).count();
    if n_pos == 0 {
        return f64::NAN;
    }
    let order = descending(scores);
    let (mut tp, mut seen) = (0usize, 0usize);
    let mut ap = 0.0;
    let mut start = 0;
    while start < order.len() {
        let mut end = start;
        let mut group_tp = 0;
        while end < order.len() && scores[order[end]] == scores[order[start]] {
            group_tp += usize::from(labels[order[end]]);
            end += 1;
        }
        tp += group_tp;
        seen += end - start;
        if group_tp > 0 {
            ap += (group_tp as f64 / n_pos as f64) * (tp as f64 / seen as f64);
        }
        start = end;
    }
    ap
}

/// Mean binary cross-entropy `−[y ln p + (1 − y) ln(1 − p)]`, with `p` clipped to
/// `[1e-15, 1 − 1e-15]` so a confident mistake costs about 34.5 rather than infinity. Returns
/// NaN for empty input.
///
/// # Panics
///
/// If `probabilities` and `labels` have different lengths.
///
/// ```
/// use rocktrack_learn::log_loss;
///
/// assert!((log_loss(&[0.5, 0.5], &[true, false]) - std::f64::consts::LN_2).abs() < 1e-15);
/// ```
pub fn log_loss(probabilities: &[f64], labels: &[bool]) -> f64 {
    assert_eq!(
        probabilities.len(),
        labels.len(),
        "log_loss: {} probabilities but {} labels",
        probabilities.len(),
        labels.len()
    );
    if probabilities.is_empty() {
        return f64::NAN;
    }
    let sum: f64 = probabilities
        .iter()
        .zip(labels)
        .map(|(&p, &y)| {
            let p = p.clamp(1e-15, 1.0 - 1e-15);
            if y { -p.ln() } else { -(1.0 - p).ln() }
        })
        .sum();
    sum / probabilities.len() as f64
}
