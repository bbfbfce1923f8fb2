//! Scores of one experiment from the evaluation crate's reports.

use rocktrack_core::FrameLabels;
use rocktrack_eval::{EvalConfig, EvalError};

use crate::experiment::Scores;

/// Evaluates `pred` against `gt` and collects the table columns. `is_sequence` adds the
/// tracking metrics (CLEAR MOTA, IDF1, HOTA, at `config.clear_threshold`); for stills the
/// aggregate recall at IoU 0.5 is added instead.
///
/// # Errors
/// Invalid evaluation options or inputs.
pub fn score(
    gt: &[FrameLabels],
    pred: &[FrameLabels],
    config: &EvalConfig,
    is_sequence: bool,
) -> Result<Scores, EvalError> {
    let report = rocktrack_eval::evaluate(gt, pred, config)?;
    let p = &report.paper;
    let mut s = Scores {
        n_moda: Some(p.n_moda),
        mota: Some(p.mota),
        avg_tp: Some(p.avg_tp_per_frame),
        avg_fp: Some(p.avg_fp_per_frame),
        avg_fn: Some(p.avg_fn_per_frame),
        avg_objs: Some(p.avg_objs_per_frame),
        miss_rate: Some(p.miss_rate_per_frame),
        tpr: Some(p.tpr_per_frame),
        tpr_aggregate: Some(p.tpr),
        ..Scores::default()
    };
    if is_sequence {
        s.clear_mota = Some(report.clear.mota);
        s.idf1 = Some(report.identity.idf1);
        s.hota = Some(report.hota.hota);
    } else {
        // Stills carry no identities: MOTA's switch term would compare unrelated images.
        s.mota = None;
        let strict = EvalConfig {
            iou_threshold: 0.5,
            ..*config
        };
        s.recall_05 = Some(rocktrack_eval::evaluate(gt, pred, &strict)?.paper.tpr);
    }
    Ok(s)
}
