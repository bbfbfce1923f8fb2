//! rocktrack-io: the only rocktrack crate that touches files and the `image` crate.
//!
//! It decodes PNG, JPEG, PGM/PPM and TIFF images into the planar `f32` frames of
//! [`rocktrack_core`] (values in `[0, 255]`), encodes planes, masks and colour frames, reads
//! frame sequences and MOTChallenge sequence folders, and reads and writes label files
//! (MOTChallenge text, COCO JSON boxes, YOLO box/polygon files, label masks). Every error is a
//! typed [`IoError`] that names the file (and line/field for text formats); every writer writes
//! a temporary file next to the destination and renames it, so a failure never leaves a
//! half-written output. It deliberately does no image processing: no resizing, no colour
//! conversion beyond dropping alpha, no connected components (turning masks into boxes is the
//! shape/segment crates' job).
//!
//! # Example
//!
//! ```
//! use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, TrackId};
//! use rocktrack_io::{mot_to_string, parse_mot};
//! use std::path::Path;
//!
//! let text = "1,1,399,182,121,229,1,-1,-1,-1\n1,2,282,201,92,184,1,-1,-1,-1\n";
//! let frames = parse_mot(text, Path::new("gt.txt")).unwrap();
//! assert_eq!(frames[0].frame, FrameNumber::new(1).unwrap());
//! assert_eq!(frames[0].boxes[1].id, TrackId(2));
//! assert_eq!(frames[0].boxes[0].bbox, BBox::new(399.0, 182.0, 121.0, 229.0).unwrap());
//! assert_eq!(mot_to_string(&frames), text);
//!
//! let err = parse_mot("1,1,0,0,-5,3\n", Path::new("bad.txt")).unwrap_err();
//! assert_eq!(err.to_string(), "bad.txt:1: column 5 (w): width and height must be non-negative, found \"-5\"");
//! ```

mod atomic;
mod coco;
mod codec;
mod error;
mod mot;
mod sequence;
mod yolo;

pub use atomic::write_atomic;
pub use coco::{
    CategoryFilter, CocoBox, CocoCategory, CocoDataset, CocoImage, coco_to_string, parse_coco,
    read_coco, write_coco,
};
pub use codec::{
    BitDepth, DEFAULT_MAX_PIXELS, FrameRef, ReadOptions, decode_frame, encode_frame,
    encode_png_rgb, read_binary_mask, read_frame, read_image_dim, read_label_mask, write_frame,
    write_jpeg_rgb, write_png_mask, write_png_plane, write_png_rgb,
};
pub use error::IoError;
pub use mot::{mot_to_string, parse_mot, read_mot, write_mot};
pub use sequence::{
    IMAGE_EXTENSIONS, MotSequenceWriter, SeqInfo, Sequence, list_frames, natural_cmp,
    parse_seqinfo, read_seqinfo, read_sequence, seqinfo_to_string, write_mot_sequence,
    write_seqinfo,
};
pub use yolo::{
    YoloBox, YoloImage, YoloShape, parse_yolo, read_yolo, read_yolo_dataset, write_yolo,
    yolo_to_string,
};
