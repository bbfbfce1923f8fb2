//! The paper's detection and tracking accuracy: N-MODA (eq. 12) and MOTA (eq. 13) of Shaukat
//! et al. 2013 after Kasturi et al. 2009 (TPAMI 31(2)), with the options of spec §3.1–§3.3 and
//! the columns of the paper's Tables 1–2.

use ndarray::Array2;
use rayon::prelude::*;
use rocktrack_core::{FrameNumber, LabelledBox, TrackId};
use serde::{Deserialize, Serialize};

use crate::assign::{DENSE_FALLBACK_CELLS, SparseCost, entries_of, negative_entry_pairs};
use crate::iou::iou_with;
use crate::sequence::{Prepared, SparseIou};
use crate::{EvalConfig, MatchOrder, Normaliser, SwitchCost, SwitchMemory};

/// A true-positive pair of one frame, as indices into the slices given to [`match_frame`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FramePair {
    /// Index of the ground-truth box.
    pub gt_idx: usize,
    /// Index of the predicted box.
    pub pred_idx: usize,
    /// Their IoU.
    pub iou: f64,
}

/// A true-positive pair named by ids.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IdPair {
    /// Ground-truth id.
    pub gt: TrackId,
    /// Predicted (tracker) id.
    pub pred: TrackId,
    /// Their IoU.
    pub iou: f64,
}

/// Per-frame counts of the paper metrics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperFrame {
    /// The frame.
    pub frame: FrameNumber,
    /// `N_Gᵗ`: ground-truth boxes.
    pub n_gt: usize,
    /// `N_Dᵗ`: predicted boxes.
    pub n_det: usize,
    /// True positives `tpᵗ` (mapped pairs with IoU ≥ threshold).
    pub tp: usize,
    /// False positives `fpᵗ = N_Dᵗ − tpᵗ`.
    pub fp: usize,
    /// Misses `msᵗ = N_Gᵗ − tpᵗ`.
    pub misses: usize,
    /// Normaliser `Nᵗ` under the configured [`Normaliser`].
    pub n_t: usize,
    /// Identity switches against the previous evaluated frame.
    pub idsw_prev_frame: usize,
    /// Identity switches against each GT's last match.
    pub idsw_last_match: usize,
    /// Switch cost `c_s` charged to this frame (0 per frame under
    /// [`SwitchCost::SequenceTotalLog10`], which charges the sequence total instead).
    pub switch_cost: f64,
    /// Sum of the IoU of the true positives.
    pub iou_sum: f64,
    /// The true-positive pairs, in GT order.
    pub pairs: Vec<IdPair>,
}

/// Paper metrics of one sequence or of several pooled sequences.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperReport {
    /// Evaluated frames.
    pub n_frames: usize,
    /// Σ tpᵗ.
    pub tp: usize,
    /// Σ fpᵗ.
    pub fp: usize,
    /// Σ msᵗ.
    pub misses: usize,
    /// Σ N_Gᵗ.
    pub n_gt: usize,
    /// Σ N_Dᵗ.
    pub n_det: usize,
    /// Σ Nᵗ (configured normaliser).
    pub sum_n_t: usize,
    /// Σ identity switches under the configured [`SwitchMemory`].
    pub idsw: usize,
    /// Σ switch cost `c_s` (configured [`SwitchCost`]).
    pub switch_cost: f64,
    /// N-MODA = 1 − Σ(c_ms·msᵗ + c_f·fpᵗ)/Σ Nᵗ (weights [`EvalConfig::miss_weight`] and
    /// [`EvalConfig::fp_weight`], 1 in the paper); 0 when Σ Nᵗ = 0 (paper eq. 12, spec §3.2).
    pub n_moda: f64,
    /// MOTA = 1 − Σ(c_ms·msᵗ + c_f·fpᵗ + c_s)/Σ Nᵗ; 0 when Σ Nᵗ = 0 (paper eq. 13, spec §3.3).
    pub mota: f64,
    /// Table column "Avg Tp/Img": Σ tpᵗ / frames.
    pub avg_tp_per_frame: f64,
    /// Table column "Avg Fp/Img": Σ fpᵗ / frames.
    pub avg_fp_per_frame: f64,
    /// Table column "Avg Fn/Img": Σ msᵗ / frames.
    pub avg_fn_per_frame: f64,
    /// Table column "Avg Objs/Img": Σ Nᵗ / frames (with [`Normaliser::Union`] this is
    /// TP + FP + FN per frame, which is what the paper's tables show).
    pub avg_objs_per_frame: f64,
    /// Mean over frames with `N_Gᵗ > 0` of msᵗ/N_Gᵗ (the paper's "Miss rate", spec §3.2).
    pub miss_rate_per_frame: f64,
    /// Mean over frames with `N_Gᵗ > 0` of tpᵗ/N_Gᵗ (the paper's "TPR").
    pub tpr_per_frame: f64,
    /// Aggregate miss rate Σ msᵗ / Σ N_Gᵗ (0 when there is no GT).
    pub miss_rate: f64,
    /// Aggregate TPR Σ tpᵗ / Σ N_Gᵗ (0 when there is no GT).
    pub tpr: f64,
    /// Σ IoU of the true positives.
    pub iou_sum: f64,
    /// Per-frame counts.
    pub per_frame: Vec<PaperFrame>,
}

