//! Suzuki–Abe border following with OpenCV's `findContours` output conventions.
//!
//! Suzuki & Abe, "Topological structural analysis of digitized binary images by border
//! following", CVGIP 30(1):32–46, 1985 (Algorithm 1 with the full border hierarchy, Algorithm 2
//! for the outermost borders only); spec §2.4. Conventions are those of OpenCV ≥ 3.2
//! (`cv::findContours`): foreground is 8-connected and background 4-connected, the image is
//! surrounded by an implicit 1-pixel background frame (so blobs touching the image edge get
//! complete borders), contour points are foreground pixel centres, outer borders start at their
//! top-most-then-left-most pixel and run counter-clockwise on screen (down the left side first),
//! hole borders start at the pixel just left of the hole's first pixel in raster order and run
//! clockwise. Borders are listed in reverse order of discovery (see [`find_contours`]).
//!
//! Internally the mask is copied once into a padded label image (one flat `Vec` with a stride,
//! neighbour offsets precomputed) on which the follower writes Suzuki–Abe's ±NBD marks.

use ndarray::ArrayView2;
use serde::{Deserialize, Serialize};

use crate::{ContourError, PixelPoint};

/// Which borders [`find_contours`] returns and how it links them (OpenCV's `RETR_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RetrievalMode {
    /// Only the outer borders of components that no border encloses (`RETR_EXTERNAL`): holes and
    /// everything inside them are ignored. Siblings are linked by `next`/`previous`. The default.
    #[default]
    External,
    /// Every border, no nesting (`RETR_LIST`); siblings linked by `next`/`previous`.
    List,
    /// Two levels (`RETR_CCOMP`): every outer border at the top level, each hole under the outer
    /// border that directly encloses it (islands inside holes are top level again).
    #[serde(rename = "ccomp")]
    CComp,
    /// The full Suzuki–Abe nesting tree (`RETR_TREE`).
    Tree,
}

/// How border points are stored (OpenCV's `CHAIN_APPROX_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ChainApprox {
    /// Every border pixel; consecutive points are 8-neighbours (`CHAIN_APPROX_NONE`). The
    /// default.
    #[default]
    None,
    /// Only the points where the step direction changes, the closing step from the last point to
    /// the first included (`CHAIN_APPROX_SIMPLE`). Polygon moments are unchanged.
    Simple,
}

/// Whether a border separates a component from the region around it or from a hole in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BorderKind {
    /// The outer border of an 8-connected foreground component (counter-clockwise on screen).
    Outer,
    /// The border between a component and a 4-connected hole inside it (clockwise on screen).
    Hole,
}

/// One border with its place in the hierarchy. All links are indices into the `Vec` returned by
/// [`find_contours`]; `None` where OpenCV writes −1.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Contour {
    /// Border pixels in OpenCV's order (see [`ChainApprox`]).
    pub points: Vec<PixelPoint>,
    /// Outer or hole border.
    pub kind: BorderKind,
    /// The enclosing contour (always `None` for `External` and `List`).
    pub parent: Option<usize>,
    /// The first contour directly inside this one (always `None` for `External` and `List`).
    pub first_child: Option<usize>,
    /// The next contour with the same parent.
    pub next: Option<usize>,
    /// The previous contour with the same parent.
    pub previous: Option<usize>,
}

/// All borders of the foreground (`true`) pixels of `mask` (indexed `[y, x]`), exactly as
/// OpenCV's `cv::findContours(mask, mode, method)` with OpenCV ≥ 3.2 semantics: the same points,
/// start points, output order and hierarchy.
///
/// Output order: borders are listed in reverse order of discovery by the raster scan. For
/// `External` and `List` that is the whole rule; for `Tree` and `CComp` the list is a
/// depth-first walk in which every contour comes before its subtree and siblings (including the
/// top-level contours) appear in reverse discovery order. `External` uses Suzuki–Abe's
/// Algorithm 2 (see [`outer_contours`]); the other modes Algorithm 1.
pub fn find_contours(
    mask: ArrayView2<'_, bool>,
    mode: RetrievalMode,
    approx: ChainApprox,
) -> Vec<Contour> {
    match mode {
        RetrievalMode::External => outer_contours(mask, approx),
        RetrievalMode::List | RetrievalMode::CComp | RetrievalMode::Tree => {
            let borders = algorithm_1(mask, approx);
            arrange(borders, mode)
        }
    }
}

