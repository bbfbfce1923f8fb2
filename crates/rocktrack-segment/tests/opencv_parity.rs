//! Parity with OpenCV 5.1 vectors (`fixtures/opencv/{otsu,percentile,gray,components}.json`;
//! tolerances of `fixtures/opencv` README: levels, counts and stats exact, centroids 1e-9).

use ndarray::Array2;
use serde_json::Value;

use rocktrack_core::RgbFrame;
use rocktrack_segment::{
    Connectivity, Histogram, PercentileLevels, TailFraction, ThresholdMode, binarize,
    binarize_above, connected_components, grey_u8_from_rgb, otsu_level, otsu_mask,
    percentile_levels,
};

fn records(file: &str) -> Vec<Value> {
    let path = format!(
        "{}/../../fixtures/opencv/{file}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let v: Value = serde_json::from_str(&text).unwrap();
    v["records"].as_array().unwrap().clone()
}

fn u64_of(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not an integer: {v}"))
}

fn image_u8(v: &Value) -> Array2<u8> {
    let rows = v.as_array().unwrap();
    let h = rows.len();
    let w = rows[0].as_array().unwrap().len();
    Array2::from_shape_fn((h, w), |(y, x)| u8::try_from(u64_of(&rows[y][x])).unwrap())
}

fn histogram(v: &Value) -> Histogram {
    let mut c = [0u64; 256];
    for (slot, x) in c.iter_mut().zip(v.as_array().unwrap()) {
        *slot = u64_of(x);
    }
    Histogram::from_counts(c)
}

#[test]
fn otsu_matches_opencv() {
    let recs = records("otsu.json");
    assert_eq!(recs.len(), 18);
    for r in &recs {
        let name = r["name"].as_str().unwrap();
        let hist = histogram(&r["input"]["histogram"]);
        let level = otsu_level(&hist);
        let expected = u64_of(&r["expected"]["threshold"]);
        let ties: Vec<u64> = r["exact"]["near_tie_levels"]
            .as_array()
            .unwrap()
            .iter()
            .map(u64_of)
            .collect();
        if ties.is_empty() {
            assert_eq!(u64::from(level), expected, "{name}");
        } else {
            assert!(
                ties.contains(&u64::from(level)),
                "{name}: {level} not in {ties:?}"
            );
        }
        let n_fg: u64 = hist.counts()[usize::from(level) + 1..].iter().sum();
        if u64::from(level) == expected {
            assert_eq!(n_fg, u64_of(&r["expected"]["foreground_count"]), "{name}");
        }
        if let Some(img) = r["input"].get("image") {
            let img = image_u8(img);
            assert_eq!(Histogram::from_u8(img.view()), hist, "{name}: histogram");
            let fg = binarize_above(img.view(), level);
            assert_eq!(fg.iter().filter(|&&b| b).count() as u64, n_fg, "{name}");
            // The guarded form empties exactly the constant images.
            let guarded = otsu_mask(img.view());
            assert_eq!(guarded.level, level);
            if hist.is_flat() {
                assert!(guarded.mask.iter().all(|&b| !b), "{name}");
            } else {
                assert_eq!(guarded.mask, fg, "{name}");
            }
        }
    }
}

#[test]
fn percentile_levels_match_numpy() {
    let recs = records("percentile.json");
    assert_eq!(recs.len(), 10);
    let mut n_checked = 0;
    for r in &recs {
        let name = r["name"].as_str().unwrap();
        let hist = histogram(&r["input"]["histogram"]);
        let img = image_u8(&r["input"]["image"]);
        assert_eq!(Histogram::from_u8(img.view()), hist, "{name}");
        for e in r["expected"]["results"].as_array().unwrap() {
            let h = e["H"].as_str().unwrap();
            let tail = TailFraction::from_decimal(h).unwrap();
            assert_eq!(
                tail.tail_count(hist.total()),
                u64_of(&e["k"]),
                "{name} H={h}"
            );
            let levels = percentile_levels(&hist, tail);
            let want = PercentileLevels {
                t0: u8::try_from(u64_of(&e["t0"])).unwrap(),
                t1: u8::try_from(u64_of(&e["t1"])).unwrap(),
            };
            assert_eq!(levels, want, "{name} H={h}");
            assert_eq!(levels.is_degenerate(), e["degenerate"].as_bool().unwrap());
            let count = |m: ThresholdMode| {
                binarize(img.view(), levels, m)
                    .iter()
                    .filter(|&&b| b)
                    .count() as u64
            };
            assert_eq!(
                count(ThresholdMode::BothTails),
                u64_of(&e["foreground_count"])
            );
            // Single tails: the guard empties them too when degenerate.
            let guard = |n: u64| if levels.is_degenerate() { 0 } else { n };
            assert_eq!(
                count(ThresholdMode::DarkTail),
                guard(u64_of(&e["dark_count"]))
            );
            assert_eq!(
                count(ThresholdMode::BrightTail),
                guard(u64_of(&e["bright_count"]))
            );
            if !levels.is_degenerate() {
                let no_guard = u64_of(&e["foreground_count_no_guard"]);
                assert_eq!(count(ThresholdMode::BothTails), no_guard, "{name} H={h}");
            }
            n_checked += 1;
        }
    }
    assert_eq!(n_checked, 50);
}

#[test]
fn grey_matches_cvtcolor() {
    let recs = records("gray.json");
    assert_eq!(recs.len(), 5);
    for r in &recs {
        let name = r["name"].as_str().unwrap();
        let rgb = r["input"]["rgb"].as_array().unwrap();
        let (h, w) = (rgb.len(), rgb[0].as_array().unwrap().len());
        let plane = |c: usize| Array2::from_shape_fn((h, w), |(y, x)| u64_of(&rgb[y][x][c]) as f32);
        let frame = RgbFrame::new(plane(0), plane(1), plane(2)).unwrap();
        assert_eq!(
            grey_u8_from_rgb(&frame),
            image_u8(&r["expected"]["gray"]),
            "{name}"
        );
    }
}

#[test]
fn components_match_opencv() {
    let recs = records("components.json");
    assert_eq!(recs.len(), 31);
    for r in &recs {
        let name = r["name"].as_str().unwrap();
        let raw = image_u8(&r["input"]["mask"]);
        let mask = raw.map(|&v| v != 0);
        for (key, conn) in [
            ("connectivity_4", Connectivity::Four),
            ("connectivity_8", Connectivity::Eight),
        ] {
            let exp = &r["expected"][key];
            let c = connected_components(mask.view(), conn);
            let want = exp["components"].as_array().unwrap();
            assert_eq!(
                c.blobs.len() + 1,
                u64_of(&exp["n_labels"]) as usize,
                "{name} {key}"
            );
            for (i, (b, e)) in c.blobs.iter().zip(want).enumerate() {
                let ctx = format!("{name} {key} blob {i}");
                assert_eq!(b.label as usize, i + 1, "{ctx}");
                let fp = [u64_of(&e["first_pixel"][0]), u64_of(&e["first_pixel"][1])];
                assert_eq!(
                    [b.first_pixel.x as u64, b.first_pixel.y as u64],
                    fp,
                    "{ctx}"
                );
                assert_eq!(b.area as u64, u64_of(&e["area"]), "{ctx}");
                let bb: Vec<f64> = (0..4).map(|k| u64_of(&e["bbox"][k]) as f64).collect();
                assert_eq!(
                    [b.bbox.x, b.bbox.y, b.bbox.width, b.bbox.height],
                    bb[..],
                    "{ctx}"
                );
                let cx = e["centroid"][0].as_f64().unwrap();
                let cy = e["centroid"][1].as_f64().unwrap();
                assert!(
                    (b.centroid.x - cx).abs() <= 1e-9,
                    "{ctx}: x {} vs {cx}",
                    b.centroid.x
                );
                assert!(
                    (b.centroid.y - cy).abs() <= 1e-9,
                    "{ctx}: y {} vs {cy}",
                    b.centroid.y
                );
                // The label image agrees with the stats: this label's pixels have the area.
                let n = c.labels.iter().filter(|&&l| l == b.label).count();
                assert_eq!(n, b.area, "{ctx}");
            }
            let bg = c.labels.iter().filter(|&&l| l == 0).count() as u64;
            assert_eq!(bg, u64_of(&exp["background"]["area"]), "{name} {key}");
        }
    }
}
