//! Aligning ground truth and predictions frame by frame (spec §3.1; metrics suite README:
//! the frames evaluated are the sorted union of the frame numbers present in either input).

use std::collections::BTreeMap;
use std::sync::OnceLock;

#[cfg(test)]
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
    /// Frames of at most this many cells (GT × predictions) with an ambiguous assignment are
    /// solved whole, as the reference tools do ([`crate::assign`]'s tie rule).
    pub dense_cells: usize,
    /// Per-frame sparse IoU matrices, computed once per arithmetic on first use (indexed by
    /// [`arith_slot`]).
    ious: [OnceLock<Vec<SparseIou>>; 3],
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
            dense_cells: crate::assign::DENSE_FALLBACK_CELLS,
            ious: Default::default(),
        })
    }

    /// The same sequence with another whole-matrix fallback limit (tests of the
    /// per-component path and of the dense reference).
    #[cfg(test)]
    pub fn with_dense_cells(mut self, dense_cells: usize) -> Self {
        self.dense_cells = dense_cells;
        self
    }

    /// The sparse IoU matrix `[gt, pred]` of every frame in `arith`, computed in parallel
    /// over frames on first use (each matrix is independent, so the result does not depend on
    /// the thread count).
    pub fn ious(&self, arith: IouArithmetic) -> &[SparseIou] {
        self.ious[arith_slot(arith)].get_or_init(|| {
            self.frames
                .par_iter()
                .map(|f| f.sparse_iou(arith))
                .collect()
        })
    }

    /// The IoU matrices of `arith` if another family has already computed them.
    pub fn cached_ious(&self, arith: IouArithmetic) -> Option<&[SparseIou]> {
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
    /// Dense IoU matrix `[gt, pred]` in the given arithmetic: the reference that
    /// [`PreparedFrame::sparse_iou`] is tested against.
    #[cfg(test)]
    pub fn iou_matrix(&self, arith: IouArithmetic) -> Array2<f64> {
        self.sparse_iou(arith).to_dense()
    }

    /// Every pair `(gt, pred)` by brute force, as the dense matrices of earlier versions
    /// were filled (a pair clearly apart is 0 without calling [`iou_with`]).
    #[cfg(test)]
    pub fn brute_force_iou(&self, arith: IouArithmetic) -> Array2<f64> {
        let preds: Vec<Extent> = self.pred.iter().map(|p| Extent::of(&p.bbox)).collect();
        Array2::from_shape_fn((self.gt.len(), self.pred.len()), |(i, j)| {
            let ge = Extent::of(&self.gt[i].bbox);
            if ge.clearly_apart(&preds[j]) {
                0.0
            } else {
                iou_with(&self.gt[i].bbox, &self.pred[j].bbox, arith)
            }
        })
    }

    /// The non-zero entries of the IoU matrix `[gt, pred]` in the given arithmetic, found
    /// by a sort-and-sweep along x: memory O(boxes + overlapping pairs), time
    /// O((n + m) log m + candidates) for boxes of similar widths.
    ///
    /// Pairs separated by a clear gap along x or y are 0 without calling [`iou_with`]: every
    /// arithmetic bounds the intersection width by `right(a) − left(b)` computed from the same
    /// operands up to a few ulp of their magnitudes (the py-motmetrics shift included), and the
    /// gap required, [`GAP_TOLERANCE`] times those magnitudes, is far larger, so each of them
    /// returns exactly `0.0` for such a pair. Every other pair is computed with [`iou_with`]
    /// and kept unless it is `0.0`, so each entry has the bits of the dense matrix's cell.
    ///
    /// The sweep: predictions whose widened extent is at most [`WIDE_FACTOR`] times the
    /// median width ("narrow") are sorted by left edge; a GT box can only touch the narrow
    /// ones whose left edge lies in `[left − 2·widest, right]`. The others ("wide", and any
    /// with a non-finite edge) are tested against every GT box.
    pub fn sparse_iou(&self, arith: IouArithmetic) -> SparseIou {
        let (ng, np) = (self.gt.len(), self.pred.len());
        let preds: Vec<Extent> = self.pred.iter().map(|p| Extent::of(&p.bbox)).collect();
        let width = |e: &Extent| e.x1 - e.x0;
        let mut widths: Vec<f64> = preds.iter().map(width).filter(|w| w.is_finite()).collect();
        let cutoff = if widths.is_empty() {
            0.0
        } else {
            let mid = widths.len() / 2;
            let (_, median, _) = widths.select_nth_unstable_by(mid, f64::total_cmp);
            WIDE_FACTOR * *median
        };
        let is_narrow = |e: &Extent| e.x0.is_finite() && e.x1.is_finite() && width(e) <= cutoff;
        let mut narrow: Vec<usize> = (0..np).filter(|&j| is_narrow(&preds[j])).collect();
        narrow.sort_unstable_by(|&a, &b| preds[a].x0.total_cmp(&preds[b].x0).then(a.cmp(&b)));
        let wide: Vec<usize> = (0..np).filter(|&j| !is_narrow(&preds[j])).collect();
        let left: Vec<f64> = narrow.iter().map(|&j| preds[j].x0).collect();
        let widest = narrow.iter().map(|&j| width(&preds[j])).fold(0.0, f64::max);
        let mut out = SparseIou {
            n_rows: ng,
            n_cols: np,
            start: Vec::with_capacity(ng + 1),
            cols: Vec::new(),
            vals: Vec::new(),
        };
        out.start.push(0);
        let mut row: Vec<(u32, f64)> = Vec::new();
        for g in &self.gt {
            let ge = Extent::of(&g.bbox);
            row.clear();
            let mut consider = |j: usize| {
                if !ge.clearly_apart(&preds[j]) {
                    let v = iou_with(&g.bbox, &self.pred[j].bbox, arith);
                    if v != 0.0 {
                        // Invariant: a frame of 2³² boxes (200 GB) cannot be in memory.
                        row.push((j as u32, v));
                    }
                }
            };
            let (lo, hi) = if ge.x0.is_finite() && ge.x1.is_finite() {
                let from = ge.x0 - 2.0 * widest;
                (
                    left.partition_point(|&x| x < from),
                    left.partition_point(|&x| x <= ge.x1),
                )
            } else {
                (0, left.len())
            };
            for &j in &narrow[lo..hi.max(lo)] {
                consider(j);
            }
            for &j in &wide {
                consider(j);
            }
            row.sort_unstable_by_key(|&(j, _)| j);
            out.cols.extend(row.iter().map(|&(j, _)| j));
            out.vals.extend(row.iter().map(|&(_, v)| v));
            out.start.push(out.cols.len());
        }
        out
    }
}

