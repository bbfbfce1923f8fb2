//! The archive commands end to end (issue 20): `rocktrack manifest`, `detect`/`track
//! --manifest --shard` (concurrent shards, re-runs, a shard killed with SIGKILL and
//! restarted), the Slurm and Kubernetes recipes of `docs/scale-out.md`, and `eval
//! --manifest`.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::Mutex;

use support::{assert_bad_input, bin, run, s, stderr};

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A path `<target tmp>/archive/<name>` where nothing is (yet).
fn fresh(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("archive");
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    let _ = std::fs::remove_file(&p);
    let _ = std::fs::remove_dir_all(&p);
    p
}

/// A synthetic MOTChallenge sequence (`rocktrack synth`), rendered once per (preset, frames,
/// seed) for all tests of this file.
fn synth_seq(preset: &str, frames: usize, seed: u64) -> PathBuf {
    static LOCK: Mutex<()> = Mutex::new(());
    let _one_at_a_time = LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("archive-synth")
        .join(format!("{preset}-{frames}-{seed}"));
    if !dir.join("gt/gt.txt").exists() {
        let o = run(&[
            "--quiet",
            "synth",
            "--preset",
            preset,
            "--frames",
            &frames.to_string(),
            "--seed",
            &seed.to_string(),
            "-o",
            s(&dir),
        ]);
        assert!(o.status.success(), "synth failed: {}", stderr(&o));
    }
    dir
}

/// Copies sequence folder `seq` (seqinfo.ini, img1/, gt/) to `dest`.
fn copy_sequence(seq: &Path, dest: &Path) {
    for sub in ["img1", "gt"] {
        std::fs::create_dir_all(dest.join(sub)).unwrap();
        for e in std::fs::read_dir(seq.join(sub)).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, dest.join(sub).join(p.file_name().unwrap())).unwrap();
        }
    }
    std::fs::copy(seq.join("seqinfo.ini"), dest.join("seqinfo.ini")).unwrap();
}

/// An archive under `root`: two copies of a 4-frame SEEKER sequence (MOTChallenge folders), a
/// folder with one of its frames and an image list of two of them.
fn make_archive(root: &Path) {
    let seq = synth_seq("seeker", 4, 3);
    for name in ["sol2/seq", "sol10/seq"] {
        copy_sequence(&seq, &root.join(name));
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
    let root = fresh(&format!("{name}-root"));
    make_archive(&root);
    let manifest = fresh(&format!("{name}-manifest.jsonl"));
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
    let again = fresh("archive-again.jsonl");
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
    let none = fresh("archive-none.jsonl");
    let empty = fresh("archive-empty");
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
    let whole = fresh("shard-whole");
    assert!(track("0/1", &whole).wait().unwrap().success());
    // Four shards as four concurrent processes into one folder.
    let parts = fresh("shard-parts");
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
    let direct = fresh("shard-direct.txt");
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
    // The same resolved config spelled otherwise is the same run; a pixel limit only refuses.
    let o = run(&[
        "track",
        "--set",
        "detector=shape",
        "--max-pixels",
        "1000000",
        "--manifest",
        m,
        r,
        "-o",
        s(&whole),
    ]);
    assert!(
        stderr(&o).contains("0 sequences run, 4 already done"),
        "{}",
        stderr(&o)
    );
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
    let none = fresh("shard-none");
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
    // Archive outputs are MOT text (what `eval --manifest` reads): another format is refused.
    for format in ["csv", "jsonl", "json", "coco"] {
        let o = run(&[
            "track",
            "--manifest",
            m,
            "--format",
            format,
            r,
            "-o",
            none.to_str().unwrap(),
        ]);
        assert_bad_input(&o, &["--format", format]);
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
    let whole = fresh("recipe-whole");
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
        let out = fresh(&format!("recipe-{var}"));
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

/// Every path below `dir` (folders that vanish while they are listed, as a running shard's
/// scratch folders do, are skipped).
fn entries(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p.clone());
            }
            out.push(p);
        }
    }
    out.sort();
    out
}

/// Every entry below `dir` whose name starts with `.rocktrack-tmp-` (a temporary file or
/// scratch folder).
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut t = entries(dir);
    t.retain(|p| {
        p.file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with(".rocktrack-tmp-")
    });
    t
}

/// The `.done` records below `dir` (not counting those in scratch folders).
fn records(dir: &Path) -> usize {
    entries(dir)
        .iter()
        .filter(|p| {
            p.extension().is_some_and(|x| x == "done")
                && !p.to_string_lossy().contains(".rocktrack-tmp-")
        })
        .count()
}

/// Five 8-frame SEEKER sequences `sol<k>/drive` under `<name>-root` and their manifest.
fn drives(name: &str) -> (PathBuf, PathBuf) {
    let root = fresh(&format!("{name}-root"));
    for k in 1..=5u64 {
        copy_sequence(
            &synth_seq("seeker", 8, k),
            &root.join(format!("sol{k}/drive")),
        );
    }
    let manifest = fresh(&format!("{name}-manifest.jsonl"));
    let o = run(&["manifest", s(&root), "-o", s(&manifest)]);
    assert!(o.status.success(), "{}", stderr(&o));
    (root, manifest)
}

