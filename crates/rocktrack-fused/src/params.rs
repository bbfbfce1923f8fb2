//! Parameters of the fused detector, each with its default and range.

use serde::{Deserialize, Serialize};

use crate::FusedError;

/// Every parameter of [`crate::FusedDetector`]. In TOML this is the `[fused]` table of a
/// pipeline config; every key is optional.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FusedParams {
    /// Thresholds on the detrended grey image, in units of its robust noise scale σ (1.4826 ×
    /// the median absolute deviation over ground pixels). Each gives bright, dark and merged
    /// (bright ∪ dark, dilated) candidates. DEFAULT `[2.5, 4.0]` (lower thresholds find more of the low-contrast rocks of real frames; the verifier rejects the extra soil candidates); each in `[1, 50]`, at most 4.
    pub thresholds_sigma: Vec<f64>,
    /// Side of the background blocks as a fraction of the frame's shorter side; the background
    /// is the 5×5-block median of block medians, bilinearly upsampled. DEFAULT 1/16; in
    /// `[0.01, 0.5]`.
    pub background_block: f64,
    /// Candidates are searched on the frame reduced by the largest power of two that keeps
    /// its shorter side at least this long (block means; 640×480 → 320×240), so the cost per
    /// frame stays bounded on large frames; boxes are reported in frame pixels. DEFAULT 192;
    /// at least 16 (a value above the frame's shorter side works at full resolution).
    pub working_short_side: usize,
    /// Smallest candidate, in frame pixels of its region. DEFAULT 60; at least 4.
    pub min_area_px: usize,
    /// Largest candidate as a fraction of the frame. DEFAULT 0.25; in `(0, 1]`.
    pub max_area_fraction: f64,
    /// At most this many candidates are scored per frame (the largest are kept). DEFAULT 400;
    /// in `[1, 100000]`.
    pub max_candidates: usize,
    /// Candidates from saliency ROIs (Itti–Koch–Niebur, combined at this pyramid level);
    /// 0 turns the saliency cue off. DEFAULT 2; in `[0, 8]`.
    pub saliency_level: usize,
    /// Non-maximum suppression: a scored candidate is dropped when it overlaps a better one
    /// with IoU above this, or when more than `nms_containment` of its box lies inside the
    /// better one's. DEFAULT 0.3; in `[0, 1]`.
    pub nms_iou: f64,
    /// See `nms_iou`. DEFAULT 0.5; in `(0, 1]`.
    pub nms_containment: f64,
    /// On colour frames, also search candidates on the chromaticity plane and give the
    /// verifier colour features (a grey rock on reddish dust can have the dust's
    /// brightness). Grey frames are unaffected. DEFAULT true.
    pub colour: bool,
    /// Detections with a verifier score below this are not reported (tracking and N-MODA use
    /// the reported ones; `FusedFrame::ranked` keeps every non-suppressed score, which
    /// experiments use for precision–recall curves and AP). DEFAULT 0.5; in `[0, 1]`.
    pub min_confidence: f64,
}

impl Default for FusedParams {
    fn default() -> Self {
        Self {
            thresholds_sigma: vec![2.5, 4.0],
            background_block: 1.0 / 16.0,
            working_short_side: 192,
            min_area_px: 60,
            max_area_fraction: 0.25,
            max_candidates: 400,
            saliency_level: 2,
            nms_iou: 0.3,
            nms_containment: 0.5,
            colour: true,
            min_confidence: 0.5,
        }
    }
}

impl FusedParams {
    /// The reduction factor (a power of two) for a `height × width` frame.
    pub fn working_factor(&self, height: usize, width: usize) -> usize {
        let mut f = 1;
        while height.min(width) / (2 * f) >= self.working_short_side {
            f *= 2;
        }
        f
    }

    /// Checks every range.
    ///
    /// # Errors
    /// [`FusedError::InvalidParam`] naming the first parameter out of range.
    pub fn validate(&self) -> Result<(), FusedError> {
        let bad = |name, value: String, reason: &str| {
            Err(FusedError::InvalidParam {
                name,
                value,
                reason: reason.to_string(),
            })
        };
        if self.thresholds_sigma.is_empty()
            || self.thresholds_sigma.len() > 4
            || self
                .thresholds_sigma
                .iter()
                .any(|k| !(k.is_finite() && (1.0..=50.0).contains(k)))
        {
            return bad(
                "thresholds_sigma",
                format!("{:?}", self.thresholds_sigma),
                "must hold 1 to 4 values in [1, 50]",
            );
        }
        if !(self.background_block.is_finite() && (0.01..=0.5).contains(&self.background_block)) {
            return bad(
                "background_block",
                self.background_block.to_string(),
                "must be in [0.01, 0.5]",
            );
        }
        if self.working_short_side < 16 {
            return bad(
                "working_short_side",
                self.working_short_side.to_string(),
                "must be at least 16",
            );
        }
        if self.min_area_px < 4 {
            return bad(
                "min_area_px",
                self.min_area_px.to_string(),
                "must be at least 4",
            );
        }
        if !(self.max_area_fraction.is_finite()
            && self.max_area_fraction > 0.0
            && self.max_area_fraction <= 1.0)
        {
            return bad(
                "max_area_fraction",
                self.max_area_fraction.to_string(),
                "must be in (0, 1]",
            );
        }
        if !(1..=100_000).contains(&self.max_candidates) {
            return bad(
                "max_candidates",
                self.max_candidates.to_string(),
                "must be in [1, 100000]",
            );
        }
        if self.saliency_level > 8 {
            return bad(
                "saliency_level",
                self.saliency_level.to_string(),
                "must be in [0, 8] (0 = off)",
            );
        }
        if !(self.nms_iou.is_finite() && (0.0..=1.0).contains(&self.nms_iou)) {
            return bad("nms_iou", self.nms_iou.to_string(), "must be in [0, 1]");
        }
        if !(self.nms_containment.is_finite()
            && self.nms_containment > 0.0
            && self.nms_containment <= 1.0)
        {
            return bad(
                "nms_containment",
                self.nms_containment.to_string(),
                "must be in (0, 1]",
            );
        }
        if !(self.min_confidence.is_finite() && (0.0..=1.0).contains(&self.min_confidence)) {
            return bad(
                "min_confidence",
                self.min_confidence.to_string(),
                "must be in [0, 1]",
            );
        }
        Ok(())
    }
}
