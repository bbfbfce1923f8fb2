//! Pans over real still images: a crop window that moves and slowly zooms in (a simulated
//! approach), resampled to a fixed output size, with the still's boxes transformed, clipped
//! and kept under persistent ids.

use ndarray::ArrayView2;
use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, RgbFrame, TrackId};
use serde::{Deserialize, Serialize};

use crate::sheet::resample_window;
use crate::{RockVisibility, SynthError, SyntheticSequence};

/// Parameters of a pan. The crop window has the output's aspect ratio; its size is `zoom`
/// times the largest such window that fits in the image, and its centre is given as a
/// fraction of the image size. Both interpolate from start to end with a smooth
/// (cosine) ease.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PanParams {
    /// Output width in pixels (default 512).
    pub out_width: usize,
    /// Output height in pixels (default 384).
    pub out_height: usize,
    /// Window size at the first frame, in (0, 1] (default 0.9).
    pub start_zoom: f64,
    /// Window size at the last frame, in (0, 1] (default 0.55): smaller means closer.
    pub end_zoom: f64,
    /// Window centre at the first frame, fractions of width and height (default [0.45, 0.4]).
    pub start_centre: [f64; 2],
    /// Window centre at the last frame (default [0.55, 0.65]): a forward approach drifts
    /// down the image.
    pub end_centre: [f64; 2],
    /// Boxes whose visible (unclipped) fraction falls below this are dropped (default 0.5).
    pub min_visible_fraction: f64,
    /// Boxes smaller than this many output pixels are dropped (default 16).
    pub min_area_px: f64,
    /// Frame rate recorded with the sequence (default 10).
    pub fps: f64,
    /// Sequence name (default `"pan"`).
    pub name: String,
}

impl Default for PanParams {
    fn default() -> Self {
        Self {
            out_width: 512,
            out_height: 384,
            start_zoom: 0.9,
            end_zoom: 0.55,
            start_centre: [0.45, 0.4],
            end_centre: [0.55, 0.65],
            min_visible_fraction: 0.5,
            min_area_px: 16.0,
            fps: 10.0,
            name: "pan".to_owned(),
        }
    }
}

impl PanParams {
    /// Checks the ranges.
    ///
    /// # Errors
    /// [`SynthError::InvalidParam`] naming the key.
    pub fn validate(&self) -> Result<(), SynthError> {
        let bad = |key: &'static str, v: f64, reason: &'static str| {
            Err(SynthError::InvalidParam {
                key,
                value: v.to_string(),
                reason,
            })
        };
        if !(8..=8192).contains(&self.out_width) {
            return bad("out_width", self.out_width as f64, "must be in 8..=8192");
        }
        if !(8..=8192).contains(&self.out_height) {
            return bad("out_height", self.out_height as f64, "must be in 8..=8192");
        }
        for (key, z) in [("start_zoom", self.start_zoom), ("end_zoom", self.end_zoom)] {
            if !(z > 0.0 && z <= 1.0) {
                return bad(key, z, "must be in (0, 1]");
            }
        }
        for (key, c) in [
            ("start_centre", self.start_centre),
            ("end_centre", self.end_centre),
        ] {
            for v in c {
                if !(0.0..=1.0).contains(&v) {
                    return bad(key, v, "must be in [0, 1]");
                }
            }
        }
        if !(0.0..=1.0).contains(&self.min_visible_fraction) {
            return bad(
                "min_visible_fraction",
                self.min_visible_fraction,
                "must be in [0, 1]",
            );
        }
        if self.min_area_px.is_nan() || self.min_area_px < 0.0 {
            return bad("min_area_px", self.min_area_px, "must be non-negative");
        }
        if self.fps.is_nan() || self.fps <= 0.0 {
            return bad("fps", self.fps, "must be positive");
        }
        Ok(())
    }

    /// The crop window `[x, y, width, height]` (source pixels) of frame `idx` of `n_frames`
    /// for an image of `(height, width)`; the window is kept inside the image.
    pub fn window(&self, image_dim: (usize, usize), idx: usize, n_frames: usize) -> [f64; 4] {
        let (ih, iw) = (image_dim.0 as f64, image_dim.1 as f64);
        let aspect = self.out_width as f64 / self.out_height as f64;
        let (fit_w, fit_h) = if iw / ih > aspect {
            (ih * aspect, ih)
        } else {
            (iw, iw / aspect)
        };
        let s = if n_frames <= 1 {
            0.0
        } else {
            idx as f64 / (n_frames - 1) as f64
        };
        let e = 0.5 - 0.5 * (std::f64::consts::PI * s).cos();
        let zoom = self.start_zoom + (self.end_zoom - self.start_zoom) * e;
        let (ww, wh) = (fit_w * zoom, fit_h * zoom);
        let cx = (self.start_centre[0] + (self.end_centre[0] - self.start_centre[0]) * e) * iw;
        let cy = (self.start_centre[1] + (self.end_centre[1] - self.start_centre[1]) * e) * ih;
        let x = (cx - ww / 2.0).clamp(0.0, iw - ww);
        let y = (cy - wh / 2.0).clamp(0.0, ih - wh);
        [x, y, ww, wh]
    }
}