/// One-to-one mapping of one frame's ground truth to predictions (spec §3.1); returns the
/// true-positive pairs in GT order.
///
/// The cost matrix has rows = GT and columns = predictions in slice order and is solved by
/// `rocktrack_assign::linear_sum_assignment` (SciPy's tie rule). [`MatchOrder::AssignThenThreshold`]
/// maximises the summed IoU over all pairs and keeps mapped pairs with `IoU > 0` and
/// `IoU ≥ threshold`; [`MatchOrder::ThresholdThenAssign`] gives pairs below the threshold
/// weight 0 first. IoUs use `config.iou`.
pub fn match_frame(
    gt: &[LabelledBox],
    pred: &[LabelledBox],
    config: &EvalConfig,
) -> Vec<FramePair> {
    let iou = Array2::from_shape_fn((gt.len(), pred.len()), |(i, j)| {
        iou_with(&gt[i].bbox, &pred[j].bbox, config.iou)
    });
    match_iou_matrix(&iou, config.iou_threshold, config.matching)
}

pub(crate) fn match_iou_matrix(
    iou: &Array2<f64>,
    threshold: f64,
    order: MatchOrder,
) -> Vec<FramePair> {
    if iou.is_empty() {
        return Vec::new();
    }
    let admissible = |v: f64| v > 0.0 && v >= threshold;
    let cost = match order {
        MatchOrder::AssignThenThreshold => iou.mapv(|v| -v),
        MatchOrder::ThresholdThenAssign => iou.mapv(|v| -(if admissible(v) { v } else { 0.0 })),
    };
    // Entries are ≤ 0; admissible pairs are exactly the negative ones.
    let entries = entries_of(&cost, |c| c != 0.0);
    let cost = SparseCost {
        n_rows: iou.nrows(),
        n_cols: iou.ncols(),
        entries: &entries,
        dense_cells: DENSE_FALLBACK_CELLS,
    };
    negative_entry_pairs(cost)
        .into_iter()
        .filter_map(|(i, j)| {
            let v = iou[[i, j]];
            admissible(v).then_some(FramePair {
                gt_idx: i,
                pred_idx: j,
                iou: v,
            })
        })
        .collect()
}

