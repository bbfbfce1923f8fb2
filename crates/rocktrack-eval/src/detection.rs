//! Average precision of scored detections: precision–recall curves, COCO's 101-point
//! interpolated AP and recall at a number of detections per image (Lin et al. 2014, "Microsoft
//! COCO: Common Objects in Context", ECCV), reproducing pycocotools' `COCOeval` (`bbox`) for one
//! category, no crowd regions and the area range `all`.
//!
//! Images are frames: ground truth and predictions are aligned on the sorted union of their frame
//! numbers (entries with the same number are concatenated), as in the rest of this crate; a frame
//! with ground truth and no prediction counts its boxes as missed. Track ids play no part.
//!
//! For each frame, detections are stably sorted by score, highest first (pycocotools'
//! `argsort(-scores, kind='mergesort')`), and cut to [`ApParams::max_dets`]. At each IoU threshold
//! `t` every kept detection, in that order, takes the not yet matched ground-truth box of highest
//! IoU among those with `IoU ≥ min(t, 1 − 1e-10)` (on equal IoU the later box in input order, as
//! pycocotools' scan does). The kept detections of all frames, concatenated in frame order, are
//! stably sorted by score again; cumulative true and false positives give recall `tp / n_gt` and
//! precision `tp / (tp + fp + 2⁻⁵²)` (pycocotools adds `np.spacing(1)`), precision is made
//! non-increasing from the right and sampled at the recalls `0, 0.01, …, 1` (`i · 0.01` as
//! `np.linspace` computes them) at the first point whose recall reaches each (0 beyond the recall
//! reached); AP is the mean of the 101 samples, summed in numpy's pairwise order. IoU is
//! pycocotools' `bbIou` operation for operation (areas `width · height`, union `area_det +
//! area_gt − intersection`), so pairs exactly on a threshold decide as pycocotools does.
//!
//! Differences from pycocotools, all outside its single-category `all` evaluation: no crowd or
//! ignore flags, and no area range (pycocotools' `all` ignores boxes larger than 10¹⁰ px²).
//! Scores may be any finite number (only their order matters). A perfect detector scores
//! `1 − 2⁻⁵²`-ish rather than exactly 1, as in pycocotools, because of its precision guard; the
//! raw curve ([`ApAtIou::curve`]) has no guard.

use std::cmp::Ordering;
use std::collections::BTreeMap;

use rayon::prelude::*;
use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox};
use serde::{Deserialize, Serialize};

use crate::{EvalError, SequenceInput};

/// Number of recall thresholds of COCO's interpolated precision (`0, 0.01, …, 1`).
pub const N_RECALL_THRESHOLDS: usize = 101;

/// Options of [`evaluate_detections`]; `serde` rejects unknown keys.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ApParams {
    /// IoU thresholds in `(0, 1]`, one [`ApAtIou`] each, in this order (default `[0.2, 0.5]`:
    /// the paper's detection threshold and COCO's AP50).
    pub iou_thresholds: Vec<f64>,
    /// Detections kept per frame, highest scores first (default 100, COCO's `maxDets` for AP).
    pub max_dets: usize,
    /// Numbers of detections per frame, each in `1..=max_dets`, at which recall is also reported
    /// (default `[10]`, COCO's AR@10).
    pub recall_at: Vec<usize>,
}

impl Default for ApParams {
    fn default() -> Self {
        Self {
            iou_thresholds: vec![0.2, 0.5],
            max_dets: 100,
            recall_at: vec![10],
        }
    }
}

impl ApParams {
    /// Checks the options.
    ///
    /// # Errors
    /// [`EvalError::NoApIouThreshold`] for an empty threshold list,
    /// [`EvalError::InvalidApIouThreshold`] for a threshold outside `(0, 1]` or not finite,
    /// [`EvalError::InvalidMaxDets`] for `max_dets = 0`, [`EvalError::InvalidRecallAt`] for a
    /// `recall_at` entry outside `1..=max_dets`.
    pub fn validate(&self) -> Result<(), EvalError> {
        if self.iou_thresholds.is_empty() {
            return Err(EvalError::NoApIouThreshold);
        }
        if let Some(&value) = self
            .iou_thresholds
            .iter()
            .find(|&&t| !(t.is_finite() && t > 0.0 && t <= 1.0))
        {
            return Err(EvalError::InvalidApIouThreshold { value });
        }
        if self.max_dets == 0 {
            return Err(EvalError::InvalidMaxDets {
                value: self.max_dets,
            });
        }
        if let Some(&value) = self
            .recall_at
            .iter()
            .find(|&&k| k == 0 || k > self.max_dets)
        {
            return Err(EvalError::InvalidRecallAt {
                value,
                max_dets: self.max_dets,
            });
        }
        Ok(())
    }
}

