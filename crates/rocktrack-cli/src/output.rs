//! Writing detections (`detect`, `track`): MOTChallenge text, JSON Lines, a JSON document, CSV
//! and COCO detection results.
//!
//! * MOT: `frame,id,x,y,w,h,conf,-1,-1,-1` (no column for a file name: frame `k` is the
//!   `k`-th input image, natural order).
//! * JSON Lines (`.jsonl`, `.ndjson`): one object per detection with `file`, `frame`, `id`,
//!   `x`, `y`, `w`, `h`, `conf`, `area`, `cx`, `cy` and `hu` (the seven Hu invariants of a
//!   shape-pipeline detection, else `null`).
//! * JSON (`.json`): one array of those objects, which `json.load` reads.
//! * CSV (`.csv`): a header row, then `file,frame,id,x,y,w,h,conf,area,cx,cy`, plus
//!   `hu1`…`hu7` when any detection has Hu invariants (empty cells for one that has none;
//!   values below 1e-5 in exponent notation).
//!   A file name with a comma, quote or line break is double-quoted (RFC 4180).
//! * COCO results (`--format coco`): an array of `{"image_id", "category_id", "bbox",
//!   "score"}` (plus `track_id` for tracked boxes), what pycocotools' `COCO.loadRes` reads.
//!   Image ids and the category come from `--coco-gt` (images matched by file name: exactly,
//!   then by last path component, then by stem); without it the image id is the frame number
//!   and the category 1.
//!
//! `file` is the image's file name (for a `*.lst` list, its path relative to the list's
//! folder), so detections of a folder of stills map back to their images in every format but
//! MOT. Untracked detections have id `-1`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rocktrack_core::{Detection, FrameNumber};
use rocktrack_io::{CocoResult, NameIndex};

use crate::{Failure, OutFormat};

/// The format for `path`: `explicit` if given, else COCO with `--coco-gt`, else by extension.
pub(crate) fn format_for(path: &Path, explicit: Option<OutFormat>, coco_gt: bool) -> OutFormat {
    if let Some(f) = explicit {
        return f;
    }
    if coco_gt {
        return OutFormat::Coco;
    }
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("jsonl" | "ndjson") => OutFormat::Jsonl,
        Some("json") => OutFormat::Json,
        Some("csv") => OutFormat::Csv,
        _ => OutFormat::Mot,
    }
}

/// The name each frame file is written under (see the module docs).
pub(crate) fn frame_names(input: &Path, frames: &[PathBuf]) -> Vec<String> {
    let list_dir = input
        .extension()
        .is_some_and(|e| e == "lst")
        .then(|| input.parent().unwrap_or(Path::new("")));
    frames
        .iter()
        .map(|p| match list_dir.and_then(|d| p.strip_prefix(d).ok()) {
            Some(rel) => rel.to_string_lossy().replace('\\', "/"),
            None => p.file_name().map_or_else(
                || p.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            ),
        })
        .collect()
}

/// One frame's detections with its number and file name.
pub(crate) struct FrameRows<'a> {
    pub frame: FrameNumber,
    pub file: &'a str,
    pub detections: &'a [Detection],
}

/// COCO image ids (one per frame) and the category id.
pub(crate) struct CocoIds {
    image_ids: Vec<u64>,
    category_id: u64,
}

