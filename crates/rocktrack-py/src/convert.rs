//! numpy arrays ↔ rocktrack values: images to [`Frame`]s, masks to [`Mask`]s, detections to and
//! from columns, planes to `float32` arrays (moved, not copied).

use numpy::ndarray::{
    Array1, Array2, ArrayView, ArrayView2, ArrayView3, ArrayViewD, Axis, Dimension, Ix2, Ix3,
    RemoveAxis,
};
use numpy::{IntoPyArray, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rocktrack_core::{BBox, Detection, Frame, Mask, Plane, Point, RgbFrame, ShapeDescriptor};

use crate::errors::Failure;

/// Sample types an image array may have, each with its map to rocktrack's `[0, 255]` floats:
/// 8-bit as is, 16-bit divided by 257 (exactly as `rocktrack-io` decodes a 16-bit file),
/// floats as they are, and with the loops that convert contiguous runs of samples.
trait Sample: Copy + numpy::Element {
    fn to_f32(self) -> f32;
    const FLOAT: bool;

    /// Appends channels 0, 1, 2 of the `c`-sample pixels `px` (C-contiguous) to `out`.
    fn split(px: &[Self], c: usize, out: [&mut Vec<f32>; 3]) {
        rocktrack_kernels::simd::dispatch(Split { px, c, out });
    }

    /// Appends the contiguous grey samples `px` to `out`.
    fn widen(px: &[Self], out: &mut Vec<f32>) {
        out.extend(px.iter().map(|&v| v.to_f32()));
    }
}

/// 16-bit samples are divided by this (65535 ↦ 255).
const U16_DIV: f32 = 257.0;

impl Sample for u8 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self)
    }
    const FLOAT: bool = false;

    fn split(px: &[Self], c: usize, out: [&mut Vec<f32>; 3]) {
        rocktrack_kernels::interleaved::split_u8(px, c, out);
    }

    fn widen(px: &[Self], out: &mut Vec<f32>) {
        rocktrack_kernels::interleaved::widen_u8(px, out);
    }
}

impl Sample for u16 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self) / U16_DIV
    }
    const FLOAT: bool = false;

    fn split(px: &[Self], c: usize, out: [&mut Vec<f32>; 3]) {
        rocktrack_kernels::interleaved::split_u16(px, c, U16_DIV, out);
    }

    fn widen(px: &[Self], out: &mut Vec<f32>) {
        rocktrack_kernels::interleaved::widen_u16(px, U16_DIV, out);
    }
}

impl Sample for f32 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self
    }
    const FLOAT: bool = true;
}

impl Sample for f64 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        self as f32
    }
    const FLOAT: bool = true;
}

impl Sample for bool {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        if self { 255.0 } else { 0.0 }
    }
    const FLOAT: bool = false;
}

/// The loop of [`Sample::split`] for the types without a kernel of their own (floats and
/// bools), compiled for the widest instruction set the CPU has (the conversions are exact or
/// one rounding, so every path gives the same planes).
struct Split<'a, T> {
    px: &'a [T],
    c: usize,
    out: [&'a mut Vec<f32>; 3],
}

impl<T: Sample> rocktrack_kernels::simd::Kernel for Split<'_, T> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let [r, g, b] = self.out;
        for px in self.px.chunks_exact(self.c) {
            r.push(px[0].to_f32());
            g.push(px[1].to_f32());
            b.push(px[2].to_f32());
        }
    }
}

/// The rows of `v` (2-D or 3-D) as slices when each row is contiguous in memory (the whole
/// array C-contiguous, or a crop, a row step or flipped rows of one): the layouts the
/// conversion loops read in one pass. `None` for any other layout.
fn contiguous_rows<'a, T, D>(v: ArrayView<'a, T, D>) -> Option<Vec<&'a [T]>>
where
    D: Dimension + RemoveAxis,
{
    if let Some(all) = v.to_slice() {
        return Some(vec![all]);
    }
    v.into_outer_iter().map(|row| row.to_slice()).collect()
}

