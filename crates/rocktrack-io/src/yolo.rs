//! YOLO label files (Ultralytics / Roboflow exports): one text file per image with one object
//! per line, coordinates normalised to `[0, 1]` by the image width and height.
//!
//! * box line: `class cx cy w h` (box centre and size);
//! * polygon line (YOLO-seg): `class x1 y1 x2 y2 … xn yn`, `n ≥ 3`, implicitly closed. A
//!   polygon becomes its bounding box: vertices are scaled to pixels, clamped to the image, and
//!   the box spans `min..max` of their coordinates (the conversion of the Roboflow dataset's
//!   `boxes.csv`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rocktrack_core::BBox;

use crate::IoError;
use crate::atomic::write_atomic;
use crate::codec::read_image_dim;
use crate::sequence::list_frames;

/// Tolerance for normalised coordinates slightly outside `[0, 1]` (float noise in exports).
const NORMALISED_SLACK: f64 = 1e-3;

/// How a YOLO line described its object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum YoloShape {
    /// `class cx cy w h`.
    Box,
    /// `class x1 y1 … xn yn`, converted to its bounding box.
    Polygon,
}

/// One object of a YOLO label file, in pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct YoloBox {
    /// Class index (column 1).
    pub class: u32,
    /// The box in pixels (half-open, see [`rocktrack_core::BBox`]).
    pub bbox: BBox,
    /// Whether the line was a box or a polygon.
    pub shape: YoloShape,
}

/// One image of a YOLO dataset with its labels.
#[derive(Debug, Clone, PartialEq)]
pub struct YoloImage {
    /// The image file.
    pub image: PathBuf,
    /// Its label file, `None` when there is none (YOLO's "no objects").
    pub label: Option<PathBuf>,
    /// `(height, width)` of the image, from its header.
    pub dim: (usize, usize),
    /// The objects, in file order (blank lines skipped).
    pub boxes: Vec<YoloBox>,
}

/// Reads a YOLO label file for an image of `dim = (height, width)` pixels.
///
/// # Errors
/// [`IoError::Open`] when unreadable, and the errors of [`parse_yolo`].
pub fn read_yolo(path: &Path, dim: (usize, usize)) -> Result<Vec<YoloBox>, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    parse_yolo(&text, path, dim)
}

