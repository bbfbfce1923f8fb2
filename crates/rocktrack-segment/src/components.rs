//! Connected components of a binary mask (spec §1.7 step 5–6 and §2.3; paper eq. 8–9 for the
//! area), with a run-based two-pass union-find labeller.
//!
//! Pass one splits every row into runs of foreground pixels and unites each run with the
//! touching runs of the row above (a two-pointer merge); union by smaller index keeps every
//! root at the first run of its component in raster order. Pass two resolves the roots in run
//! order, so labels come out in the canonical order — by first pixel in raster order — without
//! a sort, and accumulates area, box and centroid per run.

use ndarray::{Array2, ArrayView2, Axis, Slice};
use serde::{Deserialize, Serialize};

use rocktrack_core::{BBox, Detection, Mask, Point};

mod large;
pub use large::{large_blobs, threshold_large_blobs};

/// Pixel adjacency of foreground components.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Connectivity {
    /// Edge neighbours only (N, S, E, W).
    Four,
    /// Edge and corner neighbours (spec DEFAULT; OpenCV's outer borders are 8-connected).
    #[default]
    Eight,
}

/// An integer pixel position: column `x`, row `y`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct PixelCoord {
    /// Column.
    pub x: usize,
    /// Row.
    pub y: usize,
}

/// A horizontal run of foreground pixels `x_start .. x_end` (end exclusive) on row `y`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Run {
    /// Row.
    pub y: usize,
    /// First column of the run.
    pub x_start: usize,
    /// One past the last column of the run.
    pub x_end: usize,
    /// Label of the component the run belongs to (≥ 1).
    pub label: u32,
}

impl Run {
    /// Number of pixels in the run.
    pub fn len(&self) -> usize {
        self.x_end - self.x_start
    }

    /// Always `false`: runs hold at least one pixel.
    pub fn is_empty(&self) -> bool {
        self.x_end == self.x_start
    }
}

/// One connected component of foreground pixels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Blob {
    /// Label in the label image and in [`Run::label`], ≥ 1; the `i`-th blob in canonical order
    /// has label `i + 1` (filtering keeps the original labels).
    pub label: u32,
    /// The blob's first pixel in raster order (top-most row, then left-most column).
    pub first_pixel: PixelCoord,
    /// Number of pixels (zeroth raster moment, paper eq. 9).
    pub area: usize,
    /// Tight integer box of the pixels.
    pub bbox: BBox,
    /// Mean pixel-centre coordinate of the pixels.
    pub centroid: Point,
}

impl Blob {
    /// The blob as a detection (no shape, no track id, confidence 1).
    pub fn to_detection(&self) -> Detection {
        Detection::new(self.bbox, self.centroid, self.area as f64)
    }

    /// Inclusive pixel bounds `(x_min, y_min, x_max, y_max)` of the blob.
    pub fn pixel_bounds(&self) -> (usize, usize, usize, usize) {
        // The box holds exact small integers by construction.
        let (x, y) = (self.bbox.x as usize, self.bbox.y as usize);
        (
            x,
            y,
            x + self.bbox.width as usize - 1,
            y + self.bbox.height as usize - 1,
        )
    }
}

/// Components as runs: cheap to compute, enough for stats and per-blob crops.
#[derive(Debug, Clone, PartialEq)]
pub struct RunComponents {
    /// All foreground runs in raster order, each with its component label.
    pub runs: Vec<Run>,
    /// Components in canonical order (first pixel in raster order); `blobs[i].label == i + 1`.
    pub blobs: Vec<Blob>,
    /// `(height, width)` of the mask.
    pub dim: (usize, usize),
}

impl RunComponents {
    /// The label image: 0 for background, the blob's label elsewhere.
    pub fn label_image(&self) -> Array2<u32> {
        let mut labels = Array2::<u32>::zeros(self.dim);
        for r in &self.runs {
            labels
                .row_mut(r.y)
                .slice_axis_mut(Axis(0), Slice::from(r.x_start..r.x_end))
                .fill(r.label);
        }
        labels
    }

