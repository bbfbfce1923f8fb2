//! MOTChallenge files: the py-motmetrics TUD-Campus sample, atomic writing, file errors.

use std::path::{Path, PathBuf};

use proptest::prelude::*;
use rocktrack_core::{FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_io::{IoError, read_mot, write_mot};

fn fixture(rel: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/")).join(rel)
}

#[test]
fn reads_py_motmetrics_tud_campus_and_rewrites_it_identically() {
    let path = fixture("io/mot/tud-campus-gt.txt");
    let frames = read_mot(&path).unwrap();
    assert_eq!(frames.len(), 71);
    assert_eq!(frames.iter().map(|f| f.boxes.len()).sum::<usize>(), 359);
    assert!(frames.windows(2).all(|w| w[0].frame < w[1].frame));
    let first = &frames[0].boxes[0];
    assert_eq!(first.id, TrackId(1));
    assert_eq!(
        (
            first.bbox.x,
            first.bbox.y,
            first.bbox.width,
            first.bbox.height
        ),
        (399.0, 182.0, 121.0, 229.0)
    );

    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gt.txt");
    write_mot(&out, &frames).unwrap();
    let original = std::fs::read_to_string(&path)
        .unwrap()
        .replace("\r\n", "\n");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), original);
    assert_eq!(read_mot(&out).unwrap(), frames);
}

#[test]
fn missing_file_is_an_open_error_naming_it() {
    let err = read_mot(Path::new("/nonexistent/dir/gt.txt")).unwrap_err();
    assert!(matches!(err, IoError::Open { .. }), "{err:?}");
    assert!(err.to_string().contains("/nonexistent/dir/gt.txt"), "{err}");
}

#[test]
fn malformed_file_error_names_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad_gt.txt");
    std::fs::write(&path, "1,1,0,0,1,1,1\n2,1,0,0,oops,1,1\n").unwrap();
    let err = read_mot(&path).unwrap_err();
    assert!(matches!(err, IoError::Parse { line: 2, .. }), "{err:?}");
    let msg = err.to_string();
    assert!(msg.contains("bad_gt.txt:2: column 5 (w)"), "{msg}");
}

#[test]
fn failed_write_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("missing-subdir").join("gt.txt");
    let err = write_mot(&path, &[]).unwrap_err();
    assert!(matches!(err, IoError::Write { .. }), "{err:?}");
    assert!(err.to_string().contains("gt.txt"), "{err}");
    assert!(!path.exists());
}

fn arb_frames() -> impl Strategy<Value = Vec<FrameLabels>> {
    let arb_box = (
        0u64..50,
        -100.0f64..1000.0,
        -100.0f64..1000.0,
        0.0f64..300.0,
        0.0f64..300.0,
        0.0f64..1.0,
    );
    prop::collection::btree_map(1u32..200, prop::collection::vec(arb_box, 1..6), 0..8).prop_map(
        |map| {
            map.into_iter()
                .map(|(frame, boxes)| {
                    let mut ids = std::collections::BTreeSet::new();
                    let boxes = boxes
                        .into_iter()
                        .filter(|b| ids.insert(b.0))
                        .map(|(id, x, y, w, h, c)| LabelledBox {
                            id: TrackId(id),
                            bbox: rocktrack_core::BBox::new(x, y, w, h).unwrap(),
                            confidence: c,
                        })
                        .collect();
                    FrameLabels {
                        frame: FrameNumber::new(frame).unwrap(),
                        boxes,
                    }
                })
                .collect()
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn write_then_read_is_identity(frames in arb_frames()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("gt.txt");
        write_mot(&path, &frames).unwrap();
        prop_assert_eq!(read_mot(&path).unwrap(), frames);
    }
}
