//! Image decoding and encoding: round trips for every format and bit depth, alpha handling,
//! and one test per bad input asserting the error variant and that the message names the file.

use std::path::{Path, PathBuf};

use image::{ImageBuffer, LumaA, Rgba};
use ndarray::Array2;
use rocktrack_core::{Frame, Plane, RgbFrame};
use rocktrack_io::{
    BitDepth, IoError, ReadOptions, encode_png_rgb, read_binary_mask, read_frame, read_image_dim,
    read_label_mask, write_frame, write_jpeg_rgb, write_png_mask, write_png_plane, write_png_rgb,
};

fn plane_8(h: usize, w: usize, seed: usize) -> Plane {
    Array2::from_shape_fn((h, w), |(y, x)| {
        ((x * 37 + y * 101 + seed * 13) % 256) as f32
    })
}

fn plane_16(h: usize, w: usize, seed: usize) -> Plane {
    Array2::from_shape_fn((h, w), |(y, x)| {
        ((x * 7919 + y * 104_729 + seed * 31) % 65536) as f32 / 257.0
    })
}

fn rgb(h: usize, w: usize, depth: BitDepth) -> RgbFrame {
    let p = |s| match depth {
        BitDepth::Eight => plane_8(h, w, s),
        BitDepth::Sixteen => plane_16(h, w, s),
    };
    RgbFrame::new(p(1), p(2), p(3)).unwrap()
}

fn grey(h: usize, w: usize, depth: BitDepth) -> Plane {
    match depth {
        BitDepth::Eight => plane_8(h, w, 0),
        BitDepth::Sixteen => plane_16(h, w, 0),
    }
}

#[test]
fn lossless_formats_round_trip_exactly_at_both_depths() {
    let dir = tempfile::tempdir().unwrap();
    for depth in [BitDepth::Eight, BitDepth::Sixteen] {
        for (ext, colour) in [
            ("png", false),
            ("png", true),
            ("tif", false),
            ("tiff", true),
            ("pgm", false),
            ("ppm", true),
            ("pnm", false),
            ("pnm", true),
        ] {
            let frame = if colour {
                Frame::Rgb(rgb(9, 13, depth))
            } else {
                Frame::Grey(grey(9, 13, depth))
            };
            let path = dir.path().join(format!("img_{depth:?}_{colour}.{ext}"));
            write_frame(&path, &frame, depth).unwrap();
            let back = read_frame(&path, &ReadOptions::default()).unwrap();
            assert_eq!(back, frame, "{ext} {depth:?} colour={colour}");
            assert_eq!(read_image_dim(&path).unwrap(), (9, 13));
        }
    }
}

#[test]
fn sixteen_bit_decodes_to_value_over_257() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("g16.png");
    let buf = ImageBuffer::<image::Luma<u16>, _>::from_raw(3, 1, vec![0u16, 257, 65535]).unwrap();
    buf.save(&path).unwrap();
    let Frame::Grey(p) = read_frame(&path, &ReadOptions::default()).unwrap() else {
        panic!("expected grey")
    };
    assert_eq!(p.as_slice().unwrap(), &[0.0, 1.0, 255.0]);
}

#[test]
fn alpha_is_dropped_in_png_and_tiff() {
    let dir = tempfile::tempdir().unwrap();
    let la8 = ImageBuffer::<LumaA<u8>, _>::from_fn(5, 4, |x, y| LumaA([(x * 40 + y) as u8, 7]));
    let rgba8 = ImageBuffer::<Rgba<u8>, _>::from_fn(5, 4, |x, y| {
        Rgba([x as u8 * 50, y as u8 * 60, 200, 0])
    });
    let la16 =
        ImageBuffer::<LumaA<u16>, _>::from_fn(5, 4, |x, y| LumaA([(x * 257 * 40 + y) as u16, 9]));
    let rgba16 = ImageBuffer::<Rgba<u16>, _>::from_fn(5, 4, |x, y| {
        Rgba([x as u16 * 5000, y as u16 * 6000, 65535, 1])
    });
    // The `image` TIFF encoder cannot write grey+alpha, so that layout is tested in PNG only.
    for ext in ["png", "tif"] {
        let p = dir.path().join(format!("rgba8.{ext}"));
        rgba8.save(&p).unwrap();
        let Frame::Rgb(f) = read_frame(&p, &ReadOptions::default()).unwrap() else {
            panic!("rgba {ext} must decode to rgb")
        };
        assert_eq!(
            (f.r()[[3, 4]], f.g()[[3, 4]], f.b()[[3, 4]]),
            (200.0, 180.0, 200.0)
        );

        let p = dir.path().join(format!("rgba16.{ext}"));
        rgba16.save(&p).unwrap();
        let Frame::Rgb(f) = read_frame(&p, &ReadOptions::default()).unwrap() else {
            panic!("rgba16 {ext} must decode to rgb")
        };
        assert_eq!(f.b()[[1, 1]], 255.0);
        assert_eq!(f.r()[[0, 1]], 5000.0 / 257.0);
    }
    {
        let ext = "png";
        let p = dir.path().join(format!("la8.{ext}"));
        la8.save(&p).unwrap();
        let Frame::Grey(g) = read_frame(&p, &ReadOptions::default()).unwrap() else {
            panic!("grey+alpha {ext} must decode to grey")
        };
        assert_eq!(g[[3, 2]], 83.0);

        let p = dir.path().join(format!("la16.{ext}"));
        la16.save(&p).unwrap();
        let Frame::Grey(g) = read_frame(&p, &ReadOptions::default()).unwrap() else {
            panic!("grey+alpha 16 {ext} must decode to grey")
        };
        assert_eq!(g[[0, 1]], 40.0);
    }
}

