//! numpy arrays ↔ rocktrack values: images to [`Frame`]s, masks to [`Mask`]s, detections to and
//! from columns, planes to `float32` arrays (moved, not copied).

use numpy::ndarray::{Array1, Array2, ArrayView2, ArrayView3, ArrayViewD, Axis, Ix2, Ix3};
use numpy::{IntoPyArray, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rocktrack_core::{BBox, Detection, Frame, Mask, Plane, Point, RgbFrame, ShapeDescriptor};

use crate::errors::Failure;

/// Sample types an image array may have, each with its map to rocktrack's `[0, 255]` floats:
/// 8-bit as is, 16-bit divided by 257 (exactly as `rocktrack-io` decodes a 16-bit file),
/// floats as they are.
trait Sample: Copy + numpy::Element {
    fn to_f32(self) -> f32;
    const FLOAT: bool;
}

impl Sample for u8 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self)
    }
    const FLOAT: bool = false;
}

impl Sample for u16 {
    #[inline(always)]
    fn to_f32(self) -> f32 {
        f32::from(self) / 257.0
    }
    const FLOAT: bool = false;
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

/// A plane of `view` (2-D) in standard (row-major) layout, mapped by `f`.
fn plane_from<T: Copy>(view: ArrayView2<'_, T>, f: impl Fn(T) -> f32) -> Plane {
    if view.is_standard_layout() {
        view.mapv(f)
    } else {
        Array2::from_shape_fn(view.dim(), |ix| f(view[ix]))
    }
}

/// The R, G, B planes of a C-contiguous H×W×C array (C = 3 or 4) in one pass over its
/// memory; `None` for any other layout (the caller then reads channel by channel).
fn deinterleave<T: Sample>(v: &ArrayView3<'_, T>) -> Option<(Plane, Plane, Plane)> {
    let (h, w, c) = v.dim();
    let data = v.as_slice()?;
    match c {
        3 => split_pixels::<T, 3>(data, (h, w)),
        4 => split_pixels::<T, 4>(data, (h, w)),
        _ => None,
    }
}

/// `deinterleave` for `C` channels per pixel (fixed, so the loop has no bounds checks).
fn split_pixels<T: Sample, const C: usize>(
    data: &[T],
    dim: (usize, usize),
) -> Option<(Plane, Plane, Plane)> {
    let (pixels, rest) = data.as_chunks::<C>();
    if !rest.is_empty() {
        return None;
    }
    let n = pixels.len();
    let (mut r, mut g, mut b) = (vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; n]);
    rocktrack_kernels::simd::dispatch(Split {
        pixels,
        r: &mut r,
        g: &mut g,
        b: &mut b,
    });
    let plane = |p: Vec<f32>| Array2::from_shape_vec(dim, p).ok();
    Some((plane(r)?, plane(g)?, plane(b)?))
}

/// The loop of [`split_pixels`], compiled for the widest instruction set the CPU has (the
/// conversions are exact, so every path gives the same planes).
struct Split<'a, T, const C: usize> {
    pixels: &'a [[T; C]],
    r: &'a mut [f32],
    g: &'a mut [f32],
    b: &'a mut [f32],
}

impl<T: Sample, const C: usize> rocktrack_kernels::simd::Kernel for Split<'_, T, C> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let out = self
            .r
            .iter_mut()
            .zip(self.g.iter_mut())
            .zip(self.b.iter_mut());
        for (px, ((r, g), b)) in self.pixels.iter().zip(out) {
            *r = px[0].to_f32();
            *g = px[1].to_f32();
            *b = px[2].to_f32();
        }
    }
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
            Frame::Grey(plane_from(v, T::to_f32))
        }
        [h, w, 3 | 4] if *h > 0 && *w > 0 => {
            // Invariant: the match arm established the dimensionality.
            let v = view.into_dimensionality::<Ix3>().expect("3-D view");
            // Alpha (a fourth channel) is dropped, as rocktrack-io does when decoding.
            let (r, g, b) = match deinterleave(&v) {
                Some(planes) => planes,
                None => {
                    let channel = |c: usize| plane_from(v.index_axis(Axis(2), c), T::to_f32);
                    (channel(0), channel(1), channel(2))
                }
            };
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
