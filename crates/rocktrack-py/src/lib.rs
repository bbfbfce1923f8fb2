//! The native half of the `rocktrack` Python package (`rocktrack._rocktrack`, PyO3 with the
//! `numpy` crate, an abi3 wheel for CPython ≥ 3.9 built by maturin from `pyproject.toml`):
//! rocktrack's detectors, trackers, metrics, contours and synthetic data over numpy arrays.
//! The pure-Python layer in `python/rocktrack/` (the `Detections` class, `detect`, `track`,
//! `evaluate` with DataFrame input, stubs and docstrings) calls into it.
//!
//! Every computation goes through the same crates and entry points as the `rocktrack` CLI
//! (`Pipeline::detect`, the pipeline's tracker, `evaluate_sequences`, `read_mot`), so results
//! are identical to the CLI's on the same input. It runs with the GIL released, on a
//! `threads`-sized rayon pool when asked; errors become `ValueError`, `FileNotFoundError` or
//! `rocktrack.ConfigError` (a `ValueError`) with the CLI's one-line messages, and a panic — a
//! bug — is caught and raised as `RuntimeError`, never unwinding into Python.
//!
//! It deliberately holds no algorithm and adds no file format: it converts and delegates.
//!
//! # Example
//!
//! The example is Python (run by the pytest suite, `tests/test_readme.py`, from this crate's
//! README):
//!
//! ```python
//! import rocktrack
//! seq = rocktrack.synth("lab", frames=5, seed=1)
//! frames = [image for image, _ in seq]
//! for dets in rocktrack.track(frames, pipeline="saliency"):
//!     print(len(dets), dets.track_id)
//! ```

mod archive;
mod convert;
mod detect;
mod errors;
mod eval;
mod shapes;
mod synth;
mod track;

use pyo3::prelude::*;

use crate::errors::{ConfigError, Failure, compute};

/// read_image(path, max_pixels=None)
/// --
///
/// Decodes an image file (PNG, JPEG, PNM, TIFF) as `rocktrack-io` does for the CLI and
/// returns it as a numpy array: H×W×3 for colour, H×W for grey (alpha dropped); `uint8` when
/// every sample is an 8-bit value (8-bit files, and 16-bit files whose samples are all
/// multiples of 257), else `uint16` (16-bit files), else `float32` in [0, 255] (float TIFF).
#[pyfunction]
#[pyo3(signature = (path, max_pixels=None))]
fn read_image<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    max_pixels: Option<u64>,
) -> PyResult<Bound<'py, PyAny>> {
    use numpy::ndarray::Array2;
    use rocktrack_core::Frame;

    if !path.exists() {
        return Err(
            Failure::NotFound(format!("{}: no such file or directory", path.display())).into(),
        );
    }
    let mut options = rocktrack_io::ReadOptions::default();
    if let Some(n) = max_pixels {
        options.max_pixels = n;
    }
    let frame = compute(py, None, move || {
        Ok(rocktrack_io::read_frame(&path, &options)?)
    })?;
    let planes: Vec<Array2<f32>> = match frame {
        Frame::Grey(p) => vec![p],
        Frame::Rgb(f) => {
            let (r, g, b) = f.into_planes();
            vec![r, g, b]
        }
    };
    let (h, w) = planes[0].dim();
    let all = |ok: fn(f32) -> bool| {
        planes.iter().all(|p| match p.as_slice() {
            Some(s) => s.iter().fold(true, |acc, &v| acc & ok(v)),
            None => p.iter().all(|&v| ok(v)),
        })
    };
    // 8-bit samples decode to the integers 0..=255; 16-bit samples s to s / 257, which
    // round-trips (plain casts, no libm rounding calls: this runs over every sample). Samples
    // are in [0, 255], so `x + 0.5` truncated is x rounded.
    if all(|v| (v as u8) as f32 == v) {
        interleaved_to_py(py, &planes, (h, w), |v| v as u8)
    } else if all(|v| ((v * 257.0 + 0.5) as u16 as f32 - v * 257.0).abs() < 1e-2) {
        interleaved_to_py(py, &planes, (h, w), |v| (v * 257.0 + 0.5) as u16)
    } else {
        interleaved_to_py(py, &planes, (h, w), |v| v)
    }
}

