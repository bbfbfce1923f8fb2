//! TOML experiments: a dataset, a pipeline, evaluation options, the paper's numbers for the
//! row, and an optional one-parameter sweep. See `configs/README.md` for every key.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use rocktrack_core::{FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_eval::EvalConfig;

use crate::config::{read_text, set_dotted};
use crate::dataset::DatasetSpec;
use crate::stages::{FrameResult, Pipeline, Timings};
use crate::{PipelineConfig, PipelineError};

/// One experiment file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSpec {
    /// Short name; DEFAULT the file stem.
    #[serde(default)]
    pub name: Option<String>,
    /// One-line description.
    #[serde(default)]
    pub title: String,
    /// The paper table this row belongs to (1 = saliency, 2 = shape), if any.
    #[serde(default)]
    pub table: Option<u8>,
    /// The row label in that table (`Lab`, `PANGU`, `SEEKER`).
    #[serde(default)]
    pub row: Option<String>,
    /// Frames and ground truth.
    pub dataset: DatasetSpec,
    /// Detector and tracker.
    #[serde(default)]
    pub pipeline: PipelineConfig,
    /// Evaluation options (paper defaults).
    #[serde(default)]
    pub eval: EvalConfig,
    /// The paper's reported numbers for this row.
    #[serde(default)]
    pub paper: Option<Scores>,
    /// A one-parameter sweep.
    #[serde(default)]
    pub sweep: Option<Sweep>,
}

/// A sweep: `key` (dotted, e.g. `pipeline.shape.tail_fraction`) takes each of `values`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// Dotted key into the experiment file.
    pub key: String,
    /// Values, in order.
    pub values: Vec<toml::Value>,
    /// Axis label; DEFAULT the key.
    #[serde(default)]
    pub label: Option<String>,
}

/// The numbers of one table row (the paper's columns, plus modern metrics).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scores {
    /// N-MODA (paper eq. 12).
    pub n_moda: Option<f64>,
    /// MOTA (paper eq. 13).
    pub mota: Option<f64>,
    /// Mean true positives per frame.
    pub avg_tp: Option<f64>,
    /// Mean false positives per frame.
    pub avg_fp: Option<f64>,
    /// Mean misses per frame.
    pub avg_fn: Option<f64>,
    /// Mean objects per frame (TP + FP + FN).
    pub avg_objs: Option<f64>,
    /// Miss rate, per-frame averaged.
    pub miss_rate: Option<f64>,
    /// True-positive rate, per-frame averaged.
    pub tpr: Option<f64>,
    /// Aggregate TPR ΣTP / ΣN_G.
    pub tpr_aggregate: Option<f64>,
    /// CLEAR-MOT MOTA (py-motmetrics convention, same IoU threshold).
    pub clear_mota: Option<f64>,
    /// IDF1.
    pub idf1: Option<f64>,
    /// HOTA.
    pub hota: Option<f64>,
    /// Recall at IoU 0.5 (detection experiments).
    pub recall_05: Option<f64>,
}

/// A loaded experiment: its spec, the file it came from and its raw table (for sweeps).
#[derive(Debug, Clone)]
pub struct Experiment {
    /// Name (file stem unless set).
    pub name: String,
    /// The parsed spec.
    pub spec: ExperimentSpec,
    /// The experiment file.
    pub path: PathBuf,
    raw: toml::Table,
}

impl Experiment {
    /// Reads and validates an experiment file.
    ///
    /// # Errors
    /// [`PipelineError::Config`] with file, line and key for schema errors.
    pub fn from_file(path: &Path) -> Result<Self, PipelineError> {
        let text = read_text(path)?;
        Self::from_toml_str(&text, path)
    }

    /// Parses an experiment from TOML `text` read from `path`.
    ///
    /// # Errors
    /// As [`Experiment::from_file`].
    pub fn from_toml_str(text: &str, path: &Path) -> Result<Self, PipelineError> {
        let spec: ExperimentSpec =
            toml::from_str(text).map_err(|e| PipelineError::from_toml(path, text, &e))?;
        let raw: toml::Table = text
            .parse()
            .map_err(|e| PipelineError::from_toml(path, text, &e))?;
        let name = spec.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map_or("experiment".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Self {
            name,
            spec,
            path: path.to_path_buf(),
            raw,
        })
    }

    /// The directory relative paths in the file are resolved against.
    pub fn base_dir(&self) -> PathBuf {
        self.path
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }

