//! Nearest-centroid (k-NN, k = 1) tracking: Shaukat et al. 2013, §3.1, eq. 4; spec §1.9 and
//! §6 item 11.
//!
//! Eq. 4 labels each region of frame t with the label of the region of frame t−1 whose
//! centroid is nearest in the Euclidean norm. The paper specifies nothing else (no gate, no
//! conflict rule, no birth rule); the choices below are the spec's DEFAULT (greedy one-to-one
//! with a 32 px @ 640 px gate) plus the paper-literal rule and the authors' ROS port as options.

use rocktrack_core::{Detection, Point, TrackId};
use serde::{Deserialize, Serialize};

use crate::engine::{Engine, Entry, Rule, euclidean};
use crate::{Gate, TrackError, Tracker};

/// How the detections of frame t are associated with the tracks of frame t−1.
///
/// In TOML: `assignment = "greedy"` (or `"paper_literal"`, `"authors_port"`, `"hungarian"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CentroidAssignment {
    /// Paper eq. 4 read literally: every current detection takes the id of its nearest
    /// admissible previous detection (ties: lower previous index), with **no exclusivity**, so
    /// two current detections can inherit one id (the known flaw of the literal rule). Combine
    /// with `gate = none` and no area gate ([`CentroidParams::paper_literal`]) for the paper's
    /// exact rule, under which every detection of a frame after the first inherits an id
    /// whenever frame t−1 had any detection.
    PaperLiteral,
    /// The authors' ROS port (spec §1.9): each current detection picks its nearest admissible
    /// previous detection; when several pick the same one, the closest keeps it (ties: lower
    /// current index) and the others are unmatched — they are not re-matched to their second
    /// choice.
    AuthorsPort,
    /// One-to-one, pairs taken in increasing distance, ties broken by (lower current index,
    /// lower previous index). The spec DEFAULT.
    #[default]
    Greedy,
    /// Optimal one-to-one assignment (linear sum assignment): the **largest number** of
    /// admissible matches and, among those, the **smallest total distance**. Deterministic
    /// (SciPy's tie rule, see `rocktrack-assign`).
    Hungarian,
}

/// Which point of a detection is tracked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackPoint {
    /// [`Detection::centroid`], the mean pixel coordinate (paper eq. 4). The default.
    #[default]
    Centroid,
    /// The centre of [`Detection::bbox`] (the authors' ROS port).
    BboxCentre,
}

/// Which area the area-ratio gate compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AreaMeasure {
    /// [`Detection::area`], the pixel count. The default.
    #[default]
    Pixels,
    /// The area of [`Detection::bbox`] (the authors' ROS port compares box sizes).
    Bbox,
}

/// Parameters of the [`CentroidTracker`]. Every field has a default (`CentroidParams::default()`
/// is the spec §1.9 DEFAULT); TOML tables may name any subset of the fields and no others.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CentroidParams {
    /// The association rule. Default [`CentroidAssignment::Greedy`].
    pub assignment: CentroidAssignment,
    /// The distance gate (admissible iff distance `≤` radius). Default
    /// [`Gate::FractionOfWidth`]`(0.05)`, i.e. 32 px at 640 px width.
    pub gate: Gate,
    /// Area-ratio gate `r > 1`: a pair is admissible only if `area_t / area_{t−1}` lies
    /// **strictly** within `(1/r, r)`; `None` disables it. Default `Some(4.0)` (authors' port,
    /// spec §5.1). A zero area never passes the gate.
    pub area_ratio: Option<f64>,
    /// Which area the area gate compares. Default [`AreaMeasure::Pixels`].
    pub area_measure: AreaMeasure,
    /// The authors' t−2 fallback: detections still unmatched after frame t−1 are associated,
    /// with the same rule and gates, with the detections of frame t−2 whose ids are not already
    /// used in frame t. Default `false`.
    pub fallback_t2: bool,
    /// Which point is tracked. Default [`TrackPoint::Centroid`].
    pub point: TrackPoint,
    /// An unmatched track survives this many frames at its last position and area (a detection
    /// matching it later inherits its id). Default 0: a track not matched in frame t ends
    /// (paper fidelity).
    pub max_missed: usize,
}

impl Default for CentroidParams {
    fn default() -> Self {
        Self {
            assignment: CentroidAssignment::Greedy,
            gate: Gate::DEFAULT,
            area_ratio: Some(4.0),
            area_measure: AreaMeasure::Pixels,
            fallback_t2: false,
            point: TrackPoint::Centroid,
            max_missed: 0,
        }
    }
}

