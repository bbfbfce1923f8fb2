//! Parity with OpenCV 5.1 `cv::moments`, `cv::HuMoments` and `cv::matchShapes`
//! (`fixtures/opencv/moments.json`, `fixtures/opencv/match_shapes.json`; tolerances from the
//! fixtures' README: moments `1e-9·|b| + F` with the coordinate-scaled floor F, Hu
//! `1e-9·|b| + 1e-12`, shape distances `1e-9·|b| + 1e-15`, and `"max"` exactly).

use ndarray::Array2;
use rocktrack_contour::{
    DegenerateRule, Moments, PixelPoint, ShapeDistance, ShapeMetric, hu_moments, polygon_moments,
    polygon_moments_f64, raster_moments, shape_descriptor, shape_distance,
};
use rocktrack_core::Point;
use serde_json::Value;

const ORDERS: [i32; 24] = [
    0, 1, 1, 2, 2, 2, 3, 3, 3, 3, 2, 2, 2, 3, 3, 3, 3, 2, 2, 2, 3, 3, 3, 3,
];

fn load(name: &str) -> Vec<Value> {
    let path = format!(
        "{}/../../fixtures/opencv/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let v: Value = serde_json::from_str(&text).unwrap();
    v["records"].as_array().unwrap().clone()
}

fn f(v: &Value) -> f64 {
    match v {
        Value::String(s) if s == "nan" => f64::NAN,
        _ => v.as_f64().unwrap(),
    }
}

fn moments_of(points: &Value, dtype: &str) -> Moments {
    let pts = points.as_array().unwrap();
    if dtype == "int32" {
        let p: Vec<PixelPoint> = pts
            .iter()
            .map(|p| PixelPoint::new(p[0].as_i64().unwrap() as i32, p[1].as_i64().unwrap() as i32))
            .collect();
        polygon_moments(&p)
    } else {
        assert_eq!(dtype, "float32");
        let p: Vec<Point> = pts
            .iter()
            .map(|p| Point::new(f(&p[0]) as f32 as f64, f(&p[1]) as f32 as f64))
            .collect();
        polygon_moments_f64(&p)
    }
}

/// Compares all 24 moments with the README tolerance; `only` restricts to a key subset.
fn check_moments(
    what: &str,
    got: &Moments,
    expected: &Value,
    coord_max: f64,
    only: Option<&[&str]>,
) {
    let keys = [
        "m00", "m10", "m01", "m20", "m11", "m02", "m30", "m21", "m12", "m03", "mu20", "mu11",
        "mu02", "mu30", "mu21", "mu12", "mu03", "nu20", "nu11", "nu02", "nu30", "nu21", "nu12",
        "nu03",
    ];
    let exp: Vec<f64> = expected.as_array().unwrap().iter().map(f).collect();
    let got = got.to_array();
    let m00 = exp[0];
    let l = coord_max.max(1.0);
    for k in 0..24 {
        if only.is_some_and(|o| !o.contains(&keys[k])) {
            continue;
        }
        let order = ORDERS[k];
        let floor = 1e-12 * m00.abs().max(1.0) * l.powi(order);
        let tol = if k >= 17 {
            1e-9 * exp[k].abs() + (floor / m00.abs().powf(1.0 + order as f64 / 2.0)).max(1e-12)
        } else {
            1e-9 * exp[k].abs() + floor
        };
        assert!(
            (got[k] - exp[k]).abs() <= tol,
            "{what} {}: got {} expected {} (tol {tol})",
            keys[k],
            got[k],
            exp[k]
        );
    }
}

fn check_hu(what: &str, got: &[f64; 7], expected: &Value) {
    for (i, e) in expected.as_array().unwrap().iter().enumerate() {
        let e = f(e);
        let tol = 1e-9 * e.abs() + 1e-12;
        assert!(
            (got[i] - e).abs() <= tol,
            "{what} h{}: got {} expected {e}",
            i + 1,
            got[i]
        );
    }
}

#[test]
fn contour_and_raster_moments_match_opencv() {
    let records = load("moments.json");
    assert_eq!(records.len(), 67);
    let mut n_raster = 0;
    for r in &records {
        let name = r["name"].as_str().unwrap();
        let input = &r["input"];
        let exp = &r["expected"];
        let dtype = input["dtype"].as_str().unwrap();
        let m = moments_of(&input["points"], dtype);
        let coord_max = input["points"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|p| [f(&p[0]).abs(), f(&p[1]).abs()])
            .fold(0.0, f64::max);
        let only: Option<Vec<&str>> = input.get("compare_only").map(|c| {
            c.as_array()
                .unwrap()
                .iter()
                .map(|k| k.as_str().unwrap())
                .collect()
        });
        check_moments(
            name,
            &m,
            &exp["contour_moments"],
            coord_max,
            only.as_deref(),
        );
        if only.is_none() {
            check_hu(name, &hu_moments(&m), &exp["contour_hu"]);
        }
        if let Some(comp) = input.get("component") {
            let rows = comp.as_array().unwrap();
            let (h, w) = (rows.len(), rows[0].as_array().unwrap().len());
            let mask = Array2::from_shape_fn((h, w), |(y, x)| rows[y][x].as_i64().unwrap() != 0);
            let rm = raster_moments(mask.view());
            let rmax = (w.max(h) - 1) as f64;
            check_moments(
                &format!("{name} raster"),
                &rm,
                &exp["raster_moments"],
                rmax,
                None,
            );
            check_hu(
                &format!("{name} raster"),
                &hu_moments(&rm),
                &exp["raster_hu"],
            );
            n_raster += 1;
        }
    }
    assert_eq!(n_raster, 48);
}

#[test]
fn shape_distances_match_opencv() {
    let records = load("match_shapes.json");
    assert_eq!(records.len(), 36);
    let mut n_max = 0;
    for r in &records {
        let name = r["name"].as_str().unwrap();
        let input = &r["input"];
        let exp = &r["expected"];
        let a = shape_descriptor(&moments_of(&input["a"], input["a_dtype"].as_str().unwrap()));
        let b = shape_descriptor(&moments_of(&input["b"], input["b_dtype"].as_str().unwrap()));
        if name != "square_10__square_offset_10000" {
            check_hu(&format!("{name} a"), &a.hu, &exp["hu_a"]);
            check_hu(&format!("{name} b"), &b.hu, &exp["hu_b"]);
        }
        for (key, metric) in [
            ("I1", ShapeMetric::I1),
            ("I2", ShapeMetric::I2),
            ("I3", ShapeMetric::I3),
        ] {
            // Use OpenCV's own Hu vectors so the distance formula is tested on exact inputs,
            // and ours to test the whole chain.
            let parse = |v: &Value| {
                let h: Vec<f64> = v.as_array().unwrap().iter().map(f).collect();
                rocktrack_core::ShapeDescriptor {
                    hu: h.try_into().unwrap(),
                }
            };
            let (oa, ob) = (parse(&exp["hu_a"]), parse(&exp["hu_b"]));
            let from_opencv_hu = shape_distance(&oa, &ob, metric, DegenerateRule::OpenCv4);
            let ours = shape_distance(&a, &b, metric, DegenerateRule::OpenCv4);
            match &exp[key] {
                Value::String(s) => {
                    assert_eq!(s, "max", "{name} {key}");
                    assert_eq!(from_opencv_hu, ShapeDistance::Incomparable, "{name} {key}");
                    assert_eq!(ours, ShapeDistance::Incomparable, "{name} {key}");
                    // OpenCV 2.4 had no degenerate rule: every term is skipped, so 0.
                    assert_eq!(
                        shape_distance(&a, &b, metric, DegenerateRule::OpenCv2),
                        ShapeDistance::Value(0.0),
                        "{name} {key}"
                    );
                    n_max += 1;
                }
                v => {
                    let e = v.as_f64().unwrap();
                    let tol = |rel: f64| rel * e.abs() + 1e-15;
                    let x = from_opencv_hu
                        .value()
                        .unwrap_or_else(|| panic!("{name} {key}"));
                    assert!(
                        (x - e).abs() <= tol(1e-12),
                        "{name} {key} (opencv hu): {x} vs {e}"
                    );
                    // The offset square: OpenCV's own cancellation noise is the whole answer
                    // (README: I1 = 2.7e-9); only the distance from OpenCV's Hu is comparable.
                    if name != "square_10__square_offset_10000" {
                        let y = ours.value().unwrap_or_else(|| panic!("{name} {key}"));
                        assert!((y - e).abs() <= tol(1e-9), "{name} {key}: {y} vs {e}");
                    }
                }
            }
        }
    }
    assert!(n_max >= 3, "{n_max}");
}

/// The test vectors of spec §2.7, checked to the digits printed there.
#[test]
fn spec_2_7_vectors() {
    let p = |x, y| PixelPoint::new(x, y);
    let a = polygon_moments(&[p(0, 0), p(0, 40), p(60, 40), p(60, 0)]);
    let b = polygon_moments(&[p(0, 0), p(0, 30), p(40, 0)]);
    let c = polygon_moments(&[
        p(0, 0),
        p(0, 10),
        p(30, 10),
        p(30, 20),
        p(0, 20),
        p(0, 30),
        p(40, 30),
        p(40, 0),
    ]);
    assert_eq!(a.m00, 2400.0);
    assert_eq!(b.m00, 600.0);
    let close = |x: f64, y: f64, digits: f64| {
        assert!(
            (x - y).abs() <= 0.5 * 10f64.powf(-digits) * y.abs().max(1e-300) * 10.0,
            "{x} vs {y}"
        )
    };
    let ha = hu_moments(&a);
    close(ha[0], 0.1805556, 6.0);
    close(ha[1], 0.004822531, 6.0);
    // h1 and h2 of a rectangle in closed form: (a² + b²)/(12ab) and ((a² − b²)/(12ab))².
    assert!((ha[0] - (60.0f64.powi(2) + 40.0f64.powi(2)) / (12.0 * 2400.0)).abs() < 1e-15);
    assert!(
        (ha[1] - ((60.0f64.powi(2) - 40.0f64.powi(2)) / (12.0 * 2400.0)).powi(2)).abs() < 1e-15
    );
    let hb = hu_moments(&b);
    for (got, want) in hb.iter().zip([
        0.2314815,
        0.01654664,
        0.006026774,
        5.398059e-4,
        6.102161e-7,
        2.690092e-5,
        -7.586919e-7,
    ]) {
        close(*got, want, 6.0);
    }
    let d = |x: &Moments, y: &Moments, m| {
        shape_distance(
            &shape_descriptor(x),
            &shape_descriptor(y),
            m,
            DegenerateRule::default(),
        )
        .value()
        .unwrap()
    };
    use ShapeMetric::{I1, I2, I3};
    for (x, y, want) in [
        (&a, &b, [0.358161, 0.643340, 0.231117]),
        (&a, &c, [0.439700, 0.463468, 0.225108]),
        (&b, &c, [0.609624, 3.795032, 1.036715]),
    ] {
        for (m, w) in [I1, I2, I3].into_iter().zip(want) {
            assert!(
                (d(x, y, m) - w).abs() <= 5e-7,
                "{m:?}: {} vs {w}",
                d(x, y, m)
            );
        }
    }
    // Reversing a contour leaves the Hu moments unchanged.
    let rev = polygon_moments(&[p(60, 0), p(60, 40), p(0, 40), p(0, 0)]);
    assert_eq!(hu_moments(&rev), ha);
    assert_eq!(ShapeMetric::default(), I1);
    assert_eq!(DegenerateRule::default(), DegenerateRule::OpenCv4);
}

#[test]
fn degenerate_rule_both_ways() {
    let zero = rocktrack_core::ShapeDescriptor { hu: [0.0; 7] };
    let tiny = rocktrack_core::ShapeDescriptor {
        hu: [1e-30, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    };
    let m = ShapeMetric::I1;
    assert_eq!(
        shape_distance(&zero, &zero, m, DegenerateRule::OpenCv4),
        ShapeDistance::Value(0.0)
    );
    assert_eq!(
        shape_distance(&zero, &tiny, m, DegenerateRule::OpenCv4),
        ShapeDistance::Incomparable
    );
    assert_eq!(
        shape_distance(&tiny, &zero, m, DegenerateRule::OpenCv4),
        ShapeDistance::Incomparable
    );
    assert_eq!(
        shape_distance(&tiny, &zero, m, DegenerateRule::OpenCv2),
        ShapeDistance::Value(0.0)
    );
    assert_eq!(ShapeDistance::Incomparable.to_opencv(), f64::MAX);
}
