//! Pipelines: configs from dicts, TOML files and dotted overrides (the CLI's `--config` and
//! `--set`), single-frame detection, saliency maps, and sequences tracked batch by batch.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;

use rocktrack_core::Frame;
use rocktrack_pipeline::{Decision, FrameResult, Pipeline, PipelineConfig, set_dotted};
use rocktrack_saliency::{FeatureKind, SaliencyDetector};
use rocktrack_track::Tracker;

use crate::convert::{detections_to_py, frame_from_array, mask_to_py, plane_to_py};
use crate::errors::{Failure, compute};

/// Where values given from Python come from, in messages (the CLI says `<command line>`).
pub(crate) const PYTHON_SOURCE: &str = "<python>";

/// A Python value as TOML (dicts become tables; `None` is refused: TOML has no null).
pub(crate) fn toml_from_py(obj: &Bound<'_, PyAny>, what: &str) -> Result<toml::Value, Failure> {
    pythonize::depythonize::<toml::Value>(obj)
        .map_err(|e| Failure::config(format!("{PYTHON_SOURCE}: `{what}`: {e}")))
}

/// Builds a pipeline config as the CLI does: the TOML file or dict `config` (if any), then
/// `detector` (the `pipeline=` argument), then each dotted `key = value` override in order.
/// Returns the config and the path its relative paths are resolved against.
pub(crate) fn pipeline_config(
    config: Option<&Bound<'_, PyAny>>,
    detector: Option<&str>,
    overrides: &[(String, Bound<'_, PyAny>)],
) -> Result<(PipelineConfig, PathBuf), Failure> {
    let python = PathBuf::from(PYTHON_SOURCE);
    let (mut table, source) = match config {
        None => (toml::Table::new(), python.clone()),
        Some(obj) if obj.is_none() => (toml::Table::new(), python.clone()),
        Some(obj) => {
            if let Ok(path) = obj.extract::<PathBuf>() {
                if !path.exists() {
                    return Err(Failure::NotFound(format!(
                        "{}: no such file or directory",
                        path.display()
                    )));
                }
                let text = std::fs::read_to_string(&path).map_err(|e| {
                    Failure::value(format!("{}: cannot read config: {e}", path.display()))
                })?;
                // Parse once as a config so schema errors carry the file's line numbers.
                PipelineConfig::from_toml_str(&text, &path)?;
                let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
                    Failure::config(format!("{}: {}", path.display(), e.message()))
                })?;
                (table, path)
            } else {
                match toml_from_py(obj, "config")? {
                    toml::Value::Table(t) => (t, python.clone()),
                    other => {
                        return Err(Failure::value(format!(
                            "config: expected a dict or a TOML file path, found a {}",
                            other.type_str()
                        )));
                    }
                }
            }
        }
    };
    if let Some(d) = detector {
        table.insert("detector".into(), toml::Value::String(d.to_string()));
    }
    for (key, value) in overrides {
        let value = toml_from_py(value, key)?;
        set_dotted(&mut table, key, value, &python)?;
    }
    let text =
        toml::to_string(&table).map_err(|e| Failure::config(format!("{PYTHON_SOURCE}: {e}")))?;
    let origin = if overrides.is_empty() && detector.is_none() {
        source.clone()
    } else {
        python
    };
    let config = PipelineConfig::from_toml_str(&text, &origin)?;
    Ok((config, source))
}

/// The decision value of a frame as a dict (`{"kind": "otsu", "level": 97}`, ...).
fn decision_to_py<'py>(py: Python<'py>, d: &Decision) -> PyResult<Bound<'py, PyAny>> {
    Ok(pythonize::pythonize(py, d)?)
}

/// One frame's result as a dict: the detection columns plus `ranked` (every scored detection,
/// best first) and `decision`.
fn frame_result_to_py<'py>(
    py: Python<'py>,
    r: &FrameResult,
    dim: (usize, usize),
) -> PyResult<Bound<'py, PyDict>> {
    let d = detections_to_py(py, &r.detections)?;
    d.set_item("ranked", detections_to_py(py, &r.ranked)?)?;
    d.set_item("decision", decision_to_py(py, &r.decision)?)?;
    d.set_item("image_shape", dim)?;
    Ok(d)
}

/// A validated detection-and-tracking pipeline (`rocktrack.Pipeline`).
#[pyclass(module = "rocktrack._rocktrack", name = "Pipeline", frozen)]
pub(crate) struct PyPipeline {
    inner: Arc<Pipeline>,
    source: PathBuf,
}

#[pymethods]
impl PyPipeline {
    /// Pipeline(pipeline=None, config=None, **overrides)
    /// --
    ///
    /// A validated pipeline: detector and tracker with all their parameters, built once.
    ///
    /// `config` is a dict or a TOML file path with the keys of configs/README.md
    /// (`[pipeline]` table); `pipeline` ("saliency", "shape", "fused") sets `detector`; each
    /// override is a dotted key, e.g. `**{"shape.tail": 0.025}`, applied in order as the
    /// CLI's `--set`.
    #[new]
    #[pyo3(signature = (pipeline=None, config=None, **overrides))]
    fn new(
        pipeline: Option<&str>,
        config: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let overrides = dict_items(overrides)?;
        let (config, source) = pipeline_config(config, pipeline, &overrides)?;
        let inner = Pipeline::new(config, &source).map_err(Failure::from)?;
        Ok(Self {
            inner: Arc::new(inner),
            source,
        })
    }

