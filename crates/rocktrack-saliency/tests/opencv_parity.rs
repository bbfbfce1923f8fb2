//! Parity with the spec-default saliency references of `fixtures/opencv/saliency/` (a float64
//! transcription of spec §1.1–§1.7 using OpenCV's Otsu and labelling): Pearson ≥ 0.99 for S
//! and each conspicuity map, Otsu level within ±2, every reference ROI box matched one-to-one
//! at IoU ≥ 0.9, and the normalisation log row by row.

use std::path::Path;

use rocktrack_core::{BBox, Frame};
use rocktrack_io::{ReadOptions, read_frame};
use rocktrack_saliency::{NormTarget, SaliencyDetector, SaliencyParams};
use serde_json::Value;

const DIR: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../fixtures/opencv/saliency"
);

const FRAMES: [&str; 9] = [
    "terrain_512x384_000",
    "terrain_512x384_001",
    "terrain_512x384_002",
    "terrain_512x512_000",
    "terrain_512x512_001",
    "terrain_512x512_002",
    "terrain_640x480_000",
    "terrain_640x480_001",
    "terrain_640x480_002",
];

fn load(name: &str) -> (Frame, Value) {
    let json = std::fs::read_to_string(format!("{DIR}/{name}.json")).expect("reference json");
    let v: Value = serde_json::from_str(&json).expect("valid json");
    let frame = read_frame(
        Path::new(&format!(
            "{DIR}/{}",
            v["frame"].as_str().expect("frame path")
        )),
        &ReadOptions::default(),
    )
    .expect("decodable frame");
    (frame, v)
}

fn map_of(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("rows")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("row")
                .iter()
                .map(|x| x.as_f64().expect("number"))
                .collect()
        })
        .collect()
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

#[track_caller]
fn check_map(frame: &str, what: &str, ours: &rocktrack_core::Plane, reference: &Value) {
    let r = map_of(reference);
    assert_eq!(
        ours.dim(),
        (r.len(), r[0].len()),
        "{frame} {what}: map shape"
    );
    let a: Vec<f64> = ours.iter().map(|&v| f64::from(v)).collect();
    let b: Vec<f64> = r.into_iter().flatten().collect();
    let p = pearson(&a, &b);
    let max_b = b.iter().fold(0.0f64, |m, &v| m.max(v));
    let max_rel = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs() / max_b)
        .fold(0.0f64, f64::max);
    eprintln!("{frame} {what}: pearson {p:.6}, max diff / max {max_rel:.2e}");
    assert!(p >= 0.99, "{frame} {what}: pearson {p} < 0.99");
    // The README's float32 tolerance for these maps.
    assert!(
        max_rel <= 5e-3,
        "{frame} {what}: max difference {max_rel} of the map maximum"
    );
}

fn bbox_of(v: &Value) -> BBox {
    let b: Vec<f64> = v
        .as_array()
        .expect("bbox")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    BBox::new(b[0], b[1], b[2], b[3]).expect("valid box")
}

