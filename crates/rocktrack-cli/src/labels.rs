//! Reading ground truth and predictions in any label format (`eval`, `render`): named with
//! `--gt-format`/`--pred-format` or recognised by content ([`rocktrack_io::detect_label_format`]),
//! instance masks turned into boxes, and both sides put on the same frames
//! ([`rocktrack_io::align_labels`]).

use std::path::{Path, PathBuf};

use clap::ValueEnum;
use rocktrack_core::{FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_io::{LabelFormat, LabelSet, LabelSource, LabelledImage};

use crate::Failure;

/// `--gt-format` / `--pred-format` values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum LabelFormatArg {
    /// MOTChallenge text (a file, or a sequence folder with gt/gt.txt).
    Mot,
    /// COCO dataset JSON or COCO detection results.
    Coco,
    /// YOLO label folder (`images/` + `labels/`, or labels beside `images/`).
    Yolo,
    /// Instance-mask folder (`<stem>.png` per image, beside `images/`).
    Mask,
    /// rocktrack JSON Lines.
    Jsonl,
    /// rocktrack JSON document.
    Json,
    /// rocktrack CSV.
    Csv,
}

impl From<LabelFormatArg> for LabelFormat {
    fn from(a: LabelFormatArg) -> Self {
        match a {
            LabelFormatArg::Mot => LabelFormat::Mot,
            LabelFormatArg::Coco => LabelFormat::Coco,
            LabelFormatArg::Yolo => LabelFormat::Yolo,
            LabelFormatArg::Mask => LabelFormat::Mask,
            LabelFormatArg::Jsonl => LabelFormat::Jsonl,
            LabelFormatArg::Json => LabelFormat::Json,
            LabelFormatArg::Csv => LabelFormat::Csv,
        }
    }
}

/// Where the labels at `path` are (named format or recognised).
pub(crate) fn source_of(
    path: &Path,
    format: Option<LabelFormatArg>,
) -> Result<LabelSource, Failure> {
    if !path.exists() {
        return Err(Failure::input(format!(
            "{}: no such file or directory",
            path.display()
        )));
    }
    Ok(match format {
        Some(f) => rocktrack_io::named_source(path, f.into())?,
        None => rocktrack_io::detect_label_format(path)?,
    })
}

/// Reads a label set in any format, instance masks included.
pub(crate) fn read_set(src: &LabelSource) -> Result<LabelSet, Failure> {
    if src.format != LabelFormat::Mask {
        return Ok(rocktrack_io::read_source(src)?);
    }
    let images_dir = src.images.clone().unwrap_or_else(|| src.labels.clone());
    let mut next = 1u64;
    let mut images = Vec::new();
    for (i, image) in rocktrack_io::list_frames(&images_dir)?.iter().enumerate() {
        let mut name = image.file_stem().unwrap_or_default().to_os_string();
        name.push(".png");
        let mask = src.labels.join(name);
        if !mask.is_file() {
            return Err(Failure::input(format!(
                "{}: no instance mask for {} (expected {})",
                src.labels.display(),
                image.display(),
                mask.display()
            )));
        }
        let ids = rocktrack_io::read_label_mask(&mask)?;
        let boxes = rocktrack_pipeline::instance_boxes(&ids)
            .into_iter()
            .map(|b| {
                next += 1;
                LabelledBox {
                    id: TrackId(next - 1),
                    ..b
                }
            })
            .collect();
        images.push(LabelledImage {
            frame: Some(FrameNumber::from_index(i)),
            file: image.file_name().map(|n| n.to_string_lossy().into_owned()),
            image_id: None,
            boxes,
        });
    }
    Ok(LabelSet {
        source: src.clone(),
        images,
    })
}

/// Whether `eval` takes the MOTChallenge route (a MOT file, a sequence folder, a folder of
/// sequence folders, `<sequence>.txt` prediction folders) for this ground truth.
pub(crate) fn is_mot_gt(gt: &Path, format: Option<LabelFormatArg>) -> bool {
    match format {
        Some(f) => f == LabelFormatArg::Mot,
        None if gt.is_dir() => {
            gt.join("gt/gt.txt").is_file()
                || std::fs::read_dir(gt)
                    .is_ok_and(|rd| rd.flatten().any(|e| e.path().join("gt/gt.txt").is_file()))
        }
        None => rocktrack_io::detect_label_format(gt).is_ok_and(|s| s.format == LabelFormat::Mot),
    }
}

