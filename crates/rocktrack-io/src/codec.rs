//! Image decoding and encoding: PNG, JPEG, PGM/PPM (PNM) and TIFF, 8- and 16-bit, grey,
//! grey+alpha, RGB and RGBA, to and from the planar `f32` frames of [`rocktrack_core`].
//!
//! # Value scaling
//!
//! [`read_frame_stretched`] decodes under a [`Stretch`] (`rocktrack --stretch`): `Auto` is
//! [`read_frame`] plus a flag for frames using under 1/16 of their range, `Bits(N)` maps N-bit
//! data in a wider container (12-bit in 16-bit PNGs) to the full `[0, 255]`.
//!
//! Decoded samples land in `[0, 255]`: 8-bit samples as they are, 16-bit samples divided by 257
//! (so `65535 → 255` and an 8-bit value `v` stored as 16-bit `257·v` decodes to exactly `v`),
//! 32-bit float RGB/RGBA samples (TIFF; grey float TIFF is unsupported) multiplied by 255. Alpha is dropped: grey+alpha becomes
//! [`Frame::Grey`], RGBA becomes [`Frame::Rgb`].
//!
//! Encoding inverts this: a value `v` is clamped to `[0, 255]` (NaN becomes 0) and written as
//! `round(v)` in 8 bits or `round(257·v)` in 16 bits, so decoding what was encoded gives the
//! same values for 8-bit data and for any 16-bit sample `s` (`s / 257` round-trips).

use std::io::Cursor;
use std::path::Path;

use image::{
    DynamicImage, ImageBuffer, ImageDecoder, ImageError, ImageFormat, ImageReader, Limits, Luma,
    Rgb,
};
use ndarray::{Array2, ArrayView2};
use rocktrack_core::{Frame, Mask, Plane, RgbFrame};

use crate::IoError;
use crate::atomic::write_atomic;

/// Default pixel limit of [`ReadOptions`]: 100 megapixels.
pub const DEFAULT_MAX_PIXELS: u64 = 100_000_000;

/// Options for decoding images.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadOptions {
    /// Largest accepted `width · height`, checked from the header before any pixel is decoded
    /// (a guard against decompression bombs). Default [`DEFAULT_MAX_PIXELS`].
    pub max_pixels: u64,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            max_pixels: DEFAULT_MAX_PIXELS,
        }
    }
}

/// Sample depth of an encoded image.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BitDepth {
    /// 8 bits per sample: `round(v)`.
    Eight,
    /// 16 bits per sample: `round(257·v)`.
    Sixteen,
}

/// A borrowed frame to encode: what the writers take, so callers never clone pixels.
#[derive(Debug, Clone, Copy)]
pub enum FrameRef<'a> {
    /// One intensity plane.
    Grey(ArrayView2<'a, f32>),
    /// A colour frame.
    Rgb(&'a RgbFrame),
}

impl FrameRef<'_> {
    /// `(height, width)` in pixels.
    pub fn dim(&self) -> (usize, usize) {
        match self {
            FrameRef::Grey(p) => p.dim(),
            FrameRef::Rgb(f) => f.dim(),
        }
    }
}

impl<'a> From<&'a Frame> for FrameRef<'a> {
    fn from(f: &'a Frame) -> Self {
        match f {
            Frame::Grey(p) => FrameRef::Grey(p.view()),
            Frame::Rgb(f) => FrameRef::Rgb(f),
        }
    }
}

impl<'a> From<&'a RgbFrame> for FrameRef<'a> {
    fn from(f: &'a RgbFrame) -> Self {
        FrameRef::Rgb(f)
    }
}

impl<'a> From<&'a Plane> for FrameRef<'a> {
    fn from(p: &'a Plane) -> Self {
        FrameRef::Grey(p.view())
    }
}

impl<'a> From<ArrayView2<'a, f32>> for FrameRef<'a> {
    fn from(p: ArrayView2<'a, f32>) -> Self {
        FrameRef::Grey(p)
    }
}

/// Decodes the image at `path` (format from its content, else its extension).
///
/// # Errors
/// [`IoError::Open`] if the file cannot be read, [`IoError::Empty`] for a 0-byte file,
/// [`IoError::Unsupported`] for an unknown format or pixel layout, [`IoError::TooLarge`] when
/// the header announces more than `opts.max_pixels` pixels, [`IoError::Decode`] for truncated
/// or corrupt data.
pub fn read_frame(path: &Path, opts: &ReadOptions) -> Result<Frame, IoError> {
    let bytes = read_bytes(path)?;
    decode_frame(&bytes, path, opts)
}