    /// The resolved configuration as a dict (every key, defaults filled in).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pythonize::pythonize(py, self.inner.config())?)
    }

    /// The detector: "saliency", "shape" or "fused".
    #[getter]
    fn detector(&self) -> String {
        match self.inner.config().detector {
            rocktrack_pipeline::DetectorKind::Saliency => "saliency",
            rocktrack_pipeline::DetectorKind::Shape => "shape",
            rocktrack_pipeline::DetectorKind::Fused => "fused",
        }
        .to_string()
    }

    /// detect(image, threads=None)
    /// --
    ///
    /// Detects on one image (numpy array); returns a dict of columns (see rocktrack.detect).
    #[pyo3(signature = (image, threads=None))]
    fn detect<'py>(
        &self,
        py: Python<'py>,
        image: &Bound<'py, PyAny>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let frame = frame_from_array(image, "image")?;
        let dim = frame.dim();
        let pipeline = self.inner.clone();
        let result = compute(py, threads, move || Ok(pipeline.detect(&frame)?))?;
        frame_result_to_py(py, &result, dim)
    }

    /// sequence()
    /// --
    ///
    /// A fresh sequence runner: frames pushed in batches are detected in parallel and tracked
    /// in order, with one tracker for the whole sequence.
    fn sequence(&self) -> PySequence {
        PySequence {
            pipeline: self.inner.clone(),
            state: Mutex::new(SequenceState::default()),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Pipeline(detector={:?}, source={:?})",
            self.detector(),
            self.source.display().to_string()
        )
    }
}

impl PyPipeline {
    /// The resolved configuration (for the options digest of archive runs).
    pub(crate) fn resolved(&self) -> &PipelineConfig {
        self.inner.config()
    }
}

/// `**kwargs` as (key, value) pairs in the caller's order.
pub(crate) fn dict_items<'py>(
    d: Option<&Bound<'py, PyDict>>,
) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
    let Some(d) = d else {
        return Ok(Vec::new());
    };
    d.iter()
        .map(|(k, v)| Ok((k.extract::<String>()?, v)))
        .collect()
}

#[derive(Default)]
struct SequenceState {
    tracker: Option<Box<dyn Tracker + Send>>,
    dim: Option<(usize, usize)>,
    n_done: usize,
}

/// Frames of one sequence, detected and tracked as `rocktrack track` does
/// (`Pipeline::run`): detection in parallel within a batch, tracking in frame order, one
/// frame size, the tracker built for the first frame's width.
#[pyclass(module = "rocktrack._rocktrack", name = "Sequence", frozen)]
pub(crate) struct PySequence {
    pipeline: Arc<Pipeline>,
    state: Mutex<SequenceState>,
}

enum Batch {
    Arrays(Vec<Frame>),
    Paths(Vec<PathBuf>, rocktrack_io::ReadOptions),
}

#[pymethods]
impl PySequence {
    /// push(frames, threads=None, max_pixels=None)
    /// --
    ///
    /// Detects and tracks a batch: a list of numpy arrays or a list of image paths. Returns
    /// one dict of columns per frame, with track ids.
    #[pyo3(signature = (frames, threads=None, max_pixels=None))]
    fn push<'py>(
        &self,
        py: Python<'py>,
        frames: &Bound<'py, PyList>,
        threads: Option<usize>,
        max_pixels: Option<u64>,
    ) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let start = self.lock().n_done;
        let all_paths = frames.iter().all(|f| f.extract::<PathBuf>().is_ok());
        let batch = if all_paths && !frames.is_empty() {
            let paths = frames
                .iter()
                .map(|f| f.extract::<PathBuf>())
                .collect::<PyResult<Vec<_>>>()?;
            let mut options = rocktrack_io::ReadOptions::default();
            if let Some(n) = max_pixels {
                options.max_pixels = n;
            }
            Batch::Paths(paths, options)
        } else {
            let frames = frames
                .iter()
                .enumerate()
                .map(|(k, f)| frame_from_array(&f, &format!("frame {}", start + k + 1)))
                .collect::<Result<Vec<_>, Failure>>()?;
            Batch::Arrays(frames)
        };
        let pipeline = self.pipeline.clone();
        let state = &self.state;
        let results = compute(py, threads, move || {
            let n = match &batch {
                Batch::Arrays(f) => f.len(),
                Batch::Paths(p, _) => p.len(),
            };
            let name = |k: usize| match &batch {
                Batch::Arrays(_) => PathBuf::from(format!("frame {}", start + k + 1)),
                Batch::Paths(p, _) => p[k].clone(),
            };
            let detected = (0..n)
                .into_par_iter()
                .map(|k| {
                    let owned;
                    let frame = match &batch {
                        Batch::Arrays(f) => &f[k],
                        Batch::Paths(p, options) => {
                            owned = rocktrack_io::read_frame(&p[k], options)?;
                            &owned
                        }
                    };
                    Ok((frame.dim(), pipeline.detect(frame)?))
                })
                .collect::<Result<Vec<_>, Failure>>()?;
            // Poisoning only follows a panic, which already became a RuntimeError.
            let mut st = state.lock().unwrap_or_else(|p| p.into_inner());
            let mut out = Vec::with_capacity(n);
            for (k, (dim, mut result)) in detected.into_iter().enumerate() {
                let expected = *st.dim.get_or_insert(dim);
                if dim != expected {
                    return Err(Failure::value(format!(
                        "{}: frame is {}x{} but the sequence is {}x{} (width x height)",
                        name(k).display(),
                        dim.1,
                        dim.0,
                        expected.1,
                        expected.0
                    )));
                }
                if st.tracker.is_none() {
                    st.tracker = Some(pipeline.new_tracker(expected.1)?);
                }
                if let Some(tracker) = st.tracker.as_mut() {
                    result.detections = tracker.update(result.detections);
                }
                st.n_done += 1;
                out.push((result, dim));
            }
            Ok(out)
        })?;
        results
            .iter()
            .map(|(r, dim)| frame_result_to_py(py, r, *dim))
            .collect()
    }

    /// Frames tracked so far.
    #[getter]
    fn n_frames(&self) -> usize {
        self.lock().n_done
    }
}

