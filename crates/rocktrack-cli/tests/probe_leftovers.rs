//! CLI integration tests for the last cases of the reliability probe (issue 21): detect's
//! untracked output read back by `eval` and `render`, a sequence mixing grey and colour
//! frames, and `eval` folders whose sequence files do not match.

use std::path::{Path, PathBuf};

use rocktrack_core::{Frame, Plane, RgbFrame};

mod support;

use support::{assert_bad_input, assert_ok, bin, run, s, stderr};

/// A fresh, empty scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    support::scratch("probe_leftovers", name)
}

/// A 3-frame 96 × 64 synthetic sequence (ground truth with ids) at `dir/seq`.
fn small_seq(dir: &Path) -> PathBuf {
    let params = dir.join("small.toml");
    std::fs::write(&params, "[image]\nwidth = 96\nheight = 64\n").unwrap();
    let out = dir.join("seq");
    assert_ok(&run(&[
        "synth",
        "-q",
        "--preset",
        "lab",
        "--frames",
        "3",
        "--params",
        s(&params),
        "-o",
        s(&out),
    ]));
    out
}

#[test]
fn detect_output_with_id_minus_one_is_read_by_eval_and_render() {
    let dir = scratch("untracked");
    let seq = small_seq(&dir);
    let det = dir.join("det.txt");
    assert_ok(&run(&["detect", "-q", s(&seq), "-o", s(&det)]));
    let text = std::fs::read_to_string(&det).unwrap();
    assert!(
        text.lines().all(|l| l.split(',').nth(1) == Some("-1")),
        "{text}"
    );
    // Handwritten files as well, so that the test does not depend on what the detector finds:
    // two untracked boxes in frame 1, one on a ground-truth box; then detect's own lines.
    let gt = dir.join("gt.txt");
    std::fs::write(
        &gt,
        "1,1,10,10,20,20,1,-1,-1,-1\n2,1,12,10,20,20,1,-1,-1,-1\n",
    )
    .unwrap();
    let hand = dir.join("hand.txt");
    std::fs::write(
        &hand,
        format!("1,-1,10,10,20,20,0.9,-1,-1,-1\n1,-1,60,40,5,5,0.5,-1,-1,-1\n{text}"),
    )
    .unwrap();
    for pred in [&det, &hand] {
        let o = run(&[
            "eval",
            "--format",
            "json",
            "--metrics",
            "paper,clear,identity,hota,ap",
            "--gt",
            s(&gt),
            "--pred",
            s(pred),
        ]);
        assert_ok(&o);
        let err = stderr(&o);
        assert!(err.contains("id -1 (untracked)"), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        // --quiet drops the note, as it drops every other note.
        let o = run(&["eval", "-q", "--gt", s(&gt), "--pred", s(pred)]);
        assert_ok(&o);
        assert_eq!(stderr(&o), "");
    }
    // The handwritten box on the ground truth is a true positive of the paper metrics.
    let o = run(&[
        "eval",
        "-q",
        "--metrics",
        "paper",
        "--gt",
        s(&gt),
        "--pred",
        s(&hand),
    ]);
    assert_ok(&o);
    let table = String::from_utf8_lossy(&o.stdout);
    let row = table
        .lines()
        .find(|l| l.starts_with("gt "))
        .unwrap_or_default();
    // Avg Tp/Img over frames 1..2 (plus detect's frames): positive.
    let tp: f64 = row
        .split('|')
        .nth(3)
        .unwrap_or("0")
        .trim()
        .parse()
        .unwrap_or(0.0);
    assert!(tp > 0.0, "{table}");
    let ren = dir.join("ren");
    assert_ok(&run(&[
        "render",
        "-q",
        "--pred",
        s(&hand),
        s(&seq),
        "-o",
        s(&ren),
    ]));
    assert_eq!(std::fs::read_dir(&ren).unwrap().count(), 3);
    // Tracked ids are unchanged: no note for the ground truth scored against itself.
    let o = run(&["eval", "-q", "--gt", s(&gt), "--pred", s(&gt)]);
    assert_ok(&o);
    assert!(stderr(&o).is_empty(), "{}", stderr(&o));
}

#[test]
fn a_sequence_mixing_grey_and_colour_frames_is_refused_naming_the_first_other_frame() {
    let dir = scratch("mixed");
    let img = dir.join("img1");
    std::fs::create_dir_all(&img).unwrap();
    let plane = || Plane::from_shape_fn((32, 48), |(y, x)| ((x * 5 + y * 3) % 256) as f32);
    let rgb = || Frame::Rgb(RgbFrame::new(plane(), plane(), plane()).unwrap());
    let grey = || Frame::Grey(plane());
    for (k, f) in [rgb(), rgb(), grey(), rgb(), grey()].iter().enumerate() {
        let p = img.join(format!("{:06}.png", k + 1));
        rocktrack_io::write_frame(&p, f, rocktrack_io::BitDepth::Eight).unwrap();
    }
    for threads in ["1", "2"] {
        let out = dir.join("t.txt");
        let o = run(&["--threads", threads, "track", "-q", s(&dir), "-o", s(&out)]);
        assert_bad_input(&o, &["000003.png", "grey", "000001.png", "colour"]);
        assert!(!out.exists());
        let o = run(&["--threads", threads, "detect", "-q", s(&img), "-o", s(&out)]);
        assert_bad_input(&o, &["000003.png"]);
    }
    // All grey is fine.
    for k in [1, 2, 4] {
        let p = img.join(format!("{:06}.png", k));
        rocktrack_io::write_frame(&p, &grey(), rocktrack_io::BitDepth::Eight).unwrap();
    }
    assert_ok(&run(&[
        "detect",
        "-q",
        s(&img),
        "-o",
        s(&dir.join("d.txt")),
    ]));
}

#[test]
fn eval_folders_refuse_unmatched_sequence_files() {
    let dir = scratch("unmatched");
    let (gt, pred) = (dir.join("gt"), dir.join("pred"));
    let line = "1,1,10,10,20,20,1,-1,-1,-1\n";
    for name in ["seqA", "seqB"] {
        std::fs::create_dir_all(gt.join(name).join("gt")).unwrap();
        std::fs::write(gt.join(name).join("gt/gt.txt"), line).unwrap();
    }
    std::fs::create_dir_all(&pred).unwrap();
    for name in ["seqA", "seqB", "seqC"] {
        std::fs::write(pred.join(format!("{name}.txt")), line).unwrap();
    }
    // Not prediction files: hidden, or not *.txt.
    std::fs::write(pred.join(".seqD.txt"), line).unwrap();
    std::fs::write(pred.join("notes.md"), "x").unwrap();
    let o = run(&["eval", "-q", "--gt", s(&gt), "--pred", s(&pred)]);
    assert_bad_input(&o, &["seqC.txt", "no ground-truth sequence"]);
    let report = dir.join("r.txt");
    let o = run(&[
        "eval",
        "-q",
        "--gt",
        s(&gt),
        "--pred",
        s(&pred),
        "-o",
        s(&report),
    ]);
    assert_bad_input(&o, &["seqC.txt"]);
    assert!(!report.exists());
    std::fs::remove_file(pred.join("seqC.txt")).unwrap();
    std::fs::remove_file(pred.join("seqB.txt")).unwrap();
    let o = run(&["eval", "-q", "--gt", s(&gt), "--pred", s(&pred)]);
    assert_bad_input(&o, &["seqB.txt", "no predictions"]);
    std::fs::write(pred.join("seqB.txt"), line).unwrap();
    let o = run(&["eval", "-q", "--gt", s(&gt), "--pred", s(&pred)]);
    assert_ok(&o);
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("seqA") && table.contains("seqB"), "{table}");
}

#[test]
fn eval_into_a_closed_pipe_exits_cleanly() {
    let dir = scratch("pipe");
    let gt = dir.join("gt.txt");
    let text: String = (1..=3000)
        .map(|f| format!("{f},1,10,10,20,20,1,-1,-1,-1\n"))
        .collect();
    std::fs::write(&gt, text).unwrap();
    let mut child = bin()
        .args([
            "eval",
            "-q",
            "--format",
            "json",
            "--gt",
            s(&gt),
            "--pred",
            s(&gt),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before the (multi-megabyte) report is written, as `| head` does.
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = stderr(&o);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(o.status.code(), Some(0), "{err}");
}
