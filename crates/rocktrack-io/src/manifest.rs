//! Archive manifests: the sequences under a folder tree, one JSON line each, and the
//! assignment of sequences to the shards of a batch run (issue 20).
//!
//! A sequence is the unit of scale-out (frames within one are tracked in order; sequences are
//! independent). [`discover`] walks a root folder in a fixed order (entries by
//! [`natural_cmp`], hidden entries skipped) and finds three kinds:
//!
//! - a **MOTChallenge folder**: a folder holding `seqinfo.ini` and `img1/` (its frames are
//!   `img1/`'s images; the folder is not searched further);
//! - a **frame folder**: a folder holding image files (see [`IMAGE_EXTENSIONS`]);
//! - an **image list**: a `*.lst` file with one image path per line, relative to the list's
//!   folder (blank lines and lines starting with `#` skipped).
//!
//! Each [`ManifestEntry`] has a stable id (the path relative to the root, `/`-separated),
//! the frame count, the first frame's size and [`ManifestEntry::hash`], a 64-bit FNV-1a hash
//! of the file list (each frame's path relative to the root and its byte length), so that a
//! changed, added or removed frame is caught before a shard runs ([`verify`]).
//!
//! [`assign_shards`] balances sequences over `n` shards by frame count (longest first onto
//! the least-loaded shard, ties by id): a function of the manifest alone, so every worker of
//! a job array computes the same assignment without talking to the others.
//!
//! [`SequenceOutput`] is how a run writes one sequence's predictions and its [`DoneRecord`]
//! into an output folder so that a killed run loses at most the sequence it was running,
//! leaves nothing partial and a re-run skips what is finished.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{IMAGE_EXTENSIONS, IoError, list_frames, natural_cmp, read_image_dim};

/// What kind of sequence an entry is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SequenceKind {
    /// A MOTChallenge folder (`seqinfo.ini`, `img1/`).
    Mot,
    /// A folder of image files.
    Frames,
    /// A `*.lst` file of image paths.
    List,
}

/// One sequence of an archive (one line of a manifest).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestEntry {
    /// The sequence's path relative to the root, `/`-separated (`.` for the root itself).
    pub id: String,
    /// The kind of sequence.
    pub kind: SequenceKind,
    /// Number of frames.
    pub frames: usize,
    /// Width of the first frame.
    pub width: usize,
    /// Height of the first frame.
    pub height: usize,
    /// FNV-1a 64 of the file list, 16 hex digits (see the module docs).
    pub hash: String,
}

/// Everything [`discover`] and [`verify`] need to know about one sequence's files.
struct Found {
    id: String,
    kind: SequenceKind,
    frames: Vec<PathBuf>,
}

/// The sequences under `root`, in discovery order (see the module docs).
///
/// # Errors
/// [`IoError::Open`] when a folder cannot be listed or holds an interrupted writer's
/// temporary entry, [`IoError::Parse`] for an image list naming a missing file,
/// [`IoError::NoImages`] when `root` holds no sequence, and the header errors of
/// [`read_image_dim`] for a first frame that is not a readable image.
pub fn discover(root: &Path) -> Result<Vec<ManifestEntry>, IoError> {
    let mut found = Vec::new();
    walk(root, root, &mut found)?;
    if found.is_empty() {
        return Err(IoError::NoImages {
            dir: root.to_path_buf(),
        });
    }
    found.iter().map(|f| entry(root, f)).collect()
}

/// Checks that `entry`'s files under `root` are still those the manifest lists (same count
/// and hash) and returns the frame paths in order.
///
/// # Errors
/// [`IoError::Parse`] (naming `manifest` and `line`) when the sequence is missing or its file
/// list changed; the listing errors of [`discover`].
pub fn verify(
    root: &Path,
    entry: &ManifestEntry,
    manifest: &Path,
    line: usize,
) -> Result<Vec<PathBuf>, IoError> {
    let path = root.join(&entry.id);
    let missing = |what: &str| {
        IoError::parse(
            manifest,
            line,
            format!("sequence {:?}", entry.id),
            format!("{what} under {}", root.display()),
        )
    };
    let frames = match entry.kind {
        SequenceKind::Mot if path.join("img1").is_dir() => list_frames(&path.join("img1"))?,
        SequenceKind::Frames if path.is_dir() => list_frames(&path)?,
        SequenceKind::List if path.is_file() => read_image_list(&path)?,
        _ => return Err(missing("not found")),
    };
    let hash = list_hash(root, &frames);
    if frames.len() != entry.frames || hash != entry.hash {
        return Err(missing(&format!(
            "file list changed since the manifest was made ({} frames, hash {hash}; the \
             manifest says {} frames, hash {}); make the manifest again",
            frames.len(),
            entry.frames,
            entry.hash
        )));
    }
    Ok(frames)
}

