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

use clap::Args;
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
    let digest = options_digest(args, track);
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
                crate::commands::detect(&one, g, track)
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

/// 1-based line of the `i`-th entry of a manifest (blank lines skipped, as the parser does).
fn manifest_line(text: &str, i: usize) -> usize {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .nth(i)
        .map_or(0, |(n, _)| n + 1)
}

/// A digest of everything but the input and output that decides a sequence's result, so a
/// re-run with other options does not skip sequences finished with the old ones.
fn options_digest(args: &RunArgs, track: bool) -> String {
    let mut a = args.clone();
    a.input = PathBuf::new();
    a.output = PathBuf::new();
    a.shard = None;
    a.manifest = None;
    let config = args
        .config
        .as_deref()
        .and_then(|p| std::fs::read_to_string(p).ok())
        .unwrap_or_default();
    rocktrack_io::options_digest(&format!("{track}\n{a:?}\n{config}"))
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
