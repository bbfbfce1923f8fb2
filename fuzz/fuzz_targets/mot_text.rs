//! Arbitrary text through the MOTChallenge parser; what parses must write back and re-parse
//! to the same labels.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use rocktrack_io::{mot_to_string, parse_mot};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("gt.txt");
    if let Ok(frames) = parse_mot(text, path) {
        let again = parse_mot(&mot_to_string(&frames), path).expect("written MOT text parses");
        assert_eq!(again, frames);
    }
});
