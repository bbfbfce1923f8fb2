//! Tidy checks over the whole repository, run by `cargo test`.
//!
//! They keep the conventions of `ARCHITECTURE.md`, `README.md` and `../shared/style.md` true
//! mechanically: crate docs, no ignored tests, file and crate sizes, `image` only in
//! `rocktrack-io`, dependency directions, fixture provenance, and the README's test command equal to `.ci/run`'s.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
}

/// Every file below `dir`, sorted, skipping `target` directories.
fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = fs::read_dir(&d) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                if path.file_name().is_some_and(|n| n != "target") {
                    stack.push(path);
                }
            } else {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

fn crate_dirs() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = fs::read_dir(root().join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("Cargo.toml").exists())
        .collect();
    dirs.sort();
    dirs
}

/// Normal (non-dev) dependencies of each workspace crate, by package name.
fn normal_dependencies() -> BTreeMap<String, Vec<String>> {
    let mut out = BTreeMap::new();
    for dir in crate_dirs() {
        let manifest: toml::Table = read(&dir.join("Cargo.toml")).parse().unwrap();
        let name = manifest["package"]["name"].as_str().unwrap().to_string();
        let deps = manifest
            .get("dependencies")
            .and_then(|d| d.as_table())
            .map(|t| t.keys().cloned().collect())
            .unwrap_or_default();
        out.insert(name, deps);
    }
    out
}

#[test]
fn every_lib_rs_starts_with_crate_docs() {
    for dir in crate_dirs() {
        let lib = dir.join("src/lib.rs");
        if lib.exists() {
            assert!(
                read(&lib).starts_with("//!"),
                "{} must start with a `//!` crate doc paragraph",
                lib.display()
            );
        }
    }
}

#[test]
fn every_crate_has_a_readme_and_publish_metadata() {
    for dir in crate_dirs() {
        assert!(
            dir.join("README.md").exists(),
            "{} has no README.md",
            dir.display()
        );
        let manifest: toml::Table = read(&dir.join("Cargo.toml")).parse().unwrap();
        let package = manifest["package"].as_table().unwrap();
        for key in ["description", "license", "repository", "keywords"] {
            assert!(
                package.contains_key(key),
                "{}/Cargo.toml lacks package.{key}",
                dir.display()
            );
        }
    }
}

#[test]
fn no_ignored_tests() {
    // Spelled in two pieces so this file does not trip its own check.
    let needle = format!("#[{}", "ignore");
    for dir in [root().join("crates"), root().join("xtask")] {
        for file in walk(&dir) {
            if file.extension().is_some_and(|e| e == "rs") {
                assert!(
                    !read(&file).contains(&needle),
                    "{} contains an ignored test",
                    file.display()
                );
            }
        }
    }
}

/// Lines of a Rust file (inline tests included).
fn line_count(path: &Path) -> usize {
    read(path).lines().count()
}

/// No `.rs` file under a crate's `src/` is over 1,000 lines (issue 18), so each can be read
/// in one sitting.
#[test]
fn no_source_file_over_1000_lines() {
    for dir in crate_dirs().into_iter().chain([root().join("xtask")]) {
        for file in walk(&dir.join("src")) {
            if file.extension().is_some_and(|e| e == "rs") {
                let n = line_count(&file);
                assert!(n <= 1000, "{} has {n} lines (limit 1,000)", file.display());
            }
        }
    }
}

/// The saliency crate reads as its spec (issue 18): model, params, detector, ROIs and the
/// reference in at most 3,000 lines of `src/`, inline tests included; the kernels live in
/// the crates underneath.
#[test]
fn saliency_src_stays_under_3000_lines() {
    let dir = root().join("crates/rocktrack-saliency/src");
    let total: usize = walk(&dir)
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "rs"))
        .map(|f| line_count(f))
        .sum();
    assert!(
        total <= 3000,
        "{} holds {total} lines (limit 3,000)",
        dir.display()
    );
}

#[test]
fn only_rocktrack_io_depends_on_image() {
    for (name, deps) in normal_dependencies() {
        if name != "rocktrack-io" {
            assert!(
                !deps.iter().any(|d| d == "image"),
                "{name} depends on `image`; only rocktrack-io may decode or encode images"
            );
        }
    }
}

/// Parses the "Allowed dependencies" list of ARCHITECTURE.md: lines `- rocktrack-x: a, b`.
fn allowed_dependencies() -> BTreeMap<String, Vec<String>> {
    let text = read(&root().join("ARCHITECTURE.md"));
    let section = text
        .split("## Allowed dependencies")
        .nth(1)
        .expect("ARCHITECTURE.md has an `## Allowed dependencies` section");
    let section = section.split("\n## ").next().unwrap();
    let mut out = BTreeMap::new();
    for line in section.lines() {
        let Some(rest) = line.strip_prefix("- `") else {
            continue;
        };
        let (name, deps) = rest.split_once("`:").expect("`- `crate`: deps` line");
        let deps = deps
            .split(',')
            .map(|d| d.trim().trim_matches('`').trim_end_matches('.').to_string())
            .filter(|d| !d.is_empty() && d != "none")
            .collect();
        out.insert(name.to_string(), deps);
    }
    out
}

#[test]
fn dependency_directions_follow_architecture_md() {
    let allowed = allowed_dependencies();
    for (name, deps) in normal_dependencies() {
        let Some(allowed_here) = allowed.get(&name) else {
            panic!("ARCHITECTURE.md does not list the allowed dependencies of {name}");
        };
        for dep in deps.iter().filter(|d| d.starts_with("rocktrack-")) {
            assert!(
                allowed_here.contains(dep),
                "{name} depends on {dep}, which ARCHITECTURE.md does not allow"
            );
        }
    }
}