/// Decodes an in-memory image; `source` names it in errors (its extension is the format hint
/// when the content has no recognisable signature). See [`read_frame`].
///
/// # Errors
/// As [`read_frame`], without [`IoError::Open`].
pub fn decode_frame(bytes: &[u8], source: &Path, opts: &ReadOptions) -> Result<Frame, IoError> {
    if bytes.starts_with(&crate::png_direct::SIGNATURE)
        && let Some(frame) = crate::png_direct::decode(bytes, opts, &mut Vec::new())
    {
        return Ok(frame);
    }
    let img = decode_dynamic(bytes, source, opts)?;
    frame_from_dynamic(img, source)
}

/// How samples of more than 8 bits map to `[0, 255]` (`rocktrack --stretch`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Stretch {
    /// DEFAULT: the full range of the sample type (16-bit samples divided by 257, as
    /// [`decode_frame`]); [`StretchedFrame::uses_little_range`] says when a frame uses less
    /// than 1/16 of it (e.g. 12-bit data in a 16-bit PNG), so the caller can warn.
    #[default]
    Auto,
    /// As `Auto`, for callers that do not want the warning.
    None,
    /// The samples are `N`-bit data (`1..=16`) in their container: `2^N - 1` maps to 255.
    Bits(u8),
}

impl std::str::FromStr for Stretch {
    type Err = String;

    /// `auto`, `none` or `bits=N` with `N` in `1..=16`.
    fn from_str(text: &str) -> Result<Self, String> {
        match text.trim() {
            "auto" => Ok(Stretch::Auto),
            "none" => Ok(Stretch::None),
            t => match t.strip_prefix("bits=").map(str::parse::<u8>) {
                Some(Ok(n)) if (1..=16).contains(&n) => Ok(Stretch::Bits(n)),
                Some(_) => Err(format!("{t}: N of bits=N must be a whole number in 1..=16")),
                None => Err(format!("{t}: expected auto, none or bits=N (e.g. bits=12)")),
            },
        }
    }
}

/// A frame decoded under a [`Stretch`], with what its samples were.
#[derive(Debug, Clone, PartialEq)]
pub struct StretchedFrame {
    /// The frame, values in `[0, 255]`.
    pub frame: Frame,
    /// Bits per sample of the file's container: 16 for 16-bit images, else 8.
    pub container_bits: u8,
    /// The largest sample in container units (e.g. 4095 for saturated 12-bit data).
    pub max_sample: u32,
}

impl StretchedFrame {
    /// Whether the brightest sample is below 1/16 of the container's range (under 4096 of
    /// 65536 in 16 bits, under 16 of 256 in 8 bits): the sign of `N`-bit data in a wider
    /// container, which `Stretch::Auto` leaves dark.
    pub fn uses_little_range(&self) -> bool {
        u64::from(self.max_sample) * 16 < 1u64 << self.container_bits
    }
}

