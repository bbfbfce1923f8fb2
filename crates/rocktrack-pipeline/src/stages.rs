//! Stage composition: a validated [`Pipeline`] detects on single frames and runs over whole
//! sequences, decoding and detecting frames in parallel and tracking them in order.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde::Serialize;

use rocktrack_core::{Detection, Frame};
use rocktrack_saliency::SaliencyDetector;
use rocktrack_shape::ShapeDetector;
use rocktrack_track::{CentroidTracker, ShapeTracker, Tracker};

use crate::{DetectorKind, PipelineConfig, PipelineError, TrackerKind};

/// The decision value a detector computed on a frame (logged, snapshotted, compared with the
/// paper): the Otsu level of the saliency map or the two percentile levels of the grey frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Decision {
    /// Saliency: ROI pixels are those of the u8 saliency map strictly above `level`.
    Otsu {
        /// The Otsu level.
        level: u8,
    },
    /// Shape: percentile levels `t0 < t1` of the grey frame.
    Percentile {
        /// Lower level.
        t0: u8,
        /// Upper level.
        t1: u8,
    },
}

/// What the detector returned for one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameResult {
    /// Detections, with `track_id` set once the frame has been tracked.
    pub detections: Vec<Detection>,
    /// The frame's decision value.
    pub decision: Decision,
}

/// Random access to the frames of a sequence, shared by worker threads.
pub trait FrameSource: Sync {
    /// Number of frames.
    fn len(&self) -> usize;
    /// `true` when there is no frame.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Produces frame `idx` (0-based) by decoding or rendering it.
    ///
    /// # Errors
    /// Whatever decoding or rendering reports, naming the frame.
    fn frame(&self, idx: usize) -> Result<Frame, PipelineError>;
    /// A name for frame `idx` in messages (its file, or `frame N`).
    fn name(&self, idx: usize) -> PathBuf {
        PathBuf::from(format!("frame {}", idx + 1))
    }
}

/// Frames decoded from files, in the given order.
#[derive(Debug, Clone)]
pub struct FileFrames {
    /// Frame files.
    pub paths: Vec<PathBuf>,
    /// Decoding options (pixel limit).
    pub options: rocktrack_io::ReadOptions,
}

impl FrameSource for FileFrames {
    fn len(&self) -> usize {
        self.paths.len()
    }

    fn frame(&self, idx: usize) -> Result<Frame, PipelineError> {
        Ok(rocktrack_io::read_frame(&self.paths[idx], &self.options)?)
    }

    fn name(&self, idx: usize) -> PathBuf {
        self.paths[idx].clone()
    }
}

/// Frames already in memory.
#[derive(Debug, Clone)]
pub struct MemoryFrames(pub Vec<Frame>);

impl FrameSource for MemoryFrames {
    fn len(&self) -> usize {
        self.0.len()
    }

    fn frame(&self, idx: usize) -> Result<Frame, PipelineError> {
        Ok(self.0[idx].clone())
    }
}

/// Per-stage wall-clock durations, one entry per frame and stage.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Timings {
    stages: BTreeMap<&'static str, Vec<Duration>>,
}

impl Timings {
    /// Records one duration of `stage`.
    pub fn record(&mut self, stage: &'static str, d: Duration) {
        self.stages.entry(stage).or_default().push(d);
    }

    /// Adds every duration of `other`.
    pub fn merge(&mut self, other: &Timings) {
        for (stage, ds) in &other.stages {
            self.stages.entry(stage).or_default().extend(ds);
        }
    }

    /// `(stage, n, median, total)` per stage, in stage-name order.
    pub fn summary(&self) -> Vec<(&'static str, usize, Duration, Duration)> {
        self.stages
            .iter()
            .map(|(stage, ds)| {
                let mut sorted = ds.clone();
                sorted.sort();
                let median = sorted.get(sorted.len() / 2).copied().unwrap_or_default();
                (*stage, ds.len(), median, ds.iter().sum())
            })
            .collect()
    }

    /// A plain-text table of [`Timings::summary`] (medians in milliseconds).
    pub fn render(&self) -> String {
        let mut out = String::from("stage      frames   median ms    total ms\n");
        for (stage, n, median, total) in self.summary() {
            out.push_str(&format!(
                "{stage:<10} {n:>6} {:>11.3} {:>11.1}\n",
                median.as_secs_f64() * 1e3,
                total.as_secs_f64() * 1e3
            ));
        }
        out
    }
}

/// A tracked sequence.
#[derive(Debug, Clone)]
pub struct SequenceRun {
    /// One result per frame, in order, with track ids set.
    pub frames: Vec<FrameResult>,
    /// `(height, width)` of the frames.
    pub dim: (usize, usize),
    /// Per-stage timings (`load`, `detect`, `track`).
    pub timings: Timings,
}

enum Detector {
    Saliency(Box<SaliencyDetector>),
    Shape(Box<ShapeDetector>),
}

/// A validated pipeline: construct once, run on many frames.
pub struct Pipeline {
    config: PipelineConfig,
    detector: Detector,
}

