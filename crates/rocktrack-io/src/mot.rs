//! MOTChallenge text files (`gt/gt.txt`, tracker results): one box per line,
//! `frame,id,x,y,w,h,conf[,x3d,y3d,z3d]`, the layout py-motmetrics (`motmetrics/io.py`,
//! `load_motchallenge`) and TrackEval read. Boxes use the half-open convention of
//! [`rocktrack_core::BBox`]: `x,y` is the top-left corner and `w,h` the size in pixels.

use std::collections::{BTreeMap, HashSet};
use std::fmt::Write as _;
use std::path::Path;

use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};

use crate::IoError;
use crate::atomic::write_atomic;

const COLUMN_NAMES: [&str; 10] = [
    "frame", "id", "x", "y", "w", "h", "conf", "x3d", "y3d", "z3d",
];

/// First of the ids given to untracked boxes (id `-1` in the file): real ids are below it.
pub const UNTRACKED_IDS_FROM: u64 = 1 << 63;

/// Whether `id` is one that [`parse_mot`] gave to an untracked box (id `-1` in the file).
pub fn is_untracked(id: TrackId) -> bool {
    id.0 >= UNTRACKED_IDS_FROM
}

/// Reads a MOTChallenge text file.
///
/// Returns one [`FrameLabels`] per frame that has at least one box, frames ascending, boxes in
/// file order. Ids are integers in `0..2⁶³` (the int64 range py-motmetrics and TrackEval read),
/// or `-1` for an untracked box — what `rocktrack detect` and MOTChallenge `det.txt` files
/// write. Each untracked box becomes its own one-box track: it gets a fresh id
/// `UNTRACKED_IDS_FROM + k` (`k` = 0, 1, … in frame order, then file order within a frame;
/// see [`is_untracked`]), so detection metrics evaluate it as any box and it never merges
/// with another box's identity; [`mot_to_string`] writes those ids back as `-1`. Lines hold 6 to 10 comma-separated columns (spaces around commas are allowed, and
/// so are whitespace-only separators as py-motmetrics accepts); blank lines are skipped. With 6
/// columns the confidence is 1. Columns 8–10 (3-D world coordinates) are ignored.
///
/// # Errors
/// [`IoError::Open`] when the file cannot be read, and every error of [`parse_mot`].
pub fn read_mot(path: &Path) -> Result<Vec<FrameLabels>, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    parse_mot(&text, path)
}

/// Parses MOTChallenge text; `source` names the file in errors. See [`read_mot`].
///
/// # Errors
/// [`IoError::Parse`] (with the 1-based line and the column) for: fewer than 6 or more than
/// 10 columns, a frame number that is not an integer ≥ 1, an id that is neither `-1` nor an
/// integer in `0..2⁶³`, a non-finite coordinate, a negative width or height, a non-finite confidence, or an
/// id that appears twice in one frame.
pub fn parse_mot(text: &str, source: &Path) -> Result<Vec<FrameLabels>, IoError> {
    let mut frames: BTreeMap<u32, Vec<LabelledBox>> = BTreeMap::new();
    // Membership only (never iterated), so the hash order cannot reach the output.
    let mut seen: HashSet<(u32, u64)> = HashSet::new();
    for (line_idx, raw) in text.lines().enumerate() {
        let line_no = line_idx + 1;
        let line = raw.trim();
        if line.is_empty() {
            continue;
        }
        let (fields, n_fields) = split_fields(line);
        if !(6..=10).contains(&n_fields) {
            return Err(IoError::parse(
                source,
                line_no,
                "line",
                format!("expected 6 to 10 columns (frame,id,x,y,w,h,conf,...), found {n_fields}"),
            ));
        }
        let fields = &fields[..n_fields];
        let err = |col: usize, message: String| {
            IoError::parse(
                source,
                line_no,
                format!("column {} ({})", col + 1, COLUMN_NAMES[col]),
                message,
            )
        };
        let frame = parse_integer(fields[0])
            .filter(|&v| (1..=u32::MAX as u64).contains(&v))
            .ok_or_else(|| {
                err(
                    0,
                    format!(
                        "expected an integer frame number >= 1, found {:?}",
                        fields[0]
                    ),
                )
            })? as u32;
        let untracked = fields[1].parse::<f64>() == Ok(-1.0);
        let id = if untracked {
            UNTRACKED_IDS_FROM
        } else {
            parse_integer(fields[1])
                .filter(|&v| v < UNTRACKED_IDS_FROM)
                .ok_or_else(|| {
                    err(
                        1,
                        format!(
                            "expected an integer id in 0..2^63, or -1 for an untracked box, found {:?}",
                            fields[1]
                        ),
                    )
                })?
        };
        let mut nums = [0.0f64; 4];
        for (k, num) in nums.iter_mut().enumerate() {
            let col = 2 + k;
            *num = parse_finite(fields[col]).ok_or_else(|| {
                err(
                    col,
                    format!("expected a finite number, found {:?}", fields[col]),
                )
            })?;
        }
        let bbox = BBox::new(nums[0], nums[1], nums[2], nums[3]).map_err(|_| {
            let col = if nums[2] < 0.0 { 4 } else { 5 };
            err(
                col,
                format!(
                    "width and height must be non-negative, found {:?}",
                    fields[col]
                ),
            )
        })?;
        let confidence = match fields.get(6) {
            Some(s) => parse_finite(s)
                .ok_or_else(|| err(6, format!("expected a finite number, found {s:?}")))?,
            None => 1.0,
        };
        if !untracked && !seen.insert((frame, id)) {
            return Err(err(1, format!("id {id} appears twice in frame {frame}")));
        }
        frames.entry(frame).or_default().push(LabelledBox {
            id: TrackId(id),
            bbox,
            confidence,
        });
    }
    // Untracked boxes get their ids in frame order, so that a file written back by
    // `mot_to_string` (frames sorted) parses to the same labels.
    let mut next_untracked = UNTRACKED_IDS_FROM;
    for b in frames.values_mut().flatten() {
        if is_untracked(b.id) {
            b.id = TrackId(next_untracked);
            next_untracked += 1;
        }
    }
    Ok(frames
        .into_iter()
        .map(|(frame, boxes)| FrameLabels {
            // Invariant: frame >= 1 was checked when parsing.
            frame: FrameNumber::new(frame).expect("frame >= 1 checked above"),
            boxes,
        })
        .collect())
}

