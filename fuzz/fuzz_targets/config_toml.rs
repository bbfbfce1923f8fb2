//! Arbitrary text through every TOML loader: pipeline configs (and building the pipeline),
//! experiment files, and scene-parameter overrides. Errors carry positions inside the text.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use rocktrack_pipeline::{Experiment, Pipeline, PipelineConfig};
use rocktrack_synth::Preset;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("fuzz.toml");
    if let Ok(config) = PipelineConfig::from_toml_str(text, path) {
        // A model path in the config would read a file: only build pipelines that use none.
        if config.fused_model.is_none() && config.scene.mask.is_none() {
            let _ = Pipeline::new(config, path);
        }
    }
    let _ = Experiment::from_toml_str(text, path);
    let _ = Preset::Lab.params().with_overrides(text);
});
