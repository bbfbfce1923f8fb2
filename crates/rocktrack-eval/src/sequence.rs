//! Aligning ground truth and predictions frame by frame (spec §3.1; metrics suite README:
//! the frames evaluated are the sorted union of the frame numbers present in either input).

use std::collections::BTreeMap;
use std::sync::OnceLock;

use ndarray::Array2;
use rayon::prelude::*;
use rocktrack_core::{FrameLabels, FrameNumber, LabelledBox, TrackId};

use crate::iou::iou_with;
use crate::{EvalError, IouArithmetic};

/// One evaluated frame: both sides' boxes in input order, with dense id indices.
#[derive(Debug, Clone)]
pub(crate) struct PreparedFrame {
    pub frame: FrameNumber,
    pub gt: Vec<LabelledBox>,
    pub pred: Vec<LabelledBox>,
    /// Index of each GT box's id in [`Prepared::gt_ids`].
    pub gt_idx: Vec<usize>,
    /// Index of each predicted box's id in [`Prepared::pred_ids`].
    pub pred_idx: Vec<usize>,
}

/// A sequence ready for every metric.
#[derive(Debug, Clone)]
pub(crate) struct Prepared {
    pub frames: Vec<PreparedFrame>,
    /// Sorted distinct GT ids (TrackEval relabels ids to these positions).
    pub gt_ids: Vec<TrackId>,
    /// Sorted distinct predicted ids.
    pub pred_ids: Vec<TrackId>,
    /// Per-frame IoU matrices, computed once per arithmetic on first use (indexed by
    /// [`arith_slot`]).
    ious: [OnceLock<Vec<Array2<f64>>>; 3],
}

impl Prepared {
    /// Aligns the two sides. Entries of `gt` or `pred` with the same frame number are
    /// concatenated in input order.
    pub fn new(gt: &[FrameLabels], pred: &[FrameLabels]) -> Result<Self, EvalError> {
        let mut by_frame: BTreeMap<FrameNumber, (Vec<LabelledBox>, Vec<LabelledBox>)> =
            BTreeMap::new();
        for f in gt {
            by_frame
                .entry(f.frame)
                .or_default()
                .0
                .extend_from_slice(&f.boxes);
        }
        for f in pred {
            by_frame
                .entry(f.frame)
                .or_default()
                .1
                .extend_from_slice(&f.boxes);
        }
        let gt_ids = sorted_ids(gt);
        let pred_ids = sorted_ids(pred);
        let mut frames = Vec::with_capacity(by_frame.len());
        for (frame, (g, p)) in by_frame {
            let gt_idx = dense_indices(&g, &gt_ids, frame, "ground truth")?;
            let pred_idx = dense_indices(&p, &pred_ids, frame, "predictions")?;
            frames.push(PreparedFrame {
                frame,
                gt: g,
                pred: p,
                gt_idx,
                pred_idx,
            });
        }
        Ok(Self {
            frames,
            gt_ids,
            pred_ids,
            ious: Default::default(),
        })
    }

    /// The IoU matrix `[gt, pred]` of every frame in `arith`, computed in parallel over
    /// frames on first use (each matrix is independent, so the result does not depend on the
    /// thread count).
    pub fn ious(&self, arith: IouArithmetic) -> &[Array2<f64>] {
        self.ious[arith_slot(arith)].get_or_init(|| {
            self.frames
                .par_iter()
                .map(|f| f.iou_matrix(arith))
                .collect()
        })
    }

    /// Number of GT boxes.
    pub fn n_gt_boxes(&self) -> usize {
        self.frames.iter().map(|f| f.gt.len()).sum()
    }

    /// Number of predicted boxes.
    pub fn n_pred_boxes(&self) -> usize {
        self.frames.iter().map(|f| f.pred.len()).sum()
    }
}

impl PreparedFrame {
    /// IoU matrix `[gt, pred]` in the given arithmetic.
    pub fn iou_matrix(&self, arith: IouArithmetic) -> Array2<f64> {
        let mut data = Vec::with_capacity(self.gt.len() * self.pred.len());
        for g in &self.gt {
            data.extend(self.pred.iter().map(|p| iou_with(&g.bbox, &p.bbox, arith)));
        }
        // Invariant: `data` has exactly `n_gt · n_pred` entries in row-major order.
        Array2::from_shape_vec((self.gt.len(), self.pred.len()), data).unwrap_or_default()
    }
}

fn arith_slot(arith: IouArithmetic) -> usize {
    match arith {
        IouArithmetic::Core => 0,
        IouArithmetic::Corners => 1,
        IouArithmetic::MotmetricsShifted => 2,
    }
}

fn sorted_ids(side: &[FrameLabels]) -> Vec<TrackId> {
    let mut ids: Vec<TrackId> = side
        .iter()
        .flat_map(|f| f.boxes.iter().map(|b| b.id))
        .collect();
    ids.sort_unstable();
    ids.dedup();
    ids
}

fn dense_indices(
    boxes: &[LabelledBox],
    ids: &[TrackId],
    frame: FrameNumber,
    side: &'static str,
) -> Result<Vec<usize>, EvalError> {
    let idx: Vec<usize> = boxes
        .iter()
        // Invariant: `ids` holds every id of this side.
        .map(|b| ids.binary_search(&b.id).unwrap_or_default())
        .collect();
    let mut seen = idx.clone();
    seen.sort_unstable();
    if let Some(w) = seen.windows(2).find(|w| w[0] == w[1]) {
        return Err(EvalError::DuplicateId {
            side,
            frame,
            id: ids[w[0]],
        });
    }
    Ok(idx)
}
