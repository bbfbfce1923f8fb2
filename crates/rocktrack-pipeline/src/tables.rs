//! Tables 1 and 2 of the paper, ours beside theirs, as Markdown-compatible plain text.

use std::fmt::Write as _;

use crate::experiment::{Experiment, ExperimentResult, Scores};

/// Reads one column's value from a row's scores.
type Column = (&'static str, fn(&Scores) -> Option<f64>);

/// Columns of the paper's tables, then the modern metrics.
const COLUMNS: [Column; 11] = [
    ("N-MODA", |s| s.n_moda),
    ("MOTA", |s| s.mota),
    ("Avg Tp/Img", |s| s.avg_tp),
    ("Avg Fp/Img", |s| s.avg_fp),
    ("Avg Fn/Img", |s| s.avg_fn),
    ("Avg Objs/Img", |s| s.avg_objs),
    ("Miss rate", |s| s.miss_rate),
    ("TPR", |s| s.tpr),
    ("CLEAR MOTA", |s| s.clear_mota),
    ("IDF1", |s| s.idf1),
    ("HOTA", |s| s.hota),
];

/// Renders Table 1 (saliency), Table 2 (shape) and the other experiments. Each paper row shows
/// our numbers and, beneath them, the paper's.
pub fn render_tables(results: &[(Experiment, ExperimentResult)]) -> String {
    let mut out = String::new();
    for (table, title) in [
        (
            Some(1),
            "Table 1: saliency pipeline (Itti-Koch-Niebur + Otsu + k-NN tracking)",
        ),
        (
            Some(2),
            "Table 2: shape pipeline (percentile blobs + Hu-moment I1 tracking)",
        ),
        (None, "Other experiments (real images, pans)"),
    ] {
        let rows: Vec<_> = results
            .iter()
            .filter(|(e, _)| e.spec.table == table)
            .collect();
        if rows.is_empty() {
            continue;
        }
        let _ = writeln!(out, "\n### {title}\n");
        let mut header = String::from("| Dataset | Source | Frames |");
        let mut rule = String::from("|---|---|---:|");
        for (name, _) in COLUMNS {
            let _ = write!(header, " {name} |");
            rule.push_str("---:|");
        }
        let _ = writeln!(out, "{header}\n{rule}");
        for (exp, res) in rows {
            let label = exp.spec.row.clone().unwrap_or_else(|| exp.name.clone());
            let _ = writeln!(
                out,
                "| {label} | rocktrack | {} |{}",
                res.n_frames,
                cells(&res.scores)
            );
            if let Some(paper) = &exp.spec.paper {
                let _ = writeln!(out, "| {label} | paper | |{}", cells(paper));
            }
        }
    }
    out
}

fn cells(s: &Scores) -> String {
    COLUMNS
        .iter()
        .map(|(_, get)| match get(s) {
            Some(v) if v.is_finite() => format!(" {v:.2} |"),
            Some(_) => " nan |".to_string(),
            None => " – |".to_string(),
        })
        .collect()
}
