//! rocktrack's project tasks, run as `cargo xtask <task>` (alias in `.cargo/config.toml`).
//!
//! The xtask is deliberately light: std only, and it shells out to cargo. Tasks:
//!
//! * `ci` — the README's test command and what `.ci/run` runs (`ci.rs`): `cargo test
//!   --workspace`, then the Python package's pytest suite in a virtual environment
//!   `target/py-venv` with pinned packages and the package built by maturin.
//! * `lint` — what a developer runs before pushing: `cargo fmt --check`, clippy with
//!   `-D warnings` and docs with warnings denied.
//! * `reproduce` — the main job: builds the `rocktrack` binary in release and runs every
//!   experiment in `configs/paper`, `configs/fused` and `configs/real`, printing Tables 1 and
//!   2 beside the paper's numbers and writing `target/reproduce/REPORT.md` with the figures,
//!   then the fused detector's cross-validation on real stills (`target/reproduce/fused-cv.md`).
//! * `package [ARGS...]` — `cargo package --workspace --allow-dirty ARGS...`: every
//!   publishable crate packs into a `.crate` that builds on its own (`cargo xtask ci` runs
//!   it with `--no-verify`).
//! * `experiment FILE...` — runs chosen experiment files the same way.
//! * `train` — retrains the fused detector's shipped verifier: builds the `rocktrack` binary in
//!   release and runs `rocktrack train crates/rocktrack-fused/model/train.toml`, writing
//!   `crates/rocktrack-fused/model/default.json` and the cross-validation report
//!   `target/train/REPORT.md` (synthetic sequences cached in `target/rocktrack-cache`).
//!
//! * `fuzz --smoke [SECONDS]` — runs every cargo-fuzz target of `fuzz/` (nightly toolchain
//!   and `cargo install cargo-fuzz` needed) for SECONDS each (default 5) on its committed
//!   corpus, failing on the first crash; `fuzz TARGET [SECONDS]` runs one target longer.
//!
//! The tidy checks (`xtask/tests/tidy.rs`) run inside `cargo test`.

mod ci;
mod fuzz;

use std::env;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// The README's test command; `.ci/run` runs exactly this and a tidy test checks both agree.
const TEST_COMMAND: &[&str] = &["test", "--workspace"];

fn main() -> ExitCode {
    let args: Vec<String> = env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("ci") => ci::ci(),
        Some("lint") => lint(),
        Some("reproduce") => reproduce(&[]),
        Some("experiment") if args.len() > 1 => reproduce(&args[1..]),
        Some("experiment") => Err("usage: cargo xtask experiment FILE...".to_string()),
        Some("train") => train(),
        Some("package") => package(&args[1..]),
        Some("fuzz") => fuzz::run(&args[1..], &workspace_root()),
        _ => Err(usage()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("xtask: {message}");
            ExitCode::FAILURE
        }
    }
}

fn usage() -> String {
    "usage: cargo xtask <ci | lint | reproduce | experiment FILE... | train | package [ARGS...] | fuzz --smoke>"
        .to_string()
}

fn workspace_root() -> PathBuf {
    // Invariant: xtask lives one directory below the workspace root.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask has a parent directory")
        .to_path_buf()
}

fn cargo(args: &[&str], envs: &[(&str, &str)]) -> Result<(), String> {
    let cargo = env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    eprintln!("xtask: cargo {}", args.join(" "));
    let status = Command::new(&cargo)
        .args(args)
        .envs(envs.iter().copied())
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("cannot run {cargo}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("`cargo {}` failed ({status})", args.join(" ")))
    }
}

fn lint() -> Result<(), String> {
    cargo(&["fmt", "--all", "--", "--check"], &[])?;
    cargo(
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ],
        &[],
    )?;
    cargo(
        &["doc", "--workspace", "--no-deps"],
        &[("RUSTDOCFLAGS", "-D warnings")],
    )
}

/// `cargo package --workspace --allow-dirty` plus `extra` (`publish = false` crates are
/// skipped by cargo). `--allow-dirty` because it checks that the crates pack and build, not
/// what is committed.
fn package(extra: &[String]) -> Result<(), String> {
    let mut args = vec!["package", "--workspace", "--allow-dirty"];
    args.extend(extra.iter().map(String::as_str));
    cargo(&args, &[])
}

fn reproduce(files: &[String]) -> Result<(), String> {
    let root = workspace_root();
    let mut args = rocktrack_release(&["experiment", "--force", "--report"]);
    args.push(root.join("target/reproduce").display().to_string());
    if files.is_empty() {
        for dir in ["configs/paper", "configs/fused", "configs/real"] {
            args.push(root.join(dir).display().to_string());
        }
    } else {
        args.extend(files.iter().cloned());
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    cargo(&refs, &[])?;
    if files.is_empty() {
        // The fused detector's real-image numbers: cross-validated by retraining its verifier
        // (no model is written), since the shipped model has seen every real still.
        fused_training(&["--report", "target/reproduce/fused-cv.md"])?;
    }
    Ok(())
}

/// `cargo run --release` of the `rocktrack` binary with `first` as its first arguments.
fn rocktrack_release(first: &[&str]) -> Vec<String> {
    [
        "run",
        "--release",
        "--quiet",
        "--package",
        "rocktrack-cli",
        "--",
    ]
    .iter()
    .chain(first)
    .map(|s| s.to_string())
    .collect()
}

/// Runs `rocktrack train` on the shipped spec with `extra` arguments (paths relative to the
/// workspace root).
fn fused_training(extra: &[&str]) -> Result<(), String> {
    let root = workspace_root();
    let at = |p: &str| root.join(p).display().to_string();
    let mut args = rocktrack_release(&["train"]);
    args.push(at("crates/rocktrack-fused/model/train.toml"));
    args.push("--cache".into());
    args.push(at("target/rocktrack-cache"));
    for (i, a) in extra.iter().enumerate() {
        let is_path = i > 0 && extra[i - 1].starts_with('-');
        args.push(if is_path { at(a) } else { a.to_string() });
    }
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    cargo(&refs, &[])
}

/// `cargo xtask train`: retrains the shipped verifier model from its spec (same spec and data
/// give a byte-identical model) and writes the cross-validation report.
fn train() -> Result<(), String> {
    let report_dir = workspace_root().join("target/train");
    std::fs::create_dir_all(&report_dir)
        .map_err(|e| format!("cannot create {}: {e}", report_dir.display()))?;
    fused_training(&[
        "-o",
        "crates/rocktrack-fused/model/default.json",
        "--report",
        "target/train/REPORT.md",
    ])
}
