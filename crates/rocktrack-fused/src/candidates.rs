//! Candidate regions (issue #17, step 2): the frame is detrended by a robust large-scale
//! background, so that thresholds are relative to the local soil rather than the whole
//! frame, and thresholded at a few multiples of its noise scale into bright regions (lit
//! faces), dark regions (shadowed faces and cast shadows) and merged regions (bright and
//! dark parts within a small dilation of each other: a rock with its shading and shadow).
//! Saliency ROIs at a fine map level add a third cue. Every candidate keeps its pixel runs,
//! so features are computed on its own pixels, not only on its box.

use ndarray::{Array2, ArrayView2, Zip};

use rocktrack_core::{BBox, Mask, Point};
use rocktrack_segment::{Connectivity, Run, label_runs};

use crate::FusedParams;
use crate::integral::Integral;

/// Where a candidate came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CandidateKind {
    /// Bright and dark pixels above a threshold within a small dilation of each other.
    Merged,
    /// A merged region whose dark pixels are kept only near its bright part (a rock without
    /// the far end of its cast shadow).
    Trimmed,
    /// Pixels brighter than the local background by the threshold.
    Bright,
    /// Pixels darker than the local background by the threshold.
    Dark,
    /// A saliency ROI (Otsu on S at a fine level).
    Saliency,
    /// Pixels whose chromaticity differs from the local background's by the threshold
    /// (colour frames only): a grey rock on reddish dust that has the dust's brightness.
    Chroma,
}

impl CandidateKind {
    /// A numeric code for the verifier's feature vector.
    pub fn code(self) -> f64 {
        match self {
            CandidateKind::Merged => 0.0,
            CandidateKind::Bright => 1.0,
            CandidateKind::Dark => 2.0,
            CandidateKind::Saliency => 3.0,
            CandidateKind::Trimmed => 4.0,
            CandidateKind::Chroma => 5.0,
        }
    }
}

/// One candidate region of a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Which cue produced it.
    pub kind: CandidateKind,
    /// The threshold (in σ) that produced it; 0 for saliency ROIs.
    pub threshold_sigma: f64,
    /// Tight box of its pixels.
    pub bbox: BBox,
    /// Mean pixel-centre coordinate of its pixels.
    pub centroid: Point,
    /// Number of pixels.
    pub area: f64,
    /// Its pixels as horizontal runs in raster order, on the working (reduced) frame.
    pub(crate) runs: Vec<Run>,
    /// The working frame's reduction factor: `runs` are in pixels of the frame reduced by it,
    /// `bbox`, `centroid` and `area` in frame pixels.
    pub scale: usize,
}

impl Candidate {
    /// Its pixels as horizontal runs in raster order, on the working frame (see `scale`).
    pub fn runs(&self) -> &[Run] {
        &self.runs
    }
}

/// The frame prepared for candidate search and features: grey image, robust background,
/// detrended image, noise scale and summed-area tables.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// 8-bit grey image (OpenCV weights).
    pub grey: Array2<u8>,
    /// Robust large-scale background, `[0, 255]`.
    pub background: Array2<f32>,
    /// `grey − background`.
    pub detrended: Array2<f32>,
    /// Robust noise scale of `detrended` over ground pixels (≥ 1 grey level).
    pub sigma: f64,
    pub(crate) sum_grey: Integral,
    pub(crate) sum_grey2: Integral,
    pub(crate) sum_grad: Integral,
    /// Pixels above / below the first threshold (bright / dark parts of the whole frame).
    pub(crate) sum_bright: Integral,
    pub(crate) sum_dark: Integral,
    /// The chromaticity plane of a colour frame (see [`Prepared::with_chroma`]).
    pub(crate) chroma: Option<Chroma>,
}

/// A frame's chromaticity `128 + 510 · (R − B) / (R + G + B + 30)` (8 bits, saturated),
/// detrended like the grey image. The ratio does not change with illumination, so shading
/// and shadows do not move it; the +30 keeps it quiet in the darkest pixels.
#[derive(Debug, Clone)]
pub(crate) struct Chroma {
    /// Chromaticity minus its robust large-scale background.
    pub detrended: Array2<f32>,
    /// Robust noise scale of `detrended` over ground pixels (≥ 1 level).
    pub sigma: f64,
    /// Summed-area table of the chromaticity.
    pub sum: Integral,
}

