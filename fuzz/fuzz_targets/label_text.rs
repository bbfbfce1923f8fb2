//! Arbitrary text through every one-file label reader (`rocktrack_io::parse_labels`: MOT,
//! COCO datasets and results, rocktrack's JSON Lines, JSON and CSV), then the per-frame view
//! of what parsed.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use rocktrack_io::{LabelFormat, LabelSet, LabelSource, parse_labels};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("labels.txt");
    for format in [
        LabelFormat::Mot,
        LabelFormat::Coco,
        LabelFormat::Jsonl,
        LabelFormat::Json,
        LabelFormat::Csv,
    ] {
        if let Ok(images) = parse_labels(text, path, format) {
            let set = LabelSet {
                source: LabelSource {
                    format,
                    labels: path.to_path_buf(),
                    images: None,
                },
                images,
            };
            let _ = set.frames();
            let _ = set.on_frames(["a.png", "b.png"]);
        }
    }
});
