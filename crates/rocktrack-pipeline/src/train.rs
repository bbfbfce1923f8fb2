//! Training the fused detector's verifier: candidates of labelled frames (procedural
//! analogues rendered with training seeds, real stills), their features and labels, grouped
//! k-fold cross-validation (whole sequences or images per fold), and the final model on all
//! data. `rocktrack train` and `cargo xtask train` run it; same spec and data give a
//! byte-identical model on any thread count.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_eval::EvalConfig;
use rocktrack_fused::{
    CandidateStage, FEATURE_NAMES, FrameCandidates, FusedParams, label_candidates, rank,
};
use rocktrack_learn::{CvReport, Dataset as Samples, GbdtParams, Model, cross_validate};
use rocktrack_scene::SceneParams;

use crate::PipelineError;
use crate::config::read_text;
use crate::dataset::DatasetSpec;
use crate::experiment::Scores;

/// A training spec (`configs/train/*.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSpec {
    /// Seed of the fold assignment. DEFAULT 1.
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Number of cross-validation folds. DEFAULT 5.
    #[serde(default = "default_folds")]
    pub folds: usize,
    /// A candidate is a positive sample when its box reaches this IoU with a ground-truth box.
    /// DEFAULT 0.4.
    #[serde(default = "default_label_iou")]
    pub label_iou: f64,
    /// IoU threshold of the cross-validated detection scores. DEFAULT 0.2 (the paper's).
    #[serde(default = "default_eval_iou")]
    pub eval_iou: f64,
    /// The labelled data.
    pub datasets: Vec<TrainData>,
    /// The boosted trees.
    #[serde(default)]
    pub gbdt: GbdtParams,
    /// Candidate parameters (must be those the model is used with).
    #[serde(default)]
    pub fused: FusedParams,
    /// Scene parameters.
    #[serde(default)]
    pub scene: SceneParams,
}

/// One labelled dataset of a training spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainData {
    /// Name in reports.
    pub name: String,
    /// Use every `stride`-th frame (consecutive frames of a sequence are near-duplicates).
    /// DEFAULT 1.
    #[serde(default = "default_stride")]
    pub stride: usize,
    /// Training weight of each of its samples (finite, `> 0`), e.g. to let a few real images
    /// count as much as many near-duplicate rendered frames. Cross-validated scores are
    /// unweighted. DEFAULT 1.
    #[serde(default = "default_weight")]
    pub weight: f64,
    /// The frames and their ground truth.
    pub dataset: DatasetSpec,
}

fn default_seed() -> u64 {
    1
}
fn default_folds() -> usize {
    5
}
fn default_label_iou() -> f64 {
    0.4
}
fn default_eval_iou() -> f64 {
    0.2
}
fn default_weight() -> f64 {
    1.0
}
fn default_stride() -> usize {
    1
}

/// Cross-validated detection scores of one training dataset: every frame scored by the fold
/// model that did not see its group.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DatasetCv {
    /// Dataset name.
    pub name: String,
    /// Frames used.
    pub n_frames: usize,
    /// Candidates scored.
    pub n_candidates: usize,
    /// Positive candidates.
    pub n_positive: usize,
    /// Ground-truth boxes.
    pub n_gt: usize,
    /// Fraction of ground-truth boxes that some candidate overlaps with IoU ≥ `eval_iou`
    /// (the recall a perfect verifier would reach).
    pub candidate_recall: f64,
    /// The same at IoU ≥ `label_iou`.
    pub candidate_recall_label: f64,
    /// Detection scores at the spec's `eval_iou` (paper columns, recall at 0.5).
    pub scores: Scores,
    /// COCO-style AP at IoU 0.2 of every ranked detection (also those below the reporting
    /// threshold).
    pub ap_02: Option<f64>,
    /// The same at IoU 0.5.
    pub ap_05: Option<f64>,
    /// Recall at IoU 0.2 of the 10 best detections per image.
    pub recall_at_10: Option<f64>,
    /// N-MODA with the reporting threshold at each of [`SWEEP_THRESHOLDS`].
    pub n_moda_at: Vec<f64>,
}