/// Parses YOLO label text; `source` names the file in errors. See the module docs.
///
/// # Errors
/// [`IoError::Parse`] with line and column for: a token count that is neither 5 (box) nor odd
/// and at least 7 (polygon), a class that is not a non-negative integer, a coordinate that is
/// not a finite number in `[0, 1]` (±0.001), a negative box size.
pub fn parse_yolo(text: &str, source: &Path, dim: (usize, usize)) -> Result<Vec<YoloBox>, IoError> {
    let (h, w) = (dim.0 as f64, dim.1 as f64);
    let mut out = Vec::new();
    for (idx, raw) in text.lines().enumerate() {
        let line_no = idx + 1;
        let tokens: Vec<&str> = raw.split_whitespace().collect();
        if tokens.is_empty() {
            continue;
        }
        let n = tokens.len();
        let shape = if n == 5 {
            YoloShape::Box
        } else if n >= 7 && n % 2 == 1 {
            YoloShape::Polygon
        } else {
            return Err(IoError::parse(
                source,
                line_no,
                "line",
                format!(
                    "expected 5 values (class cx cy w h) or an odd count >= 7 (class x1 y1 ... xn yn), found {n}"
                ),
            ));
        };
        let class = tokens[0].parse::<u32>().map_err(|_| {
            IoError::parse(
                source,
                line_no,
                "column 1 (class)",
                format!("expected a non-negative integer, found {:?}", tokens[0]),
            )
        })?;
        let mut coords = Vec::with_capacity(n - 1);
        for (k, tok) in tokens.iter().enumerate().skip(1) {
            let v = tok
                .parse::<f64>()
                .ok()
                .filter(|v| {
                    v.is_finite() && (-NORMALISED_SLACK..=1.0 + NORMALISED_SLACK).contains(v)
                })
                .ok_or_else(|| {
                    IoError::parse(
                        source,
                        line_no,
                        format!("column {}", k + 1),
                        format!("expected a normalised coordinate in [0, 1], found {tok:?}"),
                    )
                })?;
            coords.push(v);
        }
        let bbox = match shape {
            YoloShape::Box => {
                let (cx, cy, bw, bh) = (coords[0] * w, coords[1] * h, coords[2] * w, coords[3] * h);
                BBox::new(cx - bw / 2.0, cy - bh / 2.0, bw, bh).map_err(|e| {
                    IoError::parse(source, line_no, "columns 4-5 (w h)", e.to_string())
                })?
            }
            YoloShape::Polygon => {
                let (mut x0, mut y0, mut x1, mut y1) = (
                    f64::INFINITY,
                    f64::INFINITY,
                    f64::NEG_INFINITY,
                    f64::NEG_INFINITY,
                );
                for p in coords.chunks_exact(2) {
                    let x = (p[0] * w).clamp(0.0, w);
                    let y = (p[1] * h).clamp(0.0, h);
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
                BBox {
                    x: x0,
                    y: y0,
                    width: x1 - x0,
                    height: y1 - y0,
                }
            }
        };
        out.push(YoloBox { class, bbox, shape });
    }
    Ok(out)
}

/// The YOLO text of `boxes` for an image of `dim = (height, width)`: every object as a box
/// line `class cx cy w h` (polygons are not kept, only their boxes), shortest round-trip
/// floats. Reading it back gives the same boxes up to float rounding (≈ 1e-12 px).
///
/// # Panics
/// If a dimension is 0.
pub fn yolo_to_string(boxes: &[YoloBox], dim: (usize, usize)) -> String {
    assert!(dim.0 > 0 && dim.1 > 0, "image size must be positive");
    let (h, w) = (dim.0 as f64, dim.1 as f64);
    let mut s = String::new();
    for b in boxes {
        let c = b.bbox.centre();
        // Invariant: writing to a String cannot fail.
        writeln!(
            s,
            "{} {} {} {} {}",
            b.class,
            c.x / w,
            c.y / h,
            b.bbox.width / w,
            b.bbox.height / h
        )
        .expect("writing to a String cannot fail");
    }
    s
}

/// Writes a YOLO box label file (see [`yolo_to_string`]), atomically.
///
/// # Errors
/// [`IoError::Encode`] for a zero image size, [`IoError::Write`] when writing fails.
pub fn write_yolo(path: &Path, boxes: &[YoloBox], dim: (usize, usize)) -> Result<(), IoError> {
    if dim.0 == 0 || dim.1 == 0 {
        return Err(IoError::Encode {
            path: path.to_path_buf(),
            reason: "image size must be positive".into(),
        });
    }
    write_atomic(path, yolo_to_string(boxes, dim).as_bytes())
}

/// Reads a YOLO dataset folder pair: every image of `images_dir` (natural order) with the
/// label file of the same stem in `labels_dir` (`<stem>.txt`; missing means no objects). Image
/// sizes come from the image headers; no pixel is decoded.
///
/// # Errors
/// Errors of [`list_frames`], [`read_image_dim`] and [`read_yolo`].
pub fn read_yolo_dataset(images_dir: &Path, labels_dir: &Path) -> Result<Vec<YoloImage>, IoError> {
    let mut out = Vec::new();
    for image in list_frames(images_dir)? {
        let dim = read_image_dim(&image)?;
        // Build the name by appending: stems such as `rock_503_jpg.rf.de87` contain dots, so
        // `with_extension` would cut them.
        let mut name = image.file_stem().unwrap_or_default().to_os_string();
        name.push(".txt");
        let label = labels_dir.join(name);
        let (label, boxes) = if label.is_file() {
            let boxes = read_yolo(&label, dim)?;
            (Some(label), boxes)
        } else {
            (None, Vec::new())
        };
        out.push(YoloImage {
            image,
            label,
            dim,
            boxes,
        });
    }
    Ok(out)
}
