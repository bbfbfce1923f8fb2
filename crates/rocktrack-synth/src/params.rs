//! Scene parameters, presets and overrides.
//!
//! Every field has a default (the `Default` impls below; the values are stated in each
//! field's docs). A preset is a complete TOML file under `presets/`, embedded in the binary;
//! overrides are partial TOML tables merged over a parameter set, key by key.

use serde::{Deserialize, Serialize};

use crate::SynthError;

/// The three built-in analogues of the paper's datasets (paper §5, Fig. 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// SSC lab test-bed: flat sandy floor with rock clusters under indoor light,
    /// 640×480, 230 frames at 15 fps.
    Lab,
    /// PANGU render: grey cratered regolith with hard low-sun shadows, 512×512, 111 frames.
    Pangu,
    /// RAL SEEKER field trial: outdoor desert with horizon and clutter, lower contrast,
    /// 512×384, 54 frames at 5 fps.
    Seeker,
}

impl Preset {
    /// All presets, in paper order.
    pub const ALL: [Preset; 3] = [Preset::Lab, Preset::Pangu, Preset::Seeker];

    /// Lower-case name (`"lab"`, `"pangu"`, `"seeker"`).
    pub fn name(self) -> &'static str {
        match self {
            Preset::Lab => "lab",
            Preset::Pangu => "pangu",
            Preset::Seeker => "seeker",
        }
    }

    /// The preset named `name`, case-insensitive.
    ///
    /// # Errors
    /// [`SynthError::InvalidInput`] for any other name.
    pub fn from_name(name: &str) -> Result<Self, SynthError> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name().eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                SynthError::InvalidInput(format!(
                    "unknown preset `{name}`, expected lab, pangu or seeker"
                ))
            })
    }

    /// The embedded TOML text of the preset.
    pub fn toml(self) -> &'static str {
        match self {
            Preset::Lab => include_str!("../presets/lab.toml"),
            Preset::Pangu => include_str!("../presets/pangu.toml"),
            Preset::Seeker => include_str!("../presets/seeker.toml"),
        }
    }

    /// The preset's parameters.
    pub fn params(self) -> SceneParams {
        // Invariant: the embedded presets are parsed and validated by this crate's tests.
        SceneParams::from_toml_str(self.toml(), self.name()).expect("embedded preset is valid")
    }
}

/// Everything that defines a synthetic sequence except the seed.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SceneParams {
    /// Sequence name (default `"synthetic"`).
    pub name: String,
    /// Image size, length and rate.
    pub image: ImageParams,
    /// Camera intrinsics and mounting.
    pub camera: CameraParams,
    /// Rover motion.
    pub trajectory: TrajectoryParams,
    /// Ground relief, craters, albedo and pebbles.
    pub terrain: TerrainParams,
    /// Annotated rocks.
    pub rocks: RockParams,
    /// Sun or lamp, ambient light, sky and reflectance.
    pub lighting: LightingParams,
    /// Sensor response and noise.
    pub sensor: SensorParams,
    /// The rule that decides which visible rocks a (simulated) annotator labels.
    pub annotation: AnnotationParams,
}

/// Image size, sequence length and frame rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImageParams {
    /// Width in pixels (default 640).
    pub width: usize,
    /// Height in pixels (default 480).
    pub height: usize,
    /// Number of frames (default 230).
    pub n_frames: usize,
    /// Frame rate in frames per second (default 15).
    pub fps: f64,
}

impl Default for ImageParams {
    fn default() -> Self {
        Self {
            width: 640,
            height: 480,
            n_frames: 230,
            fps: 15.0,
        }
    }
}

/// Pinhole camera on a mast.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraParams {
    /// Horizontal field of view in degrees (default 60).
    pub hfov_deg: f64,
    /// Height of the optical centre above the ground under the rover, metres (default 0.6).
    pub height_m: f64,
    /// Downward tilt of the optical axis below the horizontal, degrees (default 35).
    pub pitch_deg: f64,
    /// Terrain beyond this distance (metres) is drawn as a flat far plane (default 30).
    pub far_m: f64,
}

impl Default for CameraParams {
    fn default() -> Self {
        Self {
            hfov_deg: 60.0,
            height_m: 0.6,
            pitch_deg: 35.0,
            far_m: 30.0,
        }
    }
}

