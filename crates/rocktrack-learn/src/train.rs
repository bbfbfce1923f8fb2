//! Histogram gradient boosting: quantile bins, depth-wise tree growth, second-order leaves.

use crate::model::{Node, TrainingSummary, Tree};
use crate::{Dataset, GbdtParams, LearnError, Model};

/// Bin index of a missing (NaN) value; ordinary bins are `0..=254`.
const NAN_BIN: u8 = 255;
/// Histogram slots per feature (ordinary bins and the NaN bin).
const SLOTS: usize = 256;
/// Hessian floor per unit of weight, so `H > 0` even when a probability saturates.
const MIN_HESSIAN: f64 = 1e-16;

/// Per-feature quantile edges and the training samples' bin indices (row-major).
struct Binned {
    n: usize,
    d: usize,
    /// `edges[f]` is strictly increasing; bin `j` holds `edges[j-1] < x <= edges[j]`.
    edges: Vec<Vec<f64>>,
    /// `bins[i·d + f]`: bin of sample `i`'s feature `f` (`NAN_BIN` for NaN).
    bins: Vec<u8>,
}

/// Upper bin edges of one feature: between consecutive distinct values, after every distinct
/// value whose cumulative count reaches the next multiple of `total / n_bins` (all of them when
/// there are at most `n_bins` distinct values). Integer arithmetic, so it is exact.
fn feature_edges(mut values: Vec<f64>, n_bins: usize) -> Vec<f64> {
    values.sort_by(f64::total_cmp);
    let mut distinct: Vec<(f64, usize)> = Vec::new();
    for v in values.iter().copied() {
        match distinct.last_mut() {
            // `==`, so -0.0 and 0.0 are one value.
            Some((last, count)) if *last == v => *count += 1,
            _ => distinct.push((v, 1)),
        }
    }
    let total = values.len();
    let mut edges = Vec::new();
    let mut cumulative = 0;
    for pair in distinct.windows(2) {
        cumulative += pair[0].1;
        if distinct.len() <= n_bins || cumulative * n_bins >= (edges.len() + 1) * total {
            edges.push(midpoint(pair[0].0, pair[1].0));
            if edges.len() == n_bins - 1 {
                break;
            }
        }
    }
    edges
}

/// A threshold `m` with `a <= m < b` (the halfway point, or `a` where rounding fails).
fn midpoint(a: f64, b: f64) -> f64 {
    let m = a * 0.5 + b * 0.5;
    if a <= m && m < b { m } else { a }
}

impl Binned {
    fn new(data: &Dataset, n_bins: usize) -> Self {
        let (n, d) = (data.n_samples(), data.n_features());
        let mut edges = Vec::with_capacity(d);
        let mut bins = vec![0u8; n * d];
        for f in 0..d {
            let column = (0..n).map(|i| data.features[i * d + f]);
            let e = feature_edges(column.clone().filter(|v| !v.is_nan()).collect(), n_bins);
            for (i, x) in column.enumerate() {
                bins[i * d + f] = if x.is_nan() {
                    NAN_BIN
                } else {
                    // Invariant: at most n_bins - 1 <= 254 edges, so the index fits below NAN_BIN.
                    e.partition_point(|&edge| edge < x) as u8
                };
            }
            edges.push(e);
        }
        Self { n, d, edges, bins }
    }
}

#[derive(Clone, Copy, Default)]
struct Slot {
    g: f64,
    h: f64,
    count: usize,
}

/// The best split of one node.
struct Split {
    feature: usize,
    /// Edge index: bins `0..=bin` go left.
    bin: usize,
    nan_left: bool,
}

/// `G² / (H + λ)`, the loss reduction a leaf of these sums achieves (up to a factor 1/2).
fn score(g: f64, h: f64, l2: f64) -> f64 {
    g * g / (h + l2)
}

