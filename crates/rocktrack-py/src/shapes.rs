//! Contours, moments, Hu invariants and shape distances with OpenCV's conventions: the same
//! points, order and hierarchy as `cv2.findContours`, the same numbers as `cv2.moments`,
//! `cv2.HuMoments` and `cv2.matchShapes`.

use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use rocktrack_contour::{
    ChainApprox, DegenerateRule, Moments, PixelPoint, RetrievalMode, ShapeMetric, find_contours,
    hu_moments as hu_of, polygon_moments, polygon_moments_f64, raster_moments, shape_distance,
};
use rocktrack_core::{Point, ShapeDescriptor};

use crate::convert::{describe, mask_from_array};
use crate::errors::Failure;

/// OpenCV's `RETR_*` value or rocktrack's name.
fn retrieval_mode(obj: &Bound<'_, PyAny>) -> Result<RetrievalMode, Failure> {
    if let Ok(n) = obj.extract::<i64>() {
        return match n {
            0 => Ok(RetrievalMode::External),
            1 => Ok(RetrievalMode::List),
            2 => Ok(RetrievalMode::CComp),
            3 => Ok(RetrievalMode::Tree),
            _ => Err(Failure::value(format!(
                "mode: {n} is not a supported cv2.RETR_* value (EXTERNAL 0, LIST 1, CCOMP 2, TREE 3)"
            ))),
        };
    }
    let name: String = obj.extract().map_err(|_| {
        Failure::value(format!(
            "mode: expected a name or a cv2.RETR_* value, found {}",
            describe(obj)
        ))
    })?;
    match name.to_ascii_lowercase().as_str() {
        "external" => Ok(RetrievalMode::External),
        "list" => Ok(RetrievalMode::List),
        "ccomp" => Ok(RetrievalMode::CComp),
        "tree" => Ok(RetrievalMode::Tree),
        _ => Err(Failure::value(format!(
            "mode: {name:?} is not one of \"external\", \"list\", \"ccomp\", \"tree\""
        ))),
    }
}

/// OpenCV's `CHAIN_APPROX_*` value or rocktrack's name.
fn chain_approx(obj: &Bound<'_, PyAny>) -> Result<ChainApprox, Failure> {
    if let Ok(n) = obj.extract::<i64>() {
        return match n {
            1 => Ok(ChainApprox::None),
            2 => Ok(ChainApprox::Simple),
            _ => Err(Failure::value(format!(
                "method: {n} is not a supported cv2.CHAIN_APPROX_* value (NONE 1, SIMPLE 2)"
            ))),
        };
    }
    let name: String = obj.extract().map_err(|_| {
        Failure::value(format!(
            "method: expected a name or a cv2.CHAIN_APPROX_* value, found {}",
            describe(obj)
        ))
    })?;
    match name.to_ascii_lowercase().as_str() {
        "none" => Ok(ChainApprox::None),
        "simple" => Ok(ChainApprox::Simple),
        _ => Err(Failure::value(format!(
            "method: {name:?} is not one of \"none\", \"simple\""
        ))),
    }
}

/// contours(mask, mode="external", method="none")
/// --
///
/// Borders of the non-zero pixels of `mask`, as `cv2.findContours(mask, mode, method)`.
#[pyfunction]
#[pyo3(signature = (mask, mode=None, method=None))]
pub(crate) fn contours<'py>(
    py: Python<'py>,
    mask: &Bound<'py, PyAny>,
    mode: Option<&Bound<'py, PyAny>>,
    method: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let mode = mode.map_or(Ok(RetrievalMode::External), retrieval_mode)?;
    let approx = method.map_or(Ok(ChainApprox::None), chain_approx)?;
    let mask = mask_from_array(mask, "mask")?;
    let found = py.detach(|| find_contours(mask.view(), mode, approx));
    let arrays = found
        .iter()
        .map(|c| {
            let a = Array3::from_shape_fn((c.points.len(), 1, 2), |(i, _, k)| {
                let p = c.points[i];
                if k == 0 { p.x } else { p.y }
            });
            a.into_pyarray(py)
        })
        .collect::<Vec<_>>();
    let contours = PyTuple::new(py, arrays)?;
    let hierarchy = if found.is_empty() {
        py.None().into_bound(py)
    } else {
        let link = |o: Option<usize>| o.map_or(-1, |i| i as i32);
        Array3::from_shape_fn((1, found.len(), 4), |(_, i, k)| {
            let c = &found[i];
            [
                link(c.next),
                link(c.previous),
                link(c.first_child),
                link(c.parent),
            ][k]
        })
        .into_pyarray(py)
        .into_any()
    };
    PyTuple::new(py, [contours.into_any(), hierarchy])
}