    /// A copy with the dotted `key` set to `value` (as a sweep does).
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] when the modified file no longer matches the schema.
    pub fn with_value(&self, key: &str, value: toml::Value) -> Result<Self, PipelineError> {
        let mut raw = self.raw.clone();
        raw.remove("sweep");
        set_dotted(&mut raw, key, value, &self.path)?;
        let spec: ExperimentSpec = raw.clone().try_into().map_err(|e: toml::de::Error| {
            PipelineError::invalid(&self.path, format!("{key}: {}", e.message()))
        })?;
        Ok(Self {
            name: self.name.clone(),
            spec,
            path: self.path.clone(),
            raw,
        })
    }
}

/// Where datasets are cached and how much of them to use.
#[derive(Debug, Clone)]
pub struct RunContext {
    /// Synthetic dataset cache.
    pub cache_dir: PathBuf,
    /// Truncate every dataset to this many frames.
    pub max_frames: Option<usize>,
    /// Run the `[sweep]` of each experiment (off for quick snapshot runs).
    pub sweeps: bool,
}

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepPoint {
    /// The swept value.
    pub value: String,
    /// The value as a number, when it is one.
    pub x: Option<f64>,
    /// The scores there.
    pub scores: Scores,
}

/// The outcome of an experiment.
#[derive(Debug, Clone)]
pub struct ExperimentResult {
    /// Number of frames evaluated.
    pub n_frames: usize,
    /// Frame size `(height, width)` of the first frame.
    pub dim: (usize, usize),
    /// Our scores.
    pub scores: Scores,
    /// Per-frame detector output with track ids.
    pub frames: Vec<FrameResult>,
    /// Ground truth per frame.
    pub gt: Vec<FrameLabels>,
    /// Dataset description.
    pub dataset: String,
    /// Timings of the main run.
    pub timings: Timings,
    /// Sweep points, if the experiment has a sweep.
    pub sweep: Vec<SweepPoint>,
}

/// Runs an experiment (and its sweep).
///
/// # Errors
/// Dataset, configuration and evaluation errors.
pub fn run_experiment(
    exp: &Experiment,
    ctx: &RunContext,
) -> Result<ExperimentResult, PipelineError> {
    let mut result = run_once(exp, ctx)?;
    if let Some(sweep) = exp.spec.sweep.as_ref().filter(|_| ctx.sweeps) {
        for value in &sweep.values {
            let variant = exp.with_value(&sweep.key, value.clone())?;
            let r = run_once(&variant, ctx)?;
            result.sweep.push(SweepPoint {
                value: value.to_string(),
                x: value
                    .as_float()
                    .or_else(|| value.as_integer().map(|i| i as f64)),
                scores: r.scores,
            });
        }
    }
    Ok(result)
}

fn run_once(exp: &Experiment, ctx: &RunContext) -> Result<ExperimentResult, PipelineError> {
    let base = exp.base_dir();
    let data = exp
        .spec
        .dataset
        .load(&base, &ctx.cache_dir, ctx.max_frames)?;
    let pipeline = Pipeline::new(exp.spec.pipeline.clone(), &exp.path)?;
    let (frames, timings, dim) = if data.is_sequence {
        let run = pipeline.run(data.source.as_ref(), &|_| {})?;
        (run.frames, run.timings, run.dim)
    } else {
        let (frames, timings) = pipeline.detect_all(data.source.as_ref(), &|_| {})?;
        (frames, timings, (0, 0))
    };
    let pred = predictions(&frames, data.is_sequence);
    let scores = crate::scoring::score(&data.gt, &pred, &exp.spec.eval, data.is_sequence)
        .map_err(|e| PipelineError::invalid(&exp.path, e))?;
    Ok(ExperimentResult {
        n_frames: frames.len(),
        dim,
        scores,
        frames,
        gt: data.gt,
        dataset: data.description,
        timings,
        sweep: Vec::new(),
    })
}

/// Tracked detections as labelled boxes. Untracked detections (stills) get ids by position.
pub fn predictions(frames: &[FrameResult], tracked: bool) -> Vec<FrameLabels> {
    frames
        .iter()
        .enumerate()
        .map(|(i, f)| FrameLabels {
            frame: FrameNumber::from_index(i),
            boxes: f
                .detections
                .iter()
                .enumerate()
                .map(|(k, d)| LabelledBox {
                    id: match (tracked, d.track_id) {
                        (true, Some(id)) => id,
                        _ => TrackId((i as u64) << 20 | k as u64),
                    },
                    bbox: d.bbox,
                    confidence: d.confidence,
                })
                .collect(),
        })
        .collect()
}
