//! From the saliency map to regions of interest (spec §1.7): upsample S to the frame, quantise
//! to 8 bits, Otsu's level (Otsu 1979, OpenCV semantics of spec §1.8), foreground `> t*`,
//! connected blobs → [`Detection`]s. Also the grey closing of the authors' port (spec §4).

use ndarray::{Array2, ArrayView2};
use rocktrack_core::{Detection, Mask, Plane, Point};
use rocktrack_segment::{Connectivity, Histogram, RunComponents, otsu_level};

use crate::ops;
use crate::params::{CentroidRule, Quantization, RoiConnectivity, RoiParams};

/// ROIs of one frame and the decision values that produced them.
#[derive(Debug, Clone, PartialEq)]
pub struct Rois {
    /// The quantised, frame-size saliency map that was thresholded.
    pub u8_map: Array2<u8>,
    /// Otsu's level `t*`; foreground is `u8_map > level`. 0 for a flat map.
    pub level: u8,
    /// Foreground mask (`u8_map > level`, empty for a flat map), frame size.
    pub mask: Mask,
    /// One detection per connected blob of `mask`, in raster order of the blobs' first
    /// pixels: box, centroid ([`RoiParams::centroid`]) and pixel area.
    pub detections: Vec<Detection>,
}

/// Extracts the ROIs of a saliency map `saliency` (any level) for a frame of
/// `frame_dim = (height, width)`.
///
/// A flat map (or one whose quantisation is constant) yields no ROI, never NaN: the Otsu
/// guard of spec §1.8 (max = min → empty mask).
///
/// # Panics
/// If `saliency` or `frame_dim` is empty, or `params.closing_size` is even (validated by
/// [`crate::SaliencyParams::validate`]).
pub fn extract_rois(
    saliency: ArrayView2<'_, f32>,
    frame_dim: (usize, usize),
    params: &RoiParams,
) -> Rois {
    assert!(
        !saliency.is_empty() && frame_dim.0 > 0 && frame_dim.1 > 0,
        "extract_rois needs a non-empty map and frame"
    );
    let (u8_map, hist) = match (params.closing_size, params.quantization) {
        // The default path: the frame-size map is produced row by row twice (min/max, then
        // quantisation and histogram) instead of being stored.
        (None, Quantization::MinMax) => quantize_streamed(saliency, frame_dim, params),
        _ => {
            let mut up = ops::resize(saliency, frame_dim, params.upsample);
            if let Some(size) = params.closing_size {
                up = grey_closing(up.view(), size);
            }
            let u8_map = match params.quantization {
                Quantization::MinMax => quantize_minmax(up.view()),
                Quantization::Scale255 => up.map(|&v| round_half_even_u8(255.0 * f64::from(v))),
            };
            let hist = Histogram::from_u8(u8_map.view());
            (u8_map, hist)
        }
    };
    let flat = hist.min_level() == hist.max_level();
    let level = if flat { 0 } else { otsu_level(&hist) };
    let conn = match params.connectivity {
        RoiConnectivity::Four => Connectivity::Four,
        RoiConnectivity::Eight => Connectivity::Eight,
    };
    // A flat map has no foreground and so no blob.
    let (mask, components) = if flat {
        (Mask::from_elem(frame_dim, false), None)
    } else {
        let (mask, rc) = RunComponents::of_levels_above(u8_map.view(), level, conn);
        (mask, Some(rc))
    };
    let detections = components
        .iter()
        .flat_map(|rc| &rc.blobs)
        .map(|b| {
            let mut d = b.to_detection();
            if params.centroid == CentroidRule::BBoxCentre {
                d.centroid = Point::new(
                    b.bbox.x + (b.bbox.width - 1.0) / 2.0,
                    b.bbox.y + (b.bbox.height - 1.0) / 2.0,
                );
            }
            d
        })
        .collect();
    Rois {
        u8_map,
        level,
        mask,
        detections,
    }
}

