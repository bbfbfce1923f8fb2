//! Configuration types and stage composition for rocktrack: a [`PipelineConfig`] names the
//! detector (saliency or shape) and tracker with all their parameters (serde,
//! `deny_unknown_fields`, the owning crates' defaults); a [`Pipeline`] validates it once, then
//! detects single frames or runs whole sequences — frames decoded and detected in parallel,
//! tracked in order, per-stage timings collected. [`Experiment`]s add a dataset (built-in
//! synthetic sequences cached by parameter hash, MOT folders, labelled stills, pans over real
//! images), evaluation options and the paper's numbers; [`render_tables`] and
//! [`write_report`] produce the paper's Tables 1 and 2 and figures.
//!
//! It deliberately holds no algorithm of its own: every computation is delegated to the
//! algorithm crates, so a result here is reproducible with those crates alone.
//!
//! # Example
//!
//! ```
//! use std::path::Path;
//! use rocktrack_core::{Frame, Plane};
//! use rocktrack_pipeline::{Pipeline, PipelineConfig};
//!
//! let config = PipelineConfig::from_toml_str("detector = \"shape\"", Path::new("inline.toml")).unwrap();
//! let pipeline = Pipeline::new(config, Path::new("inline.toml")).unwrap();
//! let mut plane = Plane::from_elem((64, 64), 120.0);
//! plane.slice_mut(rocktrack_core::ndarray::s![20..40, 20..40]).fill(10.0);
//! let result = pipeline.detect(&Frame::Grey(plane)).unwrap();
//! assert_eq!(result.detections.len(), 1);
//! ```

mod config;
mod dataset;
mod error;
mod experiment;
mod report;
mod scoring;
mod stages;
mod synthetic;
mod tables;
pub mod train;

pub use config::{
    DetectorKind, ParamPreset, PipelineConfig, SceneApply, SceneConfig, TrackerKind, set_dotted,
};
pub use dataset::{Dataset, DatasetSpec, LabelFormat, dense_labels, fnv1a, instance_boxes};
pub use error::PipelineError;
pub use experiment::{
    DEFAULT_SOURCE, Experiment, ExperimentResult, ExperimentSpec, PaperTable, RunContext,
    RunProgress, Scores, Sweep, SweepPoint, predictions, ranked_predictions, run_experiment,
    run_experiment_with_progress,
};
pub use report::write_report;
pub use scoring::{average_precision, score};
pub use stages::{
    Decision, FileFrames, FrameResult, FrameSource, MemoryFrames, Pipeline, SequenceRun, Timings,
    par_try_map,
};
pub use synthetic::{
    MAX_SYNTH_FRAMES, RenderedSequence, SynthSummary, render_synthetic, stream_synthetic,
    write_synthetic,
};
pub use tables::render_tables;
