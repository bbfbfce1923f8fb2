//! Parity with py-motmetrics 1.4.0, TrackEval 1.3.0 and the `oracle_kasturi` second opinion on
//! every input of the metrics suite (`fixtures/metrics/`, copied from
//! `shared/peers-data/metrics/`). Counts must agree exactly; ratios within 1e-9 (relative to
//! max(1, |expected|)); `NaN`/`±inf` must agree where the tool reports them.

use std::path::{Path, PathBuf};

use rocktrack_core::FrameLabels;
use rocktrack_eval::{
    Convention, EvalConfig, IouArithmetic, MatchOrder, Normaliser, SequenceInput, SequenceReport,
    SwitchCost, SwitchMemory, evaluate, evaluate_sequences,
};
use serde_json::Value;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/metrics");
const TOL: f64 = 1e-9;

fn read_labels(path: &Path) -> Vec<FrameLabels> {
    rocktrack_io::read_mot(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// A number of the suite's JSON (non-finite values are the strings "nan", "inf", "-inf").
fn num(v: &Value) -> f64 {
    match v {
        Value::String(s) if s == "nan" => f64::NAN,
        Value::String(s) if s == "inf" => f64::INFINITY,
        Value::String(s) if s == "-inf" => f64::NEG_INFINITY,
        Value::Number(n) => n.as_f64().unwrap(),
        other => panic!("not a number: {other}"),
    }
}

#[derive(Default)]
struct Checker {
    failures: Vec<String>,
    n_checked: usize,
}

impl Checker {
    fn count(&mut self, ctx: &str, ours: usize, expected: &Value) {
        self.n_checked += 1;
        let e = num(expected);
        if ours as f64 != e {
            self.failures
                .push(format!("{ctx}: ours {ours}, expected {e}"));
        }
    }

    fn ratio(&mut self, ctx: &str, ours: f64, expected: &Value) {
        self.n_checked += 1;
        let e = num(expected);
        let ok = if e.is_nan() {
            ours.is_nan()
        } else if e.is_infinite() {
            ours == e
        } else {
            (ours - e).abs() <= TOL * e.abs().max(1.0)
        };
        if !ok {
            self.failures
                .push(format!("{ctx}: ours {ours:?}, expected {e:?}"));
        }
    }

    fn finish(self, what: &str) {
        assert!(
            self.failures.is_empty(),
            "{what}: {} of {} checks failed:\n{}",
            self.failures.len(),
            self.n_checked,
            self.failures.join("\n")
        );
        assert!(self.n_checked > 0, "{what}: nothing checked");
        eprintln!("{what}: {} checks passed", self.n_checked);
    }
}

fn motmetrics_config(thr: f64) -> EvalConfig {
    EvalConfig {
        clear_threshold: thr,
        convention: Convention::PyMotmetrics,
        ..EvalConfig::default()
    }
}

fn trackeval_config(thr: f64) -> EvalConfig {
    EvalConfig {
        clear_threshold: thr,
        convention: Convention::TrackEval,
        ..EvalConfig::default()
    }
}

/// The oracle's rules: threshold then assign, TrackEval's IoU arithmetic.
fn oracle_config(thr: f64) -> EvalConfig {
    EvalConfig {
        iou_threshold: thr,
        matching: MatchOrder::ThresholdThenAssign,
        iou: IouArithmetic::Corners,
        normaliser: Normaliser::MaxGtDet,
        switch_memory: SwitchMemory::PrevFrame,
        switch_cost: SwitchCost::Log10N,
        ..EvalConfig::default()
    }
}

fn check_motmetrics(c: &mut Checker, ctx: &str, r: &SequenceReport, s: &Value, per_frame: bool) {
    let sm = &s["summary"];
    let cl = &r.clear;
    let id = &r.identity;
    for (k, v) in [
        ("num_frames", cl.n_frames),
        ("num_matches", cl.matches),
        ("num_switches", cl.idsw),
        ("num_transfer", cl.transfers),
        ("num_ascend", cl.ascends),
        ("num_migrate", cl.migrates),
        ("num_false_positives", cl.fp),
        ("num_misses", cl.fn_),
        ("num_detections", cl.tp),
        ("num_objects", cl.n_gt),
        ("num_predictions", cl.n_pred),
        ("num_unique_objects", r.n_gt_ids),
        ("mostly_tracked", cl.mt),
        ("partially_tracked", cl.pt),
        ("mostly_lost", cl.ml),
        ("num_fragmentations", cl.frag),
        ("idfp", id.idfp),
        ("idfn", id.idfn),
        ("idtp", id.idtp),
    ] {
        c.count(&format!("{ctx} mm.{k}"), v, &sm[k]);
    }
    for (k, v) in [
        ("motp", cl.motp_distance),
        ("mota", cl.mota),
        ("precision", cl.precision),
        ("recall", cl.recall),
        ("idp", id.idp),
        ("idr", id.idr),
        ("idf1", id.idf1),
    ] {
        c.ratio(&format!("{ctx} mm.{k}"), v, &sm[k]);
    }
    if per_frame {
        let pf = s["per_frame"].as_array().unwrap();
        c.count(
            &format!("{ctx} mm.per_frame.len"),
            cl.per_frame.len(),
            &pf.len().into(),
        );
        for (ours, e) in cl.per_frame.iter().zip(pf) {
            let f = format!("{ctx} mm.frame {}", e["frame"]);
            c.count(
                &format!("{f} frame"),
                ours.frame.get() as usize,
                &e["frame"],
            );
            c.count(&format!("{f} match"), ours.tp - ours.idsw, &e["match"]);
            c.count(&format!("{f} switch"), ours.idsw, &e["switch"]);
            c.count(&format!("{f} fp"), ours.fp, &e["fp"]);
            c.count(&format!("{f} miss"), ours.fn_, &e["miss"]);
        }
    }
}

fn check_trackeval(c: &mut Checker, ctx: &str, r: &SequenceReport, s: &Value, per_frame: bool) {
    let cl = &r.clear;
    let e = &s["CLEAR"];
    for (k, v) in [
        ("CLR_TP", cl.tp),
        ("CLR_FN", cl.fn_),
        ("CLR_FP", cl.fp),
        ("IDSW", cl.idsw),
        ("MT", cl.mt),
        ("PT", cl.pt),
        ("ML", cl.ml),
        ("Frag", cl.frag),
        ("CLR_Frames", cl.n_frames),
    ] {
        c.count(&format!("{ctx} te.CLEAR.{k}"), v, &e[k]);
    }
    for (k, v) in [
        ("MOTA", cl.mota),
        ("MOTP", cl.motp),
        ("MODA", cl.moda),
        ("CLR_Re", cl.recall),
        ("CLR_Pr", cl.precision),
        ("MTR", cl.mtr),
        ("PTR", cl.ptr),
        ("MLR", cl.mlr),
        ("sMOTA", cl.smota),
        ("CLR_F1", cl.f1),
        ("FP_per_frame", cl.fp_per_frame),
        ("MOTAL", cl.motal),
        ("MOTP_sum", cl.iou_sum),
    ] {
        c.ratio(&format!("{ctx} te.CLEAR.{k}"), v, &e[k]);
    }
    let id = &r.identity;
    let e = &s["Identity"];
    for (k, v) in [("IDTP", id.idtp), ("IDFN", id.idfn), ("IDFP", id.idfp)] {
        c.count(&format!("{ctx} te.Identity.{k}"), v, &e[k]);
    }
    for (k, v) in [("IDR", id.idr), ("IDP", id.idp), ("IDF1", id.idf1)] {
        c.ratio(&format!("{ctx} te.Identity.{k}"), v, &e[k]);
    }
    let h = &r.hota;
    let e = &s["HOTA"];
    for (k, mean, per) in [
        ("HOTA", h.hota, &h.hota_per_alpha),
        ("DetA", h.det_a, &h.det_a_per_alpha),
        ("AssA", h.ass_a, &h.ass_a_per_alpha),
        ("DetRe", h.det_re, &h.det_re_per_alpha),
        ("DetPr", h.det_pr, &h.det_pr_per_alpha),
        ("AssRe", h.ass_re, &h.ass_re_per_alpha),
        ("AssPr", h.ass_pr, &h.ass_pr_per_alpha),
        ("LocA", h.loc_a, &h.loc_a_per_alpha),
        ("OWTA", h.owta, &h.owta_per_alpha),
    ] {
        c.ratio(&format!("{ctx} te.HOTA.{k}"), mean, &e[k]);
        let exp = e[format!("{k}_per_alpha")].as_array().unwrap();
        for (a, (o, x)) in per.iter().zip(exp).enumerate() {
            c.ratio(&format!("{ctx} te.HOTA.{k}[{a}]"), *o, x);
        }
    }
    for (k, per) in [
        ("HOTA_TP", &h.tp_per_alpha),
        ("HOTA_FN", &h.fn_per_alpha),
        ("HOTA_FP", &h.fp_per_alpha),
    ] {
        let exp = e[format!("{k}_per_alpha")].as_array().unwrap();
        for (a, (o, x)) in per.iter().zip(exp).enumerate() {
            c.count(&format!("{ctx} te.HOTA.{k}[{a}]"), *o, x);
        }
    }
    c.ratio(&format!("{ctx} te.HOTA(0)"), h.hota_0, &e["HOTA(0)"]);
    c.ratio(&format!("{ctx} te.LocA(0)"), h.loc_a_0, &e["LocA(0)"]);
    c.ratio(
        &format!("{ctx} te.HOTALocA(0)"),
        h.hota_loc_a_0,
        &e["HOTALocA(0)"],
    );
    let e = &s["Count"];
    c.count(&format!("{ctx} te.Count.Dets"), cl.n_pred, &e["Dets"]);
    c.count(&format!("{ctx} te.Count.GT_Dets"), cl.n_gt, &e["GT_Dets"]);
    c.count(&format!("{ctx} te.Count.IDs"), r.n_pred_ids, &e["IDs"]);
    c.count(&format!("{ctx} te.Count.GT_IDs"), r.n_gt_ids, &e["GT_IDs"]);
    if let Some(frames) = e.get("Frames") {
        c.count(&format!("{ctx} te.Count.Frames"), r.paper.n_frames, frames);
    }
    if per_frame {
        let pf = s["CLEAR_per_frame"].as_array().unwrap();
        c.count(
            &format!("{ctx} te.per_frame.len"),
            cl.per_frame.len(),
            &pf.len().into(),
        );
        for (ours, e) in cl.per_frame.iter().zip(pf) {
            let f = format!("{ctx} te.frame {}", e["frame"]);
            c.count(
                &format!("{f} frame"),
                ours.frame.get() as usize,
                &e["frame"],
            );
            c.count(&format!("{f} tp"), ours.tp, &e["tp"]);
            c.count(&format!("{f} fp"), ours.fp, &e["fp"]);
            c.count(&format!("{f} fn"), ours.fn_, &e["fn"]);
            c.count(&format!("{f} idsw"), ours.idsw, &e["idsw"]);
        }
    }
}

/// The oracle's primary numbers, its twelve MOTA variants, totals, averages and per-frame rows.
fn check_oracle(
    c: &mut Checker,
    ctx: &str,
    base: EvalConfig,
    eval: &dyn Fn(&EvalConfig) -> SequenceReport,
    s: &Value,
) {
    let r = eval(&base);
    let p = &r.paper;
    c.ratio(&format!("{ctx} or.N_MODA"), p.n_moda, &s["N_MODA"]);
    c.ratio(&format!("{ctx} or.MOTA"), p.mota, &s["MOTA"]);
    let t = &s["totals"];
    for (k, v) in [
        ("frames", p.n_frames),
        ("tp", p.tp),
        ("fp", p.fp),
        ("ms", p.misses),
        ("n_gt", p.n_gt),
        ("n_det", p.n_det),
        ("sum_n_t", p.sum_n_t),
        (
            "idsw_prev_frame",
            p.per_frame.iter().map(|f| f.idsw_prev_frame).sum(),
        ),
        (
            "idsw_last_match",
            p.per_frame.iter().map(|f| f.idsw_last_match).sum(),
        ),
    ] {
        c.count(&format!("{ctx} or.totals.{k}"), v, &t[k]);
    }
    c.ratio(
        &format!("{ctx} or.totals.iou_sum"),
        p.iou_sum,
        &t["iou_sum"],
    );
    for (k, v) in [
        ("avg_tp_per_frame", p.avg_tp_per_frame),
        ("avg_fp_per_frame", p.avg_fp_per_frame),
        ("avg_ms_per_frame", p.avg_fn_per_frame),
        ("miss_rate", p.miss_rate),
        ("tpr", p.tpr),
    ] {
        c.ratio(&format!("{ctx} or.{k}"), v, &s[k]);
    }
    if let Some(pf) = s.get("per_frame").and_then(Value::as_array) {
        c.count(
            &format!("{ctx} or.per_frame.len"),
            p.per_frame.len(),
            &pf.len().into(),
        );
        for (ours, e) in p.per_frame.iter().zip(pf) {
            let f = format!("{ctx} or.frame {}", e["frame"]);
            for (k, v) in [
                ("frame", ours.frame.get() as usize),
                ("n_gt", ours.n_gt),
                ("n_det", ours.n_det),
                ("tp", ours.tp),
                ("fp", ours.fp),
                ("ms", ours.misses),
                ("n_t", ours.n_t),
                ("idsw_prev_frame", ours.idsw_prev_frame),
                ("idsw_last_match", ours.idsw_last_match),
            ] {
                c.count(&format!("{f} {k}"), v, &e[k]);
            }
            c.ratio(&format!("{f} iou_sum"), ours.iou_sum, &e["iou_sum"]);
            let pairs = e["pairs"].as_array().unwrap();
            c.count(
                &format!("{f} pairs.len"),
                ours.pairs.len(),
                &pairs.len().into(),
            );
            for (op, ep) in ours.pairs.iter().zip(pairs) {
                c.count(&format!("{f} pair gt"), op.gt.0 as usize, &ep[0]);
                c.count(&format!("{f} pair det"), op.pred.0 as usize, &ep[1]);
                c.ratio(&format!("{f} pair iou"), op.iou, &ep[2]);
            }
        }
    }
    let gt_norm = eval(&EvalConfig {
        normaliser: Normaliser::Gt,
        ..base
    });
    c.ratio(
        &format!("{ctx} or.N_MODA_norm_gt"),
        gt_norm.paper.n_moda,
        &s["N_MODA_norm_gt"],
    );
    for (mem_name, mem) in [
        ("prev_frame", SwitchMemory::PrevFrame),
        ("last_match", SwitchMemory::LastMatch),
    ] {
        for (cost_name, cost) in [
            ("log10_n", SwitchCost::Log10N),
            ("log10_1pn", SwitchCost::Log10OnePlusN),
            ("count", SwitchCost::Linear),
        ] {
            for (norm_name, norm) in [("max_gt_det", Normaliser::MaxGtDet), ("gt", Normaliser::Gt)]
            {
                let key = format!("MOTA[switch={mem_name},cost={cost_name},norm={norm_name}]");
                let r = eval(&EvalConfig {
                    switch_memory: mem,
                    switch_cost: cost,
                    normaliser: norm,
                    ..base
                });
                c.ratio(
                    &format!("{ctx} or.{key}"),
                    r.paper.mota,
                    &s["variants"][&key],
                );
            }
        }
    }
}

fn case_names() -> Vec<String> {
    let index = read_json(&PathBuf::from(FIXTURES).join("cases/index.json"));
    let mut names: Vec<String> = index.as_object().unwrap().keys().cloned().collect();
    names.sort();
    names
}

#[test]
fn hand_made_cases_match_all_three_references() {
    let names = case_names();
    assert_eq!(names.len(), 18);
    let mut c = Checker::default();
    for name in &names {
        let dir = PathBuf::from(FIXTURES).join("cases").join(name);
        let gt = read_labels(&dir.join("gt.txt"));
        let pred = read_labels(&dir.join("pred.txt"));
        for thr in ["0.2", "0.5"] {
            let t: f64 = thr.parse().unwrap();
            let exp = read_json(&dir.join(format!("expected_iou{thr}.json")));
            assert_eq!(num(&exp["iou_threshold"]), t);
            let ctx = format!("{name}@{thr}");
            let mm = evaluate(&gt, &pred, &motmetrics_config(t)).unwrap();
            check_motmetrics(
                &mut c,
                &ctx,
                &mm,
                &exp["motmetrics"]["sequences"][name],
                true,
            );
            let te = evaluate(&gt, &pred, &trackeval_config(t)).unwrap();
            check_trackeval(
                &mut c,
                &ctx,
                &te,
                &exp["trackeval"]["sequences"][name],
                true,
            );
            let eval = |cfg: &EvalConfig| evaluate(&gt, &pred, cfg).unwrap();
            check_oracle(
                &mut c,
                &ctx,
                oracle_config(t),
                &eval,
                &exp["oracle_kasturi"]["sequences"][name],
            );
        }
    }
    c.finish("hand-made cases");
}

#[test]
fn tud_sequences_and_overall_match_all_three_references() {
    let tud = PathBuf::from(FIXTURES).join("tud");
    let names = ["TUD-Campus", "TUD-Stadtmitte"];
    let data: Vec<(Vec<FrameLabels>, Vec<FrameLabels>)> = names
        .iter()
        .map(|n| {
            (
                read_labels(&tud.join(n).join("gt.txt")),
                read_labels(&tud.join(n).join("test.txt")),
            )
        })
        .collect();
    let inputs: Vec<SequenceInput<'_>> = names
        .iter()
        .zip(&data)
        .map(|(n, (g, p))| SequenceInput {
            name: n,
            gt: g,
            pred: p,
        })
        .collect();
    let mut c = Checker::default();
    for thr in ["0.2", "0.5"] {
        let t: f64 = thr.parse().unwrap();
        let exp = read_json(&tud.join(format!("expected_iou{thr}.json")));
        let mm = evaluate_sequences(&inputs, &motmetrics_config(t)).unwrap();
        let te = evaluate_sequences(&inputs, &trackeval_config(t)).unwrap();
        for (k, name) in names.iter().enumerate() {
            let ctx = format!("{name}@{thr}");
            check_motmetrics(
                &mut c,
                &ctx,
                &mm.sequences[k],
                &exp["motmetrics"]["sequences"][name],
                true,
            );
            check_trackeval(
                &mut c,
                &ctx,
                &te.sequences[k],
                &exp["trackeval"]["sequences"][name],
                true,
            );
            let (g, p) = &data[k];
            let eval = |cfg: &EvalConfig| evaluate(g, p, cfg).unwrap();
            check_oracle(
                &mut c,
                &ctx,
                oracle_config(t),
                &eval,
                &exp["oracle_kasturi"]["sequences"][name],
            );
        }
        let ctx = format!("OVERALL@{thr}");
        let overall = serde_json::json!({ "summary": exp["motmetrics"]["overall"] });
        check_motmetrics(&mut c, &ctx, &mm.combined, &overall, false);
        check_trackeval(
            &mut c,
            &ctx,
            &te.combined,
            &exp["trackeval"]["overall"],
            false,
        );
        let eval = |cfg: &EvalConfig| evaluate_sequences(&inputs, cfg).unwrap().combined;
        check_oracle(
            &mut c,
            &ctx,
            oracle_config(t),
            &eval,
            &exp["oracle_kasturi"]["overall"],
        );
    }
    c.finish("TUD");
}

/// The oracle block also holds under the spec DEFAULT matching (assign on all overlapping
/// pairs, then threshold) and core IoU arithmetic: on these inputs the order and the last-bit
/// differences of the IoU formula change no count (pair IoUs agree within 1e-9).
#[test]
fn oracle_block_also_matches_under_spec_default_matching() {
    let mut c = Checker::default();
    let mut inputs: Vec<(String, PathBuf, PathBuf, PathBuf)> = case_names()
        .into_iter()
        .map(|n| {
            let d = PathBuf::from(FIXTURES).join("cases").join(&n);
            (
                n.clone(),
                d.join("gt.txt"),
                d.join("pred.txt"),
                d.join("expected_iou"),
            )
        })
        .collect();
    for n in ["TUD-Campus", "TUD-Stadtmitte"] {
        let d = PathBuf::from(FIXTURES).join("tud");
        inputs.push((
            n.to_owned(),
            d.join(n).join("gt.txt"),
            d.join(n).join("test.txt"),
            d.join("expected_iou"),
        ));
    }
    for (name, gt_path, pred_path, exp_prefix) in &inputs {
        let (gt, pred) = (read_labels(gt_path), read_labels(pred_path));
        for thr in ["0.2", "0.5"] {
            let t: f64 = thr.parse().unwrap();
            let exp = read_json(&PathBuf::from(format!(
                "{}{thr}.json",
                exp_prefix.display()
            )));
            let base = EvalConfig {
                matching: MatchOrder::AssignThenThreshold,
                iou: IouArithmetic::Core,
                ..oracle_config(t)
            };
            let eval = |cfg: &EvalConfig| evaluate(&gt, &pred, cfg).unwrap();
            let ctx = format!("{name}@{thr} (spec default matching)");
            check_oracle(
                &mut c,
                &ctx,
                base,
                &eval,
                &exp["oracle_kasturi"]["sequences"][name],
            );
        }
    }
    c.finish("oracle under spec default matching");
}