/// The chromaticity plane (see [`Chroma`]) of an RGB frame reduced by `f × f` block means
/// like [`reduce_u8`]: the chromaticity of each block's mean colour, rounded half up.
///
/// # Panics
/// If `f` is not a power of two (the working factor always is).
pub(crate) fn chroma_u8(frame: &rocktrack_core::RgbFrame, f: usize) -> Array2<u8> {
    assert!(f.is_power_of_two(), "reduction factor {f}");
    let shift = f.trailing_zeros();
    let (h, w) = frame.dim();
    let (rh, rw) = (h.div_ceil(f), w.div_ceil(f));
    let mut values = Vec::with_capacity(rh * rw);
    let mut sums = vec![[0.0f32; 3]; rw];
    let (mut br, mut bg, mut bb) = (Vec::new(), Vec::new(), Vec::new());
    for by in 0..rh {
        sums.fill([0.0; 3]);
        let rows = by * f..((by + 1) * f).min(h);
        let n_rows = rows.len();
        for y in rows {
            let r = rocktrack_core::row_slice(frame.r(), y, &mut br);
            let g = rocktrack_core::row_slice(frame.g(), y, &mut bg);
            let b = rocktrack_core::row_slice(frame.b(), y, &mut bb);
            for (x, ((&r, &g), &b)) in r.iter().zip(g).zip(b).enumerate() {
                let s = &mut sums[x >> shift];
                s[0] += r;
                s[1] += g;
                s[2] += b;
            }
        }
        for (bx, s) in sums.iter().enumerate() {
            let n = (n_rows * (((bx + 1) * f).min(w) - bx * f)) as f32;
            let (r, g, b) = (s[0] / n, s[1] / n, s[2] / n);
            let v = 128.0 + 510.0 * (r - b) / (r + g + b + 30.0).max(1.0);
            // Half up; NaN (a NaN pixel) saturates to 0.
            values.push((v.clamp(0.0, 255.0) + 0.5) as u8);
        }
    }
    // Invariant: `values` holds `rh · rw` values.
    Array2::from_shape_vec((rh, rw), values).expect("rh x rw values")
}

impl Prepared {
    /// Prepares `grey`; `ground` marks the pixels that count for the noise scale (the scene
    /// mask's complement).
    pub fn new(grey: Array2<u8>, ground: &Mask, params: &FusedParams) -> Self {
        let grey = standard_layout(grey);
        let (h, w) = grey.dim();
        let (background, detrended, sigma) = detrend(&grey, ground, params);
        // Summed-area tables straight from the planes, in raster order (the frame is a
        // fresh standard-layout array, so `iter` is raster order).
        let values = || grey.iter().map(|&v| f64::from(v));
        let sum_grey = Integral::from_raster(h, w, values());
        let sum_grey2 = Integral::from_raster(h, w, values().map(|v| v * v));
        // Mean absolute central difference along x and y (replicated borders).
        // Invariant: `grey` was made standard layout above.
        let g = grey.as_slice().expect("standard layout");
        let grad = (0..h).flat_map(|y| {
            let (up, down) = (y.saturating_sub(1) * w, (y + 1).min(h - 1) * w);
            let row = &g[y * w..(y + 1) * w];
            (0..w).map(move |x| {
                let gx = f64::from(row[(x + 1).min(w - 1)]) - f64::from(row[x.saturating_sub(1)]);
                let gy = f64::from(g[down + x]) - f64::from(g[up + x]);
                0.5 * (gx.abs() + gy.abs())
            })
        });
        let sum_grad = Integral::from_raster(h, w, grad);
        let t = (params.thresholds_sigma[0] * sigma) as f32;
        let side = |bright: bool| {
            detrended
                .iter()
                .zip(ground.iter())
                .map(move |(&d, &g)| f64::from(u8::from(g && if bright { d > t } else { d < -t })))
        };
        let (sum_bright, sum_dark) = (
            Integral::from_raster(h, w, side(true)),
            Integral::from_raster(h, w, side(false)),
        );
        Self {
            chroma: None,
            sum_bright,
            sum_dark,
            sum_grey,
            sum_grey2,
            sum_grad,
            grey,
            background,
            detrended,
            sigma,
        }
    }

    /// Adds the chromaticity plane of a colour frame (same shape as the grey image; see
    /// [`chroma_u8`]): candidates and features then use colour as well as brightness.
    ///
    /// # Panics
    /// If `chroma` has another shape than the grey image.
    pub(crate) fn with_chroma(
        mut self,
        chroma: Array2<u8>,
        ground: &Mask,
        params: &FusedParams,
    ) -> Self {
        assert_eq!(
            chroma.dim(),
            self.dim(),
            "chroma plane of the frame's shape"
        );
        let chroma = standard_layout(chroma);
        let (h, w) = chroma.dim();
        let (_, detrended, sigma) = detrend(&chroma, ground, params);
        let sum = Integral::from_raster(h, w, chroma.iter().map(|&v| f64::from(v)));
        self.chroma = Some(Chroma {
            detrended,
            sigma,
            sum,
        });
        self
    }

    /// `(height, width)`.
    pub fn dim(&self) -> (usize, usize) {
        self.grey.dim()
    }
}

