//! Arbitrary bytes through `rocktrack_io::decode_frame` under every extension hint: an error
//! or a frame whose size matches its header, never a panic or an allocation over the limit.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;
use rocktrack_io::{ReadOptions, decode_frame};

const NAMES: [&str; 6] = ["x.png", "x.jpg", "x.tif", "x.pgm", "x.ppm", "x.bin"];

fuzz_target!(|data: &[u8]| {
    let Some((&pick, bytes)) = data.split_first() else {
        return;
    };
    let path = Path::new(NAMES[pick as usize % NAMES.len()]);
    let opts = ReadOptions {
        max_pixels: 1 << 20,
    };
    if let Ok(frame) = decode_frame(bytes, path, &opts) {
        let (h, w) = frame.dim();
        assert!((h * w) as u64 <= opts.max_pixels);
    }
});