/// [`read_frame`] under `stretch`. With [`Stretch::Auto`] and [`Stretch::None`] the frame is
/// exactly [`read_frame`]'s.
///
/// # Errors
/// As [`read_frame`], plus [`IoError::Unsupported`] when `Stretch::Bits(N)` asks for more bits
/// than the container has or a sample exceeds `2^N - 1`.
pub fn read_frame_stretched(
    path: &Path,
    opts: &ReadOptions,
    stretch: Stretch,
) -> Result<StretchedFrame, IoError> {
    let bytes = read_bytes(path)?;
    // Decoded exactly as `decode_frame` does, noting the container's sample depth.
    let (mut frame, container_bits) = if bytes.starts_with(&crate::png_direct::SIGNATURE) {
        // IHDR is the first chunk: signature (8), length (4), type (4), width, height (4 + 4),
        // then the bit depth.
        let bits = if bytes.get(24) == Some(&16) { 16 } else { 8 };
        (decode_frame(&bytes, path, opts)?, bits)
    } else {
        let img = decode_dynamic(&bytes, path, opts)?;
        let bits = match &img {
            DynamicImage::ImageLuma16(_)
            | DynamicImage::ImageLumaA16(_)
            | DynamicImage::ImageRgb16(_)
            | DynamicImage::ImageRgba16(_) => 16,
            _ => 8,
        };
        (frame_from_dynamic(img, path)?, bits)
    };
    let unit = if container_bits == 16 { 257.0 } else { 1.0 };
    let max = match &frame {
        Frame::Grey(p) => p.iter().copied().fold(0.0_f32, f32::max),
        Frame::Rgb(f) => [f.r(), f.g(), f.b()]
            .iter()
            .flat_map(|p| p.iter().copied())
            .fold(0.0_f32, f32::max),
    };
    let max_sample = (max * unit).round() as u32;
    if let Stretch::Bits(n) = stretch {
        let unsupported = |what: String| IoError::Unsupported {
            path: path.to_path_buf(),
            what,
        };
        if n > container_bits {
            return Err(unsupported(format!(
                "--stretch bits={n}: the file has {container_bits}-bit samples"
            )));
        }
        let top = (1u32 << n) - 1;
        if max_sample > top {
            return Err(unsupported(format!(
                "--stretch bits={n}: sample {max_sample} exceeds {top}, the largest {n}-bit value"
            )));
        }
        if n != container_bits {
            // Back to the integer sample, then `top` → 255 (exact at both ends).
            let scale = |p: &mut Plane| {
                p.mapv_inplace(|v| ((v * unit).round() * 255.0 / top as f32).min(255.0))
            };
            frame = match frame {
                Frame::Grey(mut p) => {
                    scale(&mut p);
                    Frame::Grey(p)
                }
                Frame::Rgb(f) => {
                    let (mut r, mut g, mut b) = f.into_planes();
                    for p in [&mut r, &mut g, &mut b] {
                        scale(p);
                    }
                    // Invariant: the planes came from one frame.
                    Frame::Rgb(RgbFrame::new(r, g, b).expect("planes of one frame"))
                }
            };
        }
    }
    Ok(StretchedFrame {
        frame,
        container_bits,
        max_sample,
    })
}

/// [`decode_frame`] through `image`'s decoders and `DynamicImage` only (the reference the
/// direct PNG path is tested against).
#[cfg(test)]
pub(crate) fn decode_frame_via_image(
    bytes: &[u8],
    source: &Path,
    opts: &ReadOptions,
) -> Result<Frame, IoError> {
    let img = decode_dynamic(bytes, source, opts)?;
    frame_from_dynamic(img, source)
}

/// Width and height of the image at `path`, read from its header only, as `(height, width)`.
///
/// # Errors
/// As [`read_frame`], except that no limit applies and corrupt pixel data is not detected.
pub fn read_image_dim(path: &Path) -> Result<(usize, usize), IoError> {
    let bytes = read_bytes(path)?;
    let (w, h) = header_dims(&bytes, path)?;
    Ok((h as usize, w as usize))
}

/// Writes `frame` (a [`Frame`], [`RgbFrame`], [`Plane`] or plane view) to `path` in the format
/// named by the extension (`png`, `tif`/`tiff`, `pgm`/`ppm`/`pnm`, `jpg`/`jpeg` at quality
/// 95), atomically. A grey frame is written as grey, a colour frame as RGB; `ppm` with a grey
/// frame writes three equal channels, `pgm` with a colour frame is an error. Values are scaled
/// as in the module docs.
///
/// # Errors
/// [`IoError::Encode`] for an unknown extension, an empty frame, 16-bit JPEG or a colour PGM;
/// [`IoError::Write`] when the file cannot be written.
pub fn write_frame<'a>(
    path: &Path,
    frame: impl Into<FrameRef<'a>>,
    depth: BitDepth,
) -> Result<(), IoError> {
    let bytes = encode_frame(frame, path, depth)?;
    write_atomic(path, &bytes)
}

/// Encodes `frame` as [`write_frame`] would for `path`, without writing anything.
///
/// # Errors
/// [`IoError::Encode`] as for [`write_frame`].
pub fn encode_frame<'a>(
    frame: impl Into<FrameRef<'a>>,
    path: &Path,
    depth: BitDepth,
) -> Result<Vec<u8>, IoError> {
    encode_frame_ref(frame.into(), path, depth)
}

