//! Arbitrary text through the YOLO box/polygon parser at a few image sizes.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use rocktrack_io::parse_yolo;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for dim in [(480, 640), (1, 1), (0, 0)] {
        let _ = parse_yolo(text, Path::new("labels.txt"), dim);
    }
});