/// The elliptical structuring element of OpenCV `getStructuringElement(MORPH_ELLIPSE,
/// size × size)`: for each row offset `dy`, the half-width `dx = round(r·√(1 − dy²/r²))`
/// (`r = size/2`), as a list of `(dy, dx)`.
pub fn ellipse_half_widths(size: usize) -> Vec<(isize, usize)> {
    let r = (size / 2) as isize;
    let c = (size / 2) as f64;
    let inv_r2 = if r > 0 { 1.0 / (r * r) as f64 } else { 0.0 };
    (-r..=r)
        .map(|dy| {
            let dx = (c * (((r * r - dy * dy) as f64) * inv_r2).sqrt()).round_ties_even();
            (dy, dx as usize)
        })
        .collect()
}

/// Grey dilation (`max`) of `src` over the elliptical element of side `size`; pixels outside
/// the image are ignored (OpenCV's default border for dilation).
///
/// # Panics
/// If `size` is even.
pub fn grey_dilate(src: ArrayView2<'_, f32>, size: usize) -> Plane {
    morph(src, size, f32::max, f32::NEG_INFINITY)
}

/// Grey erosion (`min`) of `src` over the elliptical element of side `size`; pixels outside
/// the image are ignored (OpenCV's default border for erosion).
///
/// # Panics
/// If `size` is even.
pub fn grey_erode(src: ArrayView2<'_, f32>, size: usize) -> Plane {
    morph(src, size, f32::min, f32::INFINITY)
}

/// Grey closing: dilation then erosion with the same elliptical element (spec §1.7 step 4).
///
/// # Panics
/// If `size` is even.
pub fn grey_closing(src: ArrayView2<'_, f32>, size: usize) -> Plane {
    grey_erode(grey_dilate(src, size).view(), size)
}

/// The upsampled map quantised as [`quantize_minmax`] and its histogram, without storing the
/// frame-size float map: its extrema come from the few pixels that can attain them
/// ([`ops::RowResizer::extrema`]), then each row is interpolated, quantised and counted in
/// one pass.
fn quantize_streamed(
    saliency: ArrayView2<'_, f32>,
    frame_dim: (usize, usize),
    params: &RoiParams,
) -> (Array2<u8>, Histogram) {
    let (h, w) = frame_dim;
    let rs = ops::RowResizer::new(saliency, frame_dim, params.upsample);
    let (lo, hi) = rs.extrema();
    let mut counts = [0u64; 256];
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || !(hi - lo).is_finite() {
        counts[0] = (h * w) as u64;
        return (Array2::zeros(frame_dim), Histogram::from_counts(counts));
    }
    let k = (255.0 / (f64::from(hi) - f64::from(lo))) as f32;
    let (data, hist) = rocktrack_core::simd::dispatch(QuantizeRows {
        rs: &rs,
        h,
        w,
        lo,
        k,
    });
    // Invariant: `data` holds exactly `h · w` levels.
    let u8_map = Array2::from_shape_vec(frame_dim, data).expect("h · w levels");
    (u8_map, hist.finish())
}

/// The quantisation loop of [`quantize_streamed`]: every output row interpolated,
/// quantised and counted.
struct QuantizeRows<'a> {
    rs: &'a ops::RowResizer,
    h: usize,
    w: usize,
    lo: f32,
    k: f32,
}

impl rocktrack_core::simd::Kernel for QuantizeRows<'_> {
    type Output = (Vec<u8>, LaneHistogram);

    #[inline(always)]
    fn run(self) -> (Vec<u8>, LaneHistogram) {
        const MAGIC: f32 = 12_582_912.0;
        let Self { rs, h, w, lo, k } = self;
        let mut data: Vec<u8> = Vec::with_capacity(h * w);
        let mut hist = LaneHistogram::new();
        // `b − a` of the current source row pair, shared by the rows of one band.
        let mut diff = vec![0.0f32; w];
        let mut diff_of = None;
        for y in 0..h {
            let (i0, i1, fy) = rs.source_rows(y);
            let r0 = rs.source_row(i0);
            if diff_of != Some((i0, i1)) {
                for ((d, &a), &b) in diff.iter_mut().zip(r0).zip(rs.source_row(i1)) {
                    *d = b - a;
                }
                diff_of = Some((i0, i1));
            }
            let start = data.len();
            // `lo` and `hi` are the exact extrema of these very values, so `(v − lo)·k`
            // lies in `[0, 255·(1 + 3u)]` (NaN aside, which stays NaN either way): the
            // clamp to `[0, 255]` of `quantize_minmax` cannot change the rounded level and
            // is left out.
            data.extend(r0.iter().zip(&diff).map(|(&a, &d)| {
                let v = a + d * fy;
                let q = (v - lo) * k;
                // q + 1.5·2^23 holds round-half-even(q) in its low mantissa bits.
                ((q + MAGIC).to_bits() & 0xff) as u8
            }));
            hist.add(&data[start..]);
        }
        (data, hist)
    }
}