/// `plane` in standard layout (so `iter` is raster order).
fn standard_layout(plane: Array2<u8>) -> Array2<u8> {
    if plane.is_standard_layout() {
        plane
    } else {
        plane.as_standard_layout().into_owned()
    }
}

/// The robust large-scale background of `plane` (blocks of `params.background_block` of the
/// shorter side), `plane − background`, and the robust noise scale of that over `ground`.
fn detrend(
    plane: &Array2<u8>,
    ground: &Mask,
    params: &FusedParams,
) -> (Array2<f32>, Array2<f32>, f64) {
    let (h, w) = plane.dim();
    let block = ((h.min(w) as f64 * params.background_block).round() as usize).max(2);
    let bg = background(plane.view(), block);
    let mut detrended = Array2::<f32>::zeros((h, w));
    Zip::from(&mut detrended)
        .and(plane)
        .and(&bg)
        .for_each(|d, &v, &b| *d = f32::from(v) - b);
    let sigma = noise_sigma(detrended.view(), ground);
    (bg, detrended, sigma)
}

/// Every candidate of a prepared frame, deduplicated (identical boxes keep the first, in the
/// order merged, trimmed, bright, dark, chroma, saliency).
pub(crate) fn collect(
    prep: &Prepared,
    ground: &Mask,
    saliency_mask: Option<&Mask>,
    params: &FusedParams,
    factor: usize,
) -> Vec<Candidate> {
    let (h, w) = prep.dim();
    let n_px = (h * w) as f64;
    let min_area = (params.min_area_px as f64 / (factor * factor) as f64)
        .ceil()
        .max(4.0);
    let max_area = (params.max_area_fraction * n_px).max(min_area);
    let radius = ((h.min(w) as f64 / 240.0).round() as usize).max(1);
    let mut out = Vec::new();
    let mut push = |kind, k: f64, groups: Vec<Vec<Run>>| {
        for runs in groups {
            if let Some(c) = candidate(kind, k, runs)
                && c.area >= min_area
                && c.area <= max_area
                && c.bbox.width >= 2.0
                && c.bbox.height >= 2.0
            {
                out.push(c);
            }
        }
    };
    for &k in &params.thresholds_sigma {
        let t = (k * prep.sigma) as f32;
        let mut bright = Mask::from_elem((h, w), false);
        let mut dark = Mask::from_elem((h, w), false);
        let mut both = Mask::from_elem((h, w), false);
        Zip::from(&mut bright)
            .and(&mut dark)
            .and(&mut both)
            .and(ground)
            .and(&prep.detrended)
            .for_each(|b, d, e, &g, &v| {
                *b = g && v > t;
                *d = g && v < -t;
                *e = *b || *d;
            });
        let merged = merged_regions(&both, radius);
        // A rock's box holds its lit and its shaded face but not its cast shadow, which lies
        // beyond them on the soil: variants keep the dark pixels near the bright part only.
        let mut trimmed = Vec::new();
        for runs in &merged {
            for reach in [0.5, 1.0] {
                if let Some(t) = trim_to_bright_part(runs, &prep.detrended, reach) {
                    trimmed.push(t);
                }
            }
        }
        push(CandidateKind::Merged, k, merged);
        push(CandidateKind::Trimmed, k, trimmed);
        push(CandidateKind::Bright, k, regions(&bright));
        push(CandidateKind::Dark, k, regions(&dark));
        if let Some(chroma) = &prep.chroma {
            let t = (k * chroma.sigma) as f32;
            let mut off = Mask::from_elem((h, w), false);
            Zip::from(&mut off)
                .and(ground)
                .and(&chroma.detrended)
                .for_each(|o, &g, &v| *o = g && v.abs() > t);
            push(CandidateKind::Chroma, k, regions(&off));
        }
    }
    if let Some(mask) = saliency_mask {
        let masked = mask & ground;
        push(CandidateKind::Saliency, 0.0, regions(&masked));
    }
    // Deduplicate identical boxes, then keep the largest `max_candidates`.
    let mut seen = std::collections::BTreeSet::new();
    out.retain(|c| {
        let key = (
            c.bbox.x as u32,
            c.bbox.y as u32,
            c.bbox.width as u32,
            c.bbox.height as u32,
        );
        seen.insert(key)
    });
    out
}

/// `img` reduced by `f × f` block means (rounded; partial blocks at the right and bottom
/// average the pixels they have).
pub(crate) fn reduce_u8(img: ArrayView2<'_, u8>, f: usize) -> Array2<u8> {
    if f == 1 {
        return img.to_owned();
    }
    let (h, w) = img.dim();
    if f == 2 && h % 2 == 0 && w % 2 == 0 {
        return reduce_u8_by_two(img);
    }
    reduce_u8_blocks(img, f)
}

