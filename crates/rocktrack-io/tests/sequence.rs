//! Sequences: natural order, parallel decoding in order, size checks, MOTChallenge folders.

use std::path::Path;

use ndarray::Array2;
use rocktrack_core::{
    BBox, Frame, FrameLabels, FrameNumber, LabelledBox, Plane, RgbFrame, TrackId,
};
use rocktrack_io::{
    BitDepth, IoError, MotSequenceWriter, ReadOptions, SeqInfo, Sequence, check_colour_kinds,
    list_frames, read_frame, read_sequence, write_frame, write_mot_sequence,
};

fn constant(h: usize, w: usize, v: f32) -> Plane {
    Array2::from_elem((h, w), v)
}

fn write_numbered(dir: &Path, n: usize) {
    // Written out of order so the directory listing order is not the natural order.
    for i in (1..=n).rev() {
        write_frame(
            &dir.join(format!("frame{i}.png")),
            &constant(4, 5, i as f32),
            BitDepth::Eight,
        )
        .unwrap();
    }
}

#[test]
fn directory_frames_come_in_natural_order() {
    let dir = tempfile::tempdir().unwrap();
    write_numbered(dir.path(), 12);
    std::fs::write(dir.path().join("notes.txt"), "not an image").unwrap();
    std::fs::create_dir(dir.path().join("sub.png")).unwrap();
    let paths = list_frames(dir.path()).unwrap();
    let names: Vec<String> = paths
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    let expected: Vec<String> = (1..=12).map(|i| format!("frame{i}.png")).collect();
    assert_eq!(names, expected);

    let frames = read_sequence(&paths, &ReadOptions::default()).unwrap();
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(f, &Frame::Grey(constant(4, 5, (i + 1) as f32)));
    }
    let seq = Sequence::open(dir.path()).unwrap();
    assert_eq!(
        (seq.len(), seq.info.is_none(), seq.gt.is_none()),
        (12, true, true)
    );
}

#[test]
fn parallel_decoding_does_not_depend_on_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    write_numbered(dir.path(), 9);
    let paths = list_frames(dir.path()).unwrap();
    let sequential: Vec<Frame> = paths
        .iter()
        .map(|p| read_frame(p, &ReadOptions::default()).unwrap())
        .collect();
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let parallel = pool
            .install(|| read_sequence(&paths, &ReadOptions::default()))
            .unwrap();
        assert_eq!(parallel, sequential);
    }
}

#[test]
fn empty_directory_is_no_images() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("readme.md"), "x").unwrap();
    let err = list_frames(dir.path()).unwrap_err();
    assert!(matches!(err, IoError::NoImages { .. }), "{err:?}");
    assert!(
        err.to_string().contains(&dir.path().display().to_string()),
        "{err}"
    );
    assert!(matches!(
        Sequence::open(dir.path()),
        Err(IoError::NoImages { .. })
    ));
}

#[test]
fn first_odd_sized_frame_is_named() {
    let dir = tempfile::tempdir().unwrap();
    for (i, (h, w)) in [(4, 4), (4, 4), (5, 4), (6, 6)].into_iter().enumerate() {
        write_frame(
            &dir.path().join(format!("f{}.png", i + 1)),
            &constant(h, w, 1.0),
            BitDepth::Eight,
        )
        .unwrap();
    }
    let paths = list_frames(dir.path()).unwrap();
    let err = read_sequence(&paths, &ReadOptions::default()).unwrap_err();
    match &err {
        IoError::SizeMismatch {
            path,
            expected,
            found,
        } => {
            assert!(path.ends_with("f3.png"));
            assert_eq!((*expected, *found), ((4, 4), (5, 4)));
        }
        other => panic!("expected a size mismatch, got {other:?}"),
    }
    let msg = err.to_string();
    assert!(
        msg.contains("f3.png") && msg.contains("4 x 5") && msg.contains("4 x 4"),
        "{msg}"
    );
}

#[test]
fn first_failing_frame_in_order_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    write_numbered(dir.path(), 6);
    std::fs::write(dir.path().join("frame3.png"), b"").unwrap();
    std::fs::write(dir.path().join("frame5.png"), b"garbage").unwrap();
    let paths = list_frames(dir.path()).unwrap();
    for _ in 0..4 {
        let err = read_sequence(&paths, &ReadOptions::default()).unwrap_err();
        assert!(matches!(err, IoError::Empty { .. }), "{err:?}");
        assert!(err.to_string().contains("frame3.png"), "{err}");
    }
}

fn labels(frame: u32, id: u64, x: f64) -> FrameLabels {
    FrameLabels {
        frame: FrameNumber::new(frame).unwrap(),
        boxes: vec![LabelledBox {
            id: TrackId(id),
            bbox: BBox::new(x, 1.0, 2.5, 3.0).unwrap(),
            confidence: 1.0,
        }],
    }
}

