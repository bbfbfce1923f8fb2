//! The reliability table (issue 21), one test per defect class: out-of-range values exit 2
//! with a one-line message before any work starts; huge boxes, many blobs and many threads
//! do not hang; folders are written atomically (refused when present unless `--force`,
//! locked against a concurrent writer); inputs are never overwritten; errors are the same on
//! any thread count; and SIGKILL at random points never leaves a mixed output folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

mod support;

use support::{assert_bad_input, assert_ok, bin, run, s, stderr};

/// A fresh, empty scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    support::scratch("hardening", name)
}

/// Small-frame scene parameters (96 × 64), so synthesis takes milliseconds.
fn small_params(dir: &Path) -> PathBuf {
    let p = dir.join("small.toml");
    std::fs::write(&p, "[image]\nwidth = 96\nheight = 64\n").unwrap();
    p
}

/// A small synthetic sequence of `frames` frames at `dir/name`.
fn small_seq(dir: &Path, name: &str, frames: usize, seed: u64) -> PathBuf {
    let out = dir.join(name);
    let params = small_params(dir);
    let o = run(&[
        "synth",
        "-q",
        "--preset",
        "lab",
        "--params",
        s(&params),
        "--frames",
        &frames.to_string(),
        "--seed",
        &seed.to_string(),
        "--force",
        "-o",
        s(&out),
    ]);
    assert_ok(&o);
    out
}