/// A plane of `view` (2-D) in standard (row-major) layout, mapped by `f`: one pass per
/// contiguous row when rows are contiguous, else element by element.
fn plane_from<T: Sample>(view: ArrayView2<'_, T>) -> Plane {
    let dim = view.dim();
    if let Some(rows) = contiguous_rows(view) {
        let mut out = Vec::with_capacity(dim.0 * dim.1);
        for row in rows {
            T::widen(row, &mut out);
        }
        if let Ok(p) = Array2::from_shape_vec(dim, out) {
            return p;
        }
    }
    Array2::from_shape_fn(dim, |ix| view[ix].to_f32())
}

/// The R, G, B planes of an H×W×C array (C = 3 or 4; alpha dropped): one pass over each
/// contiguous row when rows are contiguous, else channel by channel.
fn rgb_planes<T: Sample>(v: ArrayView3<'_, T>) -> (Plane, Plane, Plane) {
    let (h, w, c) = v.dim();
    if let Some(rows) = contiguous_rows(v) {
        let mut planes = [(); 3].map(|_| Vec::with_capacity(h * w));
        {
            let [r, g, b] = &mut planes;
            for row in rows {
                T::split(row, c, [&mut *r, &mut *g, &mut *b]);
            }
        }
        let [r, g, b] = planes.map(|p| Array2::from_shape_vec((h, w), p));
        if let (Ok(r), Ok(g), Ok(b)) = (r, g, b) {
            return (r, g, b);
        }
    }
    let channel = |k: usize| {
        let plane = v.index_axis(Axis(2), k);
        Array2::from_shape_fn(plane.dim(), |ix| plane[ix].to_f32())
    };
    (channel(0), channel(1), channel(2))
}

fn frame_from_view<T: Sample>(view: ArrayViewD<'_, T>, name: &str) -> Result<Frame, Failure> {
    let shape = view.shape().to_vec();
    let frame = match shape.as_slice() {
        [h, w] | [h, w, 1] if *h > 0 && *w > 0 => {
            let v = if shape.len() == 3 {
                view.index_axis_move(Axis(2), 0)
            } else {
                view
            };
            // Invariant: the match arm established the dimensionality.
            let v = v.into_dimensionality::<Ix2>().expect("2-D view");
            Frame::Grey(plane_from(v))
        }
        [h, w, 3 | 4] if *h > 0 && *w > 0 => {
            // Invariant: the match arm established the dimensionality.
            let v = view.into_dimensionality::<Ix3>().expect("3-D view");
            // Alpha (a fourth channel) is dropped, as rocktrack-io does when decoding.
            let (r, g, b) = rgb_planes(v);
            Frame::Rgb(RgbFrame::new(r, g, b).map_err(|e| Failure::value(format!("{name}: {e}")))?)
        }
        _ => {
            return Err(Failure::value(format!(
                "{name}: expected a non-empty H×W (grey) or H×W×3 / H×W×4 (RGB, RGBA) array, \
                 found shape {shape:?}"
            )));
        }
    };
    if T::FLOAT {
        let planes: Vec<ArrayView2<'_, f32>> = match &frame {
            Frame::Grey(p) => vec![p.view()],
            Frame::Rgb(f) => vec![f.r(), f.g(), f.b()],
        };
        for p in planes {
            if let Some(((y, x), v)) = p.indexed_iter().find(|(_, v)| !v.is_finite()) {
                return Err(Failure::value(format!(
                    "{name}: pixel (x {x}, y {y}) is {v}; float images must be finite \
                     (values in [0, 255])"
                )));
            }
        }
    }
    Ok(frame)
}

