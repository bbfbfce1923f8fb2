//! Frame sequences: a directory of frames in natural order, or a MOTChallenge sequence folder
//! (`seqinfo.ini`, `img1/000001.jpg …`, `gt/gt.txt`), decoded in parallel with rayon.

use std::cmp::Ordering;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use rocktrack_core::{Frame, FrameLabels};

use crate::IoError;
use crate::atomic::write_atomic;
use crate::codec::{BitDepth, FrameRef, ReadOptions, encode_frame, read_frame};
use crate::mot::{read_mot, write_mot_gt};

/// File extensions (lower case, without the dot) that [`list_frames`] treats as images.
pub const IMAGE_EXTENSIONS: [&str; 8] = ["png", "jpg", "jpeg", "pgm", "ppm", "pnm", "tif", "tiff"];

/// The `[Sequence]` section of a MOTChallenge `seqinfo.ini`.
#[derive(Debug, Clone, PartialEq)]
pub struct SeqInfo {
    /// `name`: the sequence name.
    pub name: String,
    /// `imDir`: the image folder relative to the sequence folder (default `img1`).
    pub im_dir: String,
    /// `frameRate`: frames per second.
    pub frame_rate: f64,
    /// `seqLength`: number of frames.
    pub seq_length: usize,
    /// `imWidth`: frame width in pixels.
    pub im_width: usize,
    /// `imHeight`: frame height in pixels.
    pub im_height: usize,
    /// `imExt`: the image file extension with its dot, e.g. `.png`.
    pub im_ext: String,
}

impl SeqInfo {
    /// A description of `seq_length` PNG frames of `(height, width)` in `img1/`.
    pub fn new(name: &str, frame_rate: f64, seq_length: usize, dim: (usize, usize)) -> Self {
        Self {
            name: name.to_owned(),
            im_dir: "img1".to_owned(),
            frame_rate,
            seq_length,
            im_width: dim.1,
            im_height: dim.0,
            im_ext: ".png".to_owned(),
        }
    }
}

/// An opened sequence: frame paths in order, plus the MOTChallenge metadata and ground truth
/// when the folder has them. Pixels are decoded on demand ([`Sequence::read_frames`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// The folder that was opened.
    pub root: PathBuf,
    /// `seqinfo.ini`, for a MOTChallenge folder that has one.
    pub info: Option<SeqInfo>,
    /// Frame files in natural order; frame number `k` (1-based) is `frame_paths[k - 1]`.
    pub frame_paths: Vec<PathBuf>,
    /// `gt/gt.txt`, when present.
    pub gt: Option<Vec<FrameLabels>>,
}

