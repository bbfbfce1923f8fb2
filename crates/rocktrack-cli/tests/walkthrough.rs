//! The README's command-line walk-through (synth → track → eval → saliency → render →
//! experiment), taken from the README text itself and run line by line in a scratch folder,
//! as a new user would (issue 22: "the README walk-through as one test a fresh clone passes").

mod support;

use std::path::{Path, PathBuf};

use support::{assert_ok, bin, scratch, stderr};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The command lines of the first `sh` block under "## Using the command line", comments
/// removed, without the `cargo install` line.
fn walkthrough() -> Vec<Vec<String>> {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let section = readme
        .split("\n## Using the command line\n")
        .nth(1)
        .expect("README has a 'Using the command line' section");
    let block = section
        .split("```sh\n")
        .nth(1)
        .and_then(|b| b.split("\n```").next())
        .expect("the section starts with a sh block");
    block
        .lines()
        .map(|l| l.split(" #").next().unwrap_or_default().trim())
        .filter(|l| !l.is_empty() && !l.starts_with("cargo "))
        .map(|l| {
            assert!(
                !l.contains(['"', '\'', '|', '>', '$']),
                "the walk-through runs plain commands only: {l}"
            );
            l.split_whitespace().map(str::to_string).collect()
        })
        .collect()
}

#[test]
fn readme_walkthrough_runs_as_written() {
    let lines = walkthrough();
    let subcommands: Vec<&str> = lines.iter().map(|l| l[1].as_str()).collect();
    for step in ["synth", "track", "eval", "saliency", "render", "experiment"] {
        assert!(
            subcommands.contains(&step),
            "the walk-through lacks {step}: {subcommands:?}"
        );
    }
    let dir = scratch("walkthrough", "readme");
    // The repository's configs, as in a clone.
    std::os::unix::fs::symlink(repo().join("configs"), dir.join("configs")).unwrap();
    let mut outputs = Vec::new();
    for line in &lines {
        assert_eq!(line[0], "rocktrack", "{line:?}");
        let o = bin().args(&line[1..]).current_dir(&dir).output().unwrap();
        assert_ok(&o);
        assert!(!stderr(&o).contains("warning"), "{line:?}: {}", stderr(&o));
        outputs.push((
            line.join(" "),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        ));
    }
    let said = |cmd: &str| {
        outputs
            .iter()
            .find(|(l, _)| l.starts_with(cmd))
            .map(|(_, out)| out.clone())
            .unwrap_or_else(|| panic!("no {cmd} in the walk-through"))
    };
    // What each step prints and writes.
    assert!(said("rocktrack synth").contains("30 frames"));
    let track = said("rocktrack track --pipeline saliency");
    assert!(
        track.starts_with("30 frames, ") && track.contains(" tracks -> lab30/pred.txt"),
        "{track}"
    );
    assert!(dir.join("lab30/pred.txt").is_file());
    let eval = said("rocktrack eval");
    for needle in ["N-MODA", "MOTA", "IDF1", "HOTA", "AP@0.2"] {
        assert!(eval.contains(needle), "eval output lacks {needle}: {eval}");
    }
    for f in [
        "saliency_map.png",
        "conspicuity_intensity.png",
        "rois.png",
        "histogram.png",
        "saliency.npy",
    ] {
        assert!(dir.join("figs").join(f).is_file(), "figs/{f}");
    }
    let map =
        rocktrack_io::read_frame(&dir.join("figs/saliency_map.png"), &Default::default()).unwrap();
    assert_eq!(
        map.dim(),
        (480, 640 + rocktrack_viz::COLOUR_BAR_WIDTH),
        "saliency_map.png is the frame size plus its colour bar"
    );
    assert_eq!(std::fs::read_dir(dir.join("overlay")).unwrap().count(), 30);
    let report = std::fs::read_to_string(dir.join("out/REPORT.md")).unwrap();
    assert!(report.contains("shape-lab"), "{report}");
    for fig in ["fig4_histogram.png", "fig5_blobs.png", "fig7_datasets.png"] {
        assert!(
            dir.join("out/figures").join(fig).is_file(),
            "out/figures/{fig}"
        );
    }
    // One experiment, one dataset: Fig. 7 is one frame wide, not a 3-wide canvas.
    let fig7 = rocktrack_io::read_frame(
        &dir.join("out/figures/fig7_datasets.png"),
        &Default::default(),
    )
    .unwrap();
    assert!(fig7.dim().1 < 400, "fig7 is {:?}", fig7.dim());
    assert!(dir.join("lab30/fused.txt").is_file());
}
