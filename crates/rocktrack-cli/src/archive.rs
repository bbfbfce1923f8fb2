//! Archive runs (issue 20): `rocktrack manifest` lists the sequences of an archive, one JSON
//! line each, and `detect`/`track --manifest M --shard I/N` run the sequences of one shard
//! (`rocktrack_io::assign_shards`), so that the workers of a Slurm array or a Kubernetes
//! Indexed Job share an archive without a scheduler of their own.
//!
//! A shard run first checks every sequence of its shard against the manifest (missing
//! sequence, changed file list: exit 2, nothing written), then runs them in manifest order.
//! Each sequence's output `OUT/<id>.txt` and then its record `OUT/<id>.done` (the manifest
//! entry and a digest of the run's options) are written through a scratch folder
//! `.rocktrack-tmp-<name>-<random>` beside them and renamed into place
//! ([`rocktrack_io::SequenceOutput`]): a re-run skips a sequence whose record matches and
//! removes the scratch folders of killed runs, so a killed worker loses at most the sequence
//! it was running and never leaves a partial, duplicate or temporary file behind.

use std::path::{Path, PathBuf};

use clap::{Args, Parser};
use rocktrack_io::{DoneRecord, ManifestEntry, SequenceOutput};

use crate::{Failure, Globals, RunArgs};

#[derive(Debug, Args)]
pub(crate) struct ManifestArgs {
    /// Root of the archive: MOTChallenge folders, folders of frames and `*.lst` image lists
    /// anywhere below it.
    root: PathBuf,
    /// Where to write the manifest (JSON Lines; default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
}

pub(crate) fn manifest(args: &ManifestArgs, g: &Globals) -> Result<(), Failure> {
    if !args.root.is_dir() {
        return Err(Failure::input(format!(
            "{}: not a folder (the archive root)",
            args.root.display()
        )));
    }
    if let Some(out) = &args.output {
        crate::guard::refuse_input_as_output(out, std::slice::from_ref(&args.root))?;
    }
    let entries = rocktrack_io::discover(&args.root)?;
    let text = rocktrack_io::manifest_to_string(&entries);
    match &args.output {
        Some(out) => {
            rocktrack_io::write_atomic(out, text.as_bytes())?;
            if !g.quiet {
                let frames: usize = entries.iter().map(|e| e.frames).sum();
                eprintln!(
                    "rocktrack: {} sequences, {frames} frames -> {}",
                    entries.len(),
                    out.display()
                );
            }
        }
        None => print!("{text}"),
    }
    Ok(())
}

/// Shard `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Shard {
    pub index: usize,
    pub count: usize,
}

/// Parses `I/N` (`0 ≤ I < N`), or `env/N` with I from `SLURM_ARRAY_TASK_ID` (Slurm job
/// arrays) or else `JOB_COMPLETION_INDEX` (Kubernetes Indexed Jobs), read through `var`.
pub(crate) fn parse_shard(
    text: &str,
    var: impl Fn(&str) -> Option<String>,
) -> Result<Shard, Failure> {
    let bad = |why: &str| Failure::input(format!("--shard {text}: {why}"));
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| bad("expected I/N (e.g. 0/4) or env/N"))?;
    let count: usize = n
        .trim()
        .parse()
        .map_err(|_| bad("N must be a whole number"))?;
    if count == 0 {
        return Err(bad("N must be at least 1"));
    }
    let (index_text, from) = if i.trim() == "env" {
        ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"]
            .iter()
            .find_map(|k| var(k).map(|v| (v, format!(" (from {k})"))))
            .ok_or_else(|| bad("neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set"))?
    } else {
        (i.to_string(), String::new())
    };
    let index: usize = index_text
        .trim()
        .parse()
        .map_err(|_| bad(&format!("I{from} = {index_text:?} is not a whole number")))?;
    if index >= count {
        return Err(bad(&format!(
            "I{from} = {index} must be below N = {count} (0-based)"
        )));
    }
    Ok(Shard { index, count })
}