/// Per-lane histograms of 8-bit levels, `LANES` interleaved tables so that runs of equal
/// levels (the upsampled map is smooth) do not chain read–modify–writes of one counter.
struct LaneHistogram {
    sub: Vec<[u32; 256]>,
    /// Pixels added since the last flush (a u32 counter cannot overflow before `u32::MAX`).
    pending: u64,
    counts: [u64; 256],
}

const LANES: usize = 8;

impl LaneHistogram {
    fn new() -> Self {
        Self {
            sub: vec![[0u32; 256]; LANES],
            pending: 0,
            counts: [0; 256],
        }
    }

    #[inline(always)]
    fn add(&mut self, row: &[u8]) {
        if self.pending + row.len() as u64 > u64::from(u32::MAX) {
            self.flush();
        }
        self.pending += row.len() as u64;
        let mut chunks = row.chunks_exact(LANES);
        let sub: &mut [[u32; 256]] = &mut self.sub;
        for c in &mut chunks {
            for (k, &q) in c.iter().enumerate() {
                sub[k][q as usize] += 1;
            }
        }
        for &q in chunks.remainder() {
            self.counts[q as usize] += 1;
        }
    }

    fn flush(&mut self) {
        for (i, c) in self.counts.iter_mut().enumerate() {
            *c += self.sub.iter().map(|s| u64::from(s[i])).sum::<u64>();
        }
        for s in &mut self.sub {
            *s = [0; 256];
        }
        self.pending = 0;
    }

    fn finish(mut self) -> Histogram {
        self.flush();
        Histogram::from_counts(self.counts)
    }
}

/// Spec §1.7 step 2: `rint(255·(v − min)/(max − min))`, round half to even; a flat map gives
/// all zeros. Same contract as `rocktrack_segment::u8_from_plane_minmax` (f64 division),
/// which the tests compare it with.
fn quantize_minmax(p: ArrayView2<'_, f32>) -> Array2<u8> {
    let (lo, hi) = crate::normalize::min_max(p);
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || !(hi - lo).is_finite() {
        return Array2::zeros(p.dim());
    }
    // f32 product with the magic-number rounding (exact below 2^22): vectorises, and differs
    // from the f64 quotient only for values within an ulp of a half-integer.
    const MAGIC: f32 = 12_582_912.0;
    let k = (255.0 / (f64::from(hi) - f64::from(lo))) as f32;
    p.map(|&v| {
        let q = ((v - lo) * k).clamp(0.0, 255.0);
        ((q + MAGIC) - MAGIC) as u8
    })
}

/// `round(v)` half to even, saturated to `0 ..= 255` (OpenCV `saturate_cast<uchar>`); NaN → 0.
fn round_half_even_u8(v: f64) -> u8 {
    // Adding and subtracting 1.5·2^52 rounds half to even in the default rounding mode for
    // |v| < 2^51, without the libm call `round_ties_even` compiles to on baseline x86-64.
    const MAGIC: f64 = 6_755_399_441_055_744.0;
    if v.is_nan() {
        0
    } else {
        let c = v.clamp(0.0, 255.0);
        ((c + MAGIC) - MAGIC) as u8
    }
}

