//! `read_labels`: every format recognised by layout and content, the rocktrack formats
//! parsed with located errors, and ground truth and predictions aligned by file name, COCO
//! image id or frame number.

use std::path::Path;

use rocktrack_core::{BBox, TrackId};
use rocktrack_io::{
    IoError, LabelFormat, align_labels, detect_label_format, is_untracked, read_labels,
};

fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    if let Some(parent) = p.parent() {
        std::fs::create_dir_all(parent).unwrap();
    }
    std::fs::write(&p, text).unwrap();
    p
}

fn image(dir: &Path, name: &str) {
    std::fs::create_dir_all(dir).unwrap();
    let plane = rocktrack_core::Plane::from_elem((20, 40), 50.0);
    rocktrack_io::write_frame(&dir.join(name), &plane, rocktrack_io::BitDepth::Eight).unwrap();
}

const JSONL: &str = "{\"file\":\"b.png\",\"frame\":2,\"id\":-1,\"x\":1,\"y\":2,\"w\":3,\"h\":4,\"conf\":0.5}\n\
                     {\"file\":\"a.png\",\"frame\":1,\"id\":7,\"x\":5,\"y\":6,\"w\":7,\"h\":8,\"conf\":0.25,\"hu\":null}\n";

#[test]
fn formats_are_recognised_by_layout_and_content() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        (write(d, "a.txt", "1,1,0,0,5,5,1\n"), LabelFormat::Mot),
        (
            write(d, "seq/gt/gt.txt", "1,1,0,0,5,5,1\n"),
            LabelFormat::Mot,
        ),
        (write(d, "a.jsonl", JSONL), LabelFormat::Jsonl),
        (write(d, "lines.txt", JSONL), LabelFormat::Jsonl),
        (
            write(
                d,
                "a.json",
                "[{\"frame\":1,\"x\":0,\"y\":0,\"w\":1,\"h\":1}]",
            ),
            LabelFormat::Json,
        ),
        (
            write(
                d,
                "r.json",
                "[{\"image_id\":3,\"category_id\":1,\"bbox\":[0,0,1,1],\"score\":0.5}]",
            ),
            LabelFormat::Coco,
        ),
        (
            write(d, "i.json", "{\"images\":[],\"annotations\":[]}"),
            LabelFormat::Coco,
        ),
        (
            write(d, "a.csv", "frame,x,y,w,h\n1,0,0,1,1\n"),
            LabelFormat::Csv,
        ),
        (
            write(d, "headed.txt", "file,frame,x,y,w,h\na.png,1,0,0,1,1\n"),
            LabelFormat::Csv,
        ),
    ];
    for (path, want) in cases {
        let p = if path.ends_with("gt/gt.txt") {
            d.join("seq")
        } else {
            path.clone()
        };
        assert_eq!(
            detect_label_format(&p).unwrap().format,
            want,
            "{}",
            p.display()
        );
        read_labels(&p, None).unwrap();
    }
    // YOLO: dataset folder, labels folder beside images/, Ultralytics split folders.
    image(&d.join("ds/images"), "x.png");
    write(d, "ds/labels/x.txt", "0 0.5 0.5 0.25 0.5\n");
    image(&d.join("u/images/train"), "x.png");
    write(d, "u/labels/train/x.txt", "0 0.5 0.5 0.25 0.5\n");
    for p in [d.join("ds"), d.join("ds/labels"), d.join("u/labels/train")] {
        let src = detect_label_format(&p).unwrap();
        assert_eq!(src.format, LabelFormat::Yolo, "{}", p.display());
        let set = read_labels(&p, None).unwrap();
        assert_eq!(set.images[0].file.as_deref(), Some("x.png"));
        assert_eq!(
            set.images[0].boxes[0].bbox,
            BBox::new(15.0, 5.0, 10.0, 10.0).unwrap()
        );
    }
    // Masks are recognised, but turned into boxes by the caller.
    image(&d.join("m/images"), "x.png");
    image(&d.join("m/masks"), "x.png");
    assert_eq!(
        detect_label_format(&d.join("m")).unwrap().format,
        LabelFormat::Mask
    );
    assert!(matches!(
        read_labels(&d.join("m"), None),
        Err(IoError::UnknownFormat { .. })
    ));
}

