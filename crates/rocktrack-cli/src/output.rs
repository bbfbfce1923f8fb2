//! Writing detections as MOTChallenge text, JSON lines or CSV.

use std::fmt::Write as _;
use std::path::Path;

use rocktrack_core::{Detection, FrameNumber};

use crate::OutFormat;

/// The format for `path`: `explicit` if given, else by extension.
pub(crate) fn format_for(path: &Path, explicit: Option<OutFormat>) -> OutFormat {
    explicit.unwrap_or_else(|| match path.extension().and_then(|e| e.to_str()) {
        Some("jsonl" | "json" | "ndjson") => OutFormat::Jsonl,
        Some("csv") => OutFormat::Csv,
        _ => OutFormat::Mot,
    })
}

/// Renders `frames` (detections per frame, frame numbers from 1) in `format`. Detections
/// without a track id get id `-1` (the MOTChallenge convention for untracked detections).
pub(crate) fn render(frames: &[(FrameNumber, &[Detection])], format: OutFormat) -> String {
    let mut out = String::new();
    if format == OutFormat::Csv {
        out.push_str("frame,id,x,y,w,h,conf,area,cx,cy\n");
    }
    for (frame, dets) in frames {
        for d in dets.iter() {
            let id = d.track_id.map_or(-1, |t| t.0 as i64);
            let b = &d.bbox;
            // Writing to a String cannot fail.
            let _ = match format {
                OutFormat::Mot => writeln!(
                    out,
                    "{},{id},{},{},{},{},{},-1,-1,-1",
                    frame.get(),
                    b.x,
                    b.y,
                    b.width,
                    b.height,
                    d.confidence
                ),
                OutFormat::Csv => writeln!(
                    out,
                    "{},{id},{},{},{},{},{},{},{},{}",
                    frame.get(),
                    b.x,
                    b.y,
                    b.width,
                    b.height,
                    d.confidence,
                    d.area,
                    d.centroid.x,
                    d.centroid.y
                ),
                OutFormat::Jsonl => writeln!(
                    out,
                    "{}",
                    serde_json::json!({
                        "frame": frame.get(),
                        "id": id,
                        "x": b.x, "y": b.y, "w": b.width, "h": b.height,
                        "conf": d.confidence,
                        "area": d.area,
                        "cx": d.centroid.x, "cy": d.centroid.y,
                        "hu": d.shape.map(|s| s.hu.to_vec()),
                    })
                ),
            };
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rocktrack_core::{BBox, Point, TrackId};

    #[test]
    fn formats_by_extension() {
        assert_eq!(format_for(Path::new("a.csv"), None), OutFormat::Csv);
        assert_eq!(format_for(Path::new("a.jsonl"), None), OutFormat::Jsonl);
        assert_eq!(format_for(Path::new("a.txt"), None), OutFormat::Mot);
        assert_eq!(
            format_for(Path::new("a.txt"), Some(OutFormat::Csv)),
            OutFormat::Csv
        );
    }

    #[test]
    fn mot_rows() {
        let mut d = Detection::new(
            BBox::new(1.0, 2.0, 3.0, 4.0).unwrap(),
            Point::new(2.0, 3.5),
            12.0,
        );
        let f = FrameNumber::new(5).unwrap();
        assert_eq!(
            render(&[(f, std::slice::from_ref(&d))], OutFormat::Mot),
            "5,-1,1,2,3,4,1,-1,-1,-1\n"
        );
        d.track_id = Some(TrackId(7));
        let csv = render(&[(f, std::slice::from_ref(&d))], OutFormat::Csv);
        assert_eq!(csv.lines().nth(1), Some("5,7,1,2,3,4,1,12,2,3.5"));
        let json = render(&[(f, std::slice::from_ref(&d))], OutFormat::Jsonl);
        let v: serde_json::Value = serde_json::from_str(json.trim()).unwrap();
        assert_eq!(v["id"], 7);
    }
}
