use serde::{Deserialize, Serialize};

use crate::SceneError;

/// How the sky is found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SkyMode {
    /// No sky detection: only the static mask (if any) is masked.
    Off,
    /// Find a low-texture region hanging from the top border above a horizon (default).
    #[default]
    Auto,
}

/// Parameters of the [`crate::SceneAnalyzer`]. Every field has a default (see [`Default`]);
/// all are validated by [`crate::SceneAnalyzer::new`].
///
/// Texture is measured on the frame reduced 4× by 4×4 block means: a cell's texture is
/// `|Δ²ₓ| + |Δ²ᵧ|`, the absolute second differences along x and y in grey levels, and a
/// block's texture (16×16 frame pixels) is the mean over its cells. Second differences ignore
/// linear brightness ramps, so a sky's smooth gradient is not texture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneParams {
    /// How the sky is found (default [`SkyMode::Auto`]).
    pub sky: SkyMode,
    /// A detection is dropped when more than this fraction of its box is masked (default 0.5;
    /// within `[0, 1]`).
    pub max_masked_fraction: f64,
    /// A block is smooth (a sky candidate) when its texture is below this fraction of the
    /// ground's reference texture, the median block texture of the bottom half of the frame
    /// (default 0.5; within `(0, 1)`). A block is also a candidate when it is noise-like: its
    /// texture is no more than 1.5× that of white noise at its own frame-resolution level.
    pub smooth_ratio: f64,
    /// Lower bound of the ground reference texture, in texture units (grey levels; default
    /// 2.0, about the texture of sensor noise with σ ≈ 2 grey levels; within `[0, 255]`): on a
    /// frame whose ground is smoother than this, the smooth test compares with
    /// `smooth_ratio × noise_floor` instead.
    pub noise_floor: f64,
    /// The smooth region hanging from the top border must reach down from at least this
    /// fraction of the block columns (columns whose top is in the static mask are not
    /// counted) to be a sky (default 0.6; within `(0, 1]`).
    pub min_sky_columns: f64,
    /// The sky is rejected when its median depth exceeds this fraction of the frame height:
    /// there must be ground below it to compare with (default 0.75; within `(0, 1]`).
    pub max_horizon_fraction: f64,
    /// Brightness difference, in grey levels, between the sky and the band of blocks just
    /// below it that makes the sky distinct from the ground (default 16; within `[0, 255]`).
    /// Half of it is also the brightness step that marks the horizon in a column.
    pub min_contrast: f64,
    /// A sky with less brightness contrast than [`Self::min_contrast`] is still accepted when
    /// its median texture is below this fraction of the ground's reference texture (default
    /// 0.1; within `[0, smooth_ratio]`).
    pub distinct_texture_ratio: f64,
}

impl Default for SceneParams {
    fn default() -> Self {
        Self {
            sky: SkyMode::Auto,
            max_masked_fraction: 0.5,
            smooth_ratio: 0.5,
            noise_floor: 2.0,
            min_sky_columns: 0.6,
            max_horizon_fraction: 0.75,
            min_contrast: 16.0,
            distinct_texture_ratio: 0.1,
        }
    }
}

impl SceneParams {
    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`SceneError::InvalidParam`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), SceneError> {
        let check = |name: &'static str, value: f64, ok: bool, reason: &'static str| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(SceneError::InvalidParam {
                    name,
                    value,
                    reason,
                })
            }
        };
        let p = self;
        check(
            "max_masked_fraction",
            p.max_masked_fraction,
            (0.0..=1.0).contains(&p.max_masked_fraction),
            "must be within [0, 1]",
        )?;
        check(
            "smooth_ratio",
            p.smooth_ratio,
            p.smooth_ratio > 0.0 && p.smooth_ratio < 1.0,
            "must be within (0, 1)",
        )?;
        check(
            "noise_floor",
            p.noise_floor,
            (0.0..=255.0).contains(&p.noise_floor),
            "must be within [0, 255]",
        )?;
        check(
            "min_sky_columns",
            p.min_sky_columns,
            p.min_sky_columns > 0.0 && p.min_sky_columns <= 1.0,
            "must be within (0, 1]",
        )?;
        check(
            "max_horizon_fraction",
            p.max_horizon_fraction,
            p.max_horizon_fraction > 0.0 && p.max_horizon_fraction <= 1.0,
            "must be within (0, 1]",
        )?;
        check(
            "min_contrast",
            p.min_contrast,
            (0.0..=255.0).contains(&p.min_contrast),
            "must be within [0, 255]",
        )?;
        check(
            "distinct_texture_ratio",
            p.distinct_texture_ratio,
            p.distinct_texture_ratio >= 0.0 && p.distinct_texture_ratio <= p.smooth_ratio,
            "must be within [0, smooth_ratio]",
        )?;
        Ok(())
    }
}