/// One plane as an H×W array, three as an H×W×3 array (pixels interleaved), samples mapped
/// by `f`.
fn interleaved_to_py<'py, T: numpy::Element>(
    py: Python<'py>,
    planes: &[numpy::ndarray::Array2<f32>],
    (h, w): (usize, usize),
    f: impl Fn(f32) -> T,
) -> PyResult<Bound<'py, PyAny>> {
    use numpy::IntoPyArray;
    use numpy::ndarray::{Array2, Array3};

    let mut out = Vec::with_capacity(h * w * planes.len());
    let shape_error = |e: numpy::ndarray::ShapeError| Failure::value(format!("image: {e}"));
    match planes {
        [grey] => {
            out.extend(grey.iter().map(|&v| f(v)));
            Ok(Array2::from_shape_vec((h, w), out)
                .map_err(shape_error)?
                .into_pyarray(py)
                .into_any())
        }
        [r, g, b] => {
            let (r, g, b) = (
                r.as_standard_layout(),
                g.as_standard_layout(),
                b.as_standard_layout(),
            );
            // Invariant: standard-layout arrays are slices.
            let (r, g, b) = (
                r.as_slice().expect("standard layout"),
                g.as_slice().expect("standard layout"),
                b.as_slice().expect("standard layout"),
            );
            for ((&r, &g), &b) in r.iter().zip(g).zip(b) {
                out.push(f(r));
                out.push(f(g));
                out.push(f(b));
            }
            Ok(Array3::from_shape_vec((h, w, 3), out)
                .map_err(shape_error)?
                .into_pyarray(py)
                .into_any())
        }
        _ => Err(Failure::value(format!("image: {} planes", planes.len())).into()),
    }
}

/// _panic_for_test()
/// --
///
/// A deliberate panic inside the computation guard, for the test that checks a panic
/// becomes RuntimeError. Not part of the API.
#[pyfunction]
fn _panic_for_test(py: Python<'_>) -> PyResult<()> {
    compute(py, None, || -> Result<(), Failure> {
        panic!("deliberate panic for the test suite")
    })
}

/// The `rocktrack._rocktrack` module.
#[pymodule]
fn _rocktrack(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ConfigError", m.py().get_type::<ConfigError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<detect::PyPipeline>()?;
    m.add_class::<detect::PySequence>()?;
    m.add_class::<track::PyTracker>()?;
    m.add_class::<synth::SynthSequence>()?;
    m.add_function(wrap_pyfunction!(read_image, m)?)?;
    m.add_function(wrap_pyfunction!(detect::input_frames, m)?)?;
    m.add_function(wrap_pyfunction!(detect::saliency_maps, m)?)?;
    m.add_function(wrap_pyfunction!(shapes::contours, m)?)?;
    m.add_function(wrap_pyfunction!(shapes::moments, m)?)?;
    m.add_function(wrap_pyfunction!(shapes::hu_moments, m)?)?;
    m.add_function(wrap_pyfunction!(shapes::match_shapes, m)?)?;
    m.add_function(wrap_pyfunction!(eval::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(eval::read_mot, m)?)?;
    m.add_function(wrap_pyfunction!(eval::write_mot, m)?)?;
    m.add_function(wrap_pyfunction!(archive::_archive_entries, m)?)?;
    m.add_function(wrap_pyfunction!(archive::_archive_frames, m)?)?;
    m.add_function(wrap_pyfunction!(archive::_archive_record, m)?)?;
    m.add_function(wrap_pyfunction!(archive::_archive_outputs, m)?)?;
    m.add_function(wrap_pyfunction!(archive::_archive_finished, m)?)?;
    m.add_function(wrap_pyfunction!(archive::_archive_write, m)?)?;
    m.add_function(wrap_pyfunction!(_panic_for_test, m)?)?;
    Ok(())
}
