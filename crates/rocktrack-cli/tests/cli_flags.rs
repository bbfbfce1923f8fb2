//! Every flag of every subcommand either changes the output in a test here or is refused in a
//! test here (issue 22, item 3: the command line never ignores what was typed).
//!
//! The flags are not listed by hand: `every_flag_has_a_case` reads them from `rocktrack --help`
//! and `rocktrack <subcommand> --help`, so a new flag without a case here fails the test, and
//! `help_names_every_default` checks that each flag taking a value says what it defaults to.

mod support;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;
use support::{assert_bad_input, assert_ok, run, s, scratch, stderr};

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The shared inputs: a 3-frame synthetic Lab sequence, its saliency tracks and detections,
/// a tiny experiment and a tiny training spec.
struct Fixture {
    root: PathBuf,
    seq: PathBuf,
    frame: PathBuf,
    gt: PathBuf,
    tracks: PathBuf,
    dets: PathBuf,
    experiment: PathBuf,
    experiment_no_sweep: PathBuf,
    train: PathBuf,
    /// Two frames of 12-bit grey samples in 16-bit PNGs (as rover cameras write them).
    twelve: PathBuf,
}

fn fx() -> &'static Fixture {
    static FX: OnceLock<Fixture> = OnceLock::new();
    FX.get_or_init(|| {
        let root = scratch("cli_flags", "fixture");
        let seq = root.join("archive/lab3");
        std::fs::create_dir_all(seq.parent().unwrap()).unwrap();
        assert_ok(&run(&[
            "synth", "-q", "--preset", "lab", "--frames", "3", "-o", s(&seq),
        ]));
        let tracks = root.join("tracks.txt");
        assert_ok(&run(&["track", "-q", s(&seq), "-o", s(&tracks)]));
        let dets = root.join("dets.txt");
        assert_ok(&run(&["detect", "-q", s(&seq), "-o", s(&dets)]));
        let experiment = root.join("tiny.toml");
        let body = "[dataset]\nkind = \"synth\"\npreset = \"lab\"\nseed = 1\nframes = 3\n\n\
                    [pipeline]\ndetector = \"shape\"\n";
        std::fs::write(
            &experiment,
            format!("{body}\n[sweep]\nkey = \"pipeline.shape.tail\"\nvalues = [0.02, 0.15]\n"),
        )
        .unwrap();
        let experiment_no_sweep = root.join("tiny-no-sweep.toml");
        std::fs::write(&experiment_no_sweep, body).unwrap();
        // Fill the shared dataset cache once (cases run in parallel).
        let cache = root.join("cache");
        assert_ok(&run(&[
            "experiment", "-q", s(&experiment_no_sweep), "--cache", s(&cache),
        ]));
        let train = root.join("train.toml");
        std::fs::write(
            &train,
            "folds = 2\n[gbdt]\nn_trees = 3\n\n\
             [[datasets]]\nname = \"a\"\ndataset = { kind = \"synth\", preset = \"lab\", seed = 1000, frames = 2 }\n\n\
             [[datasets]]\nname = \"b\"\ndataset = { kind = \"synth\", preset = \"lab\", seed = 1001, frames = 2 }\n",
        )
        .unwrap();
        let twelve = root.join("twelve");
        std::fs::create_dir_all(&twelve).unwrap();
        let frame = seq.join("img1/000001.png");
        let rgb = rocktrack_io::read_frame(&frame, &Default::default())
            .unwrap()
            .to_rgb();
        // 8-bit value v becomes the 12-bit sample 16·v, written as round(257·v') = 16·v.
        let grey = (&rgb.r() + &rgb.g() + rgb.b()).mapv(|v| (v / 3.0).round() * 16.0 / 257.0);
        for name in ["a.png", "b.png"] {
            rocktrack_io::write_png_plane(&twelve.join(name), grey.view(), rocktrack_io::BitDepth::Sixteen)
                .unwrap();
        }
        Fixture {
            twelve,
            frame,
            gt: seq.join("gt/gt.txt"),
            root,
            seq,
            tracks,
            dets,
            experiment,
            experiment_no_sweep,
            train,
        }
    })
}

/// An output path for runs that must be refused before writing anything.
const NOWHERE: &str = concat!(env!("CARGO_TARGET_TMPDIR"), "/cli_flags/refused/out");

/// A fresh scratch folder for one case (cases run in parallel: each call gets its own).
fn dir(case: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    scratch(
        "cli_flags",
        &format!("{case}-{}", N.fetch_add(1, Ordering::Relaxed)),
    )
}

/// Runs `args` (asserting success) and returns stdout plus the text (or, for a folder, the
/// listing and byte sizes) of `out`.
#[track_caller]
fn result(args: &[&str], out: &Path) -> String {
    let o = run(args);
    assert_ok(&o);
    let mut text = stdout(&o).replace(s(out), "<OUT>");
    if out.is_file() {
        text.push_str(&String::from_utf8_lossy(&std::fs::read(out).unwrap()));
    } else if out.is_dir() {
        text.push_str(&listing(out));
    }
    text
}

/// Every file under `dir` (recursively, sorted) with its size and a digest of its bytes.
fn listing(dir: &Path) -> String {
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    names.sort();
    let mut text = String::new();
    for p in names {
        if p.is_dir() {
            text.push_str(&listing(&p));
            continue;
        }
        let bytes = std::fs::read(&p).unwrap_or_default();
        text.push_str(&format!(
            "{} {} {:016x}\n",
            p.file_name().unwrap().to_string_lossy(),
            bytes.len(),
            rocktrack_io::fnv1a(&String::from_utf8_lossy(&bytes))
        ));
    }
    text
}