/// Moments of an array with `cv2.moments`' rule: an N×2 or N×1×2 `int32`, `float32` or
/// `float64` array is a contour (polygon moments; `float64` points are rounded to `float32`,
/// as OpenCV stores them), anything else 2-D is an image whose non-zero pixels are the region
/// (`binaryImage=True`).
fn moments_of(obj: &Bound<'_, PyAny>, name: &str) -> Result<Moments, Failure> {
    let points_shape = |shape: &[usize]| match shape {
        [n, 2] | [n, 1, 2] => Some(*n),
        _ => None,
    };
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, i32>>() {
        let v = a.as_array();
        if let Some(n) = points_shape(v.shape()) {
            let flat: Vec<i32> = v.iter().copied().collect();
            let pts: Vec<PixelPoint> = (0..n)
                .map(|i| PixelPoint::new(flat[2 * i], flat[2 * i + 1]))
                .collect();
            return Ok(polygon_moments(&pts));
        }
    }
    let float_points = |flat: Vec<f32>, n: usize| -> Moments {
        let pts: Vec<Point> = (0..n)
            .map(|i| Point::new(f64::from(flat[2 * i]), f64::from(flat[2 * i + 1])))
            .collect();
        polygon_moments_f64(&pts)
    };
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        let v = a.as_array();
        if let Some(n) = points_shape(v.shape()) {
            return Ok(float_points(v.iter().copied().collect(), n));
        }
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f64>>() {
        let v = a.as_array();
        if let Some(n) = points_shape(v.shape()) {
            return Ok(float_points(v.iter().map(|&x| x as f32).collect(), n));
        }
    }
    let mask = mask_from_array(obj, name)?;
    Ok(raster_moments(mask.view()))
}

const MOMENT_NAMES: [&str; 24] = [
    "m00", "m10", "m01", "m20", "m11", "m02", "m30", "m21", "m12", "m03", "mu20", "mu11", "mu02",
    "mu30", "mu21", "mu12", "mu03", "nu20", "nu11", "nu02", "nu30", "nu21", "nu12", "nu03",
];

/// moments(array)
/// --
///
/// `cv2.moments`: a dict m00 … nu03 of a contour or of a mask's non-zero pixels.
#[pyfunction]
pub(crate) fn moments<'py>(
    py: Python<'py>,
    array: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = moments_of(array, "array")?;
    let d = PyDict::new(py);
    for (name, value) in MOMENT_NAMES.iter().zip(m.to_array()) {
        d.set_item(*name, value)?;
    }
    Ok(d)
}

/// hu_moments(array)
/// --
///
/// Hu's seven invariants (float64, shape (7,)) of a contour or a mask, as
/// `cv2.HuMoments(cv2.moments(array, binaryImage=True)).ravel()`.
#[pyfunction]
pub(crate) fn hu_moments<'py>(
    py: Python<'py>,
    array: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    let m = moments_of(array, "array")?;
    Ok(numpy::ndarray::Array1::from(hu_of(&m).to_vec())
        .into_pyarray(py)
        .into_any())
}

/// A shape for `match_shapes`: a 7-vector of Hu invariants, a contour or a mask.
fn descriptor_of(obj: &Bound<'_, PyAny>, name: &str) -> Result<ShapeDescriptor, Failure> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f64>>() {
        let v = a.as_array();
        if v.shape() == [7] {
            let hu: [f64; 7] = std::array::from_fn(|k| v[[k]]);
            return Ok(ShapeDescriptor { hu });
        }
    }
    Ok(ShapeDescriptor {
        hu: hu_of(&moments_of(obj, name)?),
    })
}

/// match_shapes(a, b, method="i1", degenerate="open_cv4")
/// --
///
/// `cv2.matchShapes(a, b, method, 0)`: the Hu-moment distance I1, I2 or I3.
#[pyfunction]
#[pyo3(signature = (a, b, method=None, degenerate="open_cv4"))]
pub(crate) fn match_shapes(
    a: &Bound<'_, PyAny>,
    b: &Bound<'_, PyAny>,
    method: Option<&Bound<'_, PyAny>>,
    degenerate: &str,
) -> PyResult<f64> {
    let metric = match method {
        None => ShapeMetric::I1,
        Some(m) => {
            if let Ok(n) = m.extract::<i64>() {
                match n {
                    1 => ShapeMetric::I1,
                    2 => ShapeMetric::I2,
                    3 => ShapeMetric::I3,
                    _ => {
                        return Err(Failure::value(format!(
                            "method: {n} is not a cv2.CONTOURS_MATCH_I* value (1, 2, 3)"
                        ))
                        .into());
                    }
                }
            } else {
                let s: String = m.extract().map_err(|_| {
                    Failure::value(format!(
                        "method: expected \"i1\", \"i2\", \"i3\" or 1, 2, 3, found {}",
                        describe(m)
                    ))
                })?;
                match s.to_ascii_lowercase().as_str() {
                    "i1" => ShapeMetric::I1,
                    "i2" => ShapeMetric::I2,
                    "i3" => ShapeMetric::I3,
                    _ => {
                        return Err(Failure::value(format!(
                            "method: {s:?} is not one of \"i1\", \"i2\", \"i3\""
                        ))
                        .into());
                    }
                }
            }
        }
    };
    let rule = match degenerate.to_ascii_lowercase().as_str() {
        "open_cv4" | "opencv4" => DegenerateRule::OpenCv4,
        "open_cv2" | "opencv2" => DegenerateRule::OpenCv2,
        _ => {
            return Err(Failure::value(format!(
                "degenerate: {degenerate:?} is not one of \"open_cv4\", \"open_cv2\""
            ))
            .into());
        }
    };
    let da = descriptor_of(a, "a")?;
    let db = descriptor_of(b, "b")?;
    Ok(shape_distance(&da, &db, metric, rule).to_opencv())
}