/// Rover trajectory: constant forward speed, slowly varying yaw, smooth pitch/roll jitter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrajectoryParams {
    /// Forward speed, metres per second (default 0.1).
    pub speed_mps: f64,
    /// Mean yaw rate, degrees per second, positive to the left (default 0).
    pub yaw_rate_dps: f64,
    /// Amplitude of a sinusoidal yaw wobble, degrees (default 3).
    pub yaw_wobble_deg: f64,
    /// Period of the yaw wobble, seconds (default 12).
    pub yaw_wobble_period_s: f64,
    /// Amplitude of the pitch jitter, degrees (default 0.4).
    pub pitch_jitter_deg: f64,
    /// Amplitude of the roll jitter, degrees (default 0.4).
    pub roll_jitter_deg: f64,
    /// Typical period of the jitter, seconds (default 1.5).
    pub jitter_period_s: f64,
    /// Half-width of the corridor kept free of annotated rocks around the path, metres: the
    /// rover does not drive through rocks (default 0.15).
    pub clearance_m: f64,
}

impl Default for TrajectoryParams {
    fn default() -> Self {
        Self {
            speed_mps: 0.1,
            yaw_rate_dps: 0.0,
            yaw_wobble_deg: 3.0,
            yaw_wobble_period_s: 12.0,
            pitch_jitter_deg: 0.4,
            roll_jitter_deg: 0.4,
            jitter_period_s: 1.5,
            clearance_m: 0.15,
        }
    }
}

/// Ground: fractal heightfield, craters, albedo texture and pebbles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TerrainParams {
    /// Heightfield cell size, metres (default 0.01).
    pub cell_m: f64,
    /// Standard amplitude of the fractal relief, metres (default 0.01).
    pub relief_m: f64,
    /// Largest wavelength of the relief, metres (default 1).
    pub relief_scale_m: f64,
    /// Amplitude ratio between successive relief octaves, in (0, 1) (default 0.5).
    pub roughness: f64,
    /// Craters per square metre (default 0).
    pub crater_density_per_m2: f64,
    /// Smallest crater diameter, metres (default 0.5).
    pub crater_diameter_min_m: f64,
    /// Largest crater diameter, metres (default 4).
    pub crater_diameter_max_m: f64,
    /// Crater depth over diameter (default 0.12).
    pub crater_depth_ratio: f64,
    /// Rim height over diameter (default 0.04).
    pub crater_rim_ratio: f64,
    /// Mean linear albedo of the ground, RGB in [0, 1] (default sand, [0.55, 0.47, 0.38]).
    pub albedo_rgb: [f64; 3],
    /// Relative amplitude of the large-scale albedo variation (default 0.15).
    pub albedo_contrast: f64,
    /// Wavelength of the albedo variation, metres (default 0.8).
    pub albedo_scale_m: f64,
    /// Relative amplitude of fine grain texture (default 0.12).
    pub grain_contrast: f64,
    /// Wavelength of the grain texture, metres (default 0.004).
    pub grain_scale_m: f64,
    /// Unannotated clutter pebbles per square metre (default 60).
    pub pebble_density_per_m2: f64,
    /// Smallest pebble diameter, metres (default 0.005).
    pub pebble_diameter_min_m: f64,
    /// Largest pebble diameter, metres (default 0.02).
    pub pebble_diameter_max_m: f64,
}

impl Default for TerrainParams {
    fn default() -> Self {
        Self {
            cell_m: 0.01,
            relief_m: 0.01,
            relief_scale_m: 1.0,
            roughness: 0.5,
            crater_density_per_m2: 0.0,
            crater_diameter_min_m: 0.5,
            crater_diameter_max_m: 4.0,
            crater_depth_ratio: 0.12,
            crater_rim_ratio: 0.04,
            albedo_rgb: [0.55, 0.47, 0.38],
            albedo_contrast: 0.15,
            albedo_scale_m: 0.8,
            grain_contrast: 0.12,
            grain_scale_m: 0.004,
            pebble_density_per_m2: 60.0,
            pebble_diameter_min_m: 0.005,
            pebble_diameter_max_m: 0.02,
        }
    }
}

/// How rock positions are drawn.
///
/// Both processes are stratified (one point per cell of a jittered grid) rather than
/// Poisson, so that the number of rocks the camera sees varies less between seeds: the
/// paper's sequences are short and a Poisson field would make the per-frame counts a lottery.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Placement {
    /// One rock per cell of a jittered grid of cell area `1 / density_per_m2`.
    #[default]
    Uniform,
    /// Cluster centres on a jittered grid (cell area `rocks_per_cluster / density_per_m2`),
    /// each with about `rocks_per_cluster` rocks (±1) scattered with a Gaussian of standard
    /// deviation `radius_m` around it (a stratified Thomas process).
    Clustered {
        /// Mean number of rocks per cluster (default 5).
        rocks_per_cluster: f64,
        /// Standard deviation of the scatter around a cluster centre, metres (default 0.12).
        radius_m: f64,
    },
}