/// The split of the highest gain `G_L²/(H_L+λ) + G_R²/(H_R+λ) − G²/(H+λ) > 0` with at least
/// `min_samples_leaf` samples on both sides; ties go to the lowest (feature, bin), then to
/// NaN-left.
fn best_split(
    binned: &Binned,
    rows: &[u32],
    gh: &[(f64, f64)],
    (g_total, h_total): (f64, f64),
    params: &GbdtParams,
    hist: &mut [Slot],
) -> Option<Split> {
    let l2 = params.l2;
    let min_leaf = params.min_samples_leaf;
    let parent = score(g_total, h_total, l2);
    // One pass over the rows fills every feature's histogram; each slot still sums its
    // samples in row order, so the sums do not depend on this layout.
    hist.fill(Slot::default());
    let d = binned.d;
    for (&i, &(g, h)) in rows.iter().zip(gh) {
        let row_bins = &binned.bins[i as usize * d..(i as usize + 1) * d];
        for (slots, &b) in hist.chunks_exact_mut(SLOTS).zip(row_bins) {
            let slot = &mut slots[usize::from(b)];
            slot.g += g;
            slot.h += h;
            slot.count += 1;
        }
    }
    let mut best: Option<Split> = None;
    let mut best_gain = 0.0;
    for (f, edges) in binned.edges.iter().enumerate() {
        if edges.is_empty() {
            continue; // fewer than two distinct values: nothing to split
        }
        let hist = &hist[f * SLOTS..(f + 1) * SLOTS];
        let nan = hist[usize::from(NAN_BIN)];
        let mut acc = Slot::default();
        for (bin, slot) in hist[..edges.len()].iter().enumerate() {
            acc.g += slot.g;
            acc.h += slot.h;
            acc.count += slot.count;
            for nan_left in [true, false] {
                let (gl, hl, nl) = if nan_left {
                    (acc.g + nan.g, acc.h + nan.h, acc.count + nan.count)
                } else {
                    (acc.g, acc.h, acc.count)
                };
                let nr = rows.len() - nl;
                if nl < min_leaf || nr < min_leaf {
                    continue;
                }
                let (gr, hr) = (g_total - gl, h_total - hl);
                if hl + l2 <= 0.0 || hr + l2 <= 0.0 {
                    continue;
                }
                let gain = score(gl, hl, l2) + score(gr, hr, l2) - parent;
                if gain > best_gain {
                    best_gain = gain;
                    best = Some(Split {
                        feature: f,
                        bin,
                        nan_left,
                    });
                }
                if nan.count == 0 {
                    break; // both directions are the same split
                }
            }
        }
    }
    best
}

/// Grows one tree depth-wise (every node of a level before the next) and adds its leaf values
/// to `raw` (the running log-odds of every training sample).
fn grow_tree(
    binned: &Binned,
    grad: &[(f64, f64)],
    params: &GbdtParams,
    raw: &mut [f64],
    hist: &mut [Slot],
) -> Tree {
    let mut nodes = vec![Node::Leaf(0.0)];
    let mut level: Vec<(usize, Vec<u32>)> = vec![(0, (0..binned.n as u32).collect())];
    let mut gh = Vec::with_capacity(binned.n);
    for depth in 0..=params.max_depth {
        let mut next = Vec::new();
        for (id, rows) in level {
            gh.clear();
            gh.extend(rows.iter().map(|&i| grad[i as usize]));
            let (mut g_total, mut h_total) = (0.0, 0.0);
            for &(g, h) in &gh {
                g_total += g;
                h_total += h;
            }
            let split = if depth < params.max_depth && rows.len() >= 2 * params.min_samples_leaf {
                best_split(binned, &rows, &gh, (g_total, h_total), params, hist)
            } else {
                None
            };
            match split {
                Some(Split {
                    feature,
                    bin,
                    nan_left,
                }) => {
                    let (left, right): (Vec<u32>, Vec<u32>) = rows.iter().partition(|&&i| {
                        let b = binned.bins[i as usize * binned.d + feature];
                        if b == NAN_BIN {
                            nan_left
                        } else {
                            usize::from(b) <= bin
                        }
                    });
                    let left_id = nodes.len();
                    nodes.push(Node::Leaf(0.0));
                    nodes.push(Node::Leaf(0.0));
                    nodes[id] = Node::Split {
                        feature,
                        threshold: binned.edges[feature][bin],
                        nan_left,
                        left: left_id,
                        right: left_id + 1,
                    };
                    next.push((left_id, left));
                    next.push((left_id + 1, right));
                }
                None => {
                    let value = -g_total / (h_total + params.l2) * params.learning_rate;
                    nodes[id] = Node::Leaf(value);
                    for &i in &rows {
                        raw[i as usize] += value;
                    }
                }
            }
        }
        level = next;
    }
    Tree { nodes }
}