/// The outer borders of the top-level components of `mask` (those no other border encloses), by
/// Suzuki–Abe's Algorithm 2, which follows only outermost borders and never enters holes.
/// Identical to `find_contours(mask, RetrievalMode::External, approx)`: reverse discovery
/// order, `next`/`previous` linking consecutive contours, `parent` and `first_child` `None`.
pub fn outer_contours(mask: ArrayView2<'_, bool>, approx: ChainApprox) -> Vec<Contour> {
    let mut img = PaddedImage::<u8>::from_mask(mask);
    let mut found: Vec<Vec<PixelPoint>> = Vec::new();
    let (w, stride) = (img.width, img.stride);
    for y in 1..=img.height {
        let row_start = y * stride;
        // LNBD of Algorithm 2: the last mark met on this row; "outside" at the row start.
        let mut outside = true;
        let mut x = 1;
        while x <= w {
            let idx = row_start + x;
            // Skip runs quickly: background when outside, unmarked interior always.
            let v = img.data[idx];
            if v == 0 || v == 1 {
                if v == 1 && outside && img.data[idx - 1] == 0 {
                    // An unvisited pixel with a background left neighbour, met outside every
                    // traced border: the start of an outermost border.
                    let mut points = Vec::new();
                    let pt = PixelPoint::new((x - 1) as i32, (y - 1) as i32);
                    follow(&mut img, idx, pt, false, approx, &mut points);
                    found.push(points);
                    // The follower always marks its start pixel; handle it as marked below.
                    continue;
                }
                x = skip_run(&img.data, idx, row_start + w + 1, v) - row_start;
                continue;
            }
            outside = v == MARK_NEG;
            x += 1;
        }
    }
    found.reverse();
    let n = found.len();
    found
        .into_iter()
        .enumerate()
        .map(|(i, points)| Contour {
            points,
            kind: BorderKind::Outer,
            parent: None,
            first_child: None,
            next: (i + 1 < n).then_some(i + 1),
            previous: i.checked_sub(1),
        })
        .collect()
}

/// The outer border of the single blob whose first pixel in raster order (top-most, then
/// left-most) is `start`, traced directly on `mask` without copying or scanning it: the cost is
/// proportional to the border length. The points are those `find_contours` returns for that
/// blob's outer border (any mode), so a shape detector that already has connected components can
/// get each blob's contour without a second full-image pass.
///
/// "Blob" means the 8-connected foreground component containing `start` (what the follower
/// sees); a 4-connected component that touches another diagonally must be traced in a mask
/// holding it alone. The walk needs no marks, so `mask` is only read; a view that is not in
/// standard (row-major, contiguous) layout is copied first.
///
/// # Errors
/// [`ContourError::StartOutOfBounds`], [`ContourError::StartIsBackground`], or
/// [`ContourError::StartNotFirstPixel`] when a left, upper-left, upper or upper-right neighbour
/// of `start` is foreground (then `start` is not the first pixel of its blob).
pub fn trace_outer_border(
    mask: ArrayView2<'_, bool>,
    start: PixelPoint,
    approx: ChainApprox,
) -> Result<Vec<PixelPoint>, ContourError> {
    let (height, width) = mask.dim();
    let (x, y) = (start.x, start.y);
    if x < 0 || y < 0 || x as usize >= width || y as usize >= height {
        return Err(ContourError::StartOutOfBounds {
            x,
            y,
            width,
            height,
        });
    }
    let contiguous = mask.as_standard_layout();
    // Invariant: a standard-layout array has a contiguous row-major slice.
    let data = contiguous
        .as_slice()
        .expect("standard layout is contiguous");
    let mut view = MaskView {
        data,
        width,
        height,
    };
    if !view.is_fg(x, y) {
        return Err(ContourError::StartIsBackground { x, y });
    }
    for (nx, ny) in [(x - 1, y), (x - 1, y - 1), (x, y - 1), (x + 1, y - 1)] {
        if view.is_fg(nx, ny) {
            return Err(ContourError::StartNotFirstPixel { x, y, nx, ny });
        }
    }
    let mut points = Vec::new();
    let i0 = y as usize * width + x as usize;
    follow(&mut view, i0, start, false, approx, &mut points);
    Ok(points)
}