#[test]
fn spec_default_saliency_matches_reference_frames() {
    let params = SaliencyParams {
        keep_feature_maps: false,
        ..SaliencyParams::default()
    };
    let det = SaliencyDetector::new(params).expect("default params are valid");
    for name in FRAMES {
        let (frame, v) = load(name);
        let out = det.detect(&frame);
        let res = &out.result;

        // Level sizes, (width, height) in the reference.
        let sizes: Vec<(usize, usize)> = v["level_sizes"]
            .as_array()
            .expect("sizes")
            .iter()
            .map(|s| {
                (
                    s[1].as_u64().expect("h") as usize,
                    s[0].as_u64().expect("w") as usize,
                )
            })
            .collect();
        assert_eq!(res.level_dims, sizes, "{name}: level sizes");

        // The normalisation log, row by row: the number of local maxima and the factor
        // (M − m̄)² must agree, which localises any disagreement to one map.
        let log = v["normalization_log"].as_array().expect("log");
        let mut worst_factor = 0.0f64;
        assert_eq!(res.normalization_log.len(), log.len(), "{name}: log length");
        for (ours, row) in res.normalization_log.iter().zip(log) {
            let label = row[0].as_str().expect("label");
            assert_eq!(ours.target.label(), label, "{name}: log order");
            if let NormTarget::Feature { c, s, .. } = ours.target {
                assert_eq!(
                    (c as u64, s as u64),
                    (row[1].as_u64().expect("c"), row[2].as_u64().expect("s")),
                    "{name}: log order"
                );
            }
            let n_ref = row[3].as_u64().expect("n") as usize;
            let f_ref = row[5].as_f64().expect("factor");
            let f_rel = (ours.stats.factor - f_ref).abs() / f_ref.abs().max(1e-12);
            worst_factor = worst_factor.max(f_rel);
            assert!(
                ours.stats.n_maxima == n_ref && f_rel < 1e-4,
                "{name}: N({label} {:?}): ours n={} factor={} vs reference n={n_ref} factor={f_ref}",
                ours.target,
                ours.stats.n_maxima,
                ours.stats.factor
            );
        }

        eprintln!(
            "{name}: {} N() rows agree, worst factor rel diff {worst_factor:.1e}",
            log.len()
        );
        check_map(name, "I_bar", &res.intensity, &v["maps"]["I_bar"]);
        check_map(
            name,
            "C_bar",
            res.colour.as_ref().expect("colour frame"),
            &v["maps"]["C_bar"],
        );
        check_map(name, "O_bar", &res.orientation, &v["maps"]["O_bar"]);
        check_map(name, "S", &res.saliency, &v["maps"]["S"]);

        let t_ref = v["otsu_threshold"].as_i64().expect("otsu");
        let t = i64::from(out.rois.level);
        assert!((t - t_ref).abs() <= 2, "{name}: otsu {t} vs {t_ref}");
        let fg = out.rois.mask.iter().filter(|m| **m).count() as f64;
        let fg_ref = v["foreground_pixels"].as_f64().expect("fg");
        eprintln!(
            "{name}: otsu {t} (ref {t_ref}), foreground {fg} (ref {fg_ref}), blobs {} (ref {})",
            out.rois.detections.len(),
            v["blobs"].as_array().expect("blobs").len()
        );

        // The quantised map's histogram (what Otsu saw): pixels in different bins.
        let hist_ref: Vec<u64> = v["u8_histogram"]
            .as_array()
            .expect("histogram")
            .iter()
            .map(|c| c.as_u64().expect("count"))
            .collect();
        let mut hist = vec![0u64; 256];
        for &q in out.rois.u8_map.iter() {
            hist[q as usize] += 1;
        }
        let moved: u64 = hist
            .iter()
            .zip(&hist_ref)
            .map(|(a, b)| a.abs_diff(*b))
            .sum::<u64>()
            / 2;
        assert!(
            moved as usize * 1000 <= out.rois.u8_map.len(),
            "{name}: {moved} pixels quantised to another level"
        );

        // One-to-one matching of reference boxes at IoU ≥ 0.9.
        let blobs = v["blobs"].as_array().expect("blobs");
        assert_eq!(out.rois.detections.len(), blobs.len(), "{name}: blob count");
        let mut used = vec![false; out.rois.detections.len()];
        let mut worst_iou = 1.0f64;
        for b in blobs {
            let rb = bbox_of(&b["bbox"]);
            let best = out
                .rois
                .detections
                .iter()
                .enumerate()
                .filter(|(i, _)| !used[*i])
                .map(|(i, d)| (i, d.bbox.iou(&rb)))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            let (i, iou) = best.expect("an unmatched detection remains");
            assert!(iou >= 0.9, "{name}: reference box {rb:?} best IoU {iou}");
            worst_iou = worst_iou.min(iou);
            used[i] = true;
        }
        eprintln!("{name}: {moved} pixels on another u8 level, worst box IoU {worst_iou}");
    }
}