/// `base` and `base + extra` (output `-o OUT` appended to both) give different results.
#[track_caller]
fn changes(case: &str, base: &[&str], extra: &[&str]) {
    let d = dir(case);
    let (a, b) = (d.join("a.txt"), d.join("b.txt"));
    let mut x: Vec<&str> = base.to_vec();
    x.extend(["-o", s(&a)]);
    let mut y: Vec<&str> = base.to_vec();
    y.extend(extra);
    y.extend(["-o", s(&b)]);
    let (ra, rb) = (result(&x, &a), result(&y, &b));
    assert_ne!(ra, rb, "{case}: {extra:?} changed nothing");
}

/// As [`changes`] for commands writing a folder.
#[track_caller]
fn changes_dir(case: &str, base: &[&str], extra: &[&str]) {
    let d = dir(case);
    let (a, b) = (d.join("a"), d.join("b"));
    let mut x: Vec<&str> = base.to_vec();
    x.extend(["-o", s(&a)]);
    let mut y: Vec<&str> = base.to_vec();
    y.extend(extra);
    y.extend(["-o", s(&b)]);
    let (ra, rb) = (result(&x, &a), result(&y, &b));
    assert_ne!(ra, rb, "{case}: {extra:?} changed nothing");
}

/// `base` and `base + extra` (no output file) differ on stdout or stderr.
#[track_caller]
fn changes_streams(base: &[&str], extra: &[&str]) {
    let a = run(base);
    assert_ok(&a);
    let mut y: Vec<&str> = base.to_vec();
    y.extend(extra);
    let b = run(&y);
    assert_ok(&b);
    assert!(
        (stdout(&a), stderr(&a)) != (stdout(&b), stderr(&b)),
        "{extra:?} changed nothing in {base:?}"
    );
}

/// Exit 2 with a one-line message containing every needle.
#[track_caller]
fn refused(args: &[&str], needles: &[&str]) {
    assert_bad_input(&run(args), needles);
    assert!(!Path::new(NOWHERE).exists(), "{args:?} wrote its output");
}

/// `--quiet` drops the summary line (or notes) of a command that has one.
#[track_caller]
fn quiet_drops_lines(args: &[&str]) {
    let loud = run(args);
    assert_ok(&loud);
    assert!(
        !(stdout(&loud) + &stderr(&loud)).trim().is_empty(),
        "{args:?} printed nothing to quiet"
    );
    let mut q = vec!["--quiet"];
    q.extend(args);
    let quiet = run(&q);
    assert_ok(&quiet);
    assert_eq!(stderr(&quiet), "", "{args:?}");
    assert!(
        stdout(&quiet).len() + stderr(&quiet).len() < stdout(&loud).len() + stderr(&loud).len(),
        "{args:?}: --quiet dropped nothing"
    );
}