#[test]
fn a_shard_killed_mid_run_restarts_with_the_bytes_of_an_unkilled_run() {
    let (root, manifest) = drives("kill");
    let track = |out: &Path| {
        let mut c = bin();
        c.args([
            "--quiet",
            "--threads",
            "1",
            "track",
            "--pipeline",
            "saliency",
        ])
        .args(["--manifest", s(&manifest), s(&root), "-o", s(out)]);
        c
    };
    let whole = fresh("kill-whole");
    let o = track(&whole).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let expected = tree(&whole);
    assert_eq!(expected.len(), 10);

    // Killed twice: once after the first sequence is finished, once after the second, each
    // time while the next sequence is being run (its scratch folder is there).
    let out = fresh("kill-out");
    // A scratch folder of a sequence without its record: a sequence in progress.
    let in_progress = || -> Vec<PathBuf> {
        let mut t = temporaries(&out);
        t.retain(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            name.starts_with(".rocktrack-tmp-drive-") && !p.with_file_name("drive.done").exists()
        });
        t
    };
    for finished in 1..=2 {
        // A kill can land between two sequences (in the microseconds after a record is
        // renamed into place): that is fine too, but then try again for one mid-sequence.
        for attempt in 1.. {
            assert!(
                attempt <= 3,
                "no kill landed while a sequence was in progress"
            );
            let mut child = track(&out).spawn().unwrap();
            while !out.is_dir() || records(&out) < finished || in_progress().is_empty() {
                assert!(
                    child.try_wait().unwrap().is_none(),
                    "the run ended before it could be killed"
                );
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
            child.kill().unwrap(); // SIGKILL
            assert!(!child.wait().unwrap().success());
            if !in_progress().is_empty() {
                break;
            }
        }
        let n = records(&out);
        assert!((finished..5).contains(&n), "{n} sequences finished");
        // Whatever is in place is complete: finished sequences have the unkilled bytes.
        let now = tree(&out);
        for (name, bytes) in now.iter().filter(|(n, _)| !n.contains(".rocktrack-tmp-")) {
            let want = expected.iter().find(|(n, _)| n == name).unwrap();
            assert_eq!(&want.1, bytes, "{name} differs from the unkilled run's");
        }
    }
    // The restart runs exactly the unfinished sequences.
    let before = records(&out);
    let o = bin()
        .args([
            "track",
            "--threads",
            "1",
            "--pipeline",
            "saliency",
            "--manifest",
        ])
        .args([s(&manifest), s(&root), "-o", s(&out)])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = format!("{} sequences run, {before} already done", 5 - before);
    assert!(stderr(&o).contains(&summary), "{}", stderr(&o));
    assert_eq!(tree(&out), expected, "same files, same bytes, no duplicate");
    assert_eq!(
        temporaries(&out),
        Vec::<PathBuf>::new(),
        "no temporary left"
    );
}

