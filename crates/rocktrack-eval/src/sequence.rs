//! Aligning ground truth and predictions frame by frame (spec §3.1; metrics suite README:
//! the frames evaluated are the sorted union of the frame numbers present in either input).

use std::collections::BTreeMap;
use std::sync::OnceLock;

use ndarray::Array2;
use rayon::prelude::*;
use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};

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

    /// The IoU matrices of `arith` if another family has already computed them.
    pub fn cached_ious(&self, arith: IouArithmetic) -> Option<&[Array2<f64>]> {
        self.ious[arith_slot(arith)].get().map(Vec::as_slice)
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
    ///
    /// Pairs separated by a clear gap along x or y are 0 without calling [`iou_with`]: every
    /// arithmetic bounds the intersection width by `right(a) − left(b)` computed from the same
    /// operands up to a few ulp of their magnitudes (the py-motmetrics shift included), and the
    /// gap required, [`GAP_TOLERANCE`] times those magnitudes, is far larger, so each of them
    /// returns exactly `0.0` for such a pair.
    pub fn iou_matrix(&self, arith: IouArithmetic) -> Array2<f64> {
        let preds: Vec<Extent> = self.pred.iter().map(|p| Extent::of(&p.bbox)).collect();
        let mut data = Vec::with_capacity(self.gt.len() * self.pred.len());
        for g in &self.gt {
            let ge = Extent::of(&g.bbox);
            data.extend(self.pred.iter().zip(&preds).map(|(p, pe)| {
                if ge.clearly_apart(pe) {
                    0.0
                } else {
                    iou_with(&g.bbox, &p.bbox, arith)
                }
            }));
        }
        // Invariant: `data` has exactly `n_gt · n_pred` entries in row-major order.
        Array2::from_shape_vec((self.gt.len(), self.pred.len()), data).unwrap_or_default()
    }
}

/// Relative gap beyond which two boxes are disjoint in every [`IouArithmetic`].
const GAP_TOLERANCE: f64 = 1e-9;

/// A box's edges along both axes, each moved outwards by [`GAP_TOLERANCE`] times the
/// magnitudes that bound its rounding (`1 + |x| + |width|`, and likewise along y).
struct Extent {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Extent {
    fn of(b: &BBox) -> Self {
        let tol_x = GAP_TOLERANCE * (1.0 + b.x.abs() + b.width.abs());
        let tol_y = GAP_TOLERANCE * (1.0 + b.y.abs() + b.height.abs());
        Self {
            x0: b.x - tol_x,
            x1: b.x + b.width + tol_x,
            y0: b.y - tol_y,
            y1: b.y + b.height + tol_y,
        }
    }

    /// Whether one box ends clearly before the other begins along x or y (the widened
    /// extents do not touch).
    fn clearly_apart(&self, o: &Extent) -> bool {
        o.x0 > self.x1 || self.x0 > o.x1 || o.y0 > self.y1 || self.y0 > o.y1
    }
}

/// The rows of a matrix as slices (every matrix of this crate is in standard layout; one
/// that is not yields no rows).
pub(crate) fn row_slices(m: &Array2<f64>) -> std::slice::ChunksExact<'_, f64> {
    m.as_slice().unwrap_or(&[]).chunks_exact(m.ncols().max(1))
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Boxes on a coarse grid (so that edges often touch or nearly touch) at any scale.
    fn bbox() -> impl Strategy<Value = BBox> {
        (0i32..8, 0i32..8, 0u32..4, 0u32..4, -2i32..7, 0u32..3).prop_map(
            |(x, y, w, h, scale, nudge)| {
                let s = 10f64.powi(scale);
                let n = f64::from(nudge) * 1e-12 * s;
                BBox {
                    x: f64::from(x) * s + n,
                    y: f64::from(y) * s - n,
                    width: f64::from(w) * s * 0.75,
                    height: f64::from(h) * s * 0.75,
                }
            },
        )
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        #[test]
        fn windowed_matrix_equals_every_pair(
            gt in proptest::collection::vec(bbox(), 0..7),
            pred in proptest::collection::vec(bbox(), 0..7),
        ) {
            let boxed = |b: &BBox, k: usize| LabelledBox { id: TrackId(k as u64), bbox: *b, confidence: 1.0 };
            let f = PreparedFrame {
                frame: FrameNumber::new(1).unwrap(),
                gt: gt.iter().enumerate().map(|(k, b)| boxed(b, k)).collect(),
                pred: pred.iter().enumerate().map(|(k, b)| boxed(b, k)).collect(),
                gt_idx: (0..gt.len()).collect(),
                pred_idx: (0..pred.len()).collect(),
            };
            for arith in [
                IouArithmetic::Core,
                IouArithmetic::Corners,
                IouArithmetic::MotmetricsShifted,
            ] {
                let m = f.iou_matrix(arith);
                prop_assert_eq!(m.dim(), (gt.len(), pred.len()));
                for (i, a) in gt.iter().enumerate() {
                    for (j, b) in pred.iter().enumerate() {
                        prop_assert_eq!(m[[i, j]].to_bits(), iou_with(a, b, arith).to_bits());
                    }
                }
            }
        }

        #[test]
        fn clearly_apart_boxes_have_zero_iou_in_every_arithmetic(a in bbox(), b in bbox()) {
            if Extent::of(&a).clearly_apart(&Extent::of(&b)) {
                for arith in [
                    IouArithmetic::Core,
                    IouArithmetic::Corners,
                    IouArithmetic::MotmetricsShifted,
                ] {
                    prop_assert_eq!(iou_with(&a, &b, arith).to_bits(), 0.0f64.to_bits());
                }
            }
        }
    }
}