/// `detect`/`track` over the sequences of one shard of a manifest (see the module docs).
pub(crate) fn run_shard(args: &RunArgs, g: &Globals, track: bool) -> Result<(), Failure> {
    let manifest = args
        .manifest
        .as_deref()
        .ok_or_else(|| Failure::input("--shard needs --manifest"))?;
    let shard = match &args.shard {
        Some(text) => parse_shard(text, |k| std::env::var(k).ok())?,
        None => Shard { index: 0, count: 1 },
    };
    if let Some(format) = args.format.filter(|f| *f != crate::OutFormat::Mot) {
        return Err(Failure::input(format!(
            "--format {}: archive runs write MOT text, OUT/<id>.txt (what eval --manifest reads)",
            format_name(format)
        )));
    }
    let root = &args.input;
    if !root.is_dir() {
        return Err(Failure::input(format!(
            "{}: not a folder (with --manifest, INPUT is the archive root)",
            root.display()
        )));
    }
    let text = std::fs::read_to_string(manifest)
        .map_err(|e| Failure::input(format!("{}: {e}", manifest.display())))?;
    let entries = rocktrack_io::parse_manifest(&text, manifest)?;
    rocktrack_io::check_output_names(&entries, manifest)?;
    let shards = rocktrack_io::assign_shards(&entries, shard.count);
    let mine: Vec<(usize, &ManifestEntry)> = entries
        .iter()
        .enumerate()
        .filter(|(i, _)| shards[*i] == shard.index)
        .collect();
    // Every sequence of the shard is checked before anything is written.
    for &(i, e) in &mine {
        rocktrack_io::verify(root, e, manifest, manifest_line(&text, i))?;
    }
    crate::guard::refuse_input_as_output(&args.output, std::slice::from_ref(root))?;
    std::fs::create_dir_all(&args.output)
        .map_err(|e| Failure::input(format!("{}: {e}", args.output.display())))?;
    let digest = options_digest(args, track)?;
    let (mut ran, mut skipped) = (0, 0);
    for &(_, e) in &mine {
        let out = SequenceOutput::new(&args.output, &e.id);
        let record = DoneRecord::new(e, &digest);
        if out.is_finished(&record) {
            out.remove_leftovers()?;
            skipped += 1;
            continue;
        }
        out.write(
            |predictions: &Path| {
                let mut one = args.clone();
                one.manifest = None;
                one.shard = None;
                one.input = root.join(&e.id);
                one.output = predictions.to_path_buf();
                // The per-sequence summary would name the scratch file; the shard prints its
                // own line per sequence below.
                let inner = Globals {
                    quiet: true,
                    timings: g.timings,
                    typed: g.typed.clone(),
                };
                crate::commands::detect(&one, &inner, track)
            },
            &record,
        )?;
        ran += 1;
        if !g.quiet {
            eprintln!("rocktrack: {} ({} frames) done", e.id, e.frames);
        }
    }
    if !g.quiet {
        eprintln!(
            "rocktrack: shard {}/{}: {ran} sequences run, {skipped} already done, {} in the manifest -> {}",
            shard.index,
            shard.count,
            entries.len(),
            args.output.display()
        );
    }
    Ok(())
}

/// `(name, ground truth, predictions)` per sequence for `eval`: from `--manifest` (see
/// [`manifest_pairs`]; `note`: print its note on unscored sequences) or else from the
/// folders or files given ([`crate::evaluate::sequence_pairs`]).
pub(crate) fn eval_pairs(
    manifest: Option<&Path>,
    gt: &Path,
    pred: &Path,
    note: bool,
) -> Result<Vec<(String, PathBuf, PathBuf)>, Failure> {
    match manifest {
        Some(m) => manifest_pairs(m, gt, pred, note),
        None => crate::evaluate::sequence_pairs(gt, pred),
    }
}

