//! Evaluation entry points, report types and the plain-text table of the paper's Tables 1–2.

use std::fmt::Write as _;

use rocktrack_core::FrameLabels;
use serde::{Deserialize, Serialize};

use crate::clear::{ClearReport, clear_metrics};
use crate::hota::{HotaReport, hota_metrics};
use crate::identity::{IdentityReport, identity_metrics};
use crate::paper::{PaperReport, paper_metrics};
use crate::sequence::Prepared;
use crate::{Convention, EvalConfig, EvalError};

/// Every metric family of one sequence (or of combined sequences).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SequenceReport {
    /// Sequence name (`"COMBINED"` for the combination).
    pub name: String,
    /// Distinct GT ids (summed over sequences when combined).
    pub n_gt_ids: usize,
    /// Distinct predicted ids (summed over sequences when combined).
    pub n_pred_ids: usize,
    /// The paper's N-MODA, MOTA and table columns (§3.1–§3.3).
    pub paper: PaperReport,
    /// CLEAR MOT under `config.convention` at `config.clear_threshold`.
    pub clear: ClearReport,
    /// IDF1 / IDP / IDR under `config.convention` at `config.clear_threshold`.
    pub identity: IdentityReport,
    /// HOTA family (TrackEval rules; threshold-free).
    pub hota: HotaReport,
}

/// One named sequence to evaluate.
#[derive(Debug, Clone, Copy)]
pub struct SequenceInput<'a> {
    /// Name used in the report.
    pub name: &'a str,
    /// Ground-truth boxes per frame.
    pub gt: &'a [FrameLabels],
    /// Predicted (tracker) boxes per frame.
    pub pred: &'a [FrameLabels],
}

/// Reports of several sequences and their combination.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalReport {
    /// The options used.
    pub config: EvalConfig,
    /// One report per input sequence, in input order.
    pub sequences: Vec<SequenceReport>,
    /// All sequences combined: paper metrics pool the frames; CLEAR and Identity sum counts
    /// and recompute ratios (py-motmetrics `generate_overall`, TrackEval
    /// `combine_sequences`); HOTA sums per-α counts and TP-weights AssA and LocA.
    pub combined: SequenceReport,
}

/// Evaluates one sequence with every metric family.
///
/// The frames evaluated are the sorted union of the frame numbers present in `gt` or `pred`
/// (entries with the same number are concatenated); boxes keep their input order, which is
/// the row/column order of every assignment (and so decides ties, as in the reference tools).
///
/// # Errors
/// [`EvalError::InvalidThreshold`] for a bad option, [`EvalError::DuplicateId`] when an id
/// occurs twice in one frame of one side.
pub fn evaluate(
    gt: &[FrameLabels],
    pred: &[FrameLabels],
    config: &EvalConfig,
) -> Result<SequenceReport, EvalError> {
    config.validate()?;
    let seq = Prepared::new(gt, pred)?;
    Ok(evaluate_prepared("sequence", &seq, config))
}