#[test]
fn ascii_netpbm_and_16_bit_pgm_decode() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ascii.pgm");
    std::fs::write(&p, "P2\n# a comment\n3 1\n255\n0 200 255\n").unwrap();
    let Frame::Grey(g) = read_frame(&p, &ReadOptions::default()).unwrap() else {
        panic!("grey")
    };
    assert_eq!(g.as_slice().unwrap(), &[0.0, 200.0, 255.0]);

    let p = dir.path().join("ascii.ppm");
    std::fs::write(&p, "P3\n1 1\n255\n10 20 30\n").unwrap();
    let Frame::Rgb(f) = read_frame(&p, &ReadOptions::default()).unwrap() else {
        panic!("rgb")
    };
    assert_eq!(
        (f.r()[[0, 0]], f.g()[[0, 0]], f.b()[[0, 0]]),
        (10.0, 20.0, 30.0)
    );

    // Binary 16-bit PGM as Netpbm writes it: big-endian samples.
    let p = dir.path().join("deep.pgm");
    let mut bytes = b"P5\n2 1\n65535\n".to_vec();
    bytes.extend_from_slice(&[0x01, 0x01, 0xff, 0xff]);
    std::fs::write(&p, bytes).unwrap();
    let Frame::Grey(g) = read_frame(&p, &ReadOptions::default()).unwrap() else {
        panic!("grey")
    };
    assert_eq!(g.as_slice().unwrap(), &[1.0, 255.0]);
}

#[test]
fn jpeg_round_trip_is_close() {
    let dir = tempfile::tempdir().unwrap();
    let smooth = |s: f32| {
        Array2::from_shape_fn((16, 24), |(y, x)| {
            40.0 + s + x as f32 * 4.0 + y as f32 * 2.0
        })
    };
    let frame = RgbFrame::new(smooth(0.0), smooth(30.0), smooth(60.0)).unwrap();
    let path = dir.path().join("smooth.jpg");
    write_jpeg_rgb(&path, &frame, 100).unwrap();
    let Frame::Rgb(back) = read_frame(&path, &ReadOptions::default()).unwrap() else {
        panic!("colour jpeg must decode to rgb")
    };
    let max_err = back
        .r()
        .iter()
        .zip(frame.r().iter())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(max_err <= 4.0, "max error {max_err}");

    let grey_path = dir.path().join("grey.jpeg");
    write_frame(&grey_path, &Frame::Grey(smooth(0.0)), BitDepth::Eight).unwrap();
    assert!(matches!(
        read_frame(&grey_path, &ReadOptions::default()).unwrap(),
        Frame::Grey(_)
    ));
}