/// One point of a raw precision–recall curve: the state after the detections down to `score`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PrPoint {
    /// Score of this detection.
    pub score: f64,
    /// `tp / (tp + fp)` over the detections so far (no guard term).
    pub precision: f64,
    /// `tp / n_gt` over the detections so far (0 when there is no ground truth).
    pub recall: f64,
}

/// Average precision and its ingredients at one IoU threshold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ApAtIou {
    /// The IoU threshold.
    pub iou: f64,
    /// COCO AP: mean of [`Self::precision`]; `None` when there is no ground-truth box
    /// (pycocotools' −1).
    pub ap: Option<f64>,
    /// Ground-truth boxes.
    pub n_gt: usize,
    /// Detections evaluated: at most `max_dets` per frame (the length of [`Self::curve`]).
    pub n_pred: usize,
    /// True positives among them.
    pub n_tp: usize,
    /// Recall at `max_dets` detections per frame, `n_tp / n_gt` (0 without ground truth).
    pub recall: f64,
    /// The 101 interpolated precisions at recall `0, 0.01, …, 1` (all 0 without ground truth).
    pub precision: Vec<f64>,
    /// Raw curve: one point per evaluated detection, in score order (ties in frame order, then
    /// input order).
    pub curve: Vec<PrPoint>,
    /// `(k, recall with at most k detections per frame)` for each [`ApParams::recall_at`].
    pub recall_at: Vec<(usize, f64)>,
}

/// AP at each threshold of [`ApParams::iou_thresholds`], in that order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ApReport {
    /// One entry per IoU threshold.
    pub per_iou: Vec<ApAtIou>,
}

impl ApReport {
    /// The entry of IoU threshold `iou` (equal within 1e-12), if it was evaluated.
    pub fn at(&self, iou: f64) -> Option<&ApAtIou> {
        self.per_iou.iter().find(|a| (a.iou - iou).abs() <= 1e-12)
    }

    /// AP at threshold `iou`; `None` if it was not evaluated or there is no ground truth.
    pub fn ap_at(&self, iou: f64) -> Option<f64> {
        self.at(iou).and_then(|a| a.ap)
    }

    /// Recall with at most `k` detections per frame at threshold `iou`; `None` unless both
    /// were evaluated (`k` in [`ApParams::recall_at`]; [`ApAtIou::recall`] is the recall at
    /// `max_dets`) and there is ground truth.
    pub fn recall_at(&self, iou: f64, k: usize) -> Option<f64> {
        let a = self.at(iou)?;
        if a.n_gt == 0 {
            return None;
        }
        a.recall_at
            .iter()
            .find(|&&(kk, _)| kk == k)
            .map(|&(_, r)| r)
    }
}

/// The recall thresholds `0, 0.01, …, 1` exactly as `np.linspace(0, 1, 101)` computes them
/// (`i · 0.01`, the last set to 1).
pub fn recall_thresholds() -> [f64; N_RECALL_THRESHOLDS] {
    let mut r = [0.0; N_RECALL_THRESHOLDS];
    for (i, v) in r.iter_mut().enumerate() {
        *v = i as f64 * 0.01;
    }
    r[N_RECALL_THRESHOLDS - 1] = 1.0;
    r
}

/// IoU of a detection and a ground-truth box as pycocotools' `bbIou` computes it (areas
/// `width · height`; union `area(det) + area(gt) − intersection`); 0 for disjoint or touching
/// boxes. Differs from [`BBox::iou`] in the last bits only.
pub fn coco_box_iou(det: &BBox, gt: &BBox) -> f64 {
    let da = det.width * det.height;
    let ga = gt.width * gt.height;
    let w = (det.width + det.x).min(gt.width + gt.x) - det.x.max(gt.x);
    if w.is_nan() || w <= 0.0 {
        return 0.0;
    }
    let h = (det.height + det.y).min(gt.height + gt.y) - det.y.max(gt.y);
    if h.is_nan() || h <= 0.0 {
        return 0.0;
    }
    let i = w * h;
    i / (da + ga - i)
}