impl PySequence {
    fn lock(&self) -> std::sync::MutexGuard<'_, SequenceState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}

/// The frame files of an input path as the CLI lists them: an image, a folder of frames, or
/// a MOTChallenge sequence folder (its `img1/`).
#[pyfunction]
pub(crate) fn input_frames(path: PathBuf) -> PyResult<Vec<PathBuf>> {
    if !path.exists() {
        return Err(
            Failure::NotFound(format!("{}: no such file or directory", path.display())).into(),
        );
    }
    if path.is_file() {
        return Ok(vec![path]);
    }
    let img1 = path.join("img1");
    let dir = if img1.is_dir() { img1 } else { path };
    Ok(rocktrack_io::list_frames(&dir).map_err(Failure::from)?)
}

/// saliency_maps(image, config=None, feature_maps=False, threads=None, **params)
/// --
///
/// The Itti–Koch–Niebur maps of one image (see rocktrack.saliency_maps).
#[pyfunction]
#[pyo3(signature = (image, config=None, feature_maps=false, threads=None, **params))]
pub(crate) fn saliency_maps<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    config: Option<&Bound<'py, PyAny>>,
    feature_maps: bool,
    threads: Option<usize>,
    params: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    // Plain keys are saliency keys (`map_level`), dotted ones are taken as given.
    let overrides: Vec<(String, Bound<'py, PyAny>)> = dict_items(params)?
        .into_iter()
        .map(|(k, v)| {
            if k.starts_with("saliency.") {
                (k, v)
            } else {
                (format!("saliency.{k}"), v)
            }
        })
        .collect();
    let (config, source) = pipeline_config(config, Some("saliency"), &overrides)?;
    let mut sp = config.saliency.clone();
    sp.keep_feature_maps = feature_maps;
    let detector = SaliencyDetector::new(sp).map_err(|e| {
        Failure::config(format!(
            "{}: invalid parameter: saliency: {e}",
            source.display()
        ))
    })?;
    let frame = frame_from_array(image, "image")?;
    let dim = frame.dim();
    let det = compute(py, threads, move || Ok(detector.detect(&frame)))?;
    let out = PyDict::new(py);
    let r = det.result;
    out.set_item("S", plane_to_py(py, r.saliency))?;
    out.set_item("intensity", plane_to_py(py, r.intensity))?;
    out.set_item(
        "colour",
        match r.colour {
            Some(c) => plane_to_py(py, c),
            None => py.None().into_bound(py),
        },
    )?;
    out.set_item("orientation", plane_to_py(py, r.orientation))?;
    out.set_item("map_level", r.map_level)?;
    out.set_item("level_dims", r.level_dims)?;
    let maps = match r.feature_maps {
        Some(maps) => {
            let list = PyList::empty(py);
            for m in maps {
                let d = PyDict::new(py);
                d.set_item(
                    "kind",
                    match m.kind {
                        FeatureKind::Intensity => "intensity",
                        FeatureKind::RedGreen => "red_green",
                        FeatureKind::BlueYellow => "blue_yellow",
                        FeatureKind::Orientation => "orientation",
                    },
                )?;
                d.set_item("c", m.c)?;
                d.set_item("s", m.s)?;
                d.set_item("theta_deg", m.theta_deg)?;
                d.set_item("map", plane_to_py(py, m.map))?;
                list.append(d)?;
            }
            list.into_any()
        }
        None => py.None().into_bound(py),
    };
    out.set_item("feature_maps", maps)?;
    out.set_item("otsu_level", det.rois.level)?;
    out.set_item("roi_mask", mask_to_py(py, det.rois.mask))?;
    let rois = detections_to_py(py, &det.rois.detections)?;
    rois.set_item("image_shape", dim)?;
    out.set_item("rois", rois)?;
    Ok(out)
}