/// A pan sequence over `image` with its labelled `boxes` (ids kept as given).
///
/// Each output frame is the crop window of [`PanParams::window`] resampled bilinearly to
/// `out_width × out_height`. A box is mapped into the frame, rounded outwards to whole
/// pixels, clipped to the frame, and kept when its clipped area is at least
/// `min_visible_fraction` of its mapped area and at least `min_area_px`.
///
/// # Errors
/// [`SynthError::InvalidParam`] for bad parameters, [`SynthError::InvalidInput`] for
/// `n_frames == 0`, an image smaller than 2 × 2 or a box not inside the image.
pub fn pan_sequence(
    image: &RgbFrame,
    boxes: &[LabelledBox],
    params: &PanParams,
    n_frames: usize,
) -> Result<SyntheticSequence, SynthError> {
    params.validate()?;
    let (ih, iw) = image.dim();
    if n_frames == 0 || ih < 2 || iw < 2 {
        return Err(SynthError::InvalidInput(format!(
            "pan needs at least one frame and a 2 x 2 image, got {n_frames} frames of {iw} x {ih}"
        )));
    }
    for b in boxes {
        if b.bbox.x < 0.0
            || b.bbox.y < 0.0
            || b.bbox.right() > iw as f64
            || b.bbox.bottom() > ih as f64
            || b.bbox.area() <= 0.0
        {
            return Err(SynthError::InvalidInput(format!(
                "box of id {} is empty or outside the {iw} x {ih} image: {:?}",
                b.id.0, b.bbox
            )));
        }
    }
    let (ow, oh) = (params.out_width, params.out_height);
    let mut seq = SyntheticSequence {
        name: params.name.clone(),
        fps: params.fps,
        frames: Vec::with_capacity(n_frames),
        labels: Vec::with_capacity(n_frames),
        visibility: Vec::with_capacity(n_frames),
        // Invariant: PanParams holds plain numbers, strings and arrays.
        params_toml: toml::to_string(params).expect("pan parameters serialise to toml"),
    };
    let frames: Vec<(RgbFrame, FrameLabels, Vec<RockVisibility>)> = {
        use rayon::prelude::*;
        (0..n_frames)
            .into_par_iter()
            .map(|idx| {
                let win = params.window((ih, iw), idx, n_frames);
                let r = resample_window(&image.r(), win, ow, oh);
                let g = resample_window(&image.g(), win, ow, oh);
                let b = resample_window(&image.b(), win, ow, oh);
                // Invariant: three planes of one shape.
                let frame = RgbFrame::new(r, g, b).expect("same shape");
                let (sx, sy) = (ow as f64 / win[2], oh as f64 / win[3]);
                let mut vis = Vec::new();
                let mut kept = Vec::new();
                for lb in boxes {
                    let x0 = ((lb.bbox.x - win[0]) * sx).floor();
                    let y0 = ((lb.bbox.y - win[1]) * sy).floor();
                    let x1 = ((lb.bbox.right() - win[0]) * sx).ceil();
                    let y1 = ((lb.bbox.bottom() - win[1]) * sy).ceil();
                    let full = BBox {
                        x: x0,
                        y: y0,
                        width: x1 - x0,
                        height: y1 - y0,
                    };
                    let Some(clipped) = full.clip(ow as f64, oh as f64) else {
                        continue;
                    };
                    let fraction = clipped.area() / full.area();
                    let annotated = fraction >= params.min_visible_fraction
                        && clipped.area() >= params.min_area_px;
                    vis.push(RockVisibility {
                        id: lb.id,
                        bbox: Some(clipped),
                        visible_px: clipped.area() as u64,
                        unoccluded_px: clipped.area() as u64,
                        visible_fraction: 1.0,
                        truncation: 1.0 - fraction,
                        annotated,
                    });
                    if annotated {
                        kept.push(LabelledBox {
                            id: lb.id,
                            bbox: clipped,
                            confidence: 1.0,
                        });
                    }
                }
                (
                    frame,
                    FrameLabels {
                        frame: FrameNumber::from_index(idx),
                        boxes: kept,
                    },
                    vis,
                )
            })
            .collect()
    };
    for (f, l, v) in frames {
        seq.frames.push(f);
        seq.labels.push(l);
        seq.visibility.push(v);
    }
    Ok(seq)
}

/// One labelled box per 8-connected component of `mask` (ids 1, 2, … in raster order of
/// each component's first pixel), keeping components of at least `min_area_px` pixels.
/// Touching rocks merge into one component, as in the source masks.
pub fn boxes_from_mask(mask: ArrayView2<'_, bool>, min_area_px: usize) -> Vec<LabelledBox> {
    let (h, w) = mask.dim();
    let mut label = vec![0u32; h * w];
    let mut out = Vec::new();
    let mut next = 0u32;
    let mut stack = Vec::new();
    for y0 in 0..h {
        for x0 in 0..w {
            if !mask[[y0, x0]] || label[y0 * w + x0] != 0 {
                continue;
            }
            next += 1;
            let (mut bx0, mut by0, mut bx1, mut by1, mut n) = (x0, y0, x0, y0, 0usize);
            label[y0 * w + x0] = next;
            stack.push((x0, y0));
            while let Some((x, y)) = stack.pop() {
                n += 1;
                bx0 = bx0.min(x);
                bx1 = bx1.max(x);
                by0 = by0.min(y);
                by1 = by1.max(y);
                for dy in -1i64..=1 {
                    for dx in -1i64..=1 {
                        let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                        if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                            continue;
                        }
                        let (nx, ny) = (nx as usize, ny as usize);
                        if mask[[ny, nx]] && label[ny * w + nx] == 0 {
                            label[ny * w + nx] = next;
                            stack.push((nx, ny));
                        }
                    }
                }
            }
            if n >= min_area_px {
                out.push(LabelledBox {
                    id: TrackId(out.len() as u64 + 1),
                    bbox: BBox::from_pixel_range(bx0, by0, bx1, by1),
                    confidence: 1.0,
                });
            }
        }
    }
    out
}