/// A row of the threshold sweep: a label and which dataset names it averages.
type DatasetGroup = (&'static str, fn(&str) -> bool);

/// Reporting thresholds of the cross-validated N-MODA sweep.
pub const SWEEP_THRESHOLDS: [f64; 6] = [0.3, 0.4, 0.5, 0.6, 0.7, 0.8];

/// What training produced.
#[derive(Debug, Clone)]
pub struct TrainOutcome {
    /// The model trained on every sample.
    pub model: Model,
    /// Cross-validation of the candidate classifier.
    pub cv: CvReport,
    /// Cross-validated detection scores per dataset.
    pub datasets: Vec<DatasetCv>,
    /// Number of samples.
    pub n_samples: usize,
}

impl TrainSpec {
    /// Reads and validates a training spec.
    ///
    /// # Errors
    /// [`PipelineError::Config`] with file, line and key; [`PipelineError::Input`] when it
    /// cannot be read.
    pub fn from_file(path: &Path) -> Result<Self, PipelineError> {
        let text = read_text(path)?;
        let spec: Self =
            toml::from_str(&text).map_err(|e| PipelineError::from_toml(path, &text, &e))?;
        if spec.datasets.is_empty() {
            return Err(PipelineError::invalid(
                path,
                "datasets: at least one is needed",
            ));
        }
        if !(2..=20).contains(&spec.folds) {
            return Err(PipelineError::invalid(
                path,
                format!("folds = {}: must be in [2, 20]", spec.folds),
            ));
        }
        for (name, v) in [("label_iou", spec.label_iou), ("eval_iou", spec.eval_iou)] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return Err(PipelineError::invalid(
                    path,
                    format!("{name} = {v}: must be in (0, 1]"),
                ));
            }
        }
        spec.gbdt
            .validate()
            .map_err(|e| PipelineError::invalid(path, format!("gbdt: {e}")))?;
        if let Some(d) = spec.datasets.iter().find(|d| d.stride == 0) {
            return Err(PipelineError::invalid(
                path,
                format!("datasets `{}`: stride must be at least 1", d.name),
            ));
        }
        if let Some(d) = spec
            .datasets
            .iter()
            .find(|d| !(d.weight.is_finite() && d.weight > 0.0))
        {
            return Err(PipelineError::invalid(
                path,
                format!(
                    "datasets `{}`: weight = {} must be finite and > 0",
                    d.name, d.weight
                ),
            ));
        }
        Ok(spec)
    }
}

/// The frames of one dataset with their candidates and ground truth.
struct LabelledFrames {
    /// Training weight of its samples.
    weight: f64,
    name: String,
    frames: Vec<(FrameCandidates, Vec<BBox>)>,
    /// Group id of each frame (one per sequence, one per still).
    groups: Vec<u64>,
}