impl Sequence {
    /// Opens `dir`: a MOTChallenge folder if it holds `seqinfo.ini` or an `img1/` folder
    /// (frames from `imDir`, ground truth from `gt/gt.txt` when present), otherwise a plain
    /// directory of frames.
    ///
    /// # Errors
    /// Errors of [`list_frames`], [`read_seqinfo`] and [`read_mot`]; [`IoError::Parse`] naming
    /// `seqinfo.ini` when its `seqLength` differs from the number of frame files;
    /// [`IoError::Open`] when `dir` holds a `.rocktrack-tmp-*` entry.
    pub fn open(dir: &Path) -> Result<Self, IoError> {
        if let Some(tmp) = crate::outdir::holds_tmp_entry(dir) {
            return Err(IoError::Open {
                path: dir.to_path_buf(),
                source: std::io::Error::other(format!(
                    "holds {}, left by an interrupted rocktrack run: the folder may be \
                     incomplete; regenerate it or remove that entry",
                    tmp.file_name().unwrap_or_default().to_string_lossy()
                )),
            });
        }
        let ini = dir.join("seqinfo.ini");
        let info = if ini.is_file() {
            Some(read_seqinfo(&ini)?)
        } else {
            None
        };
        let im_dir = info.as_ref().map_or("img1", |i| i.im_dir.as_str());
        let img_dir = dir.join(im_dir);
        let is_mot = info.is_some() || img_dir.is_dir();
        let frame_paths = list_frames(if is_mot { &img_dir } else { dir })?;
        if let Some(i) = &info
            && i.seq_length != frame_paths.len()
        {
            return Err(IoError::parse(
                &ini,
                0,
                "seqLength",
                format!(
                    "says {} frames but {} holds {}",
                    i.seq_length,
                    img_dir.display(),
                    frame_paths.len()
                ),
            ));
        }
        let gt_path = dir.join("gt").join("gt.txt");
        let gt = if is_mot && gt_path.is_file() {
            Some(read_mot(&gt_path)?)
        } else {
            None
        };
        Ok(Self {
            root: dir.to_path_buf(),
            info,
            frame_paths,
            gt,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.frame_paths.len()
    }

    /// `true` when there are no frames (never for an opened sequence).
    pub fn is_empty(&self) -> bool {
        self.frame_paths.is_empty()
    }

    /// The sequence name: `seqinfo.ini`'s `name`, else the folder name.
    pub fn name(&self) -> String {
        match &self.info {
            Some(i) => i.name.clone(),
            None => self
                .root
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        }
    }

    /// Decodes every frame, in parallel, in order. See [`read_sequence`].
    ///
    /// # Errors
    /// As [`read_sequence`].
    pub fn read_frames(&self, opts: &ReadOptions) -> Result<Vec<Frame>, IoError> {
        read_sequence(&self.frame_paths, opts)
    }
}

/// The image files of `dir` (by extension, see [`IMAGE_EXTENSIONS`], case-insensitive) in
/// natural order of their file names ([`natural_cmp`]: `frame2.png` before `frame10.png`).
/// Hidden files (names starting with `.`) are skipped.
///
/// # Errors
/// [`IoError::Open`] when `dir` cannot be listed or holds a `.rocktrack-tmp-*` entry (the
/// leftover of an interrupted writer: the folder may be incomplete), [`IoError::NoImages`]
/// when it holds no image.
pub fn list_frames(dir: &Path) -> Result<Vec<PathBuf>, IoError> {
    let open_err = |source| IoError::Open {
        path: dir.to_path_buf(),
        source,
    };
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(open_err)? {
        let path = entry.map_err(open_err)?.path();
        let file_name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if file_name.starts_with(crate::outdir::TMP_PREFIX) {
            return Err(open_err(std::io::Error::other(format!(
                "holds {file_name}, left by an interrupted rocktrack run: the folder may be \
                 incomplete; regenerate it or remove that entry"
            ))));
        }
        if file_name.starts_with('.') {
            // Hidden files (editor backups, macOS `._*` resource forks) are never frames.
            continue;
        }
        let is_image = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()));
        if is_image && path.is_file() {
            files.push((file_name, path));
        }
    }
    if files.is_empty() {
        return Err(IoError::NoImages {
            dir: dir.to_path_buf(),
        });
    }
    files.sort_by(|a, b| natural_cmp(&a.0, &b.0));
    Ok(files.into_iter().map(|(_, p)| p).collect())
}

