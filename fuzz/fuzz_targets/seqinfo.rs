//! Arbitrary text through the `seqinfo.ini` parser; what parses must write back and re-parse.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use rocktrack_io::{parse_seqinfo, seqinfo_to_string};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let path = Path::new("seqinfo.ini");
    if let Ok(info) = parse_seqinfo(text, path) {
        // Values with line breaks or `=` cannot round-trip through an ini line: only check
        // that writing does not panic for those.
        let written = seqinfo_to_string(&info);
        let plain = [&info.name, &info.im_dir, &info.im_ext]
            .iter()
            .all(|v| !v.contains(['\n', '\r', ';', '#', '[']) && v.trim() == v.as_str());
        if plain {
            let again = parse_seqinfo(&written, path).expect("written seqinfo parses");
            assert_eq!(again.seq_length, info.seq_length);
        }
    }
});