    /// The mask of the blob with label `label`, cropped to its box and padded by `pad` pixels
    /// of background on every side; returns the crop and the image position of its `[0, 0]`
    /// pixel as `(x, y)` offsets (which may be negative by up to `pad`).
    ///
    /// # Panics
    /// If no blob has that label.
    pub fn blob_crop(&self, label: u32, pad: usize) -> (Array2<bool>, (isize, isize)) {
        let blob = self
            .blobs
            .iter()
            .find(|b| b.label == label)
            .unwrap_or_else(|| panic!("no blob with label {label}"));
        let (x0, y0, x1, y1) = blob.pixel_bounds();
        let mut crop = Array2::from_elem((y1 - y0 + 1 + 2 * pad, x1 - x0 + 1 + 2 * pad), false);
        let first = self.runs.partition_point(|r| r.y < y0);
        for r in self.runs[first..].iter().take_while(|r| r.y <= y1) {
            if r.label == label {
                let (a, b) = (r.x_start - x0 + pad, r.x_end - x0 + pad);
                crop.row_mut(r.y - y0 + pad)
                    .slice_axis_mut(Axis(0), Slice::from(a..b))
                    .fill(true);
            }
        }
        (
            crop,
            (x0 as isize - pad as isize, y0 as isize - pad as isize),
        )
    }
}

/// Components with a label image.
#[derive(Debug, Clone, PartialEq)]
pub struct Components {
    /// `[y, x]` label image: 0 = background, blob `i` (canonical order) has label `i + 1`.
    pub labels: Array2<u32>,
    /// Components in canonical order: by first pixel in raster order.
    pub blobs: Vec<Blob>,
}

/// Connected components of `mask` with their label image (OpenCV
/// `connectedComponentsWithStats`, relabelled in canonical order).
pub fn connected_components(mask: ArrayView2<'_, bool>, conn: Connectivity) -> Components {
    let rc = label_runs(mask, conn);
    Components {
        labels: rc.label_image(),
        blobs: rc.blobs,
    }
}

/// Connected components of `mask` as labelled runs and blob statistics, without building a
/// label image.
pub fn label_runs(mask: ArrayView2<'_, bool>, conn: Connectivity) -> RunComponents {
    let (runs, parent) = rocktrack_kernels::simd::dispatch(RunsAndUnions { mask, conn });
    resolve(runs, parent, mask.dim())
}

impl RunComponents {
    /// The foreground mask `levels > level` (OpenCV `THRESH_BINARY`) and its connected
    /// components: the same as `label_runs` of `binarize_above(levels, level)`, in one pass
    /// over the levels (the rows' bit sets come from vector compares of the levels; the mask
    /// is filled from the runs afterwards).
    pub fn of_levels_above(
        levels: ArrayView2<'_, u8>,
        level: u8,
        conn: Connectivity,
    ) -> (Mask, Self) {
        let dim = levels.dim();
        let Some(slice) = levels.as_slice() else {
            let mask = levels.map(|&v| v > level);
            let rc = label_runs(mask.view(), conn);
            return (mask, rc);
        };
        let (runs, parent) = rocktrack_kernels::simd::dispatch_avx2(LevelsAbove {
            levels: slice,
            dim,
            level,
            conn,
        });
        let rc = resolve(runs, parent, dim);
        // The mask from the runs: one zero fill and the foreground (a small part of a frame)
        // instead of a flag written per pixel.
        let w = dim.1;
        let mut fg = vec![false; dim.0 * w];
        for r in &rc.runs {
            fg[r.y * w + r.x_start..r.y * w + r.x_end].fill(true);
        }
        // Invariant: one flag per level, in standard order.
        let mask = Mask::from_shape_vec(dim, fg).expect("one flag per level");
        (mask, rc)
    }
}

/// Pass two of [`label_runs`]: the runs' labels in canonical order and the blobs' statistics.
fn resolve(mut runs: Vec<Run>, mut parent: Vec<u32>, dim: (usize, usize)) -> RunComponents {
    // Every parent index is ≤ its own index, so one forward pass flattens the forest and a
    // second assigns labels in order of the roots, i.e. in canonical order.
    let mut acc: Vec<Acc> = Vec::new();
    for r in 0..runs.len() {
        let p = parent[r] as usize;
        let root = parent[p];
        parent[r] = root;
        let label = if root as usize == r {
            acc.push(Acc::new(runs[r]));
            acc.len() as u32
        } else {
            runs[root as usize].label
        };
        runs[r].label = label;
        acc[label as usize - 1].add(runs[r]);
    }
    let blobs = acc
        .iter()
        .enumerate()
        .map(|(i, a)| a.blob(i as u32 + 1))
        .collect();
    RunComponents { runs, blobs, dim }
}

