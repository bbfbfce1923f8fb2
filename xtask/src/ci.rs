//! `cargo xtask ci`: the README's test command, and what `.ci/run` runs on a fresh clone.
//!
//! 1. `cargo test --workspace`, with the property-test seed fixed (unless `PROPTEST_RNG_SEED`
//!    is set) and insta never writing snapshots.
//! 2. The Python package's tests: a virtual environment `<target>/py-venv` made by the host's
//!    `python3` (or `$ROCKTRACK_PYTHON`), the pinned packages of
//!    `crates/rocktrack-py/tests/requirements.txt` (and, without their declared dependencies,
//!    `requirements-no-deps.txt`) installed from PyPI — again only when the pins changed —,
//!    the package built into it by `maturin develop` (the dev profile, dependencies optimised,
//!    sharing the target directory), then pytest over `crates/rocktrack-py/tests`, which also
//!    runs the `rocktrack` binary step 1 built (`ROCKTRACK_BIN`).
//!
//! 3. `cargo package --workspace --no-verify --allow-dirty`: every publishable crate packs
//!    (manifest, metadata, included files). The packed sources are not rebuilt here (the
//!    verify build of every crate would double CI's compile time); `cargo xtask package`
//!    runs the verifying form.
//!
//! A host without Python ≥ 3.9 or its `venv`/`ensurepip` modules fails before anything is
//! installed, with a message saying what to install.

use std::env;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::{TEST_COMMAND, cargo, workspace_root};

/// The property-test seed CI uses unless `PROPTEST_RNG_SEED` is set (reproducible runs).
const PROPTEST_SEED: &str = "20130515";

/// Python's oldest supported version (the abi3 floor of `crates/rocktrack-py`).
const MIN_PYTHON: (u32, u32) = (3, 9);

/// Runs the Rust tests, then the Python package's.
pub(crate) fn ci() -> Result<(), String> {
    let seed = env::var("PROPTEST_RNG_SEED").unwrap_or_else(|_| PROPTEST_SEED.to_string());
    cargo(
        TEST_COMMAND,
        &[("PROPTEST_RNG_SEED", seed.as_str()), ("INSTA_UPDATE", "no")],
    )?;
    python_tests()?;
    cargo(PACKAGE_COMMAND, &[])
}

/// Step 3: pack every publishable crate without rebuilding it.
const PACKAGE_COMMAND: &[&str] = &["package", "--workspace", "--no-verify", "--allow-dirty"];

/// The target directory cargo uses (`CARGO_TARGET_DIR` or `target/`).
fn target_dir() -> PathBuf {
    match env::var_os("CARGO_TARGET_DIR") {
        Some(dir) => {
            let dir = PathBuf::from(dir);
            if dir.is_absolute() {
                dir
            } else {
                workspace_root().join(dir)
            }
        }
        None => workspace_root().join("target"),
    }
}

/// Runs `program args` in the workspace root with `envs`, failing on a non-zero exit.
fn run(program: &Path, args: &[&str], envs: &[(&str, &Path)]) -> Result<(), String> {
    eprintln!("xtask: {} {}", program.display(), args.join(" "));
    let status = Command::new(program)
        .args(args)
        .envs(envs.iter().map(|(k, v)| (*k, v.as_os_str())))
        .current_dir(workspace_root())
        .status()
        .map_err(|e| format!("cannot run {}: {e}", program.display()))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!(
            "`{} {}` failed ({status})",
            program.display(),
            args.join(" ")
        ))
    }
}