/// A frame from a numpy array: `uint8`, `uint16` (divided by 257), `float32`/`float64` (values
/// in `[0, 255]`), or `bool`; H×W grey, H×W×1, H×W×3 RGB or H×W×4 RGBA (alpha dropped); any
/// strides. `name` prefixes error messages.
pub(crate) fn frame_from_array(obj: &Bound<'_, PyAny>, name: &str) -> Result<Frame, Failure> {
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, u8>>() {
        return frame_from_view(a.as_array(), name);
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, u16>>() {
        return frame_from_view(a.as_array(), name);
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f32>>() {
        return frame_from_view(a.as_array(), name);
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, f64>>() {
        return frame_from_view(a.as_array(), name);
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, bool>>() {
        return frame_from_view(a.as_array(), name);
    }
    Err(Failure::value(format!(
        "{name}: expected a numpy array of uint8, uint16, float32, float64 or bool, found {}",
        describe(obj)
    )))
}

/// A short description of a Python value for messages: `ndarray of int64` or its type name.
pub(crate) fn describe(obj: &Bound<'_, PyAny>) -> String {
    if let Ok(dtype) = obj.getattr("dtype") {
        return format!("an array of {dtype}");
    }
    obj.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "an object".to_string())
}

fn mask_from_view<T: Copy>(
    view: ArrayViewD<'_, T>,
    nonzero: impl Fn(T) -> bool,
    name: &str,
) -> Result<Mask, Failure> {
    let shape = view.shape().to_vec();
    let v = view.into_dimensionality::<Ix2>().map_err(|_| {
        Failure::value(format!(
            "{name}: expected a 2-D (H×W) mask, found shape {shape:?}"
        ))
    })?;
    Ok(if v.is_standard_layout() {
        v.mapv(nonzero)
    } else {
        Array2::from_shape_fn(v.dim(), |ix| nonzero(v[ix]))
    })
}

/// A mask from a 2-D numpy array of any numeric or bool type: non-zero is foreground (OpenCV's
/// rule for `findContours` and binary `moments`).
pub(crate) fn mask_from_array(obj: &Bound<'_, PyAny>, name: &str) -> Result<Mask, Failure> {
    macro_rules! try_types {
        ($($t:ty),*) => {
            $(
                if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, $t>>() {
                    return mask_from_view(a.as_array(), |v: $t| v != (0 as $t), name);
                }
            )*
        };
    }
    if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'_, bool>>() {
        return mask_from_view(a.as_array(), |v| v, name);
    }
    try_types!(u8, i8, u16, i16, u32, i32, u64, i64, f32, f64);
    Err(Failure::value(format!(
        "{name}: expected a 2-D numeric or bool array, found {}",
        describe(obj)
    )))
}

/// A plane as a `float32` numpy array (the buffer is moved, not copied).
pub(crate) fn plane_to_py<'py>(py: Python<'py>, p: Plane) -> Bound<'py, PyAny> {
    p.into_pyarray(py).into_any()
}

/// A mask as a `bool` numpy array.
pub(crate) fn mask_to_py<'py>(py: Python<'py>, m: Mask) -> Bound<'py, PyAny> {
    m.into_pyarray(py).into_any()
}

/// Detections as a dict of numpy columns: `bbox` N×4 (`x, y, w, h`), `centroid` N×2
/// (`x, y`), `area`, `confidence`, `track_id` (`int64`, −1 when untracked) and `hu` N×7
/// (`None` when no detection has Hu moments, NaN rows for those without).
pub(crate) fn detections_to_py<'py>(
    py: Python<'py>,
    dets: &[Detection],
) -> PyResult<Bound<'py, PyDict>> {
    let n = dets.len();
    let bbox = Array2::from_shape_fn((n, 4), |(i, k)| {
        let b = &dets[i].bbox;
        [b.x, b.y, b.width, b.height][k]
    });
    let centroid = Array2::from_shape_fn((n, 2), |(i, k)| {
        let c = &dets[i].centroid;
        [c.x, c.y][k]
    });
    let area: Array1<f64> = dets.iter().map(|d| d.area).collect();
    let confidence: Array1<f64> = dets.iter().map(|d| d.confidence).collect();
    let track_id: Array1<i64> = dets
        .iter()
        .map(|d| d.track_id.map_or(-1, |t| t.0 as i64))
        .collect();
    let d = PyDict::new(py);
    d.set_item("bbox", bbox.into_pyarray(py))?;
    d.set_item("centroid", centroid.into_pyarray(py))?;
    d.set_item("area", area.into_pyarray(py))?;
    d.set_item("confidence", confidence.into_pyarray(py))?;
    d.set_item("track_id", track_id.into_pyarray(py))?;
    if dets.iter().any(|d| d.shape.is_some()) {
        let hu =
            Array2::from_shape_fn((n, 7), |(i, k)| dets[i].shape.map_or(f64::NAN, |s| s.hu[k]));
        d.set_item("hu", hu.into_pyarray(py))?;
    } else {
        d.set_item("hu", py.None())?;
    }
    Ok(d)
}

