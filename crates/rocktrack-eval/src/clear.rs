//! CLEAR MOT (Bernardin & Stiefelhagen 2008, EURASIP JIVP) as py-motmetrics 1.4
//! (`motmetrics/mot.py`, `metrics.py`) and TrackEval 1.3 (`trackeval/metrics/clear.py`) compute
//! it; spec §3.5. The two tools' rules are selected by [`Convention`].

use rocktrack_core::FrameNumber;
use serde::{Deserialize, Serialize};

use crate::assign::{SparseCost, finite_entry_pairs, negative_entry_pairs};
use crate::iou::EPS;
use crate::sequence::Prepared;
use crate::{Convention, IouArithmetic};

/// Per-frame CLEAR counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClearFrame {
    /// The frame.
    pub frame: FrameNumber,
    /// Matched pairs (matches + switches).
    pub tp: usize,
    /// Unmatched predictions.
    pub fp: usize,
    /// Unmatched ground truth (serialised as `fn`).
    #[serde(rename = "fn")]
    pub fn_: usize,
    /// Identity switches.
    pub idsw: usize,
}

/// CLEAR MOT of one sequence or combined sequences.
///
/// Undefined ratios follow the convention: py-motmetrics divides plainly (`NaN`, `±inf`),
/// TrackEval divides by `max(1, ·)` and leaves every ratio 0 (but `mlr` = 1) for a sequence
/// with no GT or no predicted box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ClearReport {
    /// The rules used.
    pub convention: Convention,
    /// Evaluated frames (TrackEval: 0 for a sequence with an empty side, as its `CLR_Frames`).
    pub n_frames: usize,
    /// True positives (py-motmetrics `num_detections`, TrackEval `CLR_TP`).
    pub tp: usize,
    /// Matches that are not switches (py-motmetrics `num_matches`).
    pub matches: usize,
    /// False positives.
    pub fp: usize,
    /// Misses (false negatives; serialised as `fn`).
    #[serde(rename = "fn")]
    pub fn_: usize,
    /// Identity switches.
    pub idsw: usize,
    /// py-motmetrics TRANSFER events (0 under TrackEval).
    pub transfers: usize,
    /// py-motmetrics ASCEND events (0 under TrackEval).
    pub ascends: usize,
    /// py-motmetrics MIGRATE events (0 under TrackEval).
    pub migrates: usize,
    /// GT boxes.
    pub n_gt: usize,
    /// Predicted boxes.
    pub n_pred: usize,
    /// Distinct GT ids.
    pub n_gt_ids: usize,
    /// Mostly tracked GT ids.
    pub mt: usize,
    /// Partially tracked GT ids.
    pub pt: usize,
    /// Mostly lost GT ids.
    pub ml: usize,
    /// Fragmentations.
    pub frag: usize,
    /// Σ IoU of the true positives (TrackEval `MOTP_sum`).
    pub iou_sum: f64,
    /// Σ (1 − IoU) of the true positives (py-motmetrics' distances).
    pub distance_sum: f64,
    /// MOTA = 1 − (FN + FP + IDSW)/GT boxes.
    pub mota: f64,
    /// MODA = 1 − (FN + FP)/GT boxes.
    pub moda: f64,
    /// MOTAL = 1 − (FN + FP + log10 IDSW)/GT boxes (TrackEval; log term 0 when IDSW = 0).
    pub motal: f64,
    /// MOTP as mean IoU of the true positives (TrackEval `MOTP`).
    pub motp: f64,
    /// MOTP as mean distance 1 − IoU (py-motmetrics `motp`).
    pub motp_distance: f64,
    /// sMOTA = (Σ IoU − FP − IDSW)/GT boxes (TrackEval).
    pub smota: f64,
    /// Precision TP/(TP + FP).
    pub precision: f64,
    /// Recall TP/GT boxes.
    pub recall: f64,
    /// F1 = TP/(TP + FN/2 + FP/2) (TrackEval `CLR_F1`).
    pub f1: f64,
    /// FP per frame.
    pub fp_per_frame: f64,
    /// MT / GT ids.
    pub mtr: f64,
    /// PT / GT ids.
    pub ptr: f64,
    /// ML / GT ids.
    pub mlr: f64,
    /// Per-frame counts.
    pub per_frame: Vec<ClearFrame>,
}

/// CLEAR MOT of one prepared sequence.
pub(crate) fn clear_metrics(seq: &Prepared, threshold: f64, convention: Convention) -> ClearReport {
    match convention {
        Convention::PyMotmetrics => motmetrics_clear(seq, threshold),
        Convention::TrackEval => trackeval_clear(seq, threshold),
    }
}

