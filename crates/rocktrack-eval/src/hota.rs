//! HOTA, DetA, AssA, LocA and their recall/precision parts (Luiten, Osep, Dendorfer, Torr,
//! Geiger, Leal-Taixé & Leibe 2021, IJCV 129), as TrackEval 1.3 `trackeval/metrics/hota.py`
//! computes them; spec §3.5.
//!
//! Efficiency: each frame is assigned once (the score matrix does not depend on α); the
//! similarity of every matched pair is then tested against all 19 thresholds, and the
//! per-pair match counts are kept as one small array per (GT id, tracker id) pair.

// Per-α loops index several parallel arrays at once; an index reads clearer than zips.
#![allow(clippy::needless_range_loop)]

use std::borrow::Cow;
use std::collections::HashMap;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::IouArithmetic;
use crate::assign::{SparseCost, all_pairs, negative_entry_pairs};
use crate::iou::EPS;
use crate::sequence::{Prepared, PreparedFrame, SparseIou};

/// Number of localisation thresholds α = 0.05, 0.10, …, 0.95.
pub const N_ALPHAS: usize = 19;

/// The thresholds α, computed as NumPy's `arange(0.05, 0.99, 0.05)` does (`0.05 + i·0.05`).
pub fn hota_alphas() -> [f64; N_ALPHAS] {
    std::array::from_fn(|i| 0.05 + i as f64 * 0.05)
}

/// HOTA family of one sequence or of combined sequences. Summary values are means over α.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HotaReport {
    /// The α thresholds.
    pub alphas: Vec<f64>,
    /// Mean HOTA.
    pub hota: f64,
    /// Mean DetA.
    pub det_a: f64,
    /// Mean AssA.
    pub ass_a: f64,
    /// Mean DetRe.
    pub det_re: f64,
    /// Mean DetPr.
    pub det_pr: f64,
    /// Mean AssRe.
    pub ass_re: f64,
    /// Mean AssPr.
    pub ass_pr: f64,
    /// Mean LocA.
    pub loc_a: f64,
    /// Mean OWTA = sqrt(DetRe·AssA).
    pub owta: f64,
    /// HOTA at the first α (TrackEval `HOTA(0)`).
    pub hota_0: f64,
    /// LocA at the first α.
    pub loc_a_0: f64,
    /// `HOTA(0)·LocA(0)`.
    pub hota_loc_a_0: f64,
    /// HOTA per α.
    pub hota_per_alpha: Vec<f64>,
    /// DetA per α.
    pub det_a_per_alpha: Vec<f64>,
    /// AssA per α.
    pub ass_a_per_alpha: Vec<f64>,
    /// DetRe per α.
    pub det_re_per_alpha: Vec<f64>,
    /// DetPr per α.
    pub det_pr_per_alpha: Vec<f64>,
    /// AssRe per α.
    pub ass_re_per_alpha: Vec<f64>,
    /// AssPr per α.
    pub ass_pr_per_alpha: Vec<f64>,
    /// LocA per α.
    pub loc_a_per_alpha: Vec<f64>,
    /// OWTA per α.
    pub owta_per_alpha: Vec<f64>,
    /// True positives per α.
    pub tp_per_alpha: Vec<usize>,
    /// False negatives per α.
    pub fn_per_alpha: Vec<usize>,
    /// False positives per α.
    pub fp_per_alpha: Vec<usize>,
}

/// Accumulated per-α sums before the final fields.
struct Sums {
    tp: [usize; N_ALPHAS],
    fn_: [usize; N_ALPHAS],
    fp: [usize; N_ALPHAS],
    ass_a: [f64; N_ALPHAS],
    ass_re: [f64; N_ALPHAS],
    ass_pr: [f64; N_ALPHAS],
    /// Σ similarity of TPs before normalisation, or already-normalised LocA (see `finish`).
    loc_a: [f64; N_ALPHAS],
}