/// Exit 2 from the argument parser (clap's message spans several lines) naming `needle`.
#[track_caller]
fn refused_by_parser(args: &[&str], needle: &str) {
    let o = run(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(stderr(&o).contains(needle), "{}", stderr(&o));
}

/// Arguments that parse for `sub` (the files need not be valid: used where the refusal comes
/// before any file is read).
fn parsing_args(sub: &str) -> Vec<String> {
    let f = fx();
    let v: Vec<&str> = match sub {
        "detect" | "track" => vec![s(&f.seq), "-o", NOWHERE],
        "eval" => vec!["--gt", s(&f.gt), "--pred", s(&f.tracks)],
        "saliency" => vec![s(&f.frame), "-o", NOWHERE],
        "render" => vec!["--pred", s(&f.tracks), s(&f.seq), "-o", NOWHERE],
        "synth" => vec!["--preset", "lab", "-o", NOWHERE],
        "experiment" => vec![s(&f.experiment)],
        "train" => vec![s(&f.train)],
        _ => vec![s(&f.root)],
    };
    v.into_iter().map(str::to_string).collect()
}

type Case = fn(&str);

/// `(subcommand, flag, case)`: the case runs the subcommand with and without the flag (or
/// where it does not apply) and asserts the difference (or the refusal).
fn cases() -> Vec<(&'static str, &'static str, Case)> {
    let mut v: Vec<(&'static str, &'static str, Case)> = Vec::new();
    for sub in ["detect", "track"] {
        v.extend(run_cases(sub));
    }
    v.extend(eval_cases());
    v.extend(saliency_cases());
    v.extend(render_cases());
    v.extend(synth_cases());
    v.extend(experiment_cases());
    v.extend(train_cases());
    v.extend(manifest_cases());
    // --threads: 0 is refused everywhere; results never depend on it (tested elsewhere).
    for sub in [
        "detect",
        "track",
        "eval",
        "saliency",
        "render",
        "synth",
        "experiment",
        "train",
        "manifest",
    ] {
        v.push((sub, "--threads", |sub| {
            let rest = parsing_args(sub);
            let mut args = vec!["--threads", "0", sub];
            args.extend(rest.iter().map(String::as_str));
            refused(&args, &["--threads 0"]);
        }));
    }
    // --timings: refused where nothing is timed.
    for sub in ["eval", "saliency", "render", "synth", "train", "manifest"] {
        v.push((sub, "--timings", |sub| {
            let rest = parsing_args(sub);
            let mut all = vec!["--timings", sub];
            all.extend(rest.iter().map(String::as_str));
            refused(&all, &["--timings", "times nothing"]);
        }));
    }
    v
}

fn run_cases(sub: &'static str) -> Vec<(&'static str, &'static str, Case)> {
    let track = sub == "track";
    let mut v: Vec<(&'static str, &'static str, Case)> = vec![
        (sub, "--pipeline", |sub| {
            changes("pipeline", &[sub, s(&fx().seq)], &["--pipeline", "shape"])
        }),
        (sub, "--config", |sub| {
            let cfg = dir(&format!("config-{sub}")).join("shape.toml");
            std::fs::write(&cfg, "detector = \"shape\"\n").unwrap();
            changes("config", &[sub, s(&fx().seq)], &["--config", s(&cfg)]);
        }),
        (sub, "--set", |sub| {
            changes(
                "set",
                &[sub, s(&fx().seq)],
                &["--set", "saliency.map_level=3"],
            );
            let seq = s(&fx().seq);
            refused(
                &[
                    sub,
                    "--pipeline",
                    "shape",
                    "--set",
                    "saliency.map_level=3",
                    seq,
                    "-o",
                    NOWHERE,
                ],
                &[
                    "saliency.map_level",
                    "saliency pipeline only",
                    "shape pipeline",
                ],
            );
            refused(
                &[
                    sub,
                    "--set",
                    "saliency.keep_feature_maps=true",
                    seq,
                    "-o",
                    NOWHERE,
                ],
                &["keep_feature_maps", "writes no feature maps"],
            );
        }),
        (sub, "--tail-fraction", |sub| {
            let seq = s(&fx().seq);
            changes(
                "tail",
                &[sub, "--pipeline", "shape", seq],
                &["--tail-fraction", "0.15"],
            );
            refused(
                &[sub, "--tail-fraction", "0.1", seq, "-o", NOWHERE],
                &[
                    "--tail-fraction",
                    "shape pipeline only",
                    "saliency pipeline",
                ],
            );
        }),
        (sub, "--preset", |sub| {
            let seq = s(&fx().seq);
            changes("preset", &[sub, seq], &["--preset", "authors-port"]);
            refused(
                &[
                    sub,
                    "--pipeline",
                    "shape",
                    "--preset",
                    "authors-port",
                    seq,
                    "-o",
                    NOWHERE,
                ],
                &["--preset", "saliency pipeline only"],
            );
        }),
        (sub, "--model", |sub| {
            let model =
                Path::new(env!("CARGO_MANIFEST_DIR")).join("../rocktrack-fused/model/default.json");
            refused(
                &[sub, "--model", s(&model), s(&fx().seq), "-o", NOWHERE],
                &["--model", "fused pipeline only", "saliency pipeline"],
            );
        }),
        (sub, "--mask", |sub| {
            let m = dir(&format!("mask-{sub}")).join("left.png");
            let mask = rocktrack_core::Mask::from_shape_fn((480, 640), |(_, x)| x < 320);
            rocktrack_io::write_png_mask(&m, mask.view()).unwrap();
            changes(
                "mask",
                &[sub, "--pipeline", "shape", s(&fx().seq)],
                &["--mask", s(&m)],
            );
        }),
        (sub, "--stretch", |sub| {
            let twelve = s(&fx().twelve);
            changes(
                "stretch",
                &[sub, "--pipeline", "shape", twelve],
                &["--stretch", "bits=12"],
            );
            let out = dir("stretch-warning").join("x.txt");
            let o = run(&[sub, "-q", "--pipeline", "shape", twelve, "-o", s(&out)]);
            assert_ok(&o);
            assert!(
                stderr(&o)
                    .contains("warning: 2 of 2 frames use less than 1/16 of their 16-bit range"),
                "{}",
                stderr(&o)
            );
            let o = run(&[sub, "-q", "--stretch", "none", twelve, "-o", s(&out)]);
            assert_ok(&o);
            assert_eq!(stderr(&o), "");
            refused(
                &[sub, "--stretch", "bits=7", twelve, "-o", NOWHERE],
                &["bits=7", "exceeds 127"],
            );
            refused(
                &[sub, "--stretch", "max", twelve, "-o", NOWHERE],
                &["--stretch max", "bits=N"],
            );
        }),
        (sub, "--format", |sub| {
            changes("format", &[sub, s(&fx().seq)], &["--format", "csv"])
        }),
        (sub, "--max-pixels", |sub| {
            refused(
                &[sub, "--max-pixels", "1000", s(&fx().seq), "-o", NOWHERE],
                &["1000"],
            )
        }),
        (sub, "--manifest", |sub| {
            let d = dir(&format!("manifest-{sub}"));
            let m = d.join("m.jsonl");
            let archive = fx().seq.parent().unwrap();
            assert_ok(&run(&["manifest", "-q", s(archive), "-o", s(&m)]));
            let out = d.join("out");
            assert_ok(&run(&[
                sub,
                "-q",
                "--manifest",
                s(&m),
                s(archive),
                "-o",
                s(&out),
            ]));
            assert!(out.join("lab3.txt").is_file());
        }),
        (sub, "--coco-gt", |sub| {
            // COCO image ids only mean something in COCO output.
            refused(
                &[
                    sub,
                    "--coco-gt",
                    s(&fx().gt),
                    "--format",
                    "csv",
                    s(&fx().seq),
                    "-o",
                    NOWHERE,
                ],
                &["--coco-gt"],
            )
        }),
        (sub, "--shard", |sub| {
            refused_by_parser(
                &[sub, "--shard", "0/2", s(&fx().seq), "-o", NOWHERE],
                "--manifest",
            )
        }),
        (sub, "--output", |sub| {
            let out = dir(&format!("output-{sub}")).join("dets.csv");
            assert_ok(&run(&[sub, "-q", s(&fx().seq), "-o", s(&out)]));
            let text = std::fs::read_to_string(&out).unwrap();
            assert!(text.starts_with("file,frame,id,"), "{text}");
        }),
        (sub, "--quiet", |sub| {
            let out = dir(&format!("quiet-{sub}")).join("x.txt");
            quiet_drops_lines(&[sub, s(&fx().seq), "-o", s(&out)]);
        }),
        (sub, "--timings", |sub| {
            let out = dir(&format!("timings-{sub}")).join("x.txt");
            let o = run(&["--timings", sub, "-q", s(&fx().seq), "-o", s(&out)]);
            assert_ok(&o);
            assert!(stderr(&o).contains("detect"), "{}", stderr(&o));
        }),
    ];
    if track {
        v.push((sub, "--gate-px", |sub| {
            let seq = s(&fx().seq);
            changes("gate", &[sub, seq], &["--gate-px", "0.5"]);
            refused(
                &[
                    sub,
                    "--pipeline",
                    "shape",
                    "--gate-px",
                    "5",
                    seq,
                    "-o",
                    NOWHERE,
                ],
                &[
                    "--gate-px",
                    "centroid tracker",
                    "shape pipeline tracks with the shape tracker",
                ],
            );
        }));
        v.push((sub, "--max-cost", |sub| {
            let seq = s(&fx().seq);
            changes(
                "cost",
                &[sub, "--pipeline", "shape", seq],
                &["--max-cost", "0"],
            );
            refused(
                &[sub, "--max-cost", "0.2", seq, "-o", NOWHERE],
                &["--max-cost", "shape tracker", "centroid tracker"],
            );
        }));
    } else {
        for flag in ["--gate-px", "--max-cost"] {
            v.push((sub, flag, |sub| {
                for flag in ["--gate-px", "--max-cost"] {
                    refused(
                        &[sub, flag, "5", s(&fx().seq), "-o", NOWHERE],
                        &[flag, "runs no tracker"],
                    );
                }
            }));
        }
        v.push((sub, "--set", |sub| {
            changes(
                "set-detect",
                &[sub, s(&fx().seq)],
                &["--set", "saliency.map_level=3"],
            );
            refused(
                &[
                    sub,
                    "--set",
                    "centroid_tracker.max_missed=2",
                    s(&fx().seq),
                    "-o",
                    NOWHERE,
                ],
                &["centroid_tracker.max_missed", "runs no tracker"],
            );
        }));
    }
    // A later entry for the same flag replaces the generic one.
    let mut seen = BTreeSet::new();
    let mut out: Vec<_> = v
        .into_iter()
        .rev()
        .filter(|(sub, flag, _)| seen.insert((*sub, *flag)))
        .collect();
    out.reverse();
    out
}

fn eval_base() -> Vec<&'static str> {
    let f = fx();
    vec!["eval", "--gt", s(&f.gt), "--pred", s(&f.tracks)]
}

