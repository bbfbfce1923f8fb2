//! Tables 1 and 2 of the paper, ours beside theirs, as Markdown-compatible plain text.

use std::fmt::Write as _;

use crate::experiment::{DEFAULT_SOURCE, Experiment, ExperimentResult, PaperTable, Scores};

/// Reads one column's value from a row's scores.
type Column = (&'static str, fn(&Scores) -> Option<f64>);

/// Columns of the paper's tables, then the modern metrics and the ranked-detection AP.
const COLUMNS: [Column; 13] = [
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
    ("AP@0.2", |s| s.ap_02),
    ("AP@0.5", |s| s.ap_05),
];

/// Columns of the real-image experiments: detection metrics (recall at IoU 0.2 and 0.5,
/// recall@10 and AP of the ranked detections) and, for pans, tracking metrics.
const OTHER_COLUMNS: [Column; 12] = [
    ("N-MODA", |s| s.n_moda),
    ("Avg Tp/Img", |s| s.avg_tp),
    ("Avg Fp/Img", |s| s.avg_fp),
    ("Avg Fn/Img", |s| s.avg_fn),
    ("Recall@0.2", |s| s.tpr_aggregate),
    ("Recall@0.5", |s| s.recall_05),
    ("Recall@10", |s| s.recall_at_10),
    ("AP@0.2", |s| s.ap_02),
    ("AP@0.5", |s| s.ap_05),
    ("MOTA", |s| s.mota),
    ("IDF1", |s| s.idf1),
    ("HOTA", |s| s.hota),
];

/// Renders Table 1 (saliency), Table 2 (shape) and the other experiments.
///
/// An experiment appears in every table its `table` key names. In Tables 1–2 rows are grouped
/// by their `row` label (in order of first appearance); within a group the spec-default
/// experiments (Source [`DEFAULT_SOURCE`]) come first, each followed by the paper's numbers
/// when it has them, then the other sources (`authors' port`, `fused`, …) in input order.
/// Experiments without a table go to "Other experiments", in input order.
pub fn render_tables(results: &[(Experiment, ExperimentResult)]) -> String {
    let mut out = String::new();
    for table in PaperTable::ALL {
        let title = match table {
            PaperTable::Saliency => {
                "Table 1: saliency pipeline (Itti-Koch-Niebur + Otsu + k-NN tracking)"
            }
            PaperTable::Shape => {
                "Table 2: shape pipeline (percentile blobs + Hu-moment I1 tracking)"
            }
        };
        let rows: Vec<_> = results
            .iter()
            .filter(|(e, _)| e.spec.table.contains(&table))
            .collect();
        if rows.is_empty() {
            continue;
        }
        let mut labels: Vec<String> = Vec::new();
        for (exp, _) in &rows {
            let label = row_label(exp);
            if !labels.contains(&label) {
                labels.push(label);
            }
        }
        header(&mut out, title, &COLUMNS);
        for label in &labels {
            let mut group: Vec<_> = rows
                .iter()
                .filter(|(e, _)| row_label(e) == *label)
                .collect();
            // Stable: input order within the default sources and within the others.
            group.sort_by_key(|(e, _)| e.spec.source != DEFAULT_SOURCE);
            for (exp, res) in group {
                row(
                    &mut out,
                    label,
                    &exp.spec.source,
                    Some(res.n_frames),
                    &COLUMNS,
                    &res.scores,
                );
                if let Some(paper) = &exp.spec.paper {
                    row(&mut out, label, "paper", None, &COLUMNS, paper);
                }
            }
        }
    }
    let others: Vec<_> = results
        .iter()
        .filter(|(e, _)| e.spec.table.is_empty())
        .collect();
    if !others.is_empty() {
        header(
            &mut out,
            "Other experiments (real images, pans)",
            &OTHER_COLUMNS,
        );
        for (exp, res) in others {
            let label = row_label(exp);
            row(
                &mut out,
                &label,
                &exp.spec.source,
                Some(res.n_frames),
                &OTHER_COLUMNS,
                &res.scores,
            );
        }
    }
    out
}

fn row_label(exp: &Experiment) -> String {
    exp.spec.row.clone().unwrap_or_else(|| exp.name.clone())
}

fn header(out: &mut String, title: &str, columns: &[Column]) {
    let _ = writeln!(out, "\n### {title}\n");
    let mut header = String::from("| Dataset | Source | Frames |");
    let mut rule = String::from("|---|---|---:|");
    for (name, _) in columns {
        let _ = write!(header, " {name} |");
        rule.push_str("---:|");
    }
    let _ = writeln!(out, "{header}\n{rule}");
}

fn row(
    out: &mut String,
    label: &str,
    source: &str,
    frames: Option<usize>,
    columns: &[Column],
    scores: &Scores,
) {
    let frames = frames.map_or(" |".to_string(), |n| format!(" {n} |"));
    let _ = writeln!(
        out,
        "| {label} | {source} |{frames}{}",
        cells(columns, scores)
    );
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

    fn synth(name: &str, head: &str) -> Experiment {
        let text = format!("{head}\n[dataset]\nkind = \"synth\"\npreset = \"lab\"\n");
        Experiment::from_toml_str(&text, Path::new(name)).unwrap()
    }

    fn n_moda(v: f64) -> Scores {
        Scores {
            n_moda: Some(v),
            ap_02: Some(v / 2.0),
            ap_05: Some(v / 4.0),
            ..Scores::default()
        }
    }

    #[test]
    fn rows_group_by_dataset_with_sources_and_both_table_experiments() {
        let results = vec![
            // Input order as the CLI sorts file names: authors' port before the default.
            (
                synth(
                    "sal-lab-port.toml",
                    "table = 1\nrow = \"Lab\"\nsource = \"authors' port\"",
                ),
                result(n_moda(0.3)),
            ),
            (
                synth(
                    "sal-lab.toml",
                    "table = 1\nrow = \"Lab\"\n[paper]\nn_moda = 0.8",
                ),
                result(n_moda(0.4)),
            ),
            (
                synth("sal-pangu.toml", "table = 1\nrow = \"PANGU\""),
                result(n_moda(0.1)),
            ),
            (
                synth(
                    "fused-lab.toml",
                    "table = [1, 2]\nrow = \"Lab\"\nsource = \"fused\"",
                ),
                result(n_moda(0.6)),
            ),
            (
                synth("shape-lab.toml", "table = 2\nrow = \"Lab\""),
                result(n_moda(0.2)),
            ),
        ];
        let out = render_tables(&results);
        let t2 = out.find("### Table 2").unwrap();
        let (table1, table2) = out.split_at(t2);
        let rows = |t: &str| -> Vec<String> {
            t.lines()
                .filter(|l| l.starts_with("| Lab") || l.starts_with("| PANGU"))
                .map(|l| {
                    let cells: Vec<&str> = l.split('|').map(str::trim).skip(1).take(4).collect();
                    cells.join(" / ")
                })
                .collect()
        };
        assert_eq!(
            rows(table1),
            [
                "Lab / rocktrack / 2 / 0.40",
                "Lab / paper /  / 0.80",
                "Lab / authors' port / 2 / 0.30",
                "Lab / fused / 2 / 0.60",
                "PANGU / rocktrack / 2 / 0.10",
            ],
            "{out}"
        );
        assert_eq!(
            rows(table2),
            ["Lab / rocktrack / 2 / 0.20", "Lab / fused / 2 / 0.60"],
            "{out}"
        );
        // AP columns last: ours filled, the paper's row dashes.
        assert!(table1.contains("| HOTA | AP@0.2 | AP@0.5 |"), "{out}");
        let line = |t: &str, prefix: &str| {
            t.lines()
                .find(|l| l.starts_with(prefix))
                .unwrap()
                .to_string()
        };
        assert!(
            line(table1, "| Lab | fused").ends_with("| 0.30 | 0.15 |"),
            "{out}"
        );
        assert!(
            line(table1, "| Lab | paper").ends_with("| – | – |"),
            "{out}"
        );
        assert!(!out.contains("Other experiments"), "{out}");
    }

    #[test]
    fn table_key_takes_one_number_or_a_list_of_one_and_two() {
        let t = |head: &str| synth("x.toml", head).spec.table;
        assert_eq!(t(""), []);
        assert_eq!(t("table = 2"), [PaperTable::Shape]);
        assert_eq!(
            t("table = [2, 1, 2]"),
            [PaperTable::Saliency, PaperTable::Shape]
        );
        assert_eq!(synth("x.toml", "").spec.source, DEFAULT_SOURCE);
        for bad in ["table = 3", "table = [1, 0]", "table = \"1\""] {
            let text = format!("{bad}\n[dataset]\nkind = \"synth\"\npreset = \"lab\"\n");
            let err = Experiment::from_toml_str(&text, Path::new("x.toml")).unwrap_err();
            assert!(err.to_string().contains("table must be"), "{bad}: {err}");
        }
    }

    #[test]
    fn other_experiments_show_recall_at_two_thresholds() {
        let text = "[dataset]\nkind = \"mot\"\npath = \"x\"\n";
        let exp = Experiment::from_toml_str(text, Path::new("real.toml")).unwrap();
        let s = Scores {
            tpr_aggregate: Some(0.8),
            recall_05: Some(0.4),
            recall_at_10: Some(0.7),
            ap_02: Some(0.35),
            ap_05: Some(0.125),
            ..Scores::default()
        };
        let out = render_tables(&[(exp, result(s))]);
        assert!(
            out.contains("| Recall@0.2 | Recall@0.5 | Recall@10 | AP@0.2 | AP@0.5 | MOTA |"),
            "{out}"
        );
        assert!(out.contains("| real | rocktrack | 2 |"), "{out}");
        assert!(
            out.contains("| 0.80 | 0.40 | 0.70 | 0.35 | 0.12 | – |"),
            "{out}"
        );
    }
}
