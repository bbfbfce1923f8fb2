//! `rocktrack eval` reports COCO average precision from the predictions' `conf` column: the
//! table's AP block and the JSON `ap` field, on small hand-computed sequences.

use std::path::{Path, PathBuf};

const GT: &str = "1,1,0,0,10,10,1,-1,-1,-1\n1,2,50,0,10,10,1,-1,-1,-1\n2,1,0,0,10,10,1,-1,-1,-1\n";
// By score: 0.9 hits GT 1 of frame 1 (IoU 0.82), 0.8 is far from everything, 0.6 overlaps
// frame 2's GT with IoU 0.4 (a hit at 0.2 only), 0.3 hits GT 2 of frame 1.
const PRED: &str = "1,7,1,0,10,10,0.9,-1,-1,-1\n1,8,200,0,10,10,0.8,-1,-1,-1\n\
                    1,9,50,0,10,10,0.3,-1,-1,-1\n2,7,0,0,10,4,0.6,-1,-1,-1\n";
// At IoU 0.2: precision 1 up to recall 1/3 (34 of 101 samples), then 3/4.
const AP_02: f64 = (34.0 + 67.0 * 0.75) / 101.0;
// At IoU 0.5: precision 1 up to recall 1/3, then 1/2 up to recall 2/3 (33 samples).
const AP_05: f64 = (34.0 + 33.0 * 0.5) / 101.0;

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("eval-ap")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn eval(args: &[&str]) -> String {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rocktrack"))
        .arg("eval")
        .args(args)
        .output()
        .expect("run rocktrack");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn pair(d: &Path) -> (String, String) {
    std::fs::write(d.join("gt.txt"), GT).unwrap();
    std::fs::write(d.join("pred.txt"), PRED).unwrap();
    (
        d.join("gt.txt").to_str().unwrap().to_string(),
        d.join("pred.txt").to_str().unwrap().to_string(),
    )
}

#[test]
fn table_prints_ap_at_iou_and_half_with_recall_at_ten() {
    let d = dir("table");
    let (gt, pred) = pair(&d);
    let out = eval(&["--gt", &gt, "--pred", &pred]);
    let header = out
        .lines()
        .find(|l| l.starts_with("Sequence") && l.contains("AP@"))
        .unwrap_or_else(|| panic!("no AP table in {out}"));
    let cols: Vec<&str> = header.split('|').map(str::trim).collect();
    assert_eq!(
        cols,
        ["Sequence", "AP@0.2", "AP@0.5", "R@10@0.2", "R@10@0.5"]
    );
    let row = out.lines().rfind(|l| l.starts_with("gt ")).unwrap();
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(
        cells,
        ["gt", "0.8342", "0.5000", "1.0000", "0.6667"],
        "{out}"
    );
    // The AP family can be left out.
    let paper_only = eval(&["--gt", &gt, "--pred", &pred, "--metrics", "paper"]);
    assert!(!paper_only.contains("AP@"), "{paper_only}");
}

#[test]
fn json_has_an_ap_field() {
    let d = dir("json");
    let (gt, pred) = pair(&d);
    let out = eval(&["--gt", &gt, "--pred", &pred, "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // The evaluation report's own fields are still there.
    assert!(v["combined"]["paper"]["n_moda"].is_f64());
    let per_iou = &v["ap"]["sequences"][0]["per_iou"];
    assert_eq!(v["ap"]["sequences"][0]["name"], "gt");
    assert_eq!(per_iou[0]["iou"].as_f64(), Some(0.2));
    assert_eq!(per_iou[1]["iou"].as_f64(), Some(0.5));
    for (a, want, tp) in [(&per_iou[0], AP_02, 3), (&per_iou[1], AP_05, 2)] {
        assert!((a["ap"].as_f64().unwrap() - want).abs() < 1e-12, "{a}");
        assert_eq!(a["n_tp"].as_u64(), Some(tp));
        assert_eq!(a["n_gt"].as_u64(), Some(3));
        assert_eq!(a["precision"].as_array().unwrap().len(), 101);
        let scores: Vec<f64> = a["curve"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["score"].as_f64().unwrap())
            .collect();
        assert_eq!(scores, [0.9, 0.8, 0.6, 0.3]);
    }
    assert_eq!(
        per_iou[1]["recall_at"],
        serde_json::json!([[10, 2.0 / 3.0]])
    );
    assert_eq!(v["ap"]["combined"]["per_iou"], *per_iou);
    // --iou 0.5 evaluates 0.5 once.
    let half = eval(&[
        "--gt", &gt, "--pred", &pred, "--iou", "0.5", "--format", "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&half).unwrap();
    assert_eq!(
        v["ap"]["params"]["iou_thresholds"],
        serde_json::json!([0.5])
    );
    assert_eq!(
        v["ap"]["sequences"][0]["per_iou"].as_array().unwrap().len(),
        1
    );
    let no_ap = eval(&[
        "--gt",
        &gt,
        "--pred",
        &pred,
        "--metrics",
        "clear",
        "--format",
        "json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&no_ap).unwrap();
    assert!(v.get("ap").is_none());
}

#[test]
fn several_sequences_are_pooled_in_the_combined_row() {
    let root = dir("folders");
    let preds = root.join("pred");
    std::fs::create_dir_all(&preds).unwrap();
    for (name, gt, pred) in [
        ("a", GT, PRED),
        // One more rock, found with the highest score of all.
        (
            "b",
            "1,1,0,0,10,10,1,-1,-1,-1\n",
            "1,3,0,0,10,10,0.95,-1,-1,-1\n",
        ),
    ] {
        std::fs::create_dir_all(root.join(name).join("gt")).unwrap();
        std::fs::write(root.join(name).join("gt/gt.txt"), gt).unwrap();
        std::fs::write(preds.join(format!("{name}.txt")), pred).unwrap();
    }
    let (gt, pred) = (root.to_str().unwrap(), preds.to_str().unwrap());
    let out = eval(&["--gt", gt, "--pred", pred, "--format", "json"]);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let ap = |node: &serde_json::Value| node["per_iou"][0]["ap"].as_f64().unwrap();
    assert!((ap(&v["ap"]["sequences"][0]) - AP_02).abs() < 1e-12);
    assert!((ap(&v["ap"]["sequences"][1]) - 1.0).abs() < 1e-12);
    // Pooled at IoU 0.2 (4 GT): TP, TP, FP, TP, TP → precision 1 up to recall 0.5 (51
    // samples), then 4/5.
    assert!((ap(&v["ap"]["combined"]) - (51.0 + 50.0 * 0.8) / 101.0).abs() < 1e-12);
    let table = eval(&["--gt", gt, "--pred", pred]);
    let row = table.lines().rfind(|l| l.starts_with("COMBINED")).unwrap();
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(cells[1], format!("{:.4}", 91.0 / 101.0), "{table}");
}
