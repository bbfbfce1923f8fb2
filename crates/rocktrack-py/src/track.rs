//! Streaming trackers: `rocktrack-track`'s centroid and shape trackers behind one class.

use std::sync::Mutex;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use serde::de::DeserializeOwned;

use rocktrack_track::{CentroidParams, CentroidTracker, ShapeParams, ShapeTracker, Tracker};

use crate::convert::{detections_from_py, detections_to_py};
use crate::detect::{PYTHON_SOURCE, dict_items};
use crate::errors::{Failure, compute};

#[derive(Clone, Copy)]
enum Params {
    Centroid(CentroidParams),
    Shape(ShapeParams),
}

impl Params {
    fn build(&self, frame_width: usize) -> Result<Box<dyn Tracker + Send>, Failure> {
        Ok(match *self {
            Params::Centroid(p) => Box::new(CentroidTracker::new(p, frame_width).map_err(|e| {
                Failure::config(format!(
                    "{PYTHON_SOURCE}: invalid parameter: centroid_tracker: {e}"
                ))
            })?),
            Params::Shape(p) => Box::new(ShapeTracker::new(p, frame_width).map_err(|e| {
                Failure::config(format!(
                    "{PYTHON_SOURCE}: invalid parameter: shape_tracker: {e}"
                ))
            })?),
        })
    }
}

/// Parameters of type `T` from keyword arguments (serde, unknown keys refused).
fn params_from<T: DeserializeOwned>(
    kwargs: Option<&Bound<'_, PyDict>>,
    table: &str,
) -> Result<T, Failure> {
    let mut map = serde_json::Map::new();
    for (k, v) in dict_items(kwargs).map_err(|e| Failure::value(e.to_string()))? {
        let value: serde_json::Value = pythonize::depythonize(&v)
            .map_err(|e| Failure::config(format!("{PYTHON_SOURCE}: `{table}.{k}`: {e}")))?;
        map.insert(k, value);
    }
    serde_json::from_value(serde_json::Value::Object(map))
        .map_err(|e| Failure::config(format!("{PYTHON_SOURCE}: {table}: {e}")))
}

struct State {
    tracker: Option<Box<dyn Tracker + Send>>,
    frame_width: Option<usize>,
}

/// A streaming tracker (`rocktrack.Tracker`'s native half).
#[pyclass(module = "rocktrack._rocktrack", name = "Tracker", frozen)]
pub(crate) struct PyTracker {
    params: Params,
    kind: &'static str,
    state: Mutex<State>,
}

#[pymethods]
impl PyTracker {
    /// Tracker(kind="centroid", frame_width=None, **params)
    /// --
    ///
    /// A centroid (paper eq. 4) or Hu-shape (paper §3.2) tracker; `params` are the keys of
    /// `[pipeline.centroid_tracker]` or `[pipeline.shape_tracker]` in configs/README.md.
    #[new]
    #[pyo3(signature = (kind="centroid", frame_width=None, **params))]
    fn new(
        kind: &str,
        frame_width: Option<usize>,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (params, kind) = match kind {
            "centroid" => (
                Params::Centroid(params_from(params, "centroid_tracker")?),
                "centroid",
            ),
            "shape" => (
                Params::Shape(params_from(params, "shape_tracker")?),
                "shape",
            ),
            other => {
                return Err(Failure::value(format!(
                    "kind: {other:?} is not one of \"centroid\", \"shape\""
                ))
                .into());
            }
        };
        if frame_width == Some(0) {
            return Err(Failure::value("frame_width must be at least 1").into());
        }
        // Validate now (at the reference width when none is given), not at the first frame.
        let tracker = params.build(frame_width.unwrap_or(640))?;
        Ok(Self {
            params,
            kind,
            state: Mutex::new(State {
                tracker: frame_width.map(|_| tracker),
                frame_width,
            }),
        })
    }

    /// "centroid" or "shape".
    #[getter]
    fn kind(&self) -> &'static str {
        self.kind
    }

    /// The frame width the gates are scaled to (`None` until known).
    #[getter]
    fn frame_width(&self) -> Option<usize> {
        self.lock().frame_width
    }

    /// update(detections, frame_width=None)
    /// --
    ///
    /// Tracks one frame: the detection columns in, the same detections with `track_id` set out.
    #[pyo3(signature = (detections, frame_width=None))]
    fn update<'py>(
        &self,
        py: Python<'py>,
        detections: &Bound<'py, PyDict>,
        frame_width: Option<usize>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dets = detections_from_py(detections)?;
        {
            let mut st = self.lock();
            if st.tracker.is_none() {
                let width = frame_width.or(st.frame_width).ok_or_else(|| {
                    Failure::value(
                        "the tracker does not know the frame width: pass frame_width= to \
                         Tracker() or detections from rocktrack.detect",
                    )
                })?;
                st.tracker = Some(self.params.build(width)?);
                st.frame_width = Some(width);
            }
        }
        let state = &self.state;
        let out = compute(py, None, move || {
            let mut st = state.lock().unwrap_or_else(|p| p.into_inner());
            // Invariant: the tracker was built above.
            let tracker = st.tracker.as_mut().expect("tracker built above");
            Ok(tracker.update(dets))
        })?;
        detections_to_py(py, &out)
    }

    /// reset()
    /// --
    ///
    /// Forgets every track (ids keep counting up: they are never reused).
    fn reset(&self) {
        if let Some(t) = self.lock().tracker.as_mut() {
            t.reset();
        }
    }

    fn __repr__(&self) -> String {
        format!("Tracker(kind={:?})", self.kind)
    }
}

impl PyTracker {
    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }
}
