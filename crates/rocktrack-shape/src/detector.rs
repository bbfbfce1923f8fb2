//! The shape-pipeline detector (spec §0 pipeline B, §2.1–2.6; paper §3.2): frame → 8-bit grey
//! → 256-bin histogram → two percentile levels → mask → 8-connected blobs → area filter →
//! outer border per blob (Suzuki & Abe 1985) → Hu's invariants (Hu 1962).

use ndarray::ArrayView2;
use serde::{Deserialize, Serialize};

use rocktrack_contour::{
    ChainApprox, PixelPoint, polygon_moments, raster_moments, shape_descriptor, trace_outer_border,
};
use rocktrack_core::{Detection, Frame, Mask};
use rocktrack_segment::{
    Blob, Connectivity, Histogram, MinArea, PercentileLevels, RunComponents, TailFraction,
    ThresholdMode, Thresholds, binarize, filter_blobs, grey_u8_from_frame, label_runs, large_blobs,
    percentile_levels, threshold_large_blobs, thresholds_for,
};

use crate::ShapeError;

/// Which moments the Hu descriptor of a detection is computed from (spec §2.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MomentsSource {
    /// Polygon (Green's theorem) moments of the blob's outer border through pixel centres, as
    /// OpenCV's `moments(contour)` (spec DEFAULT; the paper and the authors' code). Holes are
    /// ignored.
    #[default]
    Contour,
    /// Raster moments of the blob's pixels (`moments(img, binaryImage = true)`); holes are
    /// subtracted.
    Raster,
}

/// Parameters of the [`ShapeDetector`]; defaults are the spec DEFAULTs of §5.2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShapeParams {
    /// Fraction H of the pixels in each histogram tail (default 5 %).
    pub tail: TailFraction,
    /// Which pixels are foreground (default both tails).
    pub mode: ThresholdMode,
    /// Blob connectivity (default 8).
    pub connectivity: Connectivity,
    /// Smallest blob area kept (default 100 px at 640×480, scaled with the frame area).
    pub min_area: MinArea,
    /// Keep only this many largest blobs (default `None`: all; the authors kept 8).
    pub max_blobs: Option<usize>,
    /// Moments behind the Hu descriptor (default contour).
    pub moments: MomentsSource,
}

impl Default for ShapeParams {
    fn default() -> Self {
        Self {
            tail: TailFraction::DEFAULT,
            mode: ThresholdMode::BothTails,
            connectivity: Connectivity::Eight,
            min_area: MinArea::DEFAULT,
            max_blobs: None,
            moments: MomentsSource::Contour,
        }
    }
}

/// The validated shape detector; [`ShapeDetector::detect`] cannot fail.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeDetector {
    params: ShapeParams,
}

/// Kept blobs of a mask with their outer borders and detections (all three aligned).
#[derive(Debug, Clone, PartialEq)]
pub struct BlobShapes {
    /// Kept blobs (after the area filter and `max_blobs`), canonical order; labels are those
    /// of the unfiltered labelling.
    pub blobs: Vec<Blob>,
    /// Outer border of each kept blob (`CHAIN_APPROX_NONE`, image coordinates): the points
    /// `findContours(RETR_EXTERNAL)` returns for that blob. Unlike `RETR_EXTERNAL` on the whole
    /// mask, a blob lying inside another blob's hole keeps its own border (it is a detection).
    pub contours: Vec<Vec<PixelPoint>>,
    /// One detection per kept blob: raster box, centroid and area, and
    /// `shape: Some(ShapeDescriptor)` with the Hu invariants of the chosen moments.
    pub detections: Vec<Detection>,
}

/// Everything the detector decided on one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeFrame {
    /// The percentile levels t0, t1 of the frame's histogram (for every mode).
    pub levels: PercentileLevels,
    /// The levels actually applied (equal to `levels` except in the mean ∓ kσ mode).
    pub thresholds: Thresholds,
    /// Foreground mask, `[y, x]`, frame-sized; empty when the thresholds are degenerate.
    pub mask: Mask,
    /// Kept blobs (after the area filter and `max_blobs`), canonical order; labels are those
    /// of the unfiltered labelling.
    pub blobs: Vec<Blob>,
    /// Outer border of each kept blob (`CHAIN_APPROX_NONE`, image coordinates), aligned with
    /// `blobs`.
    pub contours: Vec<Vec<PixelPoint>>,
    /// One detection per kept blob, aligned with `blobs`: raster box, centroid and area, and
    /// `shape: Some(ShapeDescriptor)` with the Hu invariants of the chosen moments.
    pub detections: Vec<Detection>,
}

impl ShapeDetector {
    /// A detector with validated parameters.
    ///
    /// # Errors
    /// [`ShapeError::Segment`] for an invalid threshold mode or minimum area (the tail fraction
    /// is valid by construction).
    pub fn new(params: ShapeParams) -> Result<Self, ShapeError> {
        params.mode.validate()?;
        params.min_area.validate()?;
        Ok(Self { params })
    }

    /// The parameters.
    pub fn params(&self) -> &ShapeParams {
        &self.params
    }

    /// Detects blobs in a frame: colour frames are converted with OpenCV's `cvtColor`
    /// fixed-point formula, grey planes are rounded to 8 bits (spec §2.1).
    pub fn detect(&self, frame: &Frame) -> ShapeFrame {
        let grey = grey_u8_from_frame(frame);
        self.detect_u8(grey.view())
    }