/// `eval` with `extra` differs from plain `eval` on stdout.
#[track_caller]
fn eval_changes(extra: &[&str]) {
    changes_streams(&eval_base(), extra);
}

/// `eval --metrics <metrics>` refuses `extra`.
#[track_caller]
fn eval_refuses(extra: &[&str], metrics: &str) {
    let mut args = eval_base();
    args.extend(["--metrics", metrics]);
    args.extend(extra);
    refused(&args, &[extra[0], "--metrics"]);
}

fn eval_cases() -> Vec<(&'static str, &'static str, Case)> {
    vec![
        ("eval", "--gt", |_| {
            let f = fx();
            let a = run(&["eval", "--gt", s(&f.gt), "--pred", s(&f.tracks)]);
            let b = run(&["eval", "--gt", s(&f.tracks), "--pred", s(&f.tracks)]);
            assert_ne!(stdout(&a), stdout(&b));
        }),
        ("eval", "--pred", |_| {
            let f = fx();
            let a = run(&["eval", "-q", "--gt", s(&f.gt), "--pred", s(&f.tracks)]);
            let b = run(&["eval", "-q", "--gt", s(&f.gt), "--pred", s(&f.gt)]);
            assert_ne!(stdout(&a), stdout(&b));
        }),
        ("eval", "--manifest", |_| {
            let d = dir("manifest-eval");
            let m = d.join("m.jsonl");
            let archive = fx().seq.parent().unwrap();
            assert_ok(&run(&["manifest", "-q", s(archive), "-o", s(&m)]));
            let out = d.join("out");
            assert_ok(&run(&[
                "track",
                "-q",
                "--manifest",
                s(&m),
                s(archive),
                "-o",
                s(&out),
            ]));
            let o = run(&[
                "eval",
                "-q",
                "--manifest",
                s(&m),
                "--gt",
                s(archive),
                "--pred",
                s(&out),
            ]);
            assert_ok(&o);
            assert!(stdout(&o).contains("lab3"), "{}", stdout(&o));
            // The same folders without a finished run of every sequence are refused.
            let empty = d.join("empty");
            std::fs::create_dir_all(&empty).unwrap();
            refused(
                &[
                    "eval",
                    "--manifest",
                    s(&m),
                    "--gt",
                    s(archive),
                    "--pred",
                    s(&empty),
                ],
                &["lab3"],
            );
        }),
        ("eval", "--gt-format", |_| {
            // MOT ground truth read as COCO is refused, naming the file.
            let f = fx();
            refused(
                &[
                    "eval",
                    "--gt",
                    s(&f.gt),
                    "--pred",
                    s(&f.tracks),
                    "--gt-format",
                    "coco",
                ],
                &[s(&f.gt)],
            );
        }),
        ("eval", "--pred-format", |_| {
            let f = fx();
            refused(
                &[
                    "eval",
                    "--gt",
                    s(&f.gt),
                    "--pred",
                    s(&f.tracks),
                    "--pred-format",
                    "coco",
                ],
                &[s(&f.tracks)],
            );
        }),
        ("eval", "--iou", |_| {
            eval_changes(&["--iou", "0.6"]);
            eval_refuses(&["--iou", "0.6"], "clear,identity,hota");
        }),
        ("eval", "--clear-iou", |_| {
            eval_changes(&["--clear-iou", "0.2"]);
            eval_refuses(&["--clear-iou", "0.2"], "paper,hota,ap");
        }),
        ("eval", "--metrics", |_| {
            eval_changes(&["--metrics", "paper"])
        }),
        ("eval", "--convention", |_| {
            eval_refuses(&["--convention", "motmetrics"], "paper,hota,ap");
            refused_by_parser(
                &[&eval_base()[..], &["--convention", "paper"]].concat(),
                "paper",
            );
        }),
        ("eval", "--matching", |_| {
            eval_refuses(&["--matching", "threshold-then-assign"], "clear");
        }),
        ("eval", "--normaliser", |_| {
            eval_changes(&["--normaliser", "union"]);
            eval_refuses(&["--normaliser", "union"], "clear");
        }),
        ("eval", "--switch-memory", |_| {
            eval_refuses(&["--switch-memory", "last-match"], "identity");
        }),
        ("eval", "--switch-cost", |_| {
            eval_refuses(&["--switch-cost", "linear"], "hota");
        }),
        ("eval", "--iou-formula", |_| {
            eval_refuses(&["--iou-formula", "corners"], "clear,identity");
        }),
        ("eval", "--miss-weight", |_| {
            eval_changes(&["--miss-weight", "2"]);
            eval_refuses(&["--miss-weight", "2"], "ap");
            refused(
                &[&eval_base()[..], &["--miss-weight", "-1"]].concat(),
                &["--miss-weight -1", ">= 0"],
            );
        }),
        ("eval", "--fp-weight", |_| {
            eval_changes(&["--fp-weight", "0"]);
            eval_refuses(&["--fp-weight", "0"], "clear");
        }),
        ("eval", "--format", |_| eval_changes(&["--format", "json"])),
        ("eval", "--output", |_| {
            let out = dir("eval-output").join("report.txt");
            let mut args = eval_base();
            args.extend(["-o", s(&out)]);
            let o = run(&args);
            assert_ok(&o);
            assert_eq!(std::fs::read_to_string(&out).unwrap(), stdout(&o));
        }),
        ("eval", "--quiet", |_| {
            let f = fx();
            quiet_drops_lines(&["eval", "--gt", s(&f.gt), "--pred", s(&f.dets)]);
        }),
    ]
}