/// A border found by Algorithm 1, in discovery order.
struct Border {
    points: Vec<PixelPoint>,
    kind: BorderKind,
    /// Index (discovery order) of the parent border; `None` for the image frame.
    parent: Option<usize>,
}

/// Suzuki–Abe Algorithm 1 on a padded `i32` label image: every border with its parent.
fn algorithm_1(mask: ArrayView2<'_, bool>, approx: ChainApprox) -> Vec<Border> {
    let mut img = PaddedImage::<i32>::from_mask(mask);
    let mut borders: Vec<Border> = Vec::new();
    // Border number NBD; 1 is the frame, border k (0-based discovery index) is NBD k + 2.
    let mut nbd: i32 = 1;
    let (w, stride) = (img.width, img.stride);
    for y in 1..=img.height {
        let row_start = y * stride;
        let mut lnbd: i32 = 1;
        let mut x = 1;
        while x <= w {
            let idx = row_start + x;
            let v = img.data[idx];
            if v == 0 {
                x = skip_run(&img.data, idx, row_start + w + 1, 0) - row_start;
                continue;
            }
            let kind = if v == 1 && img.data[idx - 1] == 0 {
                Some(BorderKind::Outer)
            } else if v >= 1 && img.data[idx + 1] == 0 {
                if v > 1 {
                    lnbd = v;
                }
                Some(BorderKind::Hole)
            } else {
                None
            };
            if let Some(kind) = kind {
                nbd += 1;
                // The parent rule: same kind as border LNBD → share its parent; else it.
                let (prev_kind, prev_parent, prev_idx) = if lnbd == 1 {
                    (BorderKind::Hole, None, None)
                } else {
                    let b = (lnbd - 2) as usize;
                    (borders[b].kind, borders[b].parent, Some(b))
                };
                let parent = if prev_kind == kind {
                    prev_parent
                } else {
                    prev_idx
                };
                img.nbd = nbd;
                let mut points = Vec::new();
                let pt = PixelPoint::new((x - 1) as i32, (y - 1) as i32);
                follow(
                    &mut img,
                    idx,
                    pt,
                    kind == BorderKind::Hole,
                    approx,
                    &mut points,
                );
                borders.push(Border {
                    points,
                    kind,
                    parent,
                });
            }
            let v = img.data[idx];
            if v != 1 {
                lnbd = v.abs();
                x += 1;
            } else {
                // Interior 1s start nothing and leave LNBD alone; jump to the run's last pixel,
                // which may still start a hole border.
                let run_end = skip_run(&img.data, idx, row_start + w + 1, 1);
                x = (run_end - row_start - 1).max(x + 1);
            }
        }
    }
    borders
}