#[test]
fn mot_sequence_folder_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("SYN-01");
    let frames: Vec<RgbFrame> = (0..3)
        .map(|i| {
            RgbFrame::new(
                constant(6, 7, i as f32),
                constant(6, 7, 100.0),
                constant(6, 7, 200.0 + i as f32),
            )
            .unwrap()
        })
        .collect();
    let gt = vec![labels(1, 1, 0.0), labels(2, 1, 1.0), labels(3, 2, 2.0)];
    let info = write_mot_sequence(
        &root,
        &SeqInfo::new("SYN-01", 10.0, 0, (0, 0)),
        &frames,
        &gt,
    )
    .unwrap();
    assert_eq!((info.seq_length, info.im_height, info.im_width), (3, 6, 7));
    assert!(root.join("img1/000001.png").is_file());
    assert!(root.join("img1/000003.png").is_file());
    let ini = std::fs::read_to_string(root.join("seqinfo.ini")).unwrap();
    assert_eq!(
        ini,
        "[Sequence]\nname=SYN-01\nimDir=img1\nframeRate=10\nseqLength=3\nimWidth=7\nimHeight=6\nimExt=.png\n"
    );

    let seq = Sequence::open(&root).unwrap();
    assert_eq!(seq.info.as_ref(), Some(&info));
    assert_eq!(seq.name(), "SYN-01");
    assert_eq!(seq.gt.as_deref(), Some(&gt[..]));
    let decoded = seq.read_frames(&ReadOptions::default()).unwrap();
    let expected: Vec<Frame> = frames.into_iter().map(Frame::Rgb).collect();
    assert_eq!(decoded, expected);

    // A folder whose seqinfo.ini disagrees with its frames is rejected, naming seqinfo.ini.
    std::fs::remove_file(root.join("img1/000003.png")).unwrap();
    let err = Sequence::open(&root).unwrap_err();
    assert!(matches!(err, IoError::Parse { .. }), "{err:?}");
    assert!(err.to_string().contains("seqinfo.ini"), "{err}");
}

#[test]
fn sequence_writer_rejects_odd_frames_and_empty_sequences() {
    let dir = tempfile::tempdir().unwrap();
    let info = SeqInfo::new("x", 25.0, 0, (0, 0));
    let mut w = MotSequenceWriter::create(&dir.path().join("a"), &info, BitDepth::Eight).unwrap();
    w.push(&constant(3, 3, 1.0)).unwrap();
    let err = w.push(&constant(3, 4, 1.0)).unwrap_err();
    assert!(matches!(err, IoError::SizeMismatch { .. }), "{err:?}");
    assert!(!dir.path().join("a/img1/000002.png").exists());
    let info_out = w.finish(None).unwrap();
    assert_eq!(info_out.seq_length, 1);
    assert!(!dir.path().join("a/gt").exists());

    let w = MotSequenceWriter::create(&dir.path().join("b"), &info, BitDepth::Eight).unwrap();
    let err = w.finish(Some(&[])).unwrap_err();
    assert!(matches!(err, IoError::Encode { .. }), "{err:?}");
    assert!(err.to_string().contains("seqinfo.ini"), "{err}");
}

#[test]
fn mixed_grey_and_colour_frames_are_refused_naming_the_first_other_frame() {
    let dir = tempfile::tempdir().unwrap();
    let rgb = || {
        Frame::Rgb(
            RgbFrame::new(
                constant(4, 5, 1.0),
                constant(4, 5, 2.0),
                constant(4, 5, 3.0),
            )
            .unwrap(),
        )
    };
    let grey = || Frame::Grey(constant(4, 5, 7.0));
    let mut paths = Vec::new();
    for (k, f) in [grey(), grey(), rgb(), grey(), rgb()].iter().enumerate() {
        let p = dir.path().join(format!("{:06}.png", k + 1));
        write_frame(&p, f, BitDepth::Eight).unwrap();
        paths.push(p);
    }
    for err in [
        read_sequence(&paths, &ReadOptions::default()).unwrap_err(),
        check_colour_kinds(&paths).unwrap_err(),
    ] {
        assert!(matches!(err, IoError::MixedColour { .. }), "{err:?}");
        assert_eq!(err.path(), paths[2].as_path());
        let msg = err.to_string();
        assert!(
            msg.contains("colour") && msg.contains("000001.png"),
            "{msg}"
        );
    }
    assert!(check_colour_kinds(&paths[..2]).is_ok());
    assert!(check_colour_kinds(&paths[2..3]).is_ok());
}
