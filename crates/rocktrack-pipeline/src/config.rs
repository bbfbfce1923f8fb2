//! Configuration of a detection-and-tracking pipeline: which detector, which tracker, and all
//! their parameters. Every default is the owning crate's `Default` (the spec DEFAULTs), so a
//! config file names only what it changes.

use std::path::Path;

use serde::{Deserialize, Serialize};

use rocktrack_saliency::SaliencyParams;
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
/// tail_fraction = 0.05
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
}

impl PipelineConfig {
    /// The tracker actually used: `Auto` resolved by the detector.
    pub fn resolved_tracker(&self) -> TrackerKind {
        match (self.tracker, self.detector) {
            (TrackerKind::Auto, DetectorKind::Saliency) => TrackerKind::Centroid,
            (TrackerKind::Auto, DetectorKind::Shape) => TrackerKind::Shape,
            (t, _) => t,
        }
    }

    /// Parses a pipeline config from TOML `text` read from `path` (used in messages).
    ///
    /// # Errors
    /// [`PipelineError::Config`] with file, line, column and key for unknown keys, wrong types
    /// and malformed TOML.
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, PipelineError> {
        toml::from_str(text).map_err(|e| PipelineError::from_toml(path, text, &e))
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

/// Reads a UTF-8 text file, naming it in the error.
pub(crate) fn read_text(path: &Path) -> Result<String, PipelineError> {
    std::fs::read_to_string(path).map_err(|e| PipelineError::Input {
        path: path.to_path_buf(),
        message: format!("cannot read: {e}"),
    })
}

/// Sets the value at a dotted `key` (e.g. `shape.tail_fraction`) in a TOML table, creating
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
    fn dotted_keys_create_tables() {
        let mut t = toml::Table::new();
        set_dotted(&mut t, "a.b.c", toml::Value::Integer(3), Path::new("x")).unwrap();
        assert_eq!(t["a"]["b"]["c"].as_integer(), Some(3));
        let err = set_dotted(&mut t, "a.b.c.d", toml::Value::Integer(1), Path::new("x"));
        assert!(err.is_err());
    }
}
