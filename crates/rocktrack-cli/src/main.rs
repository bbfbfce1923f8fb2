//! The `rocktrack` command line: detect, track, evaluate, draw saliency maps, render overlays,
//! synthesise sequences and run experiments. See `rocktrack --help`.
//!
//! Exit codes: 0 success, 2 bad input or usage, 1 internal error. Every output file is written
//! atomically (temporary file, then rename), and every output folder too (sibling temporary
//! folder, then rename; an existing folder is refused unless `--force`; a lock file refuses a
//! concurrent writer), so a failed or killed run leaves no partial output. An output that is
//! (or holds) an input is refused before any work starts.

mod applies;
mod archive;
mod commands;
mod eval_options;
mod evaluate;
mod figures;
mod guard;
mod labels;
mod output;
mod stretch;

use std::process::ExitCode;

use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};

use std::path::PathBuf;

/// Examples shown by `rocktrack --help`.
const EXAMPLES: &str = "\
Examples:
  rocktrack synth --preset lab --frames 30 -o lab30
  rocktrack track --pipeline saliency lab30 -o lab30/pred.txt
  rocktrack eval --gt lab30/gt/gt.txt --pred lab30/pred.txt
  rocktrack saliency lab30/img1/000001.png -o figs
  rocktrack render --pred lab30/pred.txt lab30 -o overlay
  rocktrack experiment configs/paper --report target/reproduce
  rocktrack track --pipeline fused seq/ -o pred.txt
  rocktrack train configs/train/fused.toml -o model.json
  rocktrack manifest archive/ -o manifest.jsonl
  rocktrack track --manifest manifest.jsonl --shard 0/4 archive/ -o out/";

#[derive(Debug, Parser)]
#[command(name = "rocktrack", version, about = "Detect and track rocks in planetary-rover camera sequences", after_help = EXAMPLES)]
struct Cli {
    /// Worker threads (default: all cores; at most 4 per core, larger values are capped with
    /// a note). Results do not depend on it.
    #[arg(long, global = true, value_name = "N")]
    threads: Option<usize>,
    /// No progress bars, notes or summary lines (reports and tables are still printed).
    #[arg(long, short, global = true)]
    quiet: bool,
    /// Print per-stage timings to stderr: load, detect, track and write per frame (median and
    /// p90). Only `detect`, `track` and `experiment` time anything; elsewhere it is refused.
    #[arg(long, global = true)]
    timings: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Detect rocks in an image, a directory of frames or a MOT sequence (no track ids).
    #[command(
        long_about = DETECT_ABOUT,
        after_help = "Example:\n  rocktrack detect --pipeline shape frames/ -o dets.txt"
    )]
    Detect(RunArgs),
    /// Detect and track rocks through a sequence (one frame size).
    #[command(
        long_about = TRACK_ABOUT,
        after_help = "Example:\n  rocktrack track --pipeline saliency --gate-px 40 seq/ -o pred.txt"
    )]
    Track(RunArgs),
    /// Evaluate predictions against ground truth (MOTChallenge files or sequence folders).
    #[command(
        after_help = "Example:\n  rocktrack eval --gt seq/gt/gt.txt --pred pred.txt --iou 0.2 --metrics paper,clear"
    )]
    Eval(EvalArgs),
    /// Write the saliency heat map, conspicuity maps and Otsu ROI mask of an image as figures.
    #[command(
        long_about = SALIENCY_ABOUT,
        after_help = "Example:\n  rocktrack saliency frame.png -o figs/ --npy"
    )]
    Saliency(SaliencyArgs),
    /// Draw predicted boxes and track ids over the frames.
    #[command(after_help = "Example:\n  rocktrack render --pred pred.txt seq/ -o overlay/")]
    Render(RenderArgs),
    /// Render a synthetic sequence with ground truth in the MOTChallenge layout.
    #[command(
        after_help = "Example:\n  rocktrack synth --preset pangu --seed 7 --frames 20 -o pangu7"
    )]
    Synth(SynthArgs),
    /// Run TOML experiments (files or directories of them) and print the paper's tables.
    #[command(
        after_help = "Example:\n  rocktrack experiment configs/paper/shape-lab.toml --report out/"
    )]
    Experiment(ExperimentArgs),
    /// Train the fused detector's verifier model and report its cross-validation.
    #[command(
        after_help = "Example:\n  rocktrack train configs/train/fused.toml -o model.json --report cv.md"
    )]
    Train(TrainArgs),
    /// List the sequences under an archive folder as a manifest (JSON Lines: id, kind,
    /// frames, size, file-list hash), for sharded batch runs.
    #[command(after_help = "Example:\n  rocktrack manifest archive/ -o manifest.jsonl")]
    Manifest(archive::ManifestArgs),
}

