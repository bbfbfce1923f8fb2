//! Label formats in and out (issue 22 items 1–2): everything `detect`/`track` write, `eval`
//! and `render` read back to the same numbers and pictures; COCO, YOLO and instance-mask
//! ground truth from the command line; file names of stills in every format; unrecognised
//! labels refused naming the formats tried.

mod support;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use rocktrack_core::{BBox, FrameLabels};
use support::{assert_bad_input, assert_ok, run, s, scratch, stderr};

/// `rocktrack synth --preset lab --frames 5 --seed 3`, made once.
fn lab() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("formats", "lab").join("lab5");
        let o = run(&[
            "synth",
            "--preset",
            "lab",
            "--frames",
            "5",
            "--seed",
            "3",
            "--quiet",
            "-o",
            s(&dir),
        ]);
        assert_ok(&o);
        dir
    })
}

fn gt_of(seq: &Path) -> Vec<FrameLabels> {
    rocktrack_io::read_mot(&seq.join("gt/gt.txt")).unwrap()
}

/// `eval --format json` (at IoU 0.5 unless `extra` names one; stderr notes dropped).
fn eval_json(extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["eval", "--format", "json"];
    if !extra.contains(&"--iou") {
        args.extend_from_slice(&["--iou", "0.5"]);
    }
    args.extend_from_slice(extra);
    let o = run(&args);
    assert_ok(&o);
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The numbers of a report without the sequence names (which follow the ground truth's
/// file name).
fn numbers(mut v: serde_json::Value) -> serde_json::Value {
    for key in ["sequences", "combined"] {
        strip_names(&mut v[key]);
        strip_names(&mut v["ap"][key]);
    }
    v
}

fn strip_names(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_names),
        serde_json::Value::Object(o) => {
            o.remove("name");
        }
        _ => {}
    }
}