/// A sequence's name, ground truth and predictions.
pub(crate) type NamedPair = (String, Vec<FrameLabels>, Vec<FrameLabels>);

/// `(name, gt, pred)` per sequence for `eval`.
pub(crate) fn eval_inputs(
    gt: &Path,
    pred: &Path,
    gt_format: Option<LabelFormatArg>,
    pred_format: Option<LabelFormatArg>,
) -> Result<Vec<NamedPair>, Failure> {
    if is_mot_gt(gt, gt_format) {
        let mut out = Vec::new();
        for (name, gt_file, pred_file) in crate::evaluate::sequence_pairs(gt, pred)? {
            let name = if gt.is_file() {
                sequence_of_gt_file(gt).unwrap_or(name)
            } else {
                name
            };
            let gt_set = rocktrack_io::read_labels(&gt_file, Some(LabelFormat::Mot))?;
            let pred_set = read_set(&source_of(&pred_file, pred_format)?)?;
            let (g, p) = rocktrack_io::align_labels(&gt_set, &pred_set)?;
            out.push((name, g, p));
        }
        return Ok(out);
    }
    let gt_set = read_set(&source_of(gt, gt_format)?)?;
    let pred_set = read_set(&source_of(pred, pred_format)?)?;
    let (g, p) = rocktrack_io::align_labels(&gt_set, &pred_set)?;
    let name = if gt.is_dir() {
        gt.file_name()
    } else {
        gt.file_stem()
    }
    .map_or("sequence".to_string(), |s| s.to_string_lossy().into_owned());
    Ok(vec![(name, g, p)])
}

/// The sequence of a MOTChallenge ground-truth file `<sequence>/gt/gt.txt`: a report row
/// named after the sequence rather than `gt`.
fn sequence_of_gt_file(gt: &Path) -> Option<String> {
    let abs = std::path::absolute(gt).ok()?;
    let dir = abs.parent()?;
    (abs.file_name()? == "gt.txt" && dir.file_name()? == "gt")
        .then(|| {
            dir.parent()?
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
        })
        .flatten()
}

/// Every file `eval` reads (an output must be none of them).
pub(crate) fn eval_input_files(
    gt: &Path,
    pred: &Path,
    gt_format: Option<LabelFormatArg>,
) -> Result<Vec<PathBuf>, Failure> {
    let mut files = vec![gt.to_path_buf(), pred.to_path_buf()];
    if is_mot_gt(gt, gt_format) {
        for (_, g, p) in crate::evaluate::sequence_pairs(gt, pred)? {
            files.push(g);
            files.push(p);
        }
    }
    Ok(files)
}

/// `render`'s predictions and ground truth on the input's frames (`names[k]` is frame `k+1`):
/// by file name where the labels name their images (COCO results through the COCO ground
/// truth's image ids), else by frame number.
pub(crate) fn for_render(
    pred: &Path,
    pred_format: Option<LabelFormatArg>,
    gt: Option<&Path>,
    gt_format: Option<LabelFormatArg>,
    names: &[String],
) -> Result<(Vec<FrameLabels>, Vec<FrameLabels>), Failure> {
    let mut pred_set = read_set(&source_of(pred, pred_format)?)?;
    let gt_set = match gt {
        Some(g) => Some(read_set(&source_of(g, gt_format)?)?),
        None => None,
    };
    if let Some(g) = &gt_set {
        pred_set.name_from(g)?;
    }
    let on = |s: &LabelSet| s.on_frames(names.iter().map(String::as_str));
    let pred_frames = on(&pred_set)?;
    let gt_frames = match &gt_set {
        Some(g) => on(g)?,
        None => Vec::new(),
    };
    Ok((pred_frames, gt_frames))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gt_file_is_named_after_its_sequence() {
        let dir = std::env::temp_dir().join(format!("rt-labels-{}", std::process::id()));
        let seq = dir.join("lab30").join("gt");
        std::fs::create_dir_all(&seq).unwrap();
        std::fs::write(seq.join("gt.txt"), "").unwrap();
        std::fs::write(dir.join("gt.txt"), "").unwrap();
        assert_eq!(
            sequence_of_gt_file(&seq.join("gt.txt")).as_deref(),
            Some("lab30")
        );
        // A gt.txt not in a gt/ folder keeps its stem (the caller's name).
        assert_eq!(sequence_of_gt_file(&dir.join("gt.txt")), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