/// HOTA of one prepared sequence.
pub(crate) fn hota_metrics(seq: &Prepared, keep_ious: bool) -> HotaReport {
    let mut s = Sums {
        tp: [0; N_ALPHAS],
        fn_: [0; N_ALPHAS],
        fp: [0; N_ALPHAS],
        ass_a: [0.0; N_ALPHAS],
        ass_re: [0.0; N_ALPHAS],
        ass_pr: [0.0; N_ALPHAS],
        loc_a: [0.0; N_ALPHAS],
    };
    let (n_gt, n_pred) = (seq.n_gt_boxes(), seq.n_pred_boxes());
    if n_gt == 0 || n_pred == 0 {
        s.fn_ = [n_gt; N_ALPHAS];
        s.fp = [n_pred; N_ALPHAS];
        s.loc_a = [1.0; N_ALPHAS];
        return finish(&s);
    }
    let (ng, nt) = (seq.gt_ids.len(), seq.pred_ids.len());
    // TrackEval's similarities; kept for the sequence only when other families share them,
    // otherwise computed frame by frame in each pass (the same values either way).
    let cached = if keep_ious {
        Some(seq.ious(IouArithmetic::Corners))
    } else {
        seq.cached_ious(IouArithmetic::Corners)
    };
    let sim_of = |k: usize, f: &PreparedFrame| -> Cow<'_, SparseIou> {
        match cached {
            Some(all) => Cow::Borrowed(&all[k]),
            None => Cow::Owned(f.sparse_iou(IouArithmetic::Corners)),
        }
    };

    // Pass 1: global alignment between ids from per-frame normalised similarities,
    // accumulated in frame order. Zero similarities add nothing and are skipped. Each
    // frame's terms are computed in parallel, then added in frame, row and column order.
    let terms: Vec<Vec<(usize, usize, f64)>> = seq
        .frames
        .par_iter()
        .enumerate()
        .map(|(k, f)| {
            let sim = sim_of(k, f);
            let col_sums = column_sums(&sim);
            let mut out = Vec::new();
            for (i, &g) in f.gt_idx.iter().enumerate() {
                // ndarray's (unrolled) sum of the dense row, as before: the bits of the row
                // sum must not move.
                let row_sum = unrolled_sum(sim.n_cols, sim.row(i));
                for (j, v) in sim.row(i) {
                    let (t, col_sum) = (f.pred_idx[j], col_sums[j]);
                    // Entries are non-zero. TrackEval: sim / (column sum + row sum − sim), 0
                    // unless the denominator > ε.
                    let denom = col_sum + row_sum - v;
                    if denom > EPS {
                        out.push((g, t, v / denom));
                    }
                }
            }
            out
        })
        .collect();
    let mut potential = PairMap::<f64>::new(ng, nt);
    let mut gt_count = vec![0usize; ng];
    let mut tr_count = vec![0usize; nt];
    for (f, frame_terms) in seq.frames.iter().zip(terms) {
        for (g, t, x) in frame_terms {
            *potential.get_mut(g, t) += x;
        }
        for &g in &f.gt_idx {
            gt_count[g] += 1;
        }
        for &t in &f.pred_idx {
            tr_count[t] += 1;
        }
    }
    let alignment = |g: usize, t: usize| {
        let p = potential.get(g, t);
        p / (gt_count[g] as f64 + tr_count[t] as f64 - p)
    };

    // Pass 2: one assignment per frame, then every α.
    let alphas = hota_alphas();
    let thresholds: [f64; N_ALPHAS] = std::array::from_fn(|a| alphas[a] - EPS);
    let mut matches = PairMap::<[u32; N_ALPHAS]>::new(ng, nt);
    // The assignments are independent given the alignment: solve them in parallel.
    let assignments: Vec<Vec<(usize, usize, f64)>> = seq
        .frames
        .par_iter()
        .enumerate()
        .map(|(k, f)| {
            if f.gt.is_empty() || f.pred.is_empty() {
                return Vec::new();
            }
            let sim = sim_of(k, f);
            let mut underflow = false;
            let mut scores = Vec::with_capacity(sim.nnz());
            for (i, &g) in f.gt_idx.iter().enumerate() {
                scores.extend(sim.row(i).map(|(j, v)| {
                    // Cells left out (zero similarity) score −0: 0·alignment is 0.
                    let score = alignment(g, f.pred_idx[j]) * v;
                    underflow |= score == 0.0;
                    (i, j, -score)
                }));
            }
            let cost = SparseCost {
                n_rows: sim.n_rows,
                n_cols: sim.n_cols,
                entries: &scores,
                dense_cells: seq.dense_cells,
            };
            let pairs = if underflow {
                // A positive similarity with a zero score: TrackEval may still match it, so
                // keep every pair of the full solution.
                all_pairs(cost)
            } else {
                // Pairs with zero score have zero similarity and never pass any α.
                negative_entry_pairs(cost)
            };
            pairs
                .into_iter()
                .map(|(i, j)| (i, j, sim.get(i, j)))
                .collect()
        })
        .collect();
    for (f, pairs) in seq.frames.iter().zip(assignments) {
        let (n_g, n_t) = (f.gt.len(), f.pred.len());
        if n_g == 0 || n_t == 0 {
            for a in 0..N_ALPHAS {
                s.fp[a] += n_t;
                s.fn_[a] += n_g;
            }
            continue;
        }
        // A pair passes the α thresholds 0..k (they increase), so test each pair once and
        // add its similarity to the first k per-α sums in pair order, as TrackEval sums them.
        let mut frame_tp = [0usize; N_ALPHAS];
        let mut frame_loc = [0.0f64; N_ALPHAS];
        for &(i, j, v) in &pairs {
            let k = thresholds.partition_point(|&th| v >= th);
            if k == 0 {
                continue;
            }
            for a in 0..k {
                frame_tp[a] += 1;
                frame_loc[a] += v;
            }
            let cell = matches.get_mut(f.gt_idx[i], f.pred_idx[j]);
            for c in cell.iter_mut().take(k) {
                *c += 1;
            }
        }
        for a in 0..N_ALPHAS {
            // TrackEval adds the frame's sum only when it has matches; the value is the same.
            s.loc_a[a] += frame_loc[a];
        }
        for a in 0..N_ALPHAS {
            s.tp[a] += frame_tp[a];
            s.fn_[a] += n_g - frame_tp[a];
            s.fp[a] += n_t - frame_tp[a];
        }
    }

    // Association scores per α, then LocA normalisation.
    for ((g, t), cell) in matches.sorted_entries() {
        let (gc, tc) = (gt_count[g] as f64, tr_count[t] as f64);
        for a in 0..N_ALPHAS {
            let mc = f64::from(cell[a]);
            if mc == 0.0 {
                continue;
            }
            s.ass_a[a] += mc * (mc / (gc + tc - mc).max(1.0));
            s.ass_re[a] += mc * (mc / gc.max(1.0));
            s.ass_pr[a] += mc * (mc / tc.max(1.0));
        }
    }
    for a in 0..N_ALPHAS {
        let tp = (s.tp[a] as f64).max(1.0);
        s.ass_a[a] /= tp;
        s.ass_re[a] /= tp;
        s.ass_pr[a] /= tp;
        s.loc_a[a] = s.loc_a[a].max(1e-10) / (s.tp[a] as f64).max(1e-10);
    }
    finish(&s)
}