fn png_bytes(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

const OUT_FORMATS: [(&str, &[&str]); 5] = [
    ("out.txt", &[]),
    ("out.jsonl", &[]),
    ("out.json", &[]),
    ("out.csv", &[]),
    ("coco.json", &["--format", "coco"]),
];

#[test]
fn every_output_format_reads_back_to_the_same_metrics_and_pictures() {
    let seq = lab();
    for command in ["detect", "track"] {
        let dir = scratch("formats", &format!("round-{command}"));
        let mut reports = Vec::new();
        let mut pictures = Vec::new();
        for (name, extra) in OUT_FORMATS {
            let out = dir.join(name);
            let mut args = vec![
                command,
                "--pipeline",
                "shape",
                "--quiet",
                s(seq),
                "-o",
                s(&out),
            ];
            args.extend_from_slice(extra);
            assert_ok(&run(&args));
            let report = eval_json(&["--gt", s(seq), "--pred", s(&out)]);
            reports.push((name, report));
            let overlay = dir.join(format!("overlay-{name}"));
            assert_ok(&run(&[
                "render",
                "--quiet",
                "--pred",
                s(&out),
                "--gt",
                s(&seq.join("gt/gt.txt")),
                s(seq),
                "-o",
                s(&overlay),
            ]));
            pictures.push((name, png_bytes(&overlay)));
        }
        let (_, mot) = &reports[0];
        assert!(
            mot["ap"]["combined"]["per_iou"][0]["n_pred"]
                .as_u64()
                .unwrap()
                > 0
        );
        for (name, r) in &reports[1..] {
            assert_eq!(
                r, mot,
                "{command}: eval of {name} differs from eval of MOT text"
            );
        }
        for (name, p) in &pictures[1..] {
            assert!(p == &pictures[0].1, "{command}: render of {name} differs");
        }
        if command == "track" {
            // Identity survives every format (COCO through its track_id extension).
            let ids = mot["combined"]["n_pred_ids"].as_u64().unwrap();
            let boxes = mot["ap"]["combined"]["per_iou"][0]["n_pred"]
                .as_u64()
                .unwrap();
            assert!(ids < boxes, "tracks {ids} vs boxes {boxes}");
        }
    }
}

#[test]
fn json_is_one_document_and_csv_has_every_promised_column() {
    let seq = lab();
    let dir = scratch("formats", "columns");
    let json = dir.join("dets.json");
    assert_ok(&run(&[
        "detect",
        "--pipeline",
        "shape",
        s(seq),
        "-o",
        s(&json),
    ]));
    let doc: Vec<serde_json::Value> =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(!doc.is_empty());
    for key in [
        "file", "frame", "id", "x", "y", "w", "h", "conf", "area", "cx", "cy", "hu",
    ] {
        assert!(doc[0].get(key).is_some(), "no {key} in {}", doc[0]);
    }
    assert_eq!(doc[0]["file"], "000001.png");
    assert_eq!(doc[0]["hu"].as_array().map(Vec::len), Some(7));

    for (pipeline, hu) in [("shape", true), ("saliency", false)] {
        let csv = dir.join(format!("{pipeline}.csv"));
        assert_ok(&run(&[
            "detect",
            "--pipeline",
            pipeline,
            s(seq),
            "-o",
            s(&csv),
        ]));
        let text = std::fs::read_to_string(&csv).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap();
        let mut want = "file,frame,id,x,y,w,h,conf,area,cx,cy".to_string();
        if hu {
            want.push_str(",hu1,hu2,hu3,hu4,hu5,hu6,hu7");
        }
        assert_eq!(header, want, "{pipeline}");
        let n = header.split(',').count();
        let rows: Vec<&str> = lines.collect();
        assert!(!rows.is_empty(), "{pipeline}: no detections");
        for row in rows {
            assert_eq!(row.split(',').count(), n, "{row}");
            assert!(row.starts_with("0000"), "{row}");
        }
    }
}

/// Copies the lab frames under other names (out of natural order on purpose), the stills of
/// a labelled set.
fn stills(dir: &Path, names: &[&str]) -> Vec<PathBuf> {
    std::fs::create_dir_all(dir).unwrap();
    let frames = rocktrack_io::list_frames(&lab().join("img1")).unwrap();
    names
        .iter()
        .zip(&frames)
        .map(|(n, f)| {
            let to = dir.join(n);
            std::fs::copy(f, &to).unwrap();
            to
        })
        .collect()
}

/// A COCO ground truth of the lab boxes for images `names[k]` = frame `k + 1`, image ids
/// `ids[k]`.
fn coco_gt(path: &Path, names: &[&str], ids: &[u64]) {
    let gt = gt_of(lab());
    let images = names
        .iter()
        .zip(ids)
        .enumerate()
        .map(|(k, (n, &id))| rocktrack_io::CocoImage {
            id,
            file_name: (*n).into(),
            width: 640,
            height: 480,
            boxes: gt
                .iter()
                .filter(|f| f.frame.index() == k)
                .flat_map(|f| &f.boxes)
                .map(|b| rocktrack_io::CocoBox {
                    bbox: b.bbox,
                    category_id: 4,
                    score: None,
                })
                .collect(),
        })
        .collect();
    let data = rocktrack_io::CocoDataset {
        images,
        categories: vec![
            rocktrack_io::CocoCategory {
                id: 4,
                name: "rock".into(),
            },
            rocktrack_io::CocoCategory {
                id: 9,
                name: "rover".into(),
            },
        ],
    };
    rocktrack_io::write_coco(path, &data).unwrap();
}

/// Natural order of these names: `a 1,x.png`, `b2.png`, `b10.png`, `c.png`, `d.png`.
const NAMES: [&str; 5] = ["b2.png", "a 1,x.png", "b10.png", "d.png", "c.png"];

#[test]
fn stills_keep_their_file_names_in_every_format() {
    let dir = scratch("formats", "stills");
    let images = dir.join("images");
    stills(&images, &NAMES);
    let natural = ["a 1,x.png", "b2.png", "b10.png", "c.png", "d.png"];
    for name in ["d.jsonl", "d.json", "d.csv"] {
        let out = dir.join(name);
        assert_ok(&run(&[
            "detect",
            "--pipeline",
            "shape",
            s(&images),
            "-o",
            s(&out),
        ]));
        let set = rocktrack_io::read_labels(&out, None).unwrap();
        assert!(!set.images.is_empty());
        for img in &set.images {
            let k = img.frame.unwrap().index();
            assert_eq!(img.file.as_deref(), Some(natural[k]), "{name}");
        }
    }
    // COCO results take the image ids of the COCO ground truth, by file name.
    let gt = dir.join("instances.json");
    let ids = [30, 10, 20, 50, 40];
    coco_gt(&gt, &NAMES, &ids);
    let res = dir.join("res.json");
    assert_ok(&run(&[
        "detect",
        "--pipeline",
        "shape",
        s(&images),
        "--coco-gt",
        s(&gt),
        "-o",
        s(&res),
    ]));
    let results =
        rocktrack_io::parse_coco_results(&std::fs::read_to_string(&res).unwrap(), &res).unwrap();
    let csv = rocktrack_io::read_labels(&dir.join("d.csv"), None).unwrap();
    let want: Vec<(u64, BBox)> = csv
        .images
        .iter()
        .flat_map(|img| {
            let file = img.file.clone().unwrap();
            let id = ids[NAMES.iter().position(|n| *n == file).unwrap()];
            img.boxes.iter().map(move |b| (id, b.bbox))
        })
        .collect();
    let got: Vec<(u64, BBox)> = results.iter().map(|r| (r.image_id, r.bbox)).collect();
    assert_eq!(got, want);
    assert!(results.iter().all(|r| r.category_id == 4));
}

/// YOLO labels of the lab boxes beside `images/` (file `names[k]` = frame `k + 1`).
fn yolo_labels(labels: &Path, names: &[&str]) {
    std::fs::create_dir_all(labels).unwrap();
    let gt = gt_of(lab());
    for (k, n) in names.iter().enumerate() {
        let boxes: Vec<rocktrack_io::YoloBox> = gt
            .iter()
            .filter(|f| f.frame.index() == k)
            .flat_map(|f| &f.boxes)
            .map(|b| rocktrack_io::YoloBox {
                class: 0,
                bbox: b.bbox,
                shape: rocktrack_io::YoloShape::Box,
            })
            .collect();
        let stem = n.trim_end_matches(".png");
        rocktrack_io::write_yolo(&labels.join(format!("{stem}.txt")), &boxes, (480, 640)).unwrap();
    }
}

fn ap50(report: &serde_json::Value) -> f64 {
    report["ap"]["combined"]["per_iou"][0]["ap"]
        .as_f64()
        .unwrap()
}

#[test]
fn coco_and_yolo_ground_truth_work_from_the_command_line() {
    let dir = scratch("formats", "gt-formats");
    let ds = dir.join("ds");
    // Natural order = frame order, so the MOT ground truth of the lab sequence is the same.
    let names = ["f1.png", "f2.png", "f3.png", "f4.png", "f5.png"];
    stills(&ds.join("images"), &names);
    yolo_labels(&ds.join("labels"), &names);
    let coco = dir.join("instances.json");
    coco_gt(&coco, &names, &[5, 4, 3, 2, 1]);
    let dets = dir.join("dets.csv");
    assert_ok(&run(&[
        "detect",
        "--pipeline",
        "shape",
        s(&ds.join("images")),
        "-o",
        s(&dets),
    ]));
    let mot = dir.join("dets.txt");
    assert_ok(&run(&[
        "detect",
        "--pipeline",
        "shape",
        s(&ds.join("images")),
        "-o",
        s(&mot),
    ]));

    let reference = numbers(eval_json(&["--gt", s(lab()), "--pred", s(&mot)]));
    // COCO boxes are the MOT boxes exactly: every number agrees.
    for pred in [&dets, &mot] {
        let r = numbers(eval_json(&["--gt", s(&coco), "--pred", s(pred)]));
        assert_eq!(r["ap"], reference["ap"], "{}", pred.display());
        // Detection measures agree; identity ones differ (COCO has no track ids).
        for key in ["n_moda", "tp", "fp", "misses", "tpr", "iou_sum"] {
            let (got, want) = (
                &r["combined"]["paper"][key],
                &reference["combined"]["paper"][key],
            );
            assert_eq!(got, want, "{key}");
        }
    }
    let named = numbers(eval_json(&[
        "--gt",
        s(&coco),
        "--gt-format",
        "coco",
        "--pred",
        s(&dets),
        "--pred-format",
        "csv",
    ]));
    assert_eq!(named["ap"], reference["ap"]);
    // YOLO boxes are normalised, so equal to rounding; the dataset folder, its labels folder
    // and the named format all read the same.
    let want = ap50(&reference);
    for (gt, extra) in [
        (ds.clone(), &[][..]),
        (ds.join("labels"), &[][..]),
        (ds.join("labels"), &["--gt-format", "yolo"][..]),
    ] {
        let mut args = vec!["--gt", s(&gt), "--pred", s(&dets)];
        args.extend_from_slice(extra);
        let r = eval_json(&args);
        assert!(
            (ap50(&r) - want).abs() < 1e-9,
            "{}: {} vs {want}",
            gt.display(),
            ap50(&r)
        );
    }
    // render reads them too: the YOLO folder as ground truth.
    let overlay = dir.join("overlay");
    assert_ok(&run(&[
        "render",
        "--quiet",
        "--pred",
        s(&dets),
        "--gt",
        s(&ds),
        s(&ds.join("images")),
        "-o",
        s(&overlay),
    ]));
    assert_eq!(png_bytes(&overlay).len(), 5);
}

#[test]
fn instance_masks_are_ground_truth_too() {
    let dir = scratch("formats", "masks");
    let images = dir.join("images");
    let masks = dir.join("masks");
    std::fs::create_dir_all(&images).unwrap();
    std::fs::create_dir_all(&masks).unwrap();
    let grey = rocktrack_core::Plane::from_elem((40, 60), 90.0);
    let ids = rocktrack_core::Plane::from_shape_fn((40, 60), |(y, x)| {
        if (5..15).contains(&y) && (10..22).contains(&x) {
            1.0
        } else if (20..30).contains(&y) && (40..50).contains(&x) {
            2.0
        } else {
            0.0
        }
    });
    for name in ["a", "b"] {
        let eight = rocktrack_io::BitDepth::Eight;
        rocktrack_io::write_frame(&images.join(format!("{name}.png")), &grey, eight).unwrap();
        rocktrack_io::write_frame(&masks.join(format!("{name}.png")), &ids, eight).unwrap();
    }
    // Predictions: both rocks in a.png, one in b.png.
    let pred = dir.join("pred.csv");
    std::fs::write(
        &pred,
        "file,frame,id,x,y,w,h,conf\na.png,1,-1,10,5,12,10,0.9\na.png,1,-1,40,20,10,10,0.8\nb.png,2,-1,10,5,12,10,0.7\n",
    )
    .unwrap();
    for extra in [&[][..], &["--gt-format", "mask"][..]] {
        let mut args = vec!["--gt", s(&dir), "--pred", s(&pred)];
        args.extend_from_slice(extra);
        let r = eval_json(&args);
        let at = &r["ap"]["combined"]["per_iou"][0];
        assert_eq!(
            (at["n_gt"].as_u64(), at["n_tp"].as_u64()),
            (Some(4), Some(3)),
            "{r}"
        );
    }
}

#[test]
fn unrecognised_labels_are_refused_naming_the_formats_tried() {
    let dir = scratch("formats", "unknown");
    let seq = lab();
    let pred = dir.join("pred.txt");
    std::fs::write(&pred, "1,1,10,10,5,5,1\n").unwrap();
    let junk = dir.join("junk");
    std::fs::create_dir_all(&junk).unwrap();
    std::fs::write(junk.join("notes.md"), "hello").unwrap();
    let o = run(&["eval", "--gt", s(&junk), "--pred", s(&pred)]);
    assert_bad_input(&o, &["junk", "not a label format", "tried MOT, COCO, YOLO"]);

    let xml = dir.join("labels.xml");
    std::fs::write(&xml, "<annotation><object/></annotation>\n").unwrap();
    let o = run(&["eval", "--gt", s(seq), "--pred", s(&xml)]);
    assert_bad_input(&o, &["labels.xml", "tried MOT, COCO"]);

    let png = seq.join("img1/000001.png");
    let o = run(&["eval", "--gt", s(&png), "--pred", s(&pred)]);
    assert_bad_input(&o, &["000001.png", "not UTF-8"]);

    // One YOLO label file: the message says what to give instead.
    let one = dir.join("rock.txt");
    std::fs::write(&one, "0 0.5 0.5 0.1 0.2\n").unwrap();
    let o = run(&["eval", "--gt", s(&one), "--pred", s(&pred)]);
    assert_bad_input(&o, &["rock.txt", "YOLO label file", "labels folder"]);

    // YOLO labels without their images.
    let labels = dir.join("lonely");
    std::fs::create_dir_all(&labels).unwrap();
    std::fs::write(labels.join("a.txt"), "0 0.5 0.5 0.1 0.2\n").unwrap();
    let o = run(&["eval", "--gt", s(&labels), "--pred", s(&pred)]);
    assert_bad_input(&o, &["lonely", "needs its images"]);
    let o = run(&[
        "eval",
        "--gt",
        s(&labels),
        "--gt-format",
        "yolo",
        "--pred",
        s(&pred),
    ]);
    assert_bad_input(&o, &["lonely", "no image folder"]);

    // A named format that does not match: the parser's located error.
    let o = run(&[
        "eval",
        "--gt",
        s(seq),
        "--pred",
        s(&pred),
        "--pred-format",
        "coco",
    ]);
    assert_bad_input(&o, &["pred.txt:1"]);
    let o = run(&[
        "render",
        "--pred",
        s(&pred),
        "--pred-format",
        "csv",
        s(seq),
        "-o",
        s(&dir.join("r")),
    ]);
    assert_bad_input(&o, &["pred.txt:1", "header"]);
    assert!(!dir.join("r").exists());

    // A CSV row naming an image the ground truth does not have.
    let coco = dir.join("instances.json");
    coco_gt(
        &coco,
        &["f1.png", "f2.png", "f3.png", "f4.png", "f5.png"],
        &[1, 2, 3, 4, 5],
    );
    let csv = dir.join("p.csv");
    std::fs::write(&csv, "file,frame,x,y,w,h\nzz.png,1,1,1,4,4\n").unwrap();
    let o = run(&["eval", "--gt", s(&coco), "--pred", s(&csv)]);
    assert_bad_input(&o, &["p.csv", "zz.png"]);
}

#[test]
fn coco_gt_option_is_checked() {
    let dir = scratch("formats", "coco-gt");
    let seq = lab();
    let gt = dir.join("instances.json");
    coco_gt(&gt, &["000001.png", "000002.png"], &[1, 2]);
    let o = run(&[
        "detect",
        s(seq),
        "--coco-gt",
        s(&gt),
        "--format",
        "csv",
        "-o",
        s(&dir.join("a.csv")),
    ]);
    assert_bad_input(&o, &["--coco-gt", "--format coco"]);
    // Frames 3..5 are not images of that ground truth.
    let o = run(&[
        "detect",
        s(seq),
        "--coco-gt",
        s(&gt),
        "-o",
        s(&dir.join("a.json")),
    ]);
    assert_bad_input(&o, &["instances.json", "000003.png"]);
    assert!(!dir.join("a.json").exists());
    // Manifest runs write MOT text per sequence: --coco-gt is refused there, not ignored.
    let o = run(&[
        "track",
        "--manifest",
        s(&dir.join("m.jsonl")),
        "--coco-gt",
        s(&gt),
        s(seq),
        "-o",
        s(&dir.join("out")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--coco-gt") && stderr(&o).contains("--manifest"));
    // The COCO ground truth is an input: never an output.
    let o = run(&["detect", s(seq), "--coco-gt", s(&gt), "-o", s(&gt)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn render_places_coco_results_through_the_ground_truth_ids() {
    let dir = scratch("formats", "render-coco");
    let images = dir.join("images");
    stills(&images, &NAMES);
    let gt = dir.join("instances.json");
    coco_gt(&gt, &NAMES, &[30, 10, 20, 50, 40]);
    let res = dir.join("res.json");
    assert_ok(&run(&[
        "detect",
        "--pipeline",
        "shape",
        s(&images),
        "--coco-gt",
        s(&gt),
        "-o",
        s(&res),
    ]));
    let csv = dir.join("dets.csv");
    assert_ok(&run(&[
        "detect",
        "--pipeline",
        "shape",
        s(&images),
        "-o",
        s(&csv),
    ]));
    let mut shots = Vec::new();
    for pred in [&res, &csv] {
        let out = dir.join(format!(
            "ov-{}",
            pred.file_name().unwrap().to_string_lossy()
        ));
        assert_ok(&run(&[
            "render",
            "--quiet",
            "--pred",
            s(pred),
            "--gt",
            s(&gt),
            s(&images),
            "-o",
            s(&out),
        ]));
        shots.push(png_bytes(&out));
    }
    assert!(
        shots[0] == shots[1],
        "COCO results drawn on other frames than the CSV"
    );
    // And eval agrees: COCO results against their COCO ground truth.
    let a = numbers(eval_json(&["--gt", s(&gt), "--pred", s(&res)]));
    let b = numbers(eval_json(&["--gt", s(&gt), "--pred", s(&csv)]));
    assert_eq!(a["ap"], b["ap"]);
}

#[test]
fn synth_ground_truth_has_the_mot17_class_columns() {
    let text = std::fs::read_to_string(lab().join("gt/gt.txt")).unwrap();
    assert!(text.lines().count() > 5);
    for line in text.lines() {
        let cols: Vec<&str> = line.split(',').collect();
        assert_eq!(cols.len(), 9, "{line}");
        assert_eq!(&cols[6..], ["1", "1", "1"], "{line}");
    }
}

/// The real YOLO-seg stills (`fixtures/datasets/roboflow-v4`, polygons) as ground truth from
/// the command line give the numbers the experiment `configs/real/shape-roboflow-v4.toml`
/// gives through its TOML (`kind = "stills"`, `format = "yolo"`).
#[test]
fn yolo_stills_from_the_cli_equal_the_experiment() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let data = root.join("fixtures/datasets/roboflow-v4");
    let dir = scratch("formats", "roboflow");
    let dets = dir.join("dets.csv");
    assert_ok(&run(&[
        "detect",
        "--pipeline",
        "shape",
        "--quiet",
        s(&data.join("images")),
        "-o",
        s(&dets),
    ]));
    let r = eval_json(&["--gt", s(&data), "--pred", s(&dets), "--iou", "0.2"]);
    let exp = rocktrack_pipeline::Experiment::from_file(
        &root.join("configs/real/shape-roboflow-v4.toml"),
    )
    .unwrap();
    let ctx = rocktrack_pipeline::RunContext {
        cache_dir: dir.join("cache"),
        max_frames: None,
        sweeps: false,
    };
    let res = rocktrack_pipeline::run_experiment(&exp, &ctx).unwrap();
    let paper = &r["sequences"][0]["paper"];
    assert_eq!(paper["n_frames"].as_u64(), Some(92));
    let sc = &res.scores;
    let ap = &r["ap"]["combined"]["per_iou"][0];
    let pairs = [
        ("n_moda", paper["n_moda"].as_f64(), sc.n_moda),
        ("tpr per frame", paper["tpr_per_frame"].as_f64(), sc.tpr),
        ("tpr aggregate", paper["tpr"].as_f64(), sc.tpr_aggregate),
        ("AP@0.2", ap["ap"].as_f64(), sc.ap_02),
    ];
    for (what, cli, exp) in pairs {
        let (cli, exp) = (cli.unwrap(), exp.unwrap());
        assert!(
            (cli - exp).abs() < 1e-12,
            "{what}: eval {cli} vs experiment {exp}"
        );
    }
}
