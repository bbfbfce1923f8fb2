//! The real Mars sets copied into `fixtures/datasets/` (CC BY 4.0, see fixtures/README.md):
//! the Roboflow set loads through the YOLO path and its boxes match the dataset's own
//! `boxes.csv`; the MarsData masks load as masks whose 8-connected components match
//! `boxes_cc8.csv`.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};

use rocktrack_core::{Frame, Mask};
use rocktrack_io::{
    ReadOptions, YoloShape, list_frames, read_binary_mask, read_frame, read_label_mask,
    read_sequence, read_yolo_dataset,
};

fn fixture(rel: &str) -> PathBuf {
    Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/datasets/"
    ))
    .join(rel)
}

/// Rows of a CSV file as maps from column name to text (the fixture CSVs have no quoting).
fn csv_rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            header
                .iter()
                .cloned()
                .zip(l.split(',').map(str::to_owned))
                .collect()
        })
        .collect()
}

fn num(row: &BTreeMap<String, String>, key: &str) -> f64 {
    row[key].parse().unwrap()
}

#[test]
fn roboflow_polygons_load_through_the_yolo_path() {
    let images =
        read_yolo_dataset(&fixture("roboflow/images"), &fixture("roboflow/labels")).unwrap();
    assert_eq!(images.len(), 4);
    let rows = csv_rows(&fixture("roboflow/boxes.csv"));
    let mut n_checked = 0;
    for img in &images {
        assert_eq!(img.dim, (640, 640));
        assert!(img.label.is_some(), "{:?} has a label file", img.image);
        let name = img.image.file_name().unwrap().to_str().unwrap();
        let expected: Vec<_> = rows.iter().filter(|r| r["file_name"] == name).collect();
        assert_eq!(img.boxes.len(), expected.len(), "{name}");
        for row in expected {
            let b = &img.boxes[num(row, "line") as usize];
            assert_eq!(b.shape, YoloShape::Polygon);
            assert_eq!(b.class as f64, num(row, "class"));
            for (got, key) in [
                (b.bbox.x, "x"),
                (b.bbox.y, "y"),
                (b.bbox.width, "w"),
                (b.bbox.height, "h"),
            ] {
                assert!(
                    (got - num(row, key)).abs() < 1e-6,
                    "{name} line {}: {key} {got} vs {}",
                    row["line"],
                    row[key]
                );
            }
            n_checked += 1;
        }
    }
    assert_eq!(n_checked, rows.len());
    assert_eq!(n_checked, 52);

    let paths = list_frames(&fixture("roboflow/images")).unwrap();
    let frames = read_sequence(&paths, &ReadOptions::default()).unwrap();
    assert!(frames.iter().all(|f| f.is_rgb() && f.dim() == (640, 640)));
}

/// Bounding boxes `(area, x, y, w, h)` of the 8-connected components of `mask`, sorted.
fn components_8(mask: &Mask) -> Vec<(usize, usize, usize, usize, usize)> {
    let (h, w) = mask.dim();
    let mut seen = Mask::from_elem((h, w), false);
    let mut out = Vec::new();
    for y0 in 0..h {
        for x0 in 0..w {
            if !mask[[y0, x0]] || seen[[y0, x0]] {
                continue;
            }
            seen[[y0, x0]] = true;
            let mut queue = VecDeque::from([(y0, x0)]);
            let (mut area, mut xmin, mut xmax, mut ymin, mut ymax) = (0, x0, x0, y0, y0);
            while let Some((y, x)) = queue.pop_front() {
                area += 1;
                xmin = xmin.min(x);
                xmax = xmax.max(x);
                ymin = ymin.min(y);
                ymax = ymax.max(y);
                for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
                    for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
                        if mask[[ny, nx]] && !seen[[ny, nx]] {
                            seen[[ny, nx]] = true;
                            queue.push_back((ny, nx));
                        }
                    }
                }
            }
            out.push((area, xmin, ymin, xmax - xmin + 1, ymax - ymin + 1));
        }
    }
    out.sort_unstable();
    out
}

#[test]
fn marsdata_masks_load_as_masks_matching_the_component_csv() {
    let rows = csv_rows(&fixture("marsdata/boxes_cc8.csv"));
    let masks = list_frames(&fixture("marsdata/masks")).unwrap();
    assert_eq!(masks.len(), 3);
    let mut n_rows = 0;
    for mask_path in &masks {
        let mask_name = mask_path.file_name().unwrap().to_str().unwrap();
        let mine: Vec<_> = rows.iter().filter(|r| r["mask"] == mask_name).collect();
        assert!(!mine.is_empty(), "{mask_name} has rows");
        n_rows += mine.len();

        let mask = read_binary_mask(mask_path).unwrap();
        assert_eq!(
            mask.dim(),
            (
                num(mine[0], "height") as usize,
                num(mine[0], "width") as usize
            )
        );
        let area: f64 = mine.iter().map(|r| num(r, "area_px")).sum();
        assert_eq!(
            mask.iter().filter(|&&m| m).count() as f64,
            area,
            "{mask_name}"
        );

        let mut expected: Vec<_> = mine
            .iter()
            .map(|r| {
                let u = |k| num(r, k) as usize;
                (u("area_px"), u("x"), u("y"), u("w"), u("h"))
            })
            .collect();
        expected.sort_unstable();
        assert_eq!(components_8(&mask), expected, "{mask_name}");

        // Two colours only: black background and yellow rock.
        let labels = read_label_mask(mask_path).unwrap();
        assert!(
            labels.iter().all(|&v| v == 0 || v == 0xFFFF00),
            "{mask_name}"
        );

        let image = fixture("marsdata/images").join(&mine[0]["image"]);
        let frame = read_frame(&image, &ReadOptions::default()).unwrap();
        assert!(matches!(frame, Frame::Rgb(_)));
        assert_eq!(frame.dim(), mask.dim());
    }
    assert_eq!(n_rows, rows.len());
}