fn write_params(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

// ---- 1. bounds: exit 2 before any work, with the valid range ----

#[test]
fn synth_frame_counts_and_scene_bounds_are_checked_first() {
    let dir = scratch("bounds");
    let out = dir.join("x");
    for frames in ["18446744073709551615", "200000", "0"] {
        let o = run(&[
            "synth",
            "--preset",
            "lab",
            "--frames",
            frames,
            "-o",
            s(&out),
        ]);
        assert_bad_input(&o, &["--frames", "1..=100000"]);
        assert!(
            !out.exists(),
            "nothing may be written for --frames {frames}"
        );
    }
    for (name, text, needles) in [
        (
            "speed.toml",
            "[trajectory]\nspeed_mps = 1e12\n",
            &["trajectory.speed_mps", "[0, 10]"][..],
        ),
        (
            "height.toml",
            "[camera]\nheight_m = 1e5\nfar_m = 2e5\n",
            &["camera.height_m", "(0, 100]"][..],
        ),
        (
            "rpc.toml",
            "[rocks.placement]\nkind = \"clustered\"\nrocks_per_cluster = 1e9\nradius_m = 0.15\n",
            &["rocks_per_cluster", "[1, 1000]"][..],
        ),
        (
            "cells.toml",
            "[terrain]\ncell_m = 0.001\n[camera]\nfar_m = 900\npitch_deg = 0\n",
            &["heightfield cells", "terrain.cell_m"][..],
        ),
    ] {
        let params = write_params(&dir, name, text);
        let t = Instant::now();
        let o = run(&[
            "synth",
            "--preset",
            "lab",
            "--frames",
            "2",
            "--params",
            s(&params),
            "-o",
            s(&out),
        ]);
        assert_bad_input(&o, needles);
        assert!(t.elapsed() < Duration::from_secs(5), "{name} was slow");
        assert!(!out.exists());
    }
}

#[test]
fn params_errors_point_at_the_users_own_line() {
    let dir = scratch("spans");
    let params = write_params(&dir, "w.toml", "[image]\nwidth = -5\n");
    let o = run(&[
        "synth",
        "--preset",
        "lab",
        "--params",
        s(&params),
        "-o",
        s(&dir.join("x")),
    ]);
    assert_bad_input(&o, &["w.toml", "line 2, column 9"]);
    let img = dir.join("f.png");
    write_png(&img, 16, 16);
    let o = run(&[
        "detect",
        "--set",
        "shape.tail=0",
        s(&img),
        "-o",
        s(&dir.join("d.txt")),
    ]);
    assert_bad_input(&o, &["<command line>: shape.tail=0:", "tail"]);
}

#[test]
fn threads_are_capped_with_a_note() {
    let dir = scratch("threads");
    let img = dir.join("f.png");
    write_png(&img, 32, 32);
    let t = Instant::now();
    let o = run(&[
        "--threads",
        "100000",
        "detect",
        s(&img),
        "-o",
        s(&dir.join("d.txt")),
    ]);
    assert_ok(&o);
    assert!(stderr(&o).contains("capped to"), "{}", stderr(&o));
    assert!(t.elapsed() < Duration::from_secs(10));
    let o = run(&[
        "--threads",
        "0",
        "detect",
        s(&img),
        "-o",
        s(&dir.join("d.txt")),
    ]);
    assert_bad_input(&o, &["--threads 0", "at least 1"]);
}

#[test]
fn pixel_limits_apply_to_saliency_and_render() {
    let dir = scratch("maxpix");
    let img = dir.join("f.png");
    write_png(&img, 40, 30);
    let o = run(&[
        "saliency",
        "--max-pixels",
        "100",
        s(&img),
        "-o",
        s(&dir.join("sal")),
    ]);
    assert_bad_input(&o, &["f.png", "over the limit of 100 pixels"]);
    assert!(!dir.join("sal").exists());
    let seq = small_seq(&dir, "seq", 2, 1);
    let gt = seq.join("gt/gt.txt");
    let o = run(&[
        "render",
        "--max-pixels",
        "100",
        "--pred",
        s(&gt),
        s(&seq),
        "-o",
        s(&dir.join("ren")),
    ]);
    assert_bad_input(&o, &["000001.png", "over the limit"]);
    assert!(!dir.join("ren").exists());
}

// ---- 2. no hangs ----

#[test]
fn render_clips_huge_boxes() {
    let dir = scratch("hugebox");
    let seq = small_seq(&dir, "seq", 2, 1);
    let pred = dir.join("pred.txt");
    std::fs::write(
        &pred,
        "1,999,1e308,1e308,1e308,1e308,1,-1,-1,-1\n2,5,-1e308,3,1e308,1e308,1,-1,-1,-1\n",
    )
    .unwrap();
    let t = Instant::now();
    let o = run(&[
        "render",
        "-q",
        "--pred",
        s(&pred),
        s(&seq),
        "-o",
        s(&dir.join("ren")),
    ]);
    assert_ok(&o);
    assert!(t.elapsed() < Duration::from_secs(10));
    assert_eq!(std::fs::read_dir(dir.join("ren")).unwrap().count(), 2);
}

#[test]
fn shape_tracker_caps_blobs_per_frame_with_a_note() {
    let dir = scratch("blobcap");
    let seq = small_seq(&dir, "seq", 3, 1);
    let out = dir.join("t.txt");
    let t = Instant::now();
    let o = run(&[
        "track",
        "--pipeline",
        "shape",
        "--set",
        "shape.min_area={pixels=1}",
        "--set",
        "shape_tracker.max_detections=5",
        s(&seq),
        "-o",
        s(&out),
    ]);
    assert_ok(&o);
    assert!(t.elapsed() < Duration::from_secs(15));
    assert!(stderr(&o).contains("max_detections = 5"), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.lines().count() > 15,
        "every detection is written: {text}"
    );
    let o = run(&[
        "track",
        "--pipeline",
        "shape",
        "--set",
        "shape_tracker.max_detections=0",
        s(&seq),
        "-o",
        s(&out),
    ]);
    assert_bad_input(&o, &["max_detections", "at least 1"]);
}

// ---- 3. atomic folders ----

#[test]
fn existing_folders_are_refused_unless_forced_and_then_replaced_whole() {
    let dir = scratch("force");
    let seq = small_seq(&dir, "seq", 5, 1);
    let params = small_params(&dir);
    let args = |extra: &[&str]| {
        let mut a = vec![
            "synth",
            "-q",
            "--preset",
            "lab",
            "--params",
            s(&params),
            "--frames",
            "2",
            "--seed",
            "9",
        ];
        a.extend_from_slice(extra);
        a.push("-o");
        a.push(s(&seq));
        run(&a)
    };
    let o = args(&[]);
    assert_bad_input(&o, &["seq", "--force"]);
    assert_eq!(
        count_frames(&seq),
        5,
        "a refused run leaves the folder as it was"
    );
    assert_ok(&args(&["--force"]));
    assert_eq!(count_frames(&seq), 2, "no stale frames after --force");
    let info = std::fs::read_to_string(seq.join("seqinfo.ini")).unwrap();
    assert!(info.contains("seqLength=2"), "{info}");
    assert!(no_tmp_entries(&dir));

    // saliency and render folders too.
    let img = seq.join("img1/000001.png");
    let sal = dir.join("sal");
    assert_ok(&run(&["saliency", s(&img), "-o", s(&sal)]));
    assert_bad_input(&run(&["saliency", s(&img), "-o", s(&sal)]), &["--force"]);
    assert_ok(&run(&["saliency", "--force", s(&img), "-o", s(&sal)]));
    let ren = dir.join("ren");
    let gt = seq.join("gt/gt.txt");
    assert_ok(&run(&[
        "render",
        "-q",
        "--pred",
        s(&gt),
        s(&seq),
        "-o",
        s(&ren),
    ]));
    assert_bad_input(
        &run(&["render", "-q", "--pred", s(&gt), s(&seq), "-o", s(&ren)]),
        &["--force"],
    );
}

#[test]
fn a_failing_folder_command_leaves_nothing() {
    let dir = scratch("partial");
    let seq = small_seq(&dir, "seq", 3, 1);
    // Frame 2 is corrupt: render fails after frame 1 is drawn.
    std::fs::write(seq.join("img1/000002.png"), b"\x89PNG\r\n\x1a\nbroken").unwrap();
    let gt = seq.join("gt/gt.txt");
    let ren = dir.join("ren");
    let o = run(&["render", "-q", "--pred", s(&gt), s(&seq), "-o", s(&ren)]);
    assert_bad_input(&o, &["000002.png"]);
    assert!(!ren.exists());
    assert!(no_tmp_entries(&dir));
}

#[test]
fn a_concurrent_writer_is_refused() {
    let dir = scratch("lock");
    let params = small_params(&dir);
    let out = dir.join("seq");
    let mut first = bin()
        .args([
            "synth",
            "-q",
            "--preset",
            "lab",
            "--params",
            s(&params),
            "--frames",
            "400",
            "-o",
        ])
        .arg(&out)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the first writer holds the folder (its temporary folder exists).
    let t = Instant::now();
    while !has_tmp_entry(&dir) && t.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(5));
    }
    let o = run(&[
        "synth",
        "-q",
        "--preset",
        "lab",
        "--params",
        s(&params),
        "--frames",
        "2",
        "--force",
        "-o",
        s(&out),
    ]);
    let _ = first.kill();
    let _ = first.wait();
    assert_bad_input(&o, &["another rocktrack process"]);
}

