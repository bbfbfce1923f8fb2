//! Parity with OpenCV 5.1.0 (`fixtures/opencv/{pyramid,resize,filter}.json`, copied from the
//! team's OpenCV parity vectors; see `fixtures/README.md`). Our `f32` results are compared with
//! OpenCV's `dst_f32` at the tolerances recommended by the vectors' README, `|a − b| ≤ tol`:
//!
//! * `pyrDown` and `INTER_LINEAR` resize: `tol = 1e-6 · max(1, |b|)`;
//! * `INTER_NEAREST` resize: exact;
//! * `sepFilter2D` and `filter2D`: `tol = 2e-6 · S · X`, `S` the kernel's L1 norm (1 for the
//!   binomial, `l1_norm` of each Gabor kernel), `X = max |src|` (at least 1). A zero-mean
//!   kernel on a flat patch returns pure rounding noise, hence the absolute form;
//! * the Gabor energy `|even| + |odd|`: the sum of the two filter tolerances;
//! * our Gabor kernels against the `f64` kernels of `meta.gabor`: `1e-7` (f32 rounding).
//!
//! Each test also prints the worst `error / tolerance` ratio it saw (`--nocapture`).

use ndarray::Array2;
use rocktrack_core::Plane;
use rocktrack_pyramid::{
    Border, GaborPair, GaborParams, Interpolation, Kernel1d, Kernel2d, Pyramid, convolve_separable,
    filter_2d, gabor_energy, pyr_down, resize,
};
use serde_json::Value;