fn encode_frame_ref(frame: FrameRef<'_>, path: &Path, depth: BitDepth) -> Result<Vec<u8>, IoError> {
    let kind = OutputKind::from_path(path)?;
    let (h, w) = frame.dim();
    if w == 0 || h == 0 {
        return Err(encode_err(path, "image has zero width or height"));
    }
    if w > u32::MAX as usize || h > u32::MAX as usize {
        return Err(encode_err(path, "image is too large to encode"));
    }
    match (kind, frame) {
        (OutputKind::Pgm, FrameRef::Rgb(_)) => {
            return Err(encode_err(path, "a pgm file holds grey images only"));
        }
        (OutputKind::Ppm, FrameRef::Grey(p)) => {
            let grey_as_rgb = RgbFrame::from_grey(&p.to_owned());
            return encode_frame_ref(FrameRef::Rgb(&grey_as_rgb), path, depth);
        }
        _ => {}
    }
    let mut out = Cursor::new(Vec::new());
    let result = match kind {
        OutputKind::Png => dynamic_from_frame(frame, depth).write_to(&mut out, ImageFormat::Png),
        OutputKind::Tiff => dynamic_from_frame(frame, depth).write_to(&mut out, ImageFormat::Tiff),
        OutputKind::Pgm | OutputKind::Ppm | OutputKind::Pnm => {
            // Binary PGM (P5) / PPM (P6) written directly: the `image` encoder refuses 16-bit
            // samples through `DynamicImage`. Samples are big-endian as Netpbm specifies.
            return Ok(encode_pnm(frame, depth));
        }
        OutputKind::Jpeg { quality } => {
            if depth == BitDepth::Sixteen {
                return Err(encode_err(path, "jpeg holds 8-bit samples only"));
            }
            let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality);
            dynamic_from_frame(frame, depth).write_with_encoder(enc)
        }
    };
    result.map_err(|e| encode_err(path, e.to_string()))?;
    Ok(out.into_inner())
}

/// Writes one plane as a grey PNG, atomically; values scaled as in the module docs.
///
/// # Errors
/// [`IoError::Encode`] for an empty plane, [`IoError::Write`] when writing fails.
pub fn write_png_plane(
    path: &Path,
    plane: ArrayView2<'_, f32>,
    depth: BitDepth,
) -> Result<(), IoError> {
    let bytes = encode_png(FrameRef::Grey(plane), path, depth)?;
    write_atomic(path, &bytes)
}

/// Writes a mask as an 8-bit grey PNG, foreground 255 and background 0, atomically.
///
/// # Errors
/// [`IoError::Encode`] for an empty mask, [`IoError::Write`] when writing fails.
pub fn write_png_mask(path: &Path, mask: ArrayView2<'_, bool>) -> Result<(), IoError> {
    let plane = mask.mapv(|m| if m { 255.0 } else { 0.0 });
    let bytes = encode_png(FrameRef::Grey(plane.view()), path, BitDepth::Eight)?;
    write_atomic(path, &bytes)
}

/// Writes a colour frame as an 8-bit RGB PNG, atomically.
///
/// # Errors
/// [`IoError::Encode`] for an empty frame, [`IoError::Write`] when writing fails.
pub fn write_png_rgb(path: &Path, frame: &RgbFrame) -> Result<(), IoError> {
    let bytes = encode_png(FrameRef::Rgb(frame), path, BitDepth::Eight)?;
    write_atomic(path, &bytes)
}

/// Writes a colour frame as a baseline JPEG of `quality` (clamped to `1..=100`), atomically.
///
/// # Errors
/// [`IoError::Encode`] for an empty frame, [`IoError::Write`] when writing fails.
pub fn write_jpeg_rgb(path: &Path, frame: &RgbFrame, quality: u8) -> Result<(), IoError> {
    let (h, w) = frame.dim();
    if w == 0 || h == 0 {
        return Err(encode_err(path, "image has zero width or height"));
    }
    let mut out = Cursor::new(Vec::new());
    let enc = image::codecs::jpeg::JpegEncoder::new_with_quality(&mut out, quality.clamp(1, 100));
    dynamic_from_frame(FrameRef::Rgb(frame), BitDepth::Eight)
        .write_with_encoder(enc)
        .map_err(|e| encode_err(path, e.to_string()))?;
    write_atomic(path, &out.into_inner())
}

