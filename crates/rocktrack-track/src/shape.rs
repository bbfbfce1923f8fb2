//! Hu-shape tracking: Shaukat et al. 2013, §3.2, eq. 10; spec §2.7, §2.8 and §6 item 12.
//!
//! Every detection of frame t−1 is compared with every detection of frame t by a Hu-moment
//! distance (I1 by default, the paper's eq. 10); "matched pairs are then uniquely labelled".
//! The spec DEFAULT makes this one-to-one (greedy by increasing cost), treats degenerate
//! comparisons as inadmissible and accepts a pair when its cost is `≤ τ = 0.1` (the authors'
//! threshold, which assumes OpenCV's `log10`).

use rocktrack_contour::{DegenerateRule, ShapeDistance, ShapeMetric, shape_distance};
use rocktrack_core::{Detection, TrackId};
use serde::{Deserialize, Serialize};

use crate::engine::{Engine, Entry, Rule};
use crate::gate::check_non_negative;
use crate::{Gate, TrackError, Tracker};

/// How detections of consecutive frames are paired (always one-to-one).
///
/// In TOML: `assignment = "greedy"` or `"hungarian"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeAssignment {
    /// Pairs taken in increasing cost, ties broken by (lower current index, lower previous
    /// index). The spec DEFAULT.
    #[default]
    Greedy,
    /// Optimal: the largest number of admissible pairs, then the smallest total cost.
    Hungarian,
}

/// Parameters of the [`ShapeTracker`]. `ShapeParams::default()` is the spec §2.8 DEFAULT; TOML
/// tables may name any subset of the fields and no others.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ShapeParams {
    /// The Hu-moment distance. Default [`ShapeMetric::I1`] (paper eq. 10). The previous
    /// detection is shape A and the current one shape B (this matters only for the asymmetric
    /// I3).
    pub metric: ShapeMetric,
    /// The degenerate-shape rule. Default [`DegenerateRule::OpenCv4`]:
    /// [`ShapeDistance::Incomparable`] pairs are inadmissible.
    pub degenerate: DegenerateRule,
    /// Acceptance threshold τ `≥ 0`: a pair is admissible iff its distance is `≤ τ`.
    /// Default 0.1 (the authors' code).
    pub max_cost: f64,
    /// Reject a distance of exactly 0, as the authors' `0 < I1 ≤ 0.1` test does. That test dates
    /// from OpenCV 2.4, where a degenerate comparison returned 0 (spec §2.7); with
    /// [`DegenerateRule::OpenCv4`] degenerate pairs are already [`ShapeDistance::Incomparable`],
    /// and an exact 0 then means identical Hu vectors — a perfect match. Default `false` (keep
    /// it admissible); set `true` with [`DegenerateRule::OpenCv2`] for the authors' behaviour.
    pub reject_zero: bool,
    /// The assignment rule. Default [`ShapeAssignment::Greedy`].
    pub assignment: ShapeAssignment,
    /// Optional spatial gate on the centroid distance. Default [`Gate::None`] (the paper has
    /// none: Hu moments are position-invariant, so a similar rock anywhere can match).
    pub gate: Gate,
    /// An unmatched track survives this many frames with its last shape and centroid. Default
    /// 0 (paper fidelity).
    pub max_missed: usize,
    /// The most detections of one frame that take part in association, `≥ 1`. Default
    /// [`ShapeParams::DEFAULT_MAX_DETECTIONS`]. Without a gate every pair of consecutive
    /// frames is compared, so the cost grows with the square of this number. When a frame
    /// has more, its `max_detections` largest (by area; ties: lower index) are associated and
    /// the others each get a fresh id and are not remembered (see
    /// [`ShapeTracker::n_capped_frames`]).
    pub max_detections: usize,
}

impl ShapeParams {
    /// The default of [`ShapeParams::max_detections`]: about 4 million shape comparisons per
    /// frame at most (well above the tens of rocks the paper tracks).
    pub const DEFAULT_MAX_DETECTIONS: usize = 2048;
}

impl Default for ShapeParams {
    fn default() -> Self {
        Self {
            metric: ShapeMetric::I1,
            degenerate: DegenerateRule::OpenCv4,
            max_cost: 0.1,
            reject_zero: false,
            assignment: ShapeAssignment::Greedy,
            gate: Gate::None,
            max_missed: 0,
            max_detections: Self::DEFAULT_MAX_DETECTIONS,
        }
    }
}