/// `eval --manifest M --gt ROOT --pred OUT`: the sequences of `M` that have ground truth
/// (`ROOT/<id>/gt/gt.txt`), named by id, with their predictions `OUT/<id>.txt`, after checking
/// that `OUT` holds exactly one finished run of the manifest: every sequence's predictions and
/// a `.done` record for this manifest entry, one options digest for all, and no other
/// prediction or record files (a duplicate or stale output). The archive must still match the
/// manifest. Sequences without ground truth are named in a note on stderr (if `note`).
fn manifest_pairs(
    manifest: &Path,
    root: &Path,
    pred: &Path,
    note: bool,
) -> Result<Vec<(String, PathBuf, PathBuf)>, Failure> {
    let text = std::fs::read_to_string(manifest)
        .map_err(|e| Failure::input(format!("{}: {e}", manifest.display())))?;
    let entries = rocktrack_io::parse_manifest(&text, manifest)?;
    rocktrack_io::check_output_names(&entries, manifest)?;
    for (what, dir) in [
        ("--gt (the archive root)", root),
        ("--pred (the run's output folder)", pred),
    ] {
        if !dir.is_dir() {
            return Err(Failure::input(format!(
                "{}: not a folder; with --manifest, {what} must be one",
                dir.display()
            )));
        }
    }
    for (i, e) in entries.iter().enumerate() {
        rocktrack_io::verify(root, e, manifest, manifest_line(&text, i))?;
    }
    let outputs: Vec<SequenceOutput> = entries
        .iter()
        .map(|e| SequenceOutput::new(pred, &e.id))
        .collect();
    let ids = |which: &[usize]| {
        list(
            &which
                .iter()
                .map(|&i| format!("{:?}", entries[i].id))
                .collect::<Vec<_>>(),
        )
    };
    let missing: Vec<usize> = (0..entries.len())
        .filter(|&i| !outputs[i].predictions().is_file())
        .collect();
    if !missing.is_empty() {
        return Err(Failure::input(format!(
            "{}: no predictions for {} of the {} sequences of {} ({}); run them first (a re-run \
             of the shards does only what is missing)",
            pred.display(),
            missing.len(),
            entries.len(),
            manifest.display(),
            ids(&missing)
        )));
    }
    let records: Vec<Option<rocktrack_io::DoneRecord>> = outputs
        .iter()
        .map(|o| {
            std::fs::read_to_string(o.record())
                .ok()
                .and_then(|t| rocktrack_io::DoneRecord::parse(&t))
        })
        .collect();
    let unfinished: Vec<usize> = (0..entries.len())
        .filter(|&i| !records[i].as_ref().is_some_and(|r| r.is_for(&entries[i])))
        .collect();
    if !unfinished.is_empty() {
        return Err(Failure::input(format!(
            "{}: {} of the {} sequences have no finished .done record for this manifest entry \
             ({}): a killed run, or outputs of another manifest; run the shards again",
            pred.display(),
            unfinished.len(),
            entries.len(),
            ids(&unfinished)
        )));
    }
    // Invariant: every record is Some here (checked just above).
    let digests: Vec<&str> = records
        .iter()
        .flatten()
        .map(|r| r.options.as_str())
        .collect();
    if let Some(k) = digests.iter().position(|d| *d != digests[0]) {
        return Err(Failure::input(format!(
            "{}: sequences {:?} and {:?} were run with different options (digests {} and {}); \
             run them again with one set of options",
            pred.display(),
            entries[0].id,
            entries[k].id,
            digests[0],
            digests[k]
        )));
    }
    let expected: std::collections::BTreeSet<PathBuf> = outputs
        .iter()
        .flat_map(|o| [o.predictions(), o.record()])
        .collect();
    let mut stray = Vec::new();
    find_outputs(pred, &mut stray)
        .map_err(|e| Failure::input(format!("{}: {e}", pred.display())))?;
    stray.retain(|p| !expected.contains(p));
    if !stray.is_empty() {
        stray.sort();
        let names: Vec<String> = stray
            .iter()
            .map(|p| p.strip_prefix(pred).unwrap_or(p).display().to_string())
            .collect();
        return Err(Failure::input(format!(
            "{}: {} not the output of any sequence of {} (a duplicate or a stale output); \
             remove {}",
            pred.display(),
            list(&names),
            manifest.display(),
            if names.len() == 1 { "it" } else { "them" }
        )));
    }
    let mut pairs = Vec::new();
    let mut no_gt = Vec::new();
    for (i, e) in entries.iter().enumerate() {
        let gt = root.join(&e.id).join("gt/gt.txt");
        if gt.is_file() {
            pairs.push((e.id.clone(), gt, outputs[i].predictions()));
        } else {
            no_gt.push(i);
        }
    }
    if pairs.is_empty() {
        return Err(Failure::input(format!(
            "{}: none of the {} sequences of {} has ground truth (<sequence>/gt/gt.txt)",
            root.display(),
            entries.len(),
            manifest.display()
        )));
    }
    if note && !no_gt.is_empty() {
        eprintln!(
            "rocktrack: note: {} of the {} sequences have no ground truth (<sequence>/gt/gt.txt) \
             and are not scored: {}",
            no_gt.len(),
            entries.len(),
            ids(&no_gt)
        );
    }
    Ok(pairs)
}