#[test]
fn unknown_inputs_name_the_path_and_the_formats_tried() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bad = [
        write(d, "a.xml", "<x/>\n"),
        write(d, "one.txt", "0 0.5 0.5 0.1 0.1\n"),
        write(d, "bin.dat", "\u{0}\u{1}"),
    ];
    std::fs::write(d.join("bytes.txt"), [0xff, 0xfe, 0x00]).unwrap();
    std::fs::create_dir_all(d.join("empty")).unwrap();
    for p in bad
        .iter()
        .cloned()
        .chain([d.join("bytes.txt"), d.join("empty")])
    {
        let err = read_labels(&p, None).unwrap_err();
        let msg = err.to_string();
        assert!(matches!(err, IoError::UnknownFormat { .. }), "{msg}");
        assert!(
            msg.contains(&*p.to_string_lossy()) && msg.contains("tried MOT, COCO, YOLO"),
            "{msg}"
        );
        assert_eq!(msg.lines().count(), 1);
    }
}

#[test]
fn rocktrack_formats_parse_to_the_same_labels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let jsonl = read_labels(&write(d, "a.jsonl", JSONL), None).unwrap();
    let json_text = format!("[{}]", JSONL.trim_end().replace('\n', ",\n"));
    let json = read_labels(&write(d, "a.json", &json_text), None).unwrap();
    let csv = read_labels(
        &write(
            d,
            "a.csv",
            "file,frame,id,x,y,w,h,conf,area\nb.png,2,-1,1,2,3,4,0.5,12\n\"a.png\",1,7,5,6,7,8,0.25,\n",
        ),
        None,
    )
    .unwrap();
    assert_eq!(jsonl.images, json.images);
    assert_eq!(jsonl.images, csv.images);
    // Frames ascending, file names kept, id -1 untracked, confidences kept.
    let a = &jsonl.images[0];
    assert_eq!(
        (a.frame.unwrap().get(), a.file.as_deref()),
        (1, Some("a.png"))
    );
    assert_eq!((a.boxes[0].id, a.boxes[0].confidence), (TrackId(7), 0.25));
    assert!(is_untracked(jsonl.images[1].boxes[0].id));
}

#[test]
fn malformed_rows_are_located() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        (
            "a.jsonl",
            "{\"frame\":1,\"x\":0,\"y\":0,\"w\":1,\"h\":1}\n{\"frame\":0,\"x\":0,\"y\":0,\"w\":1,\"h\":1}\n",
            "a.jsonl:2: line.frame",
        ),
        (
            "b.jsonl",
            "{\"frame\":1,\"x\":0,\"y\":0,\"w\":-1,\"h\":1}\n",
            "b.jsonl:1: line.w",
        ),
        (
            "c.json",
            "[{\"frame\":1,\"x\":0,\"y\":0,\"w\":1}]",
            "c.json: [0].h: missing",
        ),
        (
            "d.csv",
            "frame,x,y,w,h\n1,0,0,1,1\n1,0,zero,1,1\n",
            "d.csv:3: column 3 (y)",
        ),
        (
            "e.csv",
            "frame,x,y,w\n1,0,0,1\n",
            "e.csv:1: header: no \"h\" column",
        ),
        (
            "f.csv",
            "frame,x,y,w,h\n1,0,0,1\n",
            "f.csv:2: line: expected 5 fields",
        ),
        (
            "g.csv",
            "frame,id,x,y,w,h\n1,3,0,0,1,1\n1,3,5,5,1,1\n",
            "g.csv:3: line.id: id 3 appears twice",
        ),
        (
            "h.csv",
            "file,frame,x,y,w,h\na.png,1,0,0,1,1\nb.png,1,0,0,1,1\n",
            "h.csv:3: line.file",
        ),
        (
            "i.csv",
            "file,frame,x,y,w,h\n\"a.png,1,0,0,1,1\n",
            "i.csv:2: line: unterminated",
        ),
        (
            "r.json",
            "[{\"image_id\":1,\"category_id\":1,\"bbox\":[0,0,1],\"score\":1}]",
            "r.json:1",
        ),
    ];
    for (name, text, want) in cases {
        let path = write(d, name, text);
        let err = read_labels(&path, None).unwrap_err().to_string();
        let rel = err.strip_prefix(&*d.to_string_lossy()).unwrap_or(&err);
        assert!(rel.starts_with(&format!("/{want}")), "{name}: {err}");
    }
}