/// [`reduce_u8`] for any frame and factor.
fn reduce_u8_blocks(img: ArrayView2<'_, u8>, f: usize) -> Array2<u8> {
    let (h, w) = img.dim();
    let (rh, rw) = (h.div_ceil(f), w.div_ceil(f));
    let mut values = Vec::with_capacity(rh * rw);
    let mut sums = vec![0u32; rw];
    let mut row_buf = Vec::new();
    for by in 0..rh {
        sums.fill(0);
        let rows = (by * f..((by + 1) * f).min(h)).len() as u32;
        for y in by * f..((by + 1) * f).min(h) {
            let row = rocktrack_core::row_slice(img, y, &mut row_buf);
            if f == 2 {
                let pairs = row.chunks_exact(2);
                let rest = pairs.remainder();
                for (s, p) in sums.iter_mut().zip(pairs) {
                    *s += u32::from(p[0]) + u32::from(p[1]);
                }
                if let [v] = rest {
                    sums[rw - 1] += u32::from(*v);
                }
            } else {
                for (x, &v) in row.iter().enumerate() {
                    sums[x / f] += u32::from(v);
                }
            }
        }
        for (bx, &s) in sums.iter().enumerate() {
            let n = rows * (((bx + 1) * f).min(w) - bx * f) as u32;
            values.push(((s + n / 2) / n) as u8);
        }
    }
    // Invariant: `values` holds `rh · rw` values.
    Array2::from_shape_vec((rh, rw), values).expect("rh x rw values")
}

/// [`reduce_u8`] by 2 of a frame of even height and width: every block is whole, so each
/// value is `(a + b + c + d + 2) / 4`, the same rounding as the general path.
fn reduce_u8_by_two(img: ArrayView2<'_, u8>) -> Array2<u8> {
    let (h, w) = img.dim();
    let (rh, rw) = (h / 2, w / 2);
    let mut values = vec![0u8; rh * rw];
    let (mut top, mut bottom) = (Vec::new(), Vec::new());
    for (by, dst) in values.chunks_exact_mut(rw.max(1)).enumerate().take(rh) {
        let a = rocktrack_core::row_slice(img, 2 * by, &mut top);
        let b = rocktrack_core::row_slice(img, 2 * by + 1, &mut bottom);
        for ((d, p), q) in dst.iter_mut().zip(a.chunks_exact(2)).zip(b.chunks_exact(2)) {
            let s = u16::from(p[0]) + u16::from(p[1]) + u16::from(q[0]) + u16::from(q[1]);
            *d = ((s + 2) / 4) as u8;
        }
    }
    // Invariant: `values` holds `rh · rw` values.
    Array2::from_shape_vec((rh, rw), values).expect("rh x rw values")
}

/// `mask` reduced by `f × f` blocks: a block is set when any of its pixels is.
pub(crate) fn reduce_mask_any(mask: &Mask, f: usize) -> Mask {
    if f == 1 {
        return mask.clone();
    }
    let (h, w) = mask.dim();
    let (rh, rw) = (h.div_ceil(f), w.div_ceil(f));
    let mut out = vec![false; rh * rw];
    let mut row_buf = Vec::new();
    for y in 0..h {
        let row = rocktrack_core::row_slice(mask.view(), y, &mut row_buf);
        let dst = &mut out[(y / f) * rw..(y / f + 1) * rw];
        for (x, &m) in row.iter().enumerate() {
            if m {
                dst[x / f] = true;
            }
        }
    }
    // Invariant: `out` holds `rh · rw` values.
    Array2::from_shape_vec((rh, rw), out).expect("rh x rw values")
}

/// Keeps the `max` largest candidates (ties by order), in their order.
pub(crate) fn cap(out: &mut Vec<Candidate>, max: usize) {
    if out.len() <= max {
        return;
    }
    let mut order: Vec<usize> = (0..out.len()).collect();
    order.sort_by(|&a, &b| out[b].area.total_cmp(&out[a].area).then(a.cmp(&b)));
    let mut keep = vec![false; out.len()];
    for &i in &order[..max] {
        keep[i] = true;
    }
    let mut i = 0;
    out.retain(|_| {
        i += 1;
        keep[i - 1]
    });
}

/// A candidate from its runs (raster order); `None` for no pixel.
fn candidate(kind: CandidateKind, k: f64, runs: Vec<Run>) -> Option<Candidate> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    let (mut n, mut sx, mut sy) = (0usize, 0.0f64, 0.0f64);
    for r in &runs {
        let len = r.x_end - r.x_start;
        n += len;
        sx += (r.x_start + r.x_end - 1) as f64 * len as f64 / 2.0;
        sy += (r.y * len) as f64;
        x0 = x0.min(r.x_start);
        x1 = x1.max(r.x_end - 1);
        y0 = y0.min(r.y);
        y1 = y1.max(r.y);
    }
    if n == 0 {
        return None;
    }
    Some(Candidate {
        kind,
        threshold_sigma: k,
        bbox: BBox::from_pixel_range(x0, y0, x1, y1),
        centroid: Point::new(sx / n as f64, sy / n as f64),
        area: n as f64,
        runs,
        scale: 1,
    })
}

