//! COCO and YOLO label files: round trips, filters, polygons, and located errors.

use std::path::Path;

use proptest::prelude::*;
use rocktrack_core::BBox;
use rocktrack_io::{
    CategoryFilter, CocoBox, CocoCategory, CocoDataset, CocoImage, IoError, YoloBox, YoloShape,
    parse_coco, parse_yolo, read_coco, read_yolo, write_coco, write_yolo,
};

fn bbox(x: f64, y: f64, w: f64, h: f64) -> BBox {
    BBox::new(x, y, w, h).unwrap()
}

fn sample_coco() -> CocoDataset {
    let b = |x, cat, score| CocoBox {
        bbox: bbox(x, 2.5, 10.0 / 3.0, 7.0),
        category_id: cat,
        score,
    };
    CocoDataset {
        images: vec![
            CocoImage {
                id: 1,
                file_name: "a.png".into(),
                width: 64,
                height: 48,
                boxes: vec![b(1.0, 1, None), b(20.25, 2, None), b(3.0, 1, None)],
            },
            CocoImage {
                id: 2,
                file_name: "empty.png".into(),
                width: 64,
                height: 48,
                boxes: vec![],
            },
            CocoImage {
                id: 3,
                file_name: "b.png".into(),
                width: 64,
                height: 48,
                boxes: vec![b(0.1, 2, Some(0.75))],
            },
        ],
        categories: vec![
            CocoCategory {
                id: 1,
                name: "rock".into(),
            },
            CocoCategory {
                id: 2,
                name: "shadow".into(),
            },
        ],
    }
}

#[test]
fn coco_round_trips_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("instances.json");
    let data = sample_coco();
    write_coco(&path, &data).unwrap();
    let back = read_coco(&path, &CategoryFilter::All).unwrap();
    assert_eq!(back, data);
    assert_eq!(back.image("b.png").unwrap().boxes[0].score, Some(0.75));
    assert!(back.image("missing.png").is_none());
}

#[test]
fn coco_category_filter_by_name_and_id() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("instances.json");
    write_coco(&path, &sample_coco()).unwrap();
    let rocks = read_coco(&path, &CategoryFilter::Names(vec!["rock".into()])).unwrap();
    assert_eq!(rocks.categories.len(), 1);
    let counts: Vec<usize> = rocks.images.iter().map(|i| i.boxes.len()).collect();
    assert_eq!(counts, [2, 0, 0]);
    assert_eq!(rocks.images[0].boxes[1].bbox.x, 3.0);
    let shadows = read_coco(&path, &CategoryFilter::Ids(vec![2])).unwrap();
    let counts: Vec<usize> = shadows.images.iter().map(|i| i.boxes.len()).collect();
    assert_eq!(counts, [1, 0, 1]);
    assert_eq!(shadows.images[2].boxes[0].score, Some(0.75));

    let err = read_coco(&path, &CategoryFilter::Names(vec!["crater".into()])).unwrap_err();
    assert!(matches!(err, IoError::Parse { .. }), "{err:?}");
    assert!(
        err.to_string().contains("instances.json") && err.to_string().contains("crater"),
        "{err}"
    );
}

