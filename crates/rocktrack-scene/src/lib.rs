//! rocktrack-scene finds where the ground is in a rover camera frame, so that detections on the
//! sky, on the horizon line or on the rover's own hardware can be dropped: it marks a sky
//! hanging from the top border (dark, as a lunar sky, or bright, as a Martian haze) and ORs in
//! an optional static camera mask (true = hardware, not ground).
//!
//! The sky is the low-texture region connected to the top border above a horizon: texture is
//! measured on a 4× reduced image with second differences (so smooth brightness gradients are
//! not texture), 16×16-pixel blocks far smoother than the ground of the bottom half, or
//! carrying nothing but white sensor noise, are followed down from the top border until a
//! brightness step, and the result is accepted only when it is coherent
//! (spans most columns, leaves ground below) and distinct from the ground just below it
//! (brightness contrast, or far lower texture). Each column's horizon is then found on the
//! reduced image and smoothed by a median over neighbouring columns. Every step errs towards
//! keeping ground: a frame without a sky loses no pixel. See the README for the method's
//! limits.
//!
//! It does not detect rocks, learn a camera mask from a sequence, or read files; colour is not
//! used (grey in, mask out).
//!
//! # Example
//!
//! ```
//! use ndarray::Array2;
//! use rocktrack_core::{BBox, Detection, Point};
//! use rocktrack_scene::{SceneAnalyzer, SceneParams};
//!
//! // A flat bright sky over textured ground; the horizon is at row 40.
//! let grey = Array2::from_shape_fn((120, 160), |(y, x)| {
//!     if y < 40 { 200.0 } else { 90.0 + 40.0 * (((x * 7 + y * 13) % 11) as f32 / 10.0) }
//! });
//! let analyzer = SceneAnalyzer::new(SceneParams::default())?;
//! let scene = analyzer.analyze(grey.view(), None)?;
//! let horizon = scene.horizon.as_ref().expect("a sky");
//! assert!(horizon.iter().all(|&h| h <= 39.5 && h > 30.0));
//! assert!(!scene.masked[[40, 80]] && scene.masked[[5, 80]]);
//!
//! let on_sky = Detection::new(BBox::new(60.0, 2.0, 20.0, 20.0)?, Point::new(70.0, 12.0), 400.0);
//! let on_ground = Detection::new(BBox::new(60.0, 70.0, 20.0, 20.0)?, Point::new(70.0, 80.0), 400.0);
//! let kept = scene.filter(vec![on_sky, on_ground.clone()], 0.5);
//! assert_eq!(kept, vec![on_ground]);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod error;
mod mask;
mod params;
mod sky;

use ndarray::{Array2, ArrayView2};

use rocktrack_core::Mask;

pub use error::SceneError;
pub use mask::SceneMask;
pub use params::{SceneParams, SkyMode};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;

/// The scene-mask stage: validated parameters, applied to frames by [`SceneAnalyzer::analyze`].
#[derive(Debug, Clone, PartialEq)]
pub struct SceneAnalyzer {
    params: SceneParams,
}

impl SceneAnalyzer {
    /// An analyzer with validated parameters.
    ///
    /// # Errors
    /// [`SceneError::InvalidParam`] when a parameter is out of its documented range.
    pub fn new(params: SceneParams) -> Result<Self, SceneError> {
        params.validate()?;
        Ok(Self { params })
    }

    /// The parameters.
    pub fn params(&self) -> &SceneParams {
        &self.params
    }

    /// The scene mask of one frame.
    ///
    /// `grey`: intensities in `[0, 255]`, shape `(height, width)`. `static_mask`: optional
    /// camera mask, `true` = not ground (hardware); must have the frame's shape. Static-mask
    /// blocks (more than half masked) take no part in the sky statistics, and a column whose
    /// top block is static-masked does not count towards the sky's column coverage.
    ///
    /// # Errors
    /// [`SceneError::MaskShape`] (naming both shapes) when the static mask's shape is not the
    /// frame's; nothing else fails.
    pub fn analyze(
        &self,
        grey: ArrayView2<'_, f32>,
        static_mask: Option<&Mask>,
    ) -> Result<SceneMask, SceneError> {
        let (h, w) = grey.dim();
        if let Some(m) = static_mask
            && m.dim() != (h, w)
        {
            return Err(SceneError::MaskShape {
                frame_height: h,
                frame_width: w,
                mask_height: m.nrows(),
                mask_width: m.ncols(),
            });
        }
        let sky = match self.params.sky {
            SkyMode::Off => None,
            SkyMode::Auto => sky::detect_sky(grey, static_mask, &self.params),
        };
        // Row-major fill of plain slices (the sky comparison vectorises), then the static mask
        // in its logical order, whatever its memory layout.
        let mut data = vec![false; h * w];
        let (horizon, sky_fraction) = match &sky {
            None => (None, 0.0),
            Some(s) => {
                // 32-bit counts let the comparison vectorise; a frame 2^32 rows tall cannot
                // be allocated, and saturation would only mask less.
                let rows32: Vec<u32> = s
                    .sky_rows
                    .iter()
                    .map(|&r| u32::try_from(r).unwrap_or(u32::MAX))
                    .collect();
                let deepest = s.sky_rows.iter().copied().max().unwrap_or(0);
                for (y, row) in data.chunks_exact_mut(w.max(1)).take(deepest).enumerate() {
                    let y = u32::try_from(y).unwrap_or(u32::MAX);
                    for (m, &rows) in row.iter_mut().zip(&rows32) {
                        *m = y < rows;
                    }
                }
                let sky_px: usize = s.sky_rows.iter().sum();
                (
                    Some(horizon_of(&s.sky_rows)),
                    sky_px as f64 / (h * w) as f64,
                )
            }
        };
        if let Some(m) = static_mask {
            for (d, &v) in data.iter_mut().zip(m.iter()) {
                *d |= v;
            }
        }
        // Invariant: `data` holds exactly h·w values.
        let masked = Array2::from_shape_vec((h, w), data).expect("h * w mask values");
        Ok(SceneMask {
            masked,
            horizon,
            sky_fraction,
        })
    }
}

/// The horizon row of every column: `rows − 0.5` where the column has sky, linear
/// interpolation between the nearest sky columns elsewhere (constant beyond the outermost).
fn horizon_of(sky_rows: &[usize]) -> Vec<f32> {
    let known: Vec<usize> = (0..sky_rows.len()).filter(|&x| sky_rows[x] > 0).collect();
    let value = |x: usize| sky_rows[x] as f32 - 0.5;
    let mut out = vec![0.0f32; sky_rows.len()];
    let (Some(&first), Some(&last)) = (known.first(), known.last()) else {
        return out;
    };
    for (x, o) in out.iter_mut().enumerate() {
        *o = if x <= first {
            value(first)
        } else if x >= last {
            value(last)
        } else {
            value(x)
        };
    }
    for pair in known.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        for (x, o) in out.iter_mut().enumerate().take(b).skip(a + 1) {
            let t = (x - a) as f32 / (b - a) as f32;
            *o = value(a) + t * (value(b) - value(a));
        }
    }
    out
}