/// ndarray's `sum()` of a contiguous vector of `len` values that are zero except `items`
/// (`(position, value)`, increasing positions), bit for bit: ndarray folds eight interleaved
/// partial sums over the first `8·⌊len/8⌋` values, adds them pairwise to 0, then adds the
/// rest in order. Adding a zero leaves every (non-negative) sum unchanged, so skipping the
/// zeros gives the same bits.
fn unrolled_sum(len: usize, items: impl Iterator<Item = (usize, f64)>) -> f64 {
    let main = len - len % 8;
    let mut p = [0.0f64; 8];
    let mut tail = [0.0f64; 7];
    let mut n_tail = 0;
    for (pos, v) in items {
        if pos < main {
            p[pos % 8] += v;
        } else {
            tail[n_tail] = v;
            n_tail += 1;
        }
    }
    let mut acc = 0.0;
    acc += p[0] + p[4];
    acc += p[1] + p[5];
    acc += p[2] + p[6];
    acc += p[3] + p[7];
    for &v in &tail[..n_tail] {
        acc += v;
    }
    acc
}

/// The column sums of the dense matrix as `sim.columns().map(|c| c.sum())` gives them, bit
/// for bit. ndarray sums a strided column (more than one column) sequentially from 0 — the
/// same additions in the same order as here — and a contiguous one (a single column) with its
/// unrolled fold, which [`unrolled_sum`] reproduces.
fn column_sums(sim: &SparseIou) -> Vec<f64> {
    if sim.n_cols == 1 {
        let column = (0..sim.n_rows).flat_map(|i| sim.row(i).map(move |(_, v)| (i, v)));
        return vec![unrolled_sum(sim.n_rows, column)];
    }
    let mut sums = vec![0.0; sim.n_cols];
    for (_, j, v) in sim.entries() {
        sums[j] += v;
    }
    sums
}