/// Writes `frames` as a MOTChallenge file, atomically (temporary file, then rename).
///
/// Lines are `frame,id,x,y,w,h,conf,-1,-1,-1` (the 10-column layout of MOTChallenge ground truth
/// as py-motmetrics reads it; an untracked id, [`is_untracked`], is written `-1`), frames in ascending order (stable for repeated frame numbers),
/// boxes in the given order. Floats are written in Rust's shortest round-trip form, so
/// [`read_mot`] gives back exactly the same values; whole numbers have no decimal point (`399`).
///
/// # Errors
/// [`IoError::Write`] when the file cannot be written.
pub fn write_mot(path: &Path, frames: &[FrameLabels]) -> Result<(), IoError> {
    write_atomic(path, mot_to_string(frames).as_bytes())
}

/// The text [`write_mot`] writes.
pub fn mot_to_string(frames: &[FrameLabels]) -> String {
    mot_lines(frames, |out, frame, id, b| {
        writeln!(
            out,
            "{frame},{id},{},{},{},{},{},-1,-1,-1",
            b.bbox.x, b.bbox.y, b.bbox.width, b.bbox.height, b.confidence
        )
    })
}

/// One line per box, frames ascending (stable for repeated frame numbers), boxes in the
/// given order, written by `line` with the frame number and the MOT id (an untracked id,
/// [`is_untracked`], as `-1`).
fn mot_lines(
    frames: &[FrameLabels],
    mut line: impl FnMut(&mut String, u64, i64, &LabelledBox) -> std::fmt::Result,
) -> String {
    let mut order: Vec<&FrameLabels> = frames.iter().collect();
    order.sort_by_key(|f| f.frame);
    let mut out = String::new();
    for f in order {
        for b in &f.boxes {
            let id = if is_untracked(b.id) {
                -1
            } else {
                // Invariant: tracked ids are below 2⁶³.
                i64::try_from(b.id.0).unwrap_or(-1)
            };
            // Invariant: writing to a String cannot fail.
            line(&mut out, u64::from(f.frame.get()), id, b)
                .expect("writing to a String cannot fail");
        }
    }
    out
}

/// Writes `frames` as MOTChallenge *ground truth*, atomically: lines
/// `frame,id,x,y,w,h,flag,class,visibility` with `flag` 1 (0 for a box of confidence 0: "do
/// not consider"), class `1` and visibility `1` — the 9-column MOT17 layout, which TrackEval's
/// default MOT17 preprocessing accepts (class 1 is the evaluated class; `-1` there is
/// refused as an invalid class) and py-motmetrics reads as `ClassId` and `Visibility`.
/// [`read_mot`] reads it back to the same boxes (confidence 1, or 0 where written 0).
/// `gt/gt.txt` of [`crate::MotSequenceWriter`] is written so.
///
/// # Errors
/// [`IoError::Write`] when the file cannot be written.
pub fn write_mot_gt(path: &Path, frames: &[FrameLabels]) -> Result<(), IoError> {
    write_atomic(path, mot_gt_to_string(frames).as_bytes())
}