/// Pass one of [`RunComponents::of_levels_above`]: the runs and unions of the rows of the
/// mask, `levels` in standard order.
struct LevelsAbove<'a> {
    levels: &'a [u8],
    dim: (usize, usize),
    level: u8,
    conn: Connectivity,
}

impl rocktrack_kernels::simd::Avx2Kernel for LevelsAbove<'_> {
    type Output = (Vec<Run>, Vec<u32>);

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: rocktrack_kernels::simd::pulp::x86::V3) -> Self::Output {
        let Self {
            levels,
            dim,
            level,
            conn,
        } = self;
        let rows = LevelRowsAvx2 {
            simd,
            levels,
            width: dim.1,
            level,
        };
        runs_and_unions(rows, dim, conn)
    }

    fn portable(self) -> Self::Output {
        let Self {
            levels,
            dim,
            level,
            conn,
        } = self;
        let rows = LevelRows {
            levels,
            row: Vec::new(),
            width: dim.1,
            level,
        };
        runs_and_unions(rows, dim, conn)
    }
}

/// Rows of `levels > level`, each written to `row` and packed from there.
struct LevelRows<'a> {
    levels: &'a [u8],
    row: Vec<bool>,
    width: usize,
    level: u8,
}

impl RowBits for LevelRows<'_> {
    #[inline(always)]
    fn pack_row(&mut self, y: usize, words: &mut [u64]) {
        let w = self.width;
        let row = &self.levels[y * w..(y + 1) * w];
        let level = self.level;
        self.row.clear();
        self.row.extend(row.iter().map(|&v| v > level));
        for (word, chunk) in words.iter_mut().zip(self.row.chunks(64)) {
            *word = pack_bits(chunk);
        }
    }
}

/// [`LevelRows`] with the bit sets taken from AVX2 compares of the levels (`movemask`).
#[cfg(target_arch = "x86_64")]
struct LevelRowsAvx2<'a> {
    simd: rocktrack_kernels::simd::pulp::x86::V3,
    levels: &'a [u8],
    width: usize,
    level: u8,
}

#[cfg(target_arch = "x86_64")]
impl RowBits for LevelRowsAvx2<'_> {
    #[inline(always)]
    fn pack_row(&mut self, y: usize, words: &mut [u64]) {
        use core::arch::x86_64::__m256i;
        use rocktrack_kernels::simd::pulp::{cast, u8x32};
        let (simd, w, level) = (self.simd, self.width, self.level);
        let row = &self.levels[y * w..(y + 1) * w];
        let threshold = simd.splat_u8x32(level);
        let (pairs, _) = row.as_chunks::<32>().0.as_chunks::<2>();
        for (word, [lo, hi]) in words.iter_mut().zip(pairs) {
            let bits = |half: &[u8; 32]| -> u64 {
                let m: __m256i = cast(simd.cmp_gt_u8x32(cast::<[u8; 32], u8x32>(*half), threshold));
                u64::from(simd.avx2._mm256_movemask_epi8(m) as u32)
            };
            *word = bits(lo) | (bits(hi) << 32);
        }
        // The last partial word bit by bit.
        let full = pairs.len() * 64;
        if full < w {
            words[pairs.len()] = row[full..]
                .iter()
                .enumerate()
                .fold(0, |word, (i, &v)| word | (u64::from(v > level) << i));
        }
    }
}

/// Pass one of [`label_runs`] over a `bool` mask. Dispatched so that the bit packing of the
/// rows runs with the widest vectors the CPU has (same results on any path).
struct RunsAndUnions<'a> {
    mask: ArrayView2<'a, bool>,
    conn: Connectivity,
}

impl rocktrack_kernels::simd::Kernel for RunsAndUnions<'_> {
    type Output = (Vec<Run>, Vec<u32>);

    #[inline(always)]
    fn run(self) -> (Vec<Run>, Vec<u32>) {
        let Self { mask, conn } = self;
        let rows = BoolRows {
            mask,
            scratch: Vec::new(),
        };
        runs_and_unions(rows, mask.dim(), conn)
    }
}

/// The rows of pass one as bit sets: bit `i` of `words[k]` is pixel `64·k + i` of row `y`,
/// bits past the end of the row are 0 (`words` holds `⌈width / 64⌉` words).
trait RowBits {
    fn pack_row(&mut self, y: usize, words: &mut [u64]);
}

impl<R: RowBits> RowBits for &mut R {
    #[inline(always)]
    fn pack_row(&mut self, y: usize, words: &mut [u64]) {
        (**self).pack_row(y, words);
    }
}

