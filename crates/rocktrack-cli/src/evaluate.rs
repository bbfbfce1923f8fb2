//! `rocktrack eval`: ground truth and predictions from MOTChallenge files or folders, or any
//! other label format (read in `labels.rs`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rocktrack_core::FrameLabels;
use rocktrack_eval::{ApParams, ApReport, EvalReport, SequenceInput, SequenceReport};
use serde::Serialize;

use crate::{EvalArgs, Failure, MetricFamily, ReportFormat};

/// Runs the evaluation and returns the text to print.
pub(crate) fn run(args: &EvalArgs, quiet: bool) -> Result<String, Failure> {
    let config = crate::eval_options::eval_config(args)?;
    let loaded = match args.manifest.as_deref() {
        // An archive run's output: MOT text per sequence, checked against the manifest.
        Some(manifest) => {
            let pairs = crate::archive::eval_pairs(Some(manifest), &args.gt, &args.pred, true)?;
            let mut loaded = Vec::with_capacity(pairs.len());
            for (name, gt, pred) in pairs {
                loaded.push((
                    name,
                    rocktrack_io::read_mot(&gt)?,
                    rocktrack_io::read_mot(&pred)?,
                ));
            }
            loaded
        }
        None => crate::labels::eval_inputs(&args.gt, &args.pred, args.gt_format, args.pred_format)?,
    };
    if let Some(note) = untracked_note(&args.pred, &loaded).filter(|_| !quiet) {
        eprintln!("{note}");
    }
    let inputs: Vec<SequenceInput<'_>> = loaded
        .iter()
        .map(
            |(name, gt, pred): &(String, Vec<FrameLabels>, Vec<FrameLabels>)| SequenceInput {
                name,
                gt,
                pred,
            },
        )
        .collect();
    let report = rocktrack_eval::evaluate_sequences(&inputs, &config)
        .map_err(|e| Failure::input(format!("{}: {e}", args.pred.display())))?;
    let ap = if args.metrics.contains(&MetricFamily::Ap) {
        Some(
            average_precision(&inputs, args.iou)
                .map_err(|e| Failure::input(format!("{}: {e}", args.pred.display())))?,
        )
    } else {
        None
    };
    Ok(match args.format {
        ReportFormat::Json => {
            let json = JsonReport {
                eval: &report,
                ap: ap.as_ref(),
            };
            // Invariant: the reports hold only plain data; serde_json writes non-finite
            // floats as null and cannot fail here.
            serde_json::to_string_pretty(&json).unwrap_or_default() + "\n"
        }
        ReportFormat::Table => {
            let rows: Vec<&SequenceReport> = if report.sequences.len() == 1 {
                report.sequences.iter().collect()
            } else {
                report
                    .sequences
                    .iter()
                    .chain(std::iter::once(&report.combined))
                    .collect()
            };
            let mut out = render(&rows, &args.metrics, &report);
            if let Some(ap) = &ap {
                out.push_str(&render_ap(ap));
            }
            out
        }
    })
}

/// The evaluation report with the `ap` field beside its own (JSON output).
#[derive(Serialize)]
struct JsonReport<'a> {
    #[serde(flatten)]
    eval: &'a EvalReport,
    #[serde(skip_serializing_if = "Option::is_none")]
    ap: Option<&'a ApSummary>,
}

/// Average precision of each sequence and of all sequences pooled.
#[derive(Debug, Serialize)]
struct ApSummary {
    params: ApParams,
    sequences: Vec<NamedAp>,
    /// All frames of all sequences pooled as images (the single sequence when there is one).
    combined: NamedAp,
}

#[derive(Debug, Clone, Serialize)]
struct NamedAp {
    name: String,
    #[serde(flatten)]
    report: ApReport,
}

