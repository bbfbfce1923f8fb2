//! Every label format rocktrack reads, named or recognised by content, as boxes per image —
//! and how two label sets (ground truth and predictions) are put on the same frames.
//!
//! | format | what it is | recognised by |
//! | --- | --- | --- |
//! | [`LabelFormat::Mot`] | MOTChallenge text ([`crate::read_mot`]) | a sequence folder with `gt/gt.txt`; any other text file |
//! | [`LabelFormat::Coco`] | a COCO dataset (`{"images": …}`, [`crate::read_coco`]) or COCO detection results (`[{"image_id": …}]`, [`crate::parse_coco_results`]) | a `.json` file holding one of them |
//! | [`LabelFormat::Yolo`] | YOLO label folder, one `.txt` per image ([`crate::read_yolo_dataset`]) | a folder with `images/` and `labels/` (`.txt`), or a folder of `.txt` files beside an `images/` folder |
//! | [`LabelFormat::Mask`] | instance masks, `<stem>.png` per image | a folder with `images/` and `labels/` or `masks/` of PNGs |
//! | [`LabelFormat::Jsonl`] | `rocktrack detect`'s JSON Lines | `.jsonl`/`.ndjson`, or text whose first character is `{` |
//! | [`LabelFormat::Json`] | `rocktrack detect`'s JSON document (an array of the JSON Lines objects) | a `.json` array of objects with `frame` |
//! | [`LabelFormat::Csv`] | `rocktrack detect`'s CSV (header row) | `.csv`, or text whose first line is a header naming `frame` |
//!
//! The rocktrack formats (JSON Lines, JSON, CSV) hold one box per row with `frame` (from 1),
//! `x`, `y`, `w`, `h` and optionally `file` (the image's file name), `id` (`-1` or absent:
//! untracked) and `conf` (default 1); other columns (`area`, `cx`, `cy`, Hu moments) are
//! ignored. Untracked boxes become one-box tracks as in [`crate::read_mot`].
//!
//! Images of the named formats (COCO datasets, YOLO, masks) are put in natural order of their
//! file names ([`crate::natural_cmp`]) and numbered from 1: the order in which `rocktrack
//! detect` numbers the frames of the image folder, so MOT text written by `detect` on that
//! folder lines up with them. Instance masks need connected components, which this crate does
//! not do: [`read_labels`] refuses them and the caller turns each mask into boxes (see
//! [`LabelSource::images`]).

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};

use crate::IoError;
use crate::coco::{CategoryFilter, parse_coco, parse_coco_results};
use crate::label_rows::{csv_rows, group_rows, json_row};
use crate::mot::{UNTRACKED_IDS_FROM, parse_mot};
use crate::sequence::natural_cmp;

/// The formats [`read_labels`] reads, as named in error messages.
pub const FORMATS_TRIED: &str = "MOT, COCO, YOLO, instance masks, JSON Lines, JSON, CSV";

/// A label format (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LabelFormat {
    /// MOTChallenge text.
    Mot,
    /// COCO dataset or COCO detection results JSON.
    Coco,
    /// YOLO label folder.
    Yolo,
    /// Instance-mask folder.
    Mask,
    /// rocktrack JSON Lines.
    Jsonl,
    /// rocktrack JSON document.
    Json,
    /// rocktrack CSV.
    Csv,
}

impl LabelFormat {
    /// The name used on the command line (`mot`, `coco`, `yolo`, `mask`, `jsonl`, `json`, `csv`).
    pub fn name(self) -> &'static str {
        match self {
            LabelFormat::Mot => "mot",
            LabelFormat::Coco => "coco",
            LabelFormat::Yolo => "yolo",
            LabelFormat::Mask => "mask",
            LabelFormat::Jsonl => "jsonl",
            LabelFormat::Json => "json",
            LabelFormat::Csv => "csv",
        }
    }
}

/// Where a label set is: its format and the resolved files.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LabelSource {
    /// The format.
    pub format: LabelFormat,
    /// The label file, or the label folder (YOLO, masks).
    pub labels: PathBuf,
    /// The image folder (YOLO, masks): the images give the order, the file names and (YOLO)
    /// the sizes.
    pub images: Option<PathBuf>,
}

