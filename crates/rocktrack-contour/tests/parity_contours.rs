//! Parity with OpenCV 5.1 `cv::findContours` (`fixtures/opencv/contours.json`): for every mask,
//! every retrieval mode and both chain methods, the points, their order, the contour order and
//! the hierarchy must be exactly equal.

use ndarray::Array2;
use rocktrack_contour::{
    BorderKind, ChainApprox, Contour, PixelPoint, RetrievalMode, find_contours, outer_contours,
    trace_outer_border,
};
use serde_json::Value;

fn load() -> Vec<Value> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/opencv/contours.json"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    v["records"].as_array().unwrap().clone()
}

fn mask_of(r: &Value) -> Array2<bool> {
    let rows = r["input"]["mask"].as_array().unwrap();
    let (h, w) = (
        r["input"]["height"].as_u64().unwrap() as usize,
        r["input"]["width"].as_u64().unwrap() as usize,
    );
    Array2::from_shape_fn((h, w), |(y, x)| rows[y][x].as_i64().unwrap() != 0)
}

fn idx(v: &Value) -> Option<usize> {
    let i = v.as_i64().unwrap();
    (i >= 0).then_some(i as usize)
}

const MODES: [(&str, RetrievalMode); 4] = [
    ("RETR_EXTERNAL", RetrievalMode::External),
    ("RETR_LIST", RetrievalMode::List),
    ("RETR_CCOMP", RetrievalMode::CComp),
    ("RETR_TREE", RetrievalMode::Tree),
];
const METHODS: [(&str, ChainApprox); 2] = [
    ("CHAIN_APPROX_NONE", ChainApprox::None),
    ("CHAIN_APPROX_SIMPLE", ChainApprox::Simple),
];

#[test]
fn find_contours_matches_opencv_exactly() {
    let records = load();
    assert_eq!(records.len(), 31);
    let mut n_cases = 0;
    for r in &records {
        let name = r["name"].as_str().unwrap();
        let mask = mask_of(r);
        for (mode_name, mode) in MODES {
            for (method_name, method) in METHODS {
                let key = format!("{mode_name}/{method_name}");
                let exp = &r["expected"][&key];
                let got = find_contours(mask.view(), mode, method);
                let exp_contours = exp["contours"].as_array().unwrap();
                let exp_h = exp["hierarchy"].as_array().unwrap();
                assert_eq!(got.len(), exp_contours.len(), "{name} {key}: contour count");
                for (i, (c, e)) in got.iter().zip(exp_contours).enumerate() {
                    let pts: Vec<PixelPoint> = e
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|p| {
                            PixelPoint::new(
                                p[0].as_i64().unwrap() as i32,
                                p[1].as_i64().unwrap() as i32,
                            )
                        })
                        .collect();
                    assert_eq!(c.points, pts, "{name} {key}: points of contour {i}");
                    let h = &exp_h[i];
                    assert_eq!(
                        (c.next, c.previous, c.first_child, c.parent),
                        (idx(&h[0]), idx(&h[1]), idx(&h[2]), idx(&h[3])),
                        "{name} {key}: hierarchy of contour {i}"
                    );
                }
                check_kinds(name, &key, &got, mode);
                n_cases += 1;
            }
        }
    }
    assert_eq!(n_cases, 31 * 8);
}

/// Kinds are not in the OpenCV output; check them against the orientation rule instead
/// (outer borders have negative signed area on screen, holes positive) and the mode rules.
fn check_kinds(name: &str, key: &str, got: &[Contour], mode: RetrievalMode) {
    for (i, c) in got.iter().enumerate() {
        let area2: i64 = (0..c.points.len())
            .map(|k| {
                let a = c.points[(k + c.points.len() - 1) % c.points.len()];
                let b = c.points[k];
                i64::from(a.x) * i64::from(b.y) - i64::from(b.x) * i64::from(a.y)
            })
            .sum();
        match c.kind {
            BorderKind::Outer => assert!(area2 <= 0, "{name} {key} {i}: outer with area {area2}"),
            BorderKind::Hole => assert!(area2 > 0, "{name} {key} {i}: hole with area {area2}"),
        }
        match mode {
            RetrievalMode::External => assert_eq!(c.kind, BorderKind::Outer),
            RetrievalMode::CComp => {
                assert_eq!(
                    c.parent.is_none(),
                    c.kind == BorderKind::Outer,
                    "{name} {key} {i}"
                )
            }
            RetrievalMode::Tree => {
                if let Some(p) = c.parent {
                    assert_ne!(got[p].kind, c.kind, "{name} {key} {i}: kinds alternate");
                } else {
                    assert_eq!(c.kind, BorderKind::Outer);
                }
            }
            RetrievalMode::List => {}
        }
    }
}

/// Algorithm 2 equals RETR_EXTERNAL, and tracing each top-level blob from its first pixel
/// gives the same border.
#[test]
fn outer_contours_and_single_border_tracing_agree() {
    for r in &load() {
        let name = r["name"].as_str().unwrap();
        let mask = mask_of(r);
        for (_, method) in METHODS {
            let ext = find_contours(mask.view(), RetrievalMode::External, method);
            assert_eq!(outer_contours(mask.view(), method), ext, "{name}");
            for c in &ext {
                let start = c.points[0];
                let traced = trace_outer_border(mask.view(), start, method).unwrap();
                assert_eq!(traced, c.points, "{name} {method:?} from {start:?}");
            }
            // Every outer border of the tree (islands in holes too) can be traced the same way.
            for c in find_contours(mask.view(), RetrievalMode::Tree, method) {
                if c.kind == BorderKind::Outer {
                    let traced = trace_outer_border(mask.view(), c.points[0], method).unwrap();
                    assert_eq!(traced, c.points, "{name} {method:?} tree outer");
                }
            }
        }
    }
}
