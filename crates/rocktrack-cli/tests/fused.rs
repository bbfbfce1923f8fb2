//! Integration tests of `--pipeline fused`: the verifier model and camera mask refusals (exit
//! code 2, one line naming the file, no output written) and the contracts of its output
//! (confidences in every format, track ids, the shape tracker, thread-count independence, the
//! static mask).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use rocktrack_core::Mask;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rocktrack"))
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run rocktrack")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().expect("temp paths are UTF-8")
}

/// A 6-frame synthetic LAB sequence (640×480), rendered once for all tests.
fn sequence() -> &'static Path {
    static SEQ: OnceLock<PathBuf> = OnceLock::new();
    SEQ.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fused-lab6");
        if !dir.join("gt/gt.txt").exists() {
            let o = run(&["synth", "--preset", "lab", "--frames", "6", "-o", s(&dir)]);
            assert!(o.status.success(), "synth failed: {}", stderr(&o));
        }
        dir
    })
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fused");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

/// Runs `rocktrack <args..> -o out` and returns the output text (asserting success).
fn output_of(args: &[&str], out: &Path) -> String {
    let mut all: Vec<&str> = args.to_vec();
    all.extend(["-o", s(out)]);
    let o = run(&all);
    assert!(o.status.success(), "{all:?} failed: {}", stderr(&o));
    std::fs::read_to_string(out).unwrap()
}

/// Asserts exit code 2, a single-line message naming `file` (and every other needle), and that
/// `out` was not written.
#[track_caller]
fn assert_refused(o: &Output, file: &Path, needles: &[&str], out: &Path) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    let name = file.file_name().unwrap().to_str().unwrap();
    assert!(err.contains(name), "message {err:?} does not name {name}");
    for n in needles {
        assert!(err.contains(n), "message {err:?} lacks {n:?}");
    }
    assert!(!out.exists(), "{} was written", out.display());
}

/// One parsed MOT row: frame, id, box, confidence.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    frame: u32,
    id: i64,
    bbox: [f64; 4],
    conf: f64,
}

fn mot_rows(text: &str) -> Vec<Row> {
    text.lines()
        .map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            assert_eq!(f.len(), 10, "MOT row {line:?}");
            assert_eq!(&f[7..], ["-1", "-1", "-1"], "{line:?}");
            let num = |i: usize| f[i].parse::<f64>().unwrap_or_else(|_| panic!("{line:?}"));
            Row {
                frame: f[0].parse().unwrap(),
                id: f[1].parse().unwrap(),
                bbox: [num(2), num(3), num(4), num(5)],
                conf: num(6),
            }
        })
        .collect()
}

/// The fused detections of the sequence (MOT text), computed once.
fn detections() -> &'static str {
    static DETS: OnceLock<String> = OnceLock::new();
    DETS.get_or_init(|| {
        let out = tmp("detect.txt");
        output_of(
            &["detect", "--pipeline", "fused", "--quiet", s(sequence())],
            &out,
        )
    })
}

/// Asserts the confidences are the verifier's: in [0, 1], at least the reporting threshold
/// (0.5), and not all equal to 1 (the paper detectors' constant).
#[track_caller]
fn assert_verifier_confidences(conf: &[f64]) {
    assert!(!conf.is_empty(), "no detections");
    for &c in conf {
        assert!((0.5..=1.0).contains(&c), "confidence {c} outside [0.5, 1]");
    }
    assert!(conf.iter().any(|&c| c < 1.0), "every confidence is 1");
    let mut distinct = conf.to_vec();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup();
    assert!(distinct.len() > 1, "a single confidence value {distinct:?}");
}

#[test]
fn missing_model_file() {
    let model = tmp("no-such-model.json");
    let out = tmp("missing-model.txt");
    let o = run(&[
        "detect",
        "--pipeline",
        "fused",
        "--model",
        s(&model),
        s(sequence()),
        "-o",
        s(&out),
    ]);
    assert_refused(&o, &model, &["cannot read"], &out);
}

#[test]
fn corrupt_model_file() {
    let model = tmp("corrupt-model.json");
    let text = rocktrack_fused_model();
    // Cut the JSON in half: a syntax error.
    std::fs::write(&model, &text[..text.len() / 2]).unwrap();
    let out = tmp("corrupt-model.txt");
    let o = run(&[
        "detect",
        "--pipeline",
        "fused",
        "--model",
        s(&model),
        s(sequence()),
        "-o",
        s(&out),
    ]);
    assert_refused(&o, &model, &["not a valid verifier model"], &out);
}