#[test]
fn png_writers_round_trip() {
    let dir = tempfile::tempdir().unwrap();
    let f = rgb(6, 5, BitDepth::Eight);
    let p = dir.path().join("rgb.png");
    write_png_rgb(&p, &f).unwrap();
    assert_eq!(
        read_frame(&p, &ReadOptions::default()).unwrap(),
        Frame::Rgb(f.clone())
    );
    assert_eq!(std::fs::read(&p).unwrap(), encode_png_rgb(&f).unwrap());

    for depth in [BitDepth::Eight, BitDepth::Sixteen] {
        let plane = grey(4, 7, depth);
        let p = dir.path().join(format!("plane_{depth:?}.png"));
        write_png_plane(&p, plane.view(), depth).unwrap();
        assert_eq!(
            read_frame(&p, &ReadOptions::default()).unwrap(),
            Frame::Grey(plane)
        );
    }

    let mask = Array2::from_shape_fn((5, 8), |(y, x)| (x + y) % 3 == 0);
    let p = dir.path().join("mask.png");
    write_png_mask(&p, mask.view()).unwrap();
    assert_eq!(read_binary_mask(&p).unwrap(), mask);
    assert_eq!(
        read_label_mask(&p).unwrap(),
        mask.mapv(|m| if m { 255 } else { 0 })
    );
}

#[test]
fn writers_clamp_and_round() {
    let dir = tempfile::tempdir().unwrap();
    let plane = Array2::from_shape_vec((1, 5), vec![-3.0, 0.49, 0.5, 254.6, 1000.0]).unwrap();
    let p = dir.path().join("clamped.png");
    write_png_plane(&p, plane.view(), BitDepth::Eight).unwrap();
    let Frame::Grey(back) = read_frame(&p, &ReadOptions::default()).unwrap() else {
        panic!("grey")
    };
    assert_eq!(back.as_slice().unwrap(), &[0.0, 0.0, 1.0, 255.0, 255.0]);
}

#[test]
fn label_masks_keep_raw_ids() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ids.png");
    let ids = vec![0u16, 1, 2, 300, 65535, 2];
    ImageBuffer::<image::Luma<u16>, _>::from_raw(3, 2, ids.clone())
        .unwrap()
        .save(&p)
        .unwrap();
    let m = read_label_mask(&p).unwrap();
    assert_eq!(m.dim(), (2, 3));
    assert_eq!(
        m.iter().copied().collect::<Vec<u32>>(),
        ids.iter().map(|&v| u32::from(v)).collect::<Vec<_>>()
    );
    assert_eq!(
        read_binary_mask(&p).unwrap().iter().filter(|&&b| b).count(),
        5
    );

    let p = dir.path().join("colour_ids.png");
    ImageBuffer::<image::Rgb<u8>, _>::from_raw(2, 1, vec![0, 0, 0, 255, 255, 0])
        .unwrap()
        .save(&p)
        .unwrap();
    assert_eq!(
        read_label_mask(&p).unwrap().as_slice().unwrap(),
        &[0, 0xFFFF00]
    );
}

// ---------------------------------------------------------------------------------------------
// Bad inputs: each error is typed and names the file.

fn bad_file(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

#[track_caller]
fn assert_names(err: &IoError, path: &Path) {
    let msg = err.to_string();
    assert!(msg.contains(&path.display().to_string()), "{msg}");
    assert_eq!(err.path(), path);
}

fn valid_png() -> Vec<u8> {
    encode_png_rgb(&rgb(32, 32, BitDepth::Eight)).unwrap()
}

#[test]
fn zero_byte_file_is_empty_error() {
    let dir = tempfile::tempdir().unwrap();
    let p = bad_file(dir.path(), "zero.png", b"");
    let err = read_frame(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Empty { .. }), "{err:?}");
    assert_names(&err, &p);
}

#[test]
fn missing_file_is_open_error() {
    let p = PathBuf::from("/nonexistent/rocktrack/frame.png");
    let err = read_frame(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Open { .. }), "{err:?}");
    assert_names(&err, &p);
}

#[test]
fn truncated_files_are_decode_errors() {
    let dir = tempfile::tempdir().unwrap();
    let png = valid_png();
    let p = bad_file(dir.path(), "truncated.png", &png[..png.len() / 2]);
    let err = read_frame(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Decode { .. }), "{err:?}");
    assert_names(&err, &p);

    let mut jpeg_path = dir.path().join("full.jpg");
    write_jpeg_rgb(&jpeg_path, &rgb(32, 32, BitDepth::Eight), 90).unwrap();
    let jpeg = std::fs::read(&jpeg_path).unwrap();
    jpeg_path = bad_file(dir.path(), "truncated.jpg", &jpeg[..20]);
    let err = read_frame(&jpeg_path, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Decode { .. }), "{err:?}");
    assert_names(&err, &jpeg_path);

    let mut tiff_path = dir.path().join("full.tif");
    write_frame(
        &tiff_path,
        &Frame::Rgb(rgb(32, 32, BitDepth::Eight)),
        BitDepth::Eight,
    )
    .unwrap();
    let tiff = std::fs::read(&tiff_path).unwrap();
    tiff_path = bad_file(dir.path(), "truncated.tif", &tiff[..tiff.len() / 3]);
    let err = read_frame(&tiff_path, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Decode { .. }), "{err:?}");
    assert_names(&err, &tiff_path);

    let p = bad_file(dir.path(), "truncated.pgm", b"P5\n4 4\n255\n\x01\x02");
    let err = read_frame(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Decode { .. }), "{err:?}");
    assert_names(&err, &p);
}

