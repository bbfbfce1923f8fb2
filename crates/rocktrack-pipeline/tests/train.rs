//! Verifier training (`rocktrack_pipeline::train`): the tiny spec in `fixtures/train/tiny.toml`
//! gives a byte-identical model and report when trained twice and on 1 or 2 threads (each run
//! with its own synthetic cache, so rendering is repeated too), and malformed specs are refused
//! with a message naming the file and the key.

use std::path::{Path, PathBuf};

use rocktrack_fused::{FEATURE_NAMES, FusedDetector, FusedParams};
use rocktrack_pipeline::train::{TrainOutcome, TrainSpec, read_model, render_report, train};
use rocktrack_scene::SceneParams;

fn spec_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/train/tiny.toml")
}

/// A fresh directory below the test target directory.
fn fresh_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("train")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Trains the tiny spec on a pool of `threads` threads with an empty cache `cache`.
fn train_on(threads: usize, cache: &str) -> (String, String, TrainOutcome) {
    let path = spec_path();
    let spec = TrainSpec::from_file(&path).unwrap();
    let cache = fresh_dir(cache);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let outcome = pool
        .install(|| train(&spec, &path, &cache, &|_| {}))
        .unwrap();
    let report = render_report(&spec, &outcome);
    (outcome.model.to_json(), report, outcome)
}

#[test]
fn tiny_spec_trains_identical_models_twice_and_on_one_or_two_threads() {
    let (json_a, report_a, a) = train_on(2, "cache-a");
    let (json_b, report_b, b) = train_on(2, "cache-b");
    let (json_1, report_1, one) = train_on(1, "cache-1");
    assert_eq!(json_a, json_b, "two runs gave different models");
    assert_eq!(report_a, report_b);
    assert_eq!(json_a, json_1, "1 and 2 threads gave different models");
    assert_eq!(report_a, report_1);
    assert_eq!(a.cv, one.cv);
    assert_eq!(a.datasets, one.datasets);
    assert_eq!(b.n_samples, one.n_samples);

    // What was trained is what the spec asks for and what the detector accepts.
    let model = &a.model;
    assert_eq!(model.n_trees(), 20);
    let names: Vec<&str> = model.feature_names().iter().map(String::as_str).collect();
    assert_eq!(names, FEATURE_NAMES);
    assert_eq!(a.datasets.len(), 3);
    assert_eq!(a.datasets[0].n_frames, 6);
    assert_eq!(a.datasets[1].n_frames, 6);
    assert_eq!(a.datasets[2].n_frames, 2);
    assert!(a.datasets.iter().all(|d| d.n_gt > 0 && d.n_candidates > 0));
    let n_positive: usize = a.datasets.iter().map(|d| d.n_positive).sum();
    assert!(n_positive > 0 && n_positive < a.n_samples, "{n_positive}");
    assert_eq!(a.cv.k, 2);
    assert_eq!(a.cv.out_of_fold.len(), a.n_samples);
    assert!(
        a.cv.out_of_fold.iter().all(|p| (0.0..=1.0).contains(p)),
        "out-of-fold scores outside [0, 1]"
    );
    // Folds are grouped: each sequence's samples (datasets in spec order, frames in order)
    // sit in one fold, and both folds are used.
    let n_lab = a.datasets[0].n_candidates;
    let n_seeker = a.datasets[1].n_candidates;
    let folds = &a.cv.fold_of_sample;
    assert!(folds[..n_lab].iter().all(|&f| f == folds[0]));
    assert!(
        folds[n_lab..n_lab + n_seeker]
            .iter()
            .all(|&f| f == folds[n_lab])
    );
    assert!(folds.contains(&0) && folds.contains(&1));
    // The fold models learned something: their scores are not one constant.
    let first = a.cv.out_of_fold[0];
    assert!(a.cv.out_of_fold.iter().any(|&p| p != first));

    // The model file reads back into the same model and builds a detector.
    let file = fresh_dir("model").join("tiny.json");
    std::fs::write(&file, &json_a).unwrap();
    let back = read_model(&file).unwrap();
    assert_eq!(back.to_json(), json_a);
    FusedDetector::new(FusedParams::default(), SceneParams::default(), back).unwrap();
}

/// Writes `text` as a spec file `name` and returns its path and the error message of reading
/// it (reading validates the spec; no data is loaded).
fn refusal(name: &str, text: &str) -> (PathBuf, String) {
    // One folder per spec: the refusal tests run in parallel, and `fresh_dir` empties its
    // folder (a shared one raced: one test removed another's file before it was read).
    let path = fresh_dir(&format!("refusals-{name}")).join(name);
    std::fs::write(&path, text).unwrap();
    let msg = TrainSpec::from_file(&path).unwrap_err().to_string();
    (path, msg)
}

/// The tiny spec's text with `from` replaced by `to`.
fn tiny_with(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(spec_path()).unwrap();
    assert!(text.contains(from), "tiny.toml lacks {from:?}");
    text.replacen(from, to, 1)
}

#[test]
fn unknown_key_is_refused_with_file_line_and_key() {
    let text = tiny_with("[gbdt]\n", "[gbdt]\nn_treez = 3\n");
    let (path, msg) = refusal("unknown-key.toml", &text);
    let line = text.lines().position(|l| l.starts_with("n_treez")).unwrap() + 1;
    assert!(
        msg.starts_with(&format!("{}:{line}:", path.display())),
        "{msg}"
    );
    assert!(msg.contains("n_treez"), "{msg}");

    let text = tiny_with("seed = 7\n", "seed = 7\nshuffle = true\n");
    let (path, msg) = refusal("unknown-top-key.toml", &text);
    assert!(msg.starts_with(&format!("{}:", path.display())), "{msg}");
    assert!(msg.contains("shuffle"), "{msg}");
}

#[test]
fn zero_datasets_are_refused() {
    let text = "seed = 1\nfolds = 2\ndatasets = []\n";
    let (path, msg) = refusal("no-datasets.toml", text);
    assert!(msg.starts_with(&path.display().to_string()), "{msg}");
    assert!(msg.contains("datasets"), "{msg}");

    let (path, msg) = refusal("missing-datasets.toml", "seed = 1\nfolds = 2\n");
    assert!(msg.starts_with(&path.display().to_string()), "{msg}");
    assert!(msg.contains("datasets"), "{msg}");
}

#[test]
fn one_fold_is_refused() {
    let text = tiny_with("folds = 2\n", "folds = 1\n");
    let (path, msg) = refusal("one-fold.toml", &text);
    assert!(msg.starts_with(&path.display().to_string()), "{msg}");
    assert!(msg.contains("folds = 1"), "{msg}");
    assert!(msg.contains("[2, 20]"), "{msg}");
}

#[test]
fn a_weight_that_is_not_finite_and_positive_is_refused() {
    for bad in ["0.0", "-1.0", "nan"] {
        let text = tiny_with("weight = 2.0\n", &format!("weight = {bad}\n"));
        let (path, msg) = refusal("bad-weight.toml", &text);
        assert!(msg.starts_with(&path.display().to_string()), "{msg}");
        assert!(msg.contains("datasets `roboflow-2`: weight ="), "{msg}");
        assert!(msg.contains("must be finite and > 0"), "{msg}");
    }
}