/// The rows of a `bool` mask, packed 64 pixels at a time.
struct BoolRows<'a> {
    mask: ArrayView2<'a, bool>,
    scratch: Vec<bool>,
}

impl RowBits for BoolRows<'_> {
    #[inline(always)]
    fn pack_row(&mut self, y: usize, words: &mut [u64]) {
        let row = rocktrack_core::row_slice(self.mask, y, &mut self.scratch);
        for (word, chunk) in words.iter_mut().zip(row.chunks(64)) {
            *word = pack_bits(chunk);
        }
    }
}

/// Pass one over rows from `rows`: the runs of every row, each united with the touching runs
/// of the row above; returns the runs and the union-find parents.
#[inline(always)]
fn runs_and_unions(
    mut rows: impl RowBits,
    (height, width): (usize, usize),
    conn: Connectivity,
) -> (Vec<Run>, Vec<u32>) {
    let mut runs: Vec<Run> = Vec::new();
    let mut parent: Vec<u32> = Vec::new();
    // A run of the row above touches one of this row if their column ranges, widened by one
    // for 8-connectivity, intersect.
    let reach = usize::from(conn == Connectivity::Eight);
    let mut prev = 0..0;
    let mut words = vec![0u64; width.div_ceil(64)];
    for y in 0..height {
        rows.pack_row(y, &mut words);
        let start = runs.len();
        push_runs_words(&words, width, y, &mut runs, &mut parent);
        let cur = start..runs.len();
        let (mut i, mut j) = (prev.start, cur.start);
        while i < prev.end && j < cur.end {
            let (p, c) = (runs[i], runs[j]);
            if p.x_start < c.x_end + reach && c.x_start < p.x_end + reach {
                union(&mut parent, i, j);
            }
            match p.x_end.cmp(&c.x_end) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => {
                    i += 1;
                    j += 1;
                }
            }
        }
        prev = cur;
    }
    (runs, parent)
}

/// Pushes the foreground runs of one row; each run starts as its own set.
#[cfg(test)]
fn push_runs(row: &[bool], y: usize, runs: &mut Vec<Run>, parent: &mut Vec<u32>) {
    let words: Vec<u64> = row.chunks(64).map(pack_bits).collect();
    push_runs_words(&words, row.len(), y, runs, parent);
}

/// Pushes the foreground runs of one row of `width` pixels, packed as [`RowBits`] packs it;
/// each run starts as its own set.
///
/// Runs are read off the word's transitions (bits that differ from the bit before them,
/// with `trailing_zeros`), so a word without one — all background, or inside a run — costs
/// a few operations and one branch.
#[inline(always)]
fn push_runs_words(
    words: &[u64],
    width: usize,
    y: usize,
    runs: &mut Vec<Run>,
    parent: &mut Vec<u32>,
) {
    let mut push = |x_start: usize, x_end: usize| {
        // Invariant: a frame holds fewer than 2^32 runs (it has fewer than 2^32 pixels).
        parent.push(u32::try_from(runs.len()).expect("fewer than 2^32 runs"));
        runs.push(Run {
            y,
            x_start,
            x_end,
            label: 0,
        });
    };
    // The last bit of the previous word, and the start of the open run if there is one.
    let mut carry = 0u64;
    let mut start = 0usize;
    for (word_idx, &bits) in words.iter().enumerate() {
        let mut edges = bits ^ ((bits << 1) | carry);
        carry = bits >> 63;
        let base = word_idx * 64;
        while edges != 0 {
            let x = base + edges.trailing_zeros() as usize;
            edges &= edges - 1;
            // Edges alternate: a run starts where a set bit follows a clear one.
            if bits >> (x - base) & 1 == 1 {
                start = x;
            } else {
                push(start, x);
            }
        }
    }
    // Bits past the end of the row are 0, so a run reaching the end of a row that is not
    // a whole number of words closes at its end edge; in a whole number, it is still open.
    if carry == 1 {
        push(start, width);
    }
}

