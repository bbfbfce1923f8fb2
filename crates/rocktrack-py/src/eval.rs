//! Evaluation and MOTChallenge label files: `evaluate` as `rocktrack eval` computes it, and
//! labels as `(N, 7)` arrays `frame, id, x, y, w, h, conf`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArrayDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_eval::{ApParams, EvalConfig, SequenceInput};

use crate::convert::describe;
use crate::detect::dict_items;
use crate::errors::{Failure, compute};

/// Labels from a MOT file path or an `(N, ≥6)` array `frame, id, x, y, w, h[, conf]`, with
/// `rocktrack-io`'s rules: integer frames ≥ 1, non-negative integer ids unique per frame,
/// finite coordinates, non-negative sizes, finite confidence (1 when absent); frames
/// ascending, boxes in row order.
pub(crate) fn labels_from(
    obj: &Bound<'_, PyAny>,
    name: &str,
) -> Result<(Vec<FrameLabels>, String), Failure> {
    label_source(obj, name)?.read()
}

/// Labels still to read from a MOT file (with the GIL released), or read from rows.
enum Source {
    File(PathBuf),
    Rows(Vec<FrameLabels>),
}

impl Source {
    /// The labels and the sequence name (a file's stem, else `sequence`).
    fn read(self) -> Result<(Vec<FrameLabels>, String), Failure> {
        match self {
            Source::File(path) => {
                let stem = path
                    .file_stem()
                    .map_or("sequence".to_string(), |s| s.to_string_lossy().into_owned());
                Ok((rocktrack_io::read_mot(&path)?, stem))
            }
            Source::Rows(labels) => Ok((labels, "sequence".to_string())),
        }
    }
}

/// A path stays a path (read later, off the GIL); rows are read now (they are numpy data).
fn label_source(obj: &Bound<'_, PyAny>, name: &str) -> Result<Source, Failure> {
    if let Ok(path) = obj.extract::<PathBuf>() {
        if !path.exists() {
            return Err(Failure::NotFound(format!(
                "{}: no such file or directory",
                path.display()
            )));
        }
        return Ok(Source::File(path));
    }
    let a = obj.extract::<PyReadonlyArrayDyn<'_, f64>>().map_err(|_| {
        Failure::value(format!(
            "{name}: expected a MOT file path or an (N, 6..10) float64 array, found {}",
            describe(obj)
        ))
    })?;
    let v = a.as_array();
    let shape = v.shape().to_vec();
    let ok = match shape.as_slice() {
        [_, c] => (6..=10).contains(c),
        [0] => true,
        _ => false,
    };
    if !ok {
        return Err(Failure::value(format!(
            "{name}: expected an (N, 6..10) array (frame, id, x, y, w, h, conf, ...), found shape {shape:?}"
        )));
    }
    let rows = shape[0];
    let mut frames: BTreeMap<u32, Vec<LabelledBox>> = BTreeMap::new();
    let mut seen: BTreeSet<(u32, u64)> = BTreeSet::new();
    for i in 0..rows {
        let at = |k: usize| v[[i, k]];
        let err = |what: &str, message: String| {
            Failure::value(format!("{name} row {i}: {what}: {message}"))
        };
        let f = at(0);
        if !(f.fract() == 0.0 && f >= 1.0 && f <= f64::from(u32::MAX)) {
            return Err(err(
                "frame",
                format!("expected an integer frame number >= 1, found {f}"),
            ));
        }
        let id = at(1);
        if !(id.fract() == 0.0 && id >= 0.0 && id < 2f64.powi(63)) {
            return Err(err(
                "id",
                format!("expected a non-negative integer id, found {id}"),
            ));
        }
        let (frame, id) = (f as u32, id as u64);
        let bbox = BBox::new(at(2), at(3), at(4), at(5)).map_err(|e| err("box", e.to_string()))?;
        let confidence = if shape[1] > 6 { at(6) } else { 1.0 };
        if !confidence.is_finite() {
            return Err(err(
                "conf",
                format!("expected a finite number, found {confidence}"),
            ));
        }
        if !seen.insert((frame, id)) {
            return Err(err("id", format!("id {id} appears twice in frame {frame}")));
        }
        frames.entry(frame).or_default().push(LabelledBox {
            id: TrackId(id),
            bbox,
            confidence,
        });
    }
    let labels = frames
        .into_iter()
        .map(|(frame, boxes)| {
            // Invariant: frame >= 1 was checked above.
            FrameLabels {
                frame: FrameNumber::new(frame).expect("frame >= 1 checked above"),
                boxes,
            }
        })
        .collect();
    Ok(Source::Rows(labels))
}

/// Labels as an `(N, 7)` float64 array.
fn labels_to_array(labels: &[FrameLabels]) -> Array2<f64> {
    let rows: Vec<[f64; 7]> = labels
        .iter()
        .flat_map(|f| {
            f.boxes.iter().map(move |b| {
                [
                    f64::from(f.frame.get()),
                    b.id.0 as f64,
                    b.bbox.x,
                    b.bbox.y,
                    b.bbox.width,
                    b.bbox.height,
                    b.confidence,
                ]
            })
        })
        .collect();
    Array2::from_shape_fn((rows.len(), 7), |(i, k)| rows[i][k])
}