/// Orders Algorithm 1's borders and links them as OpenCV does for `mode`.
fn arrange(borders: Vec<Border>, mode: RetrievalMode) -> Vec<Contour> {
    let n = borders.len();
    if mode == RetrievalMode::List || mode == RetrievalMode::External {
        return borders
            .into_iter()
            .rev()
            .enumerate()
            .map(|(i, b)| Contour {
                points: b.points,
                kind: b.kind,
                parent: None,
                first_child: None,
                next: (i + 1 < n).then_some(i + 1),
                previous: i.checked_sub(1),
            })
            .collect();
    }
    // Tree parents (discovery indices); CComp lifts every outer border to the top level.
    let parents: Vec<Option<usize>> = borders
        .iter()
        .map(|b| match (mode, b.kind) {
            (RetrievalMode::CComp, BorderKind::Outer) => None,
            _ => b.parent,
        })
        .collect();
    // Children in reverse discovery order; index n stands for the virtual root.
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); n + 1];
    for (k, p) in parents.iter().enumerate().rev() {
        children[p.unwrap_or(n)].push(k);
    }
    // Depth-first preorder walk.
    let mut order = Vec::with_capacity(n);
    let mut stack: Vec<usize> = children[n].iter().rev().copied().collect();
    while let Some(k) = stack.pop() {
        order.push(k);
        stack.extend(children[k].iter().rev().copied());
    }
    let mut out_idx = vec![0usize; n];
    for (i, &k) in order.iter().enumerate() {
        out_idx[k] = i;
    }
    let mut links = vec![(None, None, None); n]; // (first_child, next, previous) by discovery index
    for list in &children {
        for (j, &k) in list.iter().enumerate() {
            links[k].1 = list.get(j + 1).map(|&s| out_idx[s]);
            links[k].2 = j.checked_sub(1).map(|pj| out_idx[list[pj]]);
        }
    }
    for k in 0..n {
        links[k].0 = children[k].first().map(|&c| out_idx[c]);
    }
    let mut slots: Vec<Option<Border>> = borders.into_iter().map(Some).collect();
    order
        .iter()
        .map(|&k| {
            // Invariant: `order` is a permutation of 0..n, so each slot is taken once.
            let b = slots[k].take().expect("each border is visited once");
            Contour {
                points: b.points,
                kind: b.kind,
                parent: parents[k].map(|p| out_idx[p]),
                first_child: links[k].0,
                next: links[k].1,
                previous: links[k].2,
            }
        })
        .collect()
}