#[test]
fn model_of_another_feature_set() {
    let text = rocktrack_fused_model();
    // A valid model whose first feature is one the fused detector does not compute.
    let edited = text.replacen("\"log_area\"", "\"log_area_v0\"", 1);
    assert_ne!(edited, text, "the shipped model names log_area");
    let model = tmp("other-features-model.json");
    std::fs::write(&model, edited).unwrap();
    let out = tmp("other-features.txt");
    let o = run(&[
        "detect",
        "--pipeline",
        "fused",
        "--model",
        s(&model),
        s(sequence()),
        "-o",
        s(&out),
    ]);
    assert_refused(&o, &model, &["log_area_v0"], &out);
}

#[test]
fn shipped_model_given_explicitly_gives_the_default_output() {
    let model = tmp("shipped-model.json");
    std::fs::write(&model, rocktrack_fused_model()).unwrap();
    let out = tmp("explicit-model.txt");
    let text = output_of(
        &[
            "detect",
            "--pipeline",
            "fused",
            "--quiet",
            "--model",
            s(&model),
            s(sequence()),
        ],
        &out,
    );
    assert_eq!(text, detections());
}

#[test]
fn mask_of_the_wrong_size() {
    let mask = tmp("mask-10x10.png");
    rocktrack_io::write_png_mask(&mask, Mask::from_elem((10, 10), false).view()).unwrap();
    let out = tmp("wrong-size-mask.txt");
    let o = run(&[
        "detect",
        "--pipeline",
        "fused",
        "--mask",
        s(&mask),
        s(sequence()),
        "-o",
        s(&out),
    ]);
    assert_refused(&o, &mask, &["10x10", "640x480"], &out);
}

#[test]
fn mask_that_is_not_an_image() {
    let mask = tmp("mask-not-an-image.png");
    std::fs::write(&mask, "this is not a PNG\n").unwrap();
    let out = tmp("not-an-image-mask.txt");
    let o = run(&[
        "track",
        "--pipeline",
        "fused",
        "--mask",
        s(&mask),
        s(sequence()),
        "-o",
        s(&out),
    ]);
    assert_refused(&o, &mask, &[], &out);
}

#[test]
fn detect_writes_verifier_confidences() {
    let rows = mot_rows(detections());
    let frames: std::collections::BTreeSet<u32> = rows.iter().map(|r| r.frame).collect();
    assert!(frames.iter().all(|f| (1..=6).contains(f)), "{frames:?}");
    assert!(frames.len() >= 4, "detections on only {frames:?}");
    assert!(rows.iter().all(|r| r.id == -1), "detect sets no ids");
    for r in &rows {
        let [x, y, w, h] = r.bbox;
        assert!(x >= 0.0 && y >= 0.0 && w > 0.0 && h > 0.0, "{r:?}");
        assert!(x + w <= 640.0 && y + h <= 480.0, "{r:?}");
    }
    let conf: Vec<f64> = rows.iter().map(|r| r.conf).collect();
    assert_verifier_confidences(&conf);
    // Best first within each frame (the detector's ranking is kept).
    for f in frames {
        let c: Vec<f64> = rows
            .iter()
            .filter(|r| r.frame == f)
            .map(|r| r.conf)
            .collect();
        assert!(c.windows(2).all(|p| p[0] >= p[1]), "frame {f}: {c:?}");
    }
}

#[test]
fn jsonl_and_csv_carry_the_confidence() {
    let mot = mot_rows(detections());
    let jsonl = output_of(
        &["detect", "--pipeline", "fused", "--quiet", s(sequence())],
        &tmp("detect.jsonl"),
    );
    let csv = output_of(
        &["detect", "--pipeline", "fused", "--quiet", s(sequence())],
        &tmp("detect.csv"),
    );
    let json_rows: Vec<serde_json::Value> = jsonl
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(json_rows.len(), mot.len());
    for (j, m) in json_rows.iter().zip(&mot) {
        assert_eq!(j["frame"].as_u64(), Some(u64::from(m.frame)));
        assert_eq!(j["x"].as_f64(), Some(m.bbox[0]));
        // The same value bit for bit (both are shortest round-trip forms).
        assert_eq!(j["conf"].as_f64(), Some(m.conf), "{j}");
        // Fused detections carry their Hu invariants.
        let hu = j["hu"].as_array().expect("hu invariants");
        assert_eq!(hu.len(), 7);
        assert!(hu.iter().all(|v| v.as_f64().is_some_and(f64::is_finite)));
    }
    let mut lines = csv.lines();
    // The file name comes first, and fused detections carry Hu columns.
    assert_eq!(
        lines.next(),
        Some("file,frame,id,x,y,w,h,conf,area,cx,cy,hu1,hu2,hu3,hu4,hu5,hu6,hu7")
    );
    let csv_conf: Vec<f64> = lines
        .map(|l| l.split(',').nth(7).unwrap().parse().unwrap())
        .collect();
    let mot_conf: Vec<f64> = mot.iter().map(|r| r.conf).collect();
    assert_eq!(csv_conf, mot_conf);
}

