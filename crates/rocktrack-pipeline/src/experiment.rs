//! TOML experiments: a dataset, a pipeline, evaluation options, the paper's numbers for the
//! row, and an optional one-parameter sweep. See `configs/README.md` for every key.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use rocktrack_core::{Detection, FrameLabels, FrameNumber, LabelledBox, TrackId};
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
    /// The paper tables this row appears in: `table = 1` (saliency), `table = 2` (shape) or
    /// `table = [1, 2]` (one run shown in both, e.g. the fused detector). DEFAULT none: the
    /// experiment goes to the "other experiments" table.
    #[serde(default, deserialize_with = "tables_from_toml")]
    pub table: Vec<PaperTable>,
    /// The row label in that table (`Lab`, `PANGU`, `SEEKER`).
    #[serde(default)]
    pub row: Option<String>,
    /// The Source column of the row: what produced it (`rocktrack` for the spec defaults,
    /// `fused`, `authors' port`). DEFAULT [`DEFAULT_SOURCE`].
    #[serde(default = "default_source")]
    pub source: String,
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

/// The Source label of experiments that do not set one: the spec-default pipelines.
pub const DEFAULT_SOURCE: &str = "rocktrack";

fn default_source() -> String {
    DEFAULT_SOURCE.to_string()
}

/// One of the paper's result tables. In TOML the table's number: `1` or `2`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "i64", into = "i64")]
pub enum PaperTable {
    /// Table 1: the saliency pipeline.
    Saliency,
    /// Table 2: the shape pipeline.
    Shape,
}

impl PaperTable {
    /// Both tables, in the paper's order.
    pub const ALL: [PaperTable; 2] = [PaperTable::Saliency, PaperTable::Shape];

    /// The table's number in the paper (1 or 2).
    pub fn number(self) -> i64 {
        match self {
            PaperTable::Saliency => 1,
            PaperTable::Shape => 2,
        }
    }
}

impl TryFrom<i64> for PaperTable {
    type Error = String;

    fn try_from(n: i64) -> Result<Self, String> {
        match n {
            1 => Ok(PaperTable::Saliency),
            2 => Ok(PaperTable::Shape),
            _ => Err(format!("table must be 1 (saliency) or 2 (shape), not {n}")),
        }
    }
}

impl From<PaperTable> for i64 {
    fn from(t: PaperTable) -> i64 {
        t.number()
    }
}

/// `table = N` or `table = [N, ...]`: sorted, without repeats.
fn tables_from_toml<'de, D>(de: D) -> Result<Vec<PaperTable>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    use serde::de::Error as _;
    let value = toml::Value::deserialize(de)?;
    let items = match value {
        toml::Value::Array(items) => items,
        one => vec![one],
    };
    let mut tables = items
        .into_iter()
        .map(|v| match v {
            toml::Value::Integer(n) => PaperTable::try_from(n).map_err(D::Error::custom),
            other => Err(D::Error::custom(format!(
                "table must be 1, 2 or a list of them, not {other}"
            ))),
        })
        .collect::<Result<Vec<_>, _>>()?;
    tables.sort();
    tables.dedup();
    Ok(tables)
}