/// Direction codes: 0 = +x, then counter-clockwise on screen in 45° steps (2 = up, 4 = left,
/// 6 = down), as OpenCV's chain codes.
const CODE_DELTAS: [(i32, i32); 8] = [
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// Mark of Algorithm 2 for a border pixel whose right neighbour was examined and is 0.
const MARK_NEG: u8 = 3;
/// Mark of Algorithm 2 for any other border pixel.
const MARK_POS: u8 = 2;

/// A raster the border follower walks on.
trait Raster {
    /// A pixel position.
    type Pos: Copy + Eq;
    /// The neighbour of `p` in direction `dir` (0..8); only called towards foreground pixels.
    fn step(&self, p: Self::Pos, dir: usize) -> Self::Pos;
    /// Whether the neighbour of `p` (at coordinates `pt`) in direction `dir` is foreground
    /// (positions off the image are background).
    fn probe(&self, p: Self::Pos, pt: PixelPoint, dir: usize) -> bool;
    /// Suzuki–Abe's marking step at the current pixel: −NBD when its right neighbour was
    /// examined and is 0, else NBD if it is still unvisited.
    fn mark(&mut self, p: Self::Pos, right_is_zero: bool);
}

/// The follower (Suzuki–Abe steps 3.1–3.5), in OpenCV's formulation: starting at `i0`, whose
/// left (outer border) or right (hole border) neighbour is background, append the border's
/// points to `out` starting with `pt` (the coordinates of `i0`).
///
/// The neighbour searches are plain probe loops: contours are mostly smooth, so the exit branch
/// predicts well and the processor runs ahead (a branch-free search on an 8-bit neighbourhood
/// mask measured 1.5× slower because it serialises every step on the loads).
fn follow<R: Raster>(
    img: &mut R,
    i0: R::Pos,
    mut pt: PixelPoint,
    hole: bool,
    approx: ChainApprox,
    out: &mut Vec<PixelPoint>,
) {
    // 3.1: clockwise search (decreasing codes) from the background neighbour for the first
    // foreground pixel i1.
    let start_pt = pt;
    let s_end0: usize = if hole { 0 } else { 4 };
    let mut s = s_end0;
    loop {
        s = (s + 7) & 7;
        if s == s_end0 || img.probe(i0, pt, s) {
            break;
        }
    }
    if s == s_end0 {
        // Single-pixel component (the s_end0 neighbour is background by the start rule).
        img.mark(i0, true);
        out.push(pt);
        return;
    }
    let i1 = img.step(i0, s);
    let simple = approx == ChainApprox::Simple;
    let mut prev_s = s ^ 4;
    let mut i3 = i0;
    loop {
        // 3.3: counter-clockwise search from just after the previous pixel (direction s);
        // it ends at the previous pixel itself at the latest (unwrapped direction s + 8).
        loop {
            s += 1;
            if img.probe(i3, pt, s & 7) {
                break;
            }
        }
        // 3.4: the right neighbour (code 0 = 8) was examined and is 0 iff the search passed it.
        img.mark(i3, s >= 9);
        s &= 7;
        if !simple || s != prev_s {
            out.push(pt);
            prev_s = s;
        }
        let i4 = img.step(i3, s);
        let i3_was_i1 = i3 == i1;
        pt = offset(pt, s);
        // 3.5: back at the start, about to repeat the first step.
        if i4 == i0 && i3_was_i1 {
            break;
        }
        i3 = i4;
        s = (s + 4) & 7;
    }
    debug_assert_eq!(pt, start_pt);
}

/// `pt` moved one step in direction `dir`.
#[inline]
fn offset(pt: PixelPoint, dir: usize) -> PixelPoint {
    PixelPoint::new(pt.x + CODE_DELTAS[dir].0, pt.y + CODE_DELTAS[dir].1)
}

/// A copy of the mask with a 1-pixel background frame, stored row-major in one `Vec`.
struct PaddedImage<T> {
    data: Vec<T>,
    /// Width of the mask (without the frame).
    width: usize,
    /// Height of the mask (without the frame).
    height: usize,
    /// Row stride of `data`: `width + 2`.
    stride: usize,
    /// Neighbour offsets in direction-code order.
    deltas: [isize; 8],
    /// Current border number NBD (Algorithm 1 only).
    nbd: i32,
}

/// Label types of the padded image: 0 background, 1 unvisited foreground, then marks.
trait Label: Copy + Eq {
    const ZERO: Self;
    /// 1 for foreground, 0 for background.
    fn from_bool(v: bool) -> Self;
    /// The first index `≥ from` in `data` whose label differs from `value` (or `data.len()`).
    fn skip_run(data: &[Self], from: usize, value: Self) -> usize;
}

impl Label for u8 {
    const ZERO: Self = 0;

    #[inline]
    fn from_bool(v: bool) -> Self {
        u8::from(v)
    }

    /// Thirty-two labels per step, as four little-endian words XORed with the repeated value;
    /// in the first non-zero word the lowest set bit lies in the first differing byte.
    #[inline]
    fn skip_run(data: &[u8], from: usize, value: u8) -> usize {
        let pattern = u64::from_le_bytes([value; 8]);
        let diff_at = |i: usize| {
            let mut word = [0u8; 8];
            word.copy_from_slice(&data[i..i + 8]);
            u64::from_le_bytes(word) ^ pattern
        };
        let mut i = from;
        while i + 32 <= data.len() {
            let d = [diff_at(i), diff_at(i + 8), diff_at(i + 16), diff_at(i + 24)];
            if d[0] | d[1] | d[2] | d[3] != 0 {
                break;
            }
            i += 32;
        }
        while i + 8 <= data.len() {
            let diff = diff_at(i);
            if diff != 0 {
                return i + (diff.trailing_zeros() / 8) as usize;
            }
            i += 8;
        }
        while i < data.len() && data[i] == value {
            i += 1;
        }
        i
    }
}

impl Label for i32 {
    const ZERO: Self = 0;

    #[inline]
    fn from_bool(v: bool) -> Self {
        i32::from(v)
    }

    #[inline]
    fn skip_run(data: &[i32], from: usize, value: i32) -> usize {
        data[from..]
            .iter()
            .position(|&v| v != value)
            .map_or(data.len(), |k| from + k)
    }
}

impl<T: Label> PaddedImage<T> {
    fn from_mask(mask: ArrayView2<'_, bool>) -> Self {
        let (height, width) = mask.dim();
        let stride = width + 2;
        // Built by appending (no zero-fill of the interior): top frame row, then each mask row
        // between two frame pixels, then the bottom frame row.
        let mut data = Vec::with_capacity(stride * (height + 2));
        data.resize(stride + 1, T::ZERO);
        for row in mask.rows() {
            match row.as_slice() {
                Some(src) => data.extend(src.iter().map(|&v| T::from_bool(v))),
                None => data.extend(row.iter().map(|&v| T::from_bool(v))),
            }
            data.extend([T::ZERO, T::ZERO]);
        }
        data.resize(stride * (height + 2), T::ZERO);
        let s = stride as isize;
        Self {
            data,
            width,
            height,
            stride,
            deltas: [1, 1 - s, -s, -s - 1, -1, s - 1, s, s + 1],
            nbd: 2,
        }
    }
}

impl Raster for PaddedImage<u8> {
    type Pos = usize;

    #[inline]
    fn step(&self, p: usize, dir: usize) -> usize {
        p.wrapping_add_signed(self.deltas[dir])
    }

    #[inline]
    fn probe(&self, p: usize, _pt: PixelPoint, dir: usize) -> bool {
        self.data[p.wrapping_add_signed(self.deltas[dir])] != 0
    }

    #[inline]
    fn mark(&mut self, p: usize, right_is_zero: bool) {
        let v = &mut self.data[p];
        if right_is_zero {
            *v = MARK_NEG;
        } else if *v == 1 {
            *v = MARK_POS;
        }
    }
}

impl Raster for PaddedImage<i32> {
    type Pos = usize;

    #[inline]
    fn step(&self, p: usize, dir: usize) -> usize {
        p.wrapping_add_signed(self.deltas[dir])
    }

    #[inline]
    fn probe(&self, p: usize, _pt: PixelPoint, dir: usize) -> bool {
        self.data[p.wrapping_add_signed(self.deltas[dir])] != 0
    }

    #[inline]
    fn mark(&mut self, p: usize, right_is_zero: bool) {
        let v = &mut self.data[p];
        if right_is_zero {
            *v = -self.nbd;
        } else if *v == 1 {
            *v = self.nbd;
        }
    }
}

/// The unpadded mask itself (row-major, contiguous), for tracing one border without marks.
struct MaskView<'a> {
    data: &'a [bool],
    width: usize,
    height: usize,
}