impl HotaReport {
    /// Combines sequences as TrackEval's `HOTA.combine_sequences`: TP/FN/FP summed per α,
    /// AssA/AssRe/AssPr and LocA averaged with weights HOTA_TP.
    pub fn combine(reports: &[&HotaReport]) -> HotaReport {
        let mut s = Sums {
            tp: [0; N_ALPHAS],
            fn_: [0; N_ALPHAS],
            fp: [0; N_ALPHAS],
            ass_a: [0.0; N_ALPHAS],
            ass_re: [0.0; N_ALPHAS],
            ass_pr: [0.0; N_ALPHAS],
            loc_a: [0.0; N_ALPHAS],
        };
        for a in 0..N_ALPHAS {
            s.tp[a] = reports.iter().map(|r| r.tp_per_alpha[a]).sum();
            s.fn_[a] = reports.iter().map(|r| r.fn_per_alpha[a]).sum();
            s.fp[a] = reports.iter().map(|r| r.fp_per_alpha[a]).sum();
            let weighted = |g: fn(&HotaReport) -> &Vec<f64>| {
                reports
                    .iter()
                    .map(|r| g(r)[a] * r.tp_per_alpha[a] as f64)
                    .sum::<f64>()
            };
            let tp = s.tp[a] as f64;
            s.ass_a[a] = weighted(|r| &r.ass_a_per_alpha) / tp.max(1.0);
            s.ass_re[a] = weighted(|r| &r.ass_re_per_alpha) / tp.max(1.0);
            s.ass_pr[a] = weighted(|r| &r.ass_pr_per_alpha) / tp.max(1.0);
            s.loc_a[a] = weighted(|r| &r.loc_a_per_alpha).max(1e-10) / tp.max(1e-10);
        }
        finish(&s)
    }
}

fn finish(s: &Sums) -> HotaReport {
    let per = |f: &dyn Fn(usize) -> f64| -> Vec<f64> { (0..N_ALPHAS).map(f).collect() };
    let det_re = per(&|a| s.tp[a] as f64 / ((s.tp[a] + s.fn_[a]) as f64).max(1.0));
    let det_pr = per(&|a| s.tp[a] as f64 / ((s.tp[a] + s.fp[a]) as f64).max(1.0));
    let det_a = per(&|a| s.tp[a] as f64 / ((s.tp[a] + s.fn_[a] + s.fp[a]) as f64).max(1.0));
    let hota = per(&|a| (det_a[a] * s.ass_a[a]).sqrt());
    let owta = per(&|a| (det_re[a] * s.ass_a[a]).sqrt());
    let mean = |v: &[f64]| v.iter().sum::<f64>() / N_ALPHAS as f64;
    HotaReport {
        alphas: hota_alphas().to_vec(),
        hota: mean(&hota),
        det_a: mean(&det_a),
        ass_a: mean(&s.ass_a),
        det_re: mean(&det_re),
        det_pr: mean(&det_pr),
        ass_re: mean(&s.ass_re),
        ass_pr: mean(&s.ass_pr),
        loc_a: mean(&s.loc_a),
        owta: mean(&owta),
        hota_0: hota[0],
        loc_a_0: s.loc_a[0],
        hota_loc_a_0: hota[0] * s.loc_a[0],
        hota_per_alpha: hota,
        det_a_per_alpha: det_a,
        ass_a_per_alpha: s.ass_a.to_vec(),
        det_re_per_alpha: det_re,
        det_pr_per_alpha: det_pr,
        ass_re_per_alpha: s.ass_re.to_vec(),
        ass_pr_per_alpha: s.ass_pr.to_vec(),
        loc_a_per_alpha: s.loc_a.to_vec(),
        owta_per_alpha: owta,
        tp_per_alpha: s.tp.to_vec(),
        fn_per_alpha: s.fn_.to_vec(),
        fp_per_alpha: s.fp.to_vec(),
    }
}

/// Values per (GT id, tracker id): a dense table when small, a hash map otherwise. Lookups
/// only; iteration goes through [`PairMap::sorted_entries`], so output never depends on hash
/// order.
enum PairMap<V> {
    Dense { nt: usize, data: Vec<V> },
    Sparse(HashMap<(usize, usize), V>),
}

/// Largest dense table, in cells (5 MB of per-α match counts): beyond it the table would
/// grow with GT ids × tracker ids — quadratic in the boxes of one crowded frame — while the
/// hash map grows with the pairs that actually overlap.
const DENSE_LIMIT: usize = 1 << 16;

impl<V: Default + Clone> PairMap<V> {
    fn new(ng: usize, nt: usize) -> Self {
        Self::with_limit(ng, nt, DENSE_LIMIT)
    }