/// A sweep: `key` (dotted, e.g. `pipeline.shape.tail`) takes each of `values`.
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
    /// COCO AP at IoU 0.2 of the ranked (scored) detections, frames as images.
    pub ap_02: Option<f64>,
    /// COCO AP at IoU 0.5 of the ranked detections.
    pub ap_05: Option<f64>,
    /// Recall at IoU 0.2 with at most the 10 best-scored detections per frame.
    pub recall_at_10: Option<f64>,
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
        let mut spec: ExperimentSpec =
            toml::from_str(text).map_err(|e| PipelineError::from_toml(path, text, &e))?;
        let raw: toml::Table = text
            .parse()
            .map_err(|e| PipelineError::from_toml(path, text, &e))?;
        resolve_preset(&mut spec, &raw, path)?;
        // Settings under which the experiment would run and report nothing meaningful.
        if spec.sweep.as_ref().is_some_and(|s| s.values.is_empty()) {
            return Err(PipelineError::invalid(
                path,
                "sweep.values is empty: the sweep would run nothing (list at least one value)",
            ));
        }
        if spec.eval.iou_threshold == 0.0 {
            return Err(PipelineError::invalid(
                path,
                "eval.iou_threshold = 0 would count every mapped pair, overlapping or not, as \
                 a true positive: it must be in (0, 1], as for `rocktrack eval --iou`",
            ));
        }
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

    /// A copy with the dotted `key` set to `value`, its `[sweep]` kept (`rocktrack experiment
    /// --set`). The modified file is checked as [`Experiment::from_toml_str`] checks a file.
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] when the modified file no longer matches the schema or
    /// would run nothing meaningful.
    pub fn with_override(&self, key: &str, value: toml::Value) -> Result<Self, PipelineError> {
        let mut raw = self.raw.clone();
        set_dotted(&mut raw, key, value, &self.path)?;
        let text = toml::to_string(&raw).map_err(|e| PipelineError::invalid(&self.path, e))?;
        let mut exp = Self::from_toml_str(&text, &self.path).map_err(|e| {
            let message = match e {
                PipelineError::Config { message, .. } | PipelineError::Invalid { message, .. } => {
                    message
                }
                other => other.to_string(),
            };
            PipelineError::invalid(&self.path, format!("--set {key}: {message}"))
        })?;
        exp.name.clone_from(&self.name);
        Ok(exp)
    }

    /// The number of runs [`run_experiment`] makes under `ctx`: the main run, plus one per
    /// sweep value when sweeps are on.
    pub fn n_runs(&self, ctx: &RunContext) -> usize {
        1 + self
            .spec
            .sweep
            .as_ref()
            .filter(|_| ctx.sweeps)
            .map_or(0, |s| s.values.len())
    }

    /// A copy with the dotted `key` set to `value` (as a sweep does).
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] when the modified file no longer matches the schema.
    pub fn with_value(&self, key: &str, value: toml::Value) -> Result<Self, PipelineError> {
        let mut raw = self.raw.clone();
        raw.remove("sweep");
        set_dotted(&mut raw, key, value, &self.path)?;
        let mut spec: ExperimentSpec = raw.clone().try_into().map_err(|e: toml::de::Error| {
            PipelineError::invalid(&self.path, format!("{key}: {}", e.message()))
        })?;
        resolve_preset(&mut spec, &raw, &self.path)?;
        Ok(Self {
            name: self.name.clone(),
            spec,
            path: self.path.clone(),
            raw,
        })
    }
}

/// Applies the `[pipeline]` table's `preset` (plain serde parsing ignores it; see
/// [`PipelineConfig::with_preset`]).
fn resolve_preset(
    spec: &mut ExperimentSpec,
    raw: &toml::Table,
    path: &Path,
) -> Result<(), PipelineError> {
    if spec.pipeline.preset.is_some()
        && let Some(toml::Value::Table(pipeline)) = raw.get("pipeline")
    {
        spec.pipeline = PipelineConfig::with_preset(pipeline.clone(), path)?;
    }
    Ok(())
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

/// Where [`run_experiment_with_progress`] is: run `run` of `runs` (0 is the main run, then
/// each sweep value), `frames_done` of its `frames` frames processed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RunProgress {
    /// The run, 0-based (0: the main run; then the sweep values in order).
    pub run: usize,
    /// Runs in all ([`Experiment::n_runs`]).
    pub runs: usize,
    /// Frames of this run processed so far.
    pub frames_done: usize,
    /// Frames of this run.
    pub frames: usize,
}

/// Runs an experiment (and its sweep).
///
/// # Errors
/// Dataset, configuration and evaluation errors.
pub fn run_experiment(
    exp: &Experiment,
    ctx: &RunContext,
) -> Result<ExperimentResult, PipelineError> {
    run_experiment_with_progress(exp, ctx, &|_| {})
}

