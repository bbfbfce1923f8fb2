//! Arbitrary text through the COCO JSON box reader with each category filter.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use rocktrack_io::{CategoryFilter, parse_coco};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("coco.json");
    for filter in [
        CategoryFilter::All,
        CategoryFilter::Ids(vec![1]),
        CategoryFilter::Names(vec!["rock".into()]),
    ] {
        let _ = parse_coco(text, path, &filter);
    }
});
