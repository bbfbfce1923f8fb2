//! Identity metrics IDF1 / IDP / IDR (Ristani, Solera, Zou, Cucchiara & Tomasi 2016, ECCV
//! workshops), as py-motmetrics (`id_global_assignment`) and TrackEval (`identity.py`) compute
//! them; spec §3.5.
//!
//! Both tools solve a `(G + T)²` assignment with dummy rows and columns; its optimum equals
//! `|GT boxes| + |predicted boxes| − 2·W*` where `W*` is the maximum-weight one-to-one matching
//! of GT ids to tracker ids with weight = number of frames in which the pair passes the
//! threshold. We solve that `G × T` matching directly: IDTP = `W*`, the same integers.

use std::collections::BTreeMap;

use ndarray::Array2;
use rocktrack_assign::linear_sum_assignment;
use serde::{Deserialize, Serialize};

use crate::sequence::{Prepared, SparseIou};
use crate::{Convention, IouArithmetic};

/// Identity metrics of one sequence or of combined sequences.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdentityReport {
    /// The rules used.
    pub convention: Convention,
    /// Identity true positives.
    pub idtp: usize,
    /// Identity false negatives (GT boxes − IDTP).
    pub idfn: usize,
    /// Identity false positives (predicted boxes − IDTP).
    pub idfp: usize,
    /// IDP = IDTP/(IDTP + IDFP).
    pub idp: f64,
    /// IDR = IDTP/(IDTP + IDFN).
    pub idr: f64,
    /// IDF1 = 2·IDTP/(GT boxes + predicted boxes).
    pub idf1: f64,
}

/// Identity metrics of one prepared sequence.
///
/// The pair counts are kept sparse (only pairs that pass in some frame) and the matching is
/// solved per connected component of the pair graph: a maximum-weight matching decomposes
/// over components, so the optimum `W*` (an integer) is the same as the dense `G × T`
/// assignment's, at a cost linear in the passing pairs instead of quadratic in the ids.
pub(crate) fn identity_metrics(
    seq: &Prepared,
    threshold: f64,
    convention: Convention,
) -> IdentityReport {
    let (ng, nt) = (seq.gt_ids.len(), seq.pred_ids.len());
    let (n_gt, n_pred) = (seq.n_gt_boxes(), seq.n_pred_boxes());
    let mut counts: BTreeMap<(usize, usize), u32> = BTreeMap::new();
    if ng > 0 && nt > 0 {
        let distth = 1.0 - threshold;
        let arith = match convention {
            Convention::PyMotmetrics => IouArithmetic::MotmetricsShifted,
            Convention::TrackEval => IouArithmetic::Corners,
        };
        let ious = seq.ious(arith);
        match convention {
            // py-motmetrics: a RAW event with a finite distance.
            Convention::PyMotmetrics => count_passes(&mut counts, seq, ious, |v| 1.0 - v <= distth),
            // TrackEval Identity: no epsilon, unlike its CLEAR.
            Convention::TrackEval => count_passes(&mut counts, seq, ious, |v| v >= threshold),
        }
    }
    let idtp = max_weight_matching(&counts, ng, nt);
    finish(idtp, n_gt - idtp, n_pred - idtp, n_gt, n_pred, convention)
}

