//! Stage composition: a validated [`Pipeline`] detects on single frames and runs over whole
//! sequences, decoding and detecting frames in parallel and tracking them in order.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rayon::prelude::*;
use serde::Serialize;

use rocktrack_core::{Detection, Frame, Mask};
use rocktrack_fused::FusedDetector;
use rocktrack_saliency::SaliencyDetector;
use rocktrack_scene::{SceneAnalyzer, SceneParams, SkyMode};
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
    /// Fused: the verifier scored `candidates` regions of a frame whose detrended noise scale
    /// is `sigma` grey levels.
    Verifier {
        /// Candidates scored.
        candidates: usize,
        /// Robust noise scale σ of the detrended frame.
        sigma: f64,
    },
}

/// What the detector returned for one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameResult {
    /// Detections, with `track_id` set once the frame has been tracked.
    pub detections: Vec<Detection>,
    /// Every scored detection, best first, including those below the fused detector's
    /// reporting threshold (for precision–recall curves and AP); equal to `detections` for
    /// the paper's detectors, whose confidence is always 1.
    pub ranked: Vec<Detection>,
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

    /// The `q`-quantile (0 ..= 1, nearest rank: the value at index `⌊q·(n−1)⌉` of the sorted
    /// durations) of `stage`, `None` when the stage has no entry.
    pub fn quantile(&self, stage: &str, q: f64) -> Option<Duration> {
        let ds = self.stages.get(stage).filter(|ds| !ds.is_empty())?;
        let mut sorted = ds.clone();
        sorted.sort();
        let i = (q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64).round() as usize;
        Some(sorted[i])
    }

    /// A plain-text table of [`Timings::summary`] with each stage's 90th percentile
    /// (milliseconds per frame).
    pub fn render(&self) -> String {
        let mut out = String::from("stage      frames   median ms      p90 ms    total ms\n");
        for (stage, n, median, total) in self.summary() {
            let p90 = self.quantile(stage, 0.9).unwrap_or_default();
            out.push_str(&format!(
                "{stage:<10} {n:>6} {:>11.3} {:>11.3} {:>11.1}\n",
                median.as_secs_f64() * 1e3,
                p90.as_secs_f64() * 1e3,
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
    /// Frames whose detections exceeded the shape tracker's `max_detections` (the smallest
    /// were given fresh ids without association); 0 normally.
    pub n_capped_frames: usize,
}

enum Detector {
    Saliency(Box<SaliencyDetector>),
    Shape(Box<ShapeDetector>),
    Fused(Box<FusedDetector>),
}

/// A validated pipeline: construct once, run on many frames.
pub struct Pipeline {
    config: PipelineConfig,
    detector: Detector,
    /// The scene stage for the paper's detectors (a post-filter), when on.
    scene: Option<SceneAnalyzer>,
    /// The static camera mask and its file.
    static_mask: Option<(Mask, PathBuf)>,
}

impl Pipeline {
    /// Validates `config` (read from `source`, named in errors) and builds the detector.
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] naming the offending parameter.
    pub fn new(config: PipelineConfig, source: &Path) -> Result<Self, PipelineError> {
        // Paths in a config are relative to its file (or to the working directory for a
        // command line).
        let base = match source.parent() {
            Some(dir) if source.is_file() => dir.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let scene_params = SceneParams {
            sky: if config.scene_sky_on() {
                config.scene.params.sky
            } else {
                SkyMode::Off
            },
            ..config.scene.params
        };
        let detector = match config.detector {
            DetectorKind::Saliency => Detector::Saliency(Box::new(
                SaliencyDetector::new(config.saliency.clone())
                    .map_err(|e| PipelineError::invalid(source, format!("saliency: {e}")))?,
            )),
            DetectorKind::Shape => Detector::Shape(Box::new(
                ShapeDetector::new(config.shape)
                    .map_err(|e| PipelineError::invalid(source, format!("shape: {e}")))?,
            )),
            DetectorKind::Fused => {
                let model = match &config.fused_model {
                    Some(path) => crate::train::read_model(&base.join(path))?,
                    None => rocktrack_fused::default_model()
                        .map_err(|e| PipelineError::invalid(source, e))?,
                };
                Detector::Fused(Box::new(
                    FusedDetector::new(config.fused.clone(), scene_params, model).map_err(|e| {
                        let file = config.fused_model.as_ref().map(|p| base.join(p));
                        PipelineError::invalid(file.as_deref().unwrap_or(source), e)
                    })?,
                ))
            }
        };
        let scene = match (&detector, scene_params.sky, &config.scene.mask) {
            (Detector::Fused(_), _, _) | (_, SkyMode::Off, None) => None,
            _ => Some(
                SceneAnalyzer::new(scene_params)
                    .map_err(|e| PipelineError::invalid(source, format!("scene: {e}")))?,
            ),
        };
        let static_mask = match &config.scene.mask {
            Some(path) => {
                let path = base.join(path);
                Some((rocktrack_io::read_binary_mask(&path)?, path))
            }
            None => None,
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
        Ok(Self {
            config,
            detector,
            scene,
            static_mask,
        })
    }

    /// The configuration this pipeline was built from.
    pub fn config(&self) -> &PipelineConfig {
        &self.config
    }

    /// The saliency detector, when this is a saliency pipeline (for figures).
    pub fn saliency_detector(&self) -> Option<&SaliencyDetector> {
        match &self.detector {
            Detector::Saliency(d) => Some(d),
            Detector::Shape(_) | Detector::Fused(_) => None,
        }
    }

    /// The shape detector, when this is a shape pipeline (for figures).
    pub fn shape_detector(&self) -> Option<&ShapeDetector> {
        match &self.detector {
            Detector::Shape(d) => Some(d),
            Detector::Saliency(_) | Detector::Fused(_) => None,
        }
    }

    /// The fused detector, when this is a fused pipeline (for figures).
    pub fn fused_detector(&self) -> Option<&FusedDetector> {
        match &self.detector {
            Detector::Fused(d) => Some(d),
            Detector::Saliency(_) | Detector::Shape(_) => None,
        }
    }

    /// Detects on one frame (no track ids).
    ///
    /// # Errors
    /// [`PipelineError::Input`] when the static camera mask does not have the frame's size.
    pub fn detect(&self, frame: &Frame) -> Result<FrameResult, PipelineError> {
        let mask = match &self.static_mask {
            Some((mask, path)) => {
                if mask.dim() != frame.dim() {
                    return Err(PipelineError::Input {
                        path: path.clone(),
                        message: format!(
                            "camera mask is {}x{} but the frame is {}x{} (width x height)",
                            mask.ncols(),
                            mask.nrows(),
                            frame.width(),
                            frame.height()
                        ),
                    });
                }
                Some(mask)
            }
            None => None,
        };
        let (decision, detections, ranked) = match &self.detector {
            Detector::Saliency(d) => {
                let out = d.detect(frame);
                let decision = Decision::Otsu {
                    level: out.rois.level,
                };
                (decision, out.rois.detections, None)
            }
            Detector::Shape(d) => {
                let out = d.detect(frame);
                let decision = Decision::Percentile {
                    t0: out.levels.t0,
                    t1: out.levels.t1,
                };
                (decision, out.detections, None)
            }
            Detector::Fused(d) => {
                // Invariant: the mask's size was checked above, the only error of `detect`.
                let out = d
                    .detect(frame, mask)
                    .map_err(|e| PipelineError::invalid(Path::new("<fused>"), e))?;
                let decision = Decision::Verifier {
                    candidates: out.scored.len(),
                    sigma: out.sigma,
                };
                (decision, out.detections, Some(out.ranked))
            }
        };
        let detections = match &self.scene {
            Some(scene) => {
                let grey = rocktrack_segment::grey_u8_from_frame(frame).mapv(f32::from);
                // Invariant: the mask's size was checked above.
                let sm = scene
                    .analyze(grey.view(), mask)
                    .map_err(|e| PipelineError::invalid(Path::new("<scene>"), e))?;
                sm.filter(detections, scene.params().max_masked_fraction)
            }
            None => detections,
        };
        let ranked = ranked.unwrap_or_else(|| detections.clone());
        Ok(FrameResult {
            detections,
            ranked,
            decision,
        })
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
    /// Decoding errors (the first failing frame in frame order, whatever the thread count),
    /// size mismatches and tracker parameter errors.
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
            let detected = par_try_map(end - start, |k| {
                let t0 = Instant::now();
                let frame = source.frame(start + k)?;
                let t1 = Instant::now();
                let result = self.detect(&frame)?;
                Ok::<_, PipelineError>((frame.dim(), result, t1 - t0, t1.elapsed()))
            })?;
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
            n_capped_frames: tracker.as_ref().map_or(0, |t| t.n_capped_frames()),
        })
    }

    /// Detects every frame of `source` independently (frames may differ in size), in parallel.
    ///
    /// # Errors
    /// Decoding errors: the first failing frame in frame order, whatever the thread count.
    pub fn detect_all(
        &self,
        source: &dyn FrameSource,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<(Vec<FrameResult>, Timings), PipelineError> {
        let done = std::sync::atomic::AtomicUsize::new(0);
        let out = par_try_map(source.len(), |i| {
            let t0 = Instant::now();
            let frame = source.frame(i)?;
            let t1 = Instant::now();
            let r = self.detect(&frame)?;
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
            Ok::<_, PipelineError>((r, t1 - t0, t1.elapsed()))
        })?;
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

/// Maps `f` over `0..n` in parallel (rayon) and returns the results in index order, or the
/// error of the **lowest** failing index, whatever the thread count and scheduling (a plain
/// `collect::<Result<..>>` returns whichever error a worker hit first). Indices above a known
/// failure are skipped, so a bad frame early in a long sequence stops the work soon.
///
/// # Errors
/// The error of the lowest index for which `f` fails.
pub fn par_try_map<T, E, F>(n: usize, f: F) -> Result<Vec<T>, E>
where
    T: Send,
    E: Send,
    F: Fn(usize) -> Result<T, E> + Sync + Send,
{
    use std::sync::atomic::{AtomicUsize, Ordering};
    let first_err = AtomicUsize::new(usize::MAX);
    let out: Vec<Option<Result<T, E>>> = (0..n)
        .into_par_iter()
        .map(|i| {
            // Skipping is safe: a lower index has already failed, and every index below the
            // lowest failure runs (none of them sees a smaller failure to skip for).
            if i > first_err.load(Ordering::Relaxed) {
                return None;
            }
            let r = f(i);
            if r.is_err() {
                first_err.fetch_min(i, Ordering::Relaxed);
            }
            Some(r)
        })
        .collect();
    let mut values = Vec::with_capacity(n);
    for r in out {
        match r {
            Some(Ok(v)) => values.push(v),
            Some(Err(e)) => return Err(e),
            // Only indices above a failure are skipped, and that failure comes first.
            None => {}
        }
    }
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timings_report_median_and_p90_per_stage() {
        let mut t = Timings::default();
        for ms in [5u64, 1, 9, 3, 7, 2, 8, 4, 6, 10] {
            t.record("load", Duration::from_millis(ms));
        }
        assert_eq!(t.quantile("load", 0.9), Some(Duration::from_millis(9)));
        assert_eq!(t.quantile("load", 0.0), Some(Duration::from_millis(1)));
        assert_eq!(t.quantile("load", 1.0), Some(Duration::from_millis(10)));
        assert_eq!(t.quantile("write", 0.5), None);
        let text = t.render();
        assert!(
            text.starts_with("stage      frames   median ms      p90 ms"),
            "{text}"
        );
        assert!(
            text.contains("load           10       6.000       9.000        55.0"),
            "{text}"
        );
    }

    #[test]
    fn par_try_map_returns_the_lowest_failure_on_any_thread_count() {
        for threads in [1, 2, 4, 8] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for _ in 0..20 {
                let r = pool.install(|| {
                    par_try_map(200, |i| {
                        if i == 37 || i == 150 || i == 199 {
                            Err(i)
                        } else {
                            Ok(i * 2)
                        }
                    })
                });
                assert_eq!(r, Err(37), "{threads} threads");
            }
            let ok = pool.install(|| par_try_map(50, Ok::<_, ()>));
            assert_eq!(ok, Ok((0..50).collect::<Vec<_>>()));
        }
    }
}