fn average_precision(
    inputs: &[SequenceInput<'_>],
    iou: f64,
) -> Result<ApSummary, rocktrack_eval::EvalError> {
    let params = ApParams::at_iou(iou);
    let mut sequences = Vec::with_capacity(inputs.len());
    for s in inputs {
        sequences.push(NamedAp {
            name: s.name.to_string(),
            report: rocktrack_eval::evaluate_detections(s.gt, s.pred, &params)?,
        });
    }
    let combined = NamedAp {
        name: "COMBINED".into(),
        report: match sequences.as_slice() {
            [one] => one.report.clone(),
            _ => rocktrack_eval::evaluate_detection_sequences(inputs, &params)?,
        },
    };
    Ok(ApSummary {
        params,
        sequences,
        combined,
    })
}

/// `AP@t` for each threshold, then `R@10@t`, one row per sequence (plus the pooled row when
/// there are several); `-` where there is no ground truth.
fn render_ap(ap: &ApSummary) -> String {
    let rows: Vec<&NamedAp> = if ap.sequences.len() == 1 {
        ap.sequences.iter().collect()
    } else {
        ap.sequences
            .iter()
            .chain(std::iter::once(&ap.combined))
            .collect()
    };
    let name_w = rows
        .iter()
        .map(|r| r.name.len())
        .chain(std::iter::once("Sequence".len()))
        .max()
        .unwrap_or(8);
    let thresholds = &ap.params.iou_thresholds;
    let mut out = format!(
        "\nAverage precision (COCO 101-point, scores from the conf column, at most {} detections per frame)\n",
        ap.params.max_dets
    );
    let _ = write!(out, "{:<name_w$}", "Sequence");
    let mut headers: Vec<String> = thresholds.iter().map(|t| format!("AP@{t}")).collect();
    for &k in &ap.params.recall_at {
        headers.extend(thresholds.iter().map(|t| format!("R@{k}@{t}")));
    }
    for h in &headers {
        let _ = write!(out, " | {h:>9}");
    }
    out.push('\n');
    out.push_str(&"-".repeat(name_w + headers.len() * 12));
    out.push('\n');
    let cell = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.4}"));
    for r in rows {
        let _ = write!(out, "{:<name_w$}", r.name);
        let mut cells: Vec<String> = thresholds
            .iter()
            .map(|&t| cell(r.report.ap_at(t)))
            .collect();
        for &k in &ap.params.recall_at {
            cells.extend(thresholds.iter().map(|&t| cell(r.report.recall_at(t, k))));
        }
        for c in cells {
            let _ = write!(out, " | {c:>9}");
        }
        out.push('\n');
    }
    out
}

fn render(
    rows: &[&SequenceReport],
    families: &[MetricFamily],
    report: &rocktrack_eval::EvalReport,
) -> String {
    let mut out = String::new();
    if families.contains(&MetricFamily::Paper) {
        out.push_str(&if rows.len() == 1 {
            rows[0].table()
        } else {
            report.table()
        });
    }
    for r in rows {
        let mut line = format!("{}:", r.name);
        if families.contains(&MetricFamily::Clear) {
            let c = &r.clear;
            let _ = write!(
                line,
                " MOTA {:.4} MOTP {:.4} IDSW {} Frag {} MT {} PT {} ML {} Prcn {:.4} Rcll {:.4}",
                c.mota, c.motp, c.idsw, c.frag, c.mt, c.pt, c.ml, c.precision, c.recall
            );
        }
        if families.contains(&MetricFamily::Identity) {
            let i = &r.identity;
            let _ = write!(
                line,
                " IDF1 {:.4} IDP {:.4} IDR {:.4}",
                i.idf1, i.idp, i.idr
            );
        }
        if families.contains(&MetricFamily::Hota) {
            let h = &r.hota;
            let _ = write!(
                line,
                " HOTA {:.4} DetA {:.4} AssA {:.4} LocA {:.4}",
                h.hota, h.det_a, h.ass_a, h.loc_a
            );
        }
        if line.len() > r.name.len() + 1 {
            out.push_str(&line);
            out.push('\n');
        }
    }
    out
}

