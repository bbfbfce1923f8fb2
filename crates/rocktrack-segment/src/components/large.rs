//! The blobs of at least a given area, without the statistics of the others (spec §2.3: the
//! area filter applied during labelling).
//!
//! A rock mask thresholded at percentile levels is mostly speckle: on the LAB analogue frames
//! about 16,000 components, two thirds of them single pixels, of which a dozen pass the 100 px
//! filter. [`label_runs`](super::label_runs) builds a [`Blob`] (floating-point box and
//! centroid) and a 32-byte [`Run`](super::Run) for every one; this path keeps the runs as
//! two `u32` columns indexed by row, accumulates integer statistics per component and builds
//! blobs only for those that are kept. Labels, first pixels, areas, boxes and centroids are
//! computed by the same integer sums and the same final divisions as
//! [`label_runs`](super::label_runs), so the kept blobs are identical to
//! `filter_blobs(&label_runs(mask, conn).blobs, min_area_px, None)`.

use ndarray::ArrayView2;

use super::{Acc, Blob, BoolRows, Connectivity, RowBits, Run, union};
use crate::{Mask, ThresholdMode, Thresholds};

/// Foreground runs of a mask: `spans[i] = (x_start, x_end)`, the runs of row `y` are
/// `rows[y] .. rows[y + 1]`, and `parent` is pass one's union-find forest.
struct CompactRuns {
    spans: Vec<(u32, u32)>,
    rows: Vec<u32>,
    parent: Vec<u32>,
}

/// The components of `mask` with at least `min_area_px` pixels, in canonical order, with the
/// labels of the full labelling: equal to
/// `filter_blobs(&label_runs(mask, conn).blobs, min_area_px, None)`.
pub fn large_blobs(
    mask: ArrayView2<'_, bool>,
    conn: Connectivity,
    min_area_px: usize,
) -> Vec<Blob> {
    let rows = BoolRows {
        mask,
        scratch: Vec::new(),
    };
    let runs = rocktrack_kernels::simd::dispatch(CompactPassOne {
        rows,
        dim: mask.dim(),
        conn,
    });
    resolve_large(runs, min_area_px)
}

/// The mask `binarize(grey, thresholds, mode)` and its components of at least `min_area_px`
/// pixels (as [`large_blobs`] of that mask); the components are labelled from the levels
/// (the rows' bit sets come from vector compares), not from the mask.
pub fn threshold_large_blobs(
    grey: ArrayView2<'_, u8>,
    thresholds: impl Into<Thresholds>,
    mode: ThresholdMode,
    conn: Connectivity,
    min_area_px: usize,
) -> (Mask, Vec<Blob>) {
    let t = thresholds.into();
    let dim = grey.dim();
    let Some(levels) = grey.as_slice().filter(|_| !t.is_degenerate()) else {
        let mask = crate::binarize(grey, t, mode);
        let blobs = large_blobs(mask.view(), conn, min_area_px);
        return (mask, blobs);
    };
    let ranges = Ranges::of(t, mode);
    let runs = rocktrack_kernels::simd::dispatch_avx2(TailsPassOne {
        levels,
        dim,
        ranges,
        conn,
    });
    // The mask by the vectorised `binarize` itself: cheaper than filling it from tens of
    // thousands of short runs, and equal to it by construction.
    let mask = crate::binarize(grey, t, mode);
    (mask, resolve_large(runs, min_area_px))
}

/// The foreground of a threshold mode as two inclusive level ranges (an empty range has
/// `lo > hi`): a level is foreground when it lies in either.
#[derive(Debug, Clone, Copy)]
struct Ranges([(u8, u8); 2]);

impl Ranges {
    const EMPTY: (u8, u8) = (1, 0);