/// Annotated rocks: convex irregular bodies (ellipsoids cut by random facets), partly buried.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RockParams {
    /// Number of candidate rocks per square metre of the scene area (default 2).
    pub density_per_m2: f64,
    /// Target mean number of rocks per frame that the camera sees well enough to annotate,
    /// estimated before rendering (projected centre inside the frame, projected area at
    /// least `annotation.min_visible_px`, occlusion ignored). Candidates that would enter
    /// the view are kept in random order until the estimate reaches the target; the others
    /// are dropped (candidates never large enough in view are all kept). 0 disables the rule and keeps every candidate (default 0).
    pub target_per_frame: f64,
    /// Smallest rock diameter, metres (default 0.05).
    pub diameter_min_m: f64,
    /// Largest rock diameter, metres (default 0.25).
    pub diameter_max_m: f64,
    /// Golombek & Rapp (1997) decay rate `q` of the size–frequency law, per metre of
    /// `diameter / size_scale`: diameters have density ∝ exp(−q·D/s)/D² (default 1.8).
    pub size_decay: f64,
    /// Length scale `s` applied to the Mars law (1 for Mars-sized rocks, default 0.1 for a
    /// lab test-bed with rocks ten times smaller).
    pub size_scale: f64,
    /// Height over diameter, minimum and maximum (default [0.35, 0.7]).
    pub height_ratio: [f64; 2],
    /// Buried fraction of the height, minimum and maximum (default [0.1, 0.35]).
    pub embed_fraction: [f64; 2],
    /// Number of cutting facets per rock (default 9).
    pub n_facets: usize,
    /// Mean linear albedo, RGB in [0, 1] (default [0.42, 0.40, 0.38]).
    pub albedo_rgb: [f64; 3],
    /// Relative spread of the albedo between rocks, in [0, 1) (default 0.35).
    pub albedo_spread: f64,
    /// Relative amplitude of the surface texture (default 0.15).
    pub texture_contrast: f64,
    /// Spatial placement.
    pub placement: Placement,
}

impl Default for RockParams {
    fn default() -> Self {
        Self {
            density_per_m2: 2.0,
            target_per_frame: 0.0,
            diameter_min_m: 0.05,
            diameter_max_m: 0.25,
            size_decay: 1.8,
            size_scale: 0.1,
            height_ratio: [0.35, 0.7],
            embed_fraction: [0.1, 0.35],
            n_facets: 9,
            albedo_rgb: [0.42, 0.40, 0.38],
            albedo_spread: 0.35,
            texture_contrast: 0.15,
            placement: Placement::Uniform,
        }
    }
}

/// Surface reflectance law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reflectance {
    /// Lambert: radiance ∝ albedo · cos i.
    #[default]
    Lambert,
    /// Lommel–Seeliger (lunar regolith): radiance ∝ albedo · 2 cos i / (cos i + cos e),
    /// mixed with Lambert by `lighting.lunar_lambert_l` (McEwen 1991).
    LommelSeeliger,
}

/// Lighting and sky.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LightingParams {
    /// Elevation of the sun or lamp above the horizon, degrees (default 50).
    pub sun_elevation_deg: f64,
    /// Azimuth of the light relative to the rover's initial heading, degrees, positive to
    /// the left (default 40).
    pub sun_azimuth_deg: f64,
    /// Direct irradiance (linear units; 1 saturates a white Lambertian surface facing the
    /// light at exposure 1) (default 1).
    pub sun_irradiance: f64,
    /// Ambient (sky or room) irradiance, same units (default 0.35).
    pub ambient: f64,
    /// Linear sky colour at the zenith, RGB (default [0.35, 0.5, 0.75]).
    pub sky_zenith_rgb: [f64; 3],
    /// Linear sky and haze colour at the horizon, RGB (default [0.75, 0.78, 0.8]).
    pub sky_horizon_rgb: [f64; 3],
    /// Distance at which haze hides 63 % of the surface contrast, metres; 0 disables haze
    /// (default 0).
    pub haze_distance_m: f64,
    /// Reflectance law (default lambert).
    pub reflectance: Reflectance,
    /// Darkening of the ground around rock bases (contact occlusion), in [0, 1] (default 0.3).
    pub contact_occlusion: f64,
    /// Weight `L` of the Lommel–Seeliger term when `reflectance = "lommel_seeliger"`:
    /// McEwen's (1991) lunar-Lambert law `(1 − L)·cos i + L·2 cos i / (cos i + cos e)`, in
    /// [0, 1]; 1 is pure Lommel–Seeliger, whose limb brightening at grazing view is much
    /// stronger than the Moon's at moderate phase angles (L ≈ 0.5–0.7) (default 1).
    pub lunar_lambert_l: f64,
}