/// Bit `i` of the result is `pixels[i]` (at most 64 pixels).
#[inline(always)]
fn pack_bits(pixels: &[bool]) -> u64 {
    // Most words of a rock mask are background: a branch-free OR over the bytes (which
    // compiles to wide loads) skips them without packing.
    if !pixels.iter().fold(false, |a, &p| a | p) {
        return 0;
    }
    let mut out = 0u64;
    let mut chunks = pixels.chunks_exact(8);
    let mut shift = 0;
    for c in &mut chunks {
        // The eight pixels as the bytes of one word (one load once combined), each 0 or 1;
        // the multiply gathers byte j's low bit into bit 56 + j without carries (the
        // classic byte-to-bit gather).
        let word = c
            .iter()
            .enumerate()
            .fold(0u64, |w, (j, &p)| w | (u64::from(p) << (8 * j)));
        out |= (word.wrapping_mul(0x0102_0408_1020_4080) >> 56) << shift;
        shift += 8;
    }
    for &p in chunks.remainder() {
        out |= u64::from(p) << shift;
        shift += 1;
    }
    out
}

#[inline(always)]
fn find(parent: &mut [u32], mut a: usize) -> usize {
    while parent[a] as usize != a {
        let g = parent[parent[a] as usize];
        parent[a] = g;
        a = g as usize;
    }
    a
}

#[inline(always)]
fn union(parent: &mut [u32], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    // The smaller index becomes the root, so parents never point forward.
    match ra.cmp(&rb) {
        std::cmp::Ordering::Less => parent[rb] = ra as u32,
        std::cmp::Ordering::Greater => parent[ra] = rb as u32,
        std::cmp::Ordering::Equal => {}
    }
}

/// Running statistics of one component.
#[derive(Clone, Copy)]
struct Acc {
    first: PixelCoord,
    area: u64,
    sum_x: u64,
    sum_y: u64,
    x_min: usize,
    x_max: usize,
    y_min: usize,
    y_max: usize,
}

impl Acc {
    fn new(r: Run) -> Self {
        Self {
            first: PixelCoord {
                x: r.x_start,
                y: r.y,
            },
            area: 0,
            sum_x: 0,
            sum_y: 0,
            x_min: r.x_start,
            x_max: r.x_end - 1,
            y_min: r.y,
            y_max: r.y,
        }
    }

    fn add(&mut self, r: Run) {
        let n = (r.x_end - r.x_start) as u64;
        self.area += n;
        // Σ x over x_start ..= x_end − 1.
        self.sum_x += (r.x_start as u64 + r.x_end as u64 - 1) * n / 2;
        self.sum_y += r.y as u64 * n;
        self.x_min = self.x_min.min(r.x_start);
        self.x_max = self.x_max.max(r.x_end - 1);
        self.y_max = self.y_max.max(r.y);
    }