/// The prediction and record files (`*.txt`, `*.done`) below `dir`, hidden entries (and so
/// scratch folders) skipped.
fn find_outputs(dir: &Path, found: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for e in std::fs::read_dir(dir)? {
        let path = e?.path();
        if path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        {
            continue;
        }
        if path.is_dir() {
            find_outputs(&path, found)?;
        } else if path.extension().is_some_and(|x| x == "txt" || x == "done") {
            found.push(path);
        }
    }
    Ok(())
}

/// Up to five items, then how many more.
fn list(items: &[String]) -> String {
    let shown = items.iter().take(5).cloned().collect::<Vec<_>>().join(", ");
    match items.len() {
        n if n > 5 => format!("{shown} and {} more", n - 5),
        _ => shown,
    }
}

/// 1-based line of the `i`-th entry of a manifest.
fn manifest_line(text: &str, i: usize) -> usize {
    rocktrack_io::entry_lines(text).get(i).copied().unwrap_or(0)
}

/// The `--format` value naming `format`.
fn format_name(format: crate::OutFormat) -> &'static str {
    match format {
        crate::OutFormat::Mot => "mot",
        crate::OutFormat::Jsonl => "jsonl",
        crate::OutFormat::Json => "json",
        crate::OutFormat::Csv => "csv",
        crate::OutFormat::Coco => "coco",
    }
}

/// The options digest of a run (see [`rocktrack_io::run_options`]): the resolved config, so
/// that the same run gets the same digest from the command line or from Python, whichever
/// flags spelled it, and a re-run with other options does not skip sequences finished with
/// the old ones.
fn options_digest(args: &RunArgs, track: bool) -> Result<String, Failure> {
    let (config, _) = crate::commands::run_config(args)?;
    let json = serde_json::to_string(&config).map_err(Failure::internal)?;
    let format = format_name(crate::output::format_for(
        Path::new("x.txt"),
        args.format,
        false,
    ));
    let mode = if track { "track" } else { "detect" };
    let text = rocktrack_io::run_options(mode, &json, format, &other_options(args));
    Ok(rocktrack_io::options_digest(&text))
}