impl Default for LightingParams {
    fn default() -> Self {
        Self {
            sun_elevation_deg: 50.0,
            sun_azimuth_deg: 40.0,
            sun_irradiance: 1.0,
            ambient: 0.35,
            sky_zenith_rgb: [0.35, 0.5, 0.75],
            sky_horizon_rgb: [0.75, 0.78, 0.8],
            haze_distance_m: 0.0,
            reflectance: Reflectance::Lambert,
            contact_occlusion: 0.3,
            lunar_lambert_l: 1.0,
        }
    }
}

/// Sensor response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SensorParams {
    /// Multiplier from scene radiance to the normalised sensor signal (default 1).
    pub exposure: f64,
    /// Display gamma: output = 255 · signal^(1/gamma) (default 2.2).
    pub gamma: f64,
    /// Full-well capacity in electrons, which sets the shot noise (default 4000).
    pub full_well_e: f64,
    /// Read noise in electrons (default 12).
    pub read_noise_e: f64,
    /// Relative darkening at the image corners, cos⁴-like, in [0, 1) (default 0.25).
    pub vignetting: f64,
    /// Standard deviation of the optical blur, pixels; 0 disables it (default 0.6).
    pub blur_sigma_px: f64,
}

impl Default for SensorParams {
    fn default() -> Self {
        Self {
            exposure: 1.0,
            gamma: 2.2,
            full_well_e: 4000.0,
            read_noise_e: 12.0,
            vignetting: 0.25,
            blur_sigma_px: 0.6,
        }
    }
}

/// Which rocks a human annotator would label.
///
/// The defaults mimic a careful annotator: a rock is boxed once at least 40 of its pixels
/// are visible (about a 7 × 7 px blob: smaller specks are not recognisable as rocks), at
/// least 30 % of its unoccluded image area is visible (a mostly hidden rock is skipped) and
/// at most 70 % of it is cut off by the image border.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnnotationParams {
    /// Minimum number of visible pixels (default 40).
    pub min_visible_px: u64,
    /// Minimum visible fraction of the in-frame, unoccluded area, in [0, 1] (default 0.3).
    pub min_visible_fraction: f64,
    /// Maximum truncation by the image border, in [0, 1] (default 0.7).
    pub max_truncation: f64,
}

impl Default for AnnotationParams {
    fn default() -> Self {
        Self {
            min_visible_px: 40,
            min_visible_fraction: 0.3,
            max_truncation: 0.7,
        }
    }
}

impl SceneParams {
    /// Parses and validates a complete or partial parameter set (missing keys take their
    /// defaults). `source_name` labels error messages.
    ///
    /// # Errors
    /// [`SynthError::Toml`] for syntax errors and unknown keys (the message names the key),
    /// [`SynthError::InvalidParam`] for out-of-range values.
    pub fn from_toml_str(text: &str, source_name: &str) -> Result<Self, SynthError> {
        let params: SceneParams = toml::from_str(text).map_err(|e| SynthError::Toml {
            source_name: source_name.to_owned(),
            message: toml_message(text, &e),
        })?;
        params.validate()?;
        Ok(params)
    }