#[test]
fn track_checks_seq_length_and_refuses_interrupted_folders() {
    let dir = scratch("seqlength");
    let seq = small_seq(&dir, "seq", 3, 1);
    let out = dir.join("t.txt");
    std::fs::copy(seq.join("img1/000001.png"), seq.join("img1/000004.png")).unwrap();
    let o = run(&["track", s(&seq), "-o", s(&out)]);
    assert_bad_input(&o, &["seqinfo.ini", "seqLength", "says 3 frames"]);
    std::fs::remove_file(seq.join("img1/000004.png")).unwrap();
    std::fs::write(seq.join("img1/.rocktrack-tmp-abc"), b"").unwrap();
    let o = run(&["track", s(&seq), "-o", s(&out)]);
    assert_bad_input(&o, &[".rocktrack-tmp-abc", "interrupted"]);
    assert!(!out.exists());
}

// ---- 4. inputs are sacred ----

#[test]
fn outputs_that_are_inputs_are_refused() {
    let dir = scratch("sacred");
    let seq = small_seq(&dir, "seq", 2, 1);
    let img = seq.join("img1/000001.png");
    let gt = seq.join("gt/gt.txt");
    let before = (std::fs::read(&img).unwrap(), std::fs::read(&gt).unwrap());
    assert_bad_input(&run(&["detect", s(&img), "-o", s(&img)]), &["refusing"]);
    assert_bad_input(&run(&["track", s(&seq), "-o", s(&gt)]), &["refusing"]);
    let img1 = seq.join("img1");
    assert_bad_input(
        &run(&[
            "render",
            "--pred",
            s(&gt),
            s(&seq),
            "-o",
            s(&img1),
            "--force",
        ]),
        &["refusing"],
    );
    assert_bad_input(
        &run(&["eval", "--gt", s(&gt), "--pred", s(&gt), "-o", s(&gt)]),
        &["refusing"],
    );
    // Through a symlink too.
    let link = dir.join("link.png");
    std::os::unix::fs::symlink(&img, &link).unwrap();
    assert_bad_input(&run(&["detect", s(&img), "-o", s(&link)]), &["refusing"]);
    assert_eq!(
        before,
        (std::fs::read(&img).unwrap(), std::fs::read(&gt).unwrap())
    );
}