/// Reads one `float64` column block of `dict[key]` with `cols` columns (1 = a vector).
fn column(
    dict: &Bound<'_, PyDict>,
    key: &str,
    n: Option<usize>,
    cols: usize,
) -> Result<Option<Array2<f64>>, Failure> {
    let Some(obj) = dict
        .get_item(key)
        .map_err(|e| Failure::value(format!("detections: {e}")))?
    else {
        return Ok(None);
    };
    if obj.is_none() {
        return Ok(None);
    }
    let a = obj.extract::<PyReadonlyArrayDyn<'_, f64>>().map_err(|_| {
        Failure::value(format!(
            "detections.{key}: expected a float64 array, found {}",
            describe(&obj)
        ))
    })?;
    let v = a.as_array();
    let rows = v.shape().first().copied().unwrap_or(0);
    let ok = match (v.ndim(), cols) {
        (1, 1) => true,
        (2, c) => v.shape()[1] == c,
        _ => false,
    } && n.is_none_or(|n| n == rows);
    if !ok {
        return Err(Failure::value(format!(
            "detections.{key}: expected shape ({}, {cols}), found {:?}",
            n.map_or("N".to_string(), |n| n.to_string()),
            v.shape()
        )));
    }
    Ok(Some(Array2::from_shape_fn((rows, cols), |(i, k)| {
        if v.ndim() == 1 { v[[i]] } else { v[[i, k]] }
    })))
}

/// Detections from the columns [`detections_to_py`] writes (`track_id` is ignored: trackers
/// set it). `bbox` is required; `centroid` defaults to the box centre, `area` to the box
/// area, `confidence` to 1; `hu` rows with a NaN carry no shape.
pub(crate) fn detections_from_py(dict: &Bound<'_, PyDict>) -> Result<Vec<Detection>, Failure> {
    let bbox = column(dict, "bbox", None, 4)?
        .ok_or_else(|| Failure::value("detections: no `bbox` column"))?;
    let n = bbox.nrows();
    let centroid = column(dict, "centroid", Some(n), 2)?;
    let area = column(dict, "area", Some(n), 1)?;
    let confidence = column(dict, "confidence", Some(n), 1)?;
    let hu = column(dict, "hu", Some(n), 7)?;
    (0..n)
        .map(|i| {
            let b = BBox::new(bbox[[i, 0]], bbox[[i, 1]], bbox[[i, 2]], bbox[[i, 3]])
                .map_err(|e| Failure::value(format!("detections.bbox row {i}: {e}")))?;
            let centroid = centroid
                .as_ref()
                .map_or_else(|| b.centre(), |c| Point::new(c[[i, 0]], c[[i, 1]]));
            let area = area.as_ref().map_or_else(|| b.area(), |a| a[[i, 0]]);
            let mut d = Detection::new(b, centroid, area);
            if let Some(c) = &confidence {
                d.confidence = c[[i, 0]];
            }
            if let Some(h) = &hu {
                let row: [f64; 7] = std::array::from_fn(|k| h[[i, k]]);
                if row.iter().all(|v| !v.is_nan()) {
                    d.shape = Some(ShapeDescriptor { hu: row });
                }
            }
            for (what, v) in [
                ("centroid", d.centroid.x),
                ("centroid", d.centroid.y),
                ("area", d.area),
                ("confidence", d.confidence),
            ] {
                if !v.is_finite() {
                    return Err(Failure::value(format!(
                        "detections.{what} row {i}: {v} is not finite"
                    )));
                }
            }
            Ok(d)
        })
        .collect()
}