/// Flat morphology over an element given by row half-widths: one horizontal running
/// extremum per distinct half-width, then the extremum over the element's rows.
fn morph(src: ArrayView2<'_, f32>, size: usize, op: fn(f32, f32) -> f32, id: f32) -> Plane {
    assert!(
        size % 2 == 1,
        "structuring element side must be odd, got {size}"
    );
    let (h, w) = src.dim();
    let rows = ellipse_half_widths(size);
    let mut widths: Vec<usize> = rows.iter().map(|&(_, dx)| dx).collect();
    widths.sort_unstable();
    widths.dedup();
    // horiz[k][y, x] = op over src[y, x − d ..= x + d] (clipped), d = widths[k].
    let horiz: Vec<Plane> = widths
        .iter()
        .map(|&d| {
            let mut out = Array2::from_elem((h, w), id);
            let mut row = vec![id; w];
            let mut scratch = (Vec::new(), Vec::new());
            for y in 0..h {
                for (r, &v) in row.iter_mut().zip(src.row(y).iter()) {
                    *r = v;
                }
                let mut orow = out.row_mut(y);
                // Invariant: rows of a freshly allocated plane are contiguous.
                running_extremum(
                    &row,
                    d,
                    op,
                    id,
                    orow.as_slice_mut().expect("contiguous row"),
                    &mut scratch,
                );
            }
            out
        })
        .collect();
    let mut out = Array2::from_elem((h, w), id);
    for &(dy, dx) in &rows {
        // Invariant: every half-width of `rows` is in `widths`.
        let k = widths.binary_search(&dx).expect("half-width present");
        let hp = &horiz[k];
        for y in 0..h {
            let sy = y as isize + dy;
            if sy < 0 || sy >= h as isize {
                continue;
            }
            let srow = hp.row(sy as usize);
            let mut orow = out.row_mut(y);
            for x in 0..w {
                orow[x] = op(orow[x], srow[x]);
            }
        }
    }
    out
}

