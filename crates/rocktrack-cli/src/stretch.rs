//! `--stretch`: decoding frames of more than 8 bits per sample, and the warning for frames
//! that use under 1/16 of their range (12-bit data in a 16-bit PNG decodes to 0–16 of 255 and
//! the shape detector then finds nothing).

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rocktrack_core::Frame;
use rocktrack_io::{ReadOptions, Stretch, StretchedFrame};
use rocktrack_pipeline::{FrameSource, PipelineError};

use crate::Failure;

/// Parses `--stretch` (default `auto`).
pub(crate) fn parse(text: Option<&str>) -> Result<Stretch, Failure> {
    match text {
        None => Ok(Stretch::Auto),
        Some(t) => t
            .parse()
            .map_err(|e: String| Failure::input(format!("--stretch {e}"))),
    }
}

/// The first low-range frame: its index, file, brightest sample and container bits.
type FirstLow = (usize, PathBuf, u32, u8);

/// Frames that used little of their range: how many, and the first (in frame order).
#[derive(Debug, Default)]
pub(crate) struct LowRange {
    seen: Mutex<(usize, Option<FirstLow>)>,
}

impl LowRange {
    /// Notes frame `idx` (at `path`) if it uses little of its range under `Auto`.
    pub fn note(&self, idx: usize, path: &Path, f: &StretchedFrame, stretch: Stretch) {
        if stretch != Stretch::Auto || !f.uses_little_range() {
            return;
        }
        // A poisoned lock only loses the note.
        if let Ok(mut seen) = self.seen.lock() {
            seen.0 += 1;
            if seen.1.as_ref().is_none_or(|(i, ..)| idx < *i) {
                seen.1 = Some((idx, path.to_path_buf(), f.max_sample, f.container_bits));
            }
        }
    }

    /// The warning line, if any frame used little of its range (`of` frames in all).
    pub fn warning(&self, of: usize) -> Option<String> {
        let seen = self.seen.lock().ok()?;
        let (n, Some((_, path, max, bits))) = &*seen else {
            return None;
        };
        let top = (1u64 << bits) - 1;
        Some(format!(
            "rocktrack: warning: {n} of {of} frames use less than 1/16 of their {bits}-bit range \
             (first: {}, brightest sample {max} of {top}); for N-bit data in {bits}-bit files \
             use --stretch bits=N (e.g. bits=12), or --stretch none to silence this",
            path.display()
        ))
    }
}

/// Frame files decoded under a [`Stretch`]: the pipeline's `FileFrames` plus the stretch and
/// the low-range note.
pub(crate) struct StretchedFiles {
    pub paths: Vec<PathBuf>,
    pub options: ReadOptions,
    pub stretch: Stretch,
    pub low: LowRange,
}

impl StretchedFiles {
    /// Frame `idx`, noting a low range.
    pub fn read(&self, idx: usize) -> Result<Frame, rocktrack_io::IoError> {
        let f = rocktrack_io::read_frame_stretched(&self.paths[idx], &self.options, self.stretch)?;
        self.low.note(idx, &self.paths[idx], &f, self.stretch);
        Ok(f.frame)
    }
}

impl FrameSource for StretchedFiles {
    fn len(&self) -> usize {
        self.paths.len()
    }

    fn frame(&self, idx: usize) -> Result<Frame, PipelineError> {
        Ok(self.read(idx)?)
    }

    fn name(&self, idx: usize) -> PathBuf {
        self.paths[idx].clone()
    }
}