/// `(name, gt file, pred file)` per sequence.
/// Every prediction file must have its ground-truth sequence and every sequence its
/// prediction file: a mismatch is refused (exit 2) naming the files, instead of silently
/// evaluating fewer sequences. Hidden files and files other than `*.txt` in the prediction
/// folder are not prediction files.
fn refuse_unmatched(gt: &Path, pred: &Path, seqs: &[PathBuf]) -> Result<(), Failure> {
    let names: Vec<String> = seqs
        .iter()
        .filter_map(|s| s.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    let mut extra: Vec<String> = std::fs::read_dir(pred)
        .map_err(|e| Failure::input(format!("{}: {e}", pred.display())))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.is_file() && p.extension().is_some_and(|x| x == "txt"))
        .filter_map(|p| p.file_stem().map(|n| n.to_string_lossy().into_owned()))
        .filter(|n| !n.starts_with('.') && !names.contains(n))
        .collect();
    extra.sort();
    if !extra.is_empty() {
        return Err(Failure::input(format!(
            "{}: no ground-truth sequence in {} for {}",
            pred.display(),
            gt.display(),
            list(&extra.iter().map(|n| format!("{n}.txt")).collect::<Vec<_>>())
        )));
    }
    let missing: Vec<String> = names
        .iter()
        .filter(|n| !pred.join(format!("{n}.txt")).is_file())
        .map(|n| format!("{n}.txt"))
        .collect();
    if !missing.is_empty() {
        return Err(Failure::input(format!(
            "{}: no predictions for {} of {} (expected {})",
            pred.display(),
            if missing.len() == 1 {
                "a sequence"
            } else {
                "sequences"
            },
            gt.display(),
            list(&missing)
        )));
    }
    Ok(())
}

/// Up to five names, then how many more.
fn list(names: &[String]) -> String {
    let shown = names.iter().take(5).cloned().collect::<Vec<_>>().join(", ");
    match names.len() {
        n if n > 5 => format!("{shown} and {} more", n - 5),
        _ => shown,
    }
}

/// Untracked predictions (id `-1`, as `detect` writes them): a one-line note on how they are
/// scored, or `None` if every prediction has an id.
fn untracked_note(
    pred: &Path,
    loaded: &[(String, Vec<FrameLabels>, Vec<FrameLabels>)],
) -> Option<String> {
    let n: usize = loaded
        .iter()
        .flat_map(|(_, _, p)| p.iter().flat_map(|f| &f.boxes))
        .filter(|b| rocktrack_io::is_untracked(b.id))
        .count();
    (n > 0).then(|| {
        format!(
            "rocktrack: note: {}: {n} predicted boxes have id -1 (untracked); each is scored as its own one-box track: detection measures (N-MODA, MODA, precision, recall, AP) as usual, identity measures (MOTA's switches, IDF1, HOTA's AssA) as for a tracker that keeps no identity",
            pred.display()
        )
    })
}

pub(crate) fn sequence_pairs(
    gt: &Path,
    pred: &Path,
) -> Result<Vec<(String, PathBuf, PathBuf)>, Failure> {
    let missing = |p: &Path| Failure::input(format!("{}: no such file or directory", p.display()));
    if !gt.exists() {
        return Err(missing(gt));
    }
    if !pred.exists() {
        return Err(missing(pred));
    }
    let name_of = |p: &Path| {
        p.file_stem()
            .map_or("sequence".to_string(), |s| s.to_string_lossy().into_owned())
    };
    if gt.is_file() {
        return Ok(vec![(name_of(gt), gt.to_path_buf(), pred.to_path_buf())]);
    }
    let single = gt.join("gt/gt.txt");
    if single.is_file() {
        let pred_file = if pred.is_dir() {
            pred.join(format!("{}.txt", name_of(gt)))
        } else {
            pred.to_path_buf()
        };
        return Ok(vec![(name_of(gt), single, pred_file)]);
    }
    let mut seqs: Vec<PathBuf> = std::fs::read_dir(gt)
        .map_err(|e| Failure::input(format!("{}: {e}", gt.display())))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("gt/gt.txt").is_file())
        .collect();
    seqs.sort();
    if seqs.is_empty() {
        return Err(Failure::input(format!(
            "{}: no gt/gt.txt in it or in its sub-folders",
            gt.display()
        )));
    }
    if !pred.is_dir() {
        return Err(Failure::input(format!(
            "{}: several ground-truth sequences need a folder of <sequence>.txt predictions",
            pred.display()
        )));
    }
    refuse_unmatched(gt, pred, &seqs)?;
    Ok(seqs
        .into_iter()
        .map(|s| {
            let name = s
                .file_name()
                .map_or("sequence".into(), |n| n.to_string_lossy().into_owned());
            let pred_file = pred.join(format!("{name}.txt"));
            (name, s.join("gt/gt.txt"), pred_file)
        })
        .collect())
}