impl MaskView<'_> {
    /// Whether `(x, y)` is a foreground pixel of the mask (off the mask: background).
    #[inline]
    fn is_fg(&self, x: i32, y: i32) -> bool {
        x >= 0
            && y >= 0
            && (x as usize) < self.width
            && (y as usize) < self.height
            && self.data[y as usize * self.width + x as usize]
    }
}

impl Raster for MaskView<'_> {
    type Pos = usize;

    #[inline]
    fn step(&self, p: usize, dir: usize) -> usize {
        let (dx, dy) = CODE_DELTAS[dir];
        p.wrapping_add_signed(dx as isize + dy as isize * self.width as isize)
    }

    #[inline]
    fn probe(&self, p: usize, pt: PixelPoint, dir: usize) -> bool {
        let (dx, dy) = CODE_DELTAS[dir];
        let (x, y) = (pt.x + dx, pt.y + dy);
        // Unsigned comparisons reject negative coordinates too.
        (x as u32 as usize) < self.width
            && (y as u32 as usize) < self.height
            && self.data[p.wrapping_add_signed(dx as isize + dy as isize * self.width as isize)]
    }

    #[inline]
    fn mark(&mut self, _p: usize, _right_is_zero: bool) {}
}

/// The first index in `from..end` whose value differs from `value` (or `end`).
#[inline]
fn skip_run<T: Label>(data: &[T], from: usize, end: usize, value: T) -> usize {
    T::skip_run(&data[..end], from, value)
}