fn saliency_cases() -> Vec<(&'static str, &'static str, Case)> {
    vec![
        ("saliency", "--config", |_| {
            let cfg = dir("saliency-config").join("level3.toml");
            std::fs::write(&cfg, "[saliency]\nmap_level = 3\n").unwrap();
            changes_dir(
                "saliency-config-run",
                &["saliency", s(&fx().frame)],
                &["--config", s(&cfg)],
            );
        }),
        ("saliency", "--set", |_| {
            changes_dir(
                "saliency-set",
                &["saliency", s(&fx().frame)],
                &["--set", "saliency.map_level=3"],
            );
            refused(
                &[
                    "saliency",
                    "--set",
                    "shape.tail=0.1",
                    s(&fx().frame),
                    "-o",
                    NOWHERE,
                ],
                &["shape.tail", "[saliency]"],
            );
            refused(
                &[
                    "saliency",
                    "--set",
                    "saliency.keep_feature_maps=true",
                    s(&fx().frame),
                    "-o",
                    NOWHERE,
                ],
                &["keep_feature_maps"],
            );
        }),
        ("saliency", "--npy", |_| {
            let out = dir("saliency-npy").join("figs");
            assert_ok(&run(&[
                "saliency",
                "-q",
                "--npy",
                s(&fx().frame),
                "-o",
                s(&out),
            ]));
            let npy = std::fs::read(out.join("saliency.npy")).unwrap();
            assert!(
                npy.starts_with(b"\x93NUMPY")
                    && String::from_utf8_lossy(&npy).contains("'shape': (30, 40)")
            );
            let plain = dir("saliency-no-npy").join("figs");
            assert_ok(&run(&["saliency", "-q", s(&fx().frame), "-o", s(&plain)]));
            assert!(!plain.join("saliency.npy").exists());
        }),
        ("saliency", "--stretch", |_| {
            let img = fx().twelve.join("a.png");
            changes_dir(
                "saliency-stretch",
                &["saliency", "-q", s(&img)],
                &["--stretch", "bits=12"],
            );
            refused(
                &["saliency", "--stretch", "bits=20", s(&img), "-o", NOWHERE],
                &["bits=20"],
            );
        }),
        ("saliency", "--max-pixels", |_| {
            refused(
                &[
                    "saliency",
                    "--max-pixels",
                    "1000",
                    s(&fx().frame),
                    "-o",
                    NOWHERE,
                ],
                &["1000"],
            )
        }),
        ("saliency", "--force", |_| {
            let out = dir("saliency-force").join("figs");
            let args = ["saliency", "-q", s(&fx().frame), "-o", s(&out)];
            assert_ok(&run(&args));
            refused(&args, &["--force"]);
            assert_ok(&run(&[&args[..], &["--force"]].concat()));
        }),
        ("saliency", "--output", |_| {
            let out = dir("saliency-output").join("figs");
            assert_ok(&run(&["saliency", "-q", s(&fx().frame), "-o", s(&out)]));
            assert!(out.join("saliency_overlay.png").is_file());
        }),
        ("saliency", "--quiet", |_| {
            let out = dir("saliency-quiet").join("figs");
            quiet_drops_lines(&["saliency", "--force", s(&fx().frame), "-o", s(&out)]);
        }),
    ]
}