/// The text [`write_mot_gt`] writes (frames ascending, boxes in the given order).
pub fn mot_gt_to_string(frames: &[FrameLabels]) -> String {
    mot_lines(frames, |out, frame, id, b| {
        let flag = u8::from(b.confidence != 0.0);
        writeln!(
            out,
            "{frame},{id},{},{},{},{},{flag},1,1",
            b.bbox.x, b.bbox.y, b.bbox.width, b.bbox.height,
        )
    })
}

/// The fields of one (trimmed, non-empty) line: comma-separated, each trimmed, when the line
/// has a comma, else whitespace-separated; the first ten, and how many there are in all.
/// (Written out rather than as `split(',').map(str::trim).collect()`, which allocated a
/// vector per line and searched for each comma separately: most of the time of reading a
/// large file.)
fn split_fields(line: &str) -> ([&str; 10], usize) {
    let mut fields = [""; 10];
    let mut n = 0;
    if line.as_bytes().contains(&b',') {
        let mut start = 0;
        for (i, &b) in line.as_bytes().iter().enumerate() {
            if b == b',' {
                // ASCII commas are char boundaries.
                put_field(&mut fields, &mut n, trim_field(&line[start..i]));
                start = i + 1;
            }
        }
        put_field(&mut fields, &mut n, trim_field(&line[start..]));
    } else {
        for f in line.split_whitespace() {
            put_field(&mut fields, &mut n, f);
        }
    }
    (fields, n)
}

/// Stores field `n` (when it is one of the first ten) and counts it.
fn put_field<'a>(fields: &mut [&'a str; 10], n: &mut usize, f: &'a str) {
    if let Some(slot) = fields.get_mut(*n) {
        *slot = f;
    }
    *n += 1;
}

/// `str::trim`, skipped when the field starts and ends with a byte that cannot be part of
/// whitespace (an ASCII byte other than `\t`..`\r` and space): the usual numeric field.
fn trim_field(f: &str) -> &str {
    let plain = |c: u8| c.is_ascii() && !matches!(c, b'\t'..=b'\r' | b' ');
    match f.as_bytes() {
        [first, .., last] if plain(*first) && plain(*last) => f,
        [only] if plain(*only) => f,
        _ => f.trim(),
    }
}

/// An integer, also accepting integral float text such as `3.0` (some trackers write ids so).
fn parse_integer(s: &str) -> Option<u64> {
    if let Ok(v) = s.parse::<u64>() {
        return Some(v);
    }
    let f: f64 = s.parse().ok()?;
    (f.is_finite() && f >= 0.0 && f.fract() == 0.0 && f <= u64::MAX as f64).then_some(f as u64)
}