/// Trains the verifier described by `spec` (read from `spec_path`; relative dataset paths are
/// resolved against its folder). Synthetic sequences are cached in `cache_dir`.
/// `progress` receives one line per stage.
///
/// # Errors
/// Dataset loading errors naming the file, invalid parameters, a dataset with no positive or
/// no negative sample.
pub fn train(
    spec: &TrainSpec,
    spec_path: &Path,
    cache_dir: &Path,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<TrainOutcome, PipelineError> {
    let base = spec_path
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
    let stage = CandidateStage::new(spec.fused.clone(), spec.scene)
        .map_err(|e| PipelineError::invalid(spec_path, e))?;
    let mut sets = Vec::new();
    let mut next_group = 0u64;
    for td in &spec.datasets {
        let data = td.dataset.load(&base, cache_dir, None)?;
        let idx: Vec<usize> = (0..data.source.len()).step_by(td.stride).collect();
        let frames = idx
            .par_iter()
            .map(|&i| {
                let frame = data.source.frame(i)?;
                let fc = stage
                    .candidates(&frame, None)
                    .map_err(|e| PipelineError::invalid(&data.source.name(i), e))?;
                let gt: Vec<BBox> = data.gt[i].boxes.iter().map(|b| b.bbox).collect();
                Ok((fc, gt))
            })
            .collect::<Result<Vec<_>, PipelineError>>()?;
        let groups = if data.is_sequence {
            next_group += 1;
            vec![next_group - 1; frames.len()]
        } else {
            let g = (next_group..next_group + frames.len() as u64).collect();
            next_group += frames.len() as u64;
            g
        };
        progress(&format!(
            "{}: {} frames, {} candidates",
            td.name,
            frames.len(),
            frames
                .iter()
                .map(|(fc, _)| fc.candidates.len())
                .sum::<usize>()
        ));
        sets.push(LabelledFrames {
            weight: td.weight,
            name: td.name.clone(),
            frames,
            groups,
        });
    }
    let names: Vec<String> = FEATURE_NAMES.iter().map(|s| s.to_string()).collect();
    let mut samples = Samples::new(names, Vec::new(), Vec::new(), Vec::new())
        .map_err(|e| PipelineError::invalid(spec_path, e))?;
    for set in &sets {
        for ((fc, gt), &group) in set.frames.iter().zip(&set.groups) {
            let labels = label_candidates(&fc.candidates, gt, spec.label_iou);
            for (row, label) in fc.features.iter().zip(labels) {
                samples
                    .push_weighted(row, label, group, set.weight)
                    .map_err(|e| PipelineError::invalid(spec_path, e))?;
            }
        }
    }
    progress(&format!(
        "{} samples; cross-validating",
        samples.n_samples()
    ));
    let cv = cross_validate(&samples, &spec.gbdt, spec.folds, spec.seed)
        .map_err(|e| PipelineError::invalid(spec_path, e))?;
    // Cross-validated detections: every frame ranked with its out-of-fold scores.
    let mut datasets = Vec::new();
    let mut offset = 0;
    let eval = EvalConfig {
        iou_threshold: spec.eval_iou,
        ..EvalConfig::default()
    };
    for set in sets {
        let (mut gt_frames, mut pred_frames, mut ranked_frames) =
            (Vec::new(), Vec::new(), Vec::new());
        let (mut n_candidates, mut n_positive) = (0, 0);
        let (mut n_gt, mut covered, mut covered_label) = (0usize, 0usize, 0usize);
        let n_frames = set.frames.len();
        for (i, (fc, gt)) in set.frames.into_iter().enumerate() {
            let n = fc.candidates.len();
            n_candidates += n;
            n_positive += label_candidates(&fc.candidates, &gt, spec.label_iou)
                .iter()
                .filter(|&&l| l)
                .count();
            for g in &gt {
                let best = fc
                    .candidates
                    .iter()
                    .map(|c| c.bbox.iou(g))
                    .fold(0.0, f64::max);
                n_gt += 1;
                covered += usize::from(best >= spec.eval_iou);
                covered_label += usize::from(best >= spec.label_iou);
            }
            let scores = cv.out_of_fold[offset..offset + n].to_vec();
            offset += n;
            let out = rank(fc, scores, &spec.fused);
            let frame = FrameNumber::from_index(i);
            gt_frames.push(labels(frame, gt.iter().map(|b| (*b, 1.0))));
            ranked_frames.push(labels(
                frame,
                out.ranked.iter().map(|d| (d.bbox, d.confidence)),
            ));
            pred_frames.push(labels(
                frame,
                out.detections.iter().map(|d| (d.bbox, d.confidence)),
            ));
        }
        let scores = crate::scoring::score(&gt_frames, &pred_frames, &eval, false)
            .map_err(|e| PipelineError::invalid(spec_path, e))?;
        let ap = rocktrack_eval::evaluate_detections(
            &gt_frames,
            &ranked_frames,
            &rocktrack_eval::ApParams::default(),
        )
        .map_err(|e| PipelineError::invalid(spec_path, e))?;
        // N-MODA of the same ranked detections at other reporting thresholds.
        let mut sweep = Vec::new();
        for &t in &SWEEP_THRESHOLDS {
            let kept: Vec<FrameLabels> = ranked_frames
                .iter()
                .map(|f| FrameLabels {
                    frame: f.frame,
                    boxes: f
                        .boxes
                        .iter()
                        .filter(|b| b.confidence >= t)
                        .copied()
                        .collect(),
                })
                .collect();
            let s = crate::scoring::score(&gt_frames, &kept, &eval, false)
                .map_err(|e| PipelineError::invalid(spec_path, e))?;
            sweep.push(s.n_moda.unwrap_or(0.0));
        }
        progress(&format!(
            "{}: cross-validated N-MODA {:.3}, recall {:.3}",
            set.name,
            scores.n_moda.unwrap_or(0.0),
            scores.tpr_aggregate.unwrap_or(0.0)
        ));
        datasets.push(DatasetCv {
            name: set.name,
            n_frames,
            n_candidates,
            n_positive,
            n_gt,
            candidate_recall: covered as f64 / n_gt.max(1) as f64,
            candidate_recall_label: covered_label as f64 / n_gt.max(1) as f64,
            scores,
            ap_02: ap.ap_at(0.2),
            ap_05: ap.ap_at(0.5),
            recall_at_10: ap.recall_at(0.2, 10),
            n_moda_at: sweep,
        });
    }
    progress("training the final model");
    let mut model =
        Model::train(&samples, &spec.gbdt).map_err(|e| PipelineError::invalid(spec_path, e))?;
    model.set_provenance(format!(
        "rocktrack train {} (rocktrack {}): {} samples from {}",
        spec_path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        env!("CARGO_PKG_VERSION"),
        samples.n_samples(),
        spec.datasets
            .iter()
            .map(|d| d.name.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(TrainOutcome {
        model,
        cv,
        datasets,
        n_samples: samples.n_samples(),
    })
}

/// Boxes of one frame, ids by position.
fn labels(frame: FrameNumber, boxes: impl Iterator<Item = (BBox, f64)>) -> FrameLabels {
    FrameLabels {
        frame,
        boxes: boxes
            .enumerate()
            .map(|(k, (bbox, confidence))| LabelledBox {
                id: TrackId(k as u64),
                bbox,
                confidence,
            })
            .collect(),
    }
}

/// Reads a verifier model file.
///
/// # Errors
/// [`PipelineError::Input`] naming the file when it cannot be read or is not a valid model.
pub fn read_model(path: &Path) -> Result<Model, PipelineError> {
    let text = read_text(path)?;
    Model::from_json(&text).map_err(|e| PipelineError::Input {
        path: path.to_path_buf(),
        message: format!("not a valid verifier model: {e}"),
    })
}

/// A Markdown report of a training run: the candidate classifier's cross-validation per fold
/// and the cross-validated detection scores per dataset.
pub fn render_report(spec: &TrainSpec, outcome: &TrainOutcome) -> String {
    let cv = &outcome.cv;
    let mut out = format!(
        "## Verifier training\n\n{} samples, {} features, {}-fold grouped cross-validation \
         (seed {}), positives at IoU ≥ {}.\n\n| fold | train | test | test positives | AUC | AP | log loss |\n|---:|---:|---:|---:|---:|---:|---:|\n",
        outcome.n_samples,
        FEATURE_NAMES.len(),
        cv.k,
        spec.seed,
        spec.label_iou
    );
    for f in &cv.folds {
        out.push_str(&format!(
            "| {} | {} | {} | {} | {:.4} | {:.4} | {:.4} |\n",
            f.fold, f.n_train, f.n_test, f.n_test_positive, f.auc, f.average_precision, f.log_loss
        ));
    }
    out.push_str(&format!(
        "\nMean AUC {:.4}, pooled out-of-fold AUC {:.4}, mean AP {:.4}.\n\n",
        cv.mean_auc, cv.pooled_auc, cv.mean_average_precision
    ));
    out.push_str(&format!(
        "### Cross-validated detections (IoU {})\n\n| dataset | frames | GT boxes | candidates | positives | candidate recall | at label IoU | AP@0.2 | AP@0.5 | R@10 | N-MODA | Avg Tp/Img | Avg Fp/Img | Avg Fn/Img | Recall | Recall@0.5 | Precision |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
        spec.eval_iou
    ));
    let f = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.3}"));
    for d in &outcome.datasets {
        let s = &d.scores;
        let precision = match (s.avg_tp, s.avg_fp) {
            (Some(tp), Some(fp)) if tp + fp > 0.0 => Some(tp / (tp + fp)),
            _ => None,
        };
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.3} | {:.3} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            d.name,
            d.n_frames,
            d.n_gt,
            d.n_candidates,
            d.n_positive,
            d.candidate_recall,
            d.candidate_recall_label,
            f(d.ap_02),
            f(d.ap_05),
            f(d.recall_at_10),
            f(s.n_moda),
            f(s.avg_tp),
            f(s.avg_fp),
            f(s.avg_fn),
            f(s.tpr_aggregate),
            f(s.recall_05),
            f(precision)
        ));
    }
    out.push_str(
        "\n### Mean cross-validated N-MODA against the reporting threshold\n\n| datasets |",
    );
    for t in SWEEP_THRESHOLDS {
        out.push_str(&format!(" {t} |"));
    }
    out.push_str("\n|---|");
    out.push_str(&"---:|".repeat(SWEEP_THRESHOLDS.len()));
    out.push('\n');
    let groups: [DatasetGroup; 4] = [
        ("lab-*", |n| n.starts_with("lab")),
        ("pangu-*", |n| n.starts_with("pangu")),
        ("seeker-*", |n| n.starts_with("seeker")),
        ("others", |n| {
            !["lab", "pangu", "seeker"].iter().any(|p| n.starts_with(p))
        }),
    ];
    for (label, pick) in groups {
        let picked: Vec<&DatasetCv> = outcome.datasets.iter().filter(|d| pick(&d.name)).collect();
        if picked.is_empty() {
            continue;
        }
        out.push_str(&format!("| {label} |"));
        for i in 0..SWEEP_THRESHOLDS.len() {
            let mean = picked.iter().map(|d| d.n_moda_at[i]).sum::<f64>() / picked.len() as f64;
            out.push_str(&format!(" {mean:.3} |"));
        }
        out.push('\n');
    }
    out
}