fn render_cases() -> Vec<(&'static str, &'static str, Case)> {
    vec![
        ("render", "--pred", |_| {
            let f = fx();
            let d = dir("render-pred");
            let a = result(
                &[
                    "render",
                    "-q",
                    "--pred",
                    s(&f.tracks),
                    s(&f.seq),
                    "-o",
                    s(&d.join("a")),
                ],
                &d.join("a"),
            );
            let b = result(
                &[
                    "render",
                    "-q",
                    "--pred",
                    s(&f.gt),
                    s(&f.seq),
                    "-o",
                    s(&d.join("b")),
                ],
                &d.join("b"),
            );
            assert_ne!(a, b);
        }),
        ("render", "--gt-format", |_| {
            let f = fx();
            refused(
                &[
                    "render",
                    "--pred",
                    s(&f.tracks),
                    "--gt",
                    s(&f.gt),
                    "--gt-format",
                    "coco",
                    s(&f.seq),
                    "-o",
                    NOWHERE,
                ],
                &[s(&f.gt)],
            );
        }),
        ("render", "--pred-format", |_| {
            let f = fx();
            refused(
                &[
                    "render",
                    "--pred",
                    s(&f.tracks),
                    "--pred-format",
                    "coco",
                    s(&f.seq),
                    "-o",
                    NOWHERE,
                ],
                &[s(&f.tracks)],
            );
        }),
        ("render", "--gt", |_| {
            let f = fx();
            changes_dir(
                "render-gt",
                &["render", "-q", "--pred", s(&f.tracks), s(&f.seq)],
                &["--gt", s(&f.gt)],
            );
        }),
        ("render", "--stretch", |_| {
            let f = fx();
            changes_dir(
                "render-stretch",
                &["render", "-q", "--pred", s(&f.tracks), s(&f.twelve)],
                &["--stretch", "bits=12"],
            );
        }),
        ("render", "--max-pixels", |_| {
            let f = fx();
            refused(
                &[
                    "render",
                    "--max-pixels",
                    "1000",
                    "--pred",
                    s(&f.tracks),
                    s(&f.seq),
                    "-o",
                    NOWHERE,
                ],
                &["1000"],
            );
        }),
        ("render", "--force", |_| {
            let f = fx();
            let out = dir("render-force").join("o");
            let args = [
                "render",
                "-q",
                "--pred",
                s(&f.tracks),
                s(&f.seq),
                "-o",
                s(&out),
            ];
            assert_ok(&run(&args));
            refused(&args, &["--force"]);
            assert_ok(&run(&[&args[..], &["--force"]].concat()));
        }),
        ("render", "--output", |_| {
            let f = fx();
            let out = dir("render-output").join("o");
            assert_ok(&run(&[
                "render",
                "-q",
                "--pred",
                s(&f.tracks),
                s(&f.seq),
                "-o",
                s(&out),
            ]));
            assert!(out.join("000003.png").is_file());
        }),
        ("render", "--quiet", |_| {
            let f = fx();
            let out = dir("render-quiet").join("o");
            quiet_drops_lines(&[
                "render",
                "--force",
                "--pred",
                s(&f.tracks),
                s(&f.seq),
                "-o",
                s(&out),
            ]);
        }),
    ]
}

fn synth_cases() -> Vec<(&'static str, &'static str, Case)> {
    const BASE: &[&str] = &["synth", "-q", "--preset", "lab", "--frames", "1"];
    vec![
        ("synth", "--preset", |_| {
            let mut other = BASE.to_vec();
            other[3] = "pangu";
            let d = dir("synth-preset");
            let a = result(
                &[BASE, &["-o", s(&d.join("a"))]].concat(),
                &d.join("a/gt/gt.txt"),
            );
            let b = result(
                &[&other[..], &["-o", s(&d.join("b"))]].concat(),
                &d.join("b/gt/gt.txt"),
            );
            assert_ne!(a, b);
        }),
        ("synth", "--seed", |_| {
            changes_dir("synth-seed", BASE, &["--seed", "2"])
        }),
        ("synth", "--frames", |_| {
            changes_dir(
                "synth-frames",
                &["synth", "-q", "--preset", "lab"],
                &["--frames", "2"],
            )
        }),
        ("synth", "--params", |_| {
            let p = dir("synth-params-file").join("p.toml");
            std::fs::write(&p, "camera.pitch_deg = 30\n").unwrap();
            changes_dir("synth-params", BASE, &["--params", s(&p)]);
        }),
        ("synth", "--force", |_| {
            let out = dir("synth-force").join("o");
            let args = [BASE, &["-o", s(&out)]].concat();
            assert_ok(&run(&args));
            refused(&args, &["--force"]);
            assert_ok(&run(&[&args[..], &["--force"]].concat()));
        }),
        ("synth", "--output", |_| {
            let out = dir("synth-output").join("o");
            assert_ok(&run(&[BASE, &["-o", s(&out)]].concat()));
            assert!(out.join("gt/gt.txt").is_file());
        }),
        ("synth", "--quiet", |_| {
            let out = dir("synth-quiet").join("o");
            quiet_drops_lines(&[
                "synth",
                "--force",
                "--preset",
                "lab",
                "--frames",
                "1",
                "-o",
                s(&out),
            ]);
        }),
    ]
}

