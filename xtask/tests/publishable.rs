//! Checks that keep the library crates publishable (`cargo xtask package` packs them): license
//! files in every package, crate READMEs whose links work on crates.io and whose examples are
//! doctested, and no registry version on the unpublished test helpers.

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

/// The crate folders whose manifest does not say `publish = false`.
fn publishable_crates() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = fs::read_dir(root().join("crates"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("Cargo.toml").exists())
        .filter(|p| {
            let manifest: toml::Table = read(&p.join("Cargo.toml")).parse().unwrap();
            manifest["package"].get("publish").and_then(|v| v.as_bool()) != Some(false)
        })
        .collect();
    dirs.sort();
    assert!(dirs.len() > 10, "the crates were found");
    dirs
}

#[test]
fn every_package_ships_both_licenses() {
    for name in ["LICENSE-MIT", "LICENSE-APACHE"] {
        let text = read(&root().join(name));
        assert!(text.len() > 500, "{name} holds the licence text");
        for dir in publishable_crates() {
            // A symlink to the root file; `cargo package` copies what it points to.
            let file = dir.join(name);
            assert_eq!(
                read(&file),
                text,
                "{} differs from ../../{name}",
                file.display()
            );
        }
    }
}

/// Markdown link targets `](target)` of `text`.
fn link_targets(text: &str) -> Vec<&str> {
    text.split("](")
        .skip(1)
        .filter_map(|rest| rest.split_once(')').map(|(t, _)| t))
        .collect()
}

#[test]
fn crate_readme_links_are_absolute() {
    assert_eq!(
        link_targets("see [a](https://x/y) and [b](../c.md)."),
        ["https://x/y", "../c.md"]
    );
    for dir in publishable_crates() {
        let readme = dir.join("README.md");
        for target in link_targets(&read(&readme)) {
            assert!(
                target.starts_with("https://") || target.starts_with('#'),
                "{}: link `{target}` is relative (crates.io cannot resolve it)",
                readme.display()
            );
        }
    }
}

#[test]
fn crate_readme_examples_are_doctested() {
    for dir in publishable_crates() {
        let readme = read(&dir.join("README.md"));
        assert!(
            !readme.contains("```rust,ignore"),
            "{}/README.md has an ignored example",
            dir.display()
        );
        let lib = dir.join("src/lib.rs");
        if readme.contains("```rust") && lib.exists() {
            assert!(
                read(&lib).contains("include_str!(\"../README.md\")"),
                "{} does not doctest its README (`#[doc = include_str!(\"../README.md\")]`)",
                lib.display()
            );
        }
    }
}

#[test]
fn unpublished_test_helpers_have_no_registry_version() {
    // A version on a path dependency makes `cargo package` look the crate up on crates.io.
    let manifest: toml::Table = read(&root().join("Cargo.toml")).parse().unwrap();
    let deps = manifest["workspace"]["dependencies"].as_table().unwrap();
    let testkit = deps["rocktrack-testkit"].as_table().unwrap();
    assert!(testkit.contains_key("path") && !testkit.contains_key("version"));
}
