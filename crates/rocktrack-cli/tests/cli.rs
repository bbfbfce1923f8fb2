//! Integration tests of the `rocktrack` binary: each subcommand on small inputs, checking
//! output content, and the bad-input table (exit code 2, a one-line message naming the
//! problem, no output file left behind).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rocktrack"))
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures")
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run rocktrack")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Asserts exit code 2 and a single-line message containing every `needle`.
#[track_caller]
fn assert_bad_input(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one-line message expected: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "message {err:?} lacks {n:?}");
    }
}

/// A 4-frame synthetic SEEKER sequence, rendered once for all tests.
fn sequence() -> &'static Path {
    static SEQ: OnceLock<PathBuf> = OnceLock::new();
    SEQ.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli-seeker4");
        if !dir.join("gt/gt.txt").exists() {
            let o = run(&[
                "synth",
                "--preset",
                "seeker",
                "--frames",
                "4",
                "--seed",
                "3",
                "-o",
                dir.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "synth failed: {}", stderr(&o));
        }
        dir
    })
}

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_dir_all(&p);
    p
}

#[test]
fn synth_writes_a_mot_sequence() {
    let seq = sequence();
    let info = std::fs::read_to_string(seq.join("seqinfo.ini")).unwrap();
    assert!(info.contains("seqLength=4"), "{info}");
    assert!(
        info.contains("imWidth=512") && info.contains("imHeight=384"),
        "{info}"
    );
    assert_eq!(std::fs::read_dir(seq.join("img1")).unwrap().count(), 4);
    let gt = std::fs::read_to_string(seq.join("gt/gt.txt")).unwrap();
    assert!(gt.lines().count() >= 4, "few annotations: {gt}");
    assert!(seq.join("scene.toml").exists());
}