/// The bytes of an 8-bit RGB PNG of `frame` (for embedding, hashing or writing elsewhere).
///
/// # Errors
/// [`IoError::Encode`] naming `<memory>.png` when the frame is empty.
pub fn encode_png_rgb(frame: &RgbFrame) -> Result<Vec<u8>, IoError> {
    encode_png(
        FrameRef::Rgb(frame),
        Path::new("<memory>.png"),
        BitDepth::Eight,
    )
}

/// Decodes a binary mask: a pixel is foreground when any of its colour (or grey) samples is
/// non-zero; alpha is ignored.
///
/// # Errors
/// As [`read_frame`] with the default [`ReadOptions`].
pub fn read_binary_mask(path: &Path) -> Result<Mask, IoError> {
    let frame = read_frame(path, &ReadOptions::default())?;
    Ok(match frame {
        Frame::Grey(p) => p.mapv(|v| v != 0.0),
        Frame::Rgb(f) => {
            let (r, g, b) = (f.r(), f.g(), f.b());
            Array2::from_shape_fn(f.dim(), |ix| r[ix] != 0.0 || g[ix] != 0.0 || b[ix] != 0.0)
        }
    })
}

/// Decodes an instance-label mask: each pixel's integer sample is its instance id (0 is
/// background). Grey 8- or 16-bit images give their raw sample (no /257 scaling); an RGB image
/// gives `(r << 16) | (g << 8) | b` of its 8-bit samples, so every distinct colour is a
/// distinct id.
///
/// # Errors
/// As [`read_frame`] with the default [`ReadOptions`]; [`IoError::Unsupported`] for float or
/// 16-bit colour images.
pub fn read_label_mask(path: &Path) -> Result<Array2<u32>, IoError> {
    let bytes = read_bytes(path)?;
    let img = decode_dynamic(&bytes, path, &ReadOptions::default())?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    let vec: Vec<u32> = match img {
        DynamicImage::ImageLuma8(b) => b.into_raw().into_iter().map(u32::from).collect(),
        DynamicImage::ImageLumaA8(b) => b.pixels().map(|p| u32::from(p.0[0])).collect(),
        DynamicImage::ImageLuma16(b) => b.into_raw().into_iter().map(u32::from).collect(),
        DynamicImage::ImageLumaA16(b) => b.pixels().map(|p| u32::from(p.0[0])).collect(),
        DynamicImage::ImageRgb8(b) => b.pixels().map(|p| rgb_id(p.0)).collect(),
        DynamicImage::ImageRgba8(b) => b
            .pixels()
            .map(|p| rgb_id([p.0[0], p.0[1], p.0[2]]))
            .collect(),
        other => {
            return Err(IoError::Unsupported {
                path: path.to_path_buf(),
                what: format!(
                    "label masks must be 8/16-bit grey or 8-bit colour, found {:?}",
                    other.color()
                ),
            });
        }
    };
    // Invariant: the decoder returns exactly width·height samples.
    Ok(Array2::from_shape_vec((h, w), vec).expect("decoder returns width*height samples"))
}

// ---------------------------------------------------------------------------------------------
// Helpers.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OutputKind {
    Png,
    Tiff,
    Pgm,
    Ppm,
    Pnm,
    Jpeg { quality: u8 },
}

impl OutputKind {
    fn from_path(path: &Path) -> Result<Self, IoError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        Ok(match ext.as_str() {
            "png" => OutputKind::Png,
            "tif" | "tiff" => OutputKind::Tiff,
            "pgm" => OutputKind::Pgm,
            "ppm" => OutputKind::Ppm,
            "pnm" => OutputKind::Pnm,
            "jpg" | "jpeg" => OutputKind::Jpeg { quality: 95 },
            _ => {
                return Err(encode_err(
                    path,
                    format!(
                        "unknown image extension {ext:?} (png, tif, tiff, pgm, ppm, pnm, jpg, jpeg)"
                    ),
                ));
            }
        })
    }
}

fn encode_pnm(frame: FrameRef<'_>, depth: BitDepth) -> Vec<u8> {
    let (h, w) = frame.dim();
    let (magic, samples): (&str, Vec<f32>) = match frame {
        FrameRef::Grey(p) => ("P5", p.iter().copied().collect()),
        FrameRef::Rgb(f) => ("P6", interleave(f, |v| v)),
    };
    let maxval = match depth {
        BitDepth::Eight => 255,
        BitDepth::Sixteen => 65535,
    };
    let mut out = format!("{magic}\n{w} {h}\n{maxval}\n").into_bytes();
    match depth {
        BitDepth::Eight => out.extend(samples.iter().map(|&v| to_u8(v))),
        BitDepth::Sixteen => {
            for &v in &samples {
                out.extend_from_slice(&to_u16(v).to_be_bytes());
            }
        }
    }
    out
}