/// Hu-shape tracker (paper §3.2): see the module docs and [`ShapeParams`].
///
/// Detections without a [`Detection::shape`] are never matched: each starts a new track, and
/// its track ends at the next frame.
#[derive(Debug)]
pub struct ShapeTracker {
    params: ShapeParams,
    gate_px: f64,
    engine: Engine,
    n_capped_frames: usize,
}

impl ShapeTracker {
    /// A tracker for frames `frame_width` pixels wide (used only by
    /// [`Gate::FractionOfWidth`]).
    ///
    /// # Errors
    /// [`TrackError::InvalidParameter`] for a negative or NaN `max_cost` or gate;
    /// [`TrackError::ZeroFrameWidth`] for a fractional gate with `frame_width == 0`.
    pub fn new(params: ShapeParams, frame_width: usize) -> Result<Self, TrackError> {
        check_non_negative("max_cost", params.max_cost)?;
        if params.max_detections == 0 {
            return Err(TrackError::InvalidParameter {
                name: "max_detections",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        let gate_px = params.gate.radius_px(frame_width)?;
        Ok(Self {
            params,
            gate_px,
            engine: Engine::new(false, params.max_missed).with_gate(gate_px),
            n_capped_frames: 0,
        })
    }

    /// Number of frames so far that had more than [`ShapeParams::max_detections`] detections
    /// (their smallest were kept out of association).
    pub fn n_capped_frames(&self) -> usize {
        self.n_capped_frames
    }

    /// The parameters.
    pub fn params(&self) -> &ShapeParams {
        &self.params
    }

    /// Number of track ids issued so far; the next new track gets `TrackId(n_issued())`.
    pub fn n_issued(&self) -> u64 {
        self.engine.n_issued()
    }

    /// Number of tracks that can be continued by the next frame.
    pub fn n_live(&self) -> usize {
        self.engine.n_live()
    }
}

impl Tracker for ShapeTracker {
    fn update(&mut self, detections: Vec<Detection>) -> Vec<Detection> {
        let rule = match self.params.assignment {
            ShapeAssignment::Greedy => Rule::Greedy,
            ShapeAssignment::Hungarian => Rule::Optimal,
        };
        let p = self.params;
        let gate = self.gate_px;
        let cost = |det: &Detection, e: &Entry| {
            let (Some(prev), Some(cur)) = (e.shape.as_ref(), det.shape.as_ref()) else {
                return None;
            };
            if gate.is_finite() {
                let dist = crate::engine::euclidean(det.centroid, e.point);
                if dist.is_nan() || dist > gate {
                    return None;
                }
            }
            match shape_distance(prev, cur, p.metric, p.degenerate) {
                ShapeDistance::Value(v) if v <= p.max_cost && !(p.reject_zero && v == 0.0) => {
                    Some(v)
                }
                _ => None,
            }
        };
        let entry_of = |det: &Detection, id: TrackId| Entry {
            id,
            point: det.centroid,
            area: det.area,
            shape: det.shape,
            missed: 0,
        };
        let cap = p.max_detections;
        if detections.len() <= cap {
            return self.engine.step(rule, detections, cost, entry_of);
        }
        // Over the cap: associate the `cap` largest, give the rest fresh ids.
        self.n_capped_frames += 1;
        let mut order: Vec<usize> = (0..detections.len()).collect();
        order.sort_by(|&a, &b| {
            detections[b]
                .area
                .total_cmp(&detections[a].area)
                .then(a.cmp(&b))
        });
        let mut kept_flag = vec![false; detections.len()];
        for &i in &order[..cap] {
            kept_flag[i] = true;
        }
        let mut kept = Vec::with_capacity(cap);
        let mut rest = Vec::with_capacity(detections.len() - cap);
        for (d, k) in detections.into_iter().zip(&kept_flag) {
            if *k {
                kept.push(d);
            } else {
                rest.push(d);
            }
        }
        let mut kept = self.engine.step(rule, kept, cost, entry_of).into_iter();
        let mut rest = rest.into_iter();
        kept_flag
            .iter()
            .filter_map(|&k| {
                if k {
                    kept.next()
                } else {
                    rest.next().map(|mut d| {
                        d.track_id = Some(self.engine.issue());
                        d
                    })
                }
            })
            .collect()
    }

    fn reset(&mut self) {
        self.engine.reset();
    }

    fn n_capped_frames(&self) -> usize {
        self.n_capped_frames
    }
}