/// Decodes `paths` in parallel (rayon over frames) and returns the frames in the given order.
/// The result does not depend on the thread count: when several files fail, the error of the
/// first one in order is returned.
///
/// # Errors
/// The first frame's decoding error ([`read_frame`]), [`IoError::SizeMismatch`] naming the
/// first frame whose size differs from the first frame's, or [`IoError::MixedColour`] naming
/// the first frame that is grey in a colour sequence or colour in a grey one.
pub fn read_sequence(paths: &[PathBuf], opts: &ReadOptions) -> Result<Vec<Frame>, IoError> {
    let decoded: Vec<Result<Frame, IoError>> =
        paths.par_iter().map(|p| read_frame(p, opts)).collect();
    let frames = decoded.into_iter().collect::<Result<Vec<_>, _>>()?;
    if let Some(first) = frames.first() {
        let expected = first.dim();
        if let Some((idx, f)) = frames.iter().enumerate().find(|(_, f)| f.dim() != expected) {
            return Err(IoError::SizeMismatch {
                path: paths[idx].clone(),
                expected,
                found: f.dim(),
            });
        }
        let grey = |f: &Frame| matches!(f, Frame::Grey(_));
        let kind = |g: bool| if g { "grey" } else { "colour" };
        if let Some((idx, f)) = frames
            .iter()
            .enumerate()
            .find(|(_, f)| grey(f) != grey(first))
        {
            return Err(IoError::MixedColour {
                path: paths[idx].clone(),
                found: kind(grey(f)),
                first: paths[0].clone(),
                expected: kind(grey(first)),
            });
        }
    }
    Ok(frames)
}

