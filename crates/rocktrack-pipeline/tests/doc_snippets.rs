//! Every TOML example in the documentation parses (issue 22 item 5): the fenced ```toml blocks
//! of the repository's READMEs, `configs/README.md` and `docs/`, and of this crate's doc
//! comments. A block with a `[dataset]` table is an experiment, any other a pipeline config;
//! both are checked with the schema the CLI uses (unknown keys are errors).

use std::path::{Path, PathBuf};

use rocktrack_pipeline::{Experiment, PipelineConfig};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The ```toml blocks of `text` with the line each starts on; `strip` removes a line prefix
/// first (`/// ` of doc comments).
fn toml_blocks(text: &str, strip: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut current: Option<(usize, String)> = None;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim_start();
        let line = line
            .strip_prefix(strip.trim_end())
            .map_or(line, |l| l.strip_prefix(' ').unwrap_or(l));
        match &mut current {
            None if line.trim_end() == "```toml" => current = Some((i + 2, String::new())),
            Some(_) if line.trim_end() == "```" => out.extend(current.take()),
            Some((_, body)) => {
                body.push_str(line);
                body.push('\n');
            }
            None => {}
        }
    }
    out
}

fn markdown_files() -> Vec<PathBuf> {
    let r = root();
    let mut files = vec![r.join("README.md"), r.join("configs/README.md")];
    for dir in ["crates", "docs"] {
        for entry in std::fs::read_dir(r.join(dir)).unwrap().flatten() {
            let p = entry.path();
            if p.is_dir() {
                files.push(p.join("README.md"));
            } else if p.extension().is_some_and(|e| e == "md") {
                files.push(p);
            }
        }
    }
    files.retain(|p| p.is_file());
    files.sort();
    files
}

fn check(file: &Path, line: usize, body: &str) {
    let origin = PathBuf::from(format!("{}:{line}", file.display()));
    if body.lines().any(|l| l.trim() == "[dataset]") {
        if let Err(e) = Experiment::from_toml_str(body, &origin) {
            panic!(
                "{}: experiment does not parse: {e}\n{body}",
                origin.display()
            );
        }
    } else if let Err(e) = PipelineConfig::from_toml_str(body, &origin) {
        panic!(
            "{}: pipeline config does not parse: {e}\n{body}",
            origin.display()
        );
    }
}

#[test]
fn every_toml_example_in_the_docs_parses() {
    let mut n_markdown = 0;
    for file in markdown_files() {
        let text = std::fs::read_to_string(&file).unwrap();
        for (line, body) in toml_blocks(&text, "") {
            check(&file, line, &body);
            n_markdown += 1;
        }
    }
    // configs/README.md has an experiment and a pipeline config.
    assert!(n_markdown >= 2, "only {n_markdown} TOML blocks found");

    let mut n_doc = 0;
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    for entry in std::fs::read_dir(&src).unwrap().flatten() {
        let p = entry.path();
        if p.extension().is_some_and(|e| e == "rs") {
            let text = std::fs::read_to_string(&p).unwrap();
            for (line, body) in toml_blocks(&text, "///") {
                check(&p, line, &body);
                n_doc += 1;
            }
        }
    }
    // PipelineConfig's own example (config.rs).
    assert!(n_doc >= 1, "no TOML example in the doc comments");
}

#[test]
fn a_wrong_key_in_an_example_would_be_caught() {
    // The check is the strict schema: the old `tail_fraction` key of config.rs's example fails.
    let doc =
        "/// ```toml\n/// detector = \"shape\"\n/// [shape]\n/// tail_fraction = 0.05\n/// ```\n";
    let blocks = toml_blocks(doc, "///");
    assert_eq!(blocks.len(), 1);
    let err = PipelineConfig::from_toml_str(&blocks[0].1, Path::new("x")).unwrap_err();
    assert!(err.to_string().contains("tail_fraction"), "{err}");
}

#[test]
fn stills_format_is_required_as_configs_readme_says() {
    let readme = std::fs::read_to_string(root().join("configs/README.md")).unwrap();
    assert!(readme.contains("`images`, `labels`, `format` (all *required*; no default)"));
    let text = "[dataset]\nkind = \"stills\"\nimages = \"i\"\nlabels = \"l\"\n";
    let err = Experiment::from_toml_str(text, Path::new("x.toml")).unwrap_err();
    assert!(err.to_string().contains("format"), "{err}");
    for format in ["yolo", "mask", "coco"] {
        let ok = format!("{text}format = \"{format}\"\n");
        Experiment::from_toml_str(&ok, Path::new("x.toml")).unwrap();
    }
}