    /// The ranges of `binarize` for any `t` (the caller handles degenerate levels).
    fn of(t: Thresholds, mode: ThresholdMode) -> Self {
        // `lo ..= hi` of the levels, clamped to `0 ..= 255` (empty when nothing is left).
        let range = |lo: i16, hi: i16| {
            let (lo, hi) = (lo.max(0), hi.min(255));
            // Both are in `0 ..= 255` when `lo ≤ hi`.
            if lo > hi {
                Self::EMPTY
            } else {
                (lo as u8, hi as u8)
            }
        };
        // `src ≤ t0` and `src ≥ t1`.
        let (dark, bright) = (range(0, t.t0), range(t.t1, 255));
        Self(match mode {
            ThresholdMode::BothTails | ThresholdMode::MeanStd { .. } => [dark, bright],
            ThresholdMode::DarkTail => [dark, Self::EMPTY],
            ThresholdMode::BrightTail => [bright, Self::EMPTY],
            ThresholdMode::MiddleBand => [range(t.t0, t.t1), Self::EMPTY],
        })
    }

    #[inline(always)]
    fn contains(&self, v: u8) -> bool {
        let [(a0, b0), (a1, b1)] = self.0;
        (a0 <= v && v <= b0) | (a1 <= v && v <= b1)
    }
}

/// Pass one over the rows of `levels` under `ranges`.
struct TailsPassOne<'a> {
    levels: &'a [u8],
    dim: (usize, usize),
    ranges: Ranges,
    conn: Connectivity,
}

impl rocktrack_kernels::simd::Avx2Kernel for TailsPassOne<'_> {
    type Output = CompactRuns;

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: rocktrack_kernels::simd::pulp::x86::V3) -> CompactRuns {
        let rows = TailRowsAvx2 {
            simd,
            levels: self.levels,
            width: self.dim.1,
            ranges: self.ranges,
        };
        compact_pass_one(rows, self.dim, self.conn)
    }

    fn portable(self) -> CompactRuns {
        let rows = TailRows {
            levels: self.levels,
            width: self.dim.1,
            ranges: self.ranges,
        };
        compact_pass_one(rows, self.dim, self.conn)
    }
}

/// Rows of `levels` in `ranges`, packed bit by bit.
struct TailRows<'a> {
    levels: &'a [u8],
    width: usize,
    ranges: Ranges,
}

impl RowBits for TailRows<'_> {
    #[inline(always)]
    fn pack_row(&mut self, y: usize, words: &mut [u64]) {
        let w = self.width;
        let row = &self.levels[y * w..(y + 1) * w];
        for (word, chunk) in words.iter_mut().zip(row.chunks(64)) {
            *word = chunk.iter().enumerate().fold(0, |acc, (i, &v)| {
                acc | (u64::from(self.ranges.contains(v)) << i)
            });
        }
    }
}

/// [`TailRows`] with the bit sets from AVX2 range compares (`movemask`).
#[cfg(target_arch = "x86_64")]
struct TailRowsAvx2<'a> {
    simd: rocktrack_kernels::simd::pulp::x86::V3,
    levels: &'a [u8],
    width: usize,
    ranges: Ranges,
}