/// `out[x] = op` over `row[x − d ..= x + d]` (clipped to the row) in O(1) per pixel (van Herk
/// 1992 / Gil & Werman 1993): prefix and suffix extrema over blocks of `2d + 1`.
fn running_extremum(
    row: &[f32],
    d: usize,
    op: fn(f32, f32) -> f32,
    id: f32,
    out: &mut [f32],
    (prefix, suffix): &mut (Vec<f32>, Vec<f32>),
) {
    let w = row.len();
    let k = 2 * d + 1;
    // Pad by d identity elements each side so every window is a full block span.
    let n = w + 2 * d;
    let padded = |i: usize| if i < d || i >= d + w { id } else { row[i - d] };
    prefix.clear();
    suffix.clear();
    prefix.resize(n, id);
    suffix.resize(n, id);
    for i in 0..n {
        let v = padded(i);
        prefix[i] = if i % k == 0 { v } else { op(prefix[i - 1], v) };
    }
    for i in (0..n).rev() {
        let v = padded(i);
        suffix[i] = if i % k == k - 1 || i == n - 1 {
            v
        } else {
            op(suffix[i + 1], v)
        };
    }
    // The window of output x covers padded[x ..= x + 2d].
    for (x, o) in out.iter_mut().enumerate() {
        *o = op(suffix[x], prefix[x + 2 * d]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_extremum_matches_brute_force() {
        let row: Vec<f32> = (0..23).map(|i| ((i * 7919) % 31) as f32).collect();
        let mut scratch = (Vec::new(), Vec::new());
        for d in [0usize, 1, 3, 9, 30] {
            let mut out = vec![0.0; row.len()];
            running_extremum(&row, d, f32::max, f32::NEG_INFINITY, &mut out, &mut scratch);
            for (x, &o) in out.iter().enumerate() {
                let lo = x.saturating_sub(d);
                let hi = (x + d).min(row.len() - 1);
                let want = row[lo..=hi]
                    .iter()
                    .fold(f32::NEG_INFINITY, |m, &v| m.max(v));
                assert_eq!(o, want, "d={d} x={x}");
            }
        }
    }

    #[test]
    fn ellipse_matches_opencv_19() {
        // Row widths 2·round(√(81 − dy²)) + 1 of OpenCV's 19×19 MORPH_ELLIPSE, top to bottom.
        let widths: Vec<usize> = ellipse_half_widths(19)
            .iter()
            .map(|&(_, dx)| 2 * dx + 1)
            .collect();
        assert_eq!(
            widths,
            [
                1, 9, 13, 15, 15, 17, 17, 19, 19, 19, 19, 19, 17, 17, 15, 15, 13, 9, 1
            ]
        );
    }

    #[test]
    fn closing_fills_a_one_pixel_pit() {
        let mut p = Plane::from_elem((7, 7), 5.0);
        p[[3, 3]] = 0.0;
        let c = grey_closing(p.view(), 3);
        assert!(c.iter().all(|v| *v == 5.0));
        let d = grey_dilate(p.view(), 3);
        assert_eq!(d[[3, 3]], 5.0);
        let e = grey_erode(p.view(), 3);
        assert_eq!(
            (e[[3, 3]], e[[2, 3]], e[[2, 2]], e[[0, 0]]),
            (0.0, 0.0, 5.0, 5.0)
        );
    }

    #[test]
    fn quantization_agrees_with_segment() {
        let p = Plane::from_shape_fn((17, 23), |(y, x)| ((x * 31 + y * 17) % 97) as f32 * 0.37);
        let ours = quantize_minmax(p.view());
        let theirs = rocktrack_segment::u8_from_plane_minmax(p.view());
        let max_diff = ours
            .iter()
            .zip(theirs.iter())
            .map(|(a, b)| a.abs_diff(*b))
            .max();
        assert!(max_diff <= Some(1));
        let n_diff = ours
            .iter()
            .zip(theirs.iter())
            .filter(|(a, b)| a != b)
            .count();
        assert!(n_diff * 100 <= ours.len(), "{n_diff} differing levels");
        assert!(
            quantize_minmax(Plane::from_elem((3, 3), 4.0).view())
                .iter()
                .all(|v| *v == 0)
        );
        let ties = [0.5, 1.5, 2.5, 254.5, 255.5, -3.0, 300.0, 7.49, f64::NAN];
        let got = ties.map(round_half_even_u8);
        assert_eq!(got, [0, 2, 2, 254, 255, 0, 255, 7, 0]);
    }

    #[test]
    fn streamed_and_stored_quantisation_agree() {
        use crate::params::AcrossScaleInterpolation as I;
        let maps = [
            Plane::from_shape_fn((6, 8), |(y, x)| ((x * 13 + y * 7) % 11) as f32 + 0.25),
            Plane::from_shape_fn((1, 9), |(_, x)| (x as f32 * 0.7).sin() * 3.0),
            Plane::from_shape_fn((7, 1), |(y, _)| 1.0e6 + y as f32 * 0.125),
            Plane::from_shape_fn((30, 40), |(y, x)| ((x * x + 3 * y) % 17) as f32 * 0.01),
        ];
        for s in &maps {
            for upsample in [I::Bilinear, I::BilinearSampleGrid, I::Nearest] {
                for dim in [(50, 70), (1, 1), (3, 129), (480, 640)] {
                    let params = RoiParams {
                        upsample,
                        ..RoiParams::default()
                    };
                    let (streamed, hist) = quantize_streamed(s.view(), dim, &params);
                    let up = ops::resize(s.view(), dim, params.upsample);
                    let stored = quantize_minmax(up.view());
                    assert_eq!(streamed, stored, "{:?} -> {dim:?} {upsample:?}", s.dim());
                    assert_eq!(hist, Histogram::from_u8(stored.view()));
                }
            }
        }
    }

    #[test]
    fn flat_map_gives_no_roi() {
        let s = Plane::from_elem((4, 5), 2.5);
        let r = extract_rois(s.view(), (16, 20), &RoiParams::default());
        assert!(r.detections.is_empty());
        assert!(r.mask.iter().all(|m| !m));
        assert_eq!(r.level, 0);
    }
}
