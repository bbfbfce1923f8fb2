//! rocktrack-io: the only rocktrack crate that touches files and the `image` crate.
//!
//! It decodes PNG, JPEG, PGM/PPM and TIFF images into the planar `f32` frames of
//! [`rocktrack_core`] (values in `[0, 255]`), encodes planes, masks and colour frames, reads
//! frame sequences and MOTChallenge sequence folders, and reads and writes label files
//! (MOTChallenge text, COCO JSON boxes, YOLO box/polygon files, label masks). Every error is a
//! typed [`IoError`] that names the file (and line/field for text formats); every writer writes
//! a temporary file next to the destination and renames it, so a failure never leaves a
//! half-written output; [`OutputDir`] does the same for whole folders (sibling temporary
//! folder, rename, lock file against a concurrent writer). It deliberately does no image processing: no resizing, no colour
//! conversion beyond dropping alpha, no connected components (turning masks into boxes is the
//! shape/segment crates' job).
//!
//! # Map
//!
//! | area | functions |
//! | --- | --- |
//! | images | [`read_frame`], [`decode_frame`], [`read_image_dim`], [`write_frame`], [`encode_frame`], [`write_png_plane`], [`write_png_mask`], [`write_png_rgb`], [`write_jpeg_rgb`], [`encode_png_rgb`] |
//! | masks | [`read_binary_mask`], [`read_label_mask`] |
//! | sequences | [`list_frames`], [`read_sequence`], [`Sequence::open`], [`read_seqinfo`], [`write_seqinfo`], [`MotSequenceWriter`], [`write_mot_sequence`], [`natural_cmp`] |
//! | labels | [`read_mot`], [`write_mot`], [`read_coco`], [`write_coco`], [`parse_coco_results`], [`coco_results_to_string`], [`read_yolo`], [`write_yolo`], [`read_yolo_dataset`] |
//! | any label format | [`read_labels`] (named or recognised by content: [`detect_label_format`]), [`align_labels`] (ground truth and predictions on the same frames), [`LabelSet::on_frames`] |
//! | archives | [`discover`], [`read_image_list`], [`manifest_to_string`], [`parse_manifest`], [`verify`], [`assign_shards`] |
//! | files | [`write_atomic`], [`OutputDir`] (atomic folders with a lock), [`holds_tmp_entry`] |
//!
//! # Value scaling
//!
//! Decoded samples land in `[0, 255]`: 8-bit samples as they are, 16-bit samples divided by
//! 257 (`65535 → 255`), 32-bit float RGB and RGBA TIFF samples times 255 (a grey 32-bit float
//! TIFF is not decoded: [`IoError::Unsupported`], naming the file). Grey+alpha decodes to
//! [`Frame::Grey`](rocktrack_core::Frame::Grey), RGBA to
//! [`Frame::Rgb`](rocktrack_core::Frame::Rgb) (alpha dropped). Encoding clamps to `[0, 255]`
//! (NaN → 0) and writes `round(v)` (8-bit) or `round(257·v)` (16-bit), so every decoded 8- or
//! 16-bit image re-encodes to the same samples. The decoder checks the header's pixel count
//! against [`ReadOptions::max_pixels`] (default [`DEFAULT_MAX_PIXELS`]) before decoding.
//!
//! # Example
//!
//! ```
//! use rocktrack_core::{BBox, Frame, FrameLabels, FrameNumber, LabelledBox, Plane, TrackId};
//! use rocktrack_io::{BitDepth, IoError, ReadOptions, mot_to_string, parse_mot, read_frame, write_frame};
//! use std::path::Path;
//!
//! // MOTChallenge text: frame,id,x,y,w,h,conf,x3d,y3d,z3d.
//! let text = "1,1,399,182,121,229,1,-1,-1,-1\n1,2,282,201,92,184,1,-1,-1,-1\n";
//! let frames = parse_mot(text, Path::new("gt.txt")).unwrap();
//! assert_eq!(frames[0].frame, FrameNumber::new(1).unwrap());
//! assert_eq!(frames[0].boxes[1].id, TrackId(2));
//! assert_eq!(frames[0].boxes[0].bbox, BBox::new(399.0, 182.0, 121.0, 229.0).unwrap());
//! assert_eq!(mot_to_string(&frames), text);
//!
//! let err = parse_mot("1,1,0,0,-5,3\n", Path::new("bad.txt")).unwrap_err();
//! assert_eq!(err.to_string(), "bad.txt:1: column 5 (w): width and height must be non-negative, found \"-5\"");
//!
//! // Images: a 16-bit PNG round trip; values live in [0, 255].
//! let dir = tempfile::tempdir().unwrap();
//! let path = dir.path().join("ramp.png");
//! let plane = Plane::from_shape_fn((2, 3), |(y, x)| (y * 3 + x) as f32 * 50.0);
//! write_frame(&path, &plane, BitDepth::Sixteen).unwrap();
//! assert_eq!(read_frame(&path, &ReadOptions::default()).unwrap(), Frame::Grey(plane));
//!
//! // A pixel limit is checked from the header, before decoding.
//! let err = read_frame(&path, &ReadOptions { max_pixels: 5 }).unwrap_err();
//! assert!(matches!(err, IoError::TooLarge { width: 3, height: 2, .. }));
//! ```

mod atomic;
mod coco;
mod codec;
mod error;
mod label_rows;
mod labels;
mod manifest;
mod mot;
mod outdir;
mod png_direct;
mod sequence;
mod yolo;

pub use atomic::write_atomic;
pub use coco::{
    CategoryFilter, CocoBox, CocoCategory, CocoDataset, CocoImage, CocoResult,
    coco_results_to_string, coco_to_string, parse_coco, parse_coco_results, read_coco, write_coco,
};
pub use codec::{
    BitDepth, DEFAULT_MAX_PIXELS, FrameRef, ReadOptions, Stretch, StretchedFrame, decode_frame,
    encode_frame, encode_png_rgb, read_binary_mask, read_frame, read_frame_stretched,
    read_image_dim, read_label_mask, write_frame, write_jpeg_rgb, write_png_mask, write_png_plane,
    write_png_rgb,
};
pub use error::IoError;
pub use labels::{
    FORMATS_TRIED, LabelFormat, LabelSet, LabelSource, LabelledImage, NameIndex, align_labels,
    detect_label_format, named_source, parse_labels, read_labels, read_source,
};
pub use manifest::{
    DoneRecord, ManifestEntry, SequenceKind, SequenceOutput, assign_shards, check_output_names,
    discover, entry_lines, fnv1a, manifest_to_string, options_digest, output_stem, parse_manifest,
    read_image_list, run_options, verify,
};
pub use mot::{
    UNTRACKED_IDS_FROM, is_untracked, mot_gt_to_string, mot_to_string, parse_mot, read_mot,
    write_mot, write_mot_gt,
};
pub use outdir::{OutputDir, TMP_PREFIX, holds_tmp_entry};
pub use sequence::{
    IMAGE_EXTENSIONS, MotSequenceWriter, SeqInfo, Sequence, check_colour_kinds, list_frames,
    natural_cmp, parse_seqinfo, read_seqinfo, read_sequence, seqinfo_to_string, write_mot_sequence,
    write_seqinfo,
};
pub use yolo::{
    YoloBox, YoloImage, YoloShape, parse_yolo, read_yolo, read_yolo_dataset, write_yolo,
    yolo_to_string,
};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
