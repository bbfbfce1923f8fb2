//! The rocktrack detection formats (`rocktrack detect`'s JSON Lines, JSON and CSV): one box
//! per row, parsed with located errors and grouped into images by frame (see
//! [`crate::labels`] for the columns).

use std::collections::BTreeMap;
use std::path::Path;

use rocktrack_core::{BBox, FrameNumber, LabelledBox, TrackId};

use crate::IoError;
use crate::labels::LabelledImage;
use crate::mot::UNTRACKED_IDS_FROM;

/// One box row of the rocktrack formats.
pub(crate) struct Row {
    frame: FrameNumber,
    file: Option<String>,
    id: Option<u64>,
    bbox: BBox,
    conf: f64,
    /// Line (0 for JSON documents) and field prefix, for errors.
    line: usize,
    at: String,
}

pub(crate) fn json_row(
    v: &serde_json::Value,
    path: &Path,
    line: usize,
    at: &str,
) -> Result<Row, IoError> {
    let err = |key: &str, msg: String| IoError::parse(path, line, format!("{at}.{key}"), msg);
    let obj = v
        .as_object()
        .ok_or_else(|| IoError::parse(path, line, at, "expected a JSON object"))?;
    let num = |key: &str, required: bool| -> Result<Option<f64>, IoError> {
        match obj.get(key) {
            None | Some(serde_json::Value::Null) if !required => Ok(None),
            None => Err(err(key, "missing".into())),
            Some(x) => x
                .as_f64()
                .filter(|f| f.is_finite())
                .map(Some)
                .ok_or_else(|| err(key, format!("expected a finite number, found {x}"))),
        }
    };
    let frame = obj
        .get("frame")
        .and_then(serde_json::Value::as_u64)
        .and_then(|f| u32::try_from(f).ok())
        .and_then(|f| FrameNumber::new(f).ok())
        .ok_or_else(|| {
            err(
                "frame",
                format!(
                    "expected an integer frame number >= 1, found {}",
                    obj.get("frame")
                        .map_or("nothing".into(), ToString::to_string)
                ),
            )
        })?;
    let file = match obj.get("file") {
        None | Some(serde_json::Value::Null) => None,
        Some(serde_json::Value::String(s)) => Some(s.clone()),
        Some(x) => return Err(err("file", format!("expected a string, found {x}"))),
    };
    let id = match obj.get("id") {
        None | Some(serde_json::Value::Null) => None,
        Some(x) => track_id(&x.to_string()).map_err(|m| err("id", m))?,
    };
    let [x, y, w, h] = ["x", "y", "w", "h"].map(|k| num(k, true));
    let bbox = BBox::new(
        x?.unwrap_or(0.0),
        y?.unwrap_or(0.0),
        w?.unwrap_or(0.0),
        h?.unwrap_or(0.0),
    )
    .map_err(|e| err("w", e.to_string()))?;
    Ok(Row {
        frame,
        file,
        id,
        bbox,
        conf: num("conf", false)?.unwrap_or(1.0),
        line,
        at: at.to_string(),
    })
}

/// `-1` → untracked (`None`), an integer in `0..2⁶³` → that id.
fn track_id(text: &str) -> Result<Option<u64>, String> {
    let t = text.trim();
    if t.parse::<f64>() == Ok(-1.0) {
        return Ok(None);
    }
    t.parse::<u64>()
        .ok()
        .filter(|&v| v < UNTRACKED_IDS_FROM)
        .map(Some)
        .ok_or_else(|| {
            format!("expected an integer id in 0..2^63, or -1 for an untracked box, found {t:?}")
        })
}

