//! Helpers shared by the CLI integration tests: run the `rocktrack` binary, check its exit
//! code and message, and make scratch folders. (Each test file compiles this module on its
//! own and uses only part of it.)
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `rocktrack` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rocktrack"))
}

pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run rocktrack")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts exit code 2 and a single-line message, no panic, containing every `needle`.
#[track_caller]
pub fn assert_bad_input(o: &Output, needles: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one-line message expected: {err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "message {err:?} lacks {n:?}");
    }
}

#[track_caller]
pub fn assert_ok(o: &Output) {
    assert!(o.status.success(), "stderr: {}", stderr(o));
}

/// A fresh, empty scratch folder `<target tmp>/<group>/<name>`.
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}