/// `detect --help`: the pipelines and which flags apply to which.
const DETECT_ABOUT: &str = "\
Detect rocks in an image, a directory of frames or a MOT sequence (no track ids; id -1).

Pipelines (--pipeline, default saliency):
  saliency  Itti-Koch-Niebur saliency -> Otsu ROIs (paper pipeline A). Keys: [saliency], --preset.
  shape     two-tail percentile blobs -> contours -> Hu moments (paper pipeline B). Keys: [shape],
            --tail-fraction.
  fused     rocktrack's own detector: scene mask, both cues, a learned verifier with confidences.
            Keys: [fused], --model.
--mask and [scene] apply to every pipeline. A flag or --set key the chosen pipeline does not
use is refused (exit 2); detect runs no tracker, so tracker flags and keys are refused too.";

/// `track --help`.
const TRACK_ABOUT: &str = "\
Detect and track rocks through a sequence (one frame size).

Pipelines (--pipeline, default saliency) and their trackers (tracker = \"auto\"):
  saliency  Itti-Koch-Niebur saliency -> Otsu ROIs (paper pipeline A) + the centroid tracker
            (k-NN, paper eq. 4; --gate-px, [centroid_tracker]). Keys: [saliency], --preset.
  shape     two-tail percentile blobs -> contours -> Hu moments (paper pipeline B) + the shape
            tracker (Hu-moment I1 cost; --max-cost, [shape_tracker]). Keys: [shape], --tail-fraction.
  fused     rocktrack's own detector: scene mask, both cues, a learned verifier with confidences,
            + the centroid tracker. Keys: [fused], --model.
--mask and [scene] apply to every pipeline. A flag or --set key the chosen pipeline or tracker
does not use is refused (exit 2).";

/// `saliency --help`.
const SALIENCY_ABOUT: &str = "\
Write the paper's Fig. 2 and 3 for one image, every figure at the frame's size:
  saliency_overlay.png   the saliency map over the frame, ROI outlines in white
  saliency_map.png       the saliency map S (upsampled bilinearly from its pyramid level), with a
                         colour bar of its values
  conspicuity_*.png      the intensity, colour and orientation conspicuity maps, with colour bars
  roi_mask.png, rois.png the Otsu ROI mask; the frame with ROI outlines and numbered boxes
  histogram.png          the histogram of the 8-bit saliency map with Otsu's level t*
--npy adds the raw maps (float32, map resolution) as .npy arrays. Only [saliency] keys apply
(--set of other tables is refused); saliency.keep_feature_maps is refused (no feature maps are
written).";

/// The detectors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PipelineArg {
    /// Itti–Koch–Niebur saliency → Otsu ROIs (paper pipeline A; the default).
    Saliency,
    /// Two-tail percentile blobs → contours → Hu moments (paper pipeline B).
    Shape,
    /// rocktrack's fused detector: scene mask, both cues, learned verifier with confidences.
    Fused,
}

/// Named parameter presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ParamPresetArg {
    /// The saliency behaviour of the authors' ROS port (spec §4).
    AuthorsPort,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum OutFormat {
    /// MOTChallenge text `frame,id,x,y,w,h,conf,-1,-1,-1`.
    Mot,
    /// One JSON object per line.
    Jsonl,
    /// Comma-separated values with a header (file, frame, id, box, conf, area, centroid, Hu).
    Csv,
    /// One JSON document: an array of the JSON Lines objects.
    Json,
    /// COCO detection results (what pycocotools' `loadRes` reads); ids from --coco-gt.
    Coco,
}