#[test]
fn track_keeps_confidences_and_sets_ids() {
    let text = output_of(
        &["track", "--pipeline", "fused", "--quiet", s(sequence())],
        &tmp("track.txt"),
    );
    let tracked = mot_rows(&text);
    let detected = mot_rows(detections());
    // Tracking changes ids only: same boxes and confidences in the same order.
    assert_eq!(tracked.len(), detected.len());
    for (t, d) in tracked.iter().zip(&detected) {
        assert_eq!((t.frame, t.bbox, t.conf), (d.frame, d.bbox, d.conf));
        assert!(t.id >= 0, "untracked row {t:?}");
    }
    for f in 1..=6 {
        let mut ids: Vec<i64> = tracked
            .iter()
            .filter(|r| r.frame == f)
            .map(|r| r.id)
            .collect();
        let n = ids.len();
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), n, "an id twice in frame {f}");
    }
    // The camera moves slowly: some rock keeps its id from one frame to the next.
    let ids_of = |f: u32| -> Vec<i64> {
        tracked
            .iter()
            .filter(|r| r.frame == f)
            .map(|r| r.id)
            .collect()
    };
    assert!(
        (1..6).any(|f| ids_of(f).iter().any(|id| ids_of(f + 1).contains(id))),
        "no id survives a frame"
    );
}

#[test]
fn shape_tracker_works_on_fused_detections() {
    let config = tmp("fused-shape.toml");
    std::fs::write(&config, "detector = \"fused\"\ntracker = \"shape\"\n").unwrap();
    let text = output_of(
        &["track", "--config", s(&config), "--quiet", s(sequence())],
        &tmp("track-shape.txt"),
    );
    let tracked = mot_rows(&text);
    let detected = mot_rows(detections());
    assert_eq!(tracked.len(), detected.len());
    for (t, d) in tracked.iter().zip(&detected) {
        assert_eq!((t.frame, t.bbox, t.conf), (d.frame, d.bbox, d.conf));
        assert!(t.id >= 0, "untracked row {t:?}");
    }
    // Hu matching links some detections across frames (ids are not all fresh).
    let n_ids = tracked
        .iter()
        .map(|r| r.id)
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    assert!(n_ids < tracked.len(), "every detection got a new id");
}

#[test]
fn output_does_not_depend_on_the_thread_count() {
    let one = output_of(
        &[
            "track",
            "--pipeline",
            "fused",
            "--quiet",
            "--threads",
            "1",
            s(sequence()),
        ],
        &tmp("threads1.txt"),
    );
    let two = output_of(
        &[
            "track",
            "--pipeline",
            "fused",
            "--quiet",
            "--threads",
            "2",
            s(sequence()),
        ],
        &tmp("threads2.txt"),
    );
    assert!(!one.is_empty());
    assert_eq!(one, two);
}

/// Fraction of `bbox` (x, y, w, h) left of column `x_split`.
fn left_fraction(bbox: [f64; 4], x_split: f64) -> f64 {
    let [x, _, w, _] = bbox;
    ((x_split.min(x + w) - x).max(0.0) / w).clamp(0.0, 1.0)
}

#[test]
fn static_mask_removes_detections_mostly_inside_it() {
    // Hardware over the left 45 % of the frame.
    let split = 288usize;
    let mask = tmp("mask-left.png");
    let m = Mask::from_shape_fn((480, 640), |(_, x)| x < split);
    rocktrack_io::write_png_mask(&mask, m.view()).unwrap();
    let unmasked = mot_rows(detections());
    let inside = |r: &Row| left_fraction(r.bbox, split as f64) > 0.5;
    assert!(
        unmasked.iter().any(inside),
        "no detection in the masked part to begin with"
    );
    let text = output_of(
        &[
            "detect",
            "--pipeline",
            "fused",
            "--quiet",
            "--mask",
            s(&mask),
            s(sequence()),
        ],
        &tmp("masked.txt"),
    );
    let masked = mot_rows(&text);
    assert!(!masked.is_empty(), "the mask removed everything");
    for r in &masked {
        assert!(!inside(r), "detection mostly inside the mask: {r:?}");
    }
    assert_verifier_confidences(&masked.iter().map(|r| r.conf).collect::<Vec<_>>());
}

/// The shipped verifier model's JSON.
fn rocktrack_fused_model() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../rocktrack-fused/model/default.json");
    std::fs::read_to_string(path).unwrap()
}
