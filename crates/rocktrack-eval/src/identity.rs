//! Identity metrics IDF1 / IDP / IDR (Ristani, Solera, Zou, Cucchiara & Tomasi 2016, ECCV
//! workshops), as py-motmetrics (`id_global_assignment`) and TrackEval (`identity.py`) compute
//! them; spec §3.5.
//!
//! Both tools solve a `(G + T)²` assignment with dummy rows and columns; its optimum equals
//! `|GT boxes| + |predicted boxes| − 2·W*` where `W*` is the maximum-weight one-to-one matching
//! of GT ids to tracker ids with weight = number of frames in which the pair passes the
//! threshold. We solve that `G × T` matching directly: IDTP = `W*`, the same integers.

use ndarray::Array2;
use rocktrack_assign::linear_sum_assignment;
use serde::{Deserialize, Serialize};

use crate::sequence::{Prepared, row_slices};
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
pub(crate) fn identity_metrics(
    seq: &Prepared,
    threshold: f64,
    convention: Convention,
) -> IdentityReport {
    let (ng, nt) = (seq.gt_ids.len(), seq.pred_ids.len());
    let (n_gt, n_pred) = (seq.n_gt_boxes(), seq.n_pred_boxes());
    let mut counts = Array2::<f64>::zeros((ng, nt));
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
    let neg = counts.mapv(|v| -v);
    let idtp_f: f64 = linear_sum_assignment(neg.view())
        .into_iter()
        .map(|(i, j)| counts[[i, j]])
        .sum();
    // Invariant: frame counts are small integers, exact in f64.
    let idtp = idtp_f as usize;
    finish(idtp, n_gt - idtp, n_pred - idtp, n_gt, n_pred, convention)
}

/// Adds 1 to `counts[[g, t]]` for every frame in which GT id `g` and tracker id `t` have an
/// IoU that `passes`.
fn count_passes(
    counts: &mut Array2<f64>,
    seq: &Prepared,
    ious: &[Array2<f64>],
    passes: impl Fn(f64) -> bool,
) {
    for (f, iou) in seq.frames.iter().zip(ious) {
        if f.gt.is_empty() || f.pred.is_empty() {
            continue;
        }
        for (row, &g) in row_slices(iou).zip(&f.gt_idx) {
            let mut counts_g = counts.row_mut(g);
            for (&v, &t) in row.iter().zip(&f.pred_idx) {
                if passes(v) {
                    counts_g[t] += 1.0;
                }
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