impl CocoIds {
    /// Ids from the COCO ground truth `gt` (images matched to `names` by file name, the
    /// category the only one, or the only one whose name contains "rock"), or without it the
    /// frame numbers and category 1.
    pub(crate) fn new(gt: Option<&Path>, names: &[String]) -> Result<Self, Failure> {
        let Some(gt) = gt else {
            return Ok(Self {
                image_ids: (1..=names.len() as u64).collect(),
                category_id: 1,
            });
        };
        let data = rocktrack_io::read_coco(gt, &rocktrack_io::CategoryFilter::All)?;
        let index = NameIndex::new(data.images.iter().map(|i| i.file_name.as_str()));
        let mut image_ids = Vec::with_capacity(names.len());
        for n in names {
            let k = index.get(n).ok_or_else(|| {
                Failure::input(format!(
                    "--coco-gt {}: has no image {n:?} (images are matched by file name, then by last path component, then by stem)",
                    gt.display()
                ))
            })?;
            image_ids.push(data.images[k].id);
        }
        let rocks: Vec<u64> = data
            .categories
            .iter()
            .filter(|c| c.name.to_ascii_lowercase().contains("rock"))
            .map(|c| c.id)
            .collect();
        let category_id = match (data.categories.as_slice(), rocks.as_slice()) {
            ([only], _) => only.id,
            (_, [rock]) => *rock,
            ([], _) => 1,
            (all, _) => {
                return Err(Failure::input(format!(
                    "--coco-gt {}: {} categories ({}) and not exactly one named like \"rock\": cannot choose the category of the detections",
                    gt.display(),
                    all.len(),
                    all.iter()
                        .map(|c| c.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )));
            }
        };
        Ok(Self {
            image_ids,
            category_id,
        })
    }
}

/// Renders `frames` in `format` (see the module docs); `coco` is used for COCO only.
pub(crate) fn render(frames: &[FrameRows<'_>], format: OutFormat, coco: &CocoIds) -> String {
    let mut out = String::new();
    let with_hu = frames
        .iter()
        .any(|f| f.detections.iter().any(|d| d.shape.is_some()));
    match format {
        OutFormat::Csv => {
            out.push_str("file,frame,id,x,y,w,h,conf,area,cx,cy");
            if with_hu {
                out.push_str(",hu1,hu2,hu3,hu4,hu5,hu6,hu7");
            }
            out.push('\n');
        }
        OutFormat::Json | OutFormat::Coco => out.push('['),
        OutFormat::Mot | OutFormat::Jsonl => {}
    }
    let mut first = true;
    for (k, f) in frames.iter().enumerate() {
        for d in f.detections {
            let id = d.track_id.map_or(-1, |t| t.0 as i64);
            let b = &d.bbox;
            let frame = f.frame.get();
            // Writing to a String cannot fail.
            let _ = match format {
                OutFormat::Mot => writeln!(
                    out,
                    "{frame},{id},{},{},{},{},{},-1,-1,-1",
                    b.x, b.y, b.width, b.height, d.confidence
                ),
                OutFormat::Csv => {
                    let _ = write!(
                        out,
                        "{},{frame},{id},{},{},{},{},{},{},{},{}",
                        csv_field(f.file),
                        b.x,
                        b.y,
                        b.width,
                        b.height,
                        d.confidence,
                        d.area,
                        d.centroid.x,
                        d.centroid.y
                    );
                    if with_hu {
                        match d.shape {
                            Some(s) => s.hu.iter().for_each(|&h| {
                                let _ = write!(out, ",{}", csv_number(h));
                            }),
                            None => out.push_str(",,,,,,,"),
                        }
                    }
                    writeln!(out)
                }
                OutFormat::Jsonl | OutFormat::Json => {
                    if format == OutFormat::Json {
                        out.push_str(if first { "\n" } else { ",\n" });
                    }
                    let row = JsonRow {
                        file: f.file,
                        frame,
                        id,
                        x: b.x,
                        y: b.y,
                        w: b.width,
                        h: b.height,
                        conf: d.confidence,
                        area: d.area,
                        cx: d.centroid.x,
                        cy: d.centroid.y,
                        hu: d.shape.map(|s| s.hu),
                    };
                    // Invariant: a struct of numbers and a string serialises.
                    let obj = serde_json::to_string(&row).unwrap_or_default();
                    if format == OutFormat::Jsonl {
                        writeln!(out, "{obj}")
                    } else {
                        write!(out, "{obj}")
                    }
                }
                OutFormat::Coco => {
                    out.push_str(if first { "\n" } else { ",\n" });
                    let r = CocoResult {
                        image_id: coco.image_ids.get(k).copied().unwrap_or(frame.into()),
                        category_id: coco.category_id,
                        bbox: *b,
                        score: d.confidence,
                        track_id: d.track_id.map(|t| t.0),
                    };
                    // Invariant: a struct of finite numbers serialises.
                    write!(out, "{}", serde_json::to_string(&r).unwrap_or_default())
                }
            };
            first = false;
        }
    }
    if matches!(format, OutFormat::Json | OutFormat::Coco) {
        out.push_str("\n]\n");
    }
    out
}

/// One detection of the JSON formats, keys in the CSV's column order.
#[derive(serde::Serialize)]
struct JsonRow<'a> {
    file: &'a str,
    frame: u32,
    id: i64,
    x: f64,
    y: f64,
    w: f64,
    h: f64,
    conf: f64,
    area: f64,
    cx: f64,
    cy: f64,
    hu: Option<[f64; 7]>,
}

/// A number in shortest round-trip form, in exponent notation when tiny or huge (Hu
/// invariants reach 1e-20: `1e-20`, not twenty zeros).
fn csv_number(v: f64) -> String {
    if v != 0.0 && !(1e-5..1e16).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A CSV field, double-quoted when it holds a comma, quote or line break.
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rocktrack_core::{BBox, Point, ShapeDescriptor, TrackId};

    fn det() -> Detection {
        Detection::new(
            BBox::new(1.0, 2.0, 3.0, 4.0).unwrap(),
            Point::new(2.0, 3.5),
            12.0,
        )
    }

    fn plain_ids(n: usize) -> CocoIds {
        CocoIds::new(None, &vec![String::new(); n]).unwrap()
    }

    #[test]
    fn formats_by_extension() {
        let f = |p: &str| format_for(Path::new(p), None, false);
        assert_eq!(f("a.csv"), OutFormat::Csv);
        assert_eq!(f("a.jsonl"), OutFormat::Jsonl);
        assert_eq!(f("a.json"), OutFormat::Json);
        assert_eq!(f("a.txt"), OutFormat::Mot);
        assert_eq!(
            format_for(Path::new("a.txt"), Some(OutFormat::Csv), false),
            OutFormat::Csv
        );
        assert_eq!(format_for(Path::new("a.json"), None, true), OutFormat::Coco);
    }

    #[test]
    fn rows_in_every_format() {
        let mut d = det();
        let f = FrameNumber::new(5).unwrap();
        fn rows(f: FrameNumber, d: &Detection) -> Vec<FrameRows<'_>> {
            vec![FrameRows {
                frame: f,
                file: "a,b.png",
                detections: std::slice::from_ref(d),
            }]
        }
        let ids = plain_ids(5);
        assert_eq!(
            render(&rows(f, &d), OutFormat::Mot, &ids),
            "5,-1,1,2,3,4,1,-1,-1,-1\n"
        );
        d.track_id = Some(TrackId(7));
        let csv = render(&rows(f, &d), OutFormat::Csv, &ids);
        assert_eq!(
            csv,
            "file,frame,id,x,y,w,h,conf,area,cx,cy\n\"a,b.png\",5,7,1,2,3,4,1,12,2,3.5\n"
        );
        let json = render(&rows(f, &d), OutFormat::Jsonl, &ids);
        assert_eq!(
            json,
            "{\"file\":\"a,b.png\",\"frame\":5,\"id\":7,\"x\":1.0,\"y\":2.0,\"w\":3.0,\"h\":4.0,\"conf\":1.0,\"area\":12.0,\"cx\":2.0,\"cy\":3.5,\"hu\":null}\n"
        );
        let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
        assert_eq!(
            (v["id"].as_i64(), v["file"].as_str()),
            (Some(7), Some("a,b.png"))
        );
        let doc: serde_json::Value =
            serde_json::from_str(&render(&rows(f, &d), OutFormat::Json, &ids)).unwrap();
        assert_eq!(doc.as_array().map(Vec::len), Some(1));
        let coco: serde_json::Value =
            serde_json::from_str(&render(&rows(f, &d), OutFormat::Coco, &ids)).unwrap();
        assert_eq!(
            coco,
            serde_json::json!([{"image_id": 1, "category_id": 1, "bbox": [1.0, 2.0, 3.0, 4.0], "score": 1.0, "track_id": 7}])
        );
        // Empty outputs are still documents.
        for fmt in [OutFormat::Json, OutFormat::Coco] {
            let v: serde_json::Value = serde_json::from_str(&render(&[], fmt, &ids)).unwrap();
            assert_eq!(v, serde_json::json!([]));
        }
    }