/// `rocktrack --quiet track --pipeline shape --manifest M ROOT -o OUT`, which must succeed.
fn shape_run(manifest: &Path, root: &Path, out: &Path) {
    let o = run(&[
        "--quiet",
        "track",
        "--pipeline",
        "shape",
        "--manifest",
        s(manifest),
        s(root),
        "-o",
        s(out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Three SEEKER sequences `seqA..seqC` (MOTChallenge folders with ground truth) side by side
/// under `<name>-root`, their manifest, and a shape-pipeline `--manifest` run into
/// `<name>-out`.
fn flat_run(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let root = fresh(&format!("{name}-root"));
    for (seq, seed) in [("seqA", 3), ("seqB", 4), ("seqC", 5)] {
        copy_sequence(&synth_seq("seeker", 4, seed), &root.join(seq));
    }
    let manifest = fresh(&format!("{name}-manifest.jsonl"));
    let o = run(&["manifest", s(&root), "-o", s(&manifest)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = fresh(&format!("{name}-out"));
    shape_run(&manifest, &root, &out);
    (root, manifest, out)
}

/// `rocktrack eval --manifest M --gt ROOT --pred OUT` and `extra` arguments.
fn eval_manifest(manifest: &Path, root: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "eval",
        "--manifest",
        s(manifest),
        "--gt",
        s(root),
        "--pred",
        s(out),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

#[test]
fn eval_manifest_reports_each_sequence_and_combined_as_the_folder_eval_does() {
    let (root, manifest, out) = flat_run("evalm");
    for format in ["table", "json"] {
        let folders = run(&[
            "eval",
            "--gt",
            s(&root),
            "--pred",
            s(&out),
            "--format",
            format,
        ]);
        assert!(folders.status.success(), "{}", stderr(&folders));
        let report = fresh(&format!("evalm-report.{format}"));
        let with = eval_manifest(
            &manifest,
            &root,
            &out,
            &["--format", format, "-o", s(&report)],
        );
        assert!(with.status.success(), "{}", stderr(&with));
        assert_eq!(stdout(&with), stdout(&folders), "{format}");
        assert_eq!(std::fs::read_to_string(&report).unwrap(), stdout(&with));
    }
    let table = stdout(&eval_manifest(&manifest, &root, &out, &[]));
    for row in ["seqA:", "seqB:", "seqC:", "COMBINED:"] {
        assert!(table.contains(row), "{row} missing in {table}");
    }

    // Nested ids (which folder eval cannot pair) and sequences without ground truth: those
    // are named in a note and the others scored under their ids.
    let (root, manifest) = archive_with_manifest("evaln");
    let out = fresh("evaln-out");
    shape_run(&manifest, &root, &out);
    let o = eval_manifest(&manifest, &root, &out, &["--format", "json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2 of the 4 sequences have no ground truth")
            && stderr(&o).contains("\"picks.lst\", \"stills\""),
        "{}",
        stderr(&o)
    );
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let names: Vec<&str> = v["sequences"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["sol2/seq", "sol10/seq"]);
    // Both are the same frames tracked the same way: each scores as the single sequence.
    let single = run(&[
        "eval",
        "--gt",
        &format!("{}/sol2/seq", s(&root)),
        "--pred",
        s(&out.join("sol2/seq.txt")),
        "--format",
        "json",
    ]);
    let one: serde_json::Value = serde_json::from_str(&stdout(&single)).unwrap();
    assert_eq!(v["sequences"][0]["paper"], one["sequences"][0]["paper"]);
    assert_eq!(v["sequences"][0]["hota"], one["sequences"][0]["hota"]);
}

#[test]
fn eval_manifest_refuses_incomplete_duplicated_and_mixed_runs() {
    let (root, manifest, out) = flat_run("evalbad");
    let report = fresh("evalbad-report.txt");
    let eval = |m: &Path| eval_manifest(m, &root, &out, &["-o", s(&report)]);
    let refused = |m: &Path, needles: &[&str]| {
        assert_bad_input(&eval(m), needles);
        assert!(!report.exists(), "nothing written on error");
    };
    let keep = |p: &Path| std::fs::read(p).unwrap();
    let (txt, done) = (out.join("seqB.txt"), out.join("seqB.done"));
    let (txt_bytes, done_bytes) = (keep(&txt), keep(&done));

    // A sequence not run (or its predictions lost).
    std::fs::remove_file(&txt).unwrap();
    refused(
        &manifest,
        &["no predictions for 1 of the 3 sequences", "\"seqB\""],
    );
    std::fs::write(&txt, &txt_bytes).unwrap();
    // Predictions without a finished record: a killed run, or a truncated record.
    std::fs::remove_file(&done).unwrap();
    refused(&manifest, &["no finished .done record", "\"seqB\""]);
    std::fs::write(&done, &done_bytes[..done_bytes.len() / 2]).unwrap();
    refused(&manifest, &["no finished .done record", "\"seqB\""]);
    // A record of another run's options.
    let other = String::from_utf8(done_bytes.clone()).unwrap();
    let digest = other.rsplit('"').nth(1).unwrap().to_string();
    std::fs::write(&done, other.replace(&digest, "00000000deadbeef")).unwrap();
    refused(
        &manifest,
        &["different options", "00000000deadbeef", "\"seqB\""],
    );
    std::fs::write(&done, &done_bytes).unwrap();
    // The same sequence twice: `seqA.txt` and a stale `seqA/…` prediction beside it.
    std::fs::create_dir_all(out.join("seqA")).unwrap();
    std::fs::write(out.join("seqA/pred.txt"), &txt_bytes).unwrap();
    refused(
        &manifest,
        &[
            "seqA/pred.txt",
            "not the output of any sequence",
            "duplicate",
        ],
    );
    std::fs::remove_dir_all(out.join("seqA")).unwrap();
    assert!(eval(&manifest).status.success());
    std::fs::remove_file(&report).unwrap();

    // A manifest naming a sequence the archive lacks, and a changed file list.
    let text = std::fs::read_to_string(&manifest).unwrap();
    let missing = fresh("evalbad-missing.jsonl");
    std::fs::write(&missing, text.replace("\"seqC\"", "\"seqD\"")).unwrap();
    refused(
        &missing,
        &["evalbad-missing.jsonl:3", "\"seqD\"", "not found"],
    );
    std::fs::copy(
        root.join("seqA/img1/000001.png"),
        root.join("seqA/img1/000005.png"),
    )
    .unwrap();
    refused(
        &manifest,
        &["evalbad-manifest.jsonl:1", "\"seqA\"", "file list changed"],
    );
    std::fs::remove_file(root.join("seqA/img1/000005.png")).unwrap();

    // Bad shard specs, for detect as for track (see the sharded test): nothing written.
    let none = fresh("evalbad-none");
    for spec in ["5/4", "0/0", "a/b"] {
        let o = run(&[
            "detect",
            "--manifest",
            s(&manifest),
            "--shard",
            spec,
            s(&root),
            "-o",
            s(&none),
        ]);
        assert_bad_input(&o, &["--shard", spec]);
    }
    assert!(!none.exists());
}