/// The boxes of one image or frame, with how the file identifies it.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledImage {
    /// Its frame number: the file's (MOT, rocktrack formats), the position in natural order
    /// (COCO datasets, YOLO, masks), or the `image_id` (COCO results; `None` for id 0).
    pub frame: Option<FrameNumber>,
    /// Its image's file name, when the format carries one.
    pub file: Option<String>,
    /// Its COCO image id (COCO formats).
    pub image_id: Option<u64>,
    /// The boxes, in file order.
    pub boxes: Vec<LabelledBox>,
}

/// A label file or folder read by [`read_labels`].
#[derive(Debug, Clone, PartialEq)]
pub struct LabelSet {
    /// Where it came from.
    pub source: LabelSource,
    /// Its images, in order (see [`LabelledImage::frame`]).
    pub images: Vec<LabelledImage>,
}

/// Finds the format of `path` from its layout and content (see the module docs).
///
/// # Errors
/// [`IoError::UnknownFormat`] naming the path and the formats tried; [`IoError::Open`] when it
/// cannot be read.
pub fn detect_label_format(path: &Path) -> Result<LabelSource, IoError> {
    let unknown = |reason: String| IoError::UnknownFormat {
        path: path.to_path_buf(),
        reason,
    };
    let meta = std::fs::metadata(path).map_err(|source| IoError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    if meta.is_dir() {
        let gt = path.join("gt").join("gt.txt");
        if gt.is_file() {
            return Ok(source(LabelFormat::Mot, gt, None));
        }
        let images = path.join("images");
        if images.is_dir() {
            for name in ["labels", "masks"] {
                let labels = path.join(name);
                if labels.is_dir() {
                    return folder_source(&labels, images, &unknown);
                }
            }
        }
        if let Some(images) = sibling_images(path)
            && (has_files_with(path, "txt") || has_files_with(path, "png"))
        {
            return folder_source(path, images, &unknown);
        }
        if has_files_with(path, "txt") {
            return Err(unknown(format!(
                "a folder of .txt label files needs its images for their sizes: expected {} \
                 (or name the format)",
                path.with_file_name("images").display()
            )));
        }
        return Err(unknown(
            "a folder without gt/gt.txt, images/ + labels/, or label files beside images/".into(),
        ));
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("jsonl" | "ndjson") => return Ok(source(LabelFormat::Jsonl, path.into(), None)),
        Some("csv") => return Ok(source(LabelFormat::Csv, path.into(), None)),
        _ => {}
    }
    let text = read_text(path)?;
    let first = text.trim_start().chars().next();
    let format = match first {
        None => LabelFormat::Mot,
        Some('{') if ext.as_deref() == Some("json") => LabelFormat::Coco,
        Some('{') => LabelFormat::Jsonl,
        Some('[') => {
            // A COCO results array names `image_id`; rocktrack's JSON names `frame`.
            let head: String = text.chars().take(4096).collect();
            if head.contains("\"image_id\"") {
                LabelFormat::Coco
            } else {
                LabelFormat::Json
            }
        }
        Some(_) => {
            let line = text.lines().find(|l| !l.trim().is_empty()).unwrap_or("");
            if line
                .split(',')
                .any(|c| c.trim().trim_matches('"') == "frame")
            {
                LabelFormat::Csv
            } else if looks_like_yolo(line) {
                return Err(unknown(
                    "this looks like one YOLO label file: give the labels folder (beside its \
                     images/ folder) instead"
                        .into(),
                ));
            } else if !matches!(ext.as_deref(), None | Some("txt"))
                && let Err(e) = parse_mot(line, path)
            {
                // A `.txt` (or extension-less) file is MOT text, and its errors are the MOT
                // parser's; any other file must at least start as MOT text.
                return Err(unknown(format!(
                    "its first line is not MOT text either ({e})"
                )));
            } else {
                LabelFormat::Mot
            }
        }
    };
    Ok(source(format, path.into(), None))
}

fn source(format: LabelFormat, labels: PathBuf, images: Option<PathBuf>) -> LabelSource {
    LabelSource {
        format,
        labels,
        images,
    }
}

/// YOLO (`.txt`) or masks (`.png`) in `labels`, with `images`.
fn folder_source(
    labels: &Path,
    images: PathBuf,
    unknown: &dyn Fn(String) -> IoError,
) -> Result<LabelSource, IoError> {
    if has_files_with(labels, "txt") {
        Ok(source(LabelFormat::Yolo, labels.into(), Some(images)))
    } else if has_files_with(labels, "png") {
        Ok(source(LabelFormat::Mask, labels.into(), Some(images)))
    } else {
        Err(unknown(format!(
            "{} holds neither .txt (YOLO) nor .png (mask) label files",
            labels.display()
        )))
    }
}

/// The `images` folder of a label folder in the Ultralytics layout: `…/labels[/split]` ↔
/// `…/images[/split]`, or a sibling `images/`.
fn sibling_images(labels: &Path) -> Option<PathBuf> {
    let parts: Vec<_> = labels.components().collect();
    if let Some(pos) = parts.iter().rposition(|c| c.as_os_str() == "labels") {
        let mut p = PathBuf::new();
        for (i, c) in parts.iter().enumerate() {
            p.push(if i == pos {
                std::ffi::OsStr::new("images")
            } else {
                c.as_os_str()
            });
        }
        if p.is_dir() {
            return Some(p);
        }
    }
    let p = labels.with_file_name("images");
    (p.is_dir() && p != labels).then_some(p)
}

fn has_files_with(dir: &Path, ext: &str) -> bool {
    std::fs::read_dir(dir).is_ok_and(|rd| {
        rd.flatten().any(|e| {
            let p = e.path();
            !e.file_name().to_string_lossy().starts_with('.')
                && p.extension().is_some_and(|x| x.eq_ignore_ascii_case(ext))
                && p.is_file()
        })
    })
}

/// Whether a line reads as YOLO (`class` then normalised numbers, 5 or an odd count ≥ 7,
/// whitespace separated).
fn looks_like_yolo(line: &str) -> bool {
    let t: Vec<&str> = line.split_whitespace().collect();
    (t.len() == 5 || (t.len() >= 7 && t.len() % 2 == 1))
        && !line.contains(',')
        && t[0].parse::<u32>().is_ok()
        && t[1..]
            .iter()
            .all(|v| v.parse::<f64>().is_ok_and(|v| (0.0..=1.0).contains(&v)))
}

fn read_text(path: &Path) -> Result<String, IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    String::from_utf8(bytes).map_err(|_| IoError::UnknownFormat {
        path: path.to_path_buf(),
        reason: "it is not UTF-8 text".into(),
    })
}

