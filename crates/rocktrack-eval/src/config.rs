//! Evaluation options with the defaults of spec §5.3 (Evaluation (C)).

use serde::{Deserialize, Serialize};

use crate::EvalError;

/// All evaluation options. Every field has the spec default (§5.3), so `EvalConfig::default()`
/// evaluates the paper's numbers; `serde` rejects unknown keys.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalConfig {
    /// Paper metrics: a mapped pair is a true positive when `IoU ≥ iou_threshold` (paper: 0.2).
    pub iou_threshold: f64,
    /// Paper metrics: order of assignment and threshold.
    pub matching: MatchOrder,
    /// Paper metrics: per-frame normaliser `Nᵗ` of N-MODA and MOTA.
    pub normaliser: Normaliser,
    /// Paper metrics: what an identity switch is compared against.
    pub switch_memory: SwitchMemory,
    /// Paper metrics: cost `c_s` of identity switches in MOTA.
    pub switch_cost: SwitchCost,
    /// Paper metrics: floating-point formula of the overlap ratio.
    pub iou: IouArithmetic,
    /// Paper metrics: weight `c_ms` of a miss in N-MODA and MOTA (paper eq. 12, 13: 1).
    pub miss_weight: f64,
    /// Paper metrics: weight `c_f` of a false positive in N-MODA and MOTA (paper eq. 12, 13: 1).
    pub fp_weight: f64,
    /// CLEAR MOT and IDF1: similarity threshold (the CLEAR libraries use 0.5).
    pub clear_threshold: f64,
    /// CLEAR MOT and IDF1: which tool's rules to follow where py-motmetrics and TrackEval differ.
    pub convention: Convention,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            iou_threshold: 0.2,
            matching: MatchOrder::AssignThenThreshold,
            normaliser: Normaliser::MaxGtDet,
            switch_memory: SwitchMemory::PrevFrame,
            switch_cost: SwitchCost::Log10OnePlusN,
            iou: IouArithmetic::Core,
            miss_weight: 1.0,
            fp_weight: 1.0,
            clear_threshold: 0.5,
            convention: Convention::TrackEval,
        }
    }
}

impl EvalConfig {
    /// Checks the options.
    ///
    /// # Errors
    /// [`EvalError::InvalidThreshold`] when a threshold is not finite or outside `[0, 1]`;
    /// [`EvalError::InvalidWeight`] when a weight is negative or not finite.
    pub fn validate(&self) -> Result<(), EvalError> {
        for (name, value) in [
            ("miss_weight", self.miss_weight),
            ("fp_weight", self.fp_weight),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(EvalError::InvalidWeight { name, value });
            }
        }
        for (name, value) in [
            ("iou_threshold", self.iou_threshold),
            ("clear_threshold", self.clear_threshold),
        ] {
            if !(value.is_finite() && (0.0..=1.0).contains(&value)) {
                return Err(EvalError::InvalidThreshold { name, value });
            }
        }
        Ok(())
    }
}

/// Order of the one-to-one assignment and the IoU threshold in the paper metrics (spec §3.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MatchOrder {
    /// DEFAULT (Kasturi / F4DE): maximise the summed IoU over all overlapping pairs, then the
    /// mapped pairs below the threshold become a false positive plus a miss.
    AssignThenThreshold,
    /// CLEAR-MOT order: pairs below the threshold are inadmissible (weight 0), then maximise the
    /// summed IoU of the admissible pairs (the `oracle_kasturi` rule).
    ThresholdThenAssign,
}

/// Per-frame normaliser `Nᵗ` of N-MODA and MOTA (spec §3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Normaliser {
    /// DEFAULT (paper eq. 12): `max(N_Gᵗ, N_Dᵗ)`.
    MaxGtDet,
    /// Kasturi et al. 2009 / F4DE: `N_Gᵗ`.
    Gt,
    /// `TPᵗ + FPᵗ + FNᵗ`, which reproduces the paper's tables.
    Union,
}

/// What an identity switch of a ground-truth object is measured against (spec §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwitchMemory {
    /// DEFAULT (paper): a GT that is a true positive in the previous evaluated frame and in
    /// this one switches when its detection's label differs between the two.
    PrevFrame,
    /// CLEAR-MOT: a GT switches when its label differs from the one at its most recent earlier
    /// true-positive match, however long ago.
    LastMatch,
}

/// Cost `c_s` of `n` identity switches (spec §3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwitchCost {
    /// DEFAULT: `log10(1 + n)` per frame ("counts start from 1").
    Log10OnePlusN,
    /// `log10(n)` per frame for `n ≥ 1`, 0 for `n = 0` (one switch costs nothing).
    Log10N,
    /// `n` per frame (CLEAR MOT / Kasturi linear cost).
    Linear,
    /// TrackEval's MOTAL: `log10` of the sequence total of switches (0 when there are none).
    /// Combined over several sequences, each sequence pays the log of its own total.
    SequenceTotalLog10,
}

/// Floating-point formula of box IoU. All are the same real number; they differ in the last
/// bits, which decides pairs that sit exactly on a threshold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IouArithmetic {
    /// DEFAULT: [`rocktrack_core::BBox::iou`] (areas `width·height`).
    Core,
    /// TrackEval's `_calculate_box_ious` (areas from corner differences, epsilon guards);
    /// also what the `oracle_kasturi` reference uses.
    Corners,
    /// py-motmetrics: its loader shifts `x, y` by −1, then `boxiou`.
    MotmetricsShifted,
}

/// Which tool's rules CLEAR MOT and IDF1 follow where the tools disagree (see the
/// `disagreements.md` of the metrics parity suite). HOTA is always TrackEval's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Convention {
    /// py-motmetrics 1.4: distance `1 − IoU ≤ 1 − threshold` on shifted boxes; per frame,
    /// previous matches of any age are kept first, the rest is a minimum-distance assignment
    /// maximising the number of matches; MT ratio `≥ 0.8`; fragmentation = tracked→missed
    /// transitions; ratios divided plainly (`NaN`/`±inf` when undefined).
    PyMotmetrics,
    /// DEFAULT. TrackEval 1.3: `IoU ≥ threshold − ε` (CLEAR) and `IoU ≥ threshold` (Identity);
    /// one assignment maximising `1000·[continues the previous timestep] + IoU`; MT ratio
    /// `> 0.8`; fragmentation = re-acquisitions; ratios divided by `max(1, ·)`, 0 when a side
    /// is empty.
    TrackEval,
}