/// [`match_iou_matrix`] on a frame's sparse IoU matrix: the same pairs (the cells it leaves
/// out are zero, which [`match_iou_matrix`] never matches either).
pub(crate) fn match_sparse(
    iou: &SparseIou,
    threshold: f64,
    order: MatchOrder,
    dense_cells: usize,
) -> Vec<FramePair> {
    if iou.n_rows == 0 || iou.n_cols == 0 {
        return Vec::new();
    }
    let admissible = |v: f64| v > 0.0 && v >= threshold;
    let entries: Vec<(usize, usize, f64)> = iou
        .entries()
        .filter(|&(_, _, v)| order == MatchOrder::AssignThenThreshold || admissible(v))
        .map(|(i, j, v)| (i, j, -v))
        .collect();
    let cost = SparseCost {
        n_rows: iou.n_rows,
        n_cols: iou.n_cols,
        entries: &entries,
        dense_cells,
    };
    negative_entry_pairs(cost)
        .into_iter()
        .filter_map(|(i, j)| {
            let v = iou.get(i, j);
            admissible(v).then_some(FramePair {
                gt_idx: i,
                pred_idx: j,
                iou: v,
            })
        })
        .collect()
}

pub(crate) fn paper_metrics(seq: &Prepared, config: &EvalConfig) -> PaperReport {
    let n_gt_ids = seq.gt_ids.len();
    let mut last_label: Vec<Option<TrackId>> = vec![None; n_gt_ids];
    let mut last_pos: Vec<usize> = vec![usize::MAX; n_gt_ids];
    let mut per_frame = Vec::with_capacity(seq.frames.len());
    // Frames are matched independently (in parallel); identities are then followed in order.
    // Only this family reads `config.iou`'s matrices, and only once, so they are computed
    // frame by frame instead of being kept for the whole sequence (the values are the same).
    let matched: Vec<Vec<FramePair>> = seq
        .frames
        .par_iter()
        .enumerate()
        .map(|(k, f)| {
            let (threshold, order) = (config.iou_threshold, config.matching);
            match seq.cached_ious(config.iou) {
                Some(all) => match_sparse(&all[k], threshold, order, seq.dense_cells),
                None => match_sparse(&f.sparse_iou(config.iou), threshold, order, seq.dense_cells),
            }
        })
        .collect();
    for (pos, (f, pairs)) in seq.frames.iter().zip(matched).enumerate() {
        let (mut sw_prev, mut sw_last) = (0, 0);
        let mut iou_sum = 0.0;
        let mut id_pairs = Vec::with_capacity(pairs.len());
        for p in &pairs {
            let g = f.gt_idx[p.gt_idx];
            let label = f.pred[p.pred_idx].id;
            if last_label[g].is_some_and(|prev| prev != label) {
                sw_last += 1;
                if pos > 0 && last_pos[g] == pos - 1 {
                    sw_prev += 1;
                }
            }
            last_label[g] = Some(label);
            last_pos[g] = pos;
            iou_sum += p.iou;
            id_pairs.push(IdPair {
                gt: f.gt[p.gt_idx].id,
                pred: label,
                iou: p.iou,
            });
        }
        let (n_gt, n_det, tp) = (f.gt.len(), f.pred.len(), pairs.len());
        let (fp, misses) = (n_det - tp, n_gt - tp);
        let n_t = match config.normaliser {
            Normaliser::MaxGtDet => n_gt.max(n_det),
            Normaliser::Gt => n_gt,
            Normaliser::Union => tp + fp + misses,
        };
        let idsw = match config.switch_memory {
            SwitchMemory::PrevFrame => sw_prev,
            SwitchMemory::LastMatch => sw_last,
        };
        per_frame.push(PaperFrame {
            frame: f.frame,
            n_gt,
            n_det,
            tp,
            fp,
            misses,
            n_t,
            idsw_prev_frame: sw_prev,
            idsw_last_match: sw_last,
            switch_cost: frame_switch_cost(idsw, config.switch_cost),
            iou_sum,
            pairs: id_pairs,
        });
    }
    let idsw: usize = per_frame.iter().map(|f| chosen_idsw(f, config)).sum();
    let switch_cost = match config.switch_cost {
        SwitchCost::SequenceTotalLog10 => log10_or_zero(idsw),
        _ => per_frame.iter().map(|f| f.switch_cost).sum(),
    };
    summarise(per_frame, switch_cost, config)
}