/// The pixels of a merged region that are bright, or dark and within `reach` × the bright
/// part's size of the bright part's box; `None` when the region has no bright or no dark
/// pixel, or nothing is trimmed.
fn trim_to_bright_part(runs: &[Run], detrended: &Array2<f32>, reach: f64) -> Option<Vec<Run>> {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    let mut n_dark = 0;
    for r in runs {
        for x in r.x_start..r.x_end {
            if detrended[[r.y, x]] > 0.0 {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(r.y);
                y1 = y1.max(r.y);
            } else {
                n_dark += 1;
            }
        }
    }
    if x0 == usize::MAX || n_dark == 0 {
        return None;
    }
    let (bw, bh) = ((x1 - x0 + 1) as f64, (y1 - y0 + 1) as f64);
    let grow = (reach * bw.max(bh)).round() as usize;
    let (ex0, ey0) = (x0.saturating_sub(grow), y0.saturating_sub(grow));
    let (ex1, ey1) = (x1 + grow, y1 + grow);
    let mut out = Vec::new();
    let mut dropped = false;
    for r in runs {
        let mut start = None;
        for x in r.x_start..=r.x_end {
            let keep = x < r.x_end
                && (detrended[[r.y, x]] > 0.0
                    || ((ex0..=ex1).contains(&x) && (ey0..=ey1).contains(&r.y)));
            if x < r.x_end && !keep {
                dropped = true;
            }
            match (keep, start) {
                (true, None) => start = Some(x),
                (false, Some(a)) => {
                    out.push(Run {
                        y: r.y,
                        x_start: a,
                        x_end: x,
                        label: r.label,
                    });
                    start = None;
                }
                _ => {}
            }
        }
    }
    dropped.then_some(out)
}

/// The 8-connected regions of `mask`, each as its runs in raster order.
fn regions(mask: &Mask) -> Vec<Vec<Run>> {
    let rc = label_runs(mask.view(), Connectivity::Eight);
    let mut groups = vec![Vec::new(); rc.blobs.len()];
    for r in rc.runs {
        groups[r.label as usize - 1].push(r);
    }
    groups
}

/// The pixels of `mask` grouped by the 8-connected regions of `mask` dilated by a
/// `(2·radius + 1)²` square: parts closer than about `2·radius` pixels join.
fn merged_regions(mask: &Mask, radius: usize) -> Vec<Vec<Run>> {
    let dilated = dilate(mask, radius);
    let coarse = label_runs(dilated.view(), Connectivity::Eight);
    let fine = label_runs(mask.view(), Connectivity::Eight);
    let mut groups = vec![Vec::new(); coarse.blobs.len()];
    // Both run lists are in raster order: walk them together. Every run of `mask` lies
    // inside one run of its dilation.
    let mut c = 0;
    for r in fine.runs {
        while coarse.runs[c].y < r.y
            || (coarse.runs[c].y == r.y && coarse.runs[c].x_end <= r.x_start)
        {
            c += 1;
        }
        groups[coarse.runs[c].label as usize - 1].push(r);
    }
    groups
}

/// Dilation of `mask` by a `(2r + 1)²` square (separable: rows, then columns).
pub(crate) fn dilate(mask: &Mask, r: usize) -> Mask {
    let (h, w) = mask.dim();
    let src: Vec<bool> = mask.iter().copied().collect();
    let mut rows = vec![false; h * w];
    let mut prefix = vec![0u32; w.max(h) + 1];
    for y in 0..h {
        let line = &src[y * w..(y + 1) * w];
        for x in 0..w {
            prefix[x + 1] = prefix[x] + u32::from(line[x]);
        }
        let out = &mut rows[y * w..(y + 1) * w];
        for (x, o) in out.iter_mut().enumerate() {
            let (a, b) = (x.saturating_sub(r), (x + r + 1).min(w));
            *o = prefix[b] > prefix[a];
        }
    }
    // Columns: a running count of the rows in the window.
    let mut out = vec![false; h * w];
    let mut count = vec![0u32; w];
    for y in 0..(r.min(h)) {
        for (c, &v) in count.iter_mut().zip(&rows[y * w..(y + 1) * w]) {
            *c += u32::from(v);
        }
    }
    for y in 0..h {
        if y + r < h {
            for (c, &v) in count.iter_mut().zip(&rows[(y + r) * w..(y + r + 1) * w]) {
                *c += u32::from(v);
            }
        }
        if y > r {
            let gone = y - r - 1;
            for (c, &v) in count.iter_mut().zip(&rows[gone * w..(gone + 1) * w]) {
                *c -= u32::from(v);
            }
        }
        for (o, &c) in out[y * w..(y + 1) * w].iter_mut().zip(&count) {
            *o = c > 0;
        }
    }
    // Invariant: `out` holds `h · w` values.
    Array2::from_shape_vec((h, w), out).expect("h x w values")
}