#[derive(Debug, Clone, Args)]
struct RunArgs {
    /// Detector (overrides `detector` of the config; default: saliency).
    #[arg(long, value_enum)]
    pipeline: Option<PipelineArg>,
    /// Pipeline config TOML (see configs/README.md; default: none, every key at its default).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override a config value, e.g. `--set shape.max_blobs=8` (repeatable; default: none).
    /// Keys of a table the pipeline does not use are refused.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Tail fraction H of the shape pipeline's percentile thresholds, in (0, 0.5) (default:
    /// 0.05; shape pipeline only).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    tail_fraction: Option<f64>,
    /// Distance gate of the centroid tracker in pixels (default: 5 % of the frame width;
    /// track with the saliency or fused pipeline only).
    #[arg(long, value_name = "PX", allow_hyphen_values = true)]
    gate_px: Option<f64>,
    /// Acceptance threshold of the shape tracker, I1 distance (default: 0.1; track with the
    /// shape pipeline only).
    #[arg(long, value_name = "COST", allow_hyphen_values = true)]
    max_cost: Option<f64>,
    /// Parameter preset under the config's explicit keys (`preset = "authors_port"`; default:
    /// none; saliency pipeline only).
    #[arg(long, value_enum)]
    preset: Option<ParamPresetArg>,
    /// Verifier model of the fused detector (default: the shipped model; fused pipeline only).
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// Static camera mask PNG (non-zero = rover or lander hardware), the frames' size
    /// (default: none; every pipeline).
    #[arg(long, value_name = "PNG")]
    mask: Option<PathBuf>,
    /// Output format (default: by extension, `.jsonl` → jsonl, `.json` → json, `.csv` → csv,
    /// else MOT; coco with --coco-gt).
    #[arg(long, value_enum)]
    format: Option<OutFormat>,
    /// COCO ground truth whose image ids (matched by file name) and rock category the COCO
    /// output uses (default: image id = frame number, category 1).
    #[arg(long, value_name = "JSON", conflicts_with = "manifest")]
    coco_gt: Option<PathBuf>,
    /// Maximum pixels per decoded image (decompression-bomb guard; default: 100000000).
    #[arg(long, value_name = "N")]
    max_pixels: Option<u64>,
    /// Sample scaling of images with more than 8 bits: `auto` (default: the full range of
    /// the sample type, with a warning when a frame uses less than 1/16 of it), `bits=N` (N-bit
    /// data, e.g. `bits=12` for 12-bit samples in 16-bit PNGs) or `none` (as auto, no warning).
    #[arg(long, value_name = "auto|none|bits=N")]
    stretch: Option<String>,
    /// Archive manifest (`rocktrack manifest`): run its sequences under INPUT (the archive
    /// root), one output file `OUT/<id>.txt` per sequence plus a `.done` record; finished
    /// sequences are skipped on a re-run (default: none, INPUT is one input).
    #[arg(long, value_name = "JSONL")]
    manifest: Option<PathBuf>,
    /// With --manifest: only shard I of N (`I/N`, 0-based; `env/N` reads I from
    /// SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX). Default: `0/1`, every sequence.
    #[arg(long, value_name = "I/N", requires = "manifest")]
    shard: Option<String>,
    /// An image, a `*.lst` image list, a directory of frames, or a MOTChallenge sequence
    /// folder (with --manifest: the archive root).
    input: PathBuf,
    /// Output file (with --manifest: the output folder).
    #[arg(short, long, value_name = "OUT")]
    output: PathBuf,
}

