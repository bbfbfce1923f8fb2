//! `cargo xtask fuzz`: runs the cargo-fuzz targets of `fuzz/` (a separate workspace, nightly
//! toolchain, `cargo install cargo-fuzz`). `--smoke [SECONDS]` runs every target for SECONDS
//! each (default 5) on a scratch copy of its committed corpus, failing on the first crash;
//! `TARGET [SECONDS]` runs one target longer. Std only, like the rest of xtask.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The cargo-fuzz targets of `fuzz/` (one file each in `fuzz/fuzz_targets/`).
const FUZZ_TARGETS: &[&str] = &[
    "decode_image",
    "mot_text",
    "coco_json",
    "label_text",
    "yolo_text",
    "seqinfo",
    "config_toml",
    "detectors",
];

/// `cargo xtask fuzz --smoke [SECONDS]` or `cargo xtask fuzz TARGET [SECONDS]`.
pub(crate) fn run(args: &[String], root: &Path) -> Result<(), String> {
    let (targets, rest): (Vec<&str>, &[String]) = match args.first().map(String::as_str) {
        Some("--smoke") => (FUZZ_TARGETS.to_vec(), &args[1..]),
        Some(t) if FUZZ_TARGETS.contains(&t) => (vec![t], &args[1..]),
        _ => {
            return Err(format!(
                "usage: cargo xtask fuzz --smoke [SECONDS] | fuzz TARGET [SECONDS]; targets: {}",
                FUZZ_TARGETS.join(", ")
            ));
        }
    };
    let seconds: u64 = match rest.first() {
        Some(s) => s
            .parse()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| format!("SECONDS must be a positive integer, not {s:?}"))?,
        None => 5,
    };
    let target_dir = env::var_os("CARGO_TARGET_DIR")
        .map_or_else(|| root.join("target"), PathBuf::from)
        .join("fuzz");
    for t in targets {
        let corpus = root.join("fuzz/corpus").join(t);
        std::fs::create_dir_all(&corpus)
            .map_err(|e| format!("cannot create {}: {e}", corpus.display()))?;
        // Run the corpus in a scratch copy, so a smoke run adds nothing to the committed one.
        let scratch = target_dir.join("corpus").join(t);
        let _ = std::fs::remove_dir_all(&scratch);
        std::fs::create_dir_all(&scratch)
            .map_err(|e| format!("cannot create {}: {e}", scratch.display()))?;
        eprintln!("xtask: fuzzing {t} for {seconds} s");
        // The rustup proxy `cargo` (not `$CARGO`, which is the stable toolchain's binary)
        // understands `+nightly`.
        let status = Command::new("cargo")
            .args(["+nightly", "fuzz", "run", t])
            .arg(&scratch)
            .arg(&corpus)
            .args([
                "--",
                &format!("-max_total_time={seconds}"),
                "-rss_limit_mb=2048",
                "-timeout=10",
            ])
            .env_remove("RUSTUP_TOOLCHAIN")
            .env_remove("CARGO")
            .env("CARGO_TARGET_DIR", &target_dir)
            .current_dir(root.join("fuzz"))
            .status()
            .map_err(|e| {
                format!("cannot run cargo +nightly fuzz: {e} (is cargo-fuzz installed?)")
            })?;
        if !status.success() {
            return Err(format!(
                "fuzz target {t} failed ({status}); the crashing input is under fuzz/artifacts/{t}/"
            ));
        }
    }
    Ok(())
}