impl CentroidParams {
    /// Paper eq. 4 exactly: nearest previous centroid, no exclusivity, no gate of any kind.
    pub fn paper_literal() -> Self {
        Self {
            assignment: CentroidAssignment::PaperLiteral,
            gate: Gate::None,
            area_ratio: None,
            ..Self::default()
        }
    }

    /// The authors' ROS tracker (spec §1.9, §4): bounding-box centres, 32 px gate at 640 px
    /// width, box-area ratio 4, closest-keeps conflict rule, t−2 fallback. (The port's gate is
    /// strict `< 32`; ours is `≤`.)
    pub fn authors_port() -> Self {
        Self {
            assignment: CentroidAssignment::AuthorsPort,
            gate: Gate::DEFAULT,
            area_ratio: Some(4.0),
            area_measure: AreaMeasure::Bbox,
            fallback_t2: true,
            point: TrackPoint::BboxCentre,
            max_missed: 0,
        }
    }
}

/// Nearest-centroid tracker (paper eq. 4): see the module docs and [`CentroidParams`].
#[derive(Debug)]
pub struct CentroidTracker {
    params: CentroidParams,
    gate_px: f64,
    engine: Engine,
}

impl CentroidTracker {
    /// A tracker for frames `frame_width` pixels wide (used only by
    /// [`Gate::FractionOfWidth`]).
    ///
    /// # Errors
    /// [`TrackError::InvalidParameter`] for a negative or NaN gate, or an area ratio that is
    /// NaN or `≤ 1`; [`TrackError::ZeroFrameWidth`] for a fractional gate with
    /// `frame_width == 0`.
    pub fn new(params: CentroidParams, frame_width: usize) -> Result<Self, TrackError> {
        let gate_px = params.gate.radius_px(frame_width)?;
        if let Some(r) = params.area_ratio {
            check_area_ratio(r)?;
        }
        Ok(Self {
            params,
            gate_px,
            engine: Engine::new(params.fallback_t2, params.max_missed).with_gate(gate_px),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &CentroidParams {
        &self.params
    }

    /// The gate radius in pixels (`+∞` without a gate).
    pub fn gate_px(&self) -> f64 {
        self.gate_px
    }

    /// Number of track ids issued so far; the next new track gets `TrackId(n_issued())`.
    pub fn n_issued(&self) -> u64 {
        self.engine.n_issued()
    }

    /// Number of tracks that can be continued by the next frame (those of the last frame plus
    /// those surviving missed frames).
    pub fn n_live(&self) -> usize {
        self.engine.n_live()
    }
}

impl Tracker for CentroidTracker {
    fn update(&mut self, detections: Vec<Detection>) -> Vec<Detection> {
        let rule = match self.params.assignment {
            CentroidAssignment::PaperLiteral => Rule::Nearest,
            CentroidAssignment::AuthorsPort => Rule::NearestExclusive,
            CentroidAssignment::Greedy => Rule::Greedy,
            CentroidAssignment::Hungarian => Rule::Optimal,
        };
        let gate = self.gate_px;
        let params = self.params;
        let cost = |det: &Detection, e: &Entry| {
            let dist = euclidean(point_of(&params, det), e.point);
            if dist.is_nan() || dist > gate {
                return None;
            }
            if let Some(r) = params.area_ratio {
                let q = area_of(&params, det) / e.area;
                if !(q > 1.0 / r && q < r) {
                    return None;
                }
            }
            Some(dist)
        };
        let entry_of = |det: &Detection, id: TrackId| Entry {
            id,
            point: point_of(&params, det),
            area: area_of(&params, det),
            shape: None,
            missed: 0,
        };
        self.engine.step(rule, detections, cost, entry_of)
    }

    fn reset(&mut self) {
        self.engine.reset();
    }
}

/// The tracked point of `det`.
fn point_of(params: &CentroidParams, det: &Detection) -> Point {
    match params.point {
        TrackPoint::Centroid => det.centroid,
        TrackPoint::BboxCentre => det.bbox.centre(),
    }
}

/// The area of `det` compared by the area gate.
fn area_of(params: &CentroidParams, det: &Detection) -> f64 {
    match params.area_measure {
        AreaMeasure::Pixels => det.area,
        AreaMeasure::Bbox => det.bbox.area(),
    }
}

/// `r > 1` and not NaN (`+∞` allowed: it only rejects zero areas).
fn check_area_ratio(r: f64) -> Result<(), TrackError> {
    if r.is_nan() || r <= 1.0 {
        Err(TrackError::InvalidParameter {
            name: "area_ratio",
            value: r,
            reason: "must be greater than 1 (the admissible interval (1/r, r) is empty otherwise)",
        })
    } else {
        Ok(())
    }
}