fn parse_finite(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Vec<FrameLabels>, IoError> {
        parse_mot(text, Path::new("gt.txt"))
    }

    #[test]
    fn fields_split_as_the_plain_definition() {
        let plain = |line: &str| -> Vec<String> {
            if line.contains(',') {
                line.split(',').map(|f| f.trim().to_string()).collect()
            } else {
                line.split_whitespace().map(str::to_string).collect()
            }
        };
        for line in [
            "1,2,3,4,5,6",
            "1, 2 ,3,\t4,5 ,6,0.5",
            "1 2 3 4 5 6",
            "1\t2  3 4 5 6 7 8 9 10 11 12",
            ",,,",
            "1,2,3,4,5,6,7,8,9,10,11,12",
            "1,\u{a0}2\u{a0},3,4,5,6",
            "1,\u{2003},x,\u{3000}7",
            "\u{e9},1,\u{85}",
            "1,2,3,4,5,6,",
            "7",
            "a\u{2009}b c",
        ] {
            let (fields, n) = split_fields(line);
            let want = plain(line);
            assert_eq!(n, want.len(), "{line:?}");
            let k = n.min(10);
            assert_eq!(fields[..k].to_vec(), want[..k].to_vec(), "{line:?}");
        }
    }

    #[test]
    fn reads_six_to_ten_columns_and_sorts_frames() {
        let text = "2,5,1.5,2,3,4,0.5\n\n1,1,0,0,10,20\n1,0,3,4,5,6,1,-1,-1,-1\n";
        let frames = parse(text).unwrap();
        assert_eq!(frames.len(), 2);
        assert_eq!(frames[0].frame.get(), 1);
        assert_eq!(frames[0].boxes[0].id, TrackId(1));
        assert_eq!(frames[0].boxes[0].confidence, 1.0);
        assert_eq!(frames[0].boxes[1].id, TrackId(0));
        assert_eq!(
            frames[1].boxes[0].bbox,
            BBox::new(1.5, 2.0, 3.0, 4.0).unwrap()
        );
        assert_eq!(frames[1].boxes[0].confidence, 0.5);
    }

    #[test]
    fn accepts_spaces_and_whitespace_separators() {
        let a = parse("1, 2, 3, 4, 5, 6, 1\n").unwrap();
        let b = parse("1 2 3 4 5 6 1\n").unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn writes_shortest_round_trip_floats() {
        let frames = vec![FrameLabels {
            frame: FrameNumber::new(3).unwrap(),
            boxes: vec![LabelledBox {
                id: TrackId(7),
                bbox: BBox::new(399.0, 0.1, 1.0 / 3.0, 121.0).unwrap(),
                confidence: 1.0,
            }],
        }];
        let text = mot_to_string(&frames);
        assert_eq!(text, "3,7,399,0.1,0.3333333333333333,121,1,-1,-1,-1\n");
        assert_eq!(parse(&text).unwrap(), frames);
    }

    #[test]
    fn ground_truth_has_the_mot17_class_and_visibility_columns() {
        let b = |id, conf| LabelledBox {
            id: TrackId(id),
            bbox: BBox::new(1.5, 2.0, 3.0, 4.0).unwrap(),
            confidence: conf,
        };
        let frames = vec![
            FrameLabels {
                frame: FrameNumber::new(2).unwrap(),
                boxes: vec![b(4, 1.0)],
            },
            FrameLabels {
                frame: FrameNumber::new(1).unwrap(),
                boxes: vec![b(3, 1.0), b(5, 0.0)],
            },
        ];
        let text = mot_gt_to_string(&frames);
        assert_eq!(
            text,
            "1,3,1.5,2,3,4,1,1,1\n1,5,1.5,2,3,4,0,1,1\n2,4,1.5,2,3,4,1,1,1\n"
        );
        let mut sorted = frames.clone();
        sorted.sort_by_key(|f| f.frame);
        assert_eq!(parse(&text).unwrap(), sorted);
    }

    #[track_caller]
    fn check_error(text: &str, line: usize, field: &str) {
        let err = parse(text).unwrap_err();
        match &err {
            IoError::Parse {
                line: l, field: f, ..
            } => {
                assert_eq!((*l, f.as_str()), (line, field), "{err}");
            }
            other => panic!("expected a parse error, got {other:?}"),
        }
        let msg = err.to_string();
        assert!(msg.starts_with(&format!("gt.txt:{line}: ")), "{msg}");
    }

    #[test]
    fn untracked_boxes_are_one_box_tracks_and_write_back_as_minus_one() {
        // detect's output: every id -1, several per frame, frames out of order.
        let text = "2,-1,0,0,5,5,0.9\n1,-1,1,1,5,5,0.8\n1,-1.0,9,9,5,5,0.7\n1,3,20,20,5,5,1\n";
        let frames = parse(text).unwrap();
        let ids: Vec<Vec<u64>> = frames
            .iter()
            .map(|f| f.boxes.iter().map(|b| b.id.0).collect())
            .collect();
        let u = UNTRACKED_IDS_FROM;
        assert_eq!(ids, vec![vec![u, u + 1, 3], vec![u + 2]]);
        assert!(is_untracked(TrackId(u + 2)) && !is_untracked(TrackId(3)));
        let written = mot_to_string(&frames);
        assert_eq!(
            written.lines().filter(|l| l.starts_with("1,-1,")).count(),
            2
        );
        assert_eq!(parse(&written).unwrap(), frames);
    }

    #[test]
    fn malformed_lines_are_located() {
        check_error("1,1,0,0,1,1\n1,2,0,0,1\n", 2, "line");
        check_error("1,1,0,0,1,1,1,1,1,1,1\n", 1, "line");
        check_error("0,1,0,0,1,1\n", 1, "column 1 (frame)");
        check_error("x,1,0,0,1,1\n", 1, "column 1 (frame)");
        check_error("1,-2,0,0,1,1\n", 1, "column 2 (id)");
        check_error("1,9223372036854775808,0,0,1,1\n", 1, "column 2 (id)");
        check_error("1,1,abc,0,1,1\n", 1, "column 3 (x)");
        check_error("1,1,0,nan,1,1\n", 1, "column 4 (y)");
        check_error("1,1,0,0,-1,1\n", 1, "column 5 (w)");
        check_error("1,1,0,0,1,-2\n", 1, "column 6 (h)");
        check_error("1,1,0,0,1,1,inf\n", 1, "column 7 (conf)");
        check_error(
            "\n1,1,0,0,1,1\n2,1,0,0,1,1\n1,1,5,5,1,1\n",
            4,
            "column 2 (id)",
        );
    }
}