impl ClearReport {
    /// Combines sequences as both tools do: counts summed, ratios recomputed.
    ///
    /// # Panics
    /// If the reports were made with different conventions.
    pub fn combine(reports: &[&ClearReport], convention: Convention) -> ClearReport {
        assert!(
            reports.iter().all(|r| r.convention == convention),
            "cannot combine CLEAR reports of different conventions"
        );
        let s = |g: fn(&ClearReport) -> usize| reports.iter().map(|r| g(r)).sum::<usize>();
        let mut c = Counts {
            n_frames: s(|r| r.n_frames),
            tp: s(|r| r.tp),
            matches: s(|r| r.matches),
            fp: s(|r| r.fp),
            fn_: s(|r| r.fn_),
            idsw: s(|r| r.idsw),
            transfers: s(|r| r.transfers),
            ascends: s(|r| r.ascends),
            migrates: s(|r| r.migrates),
            n_gt: s(|r| r.n_gt),
            n_pred: s(|r| r.n_pred),
            n_gt_ids: s(|r| r.n_gt_ids),
            mt: s(|r| r.mt),
            pt: s(|r| r.pt),
            ml: s(|r| r.ml),
            frag: s(|r| r.frag),
            iou_sum: reports.iter().map(|r| r.iou_sum).sum(),
            distance_sum: reports.iter().map(|r| r.distance_sum).sum(),
            per_frame: reports
                .iter()
                .flat_map(|r| r.per_frame.iter().copied())
                .collect(),
        };
        if convention == Convention::PyMotmetrics {
            // py-motmetrics merges MOTP as Σ motp·num_detections over sequences with matches.
            c.distance_sum = reports
                .iter()
                .filter(|r| r.tp > 0)
                .map(|r| r.motp_distance * r.tp as f64)
                .sum();
        }
        finish(c, convention, false)
    }
}

/// Raw CLEAR counts before ratios.
struct Counts {
    n_frames: usize,
    tp: usize,
    matches: usize,
    fp: usize,
    fn_: usize,
    idsw: usize,
    transfers: usize,
    ascends: usize,
    migrates: usize,
    n_gt: usize,
    n_pred: usize,
    n_gt_ids: usize,
    mt: usize,
    pt: usize,
    ml: usize,
    frag: usize,
    iou_sum: f64,
    distance_sum: f64,
    per_frame: Vec<ClearFrame>,
}

fn finish(c: Counts, convention: Convention, trackeval_empty: bool) -> ClearReport {
    let (tp, fp, fn_, idsw) = (c.tp as f64, c.fp as f64, c.fn_ as f64, c.idsw as f64);
    let log_idsw = if c.idsw > 0 { idsw.log10() } else { 0.0 };
    let ids = (c.mt + c.pt + c.ml) as f64;
    let mut r = ClearReport {
        convention,
        n_frames: c.n_frames,
        tp: c.tp,
        matches: c.matches,
        fp: c.fp,
        fn_: c.fn_,
        idsw: c.idsw,
        transfers: c.transfers,
        ascends: c.ascends,
        migrates: c.migrates,
        n_gt: c.n_gt,
        n_pred: c.n_pred,
        n_gt_ids: c.n_gt_ids,
        mt: c.mt,
        pt: c.pt,
        ml: c.ml,
        frag: c.frag,
        iou_sum: c.iou_sum,
        distance_sum: c.distance_sum,
        mota: 0.0,
        moda: 0.0,
        motal: 0.0,
        motp: 0.0,
        motp_distance: 0.0,
        smota: 0.0,
        precision: 0.0,
        recall: 0.0,
        f1: 0.0,
        fp_per_frame: 0.0,
        mtr: 0.0,
        ptr: 0.0,
        mlr: 0.0,
        per_frame: c.per_frame,
    };
    match convention {
        Convention::PyMotmetrics => {
            let n_obj = c.n_gt as f64;
            r.mota = 1.0 - (fn_ + idsw + fp) / n_obj;
            r.moda = 1.0 - (fn_ + fp) / n_obj;
            r.motal = 1.0 - (fn_ + fp + log_idsw) / n_obj;
            r.motp_distance = c.distance_sum / tp;
            r.motp = 1.0 - r.motp_distance;
            r.smota = (c.iou_sum - fp - idsw) / n_obj;
            r.precision = tp / (tp + fp);
            r.recall = tp / n_obj;
            r.f1 = tp / (tp + 0.5 * fn_ + 0.5 * fp);
            r.fp_per_frame = fp / c.n_frames as f64;
            r.mtr = c.mt as f64 / ids;
            r.ptr = c.pt as f64 / ids;
            r.mlr = c.ml as f64 / ids;
        }
        Convention::TrackEval => {
            if trackeval_empty {
                r.mlr = 1.0;
                return r;
            }
            let m1 = |x: f64| x.max(1.0);
            r.mtr = c.mt as f64 / m1(ids);
            r.mlr = c.ml as f64 / m1(ids);
            r.ptr = c.pt as f64 / m1(ids);
            r.recall = tp / m1(tp + fn_);
            r.precision = tp / m1(tp + fp);
            r.moda = (tp - fp) / m1(tp + fn_);
            r.mota = (tp - fp - idsw) / m1(tp + fn_);
            r.motp = c.iou_sum / m1(tp);
            r.motp_distance = 1.0 - r.motp;
            r.smota = (c.iou_sum - fp - idsw) / m1(tp + fn_);
            r.f1 = tp / m1(tp + 0.5 * fn_ + 0.5 * fp);
            r.fp_per_frame = fp / m1(c.n_frames as f64);
            r.motal = (tp - fp - log_idsw) / m1(tp + fn_);
        }
    }
    r
}

