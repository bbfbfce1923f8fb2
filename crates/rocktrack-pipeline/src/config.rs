//! Configuration of a detection-and-tracking pipeline: which detector, which tracker, and all
//! their parameters. Every default is the owning crate's `Default` (the spec DEFAULTs), so a
//! config file names only what it changes.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use rocktrack_fused::FusedParams;
use rocktrack_saliency::SaliencyParams;
use rocktrack_scene::SceneParams;
use rocktrack_shape::ShapeParams as ShapeDetectorParams;
use rocktrack_track::{CentroidParams, ShapeParams as ShapeTrackerParams};

use crate::PipelineError;

/// Which detector produces the detections of a frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DetectorKind {
    /// Itti–Koch–Niebur saliency → Otsu ROIs (paper §3.1, pipeline A). DEFAULT.
    #[default]
    Saliency,
    /// Percentile thresholds → blobs → contours → Hu moments (paper §3.2, pipeline B).
    Shape,
    /// rocktrack's third detector (not in the paper): scene mask, detrended multi-threshold
    /// and saliency candidates, a learned verifier with confidences (`rocktrack-fused`).
    Fused,
}

/// A named set of defaults for the detector parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ParamPreset {
    /// The saliency behaviour of the authors' ROS port (spec §4,
    /// `rocktrack_saliency::SaliencyParams::authors_port`); keys of `[saliency]` still apply on
    /// top of it.
    AuthorsPort,
}

/// Whether the scene stage (sky, horizon and static camera mask) runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SceneApply {
    /// On for the fused detector, off for the paper's detectors (so the paper configs are the
    /// paper's pipelines). DEFAULT.
    #[default]
    Auto,
    /// On for every detector (saliency and shape detections mostly in the mask are dropped).
    On,
    /// Off (a static `mask`, if given, still applies).
    Off,
}

/// The scene stage of a pipeline: `[scene]` in TOML. Besides `apply` and `mask`, every key of
/// `rocktrack_scene::SceneParams` (e.g. `sky`, `max_masked_fraction`) may be set here.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, try_from = "toml::Table")]
pub struct SceneConfig {
    /// Whether sky detection runs. DEFAULT auto (fused only).
    pub apply: SceneApply,
    /// A static camera mask PNG of the frames' size (non-zero = hardware, not ground), relative
    /// to the config file. DEFAULT none.
    pub mask: Option<PathBuf>,
    /// The scene analyser's parameters.
    #[serde(flatten)]
    pub params: SceneParams,
}

/// Which tracker labels the detections across frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackerKind {
    /// The paper's pairing: the centroid tracker for saliency, the shape tracker for blobs.
    /// DEFAULT.
    #[default]
    Auto,
    /// Nearest-centroid (k-NN, paper eq. 4).
    Centroid,
    /// Hu-moment I1 matching (paper §3.2).
    Shape,
}

/// A whole pipeline: detector and tracker with their parameters.
///
/// In TOML every table is optional:
///
/// ```toml
/// detector = "shape"
/// tracker = "auto"
/// [shape]
/// tail = 0.05
/// [shape_tracker]
/// max_cost = 0.1
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipelineConfig {
    /// The detector. DEFAULT saliency.
    pub detector: DetectorKind,
    /// The tracker. DEFAULT auto (the paper's pairing).
    pub tracker: TrackerKind,
    /// Saliency detector parameters (used when `detector = "saliency"`).
    pub saliency: SaliencyParams,
    /// Shape detector parameters (used when `detector = "shape"`).
    pub shape: ShapeDetectorParams,
    /// Centroid tracker parameters.
    pub centroid_tracker: CentroidParams,
    /// Shape tracker parameters.
    pub shape_tracker: ShapeTrackerParams,
    /// Fused detector parameters (used when `detector = "fused"`).
    pub fused: FusedParams,
    /// The fused detector's verifier model (JSON, from `rocktrack train`), relative to the
    /// config file. DEFAULT the model shipped in `rocktrack-fused`.
    pub fused_model: Option<PathBuf>,
    /// The scene stage.
    pub scene: SceneConfig,
    /// Defaults under the explicit keys (`preset = "authors_port"`). DEFAULT none.
    pub preset: Option<ParamPreset>,
}