/// [`run_experiment`], calling `progress` as frames are processed (from worker threads, in
/// no particular order within a run). The results do not depend on it.
///
/// # Errors
/// As [`run_experiment`].
pub fn run_experiment_with_progress(
    exp: &Experiment,
    ctx: &RunContext,
    progress: &(dyn Fn(RunProgress) + Sync),
) -> Result<ExperimentResult, PipelineError> {
    let runs = exp.n_runs(ctx);
    let mut result = run_once(exp, ctx, &|frames_done, frames| {
        progress(RunProgress {
            run: 0,
            runs,
            frames_done,
            frames,
        })
    })?;
    if let Some(sweep) = exp.spec.sweep.as_ref().filter(|_| ctx.sweeps) {
        for (k, value) in sweep.values.iter().enumerate() {
            let variant = exp.with_value(&sweep.key, value.clone())?;
            let r = run_once(&variant, ctx, &|frames_done, frames| {
                progress(RunProgress {
                    run: k + 1,
                    runs,
                    frames_done,
                    frames,
                })
            })?;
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

fn run_once(
    exp: &Experiment,
    ctx: &RunContext,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<ExperimentResult, PipelineError> {
    let base = exp.base_dir();
    let data = exp
        .spec
        .dataset
        .load(&base, &ctx.cache_dir, ctx.max_frames)?;
    let pipeline = Pipeline::new(exp.spec.pipeline.clone(), &exp.path)?;
    let total = data.source.len();
    progress(0, total);
    let each = |n: usize| progress(n, total);
    let (frames, timings, dim) = if data.is_sequence {
        let run = pipeline.run(data.source.as_ref(), &each)?;
        (run.frames, run.timings, run.dim)
    } else {
        let (frames, timings) = pipeline.detect_all(data.source.as_ref(), &each)?;
        (frames, timings, (0, 0))
    };
    let pred = predictions(&frames, data.is_sequence);
    let invalid = |e| PipelineError::invalid(&exp.path, e);
    let ap = crate::scoring::average_precision(&data.gt, &ranked_predictions(&frames))
        .map_err(invalid)?;
    let scores = crate::scoring::score(&data.gt, &pred, &exp.spec.eval, data.is_sequence)
        .map_err(invalid)?
        .with_ap(&ap);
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

/// Every frame's ranked (scored) detections as labelled boxes, confidences kept, ids by
/// position: the input of [`crate::average_precision`].
pub fn ranked_predictions(frames: &[FrameResult]) -> Vec<FrameLabels> {
    labelled(frames.iter().map(|f| f.ranked.as_slice()), false)
}

/// Tracked detections as labelled boxes. Untracked detections (stills) get ids by position.
pub fn predictions(frames: &[FrameResult], tracked: bool) -> Vec<FrameLabels> {
    labelled(frames.iter().map(|f| f.detections.as_slice()), tracked)
}

fn labelled<'a>(frames: impl Iterator<Item = &'a [Detection]>, tracked: bool) -> Vec<FrameLabels> {
    frames
        .enumerate()
        .map(|(i, dets)| FrameLabels {
            frame: FrameNumber::from_index(i),
            boxes: dets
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

#[cfg(test)]
mod tests {
    use rocktrack_saliency::SaliencyParams;

    use super::*;

    #[test]
    fn experiments_that_would_do_nothing_are_errors() {
        let base = "[dataset]\nkind = \"mot\"\npath = \"x\"\n";
        let p = Path::new("e.toml");
        let err = Experiment::from_toml_str(
            &format!("{base}[sweep]\nkey = \"pipeline.shape.tail\"\nvalues = []\n"),
            p,
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("sweep.values is empty"), "{err}");
        let err = Experiment::from_toml_str(&format!("{base}[eval]\niou_threshold = 0\n"), p)
            .unwrap_err()
            .to_string();
        assert!(err.contains("(0, 1]"), "{err}");
        assert!(Experiment::from_toml_str(base, p).is_ok());
    }

    #[test]
    fn pipeline_preset_applies_in_experiment_files_and_sweep_variants() {
        let text = "[dataset]\nkind = \"synth\"\npreset = \"lab\"\n[pipeline]\npreset = \"authors_port\"\n[pipeline.saliency]\nn_levels = 8\n";
        let exp = Experiment::from_toml_str(text, Path::new("port.toml")).unwrap();
        let port = SaliencyParams::authors_port();
        assert_ne!(port.map_level, SaliencyParams::default().map_level);
        assert_eq!(exp.spec.pipeline.saliency.map_level, port.map_level);
        assert_eq!(exp.spec.pipeline.saliency.roi, port.roi);
        assert_eq!(exp.spec.pipeline.saliency.n_levels, 8);
        let variant = exp
            .with_value("pipeline.saliency.n_levels", toml::Value::Integer(7))
            .unwrap();
        assert_eq!(variant.spec.pipeline.saliency.map_level, port.map_level);
        assert_eq!(variant.spec.pipeline.saliency.n_levels, 7);
        // Without the preset the spec defaults stay.
        let plain = Experiment::from_toml_str(
            "[dataset]\nkind = \"synth\"\npreset = \"lab\"\n",
            Path::new("plain.toml"),
        )
        .unwrap();
        assert_eq!(plain.spec.pipeline.saliency, SaliencyParams::default());
    }
}
