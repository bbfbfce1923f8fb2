//! COCO object-detection JSON (`instances_*.json`): `images`, `annotations` with
//! `bbox = [x, y, width, height]` in pixels (top-left corner, the half-open convention of
//! [`rocktrack_core::BBox`]), and `categories`. Segmentations, `info` and `licenses` are
//! ignored on reading and not written.
//!
//! Detection *results* (what pycocotools' `COCO.loadRes` reads and `rocktrack detect --format
//! coco` writes) are a JSON array of `{"image_id", "category_id", "bbox", "score"}` objects:
//! [`parse_coco_results`], [`coco_results_to_string`].

use std::collections::BTreeMap;
use std::path::Path;

use rocktrack_core::BBox;
use serde::{Deserialize, Serialize};

use crate::IoError;
use crate::atomic::write_atomic;

/// Which annotations [`read_coco`] keeps.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum CategoryFilter {
    /// Every annotation.
    #[default]
    All,
    /// Annotations whose `category_id` is listed.
    Ids(Vec<u64>),
    /// Annotations whose category `name` is listed.
    Names(Vec<String>),
}

/// A COCO category.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct CocoCategory {
    /// `id`.
    pub id: u64,
    /// `name`.
    pub name: String,
}

/// One annotation box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CocoBox {
    /// `bbox` in pixels.
    pub bbox: BBox,
    /// `category_id`.
    pub category_id: u64,
    /// `score`, present in detection results.
    pub score: Option<f64>,
}

/// One image with its boxes.
#[derive(Debug, Clone, PartialEq)]
pub struct CocoImage {
    /// `id`, unique in the file (what detection results' `image_id` refers to).
    pub id: u64,
    /// `file_name`, relative to the dataset's image folder.
    pub file_name: String,
    /// `width` in pixels.
    pub width: usize,
    /// `height` in pixels.
    pub height: usize,
    /// Its annotations that pass the filter, in file order.
    pub boxes: Vec<CocoBox>,
}

/// A COCO file: images in file order, each with its boxes, and the kept categories.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CocoDataset {
    /// Images in the order of the `images` array (images without boxes included).
    pub images: Vec<CocoImage>,
    /// Categories that pass the filter, in file order.
    pub categories: Vec<CocoCategory>,
}

impl CocoDataset {
    /// The first image whose `file_name` is `file_name`.
    pub fn image(&self, file_name: &str) -> Option<&CocoImage> {
        self.images.iter().find(|i| i.file_name == file_name)
    }
}

/// Reads a COCO JSON file, keeping the annotations that pass `filter`.
///
/// # Errors
/// [`IoError::Open`] when unreadable, and the errors of [`parse_coco`].
pub fn read_coco(path: &Path, filter: &CategoryFilter) -> Result<CocoDataset, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    parse_coco(&text, path, filter)
}