/// py-motmetrics `MOTAccumulator.update` per frame, then `metrics.py` summaries.
fn motmetrics_clear(seq: &Prepared, threshold: f64) -> ClearReport {
    let distth = 1.0 - threshold;
    let (n_gt_ids, n_pred_ids) = (seq.gt_ids.len(), seq.pred_ids.len());
    // State of the accumulator, indexed by dense ids.
    let mut m: Vec<Option<usize>> = vec![None; n_gt_ids];
    let mut res_m: Vec<Option<usize>> = vec![None; n_pred_ids];
    let mut last_match = vec![false; n_gt_ids];
    let mut hyp_history = vec![false; n_pred_ids];
    // Per-GT track statistics.
    let mut present = vec![0usize; n_gt_ids];
    let mut tracked = vec![0usize; n_gt_ids];
    let mut seen_tracked = vec![false; n_gt_ids];
    let mut pending_miss = vec![false; n_gt_ids];
    let mut frag = 0usize;
    let mut c = Counts::empty(
        seq.frames.len(),
        seq.n_gt_boxes(),
        seq.n_pred_boxes(),
        n_gt_ids,
    );

    let ious = seq.ious(IouArithmetic::MotmetricsShifted);
    // Column of each predicted id in the current frame (`usize::MAX`: absent).
    let mut column_of = vec![usize::MAX; n_pred_ids];
    let dist_of = |v: f64| {
        let d = 1.0 - v;
        if d > distth { f64::NAN } else { d }
    };
    for (f, iou) in seq.frames.iter().zip(ious) {
        let (no, nh) = (f.gt.len(), f.pred.len());
        let mut o_masked = vec![false; no];
        let mut h_masked = vec![false; nh];
        let mut frame = ClearFrame {
            frame: f.frame,
            tp: 0,
            fp: 0,
            fn_: 0,
            idsw: 0,
        };
        if no * nh > 0 {
            for (j, &h) in f.pred_idx.iter().enumerate() {
                column_of[h] = j;
            }
            // Cells left out of the sparse matrix have IoU 0, distance 1 > distth: forbidden.
            // 1. Re-establish previous correspondences of any age.
            for (i, &o) in f.gt_idx.iter().enumerate() {
                let Some(hprev) = m[o] else { continue };
                let j = column_of[hprev];
                if j == usize::MAX || h_masked[j] {
                    continue;
                }
                let v = iou.get(i, j);
                let d = dist_of(v);
                if d.is_finite() {
                    o_masked[i] = true;
                    h_masked[j] = true;
                    last_match[o] = true;
                    hyp_history[hprev] = true;
                    frame.tp += 1;
                    c.matches += 1;
                    c.distance_sum += d;
                    c.iou_sum += v;
                }
            }
            // 2. Assign the rest, forbidden pairs handled as py-motmetrics' scipy solver does.
            let allowed: Vec<(usize, usize, f64)> = iou
                .entries()
                .filter(|&(i, j, _)| !o_masked[i] && !h_masked[j])
                .filter_map(|(i, j, v)| {
                    let d = dist_of(v);
                    d.is_finite().then_some((i, j, d))
                })
                .collect();
            let cost = SparseCost {
                n_rows: no,
                n_cols: nh,
                entries: &allowed,
                dense_cells: seq.dense_cells,
            };
            for (i, j) in finite_entry_pairs(cost) {
                let (o, h) = (f.gt_idx[i], f.pred_idx[j]);
                let is_switch = m[o].is_some_and(|prev| prev != h);
                if is_switch && !hyp_history[h] {
                    c.ascends += 1;
                }
                if res_m[h].is_some_and(|prev| prev != o) {
                    if !last_match[o] {
                        c.migrates += 1;
                    }
                    c.transfers += 1;
                }
                hyp_history[h] = true;
                last_match[o] = true;
                if is_switch {
                    frame.idsw += 1;
                } else {
                    c.matches += 1;
                }
                frame.tp += 1;
                let v = iou.get(i, j);
                c.distance_sum += dist_of(v);
                c.iou_sum += v;
                o_masked[i] = true;
                h_masked[j] = true;
                m[o] = Some(h);
                res_m[h] = Some(o);
            }
            for &h in &f.pred_idx {
                column_of[h] = usize::MAX;
            }
        }
        frame.fn_ = o_masked.iter().filter(|&&x| !x).count();
        frame.fp = h_masked.iter().filter(|&&x| !x).count();
        for (i, &o) in f.gt_idx.iter().enumerate() {
            present[o] += 1;
            if o_masked[i] {
                tracked[o] += 1;
                if pending_miss[o] {
                    frag += 1;
                    pending_miss[o] = false;
                }
                seen_tracked[o] = true;
            } else if seen_tracked[o] {
                pending_miss[o] = true;
            }
        }
        c.add_frame(frame);
    }
    for o in 0..n_gt_ids {
        let ratio = tracked[o] as f64 / present[o] as f64;
        if ratio >= 0.8 {
            c.mt += 1;
        } else if ratio >= 0.2 {
            c.pt += 1;
        } else {
            c.ml += 1;
        }
    }
    c.frag = frag;
    finish(c, Convention::PyMotmetrics, false)
}