/// Reads a label set: `format` names it, else [`detect_label_format`] finds it. With a
/// named format, a folder is resolved as detection would (`gt/gt.txt`, `images/` +
/// `labels/`, a label folder beside `images/`).
///
/// # Errors
/// The errors of [`detect_label_format`] and of the format's parser, naming the file and
/// line; [`IoError::UnknownFormat`] for [`LabelFormat::Mask`] (see the module docs).
pub fn read_labels(path: &Path, format: Option<LabelFormat>) -> Result<LabelSet, IoError> {
    let src = match format {
        None => detect_label_format(path)?,
        Some(f) => named_source(path, f)?,
    };
    read_source(&src)
}

/// The [`LabelSource`] of `path` read as `format`.
///
/// # Errors
/// [`IoError::UnknownFormat`] when a folder format has no image folder, or a file format is
/// given a folder.
pub fn named_source(path: &Path, format: LabelFormat) -> Result<LabelSource, IoError> {
    let unknown = |reason: String| IoError::UnknownFormat {
        path: path.to_path_buf(),
        reason,
    };
    match format {
        LabelFormat::Yolo | LabelFormat::Mask => {
            if !path.is_dir() {
                return Err(unknown(format!(
                    "{} labels are a folder (one file per image)",
                    format.name()
                )));
            }
            let images = path.join("images");
            let (labels, images) = if images.is_dir() {
                let sub = if format == LabelFormat::Mask && path.join("masks").is_dir() {
                    "masks"
                } else {
                    "labels"
                };
                (path.join(sub), images)
            } else {
                let images = sibling_images(path).ok_or_else(|| {
                    unknown(format!(
                        "no image folder for these {} labels: expected {} or {}",
                        format.name(),
                        path.join("images").display(),
                        path.with_file_name("images").display()
                    ))
                })?;
                (path.to_path_buf(), images)
            };
            Ok(source(format, labels, Some(images)))
        }
        LabelFormat::Mot if path.is_dir() => {
            let gt = path.join("gt").join("gt.txt");
            if gt.is_file() {
                Ok(source(format, gt, None))
            } else {
                Err(unknown("a MOT folder needs gt/gt.txt".into()))
            }
        }
        _ if path.is_dir() => Err(unknown(format!(
            "{} labels are one file, not a folder",
            format.name()
        ))),
        _ => Ok(source(format, path.to_path_buf(), None)),
    }
}