/// The rows of rocktrack CSV: a header naming the columns, then one box per line; fields
/// may be double-quoted (RFC 4180, within one line).
pub(crate) fn csv_rows(text: &str, path: &Path) -> Result<Vec<Row>, IoError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((h_idx, header)) = lines.next() else {
        return Ok(Vec::new());
    };
    let header = split_csv(header).map_err(|m| IoError::parse(path, h_idx + 1, "header", m))?;
    let col = |name: &str| header.iter().position(|h| h.trim() == name);
    let need = |name: &str| {
        col(name).ok_or_else(|| {
            IoError::parse(
                path,
                h_idx + 1,
                "header",
                format!("no {name:?} column (columns: {})", header.join(",")),
            )
        })
    };
    let (cf, cx, cy, cw, ch) = (
        need("frame")?,
        need("x")?,
        need("y")?,
        need("w")?,
        need("h")?,
    );
    let (c_file, c_id, c_conf) = (col("file"), col("id"), col("conf"));
    let mut rows = Vec::new();
    for (i, line) in lines {
        let ln = i + 1;
        let fields = split_csv(line).map_err(|m| IoError::parse(path, ln, "line", m))?;
        if fields.len() != header.len() {
            return Err(IoError::parse(
                path,
                ln,
                "line",
                format!(
                    "expected {} fields as the header, found {}",
                    header.len(),
                    fields.len()
                ),
            ));
        }
        let name = |c: usize| format!("column {} ({})", c + 1, header[c].trim());
        let number = |c: usize| {
            let s = fields[c].trim();
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    IoError::parse(
                        path,
                        ln,
                        name(c),
                        format!("expected a finite number, found {s:?}"),
                    )
                })
        };
        let frame = fields[cf]
            .trim()
            .parse::<u32>()
            .ok()
            .and_then(|f| FrameNumber::new(f).ok())
            .ok_or_else(|| {
                IoError::parse(
                    path,
                    ln,
                    name(cf),
                    format!(
                        "expected an integer frame number >= 1, found {:?}",
                        fields[cf].trim()
                    ),
                )
            })?;
        let id = match c_id {
            Some(c) if !fields[c].trim().is_empty() => {
                track_id(&fields[c]).map_err(|m| IoError::parse(path, ln, name(c), m))?
            }
            _ => None,
        };
        let bbox = BBox::new(number(cx)?, number(cy)?, number(cw)?, number(ch)?)
            .map_err(|e| IoError::parse(path, ln, name(cw), e.to_string()))?;
        let conf = match c_conf {
            Some(c) if !fields[c].trim().is_empty() => number(c)?,
            _ => 1.0,
        };
        rows.push(Row {
            frame,
            file: c_file.map(|c| fields[c].clone()).filter(|f| !f.is_empty()),
            id,
            bbox,
            conf,
            line: ln,
            at: "line".into(),
        });
    }
    Ok(rows)
}

/// Splits one CSV line; double-quoted fields may hold commas and `""`.
pub(crate) fn split_csv(line: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut at_start = true;
    while let Some(c) = chars.next() {
        if quoted {
            match c {
                '"' if chars.peek() == Some(&'"') => {
                    chars.next();
                    cur.push('"');
                }
                '"' => quoted = false,
                _ => cur.push(c),
            }
        } else {
            match c {
                '"' if at_start => {
                    quoted = true;
                    at_start = false;
                }
                ',' => {
                    out.push(std::mem::take(&mut cur));
                    at_start = true;
                }
                _ => {
                    cur.push(c);
                    at_start = false;
                }
            }
        }
    }
    if quoted {
        return Err("unterminated quoted field".into());
    }
    out.push(cur);
    Ok(out)
}

/// Groups rows by frame (ascending; rows in file order within a frame). A frame's rows must
/// name one file; a track id may appear once per frame.
pub(crate) fn group_rows(rows: Vec<Row>, path: &Path) -> Result<Vec<LabelledImage>, IoError> {
    let mut frames: BTreeMap<FrameNumber, LabelledImage> = BTreeMap::new();
    let mut untracked = UNTRACKED_IDS_FROM;
    for r in rows {
        let img = frames.entry(r.frame).or_insert_with(|| LabelledImage {
            frame: Some(r.frame),
            file: r.file.clone(),
            image_id: None,
            boxes: Vec::new(),
        });
        if img.file != r.file {
            return Err(IoError::parse(
                path,
                r.line,
                format!("{}.file", r.at),
                format!(
                    "frame {} is {:?} here but {:?} on an earlier row",
                    r.frame.get(),
                    r.file.unwrap_or_default(),
                    img.file.clone().unwrap_or_default()
                ),
            ));
        }
        let id = match r.id {
            Some(id) => {
                if img.boxes.iter().any(|b| b.id.0 == id) {
                    return Err(IoError::parse(
                        path,
                        r.line,
                        format!("{}.id", r.at),
                        format!("id {id} appears twice in frame {}", r.frame.get()),
                    ));
                }
                TrackId(id)
            }
            None => {
                untracked += 1;
                TrackId(untracked - 1)
            }
        };
        img.boxes.push(LabelledBox {
            id,
            bbox: r.bbox,
            confidence: r.conf,
        });
    }
    Ok(frames.into_values().collect())
}
