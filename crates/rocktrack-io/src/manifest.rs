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
}