/// Reads a resolved [`LabelSource`].
///
/// # Errors
/// As [`read_labels`].
pub fn read_source(src: &LabelSource) -> Result<LabelSet, IoError> {
    let path = src.labels.as_path();
    let images = match src.format {
        LabelFormat::Yolo => {
            let Some(images) = &src.images else {
                return Err(IoError::UnknownFormat {
                    path: path.to_path_buf(),
                    reason: "YOLO labels need their image folder".into(),
                });
            };
            let data = crate::yolo::read_yolo_dataset(images, path)?;
            let mut next = 1;
            data.into_iter()
                .enumerate()
                .map(|(i, img)| LabelledImage {
                    frame: Some(FrameNumber::from_index(i)),
                    file: img
                        .image
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned()),
                    image_id: None,
                    boxes: img
                        .boxes
                        .iter()
                        .map(|b| gt_box(b.bbox, &mut next))
                        .collect(),
                })
                .collect()
        }
        LabelFormat::Mask => return Err(mask_refusal(path)),
        format => parse_labels(&read_text(path)?, path, format)?,
    };
    Ok(LabelSet {
        source: src.clone(),
        images,
    })
}

/// Parses the text of a one-file label format (MOT, COCO, JSON Lines, JSON, CSV); `source`
/// names the file in errors. Images come in the order [`LabelSet::images`] documents.
///
/// # Errors
/// The format parser's [`IoError::Parse`] (file, line, field); [`IoError::UnknownFormat`]
/// for the folder formats (YOLO, masks), which need their images.
pub fn parse_labels(
    text: &str,
    source: &Path,
    format: LabelFormat,
) -> Result<Vec<LabelledImage>, IoError> {
    let path = source;
    Ok(match format {
        LabelFormat::Mot => parse_mot(text, path)?
            .into_iter()
            .map(|f| LabelledImage {
                frame: Some(f.frame),
                file: None,
                image_id: None,
                boxes: f.boxes,
            })
            .collect(),
        LabelFormat::Coco => parse_coco_any(text, path)?,
        LabelFormat::Mask => return Err(mask_refusal(path)),
        LabelFormat::Yolo => {
            return Err(IoError::UnknownFormat {
                path: path.to_path_buf(),
                reason: "YOLO labels are a folder, read with its images (read_labels)".into(),
            });
        }
        LabelFormat::Jsonl => {
            let mut rows = Vec::new();
            for (i, line) in text.lines().enumerate() {
                if line.trim().is_empty() {
                    continue;
                }
                let v: serde_json::Value = serde_json::from_str(line).map_err(|e| {
                    IoError::parse(path, i + 1, format!("column {}", e.column()), e.to_string())
                })?;
                rows.push(json_row(&v, path, i + 1, "line")?);
            }
            group_rows(rows, path)?
        }
        LabelFormat::Json => {
            let v: serde_json::Value = serde_json::from_str(text).map_err(|e| {
                IoError::parse(
                    path,
                    e.line(),
                    format!("column {}", e.column()),
                    e.to_string(),
                )
            })?;
            let serde_json::Value::Array(items) = v else {
                return Err(IoError::parse(
                    path,
                    0,
                    "document",
                    "expected an array of detection objects",
                ));
            };
            let mut rows = Vec::with_capacity(items.len());
            for (i, item) in items.iter().enumerate() {
                rows.push(json_row(item, path, 0, &format!("[{i}]"))?);
            }
            group_rows(rows, path)?
        }
        LabelFormat::Csv => group_rows(csv_rows(text, path)?, path)?,
    })
}