impl PipelineConfig {
    /// The tracker actually used: `Auto` resolved by the detector.
    pub fn resolved_tracker(&self) -> TrackerKind {
        match (self.tracker, self.detector) {
            (TrackerKind::Auto, DetectorKind::Saliency) => TrackerKind::Centroid,
            (TrackerKind::Auto, DetectorKind::Shape) => TrackerKind::Shape,
            (TrackerKind::Auto, DetectorKind::Fused) => TrackerKind::Centroid,
            (t, _) => t,
        }
    }

    /// Parses a pipeline config from TOML `text` read from `path` (used in messages).
    ///
    /// # Errors
    /// [`PipelineError::Config`] with file, line, column and key for unknown keys, wrong types
    /// and malformed TOML.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, PipelineError> {
        let config: Self =
            toml::from_str(text).map_err(|e| PipelineError::from_toml(path, text, &e))?;
        match config.preset {
            None => Ok(config),
            Some(_) => {
                let table: toml::Table = text
                    .parse()
                    .map_err(|e: toml::de::Error| PipelineError::from_toml(path, text, &e))?;
                Self::with_preset(table, path)
            }
        }
    }

    /// Builds a config from an already parsed (and schema-checked) TOML `table` of `path`,
    /// applying its `preset`: the preset's values sit under the table's own keys. Experiment
    /// files use this for their `[pipeline]` table, so a preset means the same there as in a
    /// pipeline config file.
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] naming the file when the merged table does not match the
    /// schema.
    pub fn with_preset(mut table: toml::Table, path: &Path) -> Result<Self, PipelineError> {
        let config = Self::deserialize(toml::Value::Table(table.clone()))
            .map_err(|e| PipelineError::invalid(path, e.message()))?;
        match config.preset {
            None => Ok(config),
            Some(ParamPreset::AuthorsPort) => {
                // The preset's saliency values sit under the file's own `[saliency]` keys.
                let mut base = toml::Table::try_from(SaliencyParams::authors_port())
                    .map_err(|e| PipelineError::invalid(path, e))?;
                if let Some(toml::Value::Table(own)) = table.remove("saliency") {
                    merge(&mut base, own);
                }
                table.insert("saliency".into(), toml::Value::Table(base));
                Self::deserialize(toml::Value::Table(table))
                    .map_err(|e| PipelineError::invalid(path, e.message()))
            }
        }
    }

    /// Whether the scene stage's sky detection runs for this config's detector.
    pub fn scene_sky_on(&self) -> bool {
        match self.scene.apply {
            SceneApply::Auto => self.detector == DetectorKind::Fused,
            SceneApply::On => true,
            SceneApply::Off => false,
        }
    }

    /// Reads and parses a pipeline config file.
    ///
    /// # Errors
    /// As [`PipelineConfig::from_toml_str`], plus [`PipelineError::Input`] when the file cannot
    /// be read.
    pub fn from_file(path: &Path) -> Result<Self, PipelineError> {
        let text = read_text(path)?;
        Self::from_toml_str(&text, path)
    }
}

impl TryFrom<toml::Table> for SceneConfig {
    type Error = String;

    /// `apply` and `mask` are the pipeline's; every other key must be a `SceneParams` key
    /// (unknown keys are refused, naming them).
    fn try_from(mut table: toml::Table) -> Result<Self, String> {
        let apply = match table.remove("apply") {
            Some(v) => SceneApply::deserialize(v).map_err(|e| format!("apply: {}", e.message()))?,
            None => SceneApply::default(),
        };
        let mask = match table.remove("mask") {
            Some(v) => Some(PathBuf::deserialize(v).map_err(|e| format!("mask: {}", e.message()))?),
            None => None,
        };
        let params = SceneParams::deserialize(toml::Value::Table(table))
            .map_err(|e| e.message().to_string())?;
        Ok(Self {
            apply,
            mask,
            params,
        })
    }
}