/// Robust background: the median of each `block × block` block, then the median of each
/// block's 5×5 neighbourhood of block medians (so regions up to about two blocks across do
/// not lift it), bilinearly interpolated between block centres (clamped at the borders).
pub(crate) fn background(grey: ArrayView2<'_, u8>, block: usize) -> Array2<f32> {
    let (h, w) = grey.dim();
    let (bh, bw) = (h.div_ceil(block), w.div_ceil(block));
    let mut med = Array2::<f32>::zeros((bh, bw));
    for by in 0..bh {
        for bx in 0..bw {
            let mut hist = [0u32; 256];
            let (ya, yb) = (by * block, ((by + 1) * block).min(h));
            let (xa, xb) = (bx * block, ((bx + 1) * block).min(w));
            for y in ya..yb {
                for x in xa..xb {
                    hist[usize::from(grey[[y, x]])] += 1;
                }
            }
            med[[by, bx]] = f32::from(median_of_hist(&hist));
        }
    }
    let mut smooth = Array2::<f32>::zeros((bh, bw));
    let mut vals = Vec::with_capacity(25);
    for by in 0..bh {
        for bx in 0..bw {
            vals.clear();
            for yy in by.saturating_sub(2)..(by + 3).min(bh) {
                for xx in bx.saturating_sub(2)..(bx + 3).min(bw) {
                    vals.push(med[[yy, xx]]);
                }
            }
            vals.sort_by(f32::total_cmp);
            smooth[[by, bx]] = vals[vals.len() / 2];
        }
    }
    let centre = |b: usize, n: usize| (b * block + ((b + 1) * block).min(n) - 1) as f32 / 2.0;
    let taps = |n: usize, nb: usize| -> Vec<(usize, usize, f32)> {
        (0..n)
            .map(|p| {
                let p = p as f32;
                if p <= centre(0, n) || nb == 1 {
                    return (0, 0, 0.0);
                }
                if p >= centre(nb - 1, n) {
                    return (nb - 1, nb - 1, 0.0);
                }
                let mut i = 0;
                while centre(i + 1, n) < p {
                    i += 1;
                }
                let (c0, c1) = (centre(i, n), centre(i + 1, n));
                (i, i + 1, (p - c0) / (c1 - c0))
            })
            .collect()
    };
    let (tx, ty) = (taps(w, bw), taps(h, bh));
    // Interpolate along y once per block column, then along x per pixel.
    let mut out = Array2::<f32>::zeros((h, w));
    let mut column = vec![0.0f32; bw];
    for (y, mut row) in out.rows_mut().into_iter().enumerate() {
        let (y0, y1, fy) = ty[y];
        for (bx, c) in column.iter_mut().enumerate() {
            *c = smooth[[y0, bx]] * (1.0 - fy) + smooth[[y1, bx]] * fy;
        }
        for (o, &(x0, x1, fx)) in row.iter_mut().zip(&tx) {
            *o = column[x0] * (1.0 - fx) + column[x1] * fx;
        }
    }
    out
}

/// The lower median level of a histogram (0 for an empty one).
fn median_of_hist(hist: &[u32; 256]) -> u8 {
    let n: u32 = hist.iter().sum();
    let half = n.div_ceil(2).max(1);
    let mut acc = 0;
    for (level, &c) in hist.iter().enumerate() {
        acc += c;
        if acc >= half {
            return level as u8;
        }
    }
    0
}