/// The manifest as JSON Lines (one [`ManifestEntry`] per line, `\n` after each).
pub fn manifest_to_string(entries: &[ManifestEntry]) -> String {
    let mut out = String::new();
    for e in entries {
        // Invariant: an entry is plain strings and numbers, which always serialise.
        out.push_str(&serde_json::to_string(e).expect("manifest entries serialise"));
        out.push('\n');
    }
    out
}

/// Parses a manifest written by [`manifest_to_string`] (`source` names it in errors).
///
/// # Errors
/// [`IoError::Parse`] with the line for a malformed line or a repeated id;
/// [`IoError::Empty`] for a manifest without entries.
pub fn parse_manifest(text: &str, source: &Path) -> Result<Vec<ManifestEntry>, IoError> {
    let mut entries: Vec<ManifestEntry> = Vec::new();
    let mut seen = std::collections::BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let e: ManifestEntry = serde_json::from_str(line)
            .map_err(|err| IoError::parse(source, i + 1, "entry", err.to_string()))?;
        if let Some(first) = seen.insert(e.id.clone(), i + 1) {
            return Err(IoError::parse(
                source,
                i + 1,
                "id",
                format!(
                    "sequence {:?} is listed twice (first on line {first})",
                    e.id
                ),
            ));
        }
        entries.push(e);
    }
    if entries.is_empty() {
        return Err(IoError::Empty {
            path: source.to_path_buf(),
        });
    }
    Ok(entries)
}

/// The 1-based line of each entry of a manifest's text (blank lines skipped, as
/// [`parse_manifest`] does), for messages naming an entry's line.
pub fn entry_lines(text: &str) -> Vec<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(n, _)| n + 1)
        .collect()
}

/// The shard (`0..n`) of each entry: entries by frame count, longest first (ties by id), each
/// onto the shard with the fewest frames so far (ties to the lowest index). Depends only on
/// the entries' ids and frame counts, not on their order in the manifest.
///
/// # Panics
/// If `n` is 0.
pub fn assign_shards(entries: &[ManifestEntry], n: usize) -> Vec<usize> {
    assert!(n > 0, "at least one shard");
    let mut order: Vec<usize> = (0..entries.len()).collect();
    order.sort_by(|&a, &b| {
        let (ea, eb) = (&entries[a], &entries[b]);
        eb.frames.cmp(&ea.frames).then_with(|| ea.id.cmp(&eb.id))
    });
    let mut load = vec![0usize; n];
    let mut shard = vec![0usize; entries.len()];
    for i in order {
        // Invariant: `load` has n ≥ 1 entries.
        let (s, _) = load
            .iter()
            .enumerate()
            .min_by_key(|&(k, &l)| (l, k))
            .expect("n > 0");
        shard[i] = s;
        load[s] += entries[i].frames.max(1);
    }
    shard
}

/// The name of sequence `id`'s files in an output folder, without extension: the id itself
/// (`/`-separated), or `_root` for the root (id `.`).
pub fn output_stem(id: &str) -> &str {
    if id == "." { "_root" } else { id }
}

/// Refuses a manifest two of whose sequences would write the same output files (only the
/// root, id `.`, and a sequence `_root` can: both are `_root.txt`).
///
/// # Errors
/// [`IoError::Parse`] naming `manifest` and the later entry's position (1-based).
pub fn check_output_names(entries: &[ManifestEntry], manifest: &Path) -> Result<(), IoError> {
    let mut seen = std::collections::BTreeMap::new();
    for (i, e) in entries.iter().enumerate() {
        if let Some(first) = seen.insert(output_stem(&e.id), i) {
            return Err(IoError::parse(
                manifest,
                i + 1,
                format!("sequence {:?}", e.id),
                format!(
                    "writes {}.txt, as sequence {:?} (entry {}) does; rename one of the folders",
                    output_stem(&e.id),
                    entries[first].id,
                    first + 1
                ),
            ));
        }
    }
    Ok(())
}