/// read_mot(path)
/// --
///
/// A MOTChallenge text file as an (N, 7) float64 array `frame, id, x, y, w, h, conf`.
#[pyfunction]
pub(crate) fn read_mot<'py>(py: Python<'py>, path: PathBuf) -> PyResult<Bound<'py, PyAny>> {
    let (labels, _) = labels_from(&path.into_pyobject(py)?.into_any(), "path")?;
    Ok(labels_to_array(&labels).into_pyarray(py).into_any())
}

/// write_mot(path, rows)
/// --
///
/// Writes (N, 6..10) rows `frame, id, x, y, w, h[, conf]` as MOTChallenge text, atomically.
#[pyfunction]
pub(crate) fn write_mot(path: PathBuf, rows: &Bound<'_, PyAny>) -> PyResult<()> {
    if rows.extract::<PathBuf>().is_ok() {
        return Err(Failure::value("rows: expected an array of rows, found a path").into());
    }
    let (labels, _) = labels_from(rows, "rows")?;
    rocktrack_io::write_mot(&path, &labels).map_err(Failure::from)?;
    Ok(())
}

/// evaluate(gt, pred, iou=0.2, convention="trackeval", clear_iou=None, ap=True, details=False, threads=None, **options)
/// --
///
/// Every metric family of one sequence, as `rocktrack eval --format json` computes it.
#[pyfunction]
#[pyo3(signature = (gt, pred, iou=0.2, convention="trackeval", clear_iou=None, ap=true, details=false, threads=None, **options))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate<'py>(
    py: Python<'py>,
    gt: &Bound<'py, PyAny>,
    pred: &Bound<'py, PyAny>,
    iou: f64,
    convention: &str,
    clear_iou: Option<f64>,
    ap: bool,
    details: bool,
    threads: Option<usize>,
    options: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    if !(iou.is_finite() && iou > 0.0 && iou <= 1.0) {
        return Err(Failure::value(format!("iou {iou}: must be in (0, 1]")).into());
    }
    let convention = match convention.to_ascii_lowercase().replace('-', "_").as_str() {
        "trackeval" | "track_eval" | "paper" => "track_eval",
        "motmetrics" | "py_motmetrics" => "py_motmetrics",
        _ => {
            return Err(Failure::value(format!(
                "convention: {convention:?} is not one of \"trackeval\", \"motmetrics\", \"paper\""
            ))
            .into());
        }
    };
    let mut table = serde_json::Map::new();
    table.insert("iou_threshold".into(), iou.into());
    table.insert("clear_threshold".into(), clear_iou.unwrap_or(iou).into());
    table.insert("convention".into(), convention.into());
    for (key, value) in dict_items(options)? {
        let key = if key == "iou_arithmetic" {
            "iou".to_string()
        } else {
            key
        };
        let value: serde_json::Value = pythonize::depythonize(&value)
            .map_err(|e| Failure::config(format!("<python>: `{key}`: {e}")))?;
        table.insert(key, value);
    }
    let config: EvalConfig = serde_json::from_value(serde_json::Value::Object(table))
        .map_err(|e| Failure::config(format!("<python>: evaluation options: {e}")))?;
    let gt = label_source(gt, "gt")?;
    let pred = label_source(pred, "pred")?;
    let (report, ap_report) = compute(py, threads, move || {
        // Files are parsed here, without the GIL, both at once.
        let (gt, pred) = rayon::join(|| gt.read(), || pred.read());
        let ((gt, name), (pred, _)) = (gt?, pred?);
        let input = SequenceInput {
            name: &name,
            gt: &gt,
            pred: &pred,
        };
        let mut report = rocktrack_eval::evaluate_sequences(&[input], &config)
            .map_err(|e| Failure::value(format!("pred: {e}")))?;
        let ap_report = if ap {
            Some(
                rocktrack_eval::evaluate_detections(&gt, &pred, &ApParams::at_iou(iou))
                    .map_err(|e| Failure::value(format!("pred: {e}")))?,
            )
        } else {
            None
        };
        // Invariant: one input sequence gives one report.
        let mut seq = report.sequences.pop().expect("one sequence");
        let mut ap_report = ap_report;
        if !details {
            seq.paper.per_frame.clear();
            seq.clear.per_frame.clear();
            if let Some(a) = ap_report.as_mut() {
                for at in &mut a.per_iou {
                    at.curve.clear();
                }
            }
        }
        Ok(((seq, report.config), ap_report))
    })?;
    let (seq, config) = report;
    let out = pythonize::pythonize(py, &seq)?.cast_into::<PyDict>()?;
    out.set_item("config", pythonize::pythonize(py, &config)?)?;
    match ap_report {
        Some(a) => {
            let ap_dict = pythonize::pythonize(py, &a)?.cast_into::<PyDict>()?;
            ap_dict.set_item("params", pythonize::pythonize(py, &ApParams::at_iou(iou))?)?;
            out.set_item("ap", ap_dict)?;
        }
        None => out.set_item("ap", py.None())?,
    }
    if !details {
        for family in ["paper", "clear"] {
            if let Some(f) = out.get_item(family)? {
                let f = f.cast_into::<PyDict>()?;
                f.del_item("per_frame")?;
            }
        }
        if let Some(a) = out.get_item("ap")?
            && let Ok(a) = a.cast_into::<PyDict>()
            && let Some(list) = a.get_item("per_iou")?
        {
            for at in list.try_iter()? {
                at?.cast_into::<PyDict>()?.del_item("curve")?;
            }
        }
    }
    Ok(out)
}
