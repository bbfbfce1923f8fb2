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

/// An archive under `root`: two copies of the SEEKER sequence (MOTChallenge folders), a
/// folder with one of its frames and an image list of two of them.
fn make_archive(root: &Path) {
    let seq = sequence();
    for name in ["sol2/seq", "sol10/seq"] {
        let d = root.join(name);
        std::fs::create_dir_all(d.join("img1")).unwrap();
        std::fs::copy(seq.join("seqinfo.ini"), d.join("seqinfo.ini")).unwrap();
        for e in std::fs::read_dir(seq.join("img1")).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, d.join("img1").join(p.file_name().unwrap())).unwrap();
        }
    }
    let stills = root.join("stills");
    std::fs::create_dir_all(&stills).unwrap();
    std::fs::copy(seq.join("img1/000001.png"), stills.join("a.png")).unwrap();
    std::fs::write(
        root.join("picks.lst"),
        "sol2/seq/img1/000003.png\nsol2/seq/img1/000002.png\n",
    )
    .unwrap();
}

/// [`make_archive`] under `<name>-root` and its manifest `<name>-manifest.jsonl`.
fn archive_with_manifest(name: &str) -> (PathBuf, PathBuf) {
    let root = tmp(&format!("{name}-root"));
    make_archive(&root);
    let manifest = tmp(&format!("{name}-manifest.jsonl"));
    let o = run(&[
        "manifest",
        root.to_str().unwrap(),
        "-o",
        manifest.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    (root, manifest)
}

#[test]
fn manifest_lists_the_sequences_of_an_archive() {
    let (root, out) = archive_with_manifest("archive");
    let again = tmp("archive-again.jsonl");
    let o = run(&[
        "manifest",
        root.to_str().unwrap(),
        "-o",
        again.to_str().unwrap(),
    ]);
    assert_eq!(std::fs::read(&again).unwrap(), std::fs::read(&out).unwrap());
    assert!(
        stderr(&o).contains("4 sequences, 11 frames"),
        "{}",
        stderr(&o)
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let ids: Vec<String> = text
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            assert_eq!(
                (v["width"].as_u64(), v["height"].as_u64()),
                (Some(512), Some(384))
            );
            format!(
                "{}:{}:{}",
                v["id"].as_str().unwrap(),
                v["kind"].as_str().unwrap(),
                v["frames"]
            )
        })
        .collect();
    assert_eq!(
        ids,
        [
            "picks.lst:list:2",
            "sol2/seq:mot:4",
            "sol10/seq:mot:4",
            "stills:frames:1"
        ]
    );
    // The same bytes on standard output.
    let o = run(&["manifest", root.to_str().unwrap()]);
    assert_eq!(stdout(&o), text);

    // Bad roots: exit 2, one line, nothing written.
    let none = tmp("archive-none.jsonl");
    let empty = tmp("archive-empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = run(&[
        "manifest",
        empty.to_str().unwrap(),
        "-o",
        none.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["no image files"]);
    let o = run(&[
        "manifest",
        out.to_str().unwrap(),
        "-o",
        none.to_str().unwrap(),
    ]);
    assert_bad_input(&o, &["not a folder"]);
    assert!(!none.exists());
}

/// Every file below `dir` with its bytes, by relative path.
fn tree(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.push((rel, std::fs::read(&p).unwrap()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn sharded_track_runs_equal_one_run_and_skip_finished_sequences() {
    let (root, manifest) = archive_with_manifest("shard");
    let (r, m) = (root.to_str().unwrap(), manifest.to_str().unwrap());
    let track = |shard: &str, out: &Path| {
        bin()
            .args(["--quiet", "track", "--pipeline", "shape", "--manifest", m])
            .args(["--shard", shard, r, "-o", out.to_str().unwrap()])
            .spawn()
            .unwrap()
    };
    let whole = tmp("shard-whole");
    assert!(track("0/1", &whole).wait().unwrap().success());
    // Four shards as four concurrent processes into one folder.
    let parts = tmp("shard-parts");
    let kids: Vec<_> = (0..4).map(|i| track(&format!("{i}/4"), &parts)).collect();
    for mut k in kids {
        assert!(k.wait().unwrap().success());
    }
    let t = tree(&whole);
    let names: Vec<&str> = t.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "picks.lst.done",
            "picks.lst.txt",
            "sol10/seq.done",
            "sol10/seq.txt",
            "sol2/seq.done",
            "sol2/seq.txt",
            "stills.done",
            "stills.txt"
        ]
    );
    assert_eq!(tree(&parts), t, "the union of the shards equals one run");
    // Equal to tracking the sequence directly.
    let direct = tmp("shard-direct.txt");
    let o = run(&[
        "--quiet",
        "track",
        "--pipeline",
        "shape",
        &format!("{r}/sol2/seq"),
        "-o",
    ]
    .into_iter()
    .chain([direct.to_str().unwrap()])
    .collect::<Vec<_>>());
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&direct).unwrap(),
        std::fs::read(whole.join("sol2/seq.txt")).unwrap()
    );

    // A re-run skips every finished sequence; a removed output is run again.
    std::fs::remove_file(whole.join("stills.txt")).unwrap();
    let o = bin()
        .args([
            "track",
            "--pipeline",
            "shape",
            "--manifest",
            m,
            "--shard",
            "env/1",
            r,
            "-o",
        ])
        .arg(&whole)
        .env("SLURM_ARRAY_TASK_ID", "0")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("1 sequences run, 3 already done"),
        "{}",
        stderr(&o)
    );
    assert_eq!(tree(&whole), t);
    // Other options are another run: nothing is skipped.
    let o = run(&[
        "track",
        "--pipeline",
        "shape",
        "--set",
        "shape.tail=0.1",
        "--manifest",
        m,
        r,
        "-o",
    ]
    .into_iter()
    .chain([whole.to_str().unwrap()])
    .collect::<Vec<_>>());
    assert!(
        stderr(&o).contains("4 sequences run, 0 already done"),
        "{}",
        stderr(&o)
    );

    // Bad shard specs and a changed archive: exit 2, one line, nothing written.
    let none = tmp("shard-none");
    for spec in ["5/4", "0/0", "a/b"] {
        let o = run(&[
            "track",
            "--manifest",
            m,
            "--shard",
            spec,
            r,
            "-o",
            none.to_str().unwrap(),
        ]);
        assert_bad_input(&o, &["--shard", spec]);
    }
    std::fs::copy(root.join("stills/a.png"), root.join("stills/b.png")).unwrap();
    let o = run(&["track", "--manifest", m, r, "-o", none.to_str().unwrap()]);
    assert_bad_input(
        &o,
        &["shard-manifest.jsonl:4", "\"stills\"", "file list changed"],
    );
    std::fs::remove_dir_all(root.join("sol10")).unwrap();
    let o = run(&["track", "--manifest", m, r, "-o", none.to_str().unwrap()]);
    assert_bad_input(
        &o,
        &["shard-manifest.jsonl:3", "\"sol10/seq\"", "not found"],
    );
    assert!(!none.exists());
}