impl PaperReport {
    /// Pools several sequences' frames (as the `oracle_kasturi` reference does): counts and
    /// switch costs are summed, per-frame averages are taken over all pooled frames. Switch
    /// memory never crosses a sequence boundary.
    pub fn combine(reports: &[&PaperReport], config: &EvalConfig) -> PaperReport {
        let per_frame: Vec<PaperFrame> = reports
            .iter()
            .flat_map(|r| r.per_frame.iter().cloned())
            .collect();
        let switch_cost = reports.iter().map(|r| r.switch_cost).sum();
        summarise(per_frame, switch_cost, config)
    }
}

fn chosen_idsw(f: &PaperFrame, config: &EvalConfig) -> usize {
    match config.switch_memory {
        SwitchMemory::PrevFrame => f.idsw_prev_frame,
        SwitchMemory::LastMatch => f.idsw_last_match,
    }
}

fn frame_switch_cost(n: usize, cost: SwitchCost) -> f64 {
    match cost {
        SwitchCost::Log10OnePlusN => ((1 + n) as f64).log10(),
        SwitchCost::Log10N => log10_or_zero(n),
        SwitchCost::Linear => n as f64,
        SwitchCost::SequenceTotalLog10 => 0.0,
    }
}

fn log10_or_zero(n: usize) -> f64 {
    if n == 0 { 0.0 } else { (n as f64).log10() }
}

fn ratio_or_zero(num: f64, den: f64) -> f64 {
    if den == 0.0 { 0.0 } else { num / den }
}

fn summarise(per_frame: Vec<PaperFrame>, switch_cost: f64, config: &EvalConfig) -> PaperReport {
    let sum = |g: fn(&PaperFrame) -> usize| per_frame.iter().map(g).sum::<usize>();
    let (tp, fp, misses) = (sum(|f| f.tp), sum(|f| f.fp), sum(|f| f.misses));
    let (n_gt, n_det, sum_n_t) = (sum(|f| f.n_gt), sum(|f| f.n_det), sum(|f| f.n_t));
    let idsw = per_frame.iter().map(|f| chosen_idsw(f, config)).sum();
    let iou_sum = per_frame.iter().map(|f| f.iou_sum).sum();
    let n_frames = per_frame.len();
    let (n_moda, mota) = if sum_n_t == 0 {
        (0.0, 0.0)
    } else {
        let n = sum_n_t as f64;
        // With the paper's weights (1, 1) this is `(misses + fp) as f64` exactly: both terms
        // are integers far below 2^53.
        let errors = config.miss_weight * misses as f64 + config.fp_weight * fp as f64;
        (1.0 - errors / n, 1.0 - (errors + switch_cost) / n)
    };
    let frames_f = n_frames as f64;
    let with_gt: Vec<&PaperFrame> = per_frame.iter().filter(|f| f.n_gt > 0).collect();
    let mean_over_gt = |g: fn(&PaperFrame) -> usize| {
        let s: f64 = with_gt.iter().map(|f| g(f) as f64 / f.n_gt as f64).sum();
        ratio_or_zero(s, with_gt.len() as f64)
    };
    let miss_rate_per_frame = mean_over_gt(|f| f.misses);
    let tpr_per_frame = mean_over_gt(|f| f.tp);
    PaperReport {
        n_frames,
        tp,
        fp,
        misses,
        n_gt,
        n_det,
        sum_n_t,
        idsw,
        switch_cost,
        n_moda,
        mota,
        avg_tp_per_frame: ratio_or_zero(tp as f64, frames_f),
        avg_fp_per_frame: ratio_or_zero(fp as f64, frames_f),
        avg_fn_per_frame: ratio_or_zero(misses as f64, frames_f),
        avg_objs_per_frame: ratio_or_zero(sum_n_t as f64, frames_f),
        miss_rate_per_frame,
        tpr_per_frame,
        miss_rate: ratio_or_zero(misses as f64, n_gt as f64),
        tpr: ratio_or_zero(tp as f64, n_gt as f64),
        iou_sum,
        per_frame,
    }
}