    /// Detects blobs in an 8-bit grey image.
    pub fn detect_u8(&self, grey: ArrayView2<'_, u8>) -> ShapeFrame {
        let p = &self.params;
        let hist = Histogram::from_u8(grey);
        let levels = percentile_levels(&hist, p.tail);
        let thresholds = thresholds_for(&hist, p.tail, p.mode);
        let (mask, shapes) = if self.needs_runs() {
            let mask = binarize(grey, thresholds, p.mode);
            let shapes = self.shapes_of_mask(mask.view());
            (mask, shapes)
        } else {
            let (height, width) = grey.dim();
            let min_px = p.min_area.pixels_for(width, height);
            let (mask, large) =
                threshold_large_blobs(grey, thresholds, p.mode, p.connectivity, min_px);
            let blobs = filter_blobs(&large, min_px, p.max_blobs);
            let shapes = self.shapes_of_blobs(mask.view(), blobs, None);
            (mask, shapes)
        };
        ShapeFrame {
            levels,
            thresholds,
            mask,
            blobs: shapes.blobs,
            contours: shapes.contours,
            detections: shapes.detections,
        }
    }

    /// The blob stages alone, on a ready mask: components with the detector's connectivity,
    /// area filter (the mask's size is the frame size), outer border and Hu descriptor per kept
    /// blob. [`ShapeDetector::detect_u8`] is thresholding followed by this.
    pub fn shapes_of_mask(&self, mask: ArrayView2<'_, bool>) -> BlobShapes {
        let p = &self.params;
        let (height, width) = mask.dim();
        let min_px = p.min_area.pixels_for(width, height);
        if self.needs_runs() {
            let comps = label_runs(mask, p.connectivity);
            let blobs = filter_blobs(&comps.blobs, min_px, p.max_blobs);
            self.shapes_of_blobs(mask, blobs, Some(&comps))
        } else {
            let large = large_blobs(mask, p.connectivity, min_px);
            let blobs = filter_blobs(&large, min_px, p.max_blobs);
            self.shapes_of_blobs(mask, blobs, None)
        }
    }

    /// Whether the blobs' runs are needed after labelling: to crop a blob for its raster
    /// moments or to trace a 4-component alone. Otherwise only the kept blobs are built
    /// (`large_blobs`: the same blobs, without the statistics of the discarded speckle).
    fn needs_runs(&self) -> bool {
        self.params.connectivity == Connectivity::Four
            || self.params.moments == MomentsSource::Raster
    }

    /// Contours and detections of the kept `blobs` of `mask`; `comps` (the full labelling)
    /// must be given when [`ShapeDetector::needs_runs`].
    fn shapes_of_blobs(
        &self,
        mask: ArrayView2<'_, bool>,
        blobs: Vec<Blob>,
        comps: Option<&RunComponents>,
    ) -> BlobShapes {
        let p = &self.params;
        let mut contours = Vec::with_capacity(blobs.len());
        let mut detections = Vec::with_capacity(blobs.len());
        for blob in &blobs {
            let contour = self.outer_border(mask, comps, blob);
            let moments = match p.moments {
                MomentsSource::Contour => polygon_moments(&contour),
                MomentsSource::Raster => {
                    // Invariant: `needs_runs` holds for raster moments.
                    let comps = comps.expect("raster moments come with the runs");
                    // Hu invariants do not depend on the translation to the crop.
                    let (crop, _) = comps.blob_crop(blob.label, 0);
                    raster_moments(crop.view())
                }
            };
            let mut det = blob.to_detection();
            det.shape = Some(shape_descriptor(&moments));
            detections.push(det);
            contours.push(contour);
        }
        BlobShapes {
            blobs,
            contours,
            detections,
        }
    }

    /// The outer border of one blob, in image coordinates.
    fn outer_border(
        &self,
        mask: ArrayView2<'_, bool>,
        comps: Option<&RunComponents>,
        blob: &Blob,
    ) -> Vec<PixelPoint> {
        let start = |dx: i64, dy: i64| {
            // Invariant: pixel coordinates of a frame fit in i32 (frames are far below 2^31 px).
            PixelPoint::new(
                i32::try_from(blob.first_pixel.x as i64 - dx).expect("coordinate fits in i32"),
                i32::try_from(blob.first_pixel.y as i64 - dy).expect("coordinate fits in i32"),
            )
        };
        match self.params.connectivity {
            // An 8-component is exactly what the border follower sees from its first pixel, so
            // its border is traced in place at a cost proportional to its length.
            Connectivity::Eight => {
                // Invariant: the first pixel of a component is foreground and none of its left
                // or upper neighbours is (they would precede it in raster order).
                trace_outer_border(mask, start(0, 0), ChainApprox::None)
                    .expect("a blob's first pixel starts its outer border")
            }
            // A 4-component may touch another diagonally; trace it alone in a padded crop.
            Connectivity::Four => {
                // Invariant: `needs_runs` holds for 4-connectivity.
                let comps = comps.expect("4-connected blobs come with their runs");
                let (crop, (ox, oy)) = comps.blob_crop(blob.label, 1);
                let local = start(ox as i64, oy as i64);
                // Invariant: as above, within the crop holding only this blob.
                let pts = trace_outer_border(crop.view(), local, ChainApprox::None)
                    .expect("a blob's first pixel starts its outer border");
                pts.into_iter()
                    .map(|q| PixelPoint::new(q.x + ox as i32, q.y + oy as i32))
                    .collect()
            }
        }
    }
}
