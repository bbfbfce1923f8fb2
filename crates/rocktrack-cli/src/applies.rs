//! The command line never ignores what was typed: a flag or `--set` key that the chosen
//! subcommand, pipeline or tracker does not use is refused (exit 2) with a line saying why.
//!
//! | typed | used by |
//! |---|---|
//! | `--tail-fraction`, `--set shape.*` | the shape detector |
//! | `--preset`, `--set saliency.*`, `--set preset=…` | the saliency detector |
//! | `--model`, `--set fused.*`, `--set fused_model=…` | the fused detector |
//! | `--gate-px`, `--set centroid_tracker.*` | `track` with the centroid tracker (saliency, fused) |
//! | `--max-cost`, `--set shape_tracker.*` | `track` with the shape tracker (shape) |
//! | `--set tracker=…` | `track` |
//! | `--mask`, `--set scene.*`, `--set detector=…` | every pipeline |
//!
//! Keys read from a `--config` file are not checked: one file may serve several pipelines.

use rocktrack_pipeline::{DetectorKind, PipelineConfig, TrackerKind};

use crate::{Failure, RunArgs};

fn detector_name(d: DetectorKind) -> &'static str {
    match d {
        DetectorKind::Saliency => "saliency",
        DetectorKind::Shape => "shape",
        DetectorKind::Fused => "fused",
    }
}

/// What a typed flag or key needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Needs {
    Detector(DetectorKind),
    /// `track` (any tracker).
    Tracking,
    /// `track` with this tracker.
    Tracker(TrackerKind),
    /// Nothing: every pipeline uses it.
    Nothing,
    /// Unknown table: left to the config schema, which names the valid keys.
    Schema,
}

/// What the first part of a `--set` key needs.
fn key_needs(key: &str) -> Needs {
    let table = key.split('.').next().unwrap_or(key).trim();
    match table {
        "saliency" | "preset" => Needs::Detector(DetectorKind::Saliency),
        "shape" => Needs::Detector(DetectorKind::Shape),
        "fused" | "fused_model" => Needs::Detector(DetectorKind::Fused),
        "tracker" => Needs::Tracking,
        "centroid_tracker" => Needs::Tracker(TrackerKind::Centroid),
        "shape_tracker" => Needs::Tracker(TrackerKind::Shape),
        "detector" | "scene" => Needs::Nothing,
        _ => Needs::Schema,
    }
}

/// Why `what` does not apply, or `None` when it does.
fn why_not(what: &str, needs: Needs, config: &PipelineConfig, track: bool) -> Option<String> {
    let det = detector_name(config.detector);
    let tracker = config.resolved_tracker();
    match needs {
        Needs::Detector(d) if d != config.detector => Some(format!(
            "{what}: applies to the {} pipeline only, and this run uses the {det} pipeline \
             (choose it with --pipeline {})",
            detector_name(d),
            detector_name(d)
        )),
        Needs::Tracking | Needs::Tracker(_) if !track => Some(format!(
            "{what}: `detect` runs no tracker, so tracker settings change nothing (use `rocktrack track`)"
        )),
        Needs::Tracker(t) if t != tracker => {
            let (wanted, other) = match t {
                TrackerKind::Shape => ("shape tracker", "centroid tracker"),
                _ => ("centroid tracker", "shape tracker"),
            };
            Some(format!(
                "{what}: a setting of the {wanted}, and the {det} pipeline tracks with the {other} \
                 (set tracker = \"{}\" to use the {wanted})",
                if t == TrackerKind::Shape {
                    "shape"
                } else {
                    "centroid"
                }
            ))
        }
        _ => None,
    }
}

/// Refuses the flags and `--set` keys of `detect`/`track` that `config` (the final config)
/// does not use.
pub(crate) fn check_run(
    args: &RunArgs,
    config: &PipelineConfig,
    track: bool,
) -> Result<(), Failure> {
    let flags: [(&str, bool, Needs); 5] = [
        (
            "--tail-fraction",
            args.tail_fraction.is_some(),
            Needs::Detector(DetectorKind::Shape),
        ),
        (
            "--preset",
            args.preset.is_some(),
            Needs::Detector(DetectorKind::Saliency),
        ),
        (
            "--model",
            args.model.is_some(),
            Needs::Detector(DetectorKind::Fused),
        ),
        (
            "--gate-px",
            args.gate_px.is_some(),
            Needs::Tracker(TrackerKind::Centroid),
        ),
        (
            "--max-cost",
            args.max_cost.is_some(),
            Needs::Tracker(TrackerKind::Shape),
        ),
    ];
    for (flag, typed, needs) in flags {
        if let Some(why) = typed.then(|| why_not(flag, needs, config, track)).flatten() {
            return Err(Failure::input(why));
        }
    }
    for item in &args.set {
        let key = item
            .split_once('=')
            .map_or(item.as_str(), |(k, _)| k)
            .trim();
        if let Some(why) = why_not(&format!("--set {key}"), key_needs(key), config, track) {
            return Err(Failure::input(why));
        }
        if key == "saliency.keep_feature_maps" {
            return Err(Failure::input(format!(
                "--set {key}: `{}` writes no feature maps, so keeping them changes nothing \
                 (`rocktrack saliency` writes them)",
                if track { "track" } else { "detect" }
            )));
        }
    }
    Ok(())
}

/// Refuses `--set` keys of `rocktrack saliency` outside `[saliency]` (and `preset`).
pub(crate) fn check_saliency_set(set: &[String]) -> Result<(), Failure> {
    for item in set {
        let key = item
            .split_once('=')
            .map_or(item.as_str(), |(k, _)| k)
            .trim();
        if key_needs(key) != Needs::Detector(DetectorKind::Saliency) {
            return Err(Failure::input(format!(
                "--set {key}: `rocktrack saliency` uses only the [saliency] table (and preset); \
                 this key changes nothing here"
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_need_their_pipeline() {
        let shape = PipelineConfig {
            detector: DetectorKind::Shape,
            ..PipelineConfig::default()
        };
        let saliency = PipelineConfig::default();
        let need = |k| key_needs(k);
        assert!(why_not("k", need("shape.tail"), &shape, true).is_none());
        assert!(why_not("k", need("shape.tail"), &saliency, true).is_some());
        assert!(why_not("k", need("shape_tracker.max_cost"), &shape, true).is_none());
        assert!(why_not("k", need("shape_tracker.max_cost"), &shape, false).is_some());
        assert!(why_not("k", need("centroid_tracker.gate"), &shape, true).is_some());
        assert!(why_not("k", need("centroid_tracker.gate"), &saliency, true).is_none());
        assert!(why_not("k", need("scene.mask"), &shape, false).is_none());
        assert!(why_not("k", need("nonsense.key"), &shape, false).is_none());
    }
}