fn load(name: &str) -> Value {
    let path = format!(
        "{}/../../fixtures/opencv/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn num(v: &Value) -> f64 {
    match v {
        Value::Number(n) => n.as_f64().expect("number"),
        Value::String(s) if s == "nan" => f64::NAN,
        Value::String(s) if s == "inf" => f64::INFINITY,
        Value::String(s) if s == "-inf" => f64::NEG_INFINITY,
        other => panic!("not a number: {other}"),
    }
}

/// A `[height][width]` nested list as a plane (values are exact f32 or shortest f32 decimals).
fn plane(v: &Value) -> Plane {
    let rows = v.as_array().expect("rows");
    let h = rows.len();
    let w = rows[0].as_array().expect("row").len();
    let data: Vec<f32> = rows
        .iter()
        .flat_map(|r| r.as_array().expect("row").iter().map(|x| num(x) as f32))
        .collect();
    Plane::from_shape_vec((h, w), data).expect("rectangular")
}

fn max_abs(p: &Plane) -> f32 {
    p.iter().fold(1.0f32, |m, v| m.max(v.abs()))
}

/// The largest absolute difference seen by any [`check`] (reported with `--nocapture`).
static MAX_ABS_BITS: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

fn note_abs(err: f32) {
    // Non-negative floats order like their bit patterns.
    MAX_ABS_BITS.fetch_max(err.to_bits(), std::sync::atomic::Ordering::Relaxed);
}

fn max_abs_seen() -> f32 {
    f32::from_bits(MAX_ABS_BITS.load(std::sync::atomic::Ordering::Relaxed))
}

/// Asserts `|a − b| ≤ tol(b)` everywhere; returns the worst error / tolerance ratio.
#[track_caller]
fn check(what: &str, got: &Plane, want: &Plane, tol: impl Fn(f32) -> f32) -> f32 {
    assert_eq!(got.dim(), want.dim(), "{what}: shape");
    let mut worst = 0.0f32;
    for ((idx, &a), &b) in got.indexed_iter().zip(want) {
        let t = tol(b);
        let err = (a - b).abs();
        note_abs(err);
        assert!(
            err <= t,
            "{what} at {idx:?}: got {a}, OpenCV {b}, |diff| {err} > tol {t}"
        );
        if t > 0.0 {
            worst = worst.max(err / t);
        }
    }
    worst
}

fn rel_1e6(b: f32) -> f32 {
    1e-6 * b.abs().max(1.0)
}

#[test]
fn pyr_down_matches_opencv() {
    let data = load("pyramid.json");
    let mut worst = 0.0f32;
    let mut n_records = 0;
    for rec in data["records"].as_array().unwrap() {
        let name = rec["name"].as_str().unwrap();
        let src = plane(&rec["input"]["src"]);
        match rec["input"]["call"].as_str().unwrap() {
            "pyrDown" => {
                let want = plane(&rec["expected"]["dst_f32"]);
                let got = pyr_down(src.view());
                worst = worst.max(check(name, &got, &want, rel_1e6));
            }
            "buildPyramid" => {
                let levels = rec["expected"]["levels"].as_array().unwrap();
                let maxlevel = rec["input"]["maxlevel"].as_u64().unwrap() as usize;
                let pyr = Pyramid::gaussian(src.view(), maxlevel + 1);
                assert_eq!(pyr.n_levels(), levels.len() + 1);
                assert_eq!(pyr.level(0), src.view());
                for lev in levels {
                    let k = lev["level"].as_u64().unwrap() as usize;
                    let want = plane(&lev["dst_f32"]);
                    let got = pyr.level(k).to_owned();
                    worst = worst.max(check(&format!("{name} level {k}"), &got, &want, rel_1e6));
                }
            }
            other => panic!("unexpected call {other}"),
        }
        n_records += 1;
    }
    assert_eq!(n_records, 19);
    println!(
        "pyrDown: worst error/tolerance {worst:.3}; largest |diff| of any test so far {:e}",
        max_abs_seen()
    );
}

#[test]
fn resize_matches_opencv() {
    let data = load("resize.json");
    let (mut worst, mut n_linear, mut n_nearest) = (0.0f32, 0, 0);
    for rec in data["records"].as_array().unwrap() {
        let name = rec["name"].as_str().unwrap();
        let input = &rec["input"];
        let src = plane(&input["src"]);
        let dsize = input["dsize"].as_array().unwrap();
        let (w, h) = (
            dsize[0].as_u64().unwrap() as usize,
            dsize[1].as_u64().unwrap() as usize,
        );
        match input["interpolation"].as_str().unwrap() {
            "INTER_LINEAR" => {
                let got = resize(src.view(), (h, w), Interpolation::Bilinear);
                let want = plane(&rec["expected"]["dst_f32"]);
                worst = worst.max(check(name, &got, &want, rel_1e6));
                n_linear += 1;
            }
            "INTER_NEAREST" => {
                let got = resize(src.view(), (h, w), Interpolation::Nearest);
                let want = plane(&rec["expected"]["dst"]);
                check(name, &got, &want, |_| 0.0);
                // The source index tables, checked through a plane of distinct values.
                let (sh, sw) = src.dim();
                let ids = Plane::from_shape_fn((sh, sw), |(y, x)| (y * sw + x) as f32);
                let picked = resize(ids.view(), (h, w), Interpolation::Nearest);
                let sx = rec["expected"]["src_x"].as_array().unwrap();
                let sy = rec["expected"]["src_y"].as_array().unwrap();
                for ((y, x), &v) in picked.indexed_iter() {
                    let want =
                        sy[y].as_u64().unwrap() as usize * sw + sx[x].as_u64().unwrap() as usize;
                    assert_eq!(v as usize, want, "{name} at ({y}, {x})");
                }
                n_nearest += 1;
            }
            other => panic!("unexpected interpolation {other}"),
        }
    }
    assert_eq!((n_linear, n_nearest), (15, 14));
    println!(
        "resize INTER_LINEAR: worst error/tolerance {worst:.3}; largest |diff| of any test so far {:e}",
        max_abs_seen()
    );
}

/// The Gabor kernels of `meta.gabor` as `(theta_deg, phase_deg, l1_norm, f64 taps)`.
fn gabor_meta(data: &Value) -> Vec<(f32, f32, f64, Array2<f64>)> {
    data["meta"]["gabor"]["kernels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| {
            let rows = k["kernel"].as_array().unwrap();
            let n = rows.len();
            let taps = Array2::from_shape_fn((n, n), |(i, j)| num(&rows[i][j]));
            (
                num(&k["theta_deg"]) as f32,
                num(&k["phase_deg"]) as f32,
                num(&k["l1_norm"]),
                taps,
            )
        })
        .collect()
}

