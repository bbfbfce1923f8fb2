//! Evaluation of rock detection and tracking for rocktrack: the paper's N-MODA and MOTA
//! (Shaukat et al. 2013, eqs. 11–13, after Kasturi et al. 2009) with the columns of its
//! Tables 1–2, plus CLEAR MOT (Bernardin & Stiefelhagen 2008), IDF1 (Ristani et al. 2016) and
//! HOTA (Luiten et al. 2021) reproducing py-motmetrics 1.4 and TrackEval 1.3 — where those
//! tools disagree, [`Convention`] picks one. Spec §3 and §5.3. For scored detections,
//! [`evaluate_detections`] computes precision–recall curves and COCO average precision (Lin et
//! al. 2014) as pycocotools 2.0 does.
//!
//! Inputs are [`rocktrack_core::FrameLabels`] for ground truth and predictions; the frames
//! evaluated are the sorted union of the frame numbers present in either. This crate reads no
//! files (use `rocktrack-io`), runs no tracker, and does not implement F4DE's sequence-level
//! tracking mapping or the VACE SFDA/ATA measures (spec §3.4).
//!
//! Conventions: the paper metrics use [`rocktrack_core::BBox::iou`] by default
//! ([`IouArithmetic`] selects the tools' bit-exact formulas); undefined ratios are 0 except
//! under [`Convention::PyMotmetrics`], which reports py-motmetrics' `NaN`/`±inf`. Each
//! sequence's per-frame IoU matrices are sparse — only overlapping pairs are listed, found by a
//! sort-and-sweep along x — computed once per arithmetic (in parallel) and kept while it is
//! evaluated (16 bytes per overlapping pair), except those that only the paper metrics read,
//! which are computed frame by frame and dropped. Assignments are solved per connected
//! component of the overlap graph (exact shortcuts where the optimum is unique), so one frame
//! of 20,000 scattered boxes takes well under a second and tens of MB. Where a frame's optimum
//! is tied, frames up to 2²⁰ GT × prediction cells are solved whole as SciPy solves them (the
//! reference tools' pairs); larger ones per component (same optimum; the tie rule is in the
//! source of `assign.rs`). The cost follows the overlapping pairs: boxes piled on one another
//! (each overlapping thousands of others) are still quadratic in memory, and a large connected
//! component with tied optima is solved by the cubic dense solver. Results do not depend on
//! the number of threads: parallel work is per frame or per metric family, and every
//! reduction runs in frame order.
//!
//! # Example
//!
//! ```
//! use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};
//! use rocktrack_eval::{EvalConfig, evaluate};
//!
//! let boxed = |id, x| LabelledBox { id: TrackId(id), bbox: BBox::new(x, 0.0, 10.0, 10.0).unwrap(), confidence: 1.0 };
//! let frame = |n, boxes| FrameLabels { frame: FrameNumber::new(n).unwrap(), boxes };
//! let gt = vec![frame(1, vec![boxed(1, 0.0), boxed(2, 50.0)]), frame(2, vec![boxed(1, 0.0)])];
//! // Frame 1: GT 2 missed; frame 2: a false positive far away.
//! let pred = vec![frame(1, vec![boxed(7, 1.0)]), frame(2, vec![boxed(7, 0.0), boxed(8, 90.0)])];
//! let report = evaluate(&gt, &pred, &EvalConfig::default()).unwrap();
//! assert_eq!((report.paper.tp, report.paper.fp, report.paper.misses), (2, 1, 1));
//! assert!((report.paper.n_moda - (1.0 - 2.0 / 4.0)).abs() < 1e-12);
//! println!("{}", report.table());
//! ```

mod ap_settings;
mod assign;
mod clear;
mod config;
mod detection;
mod error;
mod hota;
mod identity;
mod iou;
mod paper;
mod report;
mod sequence;

pub use clear::{ClearFrame, ClearReport};
pub use config::{
    Convention, EvalConfig, IouArithmetic, MatchOrder, Normaliser, SwitchCost, SwitchMemory,
};
pub use detection::{
    ApAtIou, ApParams, ApReport, N_RECALL_THRESHOLDS, PrPoint, coco_box_iou,
    evaluate_detection_sequences, evaluate_detections, recall_thresholds,
};
pub use error::EvalError;
pub use hota::{HotaReport, N_ALPHAS, hota_alphas};
pub use identity::IdentityReport;
pub use iou::iou_with;
pub use paper::{FramePair, IdPair, PaperFrame, PaperReport, match_frame};
pub use report::{
    EvalReport, SequenceInput, SequenceReport, TABLE_COLUMNS, evaluate, evaluate_sequences,
};

/// The README's examples, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