/// `experiment` on the tiny experiment with a private cache and 2 frames, plus `extra`.
fn experiment(case: &str, file: &Path, extra: &[&str]) -> Output {
    let cache = fx().root.join("cache");
    let _ = case;
    let mut args = vec!["experiment", s(file), "--cache", s(&cache)];
    if !extra.contains(&"--max-frames") {
        args.extend(["--max-frames", "2"]);
    }
    args.extend(extra);
    run(&args)
}

fn experiment_cases() -> Vec<(&'static str, &'static str, Case)> {
    vec![
        ("experiment", "--report", |_| {
            let out = dir("exp-report").join("r");
            assert_ok(&experiment(
                "report",
                &fx().experiment,
                &["-q", "--report", s(&out)],
            ));
            assert!(out.join("REPORT.md").is_file());
        }),
        ("experiment", "--force", |_| {
            refused(
                &["experiment", s(&fx().experiment), "--force"],
                &["--force", "--report"],
            );
        }),
        ("experiment", "--cache", |_| {
            let cache = dir("exp-cache").join("c");
            let o = run(&[
                "experiment",
                "-q",
                s(&fx().experiment_no_sweep),
                "--max-frames",
                "1",
                "--cache",
                s(&cache),
            ]);
            assert_ok(&o);
            assert!(cache.is_dir());
        }),
        ("experiment", "--max-frames", |_| {
            let f = fx();
            let a = experiment("mf", &f.experiment_no_sweep, &["-q"]);
            let b = experiment("mf", &f.experiment_no_sweep, &["-q", "--max-frames", "1"]);
            assert_ok(&a);
            assert_ok(&b);
            assert_ne!(stdout(&a), stdout(&b));
        }),
        ("experiment", "--set", |_| {
            let f = fx();
            let a = experiment("set", &f.experiment_no_sweep, &["-q"]);
            let b = experiment(
                "set",
                &f.experiment_no_sweep,
                &["-q", "--set", "pipeline.shape.tail=0.15"],
            );
            assert_ok(&a);
            assert_ok(&b);
            assert_ne!(stdout(&a), stdout(&b));
            assert_bad_input(
                &experiment("set", &f.experiment, &["--set", "pipeline.shape.tial=0.1"]),
                &["--set pipeline.shape.tial", "tail"],
            );
            assert_bad_input(
                &experiment("set", &f.experiment, &["--set", "sweep.values=[1]"]),
                &["--set sweep.values", "--no-sweep"],
            );
        }),
        ("experiment", "--sweep", |_| {
            let d = dir("exp-sweep");
            let (a, b) = (d.join("a"), d.join("b"));
            assert_ok(&experiment(
                "sweep",
                &fx().experiment,
                &["-q", "--sweep", "--report", s(&a)],
            ));
            assert_ok(&experiment(
                "sweep",
                &fx().experiment,
                &["-q", "--no-sweep", "--report", s(&b)],
            ));
            let has_sweep = |p: &Path| {
                std::fs::read_dir(p)
                    .unwrap()
                    .flatten()
                    .any(|e| e.file_name().to_string_lossy().starts_with("sweep_"))
                    || p.join("figures/sweep_tiny.png").is_file()
            };
            assert!(has_sweep(&a) && !has_sweep(&b));
        }),
        ("experiment", "--no-sweep", |_| {
            assert_bad_input(
                &experiment("nosweep", &fx().experiment_no_sweep, &["--no-sweep"]),
                &["--no-sweep", "[sweep]"],
            );
        }),
        ("experiment", "--progress", |_| {
            let o = experiment("progress", &fx().experiment, &["--progress"]);
            assert_ok(&o);
            let err = stderr(&o);
            assert!(
                err.contains("[1/1] tiny: 2 frames + 2 sweep runs, N-MODA"),
                "{err}"
            );
        }),
        ("experiment", "--quiet", |_| {
            let o = experiment("quiet", &fx().experiment, &["--progress", "-q"]);
            assert_ok(&o);
            assert_eq!(stderr(&o), "");
        }),
        ("experiment", "--timings", |_| {
            let o = experiment("timings", &fx().experiment_no_sweep, &["-q", "--timings"]);
            assert_ok(&o);
            assert!(stderr(&o).contains("detect"), "{}", stderr(&o));
        }),
    ]
}