#[test]
fn gabor_kernels_match_the_reference_definition() {
    let data = load("filter.json");
    let meta = &data["meta"]["gabor"];
    assert_eq!(num(&meta["period"]) as f32, 7.0);
    assert_eq!(meta["size"].as_u64(), Some(9));
    let kernels = gabor_meta(&data);
    assert_eq!(kernels.len(), 8);
    for (theta, phase, _, want) in kernels {
        let pair = GaborPair::new(&GaborParams::with_theta(theta)).unwrap();
        let got = if phase == 0.0 {
            pair.even()
        } else {
            pair.odd()
        };
        for (a, b) in got.taps().iter().zip(&want) {
            assert!(
                (f64::from(*a) - b).abs() <= 1e-7,
                "theta {theta} phase {phase}: {a} vs {b}"
            );
        }
    }
}

#[test]
fn filters_match_opencv() {
    let data = load("filter.json");
    let binomial: Vec<f32> = data["meta"]["binomial5"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| num(v) as f32)
        .collect();
    assert_eq!(binomial, Kernel1d::binomial5().taps());
    let kernels = gabor_meta(&data);
    let (mut worst_sep, mut worst_2d, mut worst_energy) = (0.0f32, 0.0f32, 0.0f32);
    let mut n_records = 0;
    for rec in data["records"].as_array().unwrap() {
        let name = rec["name"].as_str().unwrap();
        let src = plane(&rec["input"]["src"]);
        let x = max_abs(&src);
        match rec["input"]["call"].as_str().unwrap() {
            "sepFilter2D" => {
                let k = Kernel1d::binomial5();
                let got = convolve_separable(src.view(), &k, &k, Border::Reflect101);
                let want = plane(&rec["expected"]["dst_f32"]);
                worst_sep = worst_sep.max(check(name, &got, &want, |_| 2e-6 * x));
            }
            "filter2D" => {
                let responses = rec["expected"]["responses"].as_array().unwrap();
                assert_eq!(responses.len(), kernels.len());
                let mut by_theta: Vec<(f32, Option<Plane>, Option<Plane>, f32)> = Vec::new();
                for (resp, (theta, phase, l1, taps)) in responses.iter().zip(&kernels) {
                    assert_eq!(num(&resp["theta_deg"]) as f32, *theta);
                    assert_eq!(num(&resp["phase_deg"]) as f32, *phase);
                    let k = Kernel2d::new(taps.mapv(|v| v as f32)).unwrap();
                    let got = filter_2d(src.view(), &k, Border::Reflect101);
                    let want = plane(&resp["dst_f32"]);
                    let tol = 2e-6 * *l1 as f32 * x;
                    let what = format!("{name} theta {theta} phase {phase}");
                    worst_2d = worst_2d.max(check(&what, &got, &want, |_| tol));
                    let slot = match by_theta.iter().position(|e| e.0 == *theta) {
                        Some(i) => i,
                        None => {
                            by_theta.push((*theta, None, None, 0.0));
                            by_theta.len() - 1
                        }
                    };
                    let entry = &mut by_theta[slot];
                    entry.3 += tol;
                    if *phase == 0.0 {
                        entry.1 = Some(want);
                    } else {
                        entry.2 = Some(want);
                    }
                }
                for (theta, even, odd, tol) in by_theta {
                    let (even, odd) = (even.unwrap(), odd.unwrap());
                    let want = Plane::from_shape_fn(even.dim(), |i| even[i].abs() + odd[i].abs());
                    let pair = GaborPair::new(&GaborParams::with_theta(theta)).unwrap();
                    let got = gabor_energy(src.view(), &pair, Border::Reflect101);
                    let what = format!("{name} energy theta {theta}");
                    worst_energy = worst_energy.max(check(&what, &got, &want, |_| tol));
                }
            }
            other => panic!("unexpected call {other}"),
        }
        n_records += 1;
    }
    assert_eq!(n_records, 10);
    println!(
        "sepFilter2D worst {worst_sep:.3}, filter2D worst {worst_2d:.3}, Gabor energy worst {worst_energy:.3} (error/tolerance); largest |diff| of any test so far {:e}",
        max_abs_seen()
    );
}
