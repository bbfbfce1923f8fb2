//! `rocktrack eval`: ground truth and predictions from MOTChallenge files or folders.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rocktrack_core::FrameLabels;
use rocktrack_eval::{Convention, EvalConfig, SequenceInput, SequenceReport};

use crate::{ConventionArg, EvalArgs, Failure, MetricFamily, ReportFormat};

/// Runs the evaluation and returns the text to print.
pub(crate) fn run(args: &EvalArgs) -> Result<String, Failure> {
    if !(args.iou.is_finite() && args.iou > 0.0 && args.iou <= 1.0) {
        return Err(Failure::input(format!(
            "--iou {}: must be in (0, 1]",
            args.iou
        )));
    }
    let mut config = EvalConfig {
        iou_threshold: args.iou,
        clear_threshold: args.iou,
        ..EvalConfig::default()
    };
    match args.convention {
        ConventionArg::Paper => {}
        ConventionArg::Motmetrics => config.convention = Convention::PyMotmetrics,
        ConventionArg::Trackeval => config.convention = Convention::TrackEval,
    }
    let pairs = sequence_pairs(&args.gt, &args.pred)?;
    let mut loaded = Vec::with_capacity(pairs.len());
    for (name, gt, pred) in pairs {
        loaded.push((
            name,
            rocktrack_io::read_mot(&gt)?,
            rocktrack_io::read_mot(&pred)?,
        ));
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
    Ok(match args.format {
        ReportFormat::Json => report.to_json() + "\n",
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
            render(&rows, &args.metrics, &report)
        }
    })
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
fn sequence_pairs(gt: &Path, pred: &Path) -> Result<Vec<(String, PathBuf, PathBuf)>, Failure> {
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