#[test]
fn outputs_honour_the_umask_and_keep_permissions() {
    use std::os::unix::fs::PermissionsExt;
    let dir = scratch("perms");
    let img = dir.join("f.png");
    write_png(&img, 32, 32);
    let out = dir.join("d.txt");
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "umask 022; exec '{}' detect -q '{}' -o '{}'",
            env!("CARGO_BIN_EXE_rocktrack"),
            s(&img),
            s(&out)
        ))
        .output()
        .unwrap();
    assert_ok(&o);
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&out), 0o644);
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o600)).unwrap();
    assert_ok(&run(&["detect", "-q", s(&img), "-o", s(&out)]));
    assert_eq!(mode(&out), 0o600, "a replaced file keeps its mode");
    // A character device is written through, not replaced.
    assert_ok(&run(&["detect", "-q", s(&img), "-o", "/dev/null"]));
}

// ---- 5. deterministic, accurate errors ----

#[test]
fn the_first_bad_frame_is_named_on_any_thread_count() {
    let dir = scratch("firstbad");
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    for k in 1..=12 {
        let p = frames.join(format!("{k:06}.png"));
        if [3, 9, 11].contains(&k) {
            std::fs::write(&p, b"not a png").unwrap();
        } else {
            write_png(&p, 48, 32);
        }
    }
    std::fs::write(frames.join(".hidden.png"), b"not a frame").unwrap();
    for threads in ["1", "2", "4"] {
        for cmd in ["detect", "track"] {
            for _ in 0..4 {
                let o = run(&[
                    "--threads",
                    threads,
                    cmd,
                    "-q",
                    s(&frames),
                    "-o",
                    s(&dir.join("o.txt")),
                ]);
                assert_bad_input(&o, &["000003.png"]);
            }
        }
    }
    std::fs::remove_file(frames.join("000003.png")).unwrap();
    std::fs::remove_file(frames.join("000009.png")).unwrap();
    std::fs::remove_file(frames.join("000011.png")).unwrap();
    // The hidden file is skipped: 9 frames.
    let o = run(&["detect", "-q", s(&frames), "-o", s(&dir.join("o.txt"))]);
    assert_ok(&o);
}