    #[test]
    fn csv_has_hu_columns_when_a_detection_has_them() {
        let mut with = det();
        with.shape = Some(ShapeDescriptor {
            hu: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.5],
        });
        let without = det();
        let f = FrameNumber::new(1).unwrap();
        let dets = [with, without];
        let csv = render(
            &[FrameRows {
                frame: f,
                file: "x.png",
                detections: &dets,
            }],
            OutFormat::Csv,
            &plain_ids(1),
        );
        let lines: Vec<&str> = csv.lines().collect();
        assert!(lines[0].ends_with(",hu1,hu2,hu3,hu4,hu5,hu6,hu7"), "{csv}");
        assert!(lines[1].ends_with(",1,2,3,4,5,6,7.5"), "{csv}");
        assert_eq!(
            csv_number(-3.7104173738945055e-10),
            "-3.7104173738945055e-10"
        );
        assert_eq!(csv_number(0.25), "0.25");
        assert_eq!(csv_number(0.0), "0");
        assert!(lines[2].ends_with(",,,,,,,"), "{csv}");
        assert_eq!(lines[2].split(',').count(), 18);
    }

    use proptest::prelude::*;

    /// One frame: its file name and its detections as (x, y, w, h, conf, tracked).
    type RawFrame = (String, Vec<(f64, f64, f64, f64, f64, bool)>);

    fn arb_frames() -> impl Strategy<Value = Vec<RawFrame>> {
        let det = (
            -1e6f64..1e6,
            -1e6f64..1e6,
            0f64..1e6,
            0f64..1e6,
            0f64..=1.0,
            any::<bool>(),
        );
        prop::collection::vec(
            (
                "[a-zA-Z0-9 ,\"._\u{e9}-]{1,12}",
                prop::collection::vec(det, 0..5),
            ),
            1..6,
        )
    }

    proptest! {
        /// Everything `render` writes, `rocktrack_io::parse_labels` reads back: the same
        /// boxes, confidences, track ids (untracked stay untracked) and file names, frame by
        /// frame, in every format.
        #[test]
        fn every_format_reads_back(raw in arb_frames()) {
            use rocktrack_io::{LabelFormat, is_untracked, parse_labels};
            let dets: Vec<Vec<Detection>> = raw
                .iter()
                .enumerate()
                .map(|(f, (_, ds))| {
                    ds.iter()
                        .enumerate()
                        .map(|(k, &(x, y, w, h, conf, tracked))| {
                            let mut d = Detection::new(
                                BBox::new(x, y, w, h).unwrap(),
                                Point::new(x, y),
                                w * h,
                            );
                            d.confidence = conf;
                            d.track_id = tracked.then_some(TrackId((f * 10 + k) as u64));
                            d
                        })
                        .collect()
                })
                .collect();
            let rows: Vec<FrameRows<'_>> = raw
                .iter()
                .zip(&dets)
                .enumerate()
                .map(|(i, ((file, _), d))| FrameRows {
                    frame: FrameNumber::from_index(i),
                    file,
                    detections: d,
                })
                .collect();
            let ids = plain_ids(rows.len());
            for (out, format) in [
                (OutFormat::Mot, LabelFormat::Mot),
                (OutFormat::Jsonl, LabelFormat::Jsonl),
                (OutFormat::Json, LabelFormat::Json),
                (OutFormat::Csv, LabelFormat::Csv),
                (OutFormat::Coco, LabelFormat::Coco),
            ] {
                let text = render(&rows, out, &ids);
                let images = parse_labels(&text, Path::new("out"), format)
                    .map_err(|e| TestCaseError::fail(format!("{format:?}: {e}\n{text}")))?;
                let want: Vec<&FrameRows<'_>> =
                    rows.iter().filter(|r| !r.detections.is_empty()).collect();
                prop_assert_eq!(images.len(), want.len(), "{:?}", format);
                for (img, row) in images.iter().zip(want) {
                    prop_assert_eq!(img.frame, Some(row.frame));
                    if matches!(format, LabelFormat::Jsonl | LabelFormat::Json | LabelFormat::Csv) {
                        prop_assert_eq!(img.file.as_deref(), Some(row.file));
                    }
                    prop_assert_eq!(img.boxes.len(), row.detections.len());
                    for (b, d) in img.boxes.iter().zip(row.detections) {
                        prop_assert_eq!(b.bbox, d.bbox, "{:?}", format);
                        prop_assert_eq!(b.confidence, d.confidence);
                        match d.track_id {
                            Some(t) => prop_assert_eq!(b.id, t),
                            None => prop_assert!(is_untracked(b.id)),
                        }
                    }
                }
            }
        }
    }
}