/// Checks that `params` and `data` are valid and that `data` holds both classes; returns the
/// number of positive samples.
pub(crate) fn check_trainable(data: &Dataset, params: &GbdtParams) -> Result<usize, LearnError> {
    params.validate()?;
    data.validate()?;
    let n = data.n_samples();
    if n == 0 {
        return Err(LearnError::EmptyDataset);
    }
    let n_positive = data.labels.iter().filter(|&&y| y).count();
    if n_positive == 0 || n_positive == n {
        return Err(LearnError::OneClass {
            n_samples: n,
            class: if n_positive == 0 {
                "negative"
            } else {
                "positive"
            },
        });
    }
    Ok(n_positive)
}

pub(crate) fn train(data: &Dataset, params: &GbdtParams) -> Result<Model, LearnError> {
    let n_positive = check_trainable(data, params)?;
    let n = data.n_samples();
    // Total sample weight of each class (the counts when every weight is 1, exactly: sums
    // of ones are exact in f64).
    let (mut w_positive, mut w_negative) = (0.0, 0.0);
    for (&y, &w) in data.labels.iter().zip(&data.weights) {
        if y {
            w_positive += w;
        } else {
            w_negative += w;
        }
    }
    let positive_weight = params.positive_weight.unwrap_or(w_negative / w_positive);
    let base_score = (positive_weight * w_positive / w_negative).ln();

    let binned = Binned::new(data, params.n_bins);
    let mut raw = vec![base_score; n];
    let mut grad = vec![(0.0, 0.0); n];
    let mut hist = vec![Slot::default(); SLOTS * data.n_features()];
    let mut trees = Vec::with_capacity(params.n_trees);
    for _ in 0..params.n_trees {
        for (((gh, &z), &y), &sample_w) in grad
            .iter_mut()
            .zip(&raw)
            .zip(&data.labels)
            .zip(&data.weights)
        {
            let p = 1.0 / (1.0 + (-z).exp());
            let (w, target) = if y {
                (positive_weight * sample_w, 1.0)
            } else {
                (sample_w, 0.0)
            };
            *gh = (w * (p - target), (w * p * (1.0 - p)).max(w * MIN_HESSIAN));
        }
        trees.push(grow_tree(&binned, &grad, params, &mut raw, &mut hist));
    }
    let training = TrainingSummary {
        n_samples: n,
        n_positive,
        positive_weight,
    };
    Ok(Model::from_parts(
        data.feature_names.clone(),
        params.clone(),
        training,
        base_score,
        trees,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn few_distinct_values_get_one_bin_each() {
        assert_eq!(feature_edges(vec![3.0, 1.0, 2.0, 1.0], 64), vec![1.5, 2.5]);
        assert_eq!(feature_edges(vec![-0.0, 0.0, 0.0], 64), Vec::<f64>::new());
    }

    #[test]
    fn many_distinct_values_get_quantile_edges() {
        let values: Vec<f64> = (0..1000).map(f64::from).collect();
        let edges = feature_edges(values, 4);
        // Cumulative counts 250, 500, 750 reached after values 249, 499, 749.
        assert_eq!(edges, vec![249.5, 499.5, 749.5]);
        let values: Vec<f64> = (0..100_000).map(|i| f64::from(i % 1000)).collect();
        let edges = feature_edges(values, 255);
        assert_eq!(edges.len(), 254);
        assert!(edges.windows(2).all(|w| w[0] < w[1]));
    }

    #[test]
    fn midpoint_stays_in_the_half_open_gap() {
        assert_eq!(midpoint(1.0, 2.0), 1.5);
        let a = 1.0f64;
        let b = f64::from_bits(a.to_bits() + 1);
        assert_eq!(midpoint(a, b), a);
        assert_eq!(midpoint(-f64::MAX, f64::MAX), 0.0);
    }

    #[test]
    fn bins_agree_with_raw_thresholds() {
        let values = [0.5, -3.0, 7.25, 0.5, 1e-300, f64::NAN, 2.0, -0.0];
        let data = Dataset::new(
            vec!["x".into()],
            values.to_vec(),
            vec![false; values.len()],
            vec![0; values.len()],
        )
        .unwrap();
        let binned = Binned::new(&data, 3);
        let edges = &binned.edges[0];
        assert_eq!(edges.len(), 2);
        for (i, &x) in values.iter().enumerate() {
            let b = binned.bins[i];
            if x.is_nan() {
                assert_eq!(b, NAN_BIN);
                continue;
            }
            for (s, &edge) in edges.iter().enumerate() {
                assert_eq!(usize::from(b) <= s, x <= edge, "x = {x}, edge {edge}");
            }
        }
    }
}