/// What a finished sequence's record (`<stem>.done`) says: its manifest entry's id, frame
/// count and file-list hash, and the digest of the options it was run with.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DoneRecord {
    /// The sequence id.
    pub id: String,
    /// Its frame count.
    pub frames: usize,
    /// Its file-list hash ([`ManifestEntry::hash`]).
    pub hash: String,
    /// The options digest ([`options_digest`]).
    pub options: String,
}

impl DoneRecord {
    /// The record of `entry` run with options digest `options`.
    pub fn new(entry: &ManifestEntry, options: &str) -> Self {
        Self {
            id: entry.id.clone(),
            frames: entry.frames,
            hash: entry.hash.clone(),
            options: options.to_string(),
        }
    }

    /// The record's file content: one JSON line.
    pub fn to_line(&self) -> String {
        // Invariant: plain strings and numbers always serialise.
        serde_json::to_string(self).expect("records serialise") + "\n"
    }

    /// Parses a record file's content (`None` if it is not a complete record).
    pub fn parse(text: &str) -> Option<Self> {
        let line = text.strip_suffix('\n')?;
        (!line.contains('\n'))
            .then(|| serde_json::from_str(line).ok())
            .flatten()
    }

    /// Whether this record is `entry`'s (same id, frame count and file-list hash).
    pub fn is_for(&self, entry: &ManifestEntry) -> bool {
        self.id == entry.id && self.frames == entry.frames && self.hash == entry.hash
    }
}

/// The options digest of a run: FNV-1a 64 of `canonical` (a text that holds everything but the
/// input and output that decides a sequence's result, see [`run_options`]), 16 hex digits.
pub fn options_digest(canonical: &str) -> String {
    format!("{:016x}", fnv1a(canonical))
}

/// The canonical options text of a run over an archive, which [`options_digest`] hashes: the
/// mode (`detect` or `track`), the resolved pipeline config as JSON (`serde_json` of
/// `PipelineConfig`: every key, defaults filled in), the output format (`mot`, `jsonl`,
/// `csv`) and any other option that changes results (empty when there is none). The command
/// line and the Python package build it alike, so the same run gets the same `.done`
/// records from either and one resumes the other.
pub fn run_options(mode: &str, config_json: &str, format: &str, extra: &str) -> String {
    format!("{mode}\n{config_json}\n{format}\n{extra}")
}

/// Where one sequence's output goes in an output folder, and the protocol that writes it.
///
/// Sequence `id` leaves `OUT/<stem>.txt` (its predictions) and `OUT/<stem>.done` (its
/// [`DoneRecord`]), `<stem>` from [`output_stem`]. Both are written into a scratch folder
/// `.rocktrack-tmp-<name>-<random>` beside them (`<name>` the stem's last part, `<random>`
/// letters, digits or `_`) and renamed into place, predictions first, record last: a sequence
/// is finished exactly when its record is there, and a run killed at any moment leaves only
/// complete files and at most that scratch folder. The next run of the sequence removes such
/// leftovers ([`SequenceOutput::remove_leftovers`]) once the sequence is finished, so two
/// processes never share a temporary name and a restarted run leaves no temporary entry.
#[derive(Debug, Clone)]
pub struct SequenceOutput {
    parent: PathBuf,
    name: String,
}

impl SequenceOutput {
    /// Sequence `id`'s output in folder `out`.
    pub fn new(out: &Path, id: &str) -> Self {
        let path = out.join(output_stem(id));
        let name = path
            .file_name()
            .map_or_else(|| "_root".to_string(), |n| n.to_string_lossy().into_owned());
        let parent = path
            .parent()
            .map_or_else(|| out.to_path_buf(), Path::to_path_buf);
        Self { parent, name }
    }

    /// `OUT/<stem>.txt`.
    pub fn predictions(&self) -> PathBuf {
        self.parent.join(format!("{}.txt", self.name))
    }

    /// `OUT/<stem>.done`.
    pub fn record(&self) -> PathBuf {
        self.parent.join(format!("{}.done", self.name))
    }

    /// Whether the sequence is finished with exactly this record (predictions there, record
    /// content equal to `record`).
    pub fn is_finished(&self, record: &DoneRecord) -> bool {
        self.predictions().is_file()
            && std::fs::read_to_string(self.record())
                .is_ok_and(|t| DoneRecord::parse(&t).as_ref() == Some(record))
    }