/// Parses COCO JSON; `source` names the file in errors. See [`read_coco`].
///
/// # Errors
/// [`IoError::Parse`]: malformed JSON or a missing/mistyped key (with the JSON line and
/// column); and, with line 0 and the offending key path, a duplicate image id, an annotation
/// whose `image_id` or `category_id` is unknown, a `bbox` that is not four finite numbers with
/// non-negative size, or a filter naming a category the file does not have.
pub fn parse_coco(
    text: &str,
    source: &Path,
    filter: &CategoryFilter,
) -> Result<CocoDataset, IoError> {
    let raw: RawCoco = serde_json::from_str(text).map_err(|e| json_error(&e, source))?;
    let semantic = |field: String, message: String| IoError::parse(source, 0, field, message);

    let names: BTreeMap<u64, &str> = raw
        .categories
        .iter()
        .map(|c| (c.id, c.name.as_str()))
        .collect();
    let keep_ids: Option<Vec<u64>> = match filter {
        CategoryFilter::All => None,
        CategoryFilter::Ids(ids) => {
            if let Some(id) = ids.iter().find(|id| !names.contains_key(id)) {
                return Err(semantic(
                    "categories".into(),
                    format!("filter asks for category id {id}, which the file does not define"),
                ));
            }
            Some(ids.clone())
        }
        CategoryFilter::Names(wanted) => {
            let mut ids = Vec::new();
            for name in wanted {
                let found: Vec<u64> = raw
                    .categories
                    .iter()
                    .filter(|c| &c.name == name)
                    .map(|c| c.id)
                    .collect();
                if found.is_empty() {
                    return Err(semantic(
                        "categories".into(),
                        format!(
                            "filter asks for category {name:?}, which the file does not define"
                        ),
                    ));
                }
                ids.extend(found);
            }
            Some(ids)
        }
    };
    let kept = |id: u64| keep_ids.as_ref().is_none_or(|ids| ids.contains(&id));

    let mut image_idx: BTreeMap<u64, usize> = BTreeMap::new();
    let mut images = Vec::with_capacity(raw.images.len());
    for (i, img) in raw.images.into_iter().enumerate() {
        if image_idx.insert(img.id, i).is_some() {
            return Err(semantic(
                format!("images[{i}].id"),
                format!("image id {} appears twice", img.id),
            ));
        }
        images.push(CocoImage {
            id: img.id,
            file_name: img.file_name,
            width: img.width,
            height: img.height,
            boxes: Vec::new(),
        });
    }
    for (i, ann) in raw.annotations.into_iter().enumerate() {
        let Some(&idx) = image_idx.get(&ann.image_id) else {
            return Err(semantic(
                format!("annotations[{i}].image_id"),
                format!("no image has id {}", ann.image_id),
            ));
        };
        if !names.contains_key(&ann.category_id) && !raw.categories.is_empty() {
            return Err(semantic(
                format!("annotations[{i}].category_id"),
                format!("no category has id {}", ann.category_id),
            ));
        }
        if !kept(ann.category_id) {
            continue;
        }
        let bbox = match ann.bbox.as_slice() {
            &[x, y, w, h] => BBox::new(x, y, w, h)
                .map_err(|e| semantic(format!("annotations[{i}].bbox"), e.to_string()))?,
            other => {
                return Err(semantic(
                    format!("annotations[{i}].bbox"),
                    format!(
                        "expected [x, y, width, height], found {} numbers",
                        other.len()
                    ),
                ));
            }
        };
        if let Some(s) = ann.score
            && !s.is_finite()
        {
            return Err(semantic(
                format!("annotations[{i}].score"),
                "score must be finite".into(),
            ));
        }
        images[idx].boxes.push(CocoBox {
            bbox,
            category_id: ann.category_id,
            score: ann.score,
        });
    }
    let categories = raw.categories.into_iter().filter(|c| kept(c.id)).collect();
    Ok(CocoDataset { images, categories })
}

/// The JSON [`write_coco`] writes: the images' ids, annotation ids `1..` in order, `area =
/// width · height`, `iscrowd = 0`, `score` only where present. Floats are written in shortest
/// round-trip form, so reading gives back the same boxes exactly.
pub fn coco_to_string(data: &CocoDataset) -> String {
    let mut annotations = Vec::new();
    let images = data
        .images
        .iter()
        .map(|img| {
            for b in &img.boxes {
                annotations.push(RawAnnotationOut {
                    id: annotations.len() as u64 + 1,
                    image_id: img.id,
                    category_id: b.category_id,
                    bbox: [b.bbox.x, b.bbox.y, b.bbox.width, b.bbox.height],
                    area: b.bbox.area(),
                    iscrowd: 0,
                    score: b.score,
                });
            }
            RawImage {
                id: img.id,
                file_name: img.file_name.clone(),
                width: img.width,
                height: img.height,
            }
        })
        .collect();
    let out = RawCocoOut {
        images,
        annotations,
        categories: data.categories.clone(),
    };
    // Invariant: these plain structs of finite numbers and strings always serialise.
    let mut s = serde_json::to_string_pretty(&out).expect("plain structs serialise");
    s.push('\n');
    s
}

/// Writes a COCO JSON file (see [`coco_to_string`]), atomically.
///
/// # Errors
/// [`IoError::Write`] when writing fails.
pub fn write_coco(path: &Path, data: &CocoDataset) -> Result<(), IoError> {
    write_atomic(path, coco_to_string(data).as_bytes())
}

