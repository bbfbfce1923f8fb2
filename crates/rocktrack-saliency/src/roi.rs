//! From the saliency map to regions of interest (spec §1.7): upsample S to the frame, quantise
//! to 8 bits, Otsu's level (Otsu 1979, OpenCV semantics of spec §1.8), foreground `> t*`,
//! connected blobs → [`Detection`]s. Also the grey closing of the authors' port (spec §4).

use ndarray::{Array2, ArrayView2};
use rocktrack_core::{Detection, Mask, Point};
use rocktrack_pyramid::{Resampler, RowResizer};
use rocktrack_segment::{
    Connectivity, Histogram, LerpRows, QuantizeScratch, RunComponents, grey_closing, otsu_level,
    quantize_lerp_rows, u8_from_plane_minmax_f32,
};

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
    let mut scratch = RoiScratch::default();
    extract_rois_with(saliency, frame_dim, params, &mut scratch)
}

/// What [`extract_rois`] keeps between frames: its resampling tables and the quantiser's
/// counter table (held by a [`crate::SaliencyDetector`]).
#[derive(Debug, Clone, Default)]
pub(crate) struct RoiScratch {
    pub(crate) resampler: Resampler,
    pub(crate) quantize: QuantizeScratch,
}

/// [`extract_rois`] with the caller's scratch.
pub(crate) fn extract_rois_with(
    saliency: ArrayView2<'_, f32>,
    frame_dim: (usize, usize),
    params: &RoiParams,
    scratch: &mut RoiScratch,
) -> Rois {
    assert!(
        !saliency.is_empty() && frame_dim.0 > 0 && frame_dim.1 > 0,
        "extract_rois needs a non-empty map and frame"
    );
    let (u8_map, hist) = match (params.closing_size, params.quantization) {
        // The default path: the frame-size map is produced row by row twice (min/max, then
        // quantisation and histogram) instead of being stored.
        (None, Quantization::MinMax) => quantize_streamed(saliency, frame_dim, params, scratch),
        _ => {
            let mut up = scratch
                .resampler
                .resize(saliency, frame_dim, params.upsample);
            if let Some(size) = params.closing_size {
                up = grey_closing(up.view(), size);
            }
            let u8_map = match params.quantization {
                Quantization::MinMax => u8_from_plane_minmax_f32(up.view()),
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

/// The upsampled map quantised as [`u8_from_plane_minmax_f32`] and its histogram, without
/// storing the frame-size float map: its extrema come from the few pixels that can attain
/// them ([`RowResizer::extrema`]), then each row is interpolated, quantised and counted in
/// one pass ([`quantize_lerp_rows`]).
fn quantize_streamed(
    saliency: ArrayView2<'_, f32>,
    frame_dim: (usize, usize),
    params: &RoiParams,
    scratch: &mut RoiScratch,
) -> (Array2<u8>, Histogram) {
    let (h, w) = frame_dim;
    let rs = scratch
        .resampler
        .row_resizer(saliency, frame_dim, params.upsample);
    let (lo, hi) = rs.extrema();
    let mut counts = [0u64; 256];
    if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) || !(hi - lo).is_finite() {
        counts[0] = (h * w) as u64;
        return (Array2::zeros(frame_dim), Histogram::from_counts(counts));
    }
    let k = (255.0 / (f64::from(hi) - f64::from(lo))) as f32;
    let (data, hist) = quantize_lerp_rows(&Upsampled(&rs, frame_dim), lo, k, &mut scratch.quantize);
    // Invariant: `data` holds exactly `h · w` levels.
    let u8_map = Array2::from_shape_vec(frame_dim, data).expect("h · w levels");
    (u8_map, hist)
}

/// An upsampling consumed row by row, as segment's [`LerpRows`].
struct Upsampled<'a>(&'a RowResizer, (usize, usize));

impl LerpRows for Upsampled<'_> {
    #[inline(always)]
    fn dim(&self) -> (usize, usize) {
        self.1
    }

    #[inline(always)]
    fn taps(&self, y: usize) -> (usize, usize, f32) {
        self.0.source_rows(y)
    }

    #[inline(always)]
    fn source_row(&self, i: usize) -> &[f32] {
        self.0.source_row(i)
    }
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

#[cfg(test)]
mod tests;