/// The options that are neither the config's, the format, the pixel limit (which only
/// refuses inputs) nor input, output and archive flags, as debug text when any is set
/// (a flag added later that changes results counts without being listed here), else empty.
fn other_options(args: &RunArgs) -> String {
    let rest = |a: &RunArgs| {
        let mut a = a.clone();
        (a.pipeline, a.config, a.set) = (None, None, Vec::new());
        (a.tail_fraction, a.gate_px, a.max_cost) = (None, None, None);
        (a.preset, a.model, a.mask, a.format, a.max_pixels) = (None, None, None, None, None);
        (a.manifest, a.shard) = (None, None);
        (a.input, a.output) = (PathBuf::new(), PathBuf::new());
        format!("{a:?}")
    };
    let default = match crate::Cli::try_parse_from(["rocktrack", "track", "in", "-o", "out"]) {
        Ok(crate::Cli {
            command: crate::Command::Track(a),
            ..
        }) => rest(&a),
        _ => String::new(),
    };
    let mine = rest(args);
    if mine == default { String::new() } else { mine }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(k: &str) -> Option<String> {
        match k {
            "SLURM_ARRAY_TASK_ID" => Some("3".into()),
            _ => None,
        }
    }

    fn run_args(args: &[&str]) -> RunArgs {
        let argv = ["rocktrack", "track"].iter().chain(args).copied();
        match crate::Cli::try_parse_from(argv).unwrap().command {
            crate::Command::Track(a) => a,
            _ => unreachable!("a track command line"),
        }
    }

    #[test]
    fn the_digest_is_the_resolved_config_whatever_the_spelling() {
        let digest = |a: &[&str]| options_digest(&run_args(a), true).unwrap();
        let plain = digest(&["--pipeline", "shape", "in", "-o", "out"]);
        assert_eq!(
            digest(&["--set", "detector=shape", "in2", "-o", "o2"]),
            plain
        );
        assert_eq!(
            digest(&[
                "--pipeline",
                "shape",
                "--max-pixels",
                "9",
                "--manifest",
                "m",
                "in",
                "-o",
                "o"
            ]),
            plain
        );
        assert_ne!(
            digest(&[
                "--pipeline",
                "shape",
                "--tail-fraction",
                "0.1",
                "in",
                "-o",
                "o"
            ]),
            plain
        );
        assert_ne!(
            digest(&["--pipeline", "shape", "--format", "csv", "in", "-o", "o"]),
            plain
        );
        assert_ne!(
            options_digest(&run_args(&["--pipeline", "shape", "in", "-o", "o"]), false).unwrap(),
            plain
        );
        // Every flag of today is either in the config, the format, or irrelevant to results:
        // a flag added later and not cleared by `other_options` counts on its own.
        let all = run_args(&[
            "--pipeline",
            "shape",
            "--config",
            "c.toml",
            "--set",
            "shape.tail=0.1",
            "--tail-fraction",
            "0.1",
            "--gate-px",
            "9",
            "--max-cost",
            "0.2",
            "--preset",
            "authors-port",
            "--model",
            "m.json",
            "--mask",
            "k.png",
            "--format",
            "csv",
            "--max-pixels",
            "9",
            "--manifest",
            "m",
            "--shard",
            "0/2",
            "in",
            "-o",
            "o",
        ]);
        assert_eq!(other_options(&all), "");
    }

    #[test]
    fn shard_specs() {
        let none = |_: &str| None;
        assert_eq!(
            parse_shard("2/4", none).unwrap(),
            Shard { index: 2, count: 4 }
        );
        assert_eq!(
            parse_shard("env/4", env).unwrap(),
            Shard { index: 3, count: 4 }
        );
        let k8s = |k: &str| (k == "JOB_COMPLETION_INDEX").then(|| "1".to_string());
        assert_eq!(
            parse_shard("env/2", k8s).unwrap(),
            Shard { index: 1, count: 2 }
        );
        for (spec, why) in [
            ("5/4", "below N = 4"),
            ("4/4", "below N = 4"),
            ("0/0", "at least 1"),
            ("a/b", "whole number"),
            ("3", "expected I/N"),
            ("env/2", "neither"),
        ] {
            let err = parse_shard(spec, none).unwrap_err();
            assert!(err.message.contains(why), "{spec}: {}", err.message);
        }
        let err = parse_shard("env/3", env).unwrap_err();
        assert!(
            err.message.contains("from SLURM_ARRAY_TASK_ID"),
            "{}",
            err.message
        );
    }
}
