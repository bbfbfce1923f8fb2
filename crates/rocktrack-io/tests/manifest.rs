//! Archive manifests on real folder trees: discovery order and kinds, ids, sizes, hashes that
//! catch a changed file list, and shard assignment covering every sequence once.

use std::path::Path;

use ndarray::Array2;
use rocktrack_io::{
    BitDepth, IoError, SeqInfo, SequenceKind, assign_shards, discover, manifest_to_string,
    parse_manifest, verify, write_frame, write_seqinfo,
};

fn frames(dir: &Path, n: usize, (h, w): (usize, usize)) {
    std::fs::create_dir_all(dir).unwrap();
    for i in 1..=n {
        let p = Array2::from_elem((h, w), i as f32);
        write_frame(&dir.join(format!("{i:06}.png")), &p, BitDepth::Eight).unwrap();
    }
}

/// root/
///   sol10/drive2/  (frames, 3 × 4×5)
///   sol2/mot/      (MOTChallenge, 2 frames 6×7; its img1/ is not a sequence of its own)
///   sol2/picks.lst (two frames of sol10/drive2)
///   .hidden/       (skipped)
fn archive(root: &Path) {
    frames(&root.join("sol10/drive2"), 3, (4, 5));
    frames(&root.join("sol2/mot/img1"), 2, (6, 7));
    write_seqinfo(
        &root.join("sol2/mot/seqinfo.ini"),
        &SeqInfo::new("mot", 10.0, 2, (6, 7)),
    )
    .unwrap();
    std::fs::write(
        root.join("sol2/picks.lst"),
        "# two frames\n../sol10/drive2/000002.png\n\n../sol10/drive2/000001.png\n",
    )
    .unwrap();
    frames(&root.join(".hidden"), 1, (2, 2));
}

#[test]
fn discovery_finds_every_kind_in_natural_order() {
    let dir = tempfile::tempdir().unwrap();
    archive(dir.path());
    let m = discover(dir.path()).unwrap();
    let got: Vec<(&str, SequenceKind, usize, usize, usize)> = m
        .iter()
        .map(|e| (e.id.as_str(), e.kind, e.frames, e.width, e.height))
        .collect();
    assert_eq!(
        got,
        [
            ("sol2/mot", SequenceKind::Mot, 2, 7, 6),
            ("sol2/picks.lst", SequenceKind::List, 2, 5, 4),
            ("sol10/drive2", SequenceKind::Frames, 3, 5, 4),
        ]
    );
    // Deterministic: the same tree gives the same bytes.
    assert_eq!(
        manifest_to_string(&m),
        manifest_to_string(&discover(dir.path()).unwrap())
    );
    // The list's hash differs from the folder's (other files, other order).
    assert_ne!(m[1].hash, m[2].hash);
}

#[test]
fn verify_catches_changed_and_missing_sequences() {
    let dir = tempfile::tempdir().unwrap();
    archive(dir.path());
    let m = discover(dir.path()).unwrap();
    let src = Path::new("manifest.jsonl");
    let paths = verify(dir.path(), &m[2], src, 3).unwrap();
    assert_eq!(paths.len(), 3);
    assert!(paths[0].ends_with("sol10/drive2/000001.png"));

    // A frame rewritten with other content (another byte length) changes the hash.
    let p = Array2::from_shape_fn((4, 5), |(y, x)| (x * 50 + y * 7) as f32);
    write_frame(
        &dir.path().join("sol10/drive2/000003.png"),
        &p,
        BitDepth::Sixteen,
    )
    .unwrap();
    let err = verify(dir.path(), &m[2], src, 3).unwrap_err().to_string();
    assert!(
        err.starts_with("manifest.jsonl:3: sequence \"sol10/drive2\""),
        "{err}"
    );
    assert!(err.contains("file list changed"), "{err}");

    // An added frame too.
    frames(&dir.path().join("sol2/mot/img1"), 3, (6, 7));
    let err = verify(dir.path(), &m[0], src, 1).unwrap_err().to_string();
    assert!(
        err.contains("3 frames") && err.contains("says 2 frames"),
        "{err}"
    );

    // A removed sequence.
    std::fs::remove_file(dir.path().join("sol2/picks.lst")).unwrap();
    let err = verify(dir.path(), &m[1], src, 2).unwrap_err().to_string();
    assert!(err.contains("not found"), "{err}");
}

#[test]
fn shards_cover_every_sequence_once() {
    let dir = tempfile::tempdir().unwrap();
    archive(dir.path());
    let m = discover(dir.path()).unwrap();
    let text = manifest_to_string(&m);
    let back = parse_manifest(&text, Path::new("m.jsonl")).unwrap();
    assert_eq!(back, m);
    for n in 1..=4 {
        let s = assign_shards(&back, n);
        assert_eq!(s.len(), m.len());
        assert!(s.iter().all(|&k| k < n));
        if n >= m.len() {
            let mut sorted = s.clone();
            sorted.sort_unstable();
            sorted.dedup();
            assert_eq!(sorted.len(), m.len(), "n={n}: one sequence per shard");
        }
    }
}

#[test]
fn an_empty_tree_and_a_bad_list_are_errors() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("notes.txt"), "no images").unwrap();
    assert!(matches!(
        discover(dir.path()),
        Err(IoError::NoImages { .. })
    ));
    std::fs::write(dir.path().join("bad.lst"), "missing.png\n").unwrap();
    let err = discover(dir.path()).unwrap_err().to_string();
    assert!(
        err.contains("bad.lst:1") && err.contains("missing.png"),
        "{err}"
    );
}
