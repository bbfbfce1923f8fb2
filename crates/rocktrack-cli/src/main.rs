//! The `rocktrack` command line: detect, track, evaluate, draw saliency maps, render overlays,
//! synthesise sequences and run experiments. See `rocktrack --help`.
//!
//! Exit codes: 0 success, 2 bad input or usage, 1 internal error. Every output file is written
//! atomically (temporary file, then rename), and every output folder too (sibling temporary
//! folder, then rename; an existing folder is refused unless `--force`; a lock file refuses a
//! concurrent writer), so a failed or killed run leaves no partial output. An output that is
//! (or holds) an input is refused before any work starts.

mod archive;
mod commands;
mod evaluate;
mod guard;
mod labels;
mod output;

use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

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
    /// No progress bar.
    #[arg(long, short, global = true)]
    quiet: bool,
    /// Print per-stage timings to stderr: load, detect, track and write per frame (median and p90).
    #[arg(long, global = true)]
    timings: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Detect rocks in an image, a directory of frames or a MOT sequence (no track ids).
    #[command(after_help = "Example:\n  rocktrack detect --pipeline shape frames/ -o dets.txt")]
    Detect(RunArgs),
    /// Detect and track rocks through a sequence (one frame size).
    #[command(
        after_help = "Example:\n  rocktrack track --pipeline saliency --gate-px 40 seq/ -o pred.txt"
    )]
    Track(RunArgs),
    /// Evaluate predictions against ground truth (MOTChallenge files or sequence folders).
    #[command(
        after_help = "Example:\n  rocktrack eval --gt seq/gt/gt.txt --pred pred.txt --iou 0.2 --metrics paper,clear"
    )]
    Eval(EvalArgs),
    /// Write the saliency heat map, conspicuity maps and Otsu ROI mask of an image as PNGs.
    #[command(after_help = "Example:\n  rocktrack saliency frame.png -o figs/")]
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
    /// Detector (overrides `detector` of the config).
    #[arg(long, value_enum)]
    pipeline: Option<PipelineArg>,
    /// Pipeline config TOML (see configs/README.md).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override a config value, e.g. `--set shape.max_blobs=8` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Tail fraction H of the shape pipeline's percentile thresholds, in (0, 0.5).
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    tail_fraction: Option<f64>,
    /// Distance gate of the centroid tracker in pixels.
    #[arg(long, value_name = "PX", allow_hyphen_values = true)]
    gate_px: Option<f64>,
    /// Acceptance threshold of the shape tracker (I1 distance).
    #[arg(long, value_name = "COST", allow_hyphen_values = true)]
    max_cost: Option<f64>,
    /// Parameter preset under the config's explicit keys (`preset = "authors_port"`).
    #[arg(long, value_enum)]
    preset: Option<ParamPresetArg>,
    /// Verifier model of the fused detector (default: the shipped model).
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    /// Static camera mask PNG (non-zero = rover or lander hardware), the frames' size.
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
    /// Maximum pixels per decoded image (decompression-bomb guard).
    #[arg(long, value_name = "N")]
    max_pixels: Option<u64>,
    /// Archive manifest (`rocktrack manifest`): run its sequences under INPUT (the archive
    /// root), one output file `OUT/<id>.txt` per sequence plus a `.done` record; finished
    /// sequences are skipped on a re-run.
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
    /// IoU threshold for a true positive, in (0, 1].
    #[arg(long, default_value_t = 0.2, allow_hyphen_values = true)]
    iou: f64,
    /// Metric families, comma separated: paper, clear, identity, hota, ap (COCO average
    /// precision at --iou and 0.5 from the predictions' conf column, with recall@10).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "paper,clear,identity,hota,ap"
    )]
    metrics: Vec<MetricFamily>,
    /// Conventions: the paper's, or those of py-motmetrics or TrackEval where they differ.
    #[arg(long, value_enum, default_value_t = ConventionArg::Paper)]
    convention: ConventionArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = ReportFormat::Table)]
    format: ReportFormat,
    /// Also write the report to this file.
    #[arg(short, long)]
    output: Option<PathBuf>,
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
    Paper,
    Motmetrics,
    Trackeval,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ReportFormat {
    Table,
    Json,
}

#[derive(Debug, Args)]
struct SaliencyArgs {
    /// Saliency config TOML (a pipeline config; its `[saliency]` table is used).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override a config value (repeatable), e.g. `--set saliency.map_level=3`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Maximum pixels of the decoded image (decompression-bomb guard).
    #[arg(long, value_name = "N")]
    max_pixels: Option<u64>,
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
    /// Also draw ground truth boxes (any format eval reads) in white.
    #[arg(long)]
    gt: Option<PathBuf>,
    /// Format of --pred (default: recognised from its layout and content).
    #[arg(long, value_enum, value_name = "FORMAT")]
    pred_format: Option<labels::LabelFormatArg>,
    /// Format of --gt (default: recognised from its layout and content).
    #[arg(long, value_enum, value_name = "FORMAT")]
    gt_format: Option<labels::LabelFormatArg>,
    /// Maximum pixels per decoded frame (decompression-bomb guard).
    #[arg(long, value_name = "N")]
    max_pixels: Option<u64>,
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
    /// Scene parameter overrides TOML (merged over the preset).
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
    /// refused unless --force).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Replace the report folder if it exists (it is replaced whole).
    #[arg(long)]
    force: bool,
    /// Synthetic dataset cache (default: `target/rocktrack-cache`; not inside --report).
    #[arg(long)]
    cache: Option<PathBuf>,
    /// Truncate every dataset to this many frames, at least 1 (quick runs).
    #[arg(long)]
    max_frames: Option<usize>,
}

#[derive(Debug, Args)]
struct TrainArgs {
    /// Training spec TOML (see configs/train/).
    spec: PathBuf,
    /// Where to write the model (JSON).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Also write the cross-validation report (Markdown) here.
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
}

/// Threads per core above which `--threads` is capped: more only adds scheduling overhead
/// (2000 threads made a 0.1 s job take 12 s on 2 cores), and results do not depend on it.
const MAX_THREADS_PER_CORE: usize = 4;

fn main() -> ExitCode {
    let cli = Cli::parse();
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
    };
    let result = match cli.command {
        Command::Detect(a) => commands::detect(&a, &globals, false),
        Command::Track(a) => commands::detect(&a, &globals, true),
        Command::Eval(a) => commands::eval(&a),
        Command::Saliency(a) => commands::saliency(&a),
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