#[test]
fn track_output_is_read_back_by_eval() {
    let seq = sequence();
    let out = tmp("pred.txt");
    let o = run(&[
        "track",
        "--pipeline",
        "saliency",
        "--quiet",
        seq.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    let frames = rocktrack_io::parse_mot(&text, &out).expect("MOT text py-motmetrics reads");
    assert!(!frames.is_empty());
    assert!(frames.iter().all(|f| (1..=4).contains(&f.frame.get())));
    // Every row has the ten MOTChallenge columns with a real track id.
    for line in text.lines() {
        let cols: Vec<&str> = line.split(',').collect();
        assert_eq!(cols.len(), 10, "{line}");
        assert!(cols[1].parse::<u64>().is_ok(), "{line}");
    }
    let gt = seq.join("gt/gt.txt");
    let e = run(&[
        "eval",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        out.to_str().unwrap(),
        "--metrics",
        "paper,clear,identity,hota",
    ]);
    assert!(e.status.success(), "{}", stderr(&e));
    let report = stdout(&e);
    for col in ["N-MODA", "MOTA", "Avg Tp/Img", "TPR", "IDF1", "HOTA"] {
        assert!(report.contains(col), "{report}");
    }
    let j = run(&[
        "eval",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        out.to_str().unwrap(),
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&stdout(&j)).expect("json report");
    let n_moda = v["combined"]["paper"]["n_moda"].as_f64().unwrap();
    assert!(n_moda <= 1.0);
}

#[test]
fn eval_of_ground_truth_against_itself_is_perfect() {
    let gt = sequence().join("gt/gt.txt");
    let o = run(&[
        "eval",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        gt.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let seq = &v["combined"];
    assert_eq!(seq["paper"]["n_moda"].as_f64(), Some(1.0));
    assert_eq!(seq["paper"]["mota"].as_f64(), Some(1.0));
    assert_eq!(seq["identity"]["idf1"].as_f64(), Some(1.0));
}

#[test]
fn detect_formats_by_extension() {
    let seq = sequence();
    for (name, check) in [
        ("d.csv", "frame,id,x,y,w,h,conf,area,cx,cy"),
        ("d.jsonl", "\"frame\":"),
    ] {
        let out = tmp(name);
        let o = run(&[
            "detect",
            "--pipeline",
            "shape",
            seq.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains(check), "{text}");
    }
    // Untracked detections carry id -1 in MOT text.
    let out = tmp("d.txt");
    let o = run(&[
        "detect",
        "--pipeline",
        "shape",
        seq.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.lines().all(|l| l.split(',').nth(1) == Some("-1")),
        "{text}"
    );
}

#[test]
fn detect_takes_stills_of_mixed_sizes_but_track_does_not() {
    let dir = tmp("mixed");
    std::fs::create_dir_all(&dir).unwrap();
    let seq = sequence();
    std::fs::copy(seq.join("img1/000001.png"), dir.join("a.png")).unwrap();
    std::fs::copy(
        fixtures().join("datasets/marsdata/images/img_538.png"),
        dir.join("b.png"),
    )
    .unwrap();
    let out = tmp("mixed.txt");
    let o = run(&[
        "detect",
        "--pipeline",
        "shape",
        dir.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = run(&[
        "track",
        "--pipeline",
        "shape",
        dir.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(&t, &["b.png", "x"]);
}

#[test]
fn saliency_writes_the_figures() {
    let img = sequence().join("img1/000002.png");
    let out = tmp("sal");
    let o = run(&[
        "saliency",
        img.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "saliency_overlay.png",
        "saliency_map.png",
        "conspicuity_intensity.png",
        "conspicuity_colour.png",
        "conspicuity_orientation.png",
        "roi_mask.png",
        "rois.png",
    ] {
        let frame = rocktrack_io::read_frame(&out.join(f), &Default::default()).unwrap();
        assert!(frame.width() > 0, "{f}");
    }
    let roi = rocktrack_io::read_frame(&out.join("rois.png"), &Default::default()).unwrap();
    assert_eq!(roi.dim(), (384, 512));
    assert!(stdout(&o).contains("otsu level"));
}

#[test]
fn render_draws_every_frame() {
    let seq = sequence();
    let out = tmp("overlay");
    let gt = seq.join("gt/gt.txt");
    let o = run(&[
        "render",
        "--pred",
        gt.to_str().unwrap(),
        seq.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let drawn = rocktrack_io::read_frame(&out.join("000001.png"), &Default::default()).unwrap();
    let plain =
        rocktrack_io::read_frame(&seq.join("img1/000001.png"), &Default::default()).unwrap();
    assert_eq!(drawn.dim(), plain.dim());
    assert_ne!(drawn, plain, "boxes must change the picture");
    assert_eq!(std::fs::read_dir(&out).unwrap().count(), 4);
}

#[test]
fn help_shows_examples() {
    let o = run(&["--help"]);
    assert!(stdout(&o).contains("Examples:"));
    let o = run(&["track", "--help"]);
    assert!(stdout(&o).contains("Example:"));
}

// ---- the bad-input table ----

#[test]
fn missing_path() {
    let out = tmp("none.txt");
    let o = run(&["detect", "/no/such/dir", "-o", out.to_str().unwrap()]);
    assert_bad_input(&o, &["/no/such/dir"]);
    assert!(!out.exists());
}

#[test]
fn directory_without_images() {
    let dir = tmp("empty-dir");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("notes.txt"), "no images here").unwrap();
    let out = tmp("e.txt");
    let o = run(&["detect", dir.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_bad_input(&o, &["empty-dir"]);
    assert!(!out.exists());
}

#[test]
fn corrupt_truncated_and_empty_images() {
    let dir = tmp("bad-images");
    std::fs::create_dir_all(&dir).unwrap();
    let good = std::fs::read(sequence().join("img1/000001.png")).unwrap();
    let cases = [
        ("truncated.png", good[..good.len() / 3].to_vec()),
        (
            "corrupt.png",
            b"\x89PNG\r\n\x1a\nthis is not a png".to_vec(),
        ),
        ("empty.png", Vec::new()),
        ("unsupported.png", b"GIF89a not really".to_vec()),
    ];
    for (name, bytes) in cases {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let out = tmp("bad.txt");
        let o = run(&[
            "detect",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_bad_input(&o, &[name]);
        assert!(!out.exists(), "{name}");
    }
}

#[test]
fn frames_of_different_sizes() {
    let dir = tmp("sizes");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(sequence().join("img1/000001.png"), dir.join("f1.png")).unwrap();
    std::fs::copy(
        fixtures().join("datasets/marsdata/images/img_538.png"),
        dir.join("f2.png"),
    )
    .unwrap();
    let out = tmp("sizes.txt");
    let o = run(&["track", dir.to_str().unwrap(), "-o", out.to_str().unwrap()]);
    assert_bad_input(&o, &["f2.png"]);
    assert!(!out.exists());
}

#[test]
fn image_over_the_pixel_limit() {
    let img = sequence().join("img1/000001.png");
    let out = tmp("big.txt");
    let o = run(&[
        "detect",
        "--max-pixels",
        "1000",
        img.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["000001.png"]);
    assert!(!out.exists());
}

#[test]
fn malformed_mot_line() {
    let bad = tmp("bad-gt.txt");
    std::fs::write(
        &bad,
        "1,1,10,10,5,5,1,-1,-1,-1\n2,1,ten,10,5,5,1,-1,-1,-1\n",
    )
    .unwrap();
    let gt = sequence().join("gt/gt.txt");
    let o = run(&[
        "eval",
        "--gt",
        gt.to_str().unwrap(),
        "--pred",
        bad.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["bad-gt.txt", ":2"]);
}

#[test]
fn unknown_toml_key_and_wrong_type() {
    let img = sequence().join("img1/000001.png");
    let cfg = tmp("unknown.toml");
    std::fs::write(&cfg, "detector = \"shape\"\n\n[shape]\ntial = 0.05\n").unwrap();
    let out = tmp("u.txt");
    let o = run(&[
        "detect",
        "--config",
        cfg.to_str().unwrap(),
        img.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["unknown.toml:4", "tial"]);
    assert!(!out.exists());

    let cfg = tmp("wrongtype.toml");
    std::fs::write(
        &cfg,
        "detector = \"shape\"\n[shape]\nmax_blobs = \"eight\"\n",
    )
    .unwrap();
    let o = run(&[
        "detect",
        "--config",
        cfg.to_str().unwrap(),
        img.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["wrongtype.toml:3", "max_blobs"]);
    assert!(!out.exists());
}

#[test]
fn out_of_range_parameters() {
    let img = sequence().join("img1/000001.png");
    let out = tmp("r.txt");
    let o = run(&[
        "detect",
        "--pipeline",
        "shape",
        "--tail-fraction",
        "0.6",
        img.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["0.6"]);
    let o = run(&[
        "track",
        "--pipeline",
        "saliency",
        "--gate-px",
        "-5",
        img.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["-5"]);
    assert!(!out.exists());
}

#[test]
fn unwritable_output_path() {
    let img = sequence().join("img1/000001.png");
    let o = run(&[
        "detect",
        img.to_str().unwrap(),
        "-o",
        "/proc/rocktrack/not/here.txt",
    ]);
    assert_bad_input(&o, &["/proc/rocktrack/not/here.txt"]);
}