/// `1.4826 · median(|d|)` over the ground pixels, in quarter grey levels, at least 1.
pub(crate) fn noise_sigma(d: ArrayView2<'_, f32>, ground: &Mask) -> f64 {
    const BINS: usize = 1024;
    let mut hist = vec![0u64; BINS];
    let mut n = 0u64;
    for (v, &g) in d.iter().zip(ground.iter()) {
        if g {
            let bin = ((v.abs() * 4.0) as usize).min(BINS - 1);
            hist[bin] += 1;
            n += 1;
        }
    }
    if n == 0 {
        return 1.0;
    }
    let half = n.div_ceil(2);
    let mut acc = 0;
    let mut mad = 0.0;
    for (bin, &c) in hist.iter().enumerate() {
        acc += c;
        if acc >= half {
            mad = (bin as f64 + 0.5) / 4.0;
            break;
        }
    }
    (1.4826 * mad).max(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reduction_by_two_equals_the_general_path() {
        for (h, w) in [(2, 2), (4, 6), (48, 64), (30, 2)] {
            let img = Array2::from_shape_fn((h, w), |(y, x)| ((y * 37 + x * 101) % 256) as u8);
            assert_eq!(reduce_u8(img.view(), 2), reduce_u8_blocks(img.view(), 2));
            // A non-contiguous view (every other column of a wider frame).
            let wide = Array2::from_shape_fn((h, 2 * w), |(y, x)| ((y * 13 + x * 7) % 256) as u8);
            let view = wide.slice_axis(ndarray::Axis(1), ndarray::Slice::new(0, None, 2));
            assert_eq!(reduce_u8(view, 2), reduce_u8_blocks(view, 2));
        }
    }

    #[test]
    fn reductions_average_and_or_their_blocks() {
        let img = Array2::from_shape_fn((5, 7), |(y, x)| (y * 10 + x) as u8);
        let r = reduce_u8(img.view(), 2);
        assert_eq!(r.dim(), (3, 4));
        // Block (0, 0): 0, 1, 10, 11 → 5.5 rounds to 6; the last column block is one wide.
        assert_eq!(r[[0, 0]], 6);
        assert_eq!(r[[0, 3]], 11); // 6 and 16 → 11
        assert_eq!(r[[2, 3]], 46); // the single pixel (4, 6)
        let mut m = Mask::from_elem((5, 7), false);
        m[[3, 6]] = true;
        let rm = reduce_mask_any(&m, 2);
        assert_eq!(rm.iter().filter(|&&v| v).count(), 1);
        assert!(rm[[1, 3]]);
        assert_eq!(reduce_u8(img.view(), 1), img);
    }

    #[test]
    fn dilation_grows_by_the_radius() {
        let mut m = Mask::from_elem((7, 9), false);
        m[[3, 4]] = true;
        let d = dilate(&m, 2);
        for y in 0..7 {
            for x in 0..9 {
                let inside = (1..=5).contains(&y) && (2..=6).contains(&x);
                assert_eq!(d[[y, x]], inside, "({x}, {y})");
            }
        }
    }

    #[test]
    fn background_ignores_a_small_rock_and_follows_a_ramp() {
        // A horizontal ramp 50 → 177 with a bright 6×6 "rock" on it.
        let (h, w) = (64, 128);
        let mut g = Array2::from_shape_fn((h, w), |(_, x)| (50 + x) as u8);
        for y in 30..36 {
            for x in 60..66 {
                g[[y, x]] = 250;
            }
        }
        let b = background(g.view(), 8);
        // The 5×5-block median clamps at the borders, so the two outer blocks of a ramp are
        // biased towards the interior; inside them the ramp is followed.
        for y in 0..h {
            for x in 16..w - 16 {
                let ramp = (50 + x) as f32;
                assert!((b[[y, x]] - ramp).abs() <= 4.5, "({x}, {y}): {}", b[[y, x]]);
            }
        }
    }

    #[test]
    fn noise_scale_is_the_scaled_median_absolute_value() {
        // Half the pixels at ±4, half at 0: median |d| is in the bin of 0 or 4.
        let d = Array2::from_shape_fn((10, 10), |(y, x)| if (x + y) % 4 == 0 { 8.0 } else { 2.0 });
        let all = Mask::from_elem((10, 10), true);
        let s = noise_sigma(d.view(), &all);
        assert!((s - 1.4826 * 2.125).abs() < 1e-9, "{s}");
        // Only the ground counts.
        let ground = Array2::from_shape_fn((10, 10), |(y, x)| (x + y) % 4 == 0);
        let s = noise_sigma(d.view(), &ground);
        assert!((s - 1.4826 * 8.125).abs() < 1e-9, "{s}");
    }

    /// Reddish textured soil with a grey rock of the soil's brightness (OpenCV grey weights).
    fn grey_rock_on_red_soil() -> rocktrack_core::RgbFrame {
        let (h, w) = (80, 100);
        let soil = |y: usize, x: usize| {
            let t = ((x * 7 + y * 13) % 9) as f32 - 4.0;
            (160.0 + t, 130.0 + t, 100.0 + t)
        };
        let mut r = rocktrack_core::Plane::zeros((h, w));
        let mut g = r.clone();
        let mut b = r.clone();
        for y in 0..h {
            for x in 0..w {
                let (mut rr, mut gg, mut bb) = soil(y, x);
                if (30..44).contains(&y) && (40..56).contains(&x) {
                    // Grey of the same luminance: 0.299·160 + 0.587·130 + 0.114·100 = 135.6.
                    (rr, gg, bb) = (135.6, 135.6, 135.6);
                }
                r[[y, x]] = rr;
                g[[y, x]] = gg;
                b[[y, x]] = bb;
            }
        }
        rocktrack_core::RgbFrame::new(r, g, b).unwrap()
    }

    #[test]
    fn a_grey_rock_of_the_soils_brightness_is_a_chroma_candidate() {
        let rgb = grey_rock_on_red_soil();
        let frame = rocktrack_core::Frame::Rgb(rgb.clone());
        let grey = rocktrack_segment::grey_u8_from_frame(&frame);
        let ground = Mask::from_elem(grey.dim(), true);
        let params = FusedParams {
            min_area_px: 20,
            saliency_level: 0,
            ..FusedParams::default()
        };
        // Brightness alone does not see it: no candidate covers the rock.
        let plain = Prepared::new(grey.clone(), &ground, &params);
        let rock = BBox::from_pixel_range(40, 30, 55, 43);
        let found = |cands: &[Candidate]| cands.iter().any(|c| c.bbox.iou(&rock) > 0.8);
        assert!(!found(&collect(&plain, &ground, None, &params, 1)));
        // Chromaticity does, as a chroma candidate with the rock's box.
        let prep =
            Prepared::new(grey, &ground, &params).with_chroma(chroma_u8(&rgb, 1), &ground, &params);
        let cands = collect(&prep, &ground, None, &params, 1);
        let chroma: Vec<_> = cands
            .iter()
            .filter(|c| c.kind == CandidateKind::Chroma)
            .collect();
        assert_eq!(chroma.len(), 1, "{chroma:?}");
        assert_eq!(chroma[0].bbox, rock);
        assert_eq!(chroma[0].area, 14.0 * 16.0);
    }

    #[test]
    fn chromaticity_ignores_brightness() {
        // Soil and its shadow at a quarter of the light have nearly the same chromaticity
        // (the +30 in the denominator moves it a little towards neutral, never across it).
        let lit = rocktrack_core::RgbFrame::new(
            rocktrack_core::Plane::from_elem((1, 1), 160.0),
            rocktrack_core::Plane::from_elem((1, 1), 130.0),
            rocktrack_core::Plane::from_elem((1, 1), 100.0),
        )
        .unwrap();
        let shade = rocktrack_core::RgbFrame::new(
            rocktrack_core::Plane::from_elem((1, 1), 40.0),
            rocktrack_core::Plane::from_elem((1, 1), 32.5),
            rocktrack_core::Plane::from_elem((1, 1), 25.0),
        )
        .unwrap();
        let grey =
            rocktrack_core::RgbFrame::from_grey(&rocktrack_core::Plane::from_elem((1, 1), 90.0));
        let (a, b, n) = (
            chroma_u8(&lit, 1)[[0, 0]],
            chroma_u8(&shade, 1)[[0, 0]],
            chroma_u8(&grey, 1)[[0, 0]],
        );
        assert_eq!(n, 128);
        // 128 + 510 · 60 / 420 = 200.86 and 128 + 510 · 15 / 127.5 = 188.
        assert_eq!((a, b), (201, 188));
    }

    #[test]
    fn a_rock_with_its_shadow_is_one_merged_candidate() {
        // Flat soil (100) with a lit face (180) and its shadow (30) right beside it.
        let (h, w) = (80, 120);
        let mut g = Array2::from_elem((h, w), 100u8);
        for y in 30..42 {
            for x in 40..52 {
                g[[y, x]] = 180;
            }
            for x in 53..62 {
                g[[y, x]] = 30;
            }
        }
        // Light texture so σ is not the floor.
        for y in 0..h {
            for x in 0..w {
                if g[[y, x]] == 100 && (x * 7 + y * 3) % 5 == 0 {
                    g[[y, x]] = 103;
                }
            }
        }
        let ground = Mask::from_elem((h, w), true);
        // σ is its 1-level floor here (most pixels are exactly the background), so the
        // texture's 3 levels stay below 3σ and only the rock and its shadow pass.
        let params = FusedParams {
            thresholds_sigma: vec![3.0, 5.0],
            min_area_px: 20,
            saliency_level: 0,
            ..FusedParams::default()
        };
        let prep = Prepared::new(g, &ground, &params);
        let cands = collect(&prep, &ground, None, &params, 1);
        let merged: Vec<_> = cands
            .iter()
            .filter(|c| c.kind == CandidateKind::Merged)
            .collect();
        assert!(!merged.is_empty());
        let b = merged[0].bbox;
        assert_eq!((b.x, b.y, b.width, b.height), (40.0, 30.0, 22.0, 12.0));
        let bright: Vec<_> = cands
            .iter()
            .filter(|c| c.kind == CandidateKind::Bright)
            .collect();
        assert_eq!(bright[0].bbox, BBox::from_pixel_range(40, 30, 51, 41));
        assert_eq!(bright[0].area, 144.0);
    }
}