#[test]
fn corrupt_files_are_decode_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut png = valid_png();
    let mid = png.len() / 2;
    for b in &mut png[mid..mid + 16] {
        *b ^= 0x5a;
    }
    let p = bad_file(dir.path(), "corrupt.png", &png);
    let err = read_frame(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Decode { .. }), "{err:?}");
    assert_names(&err, &p);

    // Text with a .png name: the png decoder rejects the signature.
    let p = bad_file(dir.path(), "not_really.png", b"hello, this is not an image");
    let err = read_frame(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Decode { .. }), "{err:?}");
    assert_names(&err, &p);
}

#[test]
fn unsupported_formats_are_unsupported_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = bad_file(
        dir.path(),
        "anim.gif",
        b"GIF89a\x01\x00\x01\x00\x00\x00\x00;",
    );
    let err = read_frame(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Unsupported { .. }), "{err:?}");
    assert_names(&err, &p);

    let p = bad_file(dir.path(), "data.xyz", b"\x00\x01\x02\x03 random bytes");
    let err = read_frame(&p, &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, IoError::Unsupported { .. }), "{err:?}");
    assert_names(&err, &p);
}

#[test]
fn over_the_pixel_limit_is_too_large() {
    let dir = tempfile::tempdir().unwrap();
    let p = bad_file(dir.path(), "big.png", &valid_png());
    let err = read_frame(&p, &ReadOptions { max_pixels: 1023 }).unwrap_err();
    assert!(
        matches!(
            err,
            IoError::TooLarge {
                width: 32,
                height: 32,
                limit: 1023,
                ..
            }
        ),
        "{err:?}"
    );
    assert_names(&err, &p);
    assert!(read_frame(&p, &ReadOptions { max_pixels: 1024 }).is_ok());
}

fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = 0xffff_ffffu32;
    for &b in bytes {
        crc ^= u32::from(b);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xedb8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

#[test]
fn decompression_bomb_header_is_rejected_before_decoding() {
    // A PNG signature and an IHDR announcing 100000 x 100000 RGB pixels, and no pixel data:
    // the limit must trip on the header alone.
    let mut ihdr = b"IHDR".to_vec();
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&100_000u32.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend_from_slice(&13u32.to_be_bytes());
    png.extend_from_slice(&ihdr);
    png.extend_from_slice(&crc32(&ihdr).to_be_bytes());
    // A token IDAT chunk (decoders read the header up to the first IDAT) and IEND.
    for (kind, data) in [
        (&b"IDAT"[..], &b"\x78\x9c\x03\x00\x00\x00\x00\x01"[..]),
        (b"IEND", b""),
    ] {
        let mut chunk = kind.to_vec();
        chunk.extend_from_slice(data);
        png.extend_from_slice(&(data.len() as u32).to_be_bytes());
        png.extend_from_slice(&chunk);
        png.extend_from_slice(&crc32(&chunk).to_be_bytes());
    }
    let dir = tempfile::tempdir().unwrap();
    let p = bad_file(dir.path(), "bomb.png", &png);
    let err = read_frame(&p, &ReadOptions::default()).unwrap_err();
    assert!(
        matches!(
            err,
            IoError::TooLarge {
                width: 100_000,
                height: 100_000,
                ..
            }
        ),
        "{err:?}"
    );
    assert_names(&err, &p);
    assert!(err.to_string().contains("10000000000 pixels"), "{err}");
}

#[test]
fn failed_writes_leave_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let f = rgb(4, 4, BitDepth::Eight);

    let p = dir.path().join("no-such-dir").join("out.png");
    let err = write_png_rgb(&p, &f).unwrap_err();
    assert!(matches!(err, IoError::Write { .. }), "{err:?}");
    assert_names(&err, &p);
    assert!(!p.exists());

    let p = dir.path().join("out.bmp");
    let err = write_frame(&p, &Frame::Rgb(f.clone()), BitDepth::Eight).unwrap_err();
    assert!(matches!(err, IoError::Encode { .. }), "{err:?}");
    assert_names(&err, &p);

    let p = dir.path().join("deep.jpg");
    let err = write_frame(&p, &Frame::Rgb(f), BitDepth::Sixteen).unwrap_err();
    assert!(matches!(err, IoError::Encode { .. }), "{err:?}");

    let p = dir.path().join("empty.png");
    let err = write_png_plane(&p, Plane::zeros((0, 3)).view(), BitDepth::Eight).unwrap_err();
    assert!(matches!(err, IoError::Encode { .. }), "{err:?}");

    // An existing output is left intact when a rewrite fails.
    let p = dir.path().join("keep.pgm");
    write_frame(
        &p,
        &Frame::Grey(grey(3, 3, BitDepth::Eight)),
        BitDepth::Eight,
    )
    .unwrap();
    let before = std::fs::read(&p).unwrap();
    let err =
        write_frame(&p, &Frame::Rgb(rgb(3, 3, BitDepth::Eight)), BitDepth::Eight).unwrap_err();
    assert!(matches!(err, IoError::Encode { .. }), "{err:?}");
    assert_eq!(std::fs::read(&p).unwrap(), before);
    // Only keep.pgm remains: no temporary files.
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "{names:?}");
}

