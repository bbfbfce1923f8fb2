//! `rocktrack eval`'s metric options: the `[eval]` table of an experiment (spec §3, §5.3) as
//! flags, and which metric families each of them changes.
//!
//! | flag | `[eval]` key | metric families it changes |
//! |---|---|---|
//! | `--iou` | `iou_threshold` | paper, ap |
//! | `--clear-iou` | `clear_threshold` | clear, identity |
//! | `--convention` | `convention` | clear, identity |
//! | `--matching`, `--normaliser`, `--switch-memory`, `--switch-cost`, `--iou-formula`, `--miss-weight`, `--fp-weight` | `matching`, `normaliser`, `switch_memory`, `switch_cost`, `iou`, `miss_weight`, `fp_weight` | paper |
//!
//! A flag typed on the command line whose families are all absent from `--metrics` is refused
//! (exit 2): it would change nothing that is printed.

use clap::ValueEnum;
use rocktrack_eval::{
    Convention, EvalConfig, IouArithmetic, MatchOrder, Normaliser, SwitchCost, SwitchMemory,
};

use crate::{ConventionArg, EvalArgs, Failure, Globals, MetricFamily};

/// `--matching`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum MatchingArg {
    /// Kasturi / F4DE: maximise the summed IoU of all overlapping pairs, then mapped pairs
    /// below --iou become a false positive plus a miss.
    AssignThenThreshold,
    /// CLEAR-MOT order: pairs below --iou are inadmissible, then maximise the summed IoU.
    ThresholdThenAssign,
}

/// `--normaliser`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum NormaliserArg {
    /// max(N_G, N_D) per frame (paper eq. 12).
    MaxGtDet,
    /// N_G per frame (Kasturi et al. 2009, F4DE).
    Gt,
    /// TP + FP + FN per frame (reproduces the paper's tables).
    Union,
}

/// `--switch-memory`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum SwitchMemoryArg {
    /// Against the previous evaluated frame (paper).
    PrevFrame,
    /// Against the most recent earlier match, however long ago (CLEAR MOT).
    LastMatch,
}

/// `--switch-cost`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum SwitchCostArg {
    /// log10(1 + n) per frame.
    Log10OnePlusN,
    /// log10(n) per frame (one switch costs nothing).
    Log10N,
    /// n per frame (CLEAR MOT, Kasturi).
    Linear,
    /// log10 of the sequence's total (TrackEval's MOTAL).
    SequenceTotalLog10,
}

/// `--iou-formula`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub(crate) enum IouFormulaArg {
    /// Areas width·height.
    Core,
    /// TrackEval's corner differences with epsilon guards.
    Corners,
    /// py-motmetrics: x and y shifted by -1, then its boxiou.
    MotmetricsShifted,
}

/// The metric families each typed option changes (see the module docs).
const APPLIES: &[(&str, &str, &[MetricFamily])] = &[
    ("iou", "--iou", &[MetricFamily::Paper, MetricFamily::Ap]),
    (
        "clear_iou",
        "--clear-iou",
        &[MetricFamily::Clear, MetricFamily::Identity],
    ),
    (
        "convention",
        "--convention",
        &[MetricFamily::Clear, MetricFamily::Identity],
    ),
    ("matching", "--matching", &[MetricFamily::Paper]),
    ("normaliser", "--normaliser", &[MetricFamily::Paper]),
    ("switch_memory", "--switch-memory", &[MetricFamily::Paper]),
    ("switch_cost", "--switch-cost", &[MetricFamily::Paper]),
    ("iou_formula", "--iou-formula", &[MetricFamily::Paper]),
    ("miss_weight", "--miss-weight", &[MetricFamily::Paper]),
    ("fp_weight", "--fp-weight", &[MetricFamily::Paper]),
];

fn family_name(f: MetricFamily) -> &'static str {
    match f {
        MetricFamily::Paper => "paper",
        MetricFamily::Clear => "clear",
        MetricFamily::Identity => "identity",
        MetricFamily::Hota => "hota",
        MetricFamily::Ap => "ap",
    }
}

/// Refuses a typed option that changes none of the families in `--metrics`.
pub(crate) fn refuse_inapplicable(args: &EvalArgs, g: &Globals) -> Result<(), Failure> {
    for (id, flag, families) in APPLIES {
        if g.typed(id) && !families.iter().any(|f| args.metrics.contains(f)) {
            let wanted: Vec<&str> = families.iter().map(|&f| family_name(f)).collect();
            let chosen: Vec<&str> = args.metrics.iter().map(|&f| family_name(f)).collect();
            return Err(Failure::input(format!(
                "{flag}: changes only the {} metrics, and --metrics {} computes none of them",
                wanted.join(" and "),
                chosen.join(",")
            )));
        }
    }
    Ok(())
}

/// The evaluation options of the command line, checked.
pub(crate) fn eval_config(args: &EvalArgs) -> Result<EvalConfig, Failure> {
    for (flag, v) in [("--iou", args.iou), ("--clear-iou", args.clear_iou)] {
        if !(v.is_finite() && v > 0.0 && v <= 1.0) {
            return Err(Failure::input(format!("{flag} {v}: must be in (0, 1]")));
        }
    }
    for (flag, v) in [
        ("--miss-weight", args.miss_weight),
        ("--fp-weight", args.fp_weight),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(Failure::input(format!(
                "{flag} {v}: must be a finite number >= 0"
            )));
        }
    }
    Ok(EvalConfig {
        iou_threshold: args.iou,
        clear_threshold: args.clear_iou,
        convention: match args.convention {
            ConventionArg::Motmetrics => Convention::PyMotmetrics,
            ConventionArg::Trackeval => Convention::TrackEval,
        },
        matching: match args.matching {
            MatchingArg::AssignThenThreshold => MatchOrder::AssignThenThreshold,
            MatchingArg::ThresholdThenAssign => MatchOrder::ThresholdThenAssign,
        },
        normaliser: match args.normaliser {
            NormaliserArg::MaxGtDet => Normaliser::MaxGtDet,
            NormaliserArg::Gt => Normaliser::Gt,
            NormaliserArg::Union => Normaliser::Union,
        },
        switch_memory: match args.switch_memory {
            SwitchMemoryArg::PrevFrame => SwitchMemory::PrevFrame,
            SwitchMemoryArg::LastMatch => SwitchMemory::LastMatch,
        },
        switch_cost: match args.switch_cost {
            SwitchCostArg::Log10OnePlusN => SwitchCost::Log10OnePlusN,
            SwitchCostArg::Log10N => SwitchCost::Log10N,
            SwitchCostArg::Linear => SwitchCost::Linear,
            SwitchCostArg::SequenceTotalLog10 => SwitchCost::SequenceTotalLog10,
        },
        iou: match args.iou_formula {
            IouFormulaArg::Core => IouArithmetic::Core,
            IouFormulaArg::Corners => IouArithmetic::Corners,
            IouFormulaArg::MotmetricsShifted => IouArithmetic::MotmetricsShifted,
        },
        miss_weight: args.miss_weight,
        fp_weight: args.fp_weight,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CLI's defaults are `[eval]`'s defaults (the README's tables).
    #[test]
    fn defaults_are_the_eval_tables_defaults() {
        use clap::Parser;
        let cli =
            crate::Cli::try_parse_from(["rocktrack", "eval", "--gt", "g", "--pred", "p"]).unwrap();
        let crate::Command::Eval(args) = cli.command else {
            panic!("eval expected")
        };
        assert_eq!(eval_config(&args).unwrap(), EvalConfig::default());
    }
}