    /// Writes the sequence: `produce` writes the predictions file at the path it is given (in
    /// the scratch folder), then predictions and `record` are renamed into place and the
    /// scratch folder and any leftovers of killed runs are removed (see the type's docs).
    ///
    /// # Errors
    /// `produce`'s error; [`IoError::Write`] when a folder, file or rename fails (the scratch
    /// folder is removed then, and no record is written).
    pub fn write<E: From<IoError>>(
        &self,
        produce: impl FnOnce(&Path) -> Result<(), E>,
        record: &DoneRecord,
    ) -> Result<(), E> {
        let wrap = |path: &Path| {
            let path = path.to_path_buf();
            move |source| IoError::Write { path, source }
        };
        std::fs::create_dir_all(&self.parent).map_err(wrap(&self.parent))?;
        let scratch = tempfile::Builder::new()
            .prefix(&self.scratch_prefix())
            .rand_bytes(6)
            .tempdir_in(&self.parent)
            .map_err(wrap(&self.parent))?;
        let tmp_pred = scratch.path().join(format!("{}.txt", self.name));
        produce(&tmp_pred)?;
        if !tmp_pred.is_file() {
            return Err(E::from(IoError::Write {
                path: self.predictions(),
                source: std::io::Error::other("no predictions were written"),
            }));
        }
        std::fs::rename(&tmp_pred, self.predictions()).map_err(wrap(&self.predictions()))?;
        let tmp_done = scratch.path().join(format!("{}.done", self.name));
        crate::write_atomic(&tmp_done, record.to_line().as_bytes())?;
        std::fs::rename(&tmp_done, self.record()).map_err(wrap(&self.record()))?;
        drop(scratch);
        self.remove_leftovers()?;
        Ok(())
    }