fn train_cases() -> Vec<(&'static str, &'static str, Case)> {
    fn train(d: &Path, extra: &[&str]) -> Output {
        let cache = d.join("cache");
        let mut args = vec!["train", s(&fx().train), "--cache", s(&cache)];
        args.extend(extra);
        run(&args)
    }
    vec![
        ("train", "--output", |_| {
            let d = dir("train-output");
            assert_ok(&train(&d, &["-q", "-o", s(&d.join("m.json"))]));
            assert!(
                std::fs::read_to_string(d.join("m.json"))
                    .unwrap()
                    .starts_with('{')
            );
        }),
        ("train", "--report", |_| {
            let d = dir("train-report");
            let o = train(&d, &["-q", "--report", s(&d.join("cv.md"))]);
            assert_ok(&o);
            assert_eq!(
                std::fs::read_to_string(d.join("cv.md")).unwrap(),
                stdout(&o)
            );
        }),
        ("train", "--cache", |_| {
            let d = dir("train-cache");
            assert_ok(&train(&d, &["-q"]));
            assert!(d.join("cache").is_dir());
        }),
        ("train", "--quiet", |_| {
            let d = dir("train-quiet");
            let loud = train(&d, &[]);
            let quiet = train(&d, &["-q"]);
            assert_ok(&loud);
            assert_ok(&quiet);
            assert!(!stderr(&loud).is_empty());
            assert_eq!(stderr(&quiet), "");
        }),
    ]
}

fn manifest_cases() -> Vec<(&'static str, &'static str, Case)> {
    vec![
        ("manifest", "--output", |_| {
            let root = fx().seq.parent().unwrap();
            let out = dir("manifest-output").join("m.jsonl");
            let o = run(&["manifest", "-q", s(root), "-o", s(&out)]);
            assert_ok(&o);
            let plain = run(&["manifest", s(root)]);
            assert_eq!(std::fs::read_to_string(&out).unwrap(), stdout(&plain));
            assert_eq!(stdout(&o), "");
        }),
        ("manifest", "--quiet", |_| {
            let root = fx().seq.parent().unwrap();
            let out = dir("manifest-quiet").join("m.jsonl");
            quiet_drops_lines(&["manifest", s(root), "-o", s(&out)]);
        }),
    ]
}

/// The subcommands listed by `rocktrack --help`.
fn subcommands() -> Vec<String> {
    let help = stdout(&run(&["--help"]));
    help.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect()
}

/// `(flag, takes a value, help text)` of each option in `rocktrack <sub> --help`.
fn options(sub: &str) -> Vec<(String, bool, String)> {
    let help = stdout(&run(&[sub, "--help"]));
    let mut out: Vec<(String, bool, String)> = Vec::new();
    for line in help
        .lines()
        .skip_while(|l| !l.starts_with("Options:"))
        .skip(1)
    {
        let indent = line.len() - line.trim_start().len();
        let t = line.trim_start();
        if (2..=6).contains(&indent) && (t.starts_with("--") || t.starts_with('-')) {
            let flag = t
                .split([' ', ','])
                .find(|w| w.starts_with("--"))
                .unwrap_or_default()
                .to_string();
            let head = t.split("  ").next().unwrap_or_default();
            out.push((flag, head.contains('<'), t.to_string()));
        } else if let Some(last) = out.last_mut() {
            last.2.push(' ');
            last.2.push_str(t);
        }
    }
    out.retain(|(f, _, _)| f != "--help" && f != "--version");
    out
}

#[test]
fn every_flag_has_a_case() {
    let table: BTreeSet<(String, String)> = cases()
        .iter()
        .map(|(s, f, _)| (s.to_string(), f.to_string()))
        .collect();
    let mut listed = BTreeSet::new();
    for sub in subcommands() {
        for (flag, _, _) in options(&sub) {
            listed.insert((sub.clone(), flag));
        }
    }
    assert!(
        listed.len() > 60,
        "help parsing found too few flags: {listed:?}"
    );
    let untested: Vec<_> = listed.difference(&table).collect();
    let stale: Vec<_> = table.difference(&listed).collect();
    assert!(untested.is_empty(), "flags without a case: {untested:?}");
    assert!(
        stale.is_empty(),
        "cases for flags that do not exist: {stale:?}"
    );
}

#[test]
fn help_names_every_default() {
    for sub in subcommands() {
        let usage = stdout(&run(&[&sub, "--help"]));
        let usage = usage
            .lines()
            .find(|l| l.starts_with("Usage:"))
            .unwrap_or_default()
            .to_string();
        for (flag, takes_value, text) in options(&sub) {
            // Required options (outside `[OPTIONS]` in the usage line) have no default.
            let required = usage.contains(&format!("{flag} <"));
            if takes_value && !required {
                assert!(
                    text.to_lowercase().contains("default"),
                    "{sub} {flag}: the help does not name the default: {text}"
                );
            }
        }
    }
}

#[test]
fn help_explains_the_pipelines() {
    for sub in ["detect", "track"] {
        let help = stdout(&run(&[sub, "--help"]));
        for needle in [
            "Pipelines (--pipeline, default saliency)",
            "saliency",
            "shape",
            "fused",
        ] {
            assert!(help.contains(needle), "{sub} --help lacks {needle:?}");
        }
    }
}

#[test]
fn every_case_passes() {
    fx();
    let cases = cases();
    let failed: Vec<String> = cases
        .par_iter()
        .filter_map(|(sub, flag, case)| {
            std::panic::catch_unwind(|| case(sub)).err().map(|e| {
                let msg = e
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                format!("{sub} {flag}: {msg}")
            })
        })
        .collect();
    assert!(
        failed.is_empty(),
        "{} cases failed:\n{}",
        failed.len(),
        failed.join("\n")
    );
}