mod properties {
    use proptest::prelude::*;
    use rocktrack_core::{Frame, Plane, RgbFrame};
    use rocktrack_io::{BitDepth, ReadOptions, encode_frame, read_frame, write_frame};
    use rocktrack_testkit::{arb_mask, arb_rgb_frame, arb_u8_image};

    fn arb_plane_16() -> impl Strategy<Value = Plane> {
        (1usize..=32, 1usize..=32).prop_flat_map(|(h, w)| {
            prop::collection::vec(any::<u16>(), h * w).prop_map(move |v| {
                Plane::from_shape_vec(
                    (h, w),
                    v.into_iter().map(|s| f32::from(s) / 257.0).collect(),
                )
                .unwrap()
            })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn eight_bit_frames_round_trip(f in arb_rgb_frame(32, 32), g in arb_u8_image(32, 32)) {
            let dir = tempfile::tempdir().unwrap();
            let grey = Frame::Grey(g.mapv(f32::from));
            let rgb = Frame::Rgb(f);
            for ext in ["png", "tif", "pnm"] {
                for frame in [&grey, &rgb] {
                    let p = dir.path().join(format!("x.{ext}"));
                    write_frame(&p, frame, BitDepth::Eight).unwrap();
                    prop_assert_eq!(&read_frame(&p, &ReadOptions::default()).unwrap(), frame);
                }
            }
        }

        #[test]
        fn sixteen_bit_planes_round_trip(p in arb_plane_16(), m in arb_mask(8, 8)) {
            let dir = tempfile::tempdir().unwrap();
            let colour = Frame::Rgb(RgbFrame::new(p.clone(), p.clone(), p.mapv(|v| 255.0 - v)).unwrap());
            let grey = Frame::Grey(p);
            for ext in ["png", "tiff", "pgm"] {
                let path = dir.path().join(format!("x.{ext}"));
                write_frame(&path, &grey, BitDepth::Sixteen).unwrap();
                prop_assert_eq!(&read_frame(&path, &ReadOptions::default()).unwrap(), &grey);
            }
            let path = dir.path().join("x.ppm");
            write_frame(&path, &colour, BitDepth::Sixteen).unwrap();
            let back = read_frame(&path, &ReadOptions::default()).unwrap();
            // 255 - s/257 is the sample 65535 - s, but computed in f32 it may be an ulp away
            // from the decoded (65535 - s)/257, so the blue plane is compared to 1e-4.
            let (Frame::Rgb(a), Frame::Rgb(b)) = (&back, &colour) else { panic!("rgb") };
            prop_assert_eq!(a.r(), b.r());
            prop_assert!(a.b().iter().zip(b.b().iter()).all(|(x, y)| (x - y).abs() <= 1e-4));
            // Masks as 8-bit grey: encode is deterministic.
            let mf = Frame::Grey(m.mapv(|b| if b { 255.0 } else { 0.0 }));
            prop_assert_eq!(
                encode_frame(&mf, std::path::Path::new("m.png"), BitDepth::Eight).unwrap(),
                encode_frame(&mf, std::path::Path::new("m.png"), BitDepth::Eight).unwrap()
            );
        }
    }
}
