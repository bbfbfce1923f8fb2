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

/// Columns of the real-image experiments: detection metrics (recall at IoU 0.2 and 0.5)
/// and, for pans, tracking metrics.
const OTHER_COLUMNS: [Column; 9] = [
    ("N-MODA", |s| s.n_moda),
    ("Avg Tp/Img", |s| s.avg_tp),
    ("Avg Fp/Img", |s| s.avg_fp),
    ("Avg Fn/Img", |s| s.avg_fn),
    ("Recall@0.2", |s| s.tpr_aggregate),
    ("Recall@0.5", |s| s.recall_05),
    ("MOTA", |s| s.mota),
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
        let columns: &[Column] = if table.is_some() {
            &COLUMNS
        } else {
            &OTHER_COLUMNS
        };
        let mut header = String::from("| Dataset | Source | Frames |");
        let mut rule = String::from("|---|---|---:|");
        for (name, _) in columns {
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
                cells(columns, &res.scores)
            );
            if let Some(paper) = &exp.spec.paper {
                let _ = writeln!(out, "| {label} | paper | |{}", cells(columns, paper));
            }
        }
    }
    out
}

fn cells(columns: &[Column], s: &Scores) -> String {
    columns
        .iter()
        .map(|(_, get)| match get(s) {
            Some(v) if v.is_finite() => format!(" {v:.2} |"),
            Some(_) => " nan |".to_string(),
            None => " – |".to_string(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::Timings;

    fn result(scores: Scores) -> ExperimentResult {
        ExperimentResult {
            n_frames: 2,
            dim: (4, 4),
            scores,
            frames: Vec::new(),
            gt: Vec::new(),
            dataset: "d".into(),
            timings: Timings::default(),
            sweep: Vec::new(),
        }
    }

    #[test]
    fn paper_rows_sit_under_ours_in_their_table() {
        let text = "table = 2\nrow = \"Lab\"\n[dataset]\nkind = \"synth\"\npreset = \"lab\"\n[paper]\nn_moda = 0.75\n";
        let exp = Experiment::from_toml_str(text, Path::new("shape-lab.toml")).unwrap();
        let ours = Scores {
            n_moda: Some(0.5),
            mota: Some(f64::NAN),
            ..Scores::default()
        };
        let out = render_tables(&[(exp, result(ours))]);
        assert!(out.contains("Table 2"), "{out}");
        assert!(!out.contains("Table 1"), "{out}");
        let lines: Vec<&str> = out.lines().filter(|l| l.starts_with("| Lab")).collect();
        assert_eq!(lines.len(), 2, "{out}");
        assert!(
            lines[0].starts_with("| Lab | rocktrack | 2 | 0.50 | nan |"),
            "{}",
            lines[0]
        );
        assert!(
            lines[1].starts_with("| Lab | paper | | 0.75 | – |"),
            "{}",
            lines[1]
        );
    }

    #[test]
    fn other_experiments_show_recall_at_two_thresholds() {
        let text = "[dataset]\nkind = \"mot\"\npath = \"x\"\n";
        let exp = Experiment::from_toml_str(text, Path::new("real.toml")).unwrap();
        let s = Scores {
            tpr_aggregate: Some(0.8),
            recall_05: Some(0.4),
            ..Scores::default()
        };
        let out = render_tables(&[(exp, result(s))]);
        assert!(out.contains("Recall@0.5"), "{out}");
        assert!(out.contains("| 0.80 | 0.40 |"), "{out}");
    }
}