    /// Removes the scratch folders of this sequence left by killed runs (see the type's docs).
    ///
    /// # Errors
    /// [`IoError::Write`] when the folder cannot be listed or a leftover cannot be removed.
    pub fn remove_leftovers(&self) -> Result<(), IoError> {
        let prefix = self.scratch_prefix();
        let entries = match std::fs::read_dir(&self.parent) {
            Ok(entries) => entries,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
            Err(source) => {
                return Err(IoError::Write {
                    path: self.parent.clone(),
                    source,
                });
            }
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let ours = name.strip_prefix(&prefix).is_some_and(|rest| {
                !rest.is_empty() && rest.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_')
            });
            if !ours {
                continue;
            }
            let path = e.path();
            let gone = if path.is_dir() {
                std::fs::remove_dir_all(&path)
            } else {
                std::fs::remove_file(&path)
            };
            match gone {
                Err(source) if source.kind() != std::io::ErrorKind::NotFound => {
                    return Err(IoError::Write { path, source });
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// `.rocktrack-tmp-<name>-`: a leftover of this sequence is this and then only letters,
    /// digits and `_`, which no other sequence's name can produce (a name is followed by `-`).
    fn scratch_prefix(&self) -> String {
        format!("{}{}-", crate::TMP_PREFIX, self.name)
    }
}

fn walk(root: &Path, dir: &Path, found: &mut Vec<Found>) -> Result<(), IoError> {
    let open_err = |source| IoError::Open {
        path: dir.to_path_buf(),
        source,
    };
    if dir.join("seqinfo.ini").is_file() && dir.join("img1").is_dir() {
        found.push(Found {
            id: relative_id(root, dir),
            kind: SequenceKind::Mot,
            frames: list_frames(&dir.join("img1"))?,
        });
        return Ok(());
    }
    let mut names: Vec<(String, PathBuf)> = Vec::new();
    for e in std::fs::read_dir(dir).map_err(open_err)? {
        let path = e.map_err(open_err)?.path();
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !name.starts_with('.') {
            names.push((name, path));
        }
    }
    names.sort_by(|a, b| natural_cmp(&a.0, &b.0));
    let has_images = names.iter().any(|(_, p)| p.is_file() && is_image(p));
    if has_images {
        found.push(Found {
            id: relative_id(root, dir),
            kind: SequenceKind::Frames,
            frames: list_frames(dir)?,
        });
    }
    for (_, path) in names {
        if path.is_dir() {
            walk(root, &path, found)?;
        } else if path.extension().is_some_and(|e| e == "lst") {
            found.push(Found {
                id: relative_id(root, &path),
                kind: SequenceKind::List,
                frames: read_image_list(&path)?,
            });
        }
    }
    Ok(())
}

fn entry(root: &Path, f: &Found) -> Result<ManifestEntry, IoError> {
    let (height, width) = match f.frames.first() {
        Some(p) => read_image_dim(p)?,
        None => (0, 0),
    };
    Ok(ManifestEntry {
        id: f.id.clone(),
        kind: f.kind,
        frames: f.frames.len(),
        width,
        height,
        hash: list_hash(root, &f.frames),
    })
}

fn is_image(p: &Path) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

/// The frames of an image list (a `*.lst` file: one image path per line, relative to the
/// list's folder; blank lines and lines starting with `#` skipped), in the list's order.
///
/// # Errors
/// [`IoError::Open`] when the list cannot be read, [`IoError::Parse`] naming the line of a
/// missing file, [`IoError::Empty`] for a list without frames.
pub fn read_image_list(path: &Path) -> Result<Vec<PathBuf>, IoError> {
    let text = std::fs::read_to_string(path).map_err(|source| IoError::Open {
        path: path.to_path_buf(),
        source,
    })?;
    let base = path.parent().unwrap_or(Path::new("."));
    let mut frames = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let frame = base.join(line);
        if !frame.is_file() {
            return Err(IoError::parse(
                path,
                i + 1,
                "image",
                format!("{line}: no such file"),
            ));
        }
        frames.push(frame);
    }
    if frames.is_empty() {
        return Err(IoError::Empty {
            path: path.to_path_buf(),
        });
    }
    Ok(frames)
}

fn relative_id(root: &Path, path: &Path) -> String {
    let rel = path.strip_prefix(root).unwrap_or(path);
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.is_empty() {
        ".".to_string()
    } else {
        parts.join("/")
    }
}

/// 64-bit FNV-1a of `text`'s bytes: a stable, dependency-free hash for cache keys and file
/// lists (not for security).
pub fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// FNV-1a 64 over `relative path \0 byte length \n` of each frame, as 16 hex digits.
fn list_hash(root: &Path, frames: &[PathBuf]) -> String {
    let mut text = String::new();
    for f in frames {
        let len = std::fs::metadata(f).map_or(0, |m| m.len());
        text.push_str(&format!("{}\0{len}\n", relative_id(root, f)));
    }
    let h = fnv1a(&text);
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(id: &str, frames: usize) -> ManifestEntry {
        ManifestEntry {
            id: id.to_string(),
            kind: SequenceKind::Frames,
            frames,
            width: 4,
            height: 3,
            hash: "0".repeat(16),
        }
    }

    #[test]
    fn shards_balance_frames_and_ignore_manifest_order() {
        let e = [
            entry("a", 100),
            entry("b", 60),
            entry("c", 50),
            entry("d", 40),
            entry("e", 10),
        ];
        let s = assign_shards(&e, 2);
        // a → 0; b → 1; c → 1 (60 < 100); d → 0 (100 < 110); e → 1 (110 < 140).
        assert_eq!(s, [0, 1, 1, 0, 1]);
        let mut rev = e.to_vec();
        rev.reverse();
        let mut back = assign_shards(&rev, 2);
        back.reverse();
        assert_eq!(back, s);
        // One shard takes everything; more shards than sequences leave some empty.
        assert_eq!(assign_shards(&e, 1), [0; 5]);
        let many = assign_shards(&e, 8);
        assert_eq!(many, [0, 1, 2, 3, 4]);
    }

    #[test]
    fn manifest_round_trips_and_refuses_repeats_and_junk() {
        let e = vec![entry("x/seq1", 3), entry("x/seq2", 5)];
        let text = manifest_to_string(&e);
        assert_eq!(text.lines().count(), 2);
        let src = Path::new("m.jsonl");
        assert_eq!(parse_manifest(&text, src).unwrap(), e);
        let twice = format!("{text}{}", text.lines().next().unwrap());
        let err = parse_manifest(&twice, src).unwrap_err().to_string();
        assert!(
            err.contains("m.jsonl:3") && err.contains("listed twice"),
            "{err}"
        );
        let err = parse_manifest("{\"id\": 3}\n", src)
            .unwrap_err()
            .to_string();
        assert!(err.contains("m.jsonl:1"), "{err}");
        assert!(matches!(
            parse_manifest("\n", src),
            Err(IoError::Empty { .. })
        ));
    }

    #[test]
    fn sequence_output_writes_through_a_scratch_folder_and_removes_leftovers() {
        let out = tempfile::tempdir().unwrap();
        let e = entry("sol2/seq", 3);
        let o = SequenceOutput::new(out.path(), &e.id);
        assert_eq!(o.predictions(), out.path().join("sol2/seq.txt"));
        assert_eq!(o.record(), out.path().join("sol2/seq.done"));
        let record = DoneRecord::new(&e, "0123456789abcdef");
        assert!(!o.is_finished(&record));
        // Leftovers of killed runs of this sequence, and look-alikes that are not its own.
        let sol2 = out.path().join("sol2");
        std::fs::create_dir_all(sol2.join(".rocktrack-tmp-seq-Ab3_x9")).unwrap();
        std::fs::write(sol2.join(".rocktrack-tmp-seq-Ab3_x9/seq.txt"), "1,").unwrap();
        std::fs::create_dir_all(sol2.join(".rocktrack-tmp-seq-2-Ab3_x9")).unwrap();
        let mut seen = None;
        o.write(
            |p: &Path| -> Result<(), IoError> {
                seen = Some(p.to_path_buf());
                assert!(p.file_name().is_some_and(|n| n == "seq.txt"));
                assert!(p.parent().unwrap().starts_with(&sol2));
                std::fs::write(p, "1,1,0,0,2,2,1,-1,-1,-1\n").unwrap();
                Ok(())
            },
            &record,
        )
        .unwrap();
        assert!(!seen.unwrap().exists(), "the scratch folder is gone");
        assert_eq!(
            std::fs::read_to_string(o.predictions()).unwrap(),
            "1,1,0,0,2,2,1,-1,-1,-1\n"
        );
        assert!(o.is_finished(&record));
        assert!(!o.is_finished(&DoneRecord::new(&e, "other")));
        let mut left: Vec<String> = std::fs::read_dir(&sol2)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, [".rocktrack-tmp-seq-2-Ab3_x9", "seq.done", "seq.txt"]);
        // A failing producer leaves nothing: no scratch folder, no record.
        let f = SequenceOutput::new(out.path(), "stills");
        let err = f
            .write(|_: &Path| Err(IoError::Empty { path: "x".into() }), &record)
            .unwrap_err();
        assert!(matches!(err, IoError::Empty { .. }));
        let err: IoError = f.write(|_: &Path| Ok(()), &record).unwrap_err();
        assert!(err.to_string().contains("no predictions"), "{err}");
        assert!(holds_tmp(out.path()).is_none() && !f.record().exists());
    }

    fn holds_tmp(dir: &Path) -> Option<PathBuf> {
        crate::holds_tmp_entry(dir)
    }

    #[test]
    fn done_records_round_trip_and_refuse_partial_text() {
        let e = entry("a \"b\"", 3);
        let r = DoneRecord::new(&e, "ff");
        let line = r.to_line();
        assert_eq!(
            line,
            "{\"id\":\"a \\\"b\\\"\",\"frames\":3,\"hash\":\"0000000000000000\",\"options\":\"ff\"}\n"
        );
        assert_eq!(DoneRecord::parse(&line), Some(r.clone()));
        assert!(r.is_for(&e) && !r.is_for(&entry("a \"b\"", 4)));
        assert_eq!(DoneRecord::parse(line.trim_end()), None);
        assert_eq!(DoneRecord::parse(&line[..10]), None);
        assert_eq!(DoneRecord::parse(&format!("{line}{line}")), None);
    }

    #[test]
    fn the_root_and_a_sequence_named_root_collide() {
        assert_eq!(output_stem("."), "_root");
        assert_eq!(output_stem("a/b"), "a/b");
        let src = Path::new("m.jsonl");
        check_output_names(&[entry(".", 1), entry("a", 1)], src).unwrap();
        let err = check_output_names(&[entry(".", 1), entry("a", 1), entry("_root", 1)], src)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("m.jsonl:3") && err.contains("_root.txt") && err.contains("entry 1"),
            "{err}"
        );
    }
}