/// Instance masks are not read here (see the module docs).
fn mask_refusal(path: &Path) -> IoError {
    IoError::UnknownFormat {
        path: path.to_path_buf(),
        reason: "instance masks are turned into boxes by the caller (connected components); \
                 rocktrack-io reads only the mask images"
            .into(),
    }
}

/// A ground-truth box with the next unique id.
fn gt_box(bbox: BBox, next: &mut u64) -> LabelledBox {
    let id = TrackId(*next);
    *next += 1;
    LabelledBox {
        id,
        bbox,
        confidence: 1.0,
    }
}

/// A COCO dataset (images in natural order of `file_name`) or a COCO results array (images
/// by `image_id`).
fn parse_coco_any(text: &str, path: &Path) -> Result<Vec<LabelledImage>, IoError> {
    if text.trim_start().starts_with('[') {
        let results = parse_coco_results(text, path)?;
        let mut by_id: BTreeMap<u64, Vec<LabelledBox>> = BTreeMap::new();
        let mut untracked = UNTRACKED_IDS_FROM;
        for r in results {
            let id = match r.track_id {
                Some(t) if t < UNTRACKED_IDS_FROM => TrackId(t),
                _ => {
                    untracked += 1;
                    TrackId(untracked - 1)
                }
            };
            by_id.entry(r.image_id).or_default().push(LabelledBox {
                id,
                bbox: r.bbox,
                confidence: r.score,
            });
        }
        return Ok(by_id
            .into_iter()
            .map(|(id, boxes)| LabelledImage {
                frame: u32::try_from(id)
                    .ok()
                    .and_then(|f| FrameNumber::new(f).ok()),
                file: None,
                image_id: Some(id),
                boxes,
            })
            .collect());
    }
    let data = parse_coco(text, path, &CategoryFilter::All)?;
    let mut images = data.images;
    images.sort_by(|a, b| natural_cmp(&a.file_name, &b.file_name));
    let mut next = 1;
    Ok(images
        .into_iter()
        .enumerate()
        .map(|(i, img)| LabelledImage {
            frame: Some(FrameNumber::from_index(i)),
            boxes: img
                .boxes
                .iter()
                .map(|b| {
                    let mut lb = gt_box(b.bbox, &mut next);
                    lb.confidence = b.score.unwrap_or(1.0);
                    lb
                })
                .collect(),
            file: Some(img.file_name),
            image_id: Some(img.id),
        })
        .collect())
}

/// Looks image names up: exactly, then by last path component, then by stem (each only
/// when unique), so `img/a.png`, `a.png` and `a.jpg` ↔ `a.png` all match.
pub struct NameIndex {
    exact: HashMap<String, usize>,
    base: HashMap<String, Option<usize>>,
    stem: HashMap<String, Option<usize>>,
}

fn base_of(name: &str) -> &str {
    name.rsplit(['/', '\\']).next().unwrap_or(name)
}

fn stem_of(name: &str) -> &str {
    let b = base_of(name);
    b.rfind('.').filter(|&i| i > 0).map_or(b, |i| &b[..i])
}

impl NameIndex {
    /// An index of `names` (position = value).
    pub fn new<'a>(names: impl IntoIterator<Item = &'a str>) -> Self {
        let mut idx = NameIndex {
            exact: HashMap::new(),
            base: HashMap::new(),
            stem: HashMap::new(),
        };
        for (i, n) in names.into_iter().enumerate() {
            idx.exact.entry(n.to_string()).or_insert(i);
            for (map, key) in [(&mut idx.base, base_of(n)), (&mut idx.stem, stem_of(n))] {
                map.entry(key.to_string())
                    .and_modify(|v| *v = None)
                    .or_insert(Some(i));
            }
        }
        idx
    }

    /// The position of `name`, if it matches one name.
    pub fn get(&self, name: &str) -> Option<usize> {
        self.exact
            .get(name)
            .copied()
            .or_else(|| self.base.get(base_of(name)).copied().flatten())
            .or_else(|| self.stem.get(stem_of(name)).copied().flatten())
    }
}

impl LabelSet {
    /// Whether every image carries a file name (and there is at least one).
    pub fn named(&self) -> bool {
        !self.images.is_empty() && self.images.iter().all(|i| i.file.is_some())
    }