/// Merges `over` into `base`, table by table; values of `over` win.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Reads a UTF-8 text file, naming it in the error.
pub(crate) fn read_text(path: &Path) -> Result<String, PipelineError> {
    std::fs::read_to_string(path).map_err(|e| PipelineError::Input {
        path: path.to_path_buf(),
        message: format!("cannot read: {e}"),
    })
}

/// Sets the value at a dotted `key` (e.g. `shape.tail`) in a TOML table, creating
/// intermediate tables; used by sweeps and command-line overrides.
///
/// # Errors
/// [`PipelineError::Invalid`] when a non-table value is in the way.
pub fn set_dotted(
    table: &mut toml::Table,
    key: &str,
    value: toml::Value,
    source: &Path,
) -> Result<(), PipelineError> {
    let mut parts: Vec<&str> = key.split('.').collect();
    // Invariant: split always yields at least one part.
    let last = parts.pop().expect("split yields one part");
    let mut here = table;
    for part in parts {
        let entry = here
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        here = entry.as_table_mut().ok_or_else(|| {
            PipelineError::invalid(source, format!("`{key}`: `{part}` is not a table"))
        })?;
    }
    here.insert(last.to_string(), value);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn empty_config_is_the_spec_default() {
        let c = PipelineConfig::from_toml_str("", Path::new("x.toml")).unwrap();
        assert_eq!(c, PipelineConfig::default());
        assert_eq!(c.resolved_tracker(), TrackerKind::Centroid);
    }

    #[test]
    fn unknown_key_names_file_line_and_key() {
        let text = "detector = \"shape\"\n\n[shape]\nnot_a_key = 3\n";
        let err = PipelineConfig::from_toml_str(text, Path::new("cfg.toml")).unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("cfg.toml:4:"), "{msg}");
        assert!(msg.contains("not_a_key"), "{msg}");
    }

    #[test]
    fn wrong_type_names_file_and_line() {
        let text = "detector = 3\n";
        let msg = PipelineConfig::from_toml_str(text, Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(msg.starts_with("c.toml:1:"), "{msg}");
    }

    #[test]
    fn authors_port_preset_sets_saliency_defaults_under_explicit_keys() {
        let text = "preset = \"authors_port\"\n[saliency]\nn_levels = 8\n";
        let c = PipelineConfig::from_toml_str(text, Path::new("p.toml")).unwrap();
        let port = SaliencyParams::authors_port();
        assert_eq!(c.saliency.map_level, port.map_level);
        assert_ne!(c.saliency.map_level, SaliencyParams::default().map_level);
        assert_eq!(c.saliency.n_levels, 8);
        let err = PipelineConfig::from_toml_str("preset = \"nope\"\n", Path::new("p.toml"));
        assert!(err.unwrap_err().to_string().contains("nope"));
    }

    #[test]
    fn scene_stage_defaults_to_fused_only() {
        let c = PipelineConfig::from_toml_str("", Path::new("x.toml")).unwrap();
        assert!(!c.scene_sky_on());
        let c = PipelineConfig::from_toml_str("detector = \"fused\"", Path::new("x.toml")).unwrap();
        assert!(c.scene_sky_on());
        assert_eq!(c.resolved_tracker(), TrackerKind::Centroid);
        let text = "[scene]\napply = \"on\"\nmax_masked_fraction = 0.25\nmask = \"hw.png\"\n";
        let c = PipelineConfig::from_toml_str(text, Path::new("x.toml")).unwrap();
        assert!(c.scene_sky_on());
        assert_eq!(c.scene.params.max_masked_fraction, 0.25);
        assert_eq!(c.scene.mask.as_deref(), Some(Path::new("hw.png")));
        let bad = PipelineConfig::from_toml_str("[scene]\nnot_a_key = 1\n", Path::new("x.toml"));
        assert!(bad.unwrap_err().to_string().contains("not_a_key"));
    }

    #[test]
    fn dotted_keys_create_tables() {
        let mut t = toml::Table::new();
        set_dotted(&mut t, "a.b.c", toml::Value::Integer(3), Path::new("x")).unwrap();
        assert_eq!(t["a"]["b"]["c"].as_integer(), Some(3));
        let err = set_dotted(&mut t, "a.b.c.d", toml::Value::Integer(1), Path::new("x"));
        assert!(err.is_err());
    }
}