#[cfg(target_arch = "x86_64")]
impl RowBits for TailRowsAvx2<'_> {
    #[inline(always)]
    fn pack_row(&mut self, y: usize, words: &mut [u64]) {
        use core::arch::x86_64::__m256i;
        use rocktrack_kernels::simd::pulp::cast;
        let (simd, w) = (self.simd, self.width);
        let avx2 = simd.avx2;
        let row = &self.levels[y * w..(y + 1) * w];
        let [(a0, b0), (a1, b1)] = self.ranges.0;
        let splat = |v: u8| -> __m256i { cast(simd.splat_u8x32(v)) };
        let (a0, b0, a1, b1) = (splat(a0), splat(b0), splat(a1), splat(b1));
        let (pairs, _) = row.as_chunks::<32>().0.as_chunks::<2>();
        for (word, [lo, hi]) in words.iter_mut().zip(pairs) {
            let mut halves = [0u64; 2];
            for (out, half) in halves.iter_mut().zip([lo, hi]) {
                let v: __m256i = cast(*half);
                // `a ≤ v` is `max(v, a) = v` and `v ≤ b` is `min(v, b) = v` (unsigned).
                let in0 = avx2._mm256_and_si256(
                    avx2._mm256_cmpeq_epi8(avx2._mm256_max_epu8(v, a0), v),
                    avx2._mm256_cmpeq_epi8(avx2._mm256_min_epu8(v, b0), v),
                );
                let in1 = avx2._mm256_and_si256(
                    avx2._mm256_cmpeq_epi8(avx2._mm256_max_epu8(v, a1), v),
                    avx2._mm256_cmpeq_epi8(avx2._mm256_min_epu8(v, b1), v),
                );
                *out = u64::from(avx2._mm256_movemask_epi8(avx2._mm256_or_si256(in0, in1)) as u32);
            }
            *word = halves[0] | (halves[1] << 32);
        }
        // The last partial word bit by bit.
        let full = pairs.len() * 64;
        if full < w {
            let ranges = self.ranges;
            words[pairs.len()] = row[full..]
                .iter()
                .enumerate()
                .fold(0, |acc, (i, &v)| acc | (u64::from(ranges.contains(v)) << i));
        }
    }
}

/// Pass one over a `bool` mask, dispatched for the widest vectors of the CPU.
struct CompactPassOne<R> {
    rows: R,
    dim: (usize, usize),
    conn: Connectivity,
}

impl<R: RowBits> rocktrack_kernels::simd::Kernel for CompactPassOne<R> {
    type Output = CompactRuns;

    #[inline(always)]
    fn run(self) -> CompactRuns {
        compact_pass_one(self.rows, self.dim, self.conn)
    }
}

/// Pass one of [`label_runs`](super::label_runs) into compact runs: the runs of every row,
/// each united with the touching runs of the row above.
#[inline(always)]
fn compact_pass_one(
    mut rows: impl RowBits,
    (height, width): (usize, usize),
    conn: Connectivity,
) -> CompactRuns {
    // Invariant: a frame has fewer than 2^32 pixels, hence fewer than 2^32 columns and runs
    // (so the `as u32` conversions below are exact).
    assert!(
        u32::try_from(height.saturating_mul(width)).is_ok(),
        "fewer than 2^32 pixels"
    );
    let mut spans: Vec<(u32, u32)> = Vec::new();
    let mut parent: Vec<u32> = Vec::new();
    let mut row_starts: Vec<u32> = Vec::with_capacity(height + 1);
    // A run of the row above touches one of this row if their column ranges, widened by one
    // for 8-connectivity, intersect.
    let reach = u32::from(conn == Connectivity::Eight);
    let mut words = vec![0u64; width.div_ceil(64)];
    let mut touching: Vec<(u32, u32)> = Vec::new();
    let mut prev = 0..0;
    for y in 0..height {
        rows.pack_row(y, &mut words);
        let start = spans.len();
        row_starts.push(start as u32);
        // The runs off the words' transitions (bits that differ from the bit before them),
        // as `push_runs_words` reads them. Transitions alternate start, end, start, ...; a
        // run left open at a word's end closes in a later word (or at the row's end).
        let mut carry = 0u64;
        let mut open: Option<u32> = None;
        for (word_idx, &bits) in words.iter().enumerate() {
            let mut edges = bits ^ ((bits << 1) | carry);
            carry = bits >> 63;
            let base = (word_idx * 64) as u32;
            if edges == 0 {
                continue;
            }
            if let Some(a) = open.take() {
                spans.push((a, base + edges.trailing_zeros()));
                edges &= edges - 1;
            }
            while edges != 0 {
                let a = base + edges.trailing_zeros();
                edges &= edges - 1;
                if edges == 0 {
                    open = Some(a);
                    break;
                }
                spans.push((a, base + edges.trailing_zeros()));
                edges &= edges - 1;
            }
        }
        if let Some(a) = open {
            spans.push((a, width as u32));
        }
        parent.extend(start as u32..spans.len() as u32);
        let cur = start..spans.len();
        // The touching pairs are collected without a branch (on speckle, whether two runs
        // touch is a coin flip), then united.
        // At most one pair per step of the merge, and a step consumes a run of either row.
        touching.resize(prev.len() + cur.len(), (0, 0));
        let mut n_touching = 0;
        let (mut i, mut j) = (prev.start, cur.start);
        while i < prev.end && j < cur.end {
            let ((ps, pe), (cs, ce)) = (spans[i], spans[j]);
            // Written always, kept (counted) only if the runs touch.
            touching[n_touching] = (i as u32, j as u32);
            n_touching += usize::from((ps < ce + reach) & (cs < pe + reach));
            i += usize::from(pe <= ce);
            j += usize::from(pe >= ce);
        }
        for &(a, b) in &touching[..n_touching] {
            union(&mut parent, a as usize, b as usize);
        }
        prev = cur;
    }
    row_starts.push(spans.len() as u32);
    CompactRuns {
        spans,
        rows: row_starts,
        parent,
    }
}