impl Pipeline {
    /// Validates `config` (read from `source`, named in errors) and builds the detector.
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] naming the offending parameter.
    pub fn new(config: PipelineConfig, source: &Path) -> Result<Self, PipelineError> {
        let detector = match config.detector {
            DetectorKind::Saliency => Detector::Saliency(Box::new(
                SaliencyDetector::new(config.saliency.clone())
                    .map_err(|e| PipelineError::invalid(source, format!("saliency: {e}")))?,
            )),
            DetectorKind::Shape => Detector::Shape(Box::new(
                ShapeDetector::new(config.shape)
                    .map_err(|e| PipelineError::invalid(source, format!("shape: {e}")))?,
            )),
        };
        // Validate the tracker parameters now rather than at the first frame.
        match config.resolved_tracker() {
            TrackerKind::Centroid | TrackerKind::Auto => {
                CentroidTracker::new(config.centroid_tracker, 640).map_err(|e| {
                    PipelineError::invalid(source, format!("centroid_tracker: {e}"))
                })?;
            }
            TrackerKind::Shape => {
                ShapeTracker::new(config.shape_tracker, 640)
                    .map_err(|e| PipelineError::invalid(source, format!("shape_tracker: {e}")))?;
            }
        }
        Ok(Self { config, detector })
    }

    /// The configuration this pipeline was built from.
    pub fn config(&self) -> &PipelineConfig {
        &self.config
    }

    /// The saliency detector, when this is a saliency pipeline (for figures).
    pub fn saliency_detector(&self) -> Option<&SaliencyDetector> {
        match &self.detector {
            Detector::Saliency(d) => Some(d),
            Detector::Shape(_) => None,
        }
    }

    /// The shape detector, when this is a shape pipeline (for figures).
    pub fn shape_detector(&self) -> Option<&ShapeDetector> {
        match &self.detector {
            Detector::Shape(d) => Some(d),
            Detector::Saliency(_) => None,
        }
    }

    /// Detects on one frame (no track ids).
    pub fn detect(&self, frame: &Frame) -> FrameResult {
        match &self.detector {
            Detector::Saliency(d) => {
                let out = d.detect(frame);
                FrameResult {
                    decision: Decision::Otsu {
                        level: out.rois.level,
                    },
                    detections: out.rois.detections,
                }
            }
            Detector::Shape(d) => {
                let out = d.detect(frame);
                FrameResult {
                    decision: Decision::Percentile {
                        t0: out.levels.t0,
                        t1: out.levels.t1,
                    },
                    detections: out.detections,
                }
            }
        }
    }

    /// A fresh tracker for frames `frame_width` pixels wide.
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] if the parameters do not suit this width.
    pub fn new_tracker(
        &self,
        frame_width: usize,
    ) -> Result<Box<dyn Tracker + Send>, PipelineError> {
        let src = Path::new("<tracker>");
        Ok(match self.config.resolved_tracker() {
            TrackerKind::Centroid | TrackerKind::Auto => Box::new(
                CentroidTracker::new(self.config.centroid_tracker, frame_width)
                    .map_err(|e| PipelineError::invalid(src, e))?,
            ),
            TrackerKind::Shape => Box::new(
                ShapeTracker::new(self.config.shape_tracker, frame_width)
                    .map_err(|e| PipelineError::invalid(src, e))?,
            ),
        })
    }

    /// Detects every frame of `source` (in parallel, in batches) and tracks them in order.
    /// `progress` is called with the number of frames finished so far.
    ///
    /// Frames must all have the size of the first; the first odd frame is an error naming it.
    /// The result does not depend on the number of threads.
    ///
    /// # Errors
    /// Decoding errors, size mismatches and tracker parameter errors.
    pub fn run(
        &self,
        source: &dyn FrameSource,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<SequenceRun, PipelineError> {
        let n = source.len();
        let batch = (rayon::current_num_threads() * 4).max(8);
        let mut frames = Vec::with_capacity(n);
        let mut timings = Timings::default();
        let mut dim = None;
        let mut tracker: Option<Box<dyn Tracker + Send>> = None;
        for start in (0..n).step_by(batch) {
            let end = (start + batch).min(n);
            let detected: Vec<_> = (start..end)
                .into_par_iter()
                .map(|i| {
                    let t0 = Instant::now();
                    let frame = source.frame(i)?;
                    let t1 = Instant::now();
                    let result = self.detect(&frame);
                    Ok((frame.dim(), result, t1 - t0, t1.elapsed()))
                })
                .collect::<Result<Vec<_>, PipelineError>>()?;
            for (k, (frame_dim, mut result, load, detect)) in detected.into_iter().enumerate() {
                let expected = *dim.get_or_insert(frame_dim);
                if frame_dim != expected {
                    return Err(PipelineError::Input {
                        path: source.name(start + k),
                        message: format!(
                            "frame is {}x{} but the sequence is {}x{} (width x height)",
                            frame_dim.1, frame_dim.0, expected.1, expected.0
                        ),
                    });
                }
                if tracker.is_none() {
                    tracker = Some(self.new_tracker(expected.1)?);
                }
                let t = Instant::now();
                if let Some(tracker) = tracker.as_mut() {
                    result.detections = tracker.update(result.detections);
                }
                timings.record("load", load);
                timings.record("detect", detect);
                timings.record("track", t.elapsed());
                frames.push(result);
            }
            progress(end);
        }
        Ok(SequenceRun {
            frames,
            dim: dim.unwrap_or((0, 0)),
            timings,
        })
    }

    /// Detects every frame of `source` independently (frames may differ in size), in parallel.
    ///
    /// # Errors
    /// Decoding errors.
    pub fn detect_all(
        &self,
        source: &dyn FrameSource,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<(Vec<FrameResult>, Timings), PipelineError> {
        let done = std::sync::atomic::AtomicUsize::new(0);
        let out = (0..source.len())
            .into_par_iter()
            .map(|i| {
                let t0 = Instant::now();
                let frame = source.frame(i)?;
                let t1 = Instant::now();
                let r = self.detect(&frame);
                progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                Ok((r, t1 - t0, t1.elapsed()))
            })
            .collect::<Result<Vec<_>, PipelineError>>()?;
        let mut timings = Timings::default();
        let results = out
            .into_iter()
            .map(|(r, load, detect)| {
                timings.record("load", load);
                timings.record("detect", detect);
                r
            })
            .collect();
        Ok((results, timings))
    }
}