#[test]
fn predictions_align_by_file_name_then_image_id_then_frame() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // COCO ground truth: b10.png (id 5) listed before b2.png (id 9); natural order puts b2
    // first, so b2.png is frame 1.
    let gt = write(
        d,
        "gt.json",
        r#"{"images":[{"id":5,"file_name":"b10.png","width":40,"height":20},{"id":9,"file_name":"b2.png","width":40,"height":20}],
            "annotations":[{"image_id":5,"category_id":1,"bbox":[1,1,4,4]},{"image_id":9,"category_id":1,"bbox":[10,1,4,4]}],
            "categories":[{"id":1,"name":"rock"}]}"#,
    );
    let gt = read_labels(&gt, None).unwrap();
    let by_name = write(
        d,
        "p.csv",
        "file,frame,x,y,w,h\nsub/b10.jpg,1,1,1,4,4\nb2.png,2,10,1,4,4\n",
    );
    let by_id = write(
        d,
        "r.json",
        "[{\"image_id\":5,\"category_id\":1,\"bbox\":[1,1,4,4],\"score\":1},{\"image_id\":9,\"category_id\":1,\"bbox\":[10,1,4,4],\"score\":1}]",
    );
    let by_frame = write(d, "p.txt", "1,-1,10,1,4,4,1\n2,-1,1,1,4,4,1\n");
    for p in [by_name, by_id, by_frame] {
        let pred = read_labels(&p, None).unwrap();
        let (g, q) = align_labels(&gt, &pred).unwrap();
        let xs = |f: &[rocktrack_core::FrameLabels]| -> Vec<(u32, f64)> {
            f.iter()
                .flat_map(|fl| fl.boxes.iter().map(move |b| (fl.frame.get(), b.bbox.x)))
                .collect()
        };
        assert_eq!(xs(&g), vec![(1, 10.0), (2, 1.0)]);
        assert_eq!(xs(&q), xs(&g), "{}", p.display());
    }
    // An id the ground truth lacks is an error naming it.
    let stray = write(
        d,
        "s.json",
        "[{\"image_id\":6,\"category_id\":1,\"bbox\":[1,1,4,4]}]",
    );
    let err = align_labels(&gt, &read_labels(&stray, None).unwrap()).unwrap_err();
    assert!(err.to_string().contains("image id 6"), "{err}");
}

mod never_panic {
    use super::*;
    use proptest::prelude::*;

    const FORMATS: [LabelFormat; 7] = [
        LabelFormat::Mot,
        LabelFormat::Coco,
        LabelFormat::Jsonl,
        LabelFormat::Json,
        LabelFormat::Csv,
        LabelFormat::Yolo,
        LabelFormat::Mask,
    ];

    proptest! {
        /// Any text, and text made of the formats' own characters, is parsed or refused
        /// with an error naming the file; never a panic.
        #[test]
        fn parsers_return_errors(
            text in prop_oneof![
                ".{0,300}",
                "[0-9a-z,\"{}\\[\\]:. \n_-]{0,300}",
                "(file,frame,id,x,y,w,h,conf\n)?([0-9a-z\",.-]{1,6},){0,8}[0-9.e-]{0,6}\n{0,2}",
                "\\[?(\\{\"(frame|x|y|w|h|id|file|image_id|bbox|score|category_id)\":(-?[0-9.e]{1,5}|\"[a-z]{0,3}\"|\\[[0-9,.-]{0,9}\\]|null)(,|\\}\n?|\\},\n?)){0,12}\\]?",
            ]
        ) {
            for format in FORMATS {
                if let Err(e) = rocktrack_io::parse_labels(&text, Path::new("f.txt"), format) {
                    prop_assert!(e.to_string().starts_with("f.txt"), "{e}");
                }
            }
        }
    }
}
