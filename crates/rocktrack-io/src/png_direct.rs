//! PNG decoded with the `png` crate directly into the `f32` planes (issue #23's loader).
//!
//! `image`'s PNG decoder is this same `png::Decoder` with `Transformations::EXPAND`, reading
//! the whole image with `next_frame` and swapping 16-bit samples to native order; going
//! through `DynamicImage` then costs a second copy and per-pixel pushes. This path makes the
//! same `png` calls with the same transformation (so every pixel is the one `image` returns,
//! for every colour type, bit depth, palette, transparency chunk and interlacing) and writes
//! the samples straight into the planes, reading 16-bit samples big-endian. Anything it does
//! not accept — a limit, a decoding error — is left to the `image` path, so errors and their
//! messages are those of [`crate::read_frame`].

use rocktrack_core::Frame;

use crate::ReadOptions;
use crate::codec::planes_from_samples;

/// The PNG signature.
pub(crate) const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

/// The frame of a PNG file, or `None` to leave it to the `image` path (too large, corrupt,
/// truncated, or a layout this path does not convert).
pub(crate) fn decode(bytes: &[u8], opts: &ReadOptions, raw: &mut Vec<u8>) -> Option<Frame> {
    // The same allocation limit as the `image` path: room for the largest accepted image at
    // 16-bit RGBA plus decoder working memory.
    let max_bytes =
        usize::try_from(opts.max_pixels.saturating_mul(16).max(512 << 20)).unwrap_or(usize::MAX);
    let mut decoder = png::Decoder::new_with_limits(
        std::io::Cursor::new(bytes),
        png::Limits { bytes: max_bytes },
    );
    decoder.set_transformations(png::Transformations::EXPAND);
    let header = decoder.read_header_info().ok()?;
    if u64::from(header.width) * u64::from(header.height) > opts.max_pixels {
        return None;
    }
    let mut reader = decoder.read_info().ok()?;
    let (colour, depth) = reader.output_color_type();
    let (channels, is_colour) = match colour {
        png::ColorType::Grayscale => (1, false),
        png::ColorType::GrayscaleAlpha => (2, false),
        png::ColorType::Rgb => (3, true),
        png::ColorType::Rgba => (4, true),
        png::ColorType::Indexed => return None,
    };
    let size = reader.output_buffer_size()?;
    raw.clear();
    raw.resize(size, 0);
    let info = reader.next_frame(raw).ok()?;
    let (w, h) = (info.width as usize, info.height as usize);
    let samples = &raw[..info.buffer_size()];
    match depth {
        png::BitDepth::Eight => Some(planes_from_samples(
            w,
            h,
            samples,
            channels,
            is_colour,
            f32::from,
        )),
        png::BitDepth::Sixteen => {
            let wide: Vec<u16> = samples
                .chunks_exact(2)
                .map(|c| u16::from_be_bytes([c[0], c[1]]))
                .collect();
            Some(planes_from_samples(w, h, &wide, channels, is_colour, |v| {
                f32::from(v) / 257.0
            }))
        }
        // EXPAND widens every depth below 8 bits.
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::codec::{decode_frame, decode_frame_via_image};

    fn xorshift(seed: u64) -> impl FnMut() -> u8 {
        let mut s = seed;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 56) as u8
        }
    }

    /// Decodes `bytes` both ways and requires the same frame, bit for bit, and that the
    /// direct path took it.
    #[track_caller]
    fn assert_same(bytes: &[u8], what: &str) {
        let opts = ReadOptions::default();
        let src = Path::new("generated.png");
        let want = decode_frame_via_image(bytes, src, &opts).expect(what);
        assert!(
            decode(bytes, &opts, &mut Vec::new()).is_some(),
            "{what}: direct path"
        );
        let got = decode_frame(bytes, src, &opts).expect(what);
        let bits = |f: &Frame| -> Vec<u32> {
            match f {
                Frame::Grey(p) => p.iter().map(|v| v.to_bits()).collect(),
                Frame::Rgb(f) => [f.r(), f.g(), f.b()]
                    .iter()
                    .flat_map(|p| p.iter().map(|v| v.to_bits()))
                    .collect(),
            }
        };
        assert_eq!(got.dim(), want.dim(), "{what}");
        assert_eq!(
            matches!(got, Frame::Rgb(_)),
            matches!(want, Frame::Rgb(_)),
            "{what}"
        );
        assert_eq!(bits(&got), bits(&want), "{what}");
    }

    fn encode(
        w: u32,
        h: u32,
        colour: png::ColorType,
        depth: png::BitDepth,
        palette: Option<(Vec<u8>, Option<Vec<u8>>)>,
        trns: Option<Vec<u8>>,
        next: &mut impl FnMut() -> u8,
    ) -> Vec<u8> {
        let mut out = Vec::new();
        let mut e = png::Encoder::new(&mut out, w, h);
        e.set_color(colour);
        e.set_depth(depth);
        if let Some((pal, alpha)) = palette {
            e.set_palette(pal);
            if let Some(a) = alpha {
                e.set_trns(a);
            }
        }
        if let Some(t) = trns {
            e.set_trns(t);
        }
        let mut wr = e.write_header().unwrap();
        let bits_per_px = colour.samples() * depth as usize;
        let row = (w as usize * bits_per_px).div_ceil(8);
        let data: Vec<u8> = (0..row * h as usize).map(|_| next()).collect();
        let data = if colour == png::ColorType::Indexed {
            // Indices within a 16-entry palette.
            // (Every sub-byte index fits the palette; 8-bit ones are reduced below 16.)
            let mask = match depth as u8 {
                8 => 0x0F,
                _ => 0xFF,
            };
            data.iter().map(|b| b & mask).collect()
        } else {
            data
        };
        wr.write_image_data(&data).unwrap();
        wr.finish().unwrap();
        out
    }

    #[test]
    fn direct_png_equals_the_image_path_on_generated_images() {
        use png::{BitDepth as D, ColorType as C};
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15);
        let layouts = [
            (C::Grayscale, D::One),
            (C::Grayscale, D::Two),
            (C::Grayscale, D::Four),
            (C::Grayscale, D::Eight),
            (C::Grayscale, D::Sixteen),
            (C::GrayscaleAlpha, D::Eight),
            (C::GrayscaleAlpha, D::Sixteen),
            (C::Rgb, D::Eight),
            (C::Rgb, D::Sixteen),
            (C::Rgba, D::Eight),
            (C::Rgba, D::Sixteen),
        ];
        for (w, h) in [(1u32, 1u32), (3, 5), (17, 9), (64, 3), (33, 65)] {
            for (c, d) in layouts {
                let png = encode(w, h, c, d, None, None, &mut next);
                assert_same(&png, &format!("{w}x{h} {c:?} {d:?}"));
            }
            let pal: Vec<u8> = (0..48).map(|_| next()).collect();
            for d in [D::One, D::Two, D::Four, D::Eight] {
                for alpha in [None, Some(vec![0u8, 128, 255, 7])] {
                    let png = encode(
                        w,
                        h,
                        C::Indexed,
                        d,
                        Some((pal.clone(), alpha)),
                        None,
                        &mut next,
                    );
                    assert_same(&png, &format!("{w}x{h} palette {d:?}"));
                }
            }
            // Transparency chunks for grey and RGB (EXPAND turns them into alpha, dropped).
            let png = encode(
                w,
                h,
                C::Grayscale,
                D::Eight,
                None,
                Some(vec![0, 9]),
                &mut next,
            );
            assert_same(&png, &format!("{w}x{h} grey tRNS"));
            let png = encode(
                w,
                h,
                C::Rgb,
                D::Eight,
                None,
                Some(vec![0, 1, 0, 2, 0, 3]),
                &mut next,
            );
            assert_same(&png, &format!("{w}x{h} rgb tRNS"));
            for (c, d) in [
                (C::Rgb, D::Eight),
                (C::Grayscale, D::Sixteen),
                (C::Grayscale, D::Two),
            ] {
                assert_same(
                    &interlaced(w, h, c, d, &mut next),
                    &format!("{w}x{h} Adam7 {c:?} {d:?}"),
                );
            }
        }
    }

    #[test]
    fn direct_png_equals_the_image_path_on_the_fixtures() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
        for rel in [
            "bench/lab/lab_seed1_000001.png",
            "datasets/marsdata/images/img_1101.png",
            "datasets/marsdata/images/img_538.png",
            "datasets/marsdata/masks/img_538.png",
            "opencv/saliency/frames/terrain_512x384_000.png",
            "synth/ex1_mask.png",
        ] {
            let bytes = std::fs::read(root.join(rel)).unwrap();
            assert_same(&bytes, rel);
        }
    }

    #[test]
    fn damaged_and_oversized_pngs_are_left_to_the_image_path() {
        let mut next = xorshift(7);
        let png = encode(
            40,
            30,
            png::ColorType::Rgb,
            png::BitDepth::Eight,
            None,
            None,
            &mut next,
        );
        let opts = ReadOptions { max_pixels: 1199 };
        assert!(decode(&png, &opts, &mut Vec::new()).is_none());
        let err = decode_frame(&png, Path::new("x.png"), &opts).unwrap_err();
        assert!(matches!(err, crate::IoError::TooLarge { .. }), "{err}");
        for cut in [20, 60, png.len() / 2, png.len() - 13] {
            let bytes = &png[..cut];
            let opts = ReadOptions::default();
            assert!(decode(bytes, &opts, &mut Vec::new()).is_none(), "cut {cut}");
            let a = decode_frame(bytes, Path::new("x.png"), &opts).unwrap_err();
            let b = decode_frame_via_image(bytes, Path::new("x.png"), &opts).unwrap_err();
            assert_eq!(a.to_string(), b.to_string(), "cut {cut}");
        }
    }

    /// An Adam7-interlaced PNG written by hand (the `png` encoder writes no interlaced
    /// files): filter type 0 on every row, stored (uncompressed) deflate blocks.
    fn interlaced(
        w: u32,
        h: u32,
        colour: png::ColorType,
        depth: png::BitDepth,
        next: &mut impl FnMut() -> u8,
    ) -> Vec<u8> {
        let bits_per_px = colour.samples() * depth as usize;
        let mut raw = Vec::new();
        for (x0, y0, dx, dy) in [
            (0, 0, 8, 8),
            (4, 0, 8, 8),
            (0, 4, 4, 8),
            (2, 0, 4, 4),
            (0, 2, 2, 4),
            (1, 0, 2, 2),
            (0, 1, 1, 2),
        ] {
            let pw = (w as usize).saturating_sub(x0).div_ceil(dx);
            let ph = (h as usize).saturating_sub(y0).div_ceil(dy);
            if pw == 0 || ph == 0 {
                continue;
            }
            for _ in 0..ph {
                raw.push(0);
                raw.extend((0..(pw * bits_per_px).div_ceil(8)).map(|_| next()));
            }
        }
        let mut z = vec![0x78, 0x01];
        let mut blocks = raw.chunks(65535).peekable();
        while let Some(b) = blocks.next() {
            z.push(u8::from(blocks.peek().is_none()));
            let len = b.len() as u16;
            z.extend(len.to_le_bytes());
            z.extend((!len).to_le_bytes());
            z.extend(b);
        }
        let (mut a, mut b) = (1u32, 0u32);
        for &v in &raw {
            a = (a + u32::from(v)) % 65521;
            b = (b + a) % 65521;
        }
        z.extend(((b << 16) | a).to_be_bytes());
        let mut ihdr = Vec::new();
        ihdr.extend(w.to_be_bytes());
        ihdr.extend(h.to_be_bytes());
        ihdr.extend([depth as u8, colour as u8, 0, 0, 1]);
        let mut out = SIGNATURE.to_vec();
        for (kind, data) in [(*b"IHDR", ihdr), (*b"IDAT", z), (*b"IEND", Vec::new())] {
            out.extend((data.len() as u32).to_be_bytes());
            let mut body = kind.to_vec();
            body.extend(&data);
            out.extend(&body);
            out.extend(crc32(&body).to_be_bytes());
        }
        out
    }

    fn crc32(data: &[u8]) -> u32 {
        let mut c = !0u32;
        for &v in data {
            c ^= u32::from(v);
            for _ in 0..8 {
                c = if c & 1 == 1 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
}
