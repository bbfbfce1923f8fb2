//! Snapshot tests over every experiment in `configs/` (one `glob!` test), on reduced runs of
//! a few frames: per frame the decision values (thresholds) and the detection boxes with
//! their track ids, and the scores, rounded. insta never writes snapshots when `CI` is set,
//! so a missing or changed snapshot fails CI; review `.snap` diffs like code.

use std::path::{Path, PathBuf};

use rocktrack_pipeline::{Experiment, ExperimentResult, RunContext, run_experiment};
use serde_json::{Value, json};

const FRAMES: usize = 3;

fn context() -> RunContext {
    RunContext {
        cache_dir: PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("snapshot-cache"),
        max_frames: Some(FRAMES),
        sweeps: false,
    }
}

fn round(v: f64, digits: i32) -> Value {
    if v.is_finite() {
        let f = 10f64.powi(digits);
        json!((v * f).round() / f)
    } else {
        json!(v.to_string())
    }
}

/// The composed behaviour of one reduced experiment, with floats rounded.
fn summary(name: &str, r: &ExperimentResult) -> Value {
    let frames: Vec<Value> = r
        .frames
        .iter()
        .map(|f| {
            let boxes: Vec<Value> = f
                .detections
                .iter()
                .map(|d| {
                    json!([
                        d.track_id.map(|t| t.0),
                        round(d.bbox.x, 1),
                        round(d.bbox.y, 1),
                        round(d.bbox.width, 1),
                        round(d.bbox.height, 1)
                    ])
                })
                .collect();
            json!({ "decision": f.decision, "detections": boxes })
        })
        .collect();
    let s = serde_json::to_value(r.scores).unwrap();
    let scores: serde_json::Map<String, Value> = s
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_f64().map_or(Value::Null, |x| round(x, 4))))
        .collect();
    json!({
        "experiment": name,
        "n_frames": r.n_frames,
        "n_gt_boxes": r.gt.iter().map(|g| g.boxes.len()).sum::<usize>(),
        "frames": frames,
        "scores": scores,
    })
}

fn run(path: &Path) -> Value {
    let exp = Experiment::from_file(path).unwrap();
    let result = run_experiment(&exp, &context()).unwrap();
    summary(&exp.name, &result)
}

#[test]
fn experiments() {
    insta::glob!("../../../configs", "**/*.toml", |path| {
        insta::assert_json_snapshot!(run(path));
    });
}

#[test]
fn snapshots_are_sensitive_to_a_config_value() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/paper/shape-lab.toml");
    let exp = Experiment::from_file(&path).unwrap();
    let base = summary("a", &run_experiment(&exp, &context()).unwrap());
    let changed = exp
        .with_value("pipeline.shape.tail", toml::Value::Float(0.10))
        .unwrap();
    let other = summary("a", &run_experiment(&changed, &context()).unwrap());
    assert_ne!(
        base["frames"], other["frames"],
        "changing H must change the snapshot"
    );
}