#[track_caller]
fn coco_error(text: &str, line: usize, field: &str) {
    let err = parse_coco(text, Path::new("bad_coco.json"), &CategoryFilter::All).unwrap_err();
    match &err {
        IoError::Parse {
            line: l, field: f, ..
        } => assert_eq!((*l, f.as_str()), (line, field), "{err}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
    let location = if line == 0 {
        "bad_coco.json".to_owned()
    } else {
        format!("bad_coco.json:{line}")
    };
    assert!(
        err.to_string()
            .starts_with(&format!("{location}: {field}: ")),
        "{err}"
    );
}

#[test]
fn malformed_coco_is_located() {
    let image = r#"{"id": 1, "file_name": "a.png", "width": 4, "height": 4}"#;
    coco_error(
        "{\n  \"images\": [\n    {\"id\": 1,,}\n  ]\n}",
        3,
        "column 14",
    );
    coco_error("{\"annotations\": []}", 1, "column 19");
    coco_error(
        &format!(
            r#"{{"images": [{image}], "annotations": [{{"image_id": 9, "category_id": 1, "bbox": [0,0,1,1]}}]}}"#
        ),
        0,
        "annotations[0].image_id",
    );
    coco_error(
        &format!(
            r#"{{"images": [{image}], "annotations": [{{"image_id": 1, "category_id": 1, "bbox": [0,0,1]}}]}}"#
        ),
        0,
        "annotations[0].bbox",
    );
    coco_error(
        &format!(
            r#"{{"images": [{image}], "annotations": [{{"image_id": 1, "category_id": 1, "bbox": [0,0,-1,1]}}]}}"#
        ),
        0,
        "annotations[0].bbox",
    );
    coco_error(
        &format!(
            r#"{{"images": [{image}], "categories": [{{"id": 1, "name": "rock"}}], "annotations": [{{"image_id": 1, "category_id": 5, "bbox": [0,0,1,1]}}]}}"#
        ),
        0,
        "annotations[0].category_id",
    );
    coco_error(
        &format!(r#"{{"images": [{image}, {image}]}}"#),
        0,
        "images[1].id",
    );
}

#[test]
fn coco_file_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("truncated.json");
    std::fs::write(&path, "{\"images\": [").unwrap();
    let err = read_coco(&path, &CategoryFilter::All).unwrap_err();
    assert!(matches!(err, IoError::Parse { line: 1, .. }), "{err:?}");
    assert!(err.to_string().contains("truncated.json"), "{err}");
}

#[test]
fn yolo_boxes_and_polygons() {
    let text = "0 0.5 0.5 0.25 0.5\n\n3 0.1 0.2 0.3 0.1 0.2 0.4\n1 -0.0005 0.5 1.0004 0.5 0.5 1\n";
    let boxes = parse_yolo(text, Path::new("l.txt"), (100, 200)).unwrap();
    assert_eq!(boxes.len(), 3);
    assert_eq!(
        boxes[0],
        YoloBox {
            class: 0,
            bbox: bbox(75.0, 25.0, 50.0, 50.0),
            shape: YoloShape::Box
        }
    );
    // Polygon (20,20) (60,10) (40,40) → its bounding box.
    assert_eq!(boxes[1].shape, YoloShape::Polygon);
    assert_eq!(boxes[1].class, 3);
    let b = boxes[1].bbox;
    assert!((b.x - 20.0).abs() < 1e-9 && (b.y - 10.0).abs() < 1e-9);
    assert!((b.width - 40.0).abs() < 1e-9 && (b.height - 30.0).abs() < 1e-9);
    // Vertices just outside the image are clamped to it.
    assert_eq!(boxes[2].bbox, bbox(0.0, 50.0, 200.0, 50.0));
}

#[track_caller]
fn yolo_error(text: &str, line: usize, field: &str) {
    let err = parse_yolo(text, Path::new("bad_labels.txt"), (10, 10)).unwrap_err();
    match &err {
        IoError::Parse {
            line: l, field: f, ..
        } => assert_eq!((*l, f.as_str()), (line, field), "{err}"),
        other => panic!("expected a parse error, got {other:?}"),
    }
    assert!(
        err.to_string()
            .starts_with(&format!("bad_labels.txt:{line}: {field}: ")),
        "{err}"
    );
}

#[test]
fn malformed_yolo_lines_are_located() {
    yolo_error("0 0.5 0.5 0.1\n", 1, "line");
    yolo_error(
        "0 0.5 0.5 0.1 0.1\n0 0.1 0.1 0.2 0.2 0.3 0.3 0.4\n",
        2,
        "line",
    );
    yolo_error("\n\n-1 0.5 0.5 0.1 0.1\n", 3, "column 1 (class)");
    yolo_error("cat 0.5 0.5 0.1 0.1\n", 1, "column 1 (class)");
    yolo_error("0 0.5 12 0.1 0.1\n", 1, "column 3");
    yolo_error("0 0.5 0.5 nan 0.1\n", 1, "column 4");
    yolo_error("0 0.1 0.1 0.2 0.2 0.3 x\n", 1, "column 7");
}

#[test]
fn yolo_file_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("img_7.txt");
    std::fs::write(&path, "0 0.5 0.5 0.1 0.1\n0 0.5 0.5 0.1 2.0\n").unwrap();
    let err = read_yolo(&path, (10, 10)).unwrap_err();
    assert!(matches!(err, IoError::Parse { line: 2, .. }), "{err:?}");
    assert!(err.to_string().contains("img_7.txt:2: column 5"), "{err}");
    let err = read_yolo(&dir.path().join("missing.txt"), (10, 10)).unwrap_err();
    assert!(matches!(err, IoError::Open { .. }), "{err:?}");
    assert!(err.to_string().contains("missing.txt"), "{err}");
    let err = write_yolo(&dir.path().join("z.txt"), &[], (0, 5)).unwrap_err();
    assert!(matches!(err, IoError::Encode { .. }), "{err:?}");
}

fn arb_yolo_boxes() -> impl Strategy<Value = (Vec<YoloBox>, (usize, usize))> {
    (1usize..2000, 1usize..2000).prop_flat_map(|(h, w)| {
        let one = (0u32..80, 0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64).prop_map(
            move |(class, fx, fy, fw, fh)| {
                let (wf, hf) = (w as f64, h as f64);
                let (x, y) = (fx * wf, fy * hf);
                YoloBox {
                    class,
                    bbox: BBox::new(x, y, fw * (wf - x), fh * (hf - y)).unwrap(),
                    shape: YoloShape::Box,
                }
            },
        );
        (prop::collection::vec(one, 0..10), Just((h, w)))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Writing normalises by the image size and reading multiplies back: the boxes agree up to
    /// float rounding (1e-9 px on images up to 2000 px).
    #[test]
    fn yolo_write_then_read_gives_the_same_boxes((boxes, dim) in arb_yolo_boxes()) {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("labels.txt");
        write_yolo(&path, &boxes, dim).unwrap();
        let back = read_yolo(&path, dim).unwrap();
        prop_assert_eq!(back.len(), boxes.len());
        for (a, b) in back.iter().zip(&boxes) {
            prop_assert_eq!((a.class, a.shape), (b.class, b.shape));
            for (u, v) in [(a.bbox.x, b.bbox.x), (a.bbox.y, b.bbox.y), (a.bbox.width, b.bbox.width), (a.bbox.height, b.bbox.height)] {
                prop_assert!((u - v).abs() < 1e-9, "{:?} vs {:?}", a.bbox, b.bbox);
            }
        }
    }
}