/// One detection of a COCO results file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CocoResult {
    /// `image_id`: the `id` of an image of the ground-truth file.
    pub image_id: u64,
    /// `category_id`.
    pub category_id: u64,
    /// `bbox = [x, y, width, height]` in pixels.
    #[serde(with = "bbox_array")]
    pub bbox: BBox,
    /// `score` (COCOeval ranks detections by it); 1 when a file leaves it out.
    #[serde(default = "one")]
    pub score: f64,
    /// `track_id`: rocktrack's addition for tracked boxes (`rocktrack track`); COCO tools
    /// ignore it. Absent for untracked detections.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub track_id: Option<u64>,
}

fn one() -> f64 {
    1.0
}

mod bbox_array {
    use rocktrack_core::BBox;
    use serde::{Deserialize, Deserializer, Serializer, de::Error as _};

    pub fn serialize<S: Serializer>(b: &BBox, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq([b.x, b.y, b.width, b.height])
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<BBox, D::Error> {
        let v = Vec::<f64>::deserialize(d)?;
        match v.as_slice() {
            &[x, y, w, h] => BBox::new(x, y, w, h).map_err(D::Error::custom),
            other => Err(D::Error::custom(format!(
                "bbox: expected [x, y, width, height], found {} numbers",
                other.len()
            ))),
        }
    }
}

/// Parses a COCO results file (a JSON array of detections; see the module docs); `source`
/// names the file in errors.
///
/// # Errors
/// [`IoError::Parse`] with the JSON line and column for malformed JSON, a missing or unknown
/// key, a `bbox` that is not four finite numbers with non-negative size; with line 0 and the
/// key path for a non-finite `score`.
pub fn parse_coco_results(text: &str, source: &Path) -> Result<Vec<CocoResult>, IoError> {
    let results: Vec<CocoResult> =
        serde_json::from_str(text).map_err(|e| json_error(&e, source))?;
    if let Some(i) = results.iter().position(|r| !r.score.is_finite()) {
        return Err(IoError::parse(
            source,
            0,
            format!("[{i}].score"),
            "score must be finite",
        ));
    }
    Ok(results)
}

/// The JSON of a COCO results file: an array with one detection object per line, floats in
/// shortest round-trip form (so [`parse_coco_results`] gives back the same values).
pub fn coco_results_to_string(results: &[CocoResult]) -> String {
    let mut s = String::from("[");
    for (i, r) in results.iter().enumerate() {
        s.push_str(if i == 0 { "\n" } else { ",\n" });
        // Invariant: a struct of finite numbers always serialises.
        s.push_str(&serde_json::to_string(r).expect("plain struct serialises"));
    }
    s.push_str("\n]\n");
    s
}

/// An [`IoError::Parse`] for a serde_json error, at its line and column.
fn json_error(e: &serde_json::Error, source: &Path) -> IoError {
    let msg = e.to_string();
    let msg = msg
        .rfind(" at line ")
        .map_or(msg.as_str(), |i| &msg[..i])
        .to_owned();
    IoError::parse(source, e.line(), format!("column {}", e.column()), msg)
}

#[derive(Deserialize)]
struct RawCoco {
    images: Vec<RawImage>,
    #[serde(default)]
    annotations: Vec<RawAnnotation>,
    #[serde(default)]
    categories: Vec<CocoCategory>,
}

#[derive(Serialize, Deserialize)]
struct RawImage {
    id: u64,
    file_name: String,
    width: usize,
    height: usize,
}

#[derive(Deserialize)]
struct RawAnnotation {
    image_id: u64,
    category_id: u64,
    bbox: Vec<f64>,
    #[serde(default)]
    score: Option<f64>,
}

#[derive(Serialize)]
struct RawCocoOut {
    images: Vec<RawImage>,
    annotations: Vec<RawAnnotationOut>,
    categories: Vec<CocoCategory>,
}

#[derive(Serialize)]
struct RawAnnotationOut {
    id: u64,
    image_id: u64,
    category_id: u64,
    bbox: [f64; 4],
    area: f64,
    iscrowd: u8,
    #[serde(skip_serializing_if = "Option::is_none")]
    score: Option<f64>,
}