#[test]
fn truncated_jpegs_long_fields_and_idle_experiments_are_errors() {
    let dir = scratch("messages");
    let jpg = dir.join("f.jpg");
    let plane = |f: fn(usize, usize) -> f32| {
        rocktrack_core::Plane::from_shape_fn((32, 48), |(y, x)| f(y, x))
    };
    let frame = rocktrack_core::RgbFrame::new(
        plane(|_, x| (x * 5) as f32),
        plane(|y, _| (y * 7) as f32),
        plane(|y, x| ((x * y) % 200) as f32),
    )
    .unwrap();
    rocktrack_io::write_jpeg_rgb(&jpg, &frame, 90).unwrap();
    let bytes = std::fs::read(&jpg).unwrap();
    std::fs::write(&jpg, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let o = run(&["detect", s(&jpg), "-o", s(&dir.join("d.txt"))]);
    assert_bad_input(&o, &["f.jpg", "truncated JPEG"]);

    let mot = dir.join("long.txt");
    std::fs::write(&mot, format!("1,1,{},0,5,5,1\n", "z".repeat(1_000_000))).unwrap();
    let o = run(&["eval", "--gt", s(&mot), "--pred", s(&mot)]);
    assert_bad_input(&o, &["long.txt:1"]);
    assert!(o.stderr.len() < 1000, "{} bytes of message", o.stderr.len());

    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    assert_bad_input(&run(&["experiment", s(&empty)]), &["no experiment files"]);
    let exp = write_params(
        &dir,
        "e.toml",
        "name = \"e\"\n[dataset]\nkind = \"synth\"\npreset = \"lab\"\n",
    );
    assert_bad_input(
        &run(&["experiment", "--max-frames", "0", s(&exp)]),
        &["--max-frames 0"],
    );
}

// ---- kill tests: SIGKILL at random points ----

/// A tiny deterministic generator for kill delays.
struct Lcg(u64);

impl Lcg {
    fn next_ms(&mut self, max_ms: u64) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) % max_ms.max(1)
    }
}

/// Kill trials per command: 3 in the test suite (CI stays fast), more with
/// `ROCKTRACK_KILL_TRIALS=20 cargo test -p rocktrack-cli --test hardening killed`.
fn kill_trial_count() -> usize {
    std::env::var("ROCKTRACK_KILL_TRIALS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3)
}

/// Runs `args` [`kill_trial_count`] times, killing it with SIGKILL after a random delay below
/// `max_ms`, and after each trial calls `check` on the output (which must hold nothing or a
/// complete result).
fn kill_trials(args: &[&str], max_ms: u64, seed: u64, check: impl Fn()) {
    let mut rng = Lcg(seed);
    let (mut killed, mut finished) = (0, 0);
    for _ in 0..kill_trial_count() {
        let mut child = bin()
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(rng.next_ms(max_ms)));
        match child.try_wait() {
            Ok(Some(_)) => finished += 1,
            _ => killed += 1,
        }
        let _ = child.kill();
        let _ = child.wait();
        check();
    }
    // Shown with --nocapture: how many trials were killed mid-run.
    eprintln!(
        "kill trials {}: {killed} killed, {finished} finished first",
        args[0]
    );
}

/// `dir` holds nothing, or a complete sequence of `n` frames (seqinfo, gt, scene.toml).
fn complete_or_absent(dir: &Path, n: usize) {
    if !dir.exists() {
        return;
    }
    let info = std::fs::read_to_string(dir.join("seqinfo.ini")).expect("seqinfo.ini");
    assert!(info.contains(&format!("seqLength={n}")), "{info}");
    assert_eq!(count_frames(dir), n);
    assert!(dir.join("gt/gt.txt").exists() && dir.join("scene.toml").exists());
    assert!(no_tmp_entries(dir));
}