/// Pass two: labels in canonical order, the area of every component, and the blobs of those
/// with at least `min_area_px` pixels.
///
/// Components are identified by their root (their first run: parents never point forward)
/// until the areas are known; only the kept ones get the statistics of [`Acc`], computed by
/// the same integer sums as [`label_runs`](super::label_runs).
fn resolve_large(runs: CompactRuns, min_area_px: usize) -> Vec<Blob> {
    let CompactRuns {
        spans,
        rows,
        mut parent,
    } = runs;
    let n = spans.len();
    // Flatten: `parent[p]` (p < r) is already p's root, which is r's root.
    // Areas fit in u32: a frame has fewer than 2^32 pixels (checked in pass one).
    let mut area = vec![0u32; n];
    for r in 0..n {
        let root = parent[parent[r] as usize];
        parent[r] = root;
        let (a, b) = spans[r];
        area[root as usize] += b - a;
    }
    // Labels count the roots in run order; a kept root gets a slot `k + 1`, anything else 0,
    // written over its area (read just before; later runs read only later areas). A kept
    // blob's label is its root's label.
    let slot = &mut area;
    let mut labels = vec![0u32; n];
    let (mut n_roots, mut n_kept) = (0u32, 0usize);
    for r in 0..n {
        // Without branches: roots are about half the runs of speckle, in no pattern.
        let is_root = parent[r] as usize == r;
        n_roots += u32::from(is_root);
        let kept = is_root & (slot[r] as usize >= min_area_px);
        // Written always, kept (counted) only for a kept root.
        labels[n_kept] = n_roots;
        n_kept += usize::from(kept);
        slot[r] = u32::from(kept) * n_kept as u32;
    }
    labels.truncate(n_kept);
    let mut acc: Vec<Option<Acc>> = vec![None; labels.len()];
    for y in 0..rows.len().saturating_sub(1) {
        for r in rows[y] as usize..rows[y + 1] as usize {
            let k = slot[parent[r] as usize];
            if k == 0 {
                continue;
            }
            let (x_start, x_end) = spans[r];
            let run = Run {
                y,
                x_start: x_start as usize,
                x_end: x_end as usize,
                label: 0,
            };
            // The root is the component's first run, met first.
            acc[k as usize - 1]
                .get_or_insert_with(|| Acc::new(run))
                .add(run);
        }
    }
    acc.iter()
        .zip(&labels)
        .filter_map(|(a, &label)| a.as_ref().map(|a| a.blob(label)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{binarize, filter_blobs, label_runs};
    use ndarray::Array2;

    fn xorshift(seed: u64) -> impl FnMut() -> u64 {
        let mut s = seed;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            s
        }
    }

    #[test]
    fn large_blobs_equal_the_filtered_full_labelling() {
        let mut next = xorshift(0x51ed_2701_a3c4_9b1f);
        for (h, w) in [(1, 1), (1, 70), (70, 1), (13, 129), (40, 64), (37, 200)] {
            for density in [1u64, 6, 9, 12, 16] {
                let m = Array2::from_shape_fn((h, w), |_| (next() >> 60) < density);
                for conn in [Connectivity::Four, Connectivity::Eight] {
                    let all = label_runs(m.view(), conn).blobs;
                    for min in [0usize, 1, 2, 5, 30] {
                        assert_eq!(
                            large_blobs(m.view(), conn, min),
                            filter_blobs(&all, min, None),
                            "{h}x{w} density {density} {conn:?} min {min}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn thresholded_large_blobs_equal_binarize_then_label() {
        let mut next = xorshift(0x2545_f491_4f6c_dd1d);
        let modes = [
            ThresholdMode::BothTails,
            ThresholdMode::MiddleBand,
            ThresholdMode::DarkTail,
            ThresholdMode::BrightTail,
            ThresholdMode::MeanStd { k: 1.0 },
        ];
        for (h, w) in [
            (1, 1),
            (3, 63),
            (5, 64),
            (7, 65),
            (13, 129),
            (40, 200),
            (9, 640),
        ] {
            let noise = Array2::from_shape_fn((h, w), |_| (next() >> 56) as u8);
            let ramp = Array2::from_shape_fn((h, w), |(y, x)| ((x * 3 + y * 5) % 256) as u8);
            for levels in [&noise, &ramp] {
                for (t0, t1) in [
                    (-1i16, 0i16),
                    (-1, 256),
                    (0, 255),
                    (40, 200),
                    (254, 256),
                    (100, 101),
                    (120, 90),
                    (-7, 300),
                    (-9, -3),
                    (270, 280),
                ] {
                    let t = Thresholds { t0, t1 };
                    for mode in modes {
                        let mask = binarize(levels.view(), t, mode);
                        for conn in [Connectivity::Four, Connectivity::Eight] {
                            let want = filter_blobs(&label_runs(mask.view(), conn).blobs, 3, None);
                            let (got_mask, got) =
                                threshold_large_blobs(levels.view(), t, mode, conn, 3);
                            let ctx = format!("{h}x{w} {t:?} {mode:?} {conn:?}");
                            assert_eq!(got_mask, mask, "{ctx}");
                            assert_eq!(got, want, "{ctx}");
                            if t.is_degenerate() {
                                continue;
                            }
                            let k = || TailsPassOne {
                                // Invariant: a fresh array is in standard order.
                                levels: levels.as_slice().expect("standard order"),
                                dim: (h, w),
                                ranges: Ranges::of(t, mode),
                                conn,
                            };
                            let fast = rocktrack_kernels::simd::dispatch_avx2(k());
                            let plain = rocktrack_kernels::simd::dispatch_portable(k());
                            assert_eq!(fast.spans, plain.spans, "{ctx}");
                            assert_eq!(fast.parent, plain.parent, "{ctx}");
                        }
                    }
                }
            }
        }
        // A view in another memory order takes the plain path.
        let t_view = Array2::from_shape_fn((9, 70), |_| (next() >> 56) as u8);
        let t_view = t_view.t();
        let t = Thresholds { t0: 60, t1: 190 };
        let mask = binarize(t_view, t, ThresholdMode::BothTails);
        let (m, blobs) =
            threshold_large_blobs(t_view, t, ThresholdMode::BothTails, Connectivity::Eight, 2);
        assert_eq!(m, mask);
        assert_eq!(
            blobs,
            filter_blobs(&label_runs(mask.view(), Connectivity::Eight).blobs, 2, None)
        );
    }
}