    /// The parameters with a partial TOML table merged over them: every key in `overrides`
    /// must exist in the parameter set and replaces its value; nested tables merge key by
    /// key; setting `rocks.placement.kind` replaces the whole placement table.
    ///
    /// ```
    /// use rocktrack_synth::Preset;
    /// let p = Preset::Lab.params().with_overrides("camera.pitch_deg = 30\n[image]\nn_frames = 5").unwrap();
    /// assert_eq!((p.camera.pitch_deg, p.image.n_frames), (30.0, 5));
    /// assert!(Preset::Lab.params().with_overrides("camera.pich_deg = 30").is_err());
    /// ```
    ///
    /// # Errors
    /// [`SynthError::UnknownKey`] naming the dotted key, [`SynthError::Toml`] for syntax or
    /// type errors, [`SynthError::InvalidParam`] when the result is out of range.
    pub fn with_overrides(&self, overrides: &str) -> Result<Self, SynthError> {
        let over: toml::Table = toml::from_str(overrides).map_err(|e| SynthError::Toml {
            source_name: "overrides".to_owned(),
            message: toml_message(overrides, &e),
        })?;
        let mut base = toml::Table::try_from(self).map_err(|e| SynthError::Toml {
            source_name: "parameters".to_owned(),
            message: e.to_string(),
        })?;
        merge_table(&mut base, over, "")?;
        let text = toml::to_string(&base).map_err(|e| SynthError::Toml {
            source_name: "overrides".to_owned(),
            message: e.to_string(),
        })?;
        match toml::from_str::<SceneParams>(&text) {
            Ok(params) => {
                params.validate()?;
                Ok(params)
            }
            Err(merged) => {
                // The merged text is not what the user wrote: report the error found in the
                // overrides alone (every table has defaults), whose position is theirs.
                let message = match toml::from_str::<SceneParams>(overrides) {
                    Err(own) => toml_message(overrides, &own),
                    Ok(_) => merged.message().trim().to_owned(),
                };
                Err(SynthError::Toml {
                    source_name: "overrides".to_owned(),
                    message,
                })
            }
        }
    }

    /// Parses the `params_toml` written beside a generated sequence (a `seed = N` line plus
    /// the full parameter set, see [`crate::SyntheticSequence::params_toml`]) back into the
    /// parameters and seed that reproduce it.
    ///
    /// # Errors
    /// [`SynthError::Toml`] when the text is not TOML or has no integer `seed`; otherwise as
    /// [`SceneParams::from_toml_str`].
    pub fn from_sequence_toml(text: &str) -> Result<(Self, u64), SynthError> {
        let toml_err = |message: String| SynthError::Toml {
            source_name: "params.toml".to_owned(),
            message,
        };
        let mut table: toml::Table =
            toml::from_str(text).map_err(|e| toml_err(e.to_string().trim().replace('\n', " ")))?;
        let seed = match table.remove("seed") {
            Some(toml::Value::Integer(s)) => s as u64,
            _ => return Err(toml_err("missing integer key `seed`".to_owned())),
        };
        let rest = toml::to_string(&table).map_err(|e| toml_err(e.to_string()))?;
        Ok((Self::from_toml_str(&rest, "params.toml")?, seed))
    }

    /// The full parameter set as TOML (what is written beside a generated sequence).
    pub fn to_toml_string(&self) -> String {
        // Invariant: every field is a plain number, string, array or table, which TOML
        // always serialises.
        toml::to_string(self).expect("scene parameters serialise to toml")
    }
}

/// Merges `over` into `base`; keys must already exist in `base`.
fn merge_table(base: &mut toml::Table, over: toml::Table, prefix: &str) -> Result<(), SynthError> {
    for (key, value) in over {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        // A new placement kind brings its own set of fields.
        if let (toml::Value::Table(t), "rocks.placement") = (&value, path.as_str())
            && t.contains_key("kind")
        {
            base.insert(key, value);
            continue;
        }
        match base.get_mut(&key) {
            None => return Err(SynthError::UnknownKey { key: path }),
            Some(toml::Value::Table(bt)) => match value {
                toml::Value::Table(ot) => merge_table(bt, ot, &path)?,
                other => {
                    return Err(SynthError::Toml {
                        source_name: "overrides".to_owned(),
                        message: format!("key `{path}` is a table, found {}", other.type_str()),
                    });
                }
            },
            Some(slot) => *slot = value,
        }
    }
    Ok(())
}

/// A one-line TOML error: `line L, column C: message` (position in `text`), the value cut
/// to a readable length.
fn toml_message(text: &str, e: &toml::de::Error) -> String {
    let message: String = e
        .message()
        .lines()
        .next()
        .unwrap_or("invalid TOML")
        .to_owned();
    let message = if message.chars().count() > 300 {
        let head: String = message.chars().take(300).collect();
        format!("{head}…")
    } else {
        message
    };
    match e.span() {
        Some(span) => {
            let before = text.get(..span.start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before
                .rfind('\n')
                .map_or(before.len(), |i| before.len() - i - 1)
                + 1;
            // The user's own line (cut), so the message names the key.
            let start = before.rfind('\n').map_or(0, |i| i + 1);
            let own = text[start..].lines().next().unwrap_or("").trim();
            let own = if own.chars().count() > 60 {
                format!("{}…", own.chars().take(60).collect::<String>())
            } else {
                own.to_owned()
            };
            format!("line {line}, column {column} ({own}): {message}")
        }
        None => message,
    }
}

mod validate;

#[cfg(test)]
mod tests;