#[derive(Debug, Args)]
struct EvalArgs {
    /// Ground truth: a MOT file, a sequence folder (gt/gt.txt), a folder of sequence folders,
    /// a COCO JSON, a YOLO label folder (beside images/), a mask folder, or detect's output.
    #[arg(long)]
    gt: PathBuf,
    /// Predictions: a MOT file, a folder of `<sequence>.txt` files, detect's JSON Lines, JSON,
    /// CSV or COCO results.
    #[arg(long)]
    pred: PathBuf,
    /// Format of --gt (default: recognised from its layout and content).
    #[arg(long, value_enum, value_name = "FORMAT")]
    gt_format: Option<labels::LabelFormatArg>,
    /// Format of --pred (default: recognised from its layout and content).
    #[arg(long, value_enum, value_name = "FORMAT")]
    pred_format: Option<labels::LabelFormatArg>,
    /// IoU threshold of a true positive in the paper metrics (N-MODA, MOTA, TP/FP/FN) and of
    /// AP (also reported at 0.5), in (0, 1]. CLEAR MOT and IDF1 use --clear-iou.
    #[arg(long, default_value_t = 0.2, allow_hyphen_values = true)]
    iou: f64,
    /// IoU threshold of CLEAR MOT and IDF1, in (0, 1] (0.5, as TrackEval and the README's
    /// tables).
    #[arg(
        long,
        value_name = "IOU",
        default_value_t = 0.5,
        allow_hyphen_values = true
    )]
    clear_iou: f64,
    /// Metric families, comma separated: paper, clear, identity, hota, ap (COCO average
    /// precision at --iou and 0.5 from the predictions' conf column, with recall@10).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "paper,clear,identity,hota,ap"
    )]
    metrics: Vec<MetricFamily>,
    /// CLEAR MOT and IDF1 rules where py-motmetrics and TrackEval differ (HOTA is always
    /// TrackEval's).
    #[arg(long, value_enum, default_value_t = ConventionArg::Trackeval)]
    convention: ConventionArg,
    /// Paper metrics: order of the one-to-one assignment and the --iou threshold.
    #[arg(long, value_enum, default_value_t = eval_options::MatchingArg::AssignThenThreshold)]
    matching: eval_options::MatchingArg,
    /// Paper metrics: per-frame normaliser Nᵗ of N-MODA and MOTA.
    #[arg(long, value_enum, default_value_t = eval_options::NormaliserArg::MaxGtDet)]
    normaliser: eval_options::NormaliserArg,
    /// Paper metrics: what an identity switch is measured against.
    #[arg(long, value_enum, default_value_t = eval_options::SwitchMemoryArg::PrevFrame)]
    switch_memory: eval_options::SwitchMemoryArg,
    /// Paper metrics: cost c_s of the identity switches in MOTA.
    #[arg(long, value_enum, default_value_t = eval_options::SwitchCostArg::Log10OnePlusN)]
    switch_cost: eval_options::SwitchCostArg,
    /// Paper metrics: floating-point formula of the IoU (decides pairs exactly on the threshold).
    #[arg(long, value_enum, default_value_t = eval_options::IouFormulaArg::Core)]
    iou_formula: eval_options::IouFormulaArg,
    /// Paper metrics: weight c_ms of a miss in N-MODA and MOTA, >= 0.
    #[arg(
        long,
        value_name = "C_MS",
        default_value_t = 1.0,
        allow_hyphen_values = true
    )]
    miss_weight: f64,
    /// Paper metrics: weight c_f of a false positive in N-MODA and MOTA, >= 0.
    #[arg(
        long,
        value_name = "C_F",
        default_value_t = 1.0,
        allow_hyphen_values = true
    )]
    fp_weight: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = ReportFormat::Table)]
    format: ReportFormat,
    /// Also write the report to this file (default: standard output only).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Archive manifest: --gt is the archive root and --pred the output folder of a
    /// `--manifest` run; every sequence must be finished (one run, no duplicates), and those
    /// with `gt/gt.txt` are scored, one row each and combined (default: none; folders are
    /// paired by sequence name).
    #[arg(long, value_name = "JSONL")]
    manifest: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MetricFamily {
    Paper,
    Clear,
    Identity,
    Hota,
    Ap,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ConventionArg {
    /// py-motmetrics 1.4 (distance on shifted boxes, MT ratio >= 0.8, NaN when undefined).
    Motmetrics,
    /// TrackEval 1.3 (the default; MT ratio > 0.8, 0 when a side is empty).
    Trackeval,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ReportFormat {
    Table,
    Json,
}

#[derive(Debug, Args)]
struct SaliencyArgs {
    /// Saliency config TOML (a pipeline config; its `[saliency]` table is used; default: none).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override a `[saliency]` value (repeatable; default: none), e.g. `--set
    /// saliency.map_level=3`; keys of other tables are refused.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Maximum pixels of the decoded image (decompression-bomb guard; default: 100000000).
    #[arg(long, value_name = "N")]
    max_pixels: Option<u64>,
    /// Sample scaling of images with more than 8 bits: `auto` (default: the full range of
    /// the sample type, with a warning when a frame uses less than 1/16 of it), `bits=N` (N-bit
    /// data, e.g. `bits=12` for 12-bit samples in 16-bit PNGs) or `none` (as auto, no warning).
    #[arg(long, value_name = "auto|none|bits=N")]
    stretch: Option<String>,
    /// Also write the raw maps (float32 at map resolution: saliency.npy, conspicuity_*.npy)
    /// as NumPy arrays.
    #[arg(long)]
    npy: bool,
    /// Replace the output folder if it exists (it is replaced whole).
    #[arg(long)]
    force: bool,
    /// The image.
    image: PathBuf,
    /// Output directory (written atomically: all figures or none).
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Debug, Args)]
struct RenderArgs {
    /// Predictions to draw (any format eval reads).
    #[arg(long)]
    pred: PathBuf,
    /// Also draw ground truth boxes (any format eval reads) in white (default: none).
    #[arg(long)]
    gt: Option<PathBuf>,
    /// Format of --pred (default: recognised from its layout and content).
    #[arg(long, value_enum, value_name = "FORMAT")]
    pred_format: Option<labels::LabelFormatArg>,
    /// Format of --gt (default: recognised from its layout and content).
    #[arg(long, value_enum, value_name = "FORMAT")]
    gt_format: Option<labels::LabelFormatArg>,
    /// Maximum pixels per decoded frame (decompression-bomb guard; default: 100000000).
    #[arg(long, value_name = "N")]
    max_pixels: Option<u64>,
    /// Sample scaling of images with more than 8 bits: `auto` (default: the full range of
    /// the sample type, with a warning when a frame uses less than 1/16 of it), `bits=N` (N-bit
    /// data, e.g. `bits=12` for 12-bit samples in 16-bit PNGs) or `none` (as auto, no warning).
    #[arg(long, value_name = "auto|none|bits=N")]
    stretch: Option<String>,
    /// Replace the output folder if it exists (it is replaced whole).
    #[arg(long)]
    force: bool,
    /// Frames: a directory or a MOT sequence folder.
    input: PathBuf,
    /// Output directory (written atomically: every frame or none).
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Debug, Args)]
struct SynthArgs {
    /// Dataset analogue.
    #[arg(long, value_enum)]
    preset: PresetArg,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Number of frames, 1..=100000 (default: the preset's).
    #[arg(long)]
    frames: Option<usize>,
    /// Scene parameter overrides TOML (merged over the preset; default: none).
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Replace the output folder if it exists (it is replaced whole).
    #[arg(long)]
    force: bool,
    /// Output sequence folder (frames are streamed into a temporary folder renamed into place
    /// at the end).
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum PresetArg {
    Lab,
    Pangu,
    Seeker,
}

#[derive(Debug, Args)]
struct ExperimentArgs {
    /// Experiment files, or directories whose `*.toml` files are run in name order.
    #[arg(required = true)]
    paths: Vec<PathBuf>,
    /// Write REPORT.md and the figures into this directory (atomically; an existing one is
    /// refused unless --force; default: tables on standard output only).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Replace the report folder if it exists (it is replaced whole; needs --report).
    #[arg(long)]
    force: bool,
    /// Synthetic dataset cache (default: `target/rocktrack-cache`; not inside --report).
    #[arg(long)]
    cache: Option<PathBuf>,
    /// Truncate every dataset to this many frames, at least 1 (quick runs; default: all).
    #[arg(long)]
    max_frames: Option<usize>,
    /// Override a value of every experiment file, a dotted key into the file, e.g.
    /// `--set pipeline.shape.tail=0.1` or `--set eval.iou_threshold=0.5` (repeatable;
    /// default: none).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Run each experiment's `[sweep]` (the default).
    #[arg(long, overrides_with = "no_sweep")]
    sweep: bool,
    /// Skip the `[sweep]`s: only the main run of each experiment (no sweep plots).
    #[arg(long)]
    no_sweep: bool,
    /// One summary line per experiment (runs, frames, N-MODA, MOTA, TPR, time) on stderr even
    /// when it is not a terminal (default: only on a terminal, where a progress bar is drawn
    /// too; --quiet turns both off).
    #[arg(long)]
    progress: bool,
}

#[derive(Debug, Args)]
struct TrainArgs {
    /// Training spec TOML (see configs/train/).
    spec: PathBuf,
    /// Where to write the model (JSON; default: not written, only the report is printed).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write the cross-validation report (Markdown) here (default: standard output only).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Synthetic dataset cache (default: `target/rocktrack-cache`).
    #[arg(long)]
    cache: Option<PathBuf>,
}

/// An error with its exit code: 2 for bad input or usage, 1 for internal errors.
#[derive(Debug)]
pub(crate) struct Failure {
    code: u8,
    message: String,
}

impl Failure {
    pub(crate) fn input(message: impl std::fmt::Display) -> Self {
        Self {
            code: 2,
            message: message.to_string(),
        }
    }

    pub(crate) fn internal(message: impl std::fmt::Display) -> Self {
        Self {
            code: 1,
            message: message.to_string(),
        }
    }
}

impl From<rocktrack_pipeline::PipelineError> for Failure {
    fn from(e: rocktrack_pipeline::PipelineError) -> Self {
        // Every pipeline error is about what the user supplied: files, configs, parameters.
        Failure::input(e)
    }
}

impl From<rocktrack_io::IoError> for Failure {
    fn from(e: rocktrack_io::IoError) -> Self {
        Failure::input(e)
    }
}

/// Shared options of every subcommand.
pub(crate) struct Globals {
    pub quiet: bool,
    pub timings: bool,
    /// Ids of the subcommand's arguments the user typed (not defaults), e.g. `clear_iou`.
    pub typed: Vec<String>,
}

impl Globals {
    /// Whether the user typed the argument with id `id` (e.g. `"convention"`).
    pub fn typed(&self, id: &str) -> bool {
        self.typed.iter().any(|t| t == id)
    }
}

/// Threads per core above which `--threads` is capped: more only adds scheduling overhead
/// (2000 threads made a 0.1 s job take 12 s on 2 cores), and results do not depend on it.
const MAX_THREADS_PER_CORE: usize = 4;

fn main() -> ExitCode {
    let matches = Cli::command().get_matches();
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    // The subcommand's arguments given on the command line (not defaults): options that
    // only apply to some settings are refused when typed where they do not apply.
    let typed: Vec<String> = matches
        .subcommand()
        .map(|(_, sub)| {
            sub.ids()
                .filter(|id| {
                    sub.value_source(id.as_str()) == Some(clap::parser::ValueSource::CommandLine)
                })
                .map(|id| id.as_str().to_string())
                .collect()
        })
        .unwrap_or_default();
    if cli.timings
        && !matches!(
            cli.command,
            Command::Detect(_) | Command::Track(_) | Command::Experiment(_)
        )
    {
        let name = matches.subcommand_name().unwrap_or("this subcommand");
        eprintln!(
            "rocktrack: --timings: `{name}` times nothing (per-stage timings exist for detect, track and experiment)"
        );
        return ExitCode::from(2);
    }
    if let Some(asked) = cli.threads {
        if asked == 0 {
            eprintln!("rocktrack: --threads 0: must be at least 1");
            return ExitCode::from(2);
        }
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let cap = MAX_THREADS_PER_CORE * cores;
        let n = asked.min(cap);
        if n < asked && !cli.quiet {
            eprintln!(
                "rocktrack: note: --threads {asked} capped to {cap} ({MAX_THREADS_PER_CORE} per core, {cores} cores)"
            );
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
        {
            eprintln!("rocktrack: cannot start {n} threads: {e}");
            return ExitCode::from(1);
        }
    }
    let globals = Globals {
        quiet: cli.quiet,
        timings: cli.timings,
        typed,
    };
    let result = match cli.command {
        Command::Detect(a) => commands::detect(&a, &globals, false),
        Command::Track(a) => commands::detect(&a, &globals, true),
        Command::Eval(a) => commands::eval(&a, &globals),
        Command::Saliency(a) => commands::saliency(&a, &globals),
        Command::Render(a) => commands::render(&a, &globals),
        Command::Synth(a) => commands::synth(&a, &globals),
        Command::Experiment(a) => commands::experiment(&a, &globals),
        Command::Train(a) => commands::train(&a, &globals),
        Command::Manifest(a) => archive::manifest(&a, &globals),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("rocktrack: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