    /// Gives COCO results (image ids, no file names) the file names of `reference`'s images
    /// with the same ids, when `reference` has both.
    ///
    /// # Errors
    /// [`IoError::Parse`] for an `image_id` that `reference` does not have.
    pub fn name_from(&mut self, reference: &LabelSet) -> Result<(), IoError> {
        let ids: HashMap<u64, &str> = reference
            .images
            .iter()
            .filter_map(|i| Some((i.image_id?, i.file.as_deref()?)))
            .collect();
        if ids.is_empty()
            || self
                .images
                .iter()
                .any(|i| i.file.is_some() || i.image_id.is_none())
        {
            return Ok(());
        }
        for img in &mut self.images {
            let Some(id) = img.image_id else { continue };
            let file = ids.get(&id).ok_or_else(|| {
                IoError::parse(
                    &self.source.labels,
                    0,
                    "image_id",
                    format!(
                        "image id {id} is not an image of {}",
                        reference.source.labels.display()
                    ),
                )
            })?;
            img.file = Some((*file).to_string());
        }
        Ok(())
    }

    /// The boxes per frame number, frames ascending (images without a frame number — COCO
    /// results with `image_id` 0 — are an error).
    ///
    /// # Errors
    /// [`IoError::Parse`] for an image without a frame number.
    pub fn frames(&self) -> Result<Vec<FrameLabels>, IoError> {
        let mut out: BTreeMap<FrameNumber, Vec<LabelledBox>> = BTreeMap::new();
        for img in &self.images {
            let frame = img.frame.ok_or_else(|| {
                IoError::parse(
                    &self.source.labels,
                    0,
                    "image_id",
                    format!(
                        "image id {} is not a frame number (>= 1); give the COCO ground truth \
                         it refers to",
                        img.image_id.unwrap_or(0)
                    ),
                )
            })?;
            out.entry(frame)
                .or_default()
                .extend(img.boxes.iter().copied());
        }
        Ok(out
            .into_iter()
            .map(|(frame, boxes)| FrameLabels { frame, boxes })
            .collect())
    }

    /// The boxes of these labels on the frames whose image names are `names` (frame `k + 1`
    /// is `names[k]`): by file name when the labels name their images, else by frame number.
    ///
    /// # Errors
    /// [`IoError::Parse`] for a labelled image not among `names`, and the errors of
    /// [`LabelSet::frames`].
    pub fn on_frames<'a>(
        &self,
        names: impl IntoIterator<Item = &'a str>,
    ) -> Result<Vec<FrameLabels>, IoError> {
        if !self.named() {
            return self.frames();
        }
        let index = NameIndex::new(names);
        let mut out: BTreeMap<FrameNumber, Vec<LabelledBox>> = BTreeMap::new();
        for img in &self.images {
            let file = img.file.as_deref().unwrap_or_default();
            let k = index.get(file).ok_or_else(|| {
                IoError::parse(
                    &self.source.labels,
                    0,
                    "file",
                    format!("{file:?} is not one of the images these labels are compared with"),
                )
            })?;
            out.entry(FrameNumber::from_index(k))
                .or_default()
                .extend(img.boxes.iter().copied());
        }
        Ok(out
            .into_iter()
            .map(|(frame, boxes)| FrameLabels { frame, boxes })
            .collect())
    }
}

/// Ground truth and predictions on the same frames: predictions that name their images
/// (directly, or through COCO image ids of a COCO ground truth) go to the ground-truth image
/// of that name when the ground truth names its images; otherwise both use frame numbers.
///
/// # Errors
/// The errors of [`LabelSet::name_from`], [`LabelSet::on_frames`] and [`LabelSet::frames`].
pub fn align_labels(
    gt: &LabelSet,
    pred: &LabelSet,
) -> Result<(Vec<FrameLabels>, Vec<FrameLabels>), IoError> {
    let mut pred = pred.clone();
    pred.name_from(gt)?;
    let gt_frames = gt.frames()?;
    let pred_frames = if gt.named() && pred.named() {
        // Invariant: a named set's images are numbered by position (see `frame`).
        pred.on_frames(
            gt.images
                .iter()
                .map(|i| i.file.as_deref().unwrap_or_default()),
        )?
    } else {
        pred.frames()?
    };
    Ok((gt_frames, pred_frames))
}
