//! The built-in synthetic sequences (`rocktrack-synth`), rendered lazily frame by frame.

use numpy::IntoPyArray;
use numpy::ndarray::{Array2, Array3};
use pyo3::exceptions::PyIndexError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use rocktrack_synth::{Preset, Scene};

use crate::detect::toml_from_py;
use crate::errors::{Failure, compute};

/// A seeded synthetic sequence: indexing or iterating (any number of times) renders
/// `(image, gt)` pairs, `image` an H×W×3
/// `uint8` array (exactly the PNG `rocktrack synth` writes) and `gt` an (K, 6) float64 array
/// `frame, id, x, y, w, h` of the annotated rocks.
#[pyclass(module = "rocktrack._rocktrack", name = "SynthSequence", frozen)]
pub(crate) struct SynthSequence {
    scene: Scene,
    preset: &'static str,
    seed: u64,
    n: usize,
}

#[pymethods]
impl SynthSequence {
    /// SynthSequence(preset="lab", frames=None, seed=1, overrides=None)
    /// --
    ///
    /// The first `frames` frames (default: the preset's 230 / 111 / 54) of the preset's
    /// scene with `seed`; `overrides` is a dict merged over the preset's scene parameters
    /// (the keys of crates/rocktrack-synth/presets/*.toml), like `rocktrack synth --params`.
    #[new]
    #[pyo3(signature = (preset="lab", frames=None, seed=1, overrides=None))]
    fn new(
        preset: &str,
        frames: Option<usize>,
        seed: u64,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let p = Preset::from_name(preset).map_err(|e| Failure::value(format!("preset: {e}")))?;
        let mut params = p.params();
        if let Some(o) = overrides {
            let text = match toml_from_py(o.as_any(), "overrides")? {
                toml::Value::Table(t) => toml::to_string(&t)
                    .map_err(|e| Failure::config(format!("<python>: overrides: {e}")))?,
                other => {
                    return Err(Failure::config(format!(
                        "<python>: overrides: expected a table, found a {}",
                        other.type_str()
                    ))
                    .into());
                }
            };
            params = params
                .with_overrides(&text)
                .map_err(|e| Failure::config(format!("<python>: overrides: {e}")))?;
        }
        let scene = Scene::generate(&params, seed)
            .map_err(|e| Failure::config(format!("<python>: {e}")))?;
        let n = frames.unwrap_or(scene.n_frames());
        if n > scene.n_frames() {
            return Err(Failure::value(format!(
                "frames {n}: the {} scene has {} frames (set overrides={{\"image\": {{\"n_frames\": {n}}}}} for a longer trajectory)",
                p.name(),
                scene.n_frames()
            ))
            .into());
        }
        Ok(Self {
            scene,
            preset: p.name(),
            seed,
            n,
        })
    }

    /// Number of frames.
    fn __len__(&self) -> usize {
        self.n
    }

    /// `seq[idx]`: frame `idx` (negative counts from the end); `IndexError` past the end, so
    /// `for image, gt in seq` renders every frame in order, each time it is run.
    fn __getitem__<'py>(&self, py: Python<'py>, idx: isize) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.n as isize;
        let k = if idx < 0 { idx + n } else { idx };
        if !(0..n).contains(&k) {
            return Err(PyIndexError::new_err(format!(
                "frame index {idx} out of range (the sequence has {n} frames)"
            )));
        }
        self.frame(py, k as usize)
    }

    /// frame(idx)
    /// --
    ///
    /// Frame `idx` (0-based) as `(image, gt)`, independent of iteration.
    fn frame<'py>(&self, py: Python<'py>, idx: usize) -> PyResult<Bound<'py, PyTuple>> {
        if idx >= self.n {
            return Err(Failure::value(format!(
                "frame index {idx} out of range (the sequence has {} frames)",
                self.n
            ))
            .into());
        }
        let scene = &self.scene;
        let r = compute(py, None, move || Ok(scene.render_frame(idx)))?;
        let (h, w) = r.image.dim();
        let (rp, gp, bp) = (r.image.r(), r.image.g(), r.image.b());
        // Invariant: rendered samples are integers in [0, 255], so the casts are exact.
        let image = Array3::from_shape_fn((h, w, 3), |(y, x, c)| {
            [rp[[y, x]], gp[[y, x]], bp[[y, x]]][c] as u8
        });
        let boxes = &r.gt.boxes;
        let frame = f64::from(r.gt.frame.get());
        let gt = Array2::from_shape_fn((boxes.len(), 6), |(i, k)| {
            let b = &boxes[i];
            [
                frame,
                b.id.0 as f64,
                b.bbox.x,
                b.bbox.y,
                b.bbox.width,
                b.bbox.height,
            ][k]
        });
        PyTuple::new(
            py,
            [
                image.into_pyarray(py).into_any(),
                gt.into_pyarray(py).into_any(),
            ],
        )
    }

    /// The preset's name.
    #[getter]
    fn preset(&self) -> &'static str {
        self.preset
    }

    /// The seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.seed
    }

    fn __repr__(&self) -> String {
        format!(
            "SynthSequence(preset={:?}, frames={}, seed={})",
            self.preset, self.n, self.seed
        )
    }
}