/// Evaluates several sequences and combines them.
///
/// # Errors
/// As [`evaluate`], for any sequence.
pub fn evaluate_sequences(
    inputs: &[SequenceInput<'_>],
    config: &EvalConfig,
) -> Result<EvalReport, EvalError> {
    config.validate()?;
    let sequences = inputs
        .iter()
        .map(|s| {
            Ok(evaluate_prepared(
                s.name,
                &Prepared::new(s.gt, s.pred)?,
                config,
            ))
        })
        .collect::<Result<Vec<_>, EvalError>>()?;
    let combined = combine(&sequences, config);
    Ok(EvalReport {
        config: *config,
        sequences,
        combined,
    })
}

fn evaluate_prepared(name: &str, seq: &Prepared, config: &EvalConfig) -> SequenceReport {
    // The four families are independent computations on shared read-only data, so running
    // them concurrently cannot change any result.
    let ((paper, clear), (identity, hota)) = rayon::join(
        || {
            rayon::join(
                || paper_metrics(seq, config),
                || clear_metrics(seq, config.clear_threshold, config.convention),
            )
        },
        || {
            rayon::join(
                || identity_metrics(seq, config.clear_threshold, config.convention),
                // Under TrackEval, CLEAR and IDF1 read HOTA's similarities too: keep them.
                || hota_metrics(seq, config.convention == Convention::TrackEval),
            )
        },
    );
    SequenceReport {
        name: name.to_owned(),
        n_gt_ids: seq.gt_ids.len(),
        n_pred_ids: seq.pred_ids.len(),
        paper,
        clear,
        identity,
        hota,
    }
}

fn combine(sequences: &[SequenceReport], config: &EvalConfig) -> SequenceReport {
    let paper: Vec<&PaperReport> = sequences.iter().map(|s| &s.paper).collect();
    let clear: Vec<&ClearReport> = sequences.iter().map(|s| &s.clear).collect();
    let identity: Vec<&IdentityReport> = sequences.iter().map(|s| &s.identity).collect();
    let hota: Vec<&HotaReport> = sequences.iter().map(|s| &s.hota).collect();
    SequenceReport {
        name: "COMBINED".to_owned(),
        n_gt_ids: sequences.iter().map(|s| s.n_gt_ids).sum(),
        n_pred_ids: sequences.iter().map(|s| s.n_pred_ids).sum(),
        paper: PaperReport::combine(&paper, config),
        clear: ClearReport::combine(&clear, config.convention),
        identity: IdentityReport::combine(&identity, config.convention),
        hota: HotaReport::combine(&hota),
    }
}

impl EvalReport {
    /// The JSON form of the report.
    pub fn to_json(&self) -> String {
        // Invariant: the report holds only plain data; serde_json writes non-finite floats
        // as null and cannot fail here.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// A plain-text table in the column layout of the paper's Tables 1–2, one row per
    /// sequence plus the combination. Miss rate and TPR are the per-frame averages (spec
    /// §3.2); values are rounded to 2 decimals as in the paper.
    pub fn table(&self) -> String {
        let rows: Vec<&SequenceReport> = self
            .sequences
            .iter()
            .chain(std::iter::once(&self.combined))
            .collect();
        render_table(&rows)
    }
}

impl SequenceReport {
    /// The one-row table of this sequence (see [`EvalReport::table`]).
    pub fn table(&self) -> String {
        render_table(&[self])
    }
}

/// Column headers of the paper's Tables 1–2.
pub const TABLE_COLUMNS: [&str; 8] = [
    "N-MODA",
    "MOTA",
    "Avg Tp/Img",
    "Avg Fp/Img",
    "Avg Fn/Img",
    "Avg Objs/Img",
    "Miss rate",
    "TPR",
];

fn render_table(rows: &[&SequenceReport]) -> String {
    let name_w = rows
        .iter()
        .map(|r| r.name.len())
        .chain(std::iter::once("Sequence".len()))
        .max()
        .unwrap_or(8);
    let mut out = String::new();
    let _ = write!(out, "{:<name_w$}", "Sequence");
    for c in TABLE_COLUMNS {
        let _ = write!(out, " | {c:>12}");
    }
    out.push('\n');
    out.push_str(&"-".repeat(name_w + TABLE_COLUMNS.len() * 15));
    out.push('\n');
    for r in rows {
        let p = &r.paper;
        let _ = write!(out, "{:<name_w$}", r.name);
        for v in [
            p.n_moda,
            p.mota,
            p.avg_tp_per_frame,
            p.avg_fp_per_frame,
            p.avg_fn_per_frame,
            p.avg_objs_per_frame,
            p.miss_rate_per_frame,
            p.tpr_per_frame,
        ] {
            let _ = write!(out, " | {v:>12.2}");
        }
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    //! The sparse evaluation against its dense reference, whole reports at once.

    use proptest::prelude::*;
    use rocktrack_core::{BBox, FrameNumber, LabelledBox, TrackId};

    use super::*;
    use crate::assign::ALWAYS_DENSE;
    use crate::{MatchOrder, SwitchMemory};

    /// Up to 5 frames of up to 7 boxes per side, ids from a pool of 6 (so identities switch),
    /// each id at most once per frame. `grid` puts boxes on a coarse grid of equal sizes
    /// (ties, touching edges); otherwise coordinates are continuous. Frames may be empty on
    /// either side, and boxes often do not overlap at all.
    fn frames(grid: bool) -> impl Strategy<Value = Vec<FrameLabels>> {
        let coord = move || {
            if grid {
                (0u8..6).prop_map(|k| f64::from(k) * 10.0).boxed()
            } else {
                (0.0f64..60.0).boxed()
            }
        };
        let size = move || {
            if grid {
                Just(20.0f64).boxed()
            } else {
                (2.0f64..30.0).boxed()
            }
        };
        let boxed = (coord(), coord(), size(), size());
        let frame = proptest::collection::btree_map(0u64..6, boxed, 0..7);
        proptest::collection::vec(frame, 1..6).prop_map(|fs| {
            fs.into_iter()
                .enumerate()
                .map(|(k, boxes)| FrameLabels {
                    frame: FrameNumber::new(k as u32 + 1).unwrap(),
                    boxes: boxes
                        .into_iter()
                        .map(|(id, (x, y, w, h))| LabelledBox {
                            id: TrackId(id),
                            bbox: BBox::new(x, y, w, h).unwrap(),
                            confidence: 1.0,
                        })
                        .collect(),
                })
                .collect()
        })
    }

    fn configs() -> Vec<EvalConfig> {
        let mut out = Vec::new();
        for convention in [Convention::PyMotmetrics, Convention::TrackEval] {
            for matching in [
                MatchOrder::AssignThenThreshold,
                MatchOrder::ThresholdThenAssign,
            ] {
                out.push(EvalConfig {
                    convention,
                    matching,
                    switch_memory: SwitchMemory::LastMatch,
                    ..EvalConfig::default()
                });
            }
        }
        // A CLEAR threshold below ε: TrackEval then matches continuing pairs of zero overlap.
        out.push(EvalConfig {
            convention: Convention::TrackEval,
            clear_threshold: 1e-20,
            ..EvalConfig::default()
        });
        out
    }

    fn report(
        gt: &[FrameLabels],
        pred: &[FrameLabels],
        config: &EvalConfig,
        cells: usize,
    ) -> String {
        let seq = Prepared::new(gt, pred).unwrap().with_dense_cells(cells);
        serde_json::to_string(&evaluate_prepared("s", &seq, config)).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(96))]

        /// Ties included: small frames give the dense reference's report bit for bit.
        #[test]
        fn sparse_evaluation_equals_the_dense_reference(
            gt in frames(true), pred in frames(true), gt2 in frames(false), pred2 in frames(false)
        ) {
            for config in configs() {
                for (g, p) in [(&gt, &pred), (&gt2, &pred2), (&gt, &gt)] {
                    let dense = report(g, p, &config, ALWAYS_DENSE);
                    prop_assert_eq!(&report(g, p, &config, crate::assign::DENSE_FALLBACK_CELLS), &dense);
                }
            }
        }

        /// Without ties (continuous coordinates), solving components alone — the path of
        /// frames too large for the dense fallback — gives the same report too.
        #[test]
        fn per_component_evaluation_equals_the_dense_reference(gt in frames(false), pred in frames(false)) {
            for config in configs() {
                prop_assert_eq!(report(&gt, &pred, &config, 0), report(&gt, &pred, &config, ALWAYS_DENSE));
            }
        }
    }
}