fn rgb_id(p: [u8; 3]) -> u32 {
    (u32::from(p[0]) << 16) | (u32::from(p[1]) << 8) | u32::from(p[2])
}

fn encode_err(path: &Path, reason: impl Into<String>) -> IoError {
    IoError::Encode {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn encode_png(frame: FrameRef<'_>, path: &Path, depth: BitDepth) -> Result<Vec<u8>, IoError> {
    let (h, w) = frame.dim();
    if w == 0 || h == 0 {
        return Err(encode_err(path, "image has zero width or height"));
    }
    let mut out = Cursor::new(Vec::new());
    dynamic_from_frame(frame, depth)
        .write_to(&mut out, ImageFormat::Png)
        .map_err(|e| encode_err(path, e.to_string()))?;
    Ok(out.into_inner())
}

pub(crate) fn read_bytes(path: &Path) -> Result<Vec<u8>, IoError> {
    let bytes = std::fs::read(path).map_err(|source| IoError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    if bytes.is_empty() {
        return Err(IoError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(bytes)
}

fn reader<'a>(bytes: &'a [u8], path: &Path) -> Result<ImageReader<Cursor<&'a [u8]>>, IoError> {
    let mut reader = ImageReader::new(Cursor::new(bytes));
    if let Ok(format) = ImageFormat::from_path(path) {
        reader.set_format(format);
    }
    // Guessing from an in-memory cursor cannot fail with an io error; map it rather than unwrap.
    let reader = reader.with_guessed_format().map_err(|e| IoError::Decode {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    if reader.format().is_none() {
        return Err(IoError::Unsupported {
            path: path.to_path_buf(),
            what: "unrecognised image format (png, jpeg, pnm, tiff are read)".into(),
        });
    }
    Ok(reader)
}

fn header_dims(bytes: &[u8], path: &Path) -> Result<(u32, u32), IoError> {
    let mut r = reader(bytes, path)?;
    r.limits(Limits::no_limits());
    r.into_dimensions().map_err(|e| image_err(path, e))
}

fn decode_dynamic(bytes: &[u8], path: &Path, opts: &ReadOptions) -> Result<DynamicImage, IoError> {
    let (width, height) = header_dims(bytes, path)?;
    if u64::from(width) * u64::from(height) > opts.max_pixels {
        return Err(IoError::TooLarge {
            path: path.to_path_buf(),
            width,
            height,
            limit: opts.max_pixels,
        });
    }
    if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) && !jpeg_has_end(bytes) {
        // The JPEG decoder fills a truncated scan with grey and reports success.
        return Err(IoError::Decode {
            path: path.to_path_buf(),
            reason: "truncated JPEG (no end-of-image marker after the last scan)".into(),
        });
    }
    let mut r = reader(bytes, path)?;
    let mut limits = Limits::default();
    // Room for the largest accepted image at 16-bit RGBA plus decoder working memory.
    limits.max_alloc = Some((opts.max_pixels.saturating_mul(16)).max(512 << 20));
    r.limits(limits);
    let decoder = r.into_decoder().map_err(|e| image_err(path, e))?;
    if decoder.dimensions() != (width, height) {
        return Err(IoError::Decode {
            path: path.to_path_buf(),
            reason: "header dimensions changed between reads".into(),
        });
    }
    DynamicImage::from_decoder(decoder).map_err(|e| image_err(path, e))
}

/// Whether a JPEG stream has an end-of-image marker (`FF D9`) after its last start-of-scan
/// (`FF DA`). Inside entropy-coded data every `FF` byte is followed by `00` or a restart
/// marker, so both markers are unambiguous; an embedded thumbnail's end marker comes before
/// the main image's scans.
fn jpeg_has_end(bytes: &[u8]) -> bool {
    let last_sos = bytes.windows(2).rposition(|w| w == [0xFF, 0xDA]);
    match last_sos {
        Some(i) => bytes[i..].windows(2).any(|w| w == [0xFF, 0xD9]),
        None => true,
    }
}

fn image_err(path: &Path, e: ImageError) -> IoError {
    let path = path.to_path_buf();
    match e {
        ImageError::Unsupported(u) => IoError::Unsupported {
            path,
            what: u.to_string(),
        },
        ImageError::IoError(io) if io.kind() == std::io::ErrorKind::UnexpectedEof => {
            IoError::Decode {
                path,
                reason: format!("truncated file ({io})"),
            }
        }
        other => IoError::Decode {
            path,
            reason: other.to_string(),
        },
    }
}

/// The planes of `w·h` interleaved pixels of `channels` samples (the first one, or the
/// first three when `colour`, are kept; alpha is dropped), each converted by `f`.
pub(crate) fn planes_from_samples<T: Copy>(
    w: usize,
    h: usize,
    samples: &[T],
    channels: usize,
    colour: bool,
    f: impl Fn(T) -> f32 + Copy,
) -> Frame {
    let shape = (h, w);
    // Invariant (all `expect`s below): the decoder returns exactly w·h pixels of `channels`
    // samples, so each plane gets exactly w·h values.
    let n = w * h;
    let samples = &samples[..n * channels];
    let plane = |v| Plane::from_shape_vec(shape, v).expect("w*h samples");
    if colour {
        // Zero-filled planes written in place from fixed-size pixel arrays (a constant stride,
        // no bounds or capacity checks per sample).
        let (mut r, mut g, mut b) = (vec![0f32; n], vec![0f32; n], vec![0f32; n]);
        fn fill<T: Copy, const C: usize>(
            s: &[T],
            (r, g, b): (&mut [f32], &mut [f32], &mut [f32]),
            f: impl Fn(T) -> f32,
        ) {
            let (px, _) = s.as_chunks::<C>();
            for (((p, r), g), b) in px.iter().zip(r).zip(g).zip(b) {
                *r = f(p[0]);
                *g = f(p[1]);
                *b = f(p[2]);
            }
        }
        let out = (&mut r[..], &mut g[..], &mut b[..]);
        match channels {
            3 => fill::<T, 3>(samples, out, f),
            _ => fill::<T, 4>(samples, out, f),
        }
        Frame::Rgb(RgbFrame::new(plane(r), plane(g), plane(b)).expect("planes share one shape"))
    } else {
        let grey: Vec<f32> = match channels {
            1 => samples.iter().map(|&v| f(v)).collect(),
            _ => samples.as_chunks::<2>().0.iter().map(|p| f(p[0])).collect(),
        };
        Frame::Grey(plane(grey))
    }
}

fn frame_from_dynamic(img: DynamicImage, path: &Path) -> Result<Frame, IoError> {
    let (w, h) = (img.width() as usize, img.height() as usize);
    let u8f = |v: u8| f32::from(v);
    let u16f = |v: u16| f32::from(v) / 257.0;
    let f32f = |v: f32| v * 255.0;
    Ok(match &img {
        DynamicImage::ImageLuma8(b) => planes_from_samples(w, h, b.as_raw(), 1, false, u8f),
        DynamicImage::ImageLumaA8(b) => planes_from_samples(w, h, b.as_raw(), 2, false, u8f),
        DynamicImage::ImageRgb8(b) => planes_from_samples(w, h, b.as_raw(), 3, true, u8f),
        DynamicImage::ImageRgba8(b) => planes_from_samples(w, h, b.as_raw(), 4, true, u8f),
        DynamicImage::ImageLuma16(b) => planes_from_samples(w, h, b.as_raw(), 1, false, u16f),
        DynamicImage::ImageLumaA16(b) => planes_from_samples(w, h, b.as_raw(), 2, false, u16f),
        DynamicImage::ImageRgb16(b) => planes_from_samples(w, h, b.as_raw(), 3, true, u16f),
        DynamicImage::ImageRgba16(b) => planes_from_samples(w, h, b.as_raw(), 4, true, u16f),
        DynamicImage::ImageRgb32F(b) => planes_from_samples(w, h, b.as_raw(), 3, true, f32f),
        DynamicImage::ImageRgba32F(b) => planes_from_samples(w, h, b.as_raw(), 4, true, f32f),
        other => {
            return Err(IoError::Unsupported {
                path: path.to_path_buf(),
                what: format!("pixel layout {:?}", other.color()),
            });
        }
    })
}

fn to_u8(v: f32) -> u8 {
    // NaN maps to 0 through `clamp`'s NaN-propagation followed by the saturating cast.
    v.clamp(0.0, 255.0).round() as u8
}

fn to_u16(v: f32) -> u16 {
    (v.clamp(0.0, 255.0) * 257.0).round() as u16
}

fn dynamic_from_frame(frame: FrameRef<'_>, depth: BitDepth) -> DynamicImage {
    let (h, w) = frame.dim();
    let (w32, h32) = (w as u32, h as u32);
    match (frame, depth) {
        (FrameRef::Grey(p), BitDepth::Eight) => {
            let raw: Vec<u8> = p.iter().map(|&v| to_u8(v)).collect();
            // Invariant: `raw` holds exactly w·h samples in row-major order.
            DynamicImage::ImageLuma8(
                ImageBuffer::<Luma<u8>, _>::from_raw(w32, h32, raw).expect("w*h samples"),
            )
        }
        (FrameRef::Grey(p), BitDepth::Sixteen) => {
            let raw: Vec<u16> = p.iter().map(|&v| to_u16(v)).collect();
            // Invariant: `raw` holds exactly w·h samples in row-major order.
            DynamicImage::ImageLuma16(
                ImageBuffer::<Luma<u16>, _>::from_raw(w32, h32, raw).expect("w*h samples"),
            )
        }
        (FrameRef::Rgb(f), BitDepth::Eight) => {
            let raw = interleave(f, to_u8);
            // Invariant: `raw` holds exactly 3·w·h samples in row-major order.
            DynamicImage::ImageRgb8(
                ImageBuffer::<Rgb<u8>, _>::from_raw(w32, h32, raw).expect("3*w*h samples"),
            )
        }
        (FrameRef::Rgb(f), BitDepth::Sixteen) => {
            let raw = interleave(f, to_u16);
            // Invariant: `raw` holds exactly 3·w·h samples in row-major order.
            DynamicImage::ImageRgb16(
                ImageBuffer::<Rgb<u16>, _>::from_raw(w32, h32, raw).expect("3*w*h samples"),
            )
        }
    }
}

fn interleave<T>(f: &RgbFrame, conv: impl Fn(f32) -> T) -> Vec<T> {
    let (r, g, b) = (f.r(), f.g(), f.b());
    let mut out = Vec::with_capacity(r.len() * 3);
    for ((&r, &g), &b) in r.iter().zip(g.iter()).zip(b.iter()) {
        out.push(conv(r));
        out.push(conv(g));
        out.push(conv(b));
    }
    out
}

#[cfg(test)]
mod stretch_tests {
    use super::*;

    #[test]
    fn stretch_bits_12_fills_the_range_and_auto_is_read_frame() {
        use std::str::FromStr;
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("twelve.png");
        // 12-bit samples 0..=4095 in a 16-bit grey PNG.
        let raw: Vec<u16> = (0..64u32).map(|i| (i * 65) as u16).chain([4095]).collect();
        let n = raw.len() as u32;
        let img =
            DynamicImage::ImageLuma16(ImageBuffer::<Luma<u16>, _>::from_raw(n, 1, raw).unwrap());
        img.save(&path).unwrap();
        let opts = ReadOptions::default();
        let auto = read_frame_stretched(&path, &opts, Stretch::Auto).unwrap();
        assert_eq!(auto.frame, read_frame(&path, &opts).unwrap());
        assert_eq!((auto.container_bits, auto.max_sample), (16, 4095));
        assert!(auto.uses_little_range());
        let twelve =
            read_frame_stretched(&path, &opts, Stretch::from_str("bits=12").unwrap()).unwrap();
        let Frame::Grey(p) = &twelve.frame else {
            panic!("grey expected")
        };
        assert_eq!(p[[0, 64]], 255.0);
        assert!((p[[0, 63]] - 63.0 * 65.0 / 4095.0 * 255.0).abs() < 1e-3);
        let err = read_frame_stretched(&path, &opts, Stretch::Bits(11)).unwrap_err();
        assert!(
            err.to_string().contains("sample 4095 exceeds 2047"),
            "{err}"
        );
        assert!(Stretch::from_str("bits=17").is_err() && Stretch::from_str("max").is_err());
    }
}