/// TrackEval `CLEAR.eval_sequence`.
fn trackeval_clear(seq: &Prepared, threshold: f64) -> ClearReport {
    let n_gt_ids = seq.gt_ids.len();
    let (n_gt, n_pred) = (seq.n_gt_boxes(), seq.n_pred_boxes());
    let mut c = Counts::empty(seq.frames.len(), n_gt, n_pred, n_gt_ids);
    if n_pred == 0 || n_gt == 0 {
        // TrackEval returns early: only FN/FP and ML are filled in.
        c.n_frames = 0;
        for f in &seq.frames {
            c.add_frame(ClearFrame {
                frame: f.frame,
                tp: 0,
                fp: f.pred.len(),
                fn_: f.gt.len(),
                idsw: 0,
            });
        }
        c.ml = n_gt_ids;
        return finish(c, Convention::TrackEval, true);
    }
    let mut gt_id_count = vec![0usize; n_gt_ids];
    let mut gt_matched_count = vec![0usize; n_gt_ids];
    let mut gt_frag_count = vec![0usize; n_gt_ids];
    let mut prev_tracker_id: Vec<Option<usize>> = vec![None; n_gt_ids];
    let mut prev_timestep_tracker_id: Vec<Option<usize>> = vec![None; n_gt_ids];
    let sims = seq.ious(IouArithmetic::Corners);
    // Column of each tracker id in the current frame (`usize::MAX`: absent).
    let mut column_of = vec![usize::MAX; seq.pred_ids.len()];
    // GT ids matched in the last frame with boxes on both sides.
    let mut tracked_last: Vec<usize> = Vec::new();
    // Cells left out of the sparse matrix have similarity 0, below `threshold − ε` (and so
    // score −0) unless the threshold is at most ε; then a continuing pair scores −1000 even
    // at zero overlap, and is listed explicitly below.
    let zero_passes = 0.0 >= threshold - EPS;
    for (f, sim) in seq.frames.iter().zip(sims) {
        let (ng, nt) = (f.gt.len(), f.pred.len());
        let mut frame = ClearFrame {
            frame: f.frame,
            tp: 0,
            fp: 0,
            fn_: 0,
            idsw: 0,
        };
        if ng == 0 || nt == 0 {
            frame.fp = nt;
            frame.fn_ = ng;
            for &g in &f.gt_idx {
                gt_id_count[g] += 1;
            }
            c.add_frame(frame);
            continue;
        }
        for (j, &t) in f.pred_idx.iter().enumerate() {
            column_of[t] = j;
        }
        // Negated TrackEval score: 1000·[continues the previous timestep] + similarity, 0 for
        // pairs below the threshold.
        let mut scores: Vec<(usize, usize, f64)> = Vec::with_capacity(sim.nnz());
        for (i, &g) in f.gt_idx.iter().enumerate() {
            let prev = prev_timestep_tracker_id[g];
            let row_start = scores.len();
            scores.extend(
                sim.row(i)
                    .filter(|&(_, s)| s >= threshold - EPS)
                    .map(|(j, s)| {
                        let cont = prev == Some(f.pred_idx[j]);
                        (i, j, -(1000.0 * f64::from(u8::from(cont)) + s))
                    }),
            );
            if let Some(t) = prev.filter(|_| zero_passes) {
                let j = column_of[t];
                if j != usize::MAX && sim.get(i, j) == 0.0 {
                    scores.push((i, j, -(1000.0 + 0.0)));
                    scores[row_start..].sort_unstable_by_key(|e| e.1);
                }
            }
        }
        let score_of = |i: usize, j: usize| {
            let k = scores.partition_point(|e| (e.0, e.1) < (i, j));
            scores
                .get(k)
                .filter(|e| (e.0, e.1) == (i, j))
                .map_or(-0.0, |e| e.2)
        };
        let cost = SparseCost {
            n_rows: ng,
            n_cols: nt,
            entries: &scores,
            dense_cells: seq.dense_cells,
        };
        let matched: Vec<(usize, usize)> = negative_entry_pairs(cost)
            .into_iter()
            .filter(|&(i, j)| -score_of(i, j) > EPS)
            .collect();
        for &(i, j) in &matched {
            let (g, t) = (f.gt_idx[i], f.pred_idx[j]);
            if prev_tracker_id[g].is_some_and(|p| p != t) {
                frame.idsw += 1;
            }
        }
        for &g in &f.gt_idx {
            gt_id_count[g] += 1;
        }
        // Each GT id appears once in a frame, so reading before clearing is TrackEval's
        // "not tracked in the previous timestep" mask.
        let not_previously_tracked: Vec<bool> = matched
            .iter()
            .map(|&(i, _)| prev_timestep_tracker_id[f.gt_idx[i]].is_none())
            .collect();
        for g in tracked_last.drain(..) {
            prev_timestep_tracker_id[g] = None;
        }
        for (&(i, j), &fresh) in matched.iter().zip(&not_previously_tracked) {
            let (g, t) = (f.gt_idx[i], f.pred_idx[j]);
            gt_matched_count[g] += 1;
            prev_tracker_id[g] = Some(t);
            prev_timestep_tracker_id[g] = Some(t);
            tracked_last.push(g);
            if fresh {
                gt_frag_count[g] += 1;
            }
            let v = sim.get(i, j);
            c.iou_sum += v;
            c.distance_sum += 1.0 - v;
        }
        for &t in &f.pred_idx {
            column_of[t] = usize::MAX;
        }
        frame.tp = matched.len();
        frame.fn_ = ng - matched.len();
        frame.fp = nt - matched.len();
        c.matches += matched.len() - frame.idsw;
        c.add_frame(frame);
    }
    for g in 0..n_gt_ids {
        if gt_id_count[g] > 0 {
            let ratio = gt_matched_count[g] as f64 / gt_id_count[g] as f64;
            if ratio > 0.8 {
                c.mt += 1;
            } else if ratio >= 0.2 {
                c.pt += 1;
            }
        }
    }
    c.ml = n_gt_ids - c.mt - c.pt;
    c.frag = gt_frag_count
        .iter()
        .filter(|&&x| x > 0)
        .map(|&x| x - 1)
        .sum();
    finish(c, Convention::TrackEval, false)
}

impl Counts {
    fn empty(n_frames: usize, n_gt: usize, n_pred: usize, n_gt_ids: usize) -> Self {
        Self {
            n_frames,
            tp: 0,
            matches: 0,
            fp: 0,
            fn_: 0,
            idsw: 0,
            transfers: 0,
            ascends: 0,
            migrates: 0,
            n_gt,
            n_pred,
            n_gt_ids,
            mt: 0,
            pt: 0,
            ml: 0,
            frag: 0,
            iou_sum: 0.0,
            distance_sum: 0.0,
            per_frame: Vec::with_capacity(n_frames),
        }
    }

    fn add_frame(&mut self, f: ClearFrame) {
        self.tp += f.tp;
        self.fp += f.fp;
        self.fn_ += f.fn_;
        self.idsw += f.idsw;
        self.per_frame.push(f);
    }
}