/// Checks that `host` is a Python ≥ 3.9 with `venv` and `ensurepip`, explaining what is
/// missing otherwise (Debian and Ubuntu ship them separately, as `python3-venv`).
fn check_host_python(host: &str) -> Result<(), String> {
    let probe = "import sys, venv, ensurepip; print('%d.%d' % sys.version_info[:2])";
    let out = Command::new(host)
        .args(["-c", probe])
        .output()
        .map_err(|e| {
            format!(
                "cannot run `{host}` ({e}): the Python tests need Python >= {}.{} with venv \
                 (set ROCKTRACK_PYTHON to another interpreter)",
                MIN_PYTHON.0, MIN_PYTHON.1
            )
        })?;
    if !out.status.success() {
        let stderr = String::from_utf8_lossy(&out.stderr);
        let last = stderr.lines().last().unwrap_or("").trim();
        return Err(format!(
            "`{host}` cannot make a virtual environment ({last}): install its venv module \
             (Debian/Ubuntu: `apt-get install python3-venv`) or set ROCKTRACK_PYTHON to a \
             Python >= {}.{} that has it",
            MIN_PYTHON.0, MIN_PYTHON.1
        ));
    }
    let version = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let parsed = version
        .split_once('.')
        .and_then(|(a, b)| Some((a.parse::<u32>().ok()?, b.parse::<u32>().ok()?)));
    match parsed {
        Some(v) if v >= MIN_PYTHON => Ok(()),
        _ => Err(format!(
            "`{host}` is Python {version}; the package needs >= {}.{} (set ROCKTRACK_PYTHON)",
            MIN_PYTHON.0, MIN_PYTHON.1
        )),
    }
}

/// The Python package's tests: venv, pinned packages, maturin, pytest (see the module docs).
fn python_tests() -> Result<(), String> {
    let root = workspace_root();
    let target = target_dir();
    let venv = target.join("py-venv");
    let bin = venv.join("bin");
    let python = bin.join("python");
    let tests = root.join("crates/rocktrack-py/tests");
    let requirements = tests.join("requirements.txt");
    let no_deps = tests.join("requirements-no-deps.txt");
    let pins = [&requirements, &no_deps]
        .iter()
        .map(|p| fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display())))
        .collect::<Result<Vec<_>, _>>()?
        .join("\n");
    // Written after a complete install: a venv without it is (re)made from scratch.
    let stamp = venv.join("rocktrack-pins.txt");
    if fs::read_to_string(&stamp).ok().as_deref() != Some(pins.as_str()) {
        if !python.exists() || !stamp.exists() {
            let host = env::var("ROCKTRACK_PYTHON").unwrap_or_else(|_| "python3".to_string());
            check_host_python(&host)?;
            let venv_arg = venv.display().to_string();
            run(Path::new(&host), &["-m", "venv", "--clear", &venv_arg], &[])?;
        }
        let pip = |extra: &[&str], file: &Path| {
            let file = file.display().to_string();
            let mut args = vec!["-m", "pip", "install", "--disable-pip-version-check", "-q"];
            args.extend_from_slice(extra);
            args.extend(["-r", file.as_str()]);
            run(&python, &args, &[])
        };
        pip(&[], &requirements)?;
        // TrackEval declares heavy dependencies (a second OpenCV, matplotlib, pycocotools)
        // that its metrics never import.
        pip(&["--no-deps"], &no_deps)?;
        fs::write(&stamp, &pins).map_err(|e| format!("cannot write {}: {e}", stamp.display()))?;
    }
    let manifest = root
        .join("crates/rocktrack-py/Cargo.toml")
        .display()
        .to_string();
    run(
        &bin.join("maturin"),
        &["develop", "--quiet", "--manifest-path", &manifest],
        &[("VIRTUAL_ENV", &venv), ("CARGO_TARGET_DIR", &target)],
    )?;
    let cli = target.join("debug/rocktrack");
    let tests_arg = tests.display().to_string();
    run(
        &python,
        &["-m", "pytest", "-p", "no:cacheprovider", &tests_arg],
        &[("ROCKTRACK_BIN", &cli)],
    )
}

#[cfg(test)]
mod tests {
    use super::check_host_python;

    #[test]
    fn a_missing_interpreter_is_a_clear_error() {
        let e = check_host_python("/nonexistent/python3").unwrap_err();
        assert!(e.contains("cannot run `/nonexistent/python3`"), "{e}");
        assert!(e.contains("ROCKTRACK_PYTHON"), "{e}");
    }

    #[test]
    fn an_interpreter_without_venv_says_what_to_install() {
        // `false` stands in for a Python whose `import venv, ensurepip` fails.
        let e = check_host_python("false").unwrap_err();
        assert!(e.contains("python3-venv"), "{e}");
    }
}