#[test]
fn algorithm_crates_never_depend_on_io_pipeline_or_cli() {
    let outer = [
        "rocktrack-io",
        "rocktrack-pipeline",
        "rocktrack-cli",
        "rocktrack-testkit",
    ];
    let algorithms = [
        "rocktrack-core",
        "rocktrack-pyramid",
        "rocktrack-segment",
        "rocktrack-contour",
        "rocktrack-shape",
        "rocktrack-saliency",
        "rocktrack-assign",
        "rocktrack-track",
        "rocktrack-eval",
        "rocktrack-synth",
    ];
    let deps = normal_dependencies();
    for name in algorithms {
        for dep in deps.get(name).into_iter().flatten() {
            assert!(
                !outer.contains(&dep.as_str()),
                "{name} must not depend on {dep}"
            );
        }
    }
    let eval = deps.get("rocktrack-eval").cloned().unwrap_or_default();
    assert!(
        !eval.iter().any(|d| d == "rocktrack-track"),
        "eval must not depend on track"
    );
}

/// `*` matches within one path segment; a pattern ending in `/` matches everything below it.
fn glob_match(pattern: &str, path: &str) -> bool {
    if let Some(prefix) = pattern.strip_suffix('/') {
        let depth = prefix.matches('/').count() + 1;
        let head: Vec<&str> = path.split('/').take(depth).collect();
        return path.matches('/').count() >= depth && glob_match(prefix, &head.join("/"));
    }
    let (p, s): (Vec<&str>, Vec<&str>) = (pattern.split('/').collect(), path.split('/').collect());
    p.len() == s.len() && p.iter().zip(&s).all(|(p, s)| segment_match(p, s))
}

fn segment_match(pattern: &str, text: &str) -> bool {
    match pattern.split_once('*') {
        None => pattern == text,
        Some((head, tail)) => {
            text.starts_with(head)
                && (0..=text.len() - head.len()).any(|i| {
                    text.is_char_boundary(head.len() + i)
                        && segment_match(tail, &text[head.len() + i..])
                })
        }
    }
}

/// `a/{b,c}.txt` → `a/b.txt`, `a/c.txt` (one level of braces).
fn expand_braces(pattern: &str) -> Vec<String> {
    match (pattern.find('{'), pattern.find('}')) {
        (Some(open), Some(close)) if open < close => pattern[open + 1..close]
            .split(',')
            .map(|alt| format!("{}{alt}{}", &pattern[..open], &pattern[close + 1..]))
            .collect(),
        _ => vec![pattern.to_string()],
    }
}

/// `cases/<case>/gt.txt` → `cases/*/gt.txt`.
fn placeholders_to_globs(pattern: &str) -> String {
    let mut out = String::new();
    let mut rest = pattern;
    while let Some(open) = rest.find('<') {
        match rest[open..].find('>') {
            Some(len) => {
                out.push_str(&rest[..open]);
                out.push('*');
                rest = &rest[open + len + 1..];
            }
            None => break,
        }
    }
    out.push_str(rest);
    out
}

#[test]
fn pattern_expansion() {
    assert_eq!(expand_braces("t/{gt,test}.txt"), ["t/gt.txt", "t/test.txt"]);
    assert_eq!(
        placeholders_to_globs("cases/<case>/gt.txt"),
        "cases/*/gt.txt"
    );
}

#[test]
fn glob_matching_rules() {
    assert!(glob_match("a/*.json", "a/x.json"));
    assert!(!glob_match("a/*.json", "a/b/x.json"));
    assert!(glob_match("a/", "a/b/x.json"));
    assert!(glob_match("cases/*/gt.txt", "cases/id_swap/gt.txt"));
    assert!(!glob_match("cases/*/gt.txt", "cases/id_swap/pred.txt"));
}

#[test]
fn every_fixture_is_listed_in_fixtures_readme() {
    let dir = root().join("fixtures");
    let readme = read(&dir.join("README.md"));
    // Listed names are written in backticks: exact paths, `*` globs, `<name>` placeholders,
    // `{a,b}` alternatives or `dir/` prefixes; a name without a `/` continues the previous
    // cell's folder and matches the file name.
    let listed: Vec<String> = readme
        .split('`')
        .skip(1)
        .step_by(2)
        .flat_map(expand_braces)
        .map(|p| placeholders_to_globs(&p))
        .collect();
    for file in walk(&dir) {
        let rel = file
            .strip_prefix(&dir)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if rel == "README.md" {
            continue;
        }
        let name = rel.rsplit('/').next().unwrap_or(&rel);
        assert!(
            listed.iter().any(|p| *p == rel
                || glob_match(p, &rel)
                || (!p.contains('/') && glob_match(p, name))),
            "fixtures/{rel} is not listed in fixtures/README.md (with its source and license)"
        );
    }
}

#[test]
fn readme_test_command_is_what_ci_runs() {
    let readme = read(&root().join("README.md"));
    let ci = read(&root().join(".ci/run"));
    let commands: Vec<&str> = readme
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("cargo "))
        .collect();
    assert!(
        commands.len() >= 2,
        "README.md must open with its two set-up commands (found {commands:?})"
    );
    assert_eq!(
        commands[0], "cargo xtask reproduce",
        "README's first command"
    );
    let test_command = commands[1];
    assert!(
        ci.lines().any(|l| l.trim() == test_command),
        ".ci/run must run the README's test command `{test_command}` on a line of its own"
    );
}
