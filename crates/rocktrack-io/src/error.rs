use std::path::PathBuf;

use thiserror::Error;

/// Every failure of rocktrack-io. Each variant names the file (or directory) it concerns, and
/// text formats add the line and the field, so a message alone locates the problem.
#[derive(Debug, Error)]
pub enum IoError {
    /// The file could not be opened or read.
    #[error("cannot read {}: {source}", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
    /// The file has no bytes at all.
    #[error("{} is empty (0 bytes)", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// The image data is truncated or corrupt.
    #[error("cannot decode {}: {reason}", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// What the decoder reported.
        reason: String,
    },
    /// The file is not in a format (or pixel layout) this crate reads.
    #[error("unsupported image {}: {what}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is unsupported (format or colour type).
        what: String,
    },
    /// The image header announces more pixels than the configured limit (a decompression-bomb
    /// guard, checked before any pixel is decoded).
    #[error(
        "{} is {width} x {height} = {} pixels, over the limit of {limit} pixels",
        path.display(),
        (*width as u64) * (*height as u64)
    )]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// Width from the header.
        width: u32,
        /// Height from the header.
        height: u32,
        /// The configured limit in pixels.
        limit: u64,
    },
    /// A frame of a sequence differs in size from the first frame.
    #[error(
        "{} is {} x {} (width x height) but the sequence's first frame is {} x {}",
        path.display(), found.1, found.0, expected.1, expected.0
    )]
    SizeMismatch {
        /// The first frame whose size differs.
        path: PathBuf,
        /// `(height, width)` of the first frame.
        expected: (usize, usize),
        /// `(height, width)` of this frame.
        found: (usize, usize),
    },
    /// A sequence mixes grey and colour frames ([`crate::check_colour_kinds`]).
    #[error(
        "{} is a {found} image but the sequence's first frame {} is {expected}: a sequence must be all grey or all colour (convert the frames)",
        path.display(), first.display()
    )]
    MixedColour {
        /// The first frame (in order) of the other kind.
        path: PathBuf,
        /// `grey` or `colour`: this frame's kind.
        found: &'static str,
        /// The sequence's first frame.
        first: PathBuf,
        /// `grey` or `colour`: the first frame's kind.
        expected: &'static str,
    },
    /// A directory holds no image file.
    #[error("no image files (png, jpg, jpeg, pgm, ppm, pnm, tif, tiff) in {}", dir.display())]
    NoImages {
        /// The directory.
        dir: PathBuf,
    },
    /// A text or JSON label file is malformed.
    #[error("{}: {field}: {message}", location(path, *line))]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number; 0 when the problem concerns the whole file (then the message
        /// shows no line).
        line: usize,
        /// Which column or field, e.g. `column 3 (x)` or `key "bbox"`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A label file or folder in none of the formats rocktrack reads (or not the named one).
    #[error("{}: not a label format rocktrack reads (tried {}): {reason}", path.display(), crate::labels::FORMATS_TRIED)]
    UnknownFormat {
        /// The file or folder.
        path: PathBuf,
        /// Why it was not recognised.
        reason: String,
    },
    /// Data handed to a writer cannot be encoded (e.g. an empty image).
    #[error("cannot encode {}: {reason}", path.display())]
    Encode {
        /// The intended output file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Writing or renaming the output failed; no partial output is left at `path`.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The intended output file.
        path: PathBuf,
        /// The operating-system error.
        source: std::io::Error,
    },
}

impl IoError {
    /// The file or directory the error is about.
    pub fn path(&self) -> &std::path::Path {
        match self {
            IoError::Open { path, .. }
            | IoError::Empty { path }
            | IoError::Decode { path, .. }
            | IoError::Unsupported { path, .. }
            | IoError::TooLarge { path, .. }
            | IoError::SizeMismatch { path, .. }
            | IoError::MixedColour { path, .. }
            | IoError::Parse { path, .. }
            | IoError::UnknownFormat { path, .. }
            | IoError::Encode { path, .. }
            | IoError::Write { path, .. } => path,
            IoError::NoImages { dir } => dir,
        }
    }

    pub(crate) fn parse(
        path: &std::path::Path,
        line: usize,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        IoError::Parse {
            path: path.to_path_buf(),
            line,
            field: cut(field.into()),
            message: cut(message.into()),
        }
    }
}

/// The most characters of a field or message echoed into an error: a 5 MB malformed field
/// must not become a 5 MB message.
const MAX_ECHO: usize = 200;

/// `text` cut to [`MAX_ECHO`] characters, noting the original length.
fn cut(text: String) -> String {
    if text.chars().count() <= MAX_ECHO {
        return text;
    }
    let head: String = text.chars().take(MAX_ECHO).collect();
    format!("{head}… (cut, {} bytes in all)", text.len())
}

/// `path:line`, or just `path` for line 0.
fn location(path: &std::path::Path, line: usize) -> String {
    if line == 0 {
        path.display().to_string()
    } else {
        format!("{}:{line}", path.display())
    }
}