/// Predictions wider than this many median widths are tested against every GT box instead
/// of through the sweep (which would otherwise widen its window for all of them).
const WIDE_FACTOR: f64 = 4.0;

/// The non-zero entries of a frame's `[gt, pred]` IoU matrix by row (compressed sparse
/// rows): row `i` holds columns `cols[start[i]..start[i + 1]]`, increasing, with their values.
/// Every cell not listed is `0.0`.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct SparseIou {
    pub n_rows: usize,
    pub n_cols: usize,
    start: Vec<usize>,
    cols: Vec<u32>,
    vals: Vec<f64>,
}

impl SparseIou {
    /// The entries `(column, value)` of row `i`, by increasing column.
    pub fn row(&self, i: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let (a, b) = (self.start[i], self.start[i + 1]);
        self.cols[a..b]
            .iter()
            .zip(&self.vals[a..b])
            .map(|(&j, &v)| (j as usize, v))
    }

    /// Every entry `(row, column, value)` in row-major order.
    pub fn entries(&self) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        (0..self.n_rows).flat_map(move |i| self.row(i).map(move |(j, v)| (i, j, v)))
    }

    /// The cell `(i, j)`: its entry, or `0.0`.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let (a, b) = (self.start[i], self.start[i + 1]);
        match self.cols[a..b].binary_search(&(j as u32)) {
            Ok(k) => self.vals[a + k],
            Err(_) => 0.0,
        }
    }

    /// Number of entries.
    pub fn nnz(&self) -> usize {
        self.vals.len()
    }

    /// The dense matrix (tests and small-frame references only).
    #[cfg(test)]
    pub fn to_dense(&self) -> Array2<f64> {
        let mut m = Array2::zeros((self.n_rows, self.n_cols));
        for (i, j, v) in self.entries() {
            m[[i, j]] = v;
        }
        m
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
            gt in proptest::collection::vec(bbox(), 0..24),
            pred in proptest::collection::vec(bbox(), 0..24),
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