#[test]
fn killed_synth_and_track_leave_nothing_or_the_previous_result() {
    let dir = scratch("kill-synth");
    let params = small_params(&dir);
    let out = dir.join("seq");
    kill_trials(
        &[
            "synth",
            "-q",
            "--preset",
            "lab",
            "--params",
            s(&params),
            "--frames",
            "6",
            "--force",
            "-o",
            s(&out),
        ],
        400,
        1,
        || complete_or_absent(&out, 6),
    );
    // Now a complete result exists: a killed --force run keeps it or replaces it whole.
    small_seq(&dir, "seq", 6, 1);
    kill_trials(
        &[
            "synth",
            "-q",
            "--preset",
            "lab",
            "--params",
            s(&params),
            "--frames",
            "6",
            "--seed",
            "2",
            "--force",
            "-o",
            s(&out),
        ],
        400,
        2,
        || complete_or_absent(&out, 6),
    );
    let pred = dir.join("pred.txt");
    assert_ok(&run(&["track", "-q", s(&out), "-o", s(&pred)]));
    let good = std::fs::read(&pred).unwrap();
    kill_trials(&["track", "-q", s(&out), "-o", s(&pred)], 150, 3, || {
        assert_eq!(std::fs::read(&pred).unwrap(), good);
    });
}

#[test]
fn killed_saliency_render_and_experiment_leave_nothing_or_the_previous_result() {
    let dir = scratch("kill-figs");
    let seq = small_seq(&dir, "seq", 4, 1);
    let img = seq.join("img1/000001.png");
    let sal = dir.join("sal");
    let n_figures = |d: &Path| std::fs::read_dir(d).map_or(0, |r| r.count());
    kill_trials(
        &["saliency", s(&img), "-o", s(&sal), "--force"],
        150,
        4,
        || {
            assert!(matches!(n_figures(&sal), 0 | 8), "{}", n_figures(&sal));
        },
    );
    let gt = seq.join("gt/gt.txt");
    let ren = dir.join("ren");
    kill_trials(
        &[
            "render",
            "-q",
            "--pred",
            s(&gt),
            s(&seq),
            "-o",
            s(&ren),
            "--force",
        ],
        200,
        5,
        || assert!(matches!(n_figures(&ren), 0 | 4), "{}", n_figures(&ren)),
    );
    let params = small_params(&dir);
    let exp = write_params(
        &dir,
        "exp.toml",
        &format!(
            "name = \"k\"\n[dataset]\nkind = \"synth\"\npreset = \"lab\"\nframes = 3\n[dataset.overrides]\nimage = {{ width = 96, height = 64 }}\n# {}\n",
            params.display()
        ),
    );
    let report = dir.join("report");
    let cache = dir.join("cache");
    kill_trials(
        &[
            "experiment",
            "-q",
            "--force",
            "--cache",
            s(&cache),
            "--report",
            s(&report),
            s(&exp),
        ],
        600,
        6,
        || {
            if report.exists() {
                assert!(report.join("REPORT.md").exists());
            }
            // The cache holds complete sequences only.
            for e in std::fs::read_dir(&cache).into_iter().flatten().flatten() {
                if e.file_name().to_string_lossy().starts_with('.') {
                    continue;
                }
                complete_or_absent(&e.path(), 3);
            }
        },
    );
}

// ---- helpers ----

fn write_png(path: &Path, w: usize, h: usize) {
    let v = |y: usize, x: usize| {
        if (x / 6 + y / 6).is_multiple_of(2) {
            200.0
        } else {
            40.0
        }
    };
    let plane = |k: f32| rocktrack_core::Plane::from_shape_fn((h, w), |(y, x)| v(y, x) * k);
    let frame = rocktrack_core::RgbFrame::new(plane(1.0), plane(0.9), plane(0.8)).unwrap();
    rocktrack_io::write_png_rgb(path, &frame).unwrap();
}

fn count_frames(seq: &Path) -> usize {
    std::fs::read_dir(seq.join("img1")).map_or(0, |r| r.count())
}

fn has_tmp_entry(dir: &Path) -> bool {
    std::fs::read_dir(dir).unwrap().flatten().any(|e| {
        e.file_name()
            .to_string_lossy()
            .starts_with(".rocktrack-tmp-")
    })
}

fn no_tmp_entries(dir: &Path) -> bool {
    !has_tmp_entry(dir)
}