/// The weight of a maximum-weight one-to-one matching of rows to columns, given the positive
/// weights of the pairs in `weights` (every other pair weighs 0): one dense assignment per
/// connected component of the pair graph.
pub(crate) fn max_weight_matching(
    weights: &BTreeMap<(usize, usize), u32>,
    n_rows: usize,
    n_cols: usize,
) -> usize {
    // Union-find over rows (0..n_rows) and columns (n_rows..).
    let mut parent: Vec<usize> = (0..n_rows + n_cols).collect();
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    for &(g, t) in weights.keys() {
        let (a, b) = (find(&mut parent, g), find(&mut parent, n_rows + t));
        if a != b {
            parent[a.max(b)] = a.min(b);
        }
    }
    // Components in order of their smallest member, pairs in (row, column) order.
    let mut components: BTreeMap<usize, Vec<(usize, usize, u32)>> = BTreeMap::new();
    for (&(g, t), &w) in weights {
        let root = find(&mut parent, g);
        components.entry(root).or_default().push((g, t, w));
    }
    let mut total = 0usize;
    for pairs in components.values() {
        if let [(_, _, w)] = pairs.as_slice() {
            total += *w as usize;
            continue;
        }
        let mut rows: Vec<usize> = pairs.iter().map(|p| p.0).collect();
        let mut cols: Vec<usize> = pairs.iter().map(|p| p.1).collect();
        rows.sort_unstable();
        rows.dedup();
        cols.sort_unstable();
        cols.dedup();
        let mut neg = Array2::<f64>::zeros((rows.len(), cols.len()));
        for &(g, t, w) in pairs {
            // Invariant: every pair's row and column are in the component's lists.
            let (i, j) = (
                rows.binary_search(&g).unwrap_or_default(),
                cols.binary_search(&t).unwrap_or_default(),
            );
            neg[[i, j]] = -f64::from(w);
        }
        let w: f64 = linear_sum_assignment(neg.view())
            .into_iter()
            .map(|(i, j)| -neg[[i, j]])
            .sum();
        // Invariant: frame counts are small integers, exact in f64.
        total += w as usize;
    }
    total
}

/// Adds 1 to `counts[(g, t)]` for every frame in which GT id `g` and tracker id `t` have an
/// IoU that `passes`.
fn count_passes(
    counts: &mut BTreeMap<(usize, usize), u32>,
    seq: &Prepared,
    ious: &[SparseIou],
    passes: impl Fn(f64) -> bool,
) {
    // Cells left out of the sparse matrices have IoU 0, which passes neither rule (the
    // threshold is in (0, 1]).
    for (f, iou) in seq.frames.iter().zip(ious) {
        for (i, j, v) in iou.entries() {
            if passes(v) {
                *counts.entry((f.gt_idx[i], f.pred_idx[j])).or_default() += 1;
            }
        }
    }
}

impl IdentityReport {
    /// Combines sequences: IDTP/IDFN/IDFP summed, ratios recomputed (both tools).
    pub fn combine(reports: &[&IdentityReport], convention: Convention) -> IdentityReport {
        let idtp = reports.iter().map(|r| r.idtp).sum();
        let idfn = reports.iter().map(|r| r.idfn).sum();
        let idfp = reports.iter().map(|r| r.idfp).sum();
        finish(idtp, idfn, idfp, idtp + idfn, idtp + idfp, convention)
    }
}

fn finish(
    idtp: usize,
    idfn: usize,
    idfp: usize,
    n_gt: usize,
    n_pred: usize,
    convention: Convention,
) -> IdentityReport {
    let (tp, fnn, fp) = (idtp as f64, idfn as f64, idfp as f64);
    let (idp, idr, idf1) = match convention {
        Convention::PyMotmetrics => (
            tp / (tp + fp),
            tp / (tp + fnn),
            2.0 * tp / (n_gt + n_pred) as f64,
        ),
        Convention::TrackEval => (
            tp / (tp + fp).max(1.0),
            tp / (tp + fnn).max(1.0),
            tp / (tp + 0.5 * fp + 0.5 * fnn).max(1.0),
        ),
    };
    IdentityReport {
        convention,
        idtp,
        idfn,
        idfp,
        idp,
        idr,
        idf1,
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// The component-wise matching has the dense assignment's optimum.
        #[test]
        fn sparse_matching_equals_the_dense_assignment(
            (ng, nt, cells) in (1usize..7, 1usize..7).prop_flat_map(|(ng, nt)| {
                (Just(ng), Just(nt), proptest::collection::vec(0u32..4, ng * nt))
            })
        ) {
            let mut weights = BTreeMap::new();
            let mut dense = Array2::<f64>::zeros((ng, nt));
            for (k, &w) in cells.iter().enumerate() {
                if w > 0 {
                    weights.insert((k / nt, k % nt), w);
                    dense[[k / nt, k % nt]] = -f64::from(w);
                }
            }
            let expected: f64 = linear_sum_assignment(dense.view())
                .into_iter()
                .map(|(i, j)| -dense[[i, j]])
                .sum();
            prop_assert_eq!(max_weight_matching(&weights, ng, nt), expected as usize);
        }
    }
}