/// Refuses a sequence that mixes grey and colour frames, naming the first frame (in order)
/// whose kind differs from the first frame's. Only the image headers are read. A grey and a
/// colour frame go through different detector paths (the saliency detector has a colour
/// channel only for colour frames), so a mixed sequence would be scored inconsistently; it is
/// almost always a data-preparation mistake. Files whose header cannot be read are left to
/// the decoder, which reports them when their turn comes.
///
/// # Errors
/// [`IoError::MixedColour`] for the first frame of the other kind.
pub fn check_colour_kinds(paths: &[PathBuf]) -> Result<(), IoError> {
    let kinds: Vec<Option<bool>> = paths.par_iter().map(|p| header_is_grey(p)).collect();
    let mut first: Option<(usize, bool)> = None;
    for (idx, kind) in kinds.iter().enumerate() {
        let Some(grey) = *kind else { continue };
        match first {
            None => first = Some((idx, grey)),
            Some((f, g)) if g != grey => {
                let name = |grey: bool| if grey { "grey" } else { "colour" };
                return Err(IoError::MixedColour {
                    path: paths[idx].clone(),
                    found: name(grey),
                    first: paths[f].clone(),
                    expected: name(g),
                });
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// Whether the image's header announces a grey (or grey+alpha) image; `None` if unreadable.
fn header_is_grey(path: &Path) -> Option<bool> {
    use image::ImageDecoder as _;
    let decoder = image::ImageReader::open(path)
        .ok()?
        .with_guessed_format()
        .ok()?
        .into_decoder()
        .ok()?;
    Some(matches!(
        decoder.color_type(),
        image::ColorType::L8
            | image::ColorType::L16
            | image::ColorType::La8
            | image::ColorType::La16
    ))
}

/// Natural order of file names: runs of ASCII digits compare by numeric value (`2 < 10`), other
/// characters compare as characters. Ties (`7` vs `007`) are broken by plain string order, so
/// the order is total and deterministic.
pub fn natural_cmp(a: &str, b: &str) -> Ordering {
    let (ab, bb) = (a.as_bytes(), b.as_bytes());
    let (mut i, mut j) = (0, 0);
    while i < ab.len() && j < bb.len() {
        if ab[i].is_ascii_digit() && bb[j].is_ascii_digit() {
            let si = i;
            while i < ab.len() && ab[i].is_ascii_digit() {
                i += 1;
            }
            let sj = j;
            while j < bb.len() && bb[j].is_ascii_digit() {
                j += 1;
            }
            let da = trim_zeros(&ab[si..i]);
            let db = trim_zeros(&bb[sj..j]);
            let ord = da.len().cmp(&db.len()).then_with(|| da.cmp(db));
            if ord != Ordering::Equal {
                return ord;
            }
        } else {
            // Compare whole UTF-8 characters; byte order equals code-point order in UTF-8.
            let ca = char_at(a, i);
            let cb = char_at(b, j);
            if ca != cb {
                return ca.cmp(&cb);
            }
            i += ca.len_utf8();
            j += cb.len_utf8();
        }
    }
    (ab.len() - i).cmp(&(bb.len() - j)).then_with(|| a.cmp(b))
}

/// Reads a MOTChallenge `seqinfo.ini`.
///
/// # Errors
/// [`IoError::Open`] when unreadable, and the errors of [`parse_seqinfo`].
pub fn read_seqinfo(path: &Path) -> Result<SeqInfo, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    parse_seqinfo(&text, path)
}

/// Parses `seqinfo.ini` text; `source` names the file in errors. Keys of the `[Sequence]`
/// section are matched exactly (`name`, `imDir`, `frameRate`, `seqLength`, `imWidth`,
/// `imHeight`, `imExt`); other keys and sections are ignored; `;` and `#` start comments.
/// `imDir` defaults to `img1`.
///
/// # Errors
/// [`IoError::Parse`] for a line that is neither a section, a comment nor `key=value`, a
/// malformed number (with its line), or a missing key (line 0).
pub fn parse_seqinfo(text: &str, source: &Path) -> Result<SeqInfo, IoError> {
    let mut name = None;
    let mut im_dir = None;
    let mut frame_rate = None;
    let mut seq_length = None;
    let mut im_width = None;
    let mut im_height = None;
    let mut im_ext = None;
    let mut in_sequence = false;
    for (idx, raw) in text.lines().enumerate() {
        let line_no = idx + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with(';') || line.starts_with('#') {
            continue;
        }
        if line.starts_with('[') && line.ends_with(']') {
            in_sequence = line[1..line.len() - 1]
                .trim()
                .eq_ignore_ascii_case("sequence");
            continue;
        }
        let Some((key, value)) = line.split_once('=') else {
            return Err(IoError::parse(
                source,
                line_no,
                "line",
                format!("expected key=value or [section], found {line:?}"),
            ));
        };
        if !in_sequence {
            continue;
        }
        let (key, value) = (key.trim(), value.trim());
        let count = |v: &str| {
            v.parse::<usize>().map_err(|_| {
                IoError::parse(
                    source,
                    line_no,
                    format!("key {key}"),
                    format!("expected a non-negative integer, found {v:?}"),
                )
            })
        };
        match key {
            "name" => name = Some(value.to_owned()),
            "imDir" => im_dir = Some(value.to_owned()),
            "imExt" => im_ext = Some(value.to_owned()),
            "seqLength" => seq_length = Some(count(value)?),
            "imWidth" => im_width = Some(count(value)?),
            "imHeight" => im_height = Some(count(value)?),
            "frameRate" => {
                let rate = value
                    .parse::<f64>()
                    .ok()
                    .filter(|r| r.is_finite() && *r > 0.0);
                frame_rate = Some(rate.ok_or_else(|| {
                    IoError::parse(
                        source,
                        line_no,
                        "key frameRate",
                        format!("expected a positive number, found {value:?}"),
                    )
                })?);
            }
            _ => {}
        }
    }
    let missing = |key: &str| {
        IoError::parse(
            source,
            0,
            format!("key {key}"),
            "missing from the [Sequence] section",
        )
    };
    Ok(SeqInfo {
        name: name.ok_or_else(|| missing("name"))?,
        im_dir: im_dir.unwrap_or_else(|| "img1".to_owned()),
        frame_rate: frame_rate.ok_or_else(|| missing("frameRate"))?,
        seq_length: seq_length.ok_or_else(|| missing("seqLength"))?,
        im_width: im_width.ok_or_else(|| missing("imWidth"))?,
        im_height: im_height.ok_or_else(|| missing("imHeight"))?,
        im_ext: im_ext.ok_or_else(|| missing("imExt"))?,
    })
}

/// The `seqinfo.ini` text of `info` (keys in MOTChallenge order, frame rate shortest form).
pub fn seqinfo_to_string(info: &SeqInfo) -> String {
    let mut s = String::from("[Sequence]\n");
    // Invariant: writing to a String cannot fail.
    write!(
        s,
        "name={}\nimDir={}\nframeRate={}\nseqLength={}\nimWidth={}\nimHeight={}\nimExt={}\n",
        info.name,
        info.im_dir,
        info.frame_rate,
        info.seq_length,
        info.im_width,
        info.im_height,
        info.im_ext
    )
    .expect("writing to a String cannot fail");
    s
}

/// Writes `seqinfo.ini`, atomically.
///
/// # Errors
/// [`IoError::Write`] when the file cannot be written.
pub fn write_seqinfo(path: &Path, info: &SeqInfo) -> Result<(), IoError> {
    write_atomic(path, seqinfo_to_string(info).as_bytes())
}

/// Writes a MOTChallenge sequence folder frame by frame: `img1/000001.png …`, then
/// `gt/gt.txt` and `seqinfo.ini` on [`MotSequenceWriter::finish`]. Each file is written
/// atomically, and `seqinfo.ini` comes last, so a folder with one is complete.
#[derive(Debug)]
pub struct MotSequenceWriter {
    dir: PathBuf,
    info: SeqInfo,
    depth: BitDepth,
    n_written: usize,
    dim: Option<(usize, usize)>,
}

impl MotSequenceWriter {
    /// Creates `dir` and `dir/<im_dir>`. Frames are written with `name`, `im_dir`, `im_ext`
    /// and `frame_rate` from `info` (its `seq_length`, `im_width`, `im_height` are replaced by
    /// what is written) at `depth` (must be [`BitDepth::Eight`] for `.jpg`).
    ///
    /// # Errors
    /// [`IoError::Write`] when a folder cannot be created.
    pub fn create(dir: &Path, info: &SeqInfo, depth: BitDepth) -> Result<Self, IoError> {
        let img_dir = dir.join(&info.im_dir);
        std::fs::create_dir_all(&img_dir).map_err(|source| IoError::Write {
            path: img_dir.clone(),
            source,
        })?;
        Ok(Self {
            dir: dir.to_path_buf(),
            info: info.clone(),
            depth,
            n_written: 0,
            dim: None,
        })
    }

    /// Writes the next frame (a [`Frame`], [`rocktrack_core::RgbFrame`] or plane) as
    /// `<im_dir>/NNNNNN<im_ext>` and returns its path.
    ///
    /// # Errors
    /// [`IoError::SizeMismatch`] when its size differs from the first frame's; the errors of
    /// [`crate::write_frame`].
    pub fn push<'a>(&mut self, frame: impl Into<FrameRef<'a>>) -> Result<PathBuf, IoError> {
        let frame = frame.into();
        let path = self.dir.join(&self.info.im_dir).join(format!(
            "{:06}{}",
            self.n_written + 1,
            self.info.im_ext
        ));
        let dim = *self.dim.get_or_insert(frame.dim());
        if frame.dim() != dim {
            return Err(IoError::SizeMismatch {
                path,
                expected: dim,
                found: frame.dim(),
            });
        }
        let bytes = encode_frame(frame, &path, self.depth)?;
        write_atomic(&path, &bytes)?;
        self.n_written += 1;
        Ok(path)
    }

    /// Writes `gt/gt.txt` (when `gt` is `Some`; MOT17 ground-truth columns, see
    /// [`crate::write_mot_gt`]) and `seqinfo.ini`, and returns the final
    /// [`SeqInfo`].
    ///
    /// # Errors
    /// [`IoError::Encode`] naming `seqinfo.ini` when no frame was written; [`IoError::Write`].
    pub fn finish(self, gt: Option<&[FrameLabels]>) -> Result<SeqInfo, IoError> {
        let ini = self.dir.join("seqinfo.ini");
        let Some((h, w)) = self.dim else {
            return Err(IoError::Encode {
                path: ini,
                reason: "a sequence needs at least one frame".into(),
            });
        };
        if let Some(gt) = gt {
            let gt_dir = self.dir.join("gt");
            std::fs::create_dir_all(&gt_dir).map_err(|source| IoError::Write {
                path: gt_dir.clone(),
                source,
            })?;
            write_mot_gt(&gt_dir.join("gt.txt"), gt)?;
        }
        let info = SeqInfo {
            seq_length: self.n_written,
            im_width: w,
            im_height: h,
            ..self.info
        };
        write_seqinfo(&ini, &info)?;
        Ok(info)
    }
}

/// Writes a whole MOTChallenge sequence folder (see [`MotSequenceWriter`]) with 8-bit frames
/// and returns the written [`SeqInfo`] (`seq_length` and size taken from `frames`).
///
/// # Errors
/// As [`MotSequenceWriter::push`] and [`MotSequenceWriter::finish`].
pub fn write_mot_sequence<'a, F>(
    dir: &Path,
    info: &SeqInfo,
    frames: impl IntoIterator<Item = F>,
    gt: &[FrameLabels],
) -> Result<SeqInfo, IoError>
where
    F: Into<FrameRef<'a>>,
{
    let mut w = MotSequenceWriter::create(dir, info, BitDepth::Eight)?;
    for f in frames {
        w.push(f)?;
    }
    w.finish(Some(gt))
}

fn trim_zeros(d: &[u8]) -> &[u8] {
    let n = d.iter().take_while(|&&c| c == b'0').count();
    &d[n..]
}

fn char_at(s: &str, byte_idx: usize) -> char {
    // Invariant: callers only pass indices at character boundaries (they advance by whole
    // characters or by ASCII digits), and below `s.len()`.
    s[byte_idx..]
        .chars()
        .next()
        .expect("index inside the string")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn natural_order() {
        let mut names = vec![
            "frame10.png",
            "frame2.png",
            "frame1.png",
            "frame02.png",
            "a.png",
            "frame1b.png",
            "Frame3.png",
            "frame100.png",
        ];
        names.sort_by(|a, b| natural_cmp(a, b));
        assert_eq!(
            names,
            [
                "Frame3.png",
                "a.png",
                "frame1.png",
                "frame1b.png",
                "frame02.png",
                "frame2.png",
                "frame10.png",
                "frame100.png"
            ]
        );
        assert_eq!(natural_cmp("x7", "x007"), "x7".cmp("x007"));
        assert_eq!(natural_cmp("é2", "é10"), Ordering::Less);
        assert_eq!(natural_cmp("abc", "abc"), Ordering::Equal);
        assert_eq!(natural_cmp("ab", "abc"), Ordering::Less);
    }

    #[test]
    fn seqinfo_round_trip_and_errors() {
        let text = "[Sequence]\nname=MOT16-02\nimDir=img1\nframeRate=30\nseqLength=600\nimWidth=1920\nimHeight=1080\nimExt=.jpg\n";
        let info = parse_seqinfo(text, Path::new("seqinfo.ini")).unwrap();
        assert_eq!(info.name, "MOT16-02");
        assert_eq!(
            (info.seq_length, info.im_width, info.im_height),
            (600, 1920, 1080)
        );
        assert_eq!(info.frame_rate, 30.0);
        assert_eq!(seqinfo_to_string(&info), text);

        let err =
            parse_seqinfo("[Sequence]\nname=a\nseqLength=ten\n", Path::new("s.ini")).unwrap_err();
        assert!(
            err.to_string().starts_with("s.ini:3: key seqLength"),
            "{err}"
        );
        let err = parse_seqinfo("[Sequence]\nname=a\n", Path::new("s.ini")).unwrap_err();
        assert!(err.to_string().contains("key frameRate"), "{err}");
        let err = parse_seqinfo("[Sequence]\ngarbage\n", Path::new("s.ini")).unwrap_err();
        assert!(matches!(err, IoError::Parse { line: 2, .. }), "{err:?}");
    }
}