    fn with_limit(ng: usize, nt: usize, limit: usize) -> Self {
        match ng.checked_mul(nt) {
            Some(cells) if cells <= limit => Self::Dense {
                nt,
                data: vec![V::default(); cells],
            },
            _ => Self::Sparse(HashMap::new()),
        }
    }

    fn get_mut(&mut self, g: usize, t: usize) -> &mut V {
        match self {
            Self::Dense { nt, data } => &mut data[g * *nt + t],
            Self::Sparse(map) => map.entry((g, t)).or_default(),
        }
    }

    fn sorted_entries(&self) -> Vec<((usize, usize), &V)> {
        match self {
            Self::Dense { nt, data } => data
                .iter()
                .enumerate()
                .map(|(k, v)| ((k / nt, k % nt), v))
                .collect(),
            Self::Sparse(map) => {
                let mut e: Vec<((usize, usize), &V)> = map.iter().map(|(k, v)| (*k, v)).collect();
                e.sort_unstable_by_key(|(k, _)| *k);
                e
            }
        }
    }
}

impl PairMap<f64> {
    fn get(&self, g: usize, t: usize) -> f64 {
        match self {
            Self::Dense { nt, data } => data[g * *nt + t],
            Self::Sparse(map) => map.get(&(g, t)).copied().unwrap_or(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sums_match_ndarray_bit_for_bit() {
        use crate::sequence::PreparedFrame;
        use rocktrack_core::{BBox, FrameNumber, LabelledBox, TrackId};
        // Frames of overlapping boxes of every shape up to 17 × 12, so that rows and columns
        // have zeros at many positions modulo 8.
        let mut x = 0.1f64;
        let mut next = || {
            x = (x * 7.31 + 0.123).fract();
            x
        };
        for (r, c) in [
            (1, 1),
            (1, 5),
            (5, 1),
            (3, 4),
            (17, 3),
            (9, 12),
            (12, 17),
            (2, 9),
        ] {
            let mut boxes = |n: usize| -> Vec<LabelledBox> {
                (0..n)
                    .map(|k| LabelledBox {
                        id: TrackId(k as u64),
                        bbox: BBox::new(
                            next() * 30.0,
                            next() * 30.0,
                            5.0 + next() * 20.0,
                            5.0 + next() * 20.0,
                        )
                        .unwrap(),
                        confidence: 1.0,
                    })
                    .collect()
            };
            let (gt, pred) = (boxes(r), boxes(c));
            let f = PreparedFrame {
                frame: FrameNumber::new(1).unwrap(),
                gt_idx: (0..r).collect(),
                pred_idx: (0..c).collect(),
                gt,
                pred,
            };
            let sparse = f.sparse_iou(IouArithmetic::Corners);
            let m = f.brute_force_iou(IouArithmetic::Corners);
            let reference: Vec<u64> = m.columns().into_iter().map(|c| c.sum().to_bits()).collect();
            let ours: Vec<u64> = column_sums(&sparse).iter().map(|s| s.to_bits()).collect();
            assert_eq!(ours, reference, "columns of {r}x{c}");
            for i in 0..r {
                assert_eq!(
                    unrolled_sum(c, sparse.row(i)).to_bits(),
                    m.row(i).sum().to_bits(),
                    "row {i} of {r}x{c}"
                );
            }
        }
    }

    #[test]
    fn alphas_match_numpy_arange() {
        let a = hota_alphas();
        assert_eq!(a[0], 0.05);
        assert_eq!(a[2], 0.15000000000000002);
        assert_eq!(a[11], 0.6000000000000001);
        assert_eq!(a[18], 0.9500000000000001);
    }

    #[test]
    fn sparse_and_dense_tables_agree() {
        let mut d = PairMap::<f64>::with_limit(3, 4, 100);
        let mut s = PairMap::<f64>::with_limit(3, 4, 0);
        for (g, t, v) in [(2, 3, 1.5), (0, 1, 0.25), (2, 3, 0.5)] {
            *d.get_mut(g, t) += v;
            *s.get_mut(g, t) += v;
        }
        assert_eq!(d.get(2, 3), 2.0);
        assert_eq!(s.get(2, 3), 2.0);
        assert_eq!(s.get(1, 1), 0.0);
        let dense_nonzero: Vec<_> = d
            .sorted_entries()
            .into_iter()
            .filter(|(_, v)| **v != 0.0)
            .map(|(k, v)| (k, *v))
            .collect();
        let sparse: Vec<_> = s
            .sorted_entries()
            .into_iter()
            .map(|(k, v)| (k, *v))
            .collect();
        assert_eq!(dense_nonzero, sparse);
    }
}