    fn blob(&self, label: u32) -> Blob {
        let a = self.area as f64;
        Blob {
            label,
            first_pixel: self.first,
            area: self.area as usize,
            bbox: BBox::from_pixel_range(self.x_min, self.y_min, self.x_max, self.y_max),
            centroid: Point::new(self.sum_x as f64 / a, self.sum_y as f64 / a),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn diagonal_pixels_join_only_with_eight_connectivity() {
        let m = array![[true, false], [false, true]];
        assert_eq!(
            connected_components(m.view(), Connectivity::Four)
                .blobs
                .len(),
            2
        );
        let c = connected_components(m.view(), Connectivity::Eight);
        assert_eq!(c.blobs.len(), 1);
        assert_eq!(c.labels, array![[1u32, 0], [0, 1]]);
        assert_eq!(c.blobs[0].centroid, Point::new(0.5, 0.5));
    }

    #[test]
    fn u_shape_merges_late_and_keeps_canonical_order() {
        // The right arm starts a second set that merges into the first on the bottom row.
        let m = array![
            [true, false, true, false, true],
            [true, false, true, false, false],
            [true, true, true, false, false],
        ];
        let c = connected_components(m.view(), Connectivity::Four);
        assert_eq!(c.blobs.len(), 2);
        assert_eq!(c.blobs[0].first_pixel, PixelCoord { x: 0, y: 0 });
        assert_eq!(c.blobs[0].area, 7);
        assert_eq!(c.blobs[1].first_pixel, PixelCoord { x: 4, y: 0 });
        assert_eq!(c.labels[[2, 2]], 1);
        assert_eq!(c.labels[[0, 4]], 2);
    }

    #[test]
    fn crops_are_padded() {
        let m = array![
            [false, false, false],
            [false, true, true],
            [false, false, true]
        ];
        let rc = label_runs(m.view(), Connectivity::Eight);
        let (crop, off) = rc.blob_crop(1, 1);
        assert_eq!(off, (0, 0));
        assert_eq!(
            crop,
            array![
                [false, false, false, false],
                [false, true, true, false],
                [false, false, true, false],
                [false, false, false, false],
            ]
        );
    }

    #[test]
    fn runs_of_wide_rows_match_a_naive_scan() {
        // Rows wider than one 64-pixel word, with runs across word boundaries.
        let mut state = 12345u64;
        for w in [1usize, 7, 8, 63, 64, 65, 127, 128, 129, 200] {
            for density in [1u64, 5, 9] {
                let row: Vec<bool> = (0..w)
                    .map(|_| {
                        state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                        (state >> 60) < density
                    })
                    .collect();
                let mut naive = Vec::new();
                let mut x = 0;
                while x < w {
                    if row[x] {
                        let s = x;
                        while x < w && row[x] {
                            x += 1;
                        }
                        naive.push((s, x));
                    } else {
                        x += 1;
                    }
                }
                let (mut runs, mut parent) = (Vec::new(), Vec::new());
                push_runs(&row, 3, &mut runs, &mut parent);
                let got: Vec<_> = runs.iter().map(|r| (r.x_start, r.x_end)).collect();
                assert_eq!(got, naive, "width {w}, density {density}");
                assert!(runs.iter().all(|r| r.y == 3));
            }
        }
        assert_eq!(pack_bits(&[true, false, true]), 0b101);
        let mut full = [true; 64];
        assert_eq!(pack_bits(&full), u64::MAX);
        full[63] = false;
        assert_eq!(pack_bits(&full), u64::MAX >> 1);
    }

    #[test]
    fn dispatched_and_baseline_pass_one_agree() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for (h, w) in [(1, 1), (1, 70), (70, 1), (13, 129), (40, 64)] {
            for density in [1u64, 6, 12, 16] {
                let m = Array2::from_shape_fn((h, w), |_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state >> 60) < density
                });
                for conn in [Connectivity::Four, Connectivity::Eight] {
                    let k = || RunsAndUnions {
                        mask: m.view(),
                        conn,
                    };
                    let fast = rocktrack_kernels::simd::dispatch(k());
                    let plain = rocktrack_kernels::simd::dispatch_baseline(k());
                    assert_eq!(fast, plain, "{h}x{w} density {density} {conn:?}");
                }
            }
        }
    }

    #[test]
    fn levels_above_match_binarize_then_label() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for (h, w) in [
            (1, 1),
            (3, 63),
            (5, 64),
            (7, 65),
            (13, 129),
            (40, 200),
            (9, 640),
        ] {
            // Noise (many short runs), smooth ramps (long runs across words) and a constant.
            let noise = Array2::from_shape_fn((h, w), |_| (next() >> 56) as u8);
            let ramp = Array2::from_shape_fn((h, w), |(y, x)| ((x * 3 + y * 5) % 256) as u8);
            let flat = Array2::from_elem((h, w), 200u8);
            for levels in [&noise, &ramp, &flat] {
                for level in [0u8, 1, 100, 199, 200, 254, 255] {
                    let mask = levels.map(|&v| v > level);
                    for conn in [Connectivity::Four, Connectivity::Eight] {
                        let want = label_runs(mask.view(), conn);
                        let (got_mask, got) =
                            RunComponents::of_levels_above(levels.view(), level, conn);
                        assert_eq!(got_mask, mask, "{h}x{w} level {level}");
                        assert_eq!(got, want, "{h}x{w} level {level} {conn:?}");
                        let k = || LevelsAbove {
                            // Invariant: a fresh array is in standard order.
                            levels: levels.as_slice().expect("standard order"),
                            dim: (h, w),
                            level,
                            conn,
                        };
                        let fast = rocktrack_kernels::simd::dispatch_avx2(k());
                        let plain = rocktrack_kernels::simd::dispatch_portable(k());
                        assert_eq!(fast, plain, "{h}x{w} level {level} {conn:?}");
                    }
                }
            }
            // A view in another memory order takes the plain path.
            let t = noise.t();
            let (m, rc) = RunComponents::of_levels_above(t, 127, Connectivity::Eight);
            let mask = t.map(|&v| v > 127);
            assert_eq!(m, mask);
            assert_eq!(rc, label_runs(mask.view(), Connectivity::Eight));
        }
    }

    #[test]
    fn non_standard_layout_masks() {
        let m = array![[true, false, false], [true, false, true]];
        let t = m.t();
        let c = connected_components(t, Connectivity::Four);
        assert_eq!(c.blobs.len(), 2);
        assert_eq!(c.labels, array![[1u32, 1], [0, 0], [0, 2]]);
    }
}