/// Evaluates scored detections against ground truth at every IoU threshold of `params`
/// (pycocotools `COCOeval` semantics; see the module documentation). Prediction confidences are
/// the scores; ground-truth confidences and all ids are ignored.
///
/// # Errors
/// An invalid `params` (see [`ApParams::validate`]), or [`EvalError::InvalidConfidence`] when a
/// prediction's confidence is not finite.
pub fn evaluate_detections(
    gt: &[FrameLabels],
    pred: &[FrameLabels],
    params: &ApParams,
) -> Result<ApReport, EvalError> {
    params.validate()?;
    Ok(evaluate_aligned(&align(gt, pred)?, params))
}

/// [`evaluate_detections`] over several sequences pooled: every frame of every sequence is one
/// image, in sequence order then frame order (as COCO pools the images of a data set). Names
/// are not used.
///
/// # Errors
/// As [`evaluate_detections`], for any sequence.
pub fn evaluate_detection_sequences(
    sequences: &[SequenceInput<'_>],
    params: &ApParams,
) -> Result<ApReport, EvalError> {
    params.validate()?;
    let mut frames = Vec::new();
    for s in sequences {
        frames.extend(align(s.gt, s.pred)?);
    }
    Ok(evaluate_aligned(&frames, params))
}

/// The evaluation proper, on validated parameters and aligned frames (cannot fail).
fn evaluate_aligned(frames: &[AlignedFrame], params: &ApParams) -> ApReport {
    let thresholds: Vec<f64> = params
        .iou_thresholds
        .iter()
        .map(|&t| t.min(1.0 - 1e-10))
        .collect();
    let matched: Vec<FrameMatches> = frames
        .par_iter()
        .map(|(g, p)| match_frame(g, p, params.max_dets, &thresholds))
        .collect();
    let n_gt: usize = matched.iter().map(|m| m.n_gt).sum();
    // Every kept detection as (frame index, rank in its frame), in frame then rank order, then
    // stably sorted by score, highest first.
    let mut order: Vec<(usize, usize)> = matched
        .iter()
        .enumerate()
        .flat_map(|(f, m)| (0..m.scores.len()).map(move |r| (f, r)))
        .collect();
    order.sort_by(|&(fa, ra), &(fb, rb)| {
        // Invariant: scores are finite (checked in `align`), so `partial_cmp` is total.
        matched[fb].scores[rb]
            .partial_cmp(&matched[fa].scores[ra])
            .unwrap_or(Ordering::Equal)
    });
    let per_iou = params
        .iou_thresholds
        .iter()
        .enumerate()
        .map(|(t, &iou)| accumulate(iou, t, n_gt, &matched, &order, params))
        .collect();
    ApReport { per_iou }
}

/// Ground truth and predictions of each frame of the sorted union, in input order.
type AlignedFrame = (Vec<LabelledBox>, Vec<LabelledBox>);

fn align(gt: &[FrameLabels], pred: &[FrameLabels]) -> Result<Vec<AlignedFrame>, EvalError> {
    let mut by_frame: BTreeMap<FrameNumber, AlignedFrame> = BTreeMap::new();
    for f in gt {
        by_frame
            .entry(f.frame)
            .or_default()
            .0
            .extend_from_slice(&f.boxes);
    }
    for f in pred {
        let entry = &mut by_frame.entry(f.frame).or_default().1;
        for b in &f.boxes {
            if !b.confidence.is_finite() {
                return Err(EvalError::InvalidConfidence {
                    frame: f.frame,
                    index: entry.len(),
                    value: b.confidence,
                });
            }
            entry.push(*b);
        }
    }
    Ok(by_frame.into_values().collect())
}

/// One frame after matching: its kept detections in score order and, per threshold, which are
/// true positives.
struct FrameMatches {
    n_gt: usize,
    scores: Vec<f64>,
    /// `tp[t][r]`: the detection of rank `r` matched a ground-truth box at threshold `t`.
    tp: Vec<Vec<bool>>,
}

fn match_frame(
    gt: &[LabelledBox],
    pred: &[LabelledBox],
    max_dets: usize,
    thresholds: &[f64],
) -> FrameMatches {
    let mut dets: Vec<&LabelledBox> = pred.iter().collect();
    // Invariant: confidences are finite (checked in `align`). `sort_by` is stable.
    dets.sort_by(|a, b| {
        b.confidence
            .partial_cmp(&a.confidence)
            .unwrap_or(Ordering::Equal)
    });
    dets.truncate(max_dets);
    let ious: Vec<Vec<f64>> = dets
        .iter()
        .map(|d| gt.iter().map(|g| coco_box_iou(&d.bbox, &g.bbox)).collect())
        .collect();
    let tp = thresholds
        .iter()
        .map(|&thr| {
            let mut taken = vec![false; gt.len()];
            ious.iter()
                .map(|row| {
                    let mut best = thr;
                    let mut m = None;
                    for (g, &iou) in row.iter().enumerate() {
                        if taken[g] || iou < best {
                            continue;
                        }
                        best = iou;
                        m = Some(g);
                    }
                    if let Some(g) = m {
                        taken[g] = true;
                    }
                    m.is_some()
                })
                .collect()
        })
        .collect();
    FrameMatches {
        n_gt: gt.len(),
        scores: dets.iter().map(|d| d.confidence).collect(),
        tp,
    }
}

fn accumulate(
    iou: f64,
    t: usize,
    n_gt: usize,
    matched: &[FrameMatches],
    order: &[(usize, usize)],
    params: &ApParams,
) -> ApAtIou {
    let npig = n_gt as f64;
    let mut curve = Vec::with_capacity(order.len());
    let mut rc = Vec::with_capacity(order.len());
    let mut pr = Vec::with_capacity(order.len());
    let (mut tp, mut fp) = (0usize, 0usize);
    for &(f, r) in order {
        if matched[f].tp[t][r] {
            tp += 1;
        } else {
            fp += 1;
        }
        let (tpf, fpf) = (tp as f64, fp as f64);
        let recall = if n_gt == 0 { 0.0 } else { tpf / npig };
        rc.push(recall);
        pr.push(tpf / (fpf + tpf + f64::EPSILON));
        curve.push(PrPoint {
            score: matched[f].scores[r],
            precision: tpf / (tpf + fpf),
            recall,
        });
    }
    for i in (1..pr.len()).rev() {
        if pr[i] > pr[i - 1] {
            pr[i - 1] = pr[i];
        }
    }
    let mut precision = vec![0.0; N_RECALL_THRESHOLDS];
    if n_gt > 0 {
        for (q, thr) in precision.iter_mut().zip(recall_thresholds()) {
            match pr.get(rc.partition_point(|&r| r < thr)) {
                Some(&p) => *q = p,
                None => break,
            }
        }
    }
    let ap = (n_gt > 0).then(|| numpy_pairwise_sum(&precision) / N_RECALL_THRESHOLDS as f64);
    let recall_of = |n: usize| if n_gt == 0 { 0.0 } else { n as f64 / npig };
    let recall_at = params
        .recall_at
        .iter()
        .map(|&k| {
            let hits: usize = matched
                .iter()
                .map(|m| m.tp[t].iter().take(k).filter(|&&x| x).count())
                .sum();
            (k, recall_of(hits))
        })
        .collect();
    ApAtIou {
        iou,
        ap,
        n_gt,
        n_pred: order.len(),
        n_tp: tp,
        recall: recall_of(tp),
        precision,
        curve,
        recall_at,
    }
}

/// `np.add.reduce` of a contiguous float64 array: numpy's pairwise summation (eight
/// accumulators up to 128 values, halves beyond).
fn numpy_pairwise_sum(a: &[f64]) -> f64 {
    let n = a.len();
    if n < 8 {
        a.iter().fold(0.0, |s, &x| s + x)
    } else if n <= 128 {
        let mut r = [0.0; 8];
        r.copy_from_slice(&a[..8]);
        let full = n - n % 8;
        for chunk in a[8..full].chunks_exact(8) {
            for (acc, &x) in r.iter_mut().zip(chunk) {
                *acc += x;
            }
        }
        let mut res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for &x in &a[full..] {
            res += x;
        }
        res
    } else {
        let mut n2 = n / 2;
        n2 -= n2 % 8;
        numpy_pairwise_sum(&a[..n2]) + numpy_pairwise_sum(&a[n2..])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rocktrack_core::TrackId;

    fn lb(x: f64, y: f64, w: f64, h: f64, conf: f64) -> LabelledBox {
        LabelledBox {
            id: TrackId(0),
            bbox: BBox::new(x, y, w, h).unwrap(),
            confidence: conf,
        }
    }

    fn frame(n: u32, boxes: Vec<LabelledBox>) -> FrameLabels {
        FrameLabels {
            frame: FrameNumber::new(n).unwrap(),
            boxes,
        }
    }

    #[test]
    fn pairwise_sum_groups_as_numpy() {
        // 1e16 followed by ten ones: a sequential sum loses every one (1e16 + 1 rounds back
        // to 1e16), numpy's eight accumulators keep 8 of them (np.add.reduce gives 1e16 + 8).
        let mut a = vec![1.0; 11];
        a[0] = 1e16;
        assert_eq!(numpy_pairwise_sum(&a) - 1e16, 8.0);
        assert_eq!(a.iter().fold(0.0, |s, &x| s + x) - 1e16, 0.0);
        assert_eq!(numpy_pairwise_sum(&[0.5; 300]), 150.0);
        assert_eq!(numpy_pairwise_sum(&[1.0, 2.0, 3.0]), 6.0);
    }

    #[test]
    fn recall_thresholds_are_linspace_values() {
        let r = recall_thresholds();
        assert_eq!(r[0], 0.0);
        assert_eq!(r[3], 0.03);
        assert_eq!(r[41], 0.41000000000000003);
        assert_eq!(r[35], 0.35000000000000003);
        assert_eq!(r[100], 1.0);
    }

    #[test]
    fn coco_iou_uses_size_areas() {
        let g = BBox::new(0.0, 0.0, 10.0, 10.0).unwrap();
        assert_eq!(
            coco_box_iou(&BBox::new(0.0, 0.0, 10.0, 5.0).unwrap(), &g),
            0.5
        );
        assert_eq!(
            coco_box_iou(&BBox::new(10.0, 0.0, 5.0, 5.0).unwrap(), &g),
            0.0
        );
        let e = BBox::new(3.0, 3.0, 0.0, 0.0).unwrap();
        assert_eq!(coco_box_iou(&e, &e), 0.0);
    }

    #[test]
    fn hand_computed_curve_and_ap() {
        // GT: two boxes in frame 1, one in frame 2. Detections by score: TP(0.9), FP(0.8),
        // TP(0.7); frame 2's GT is missed. Recall 1/3, 1/3, 2/3; precision 1, 1/2, 2/3.
        let gt = vec![
            frame(
                1,
                vec![
                    lb(0.0, 0.0, 10.0, 10.0, 1.0),
                    lb(50.0, 0.0, 10.0, 10.0, 1.0),
                ],
            ),
            frame(2, vec![lb(0.0, 0.0, 10.0, 10.0, 1.0)]),
        ];
        let pred = vec![frame(
            1,
            vec![
                lb(50.0, 0.0, 10.0, 10.0, 0.7),
                lb(0.0, 0.0, 10.0, 10.0, 0.9),
                lb(100.0, 0.0, 10.0, 10.0, 0.8),
            ],
        )];
        let r = evaluate_detections(&gt, &pred, &ApParams::default()).unwrap();
        let a = &r.per_iou[0];
        assert_eq!((a.n_gt, a.n_pred, a.n_tp), (3, 3, 2));
        let pts: Vec<(f64, f64, f64)> = a
            .curve
            .iter()
            .map(|p| (p.score, p.precision, p.recall))
            .collect();
        assert_eq!(
            pts,
            vec![
                (0.9, 1.0, 1.0 / 3.0),
                (0.8, 0.5, 1.0 / 3.0),
                (0.7, 2.0 / 3.0, 2.0 / 3.0)
            ]
        );
        // Interpolated: recall ≤ 1/3 → 1 (34 samples: 0..=0.33), ≤ 2/3 → 2/3 (33 samples:
        // 0.34..=0.66), beyond → 0. AP = (34 + 33·2/3)/101.
        let p = &a.precision;
        assert_eq!(p[33], 1.0 / (1.0 + f64::EPSILON));
        assert_eq!(p[34], 2.0 / (3.0 + f64::EPSILON));
        assert_eq!(p[66], p[34]);
        assert_eq!(p[67], 0.0);
        assert!((a.ap.unwrap() - (34.0 + 22.0) / 101.0).abs() < 1e-12);
        assert_eq!(r.recall_at(0.2, 10), Some(2.0 / 3.0));
        assert_eq!(r.ap_at(0.5), r.per_iou[1].ap);
        assert_eq!(r.ap_at(0.3), None);
    }

    #[test]
    fn ties_in_iou_go_to_the_later_gt_box() {
        // Two GT boxes overlap the detection equally; pycocotools takes the later one, so the
        // second detection (exactly on the first GT) still finds a partner.
        let gt = vec![frame(
            1,
            vec![
                lb(0.0, 0.0, 10.0, 10.0, 1.0),
                lb(10.0, 0.0, 10.0, 10.0, 1.0),
            ],
        )];
        let pred = vec![frame(
            1,
            vec![lb(5.0, 0.0, 10.0, 10.0, 0.9), lb(0.0, 0.0, 10.0, 10.0, 0.8)],
        )];
        let params = ApParams {
            iou_thresholds: vec![1.0 / 3.0],
            ..ApParams::default()
        };
        let r = evaluate_detections(&gt, &pred, &params).unwrap();
        assert_eq!(r.per_iou[0].n_tp, 2);
    }

    #[test]
    fn bad_params_and_scores_are_rejected() {
        let bad = |p: ApParams| evaluate_detections(&[], &[], &p).unwrap_err();
        let with_t = |t: Vec<f64>| ApParams {
            iou_thresholds: t,
            ..ApParams::default()
        };
        assert_eq!(bad(with_t(vec![])), EvalError::NoApIouThreshold);
        for v in [0.0, -0.1, 1.5, f64::NAN] {
            let e = bad(with_t(vec![0.5, v]));
            assert!(
                matches!(e, EvalError::InvalidApIouThreshold { value } if value.to_bits() == v.to_bits())
            );
        }
        let e = bad(ApParams {
            max_dets: 0,
            recall_at: vec![],
            ..ApParams::default()
        });
        assert_eq!(e, EvalError::InvalidMaxDets { value: 0 });
        let e = bad(ApParams {
            max_dets: 5,
            ..ApParams::default()
        });
        assert_eq!(
            e,
            EvalError::InvalidRecallAt {
                value: 10,
                max_dets: 5
            }
        );
        assert_eq!(
            e.to_string(),
            "recall_at entries must be between 1 and max_dets = 5, got 10"
        );
        let pred = vec![frame(
            3,
            vec![
                lb(0.0, 0.0, 1.0, 1.0, 0.5),
                lb(0.0, 0.0, 1.0, 1.0, f64::INFINITY),
            ],
        )];
        let e = evaluate_detections(&[], &pred, &ApParams::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "predictions frame 3 box 1 has confidence inf, which is not a finite number"
        );
        assert!(evaluate_detections(&[], &[], &with_t(vec![1.0])).is_ok());
    }

    #[test]
    fn pooled_sequences_are_distinct_images() {
        // The same frame number in two sequences is two images: the second sequence's
        // detection cannot match the first sequence's GT.
        let gt_a = vec![frame(1, vec![lb(0.0, 0.0, 10.0, 10.0, 1.0)])];
        let pred_b = vec![frame(1, vec![lb(0.0, 0.0, 10.0, 10.0, 0.9)])];
        let seqs = [
            SequenceInput {
                name: "a",
                gt: &gt_a,
                pred: &[],
            },
            SequenceInput {
                name: "b",
                gt: &[],
                pred: &pred_b,
            },
        ];
        let pooled = evaluate_detection_sequences(&seqs, &ApParams::default()).unwrap();
        assert_eq!(
            (pooled.per_iou[0].n_tp, pooled.per_iou[0].ap),
            (0, Some(0.0))
        );
        let merged = evaluate_detections(&gt_a, &pred_b, &ApParams::default()).unwrap();
        assert_eq!(merged.per_iou[0].n_tp, 1);
        let one = [SequenceInput {
            name: "m",
            gt: &gt_a,
            pred: &pred_b,
        }];
        assert_eq!(
            evaluate_detection_sequences(&one, &ApParams::default()).unwrap(),
            merged
        );
    }

    #[test]
    fn no_ground_truth_gives_no_ap_and_no_nan() {
        let pred = vec![frame(1, vec![lb(0.0, 0.0, 1.0, 1.0, 0.5)])];
        let r = evaluate_detections(&[], &pred, &ApParams::default()).unwrap();
        for a in &r.per_iou {
            assert_eq!((a.ap, a.n_gt, a.n_pred, a.n_tp), (None, 0, 1, 0));
            assert_eq!(a.recall, 0.0);
            assert!(a.precision.iter().all(|&p| p == 0.0));
            assert_eq!(a.curve[0].precision, 0.0);
            assert_eq!(a.recall_at, vec![(10, 0.0)]);
        }
        assert_eq!(r.recall_at(0.2, 10), None);
    }
}