/// The command lines of `docs/scale-out.md`'s Slurm and Kubernetes recipes (the lines that
/// run `rocktrack ... --shard env/N`), as argument lists after `rocktrack`.
fn recipe_commands() -> Vec<Vec<String>> {
    let doc = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/scale-out.md"),
    )
    .unwrap();
    doc.lines()
        .map(|l| l.trim().trim_start_matches("- "))
        .filter(|l| l.starts_with("rocktrack ") && l.contains("--shard env/"))
        .map(|l| {
            l.split_whitespace()
                .skip(1)
                .map(|w| w.trim_matches('"').to_string())
                .collect()
        })
        .collect()
}

#[test]
fn scale_out_recipes_run_as_documented() {
    let cmds = recipe_commands();
    assert_eq!(cmds.len(), 2, "one Slurm and one Kubernetes command line");
    let (root, manifest) = archive_with_manifest("recipe");
    let whole = tmp("recipe-whole");
    let o = run(&[
        "--quiet",
        "track",
        "--pipeline",
        "saliency",
        "--manifest",
        manifest.to_str().unwrap(),
        root.to_str().unwrap(),
        "-o",
        whole.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for (cmd, var) in cmds
        .iter()
        .zip(["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"])
    {
        let out = tmp(&format!("recipe-{var}"));
        let n: usize = cmd
            .iter()
            .find_map(|a| a.strip_prefix("env/"))
            .unwrap()
            .parse()
            .unwrap();
        let args: Vec<String> = cmd
            .iter()
            .map(|a| match a.as_str() {
                "$SLURM_CPUS_PER_TASK" => "1".to_string(),
                "manifest.jsonl" => manifest.display().to_string(),
                "/data/archive" => root.display().to_string(),
                "/data/out" => out.display().to_string(),
                _ => a.clone(),
            })
            .collect();
        for i in 0..n {
            let o = bin()
                .args(&args)
                .env_remove("SLURM_ARRAY_TASK_ID")
                .env_remove("JOB_COMPLETION_INDEX")
                .env(var, i.to_string())
                .output()
                .unwrap();
            assert!(o.status.success(), "{var}={i}: {}", stderr(&o));
        }
        assert_eq!(
            tree(&out),
            tree(&whole),
            "{var}: the array's outputs equal one run"
        );
    }
}
