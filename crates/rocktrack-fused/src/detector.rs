//! The fused detector: scene mask → candidates from both cues → features → learned verifier
//! → non-maximum suppression → scored detections.

use rocktrack_core::{BBox, Detection, Frame, Mask, Point, ShapeDescriptor};
use rocktrack_learn::Model;
use rocktrack_saliency::{SaliencyDetector, SaliencyParams};
use rocktrack_scene::{SceneAnalyzer, SceneMask, SceneParams};
use rocktrack_segment::grey_u8_from_frame;

use crate::candidates::{Candidate, Prepared, cap, chroma_u8, collect, reduce_mask_any, reduce_u8};
use crate::features::{
    FEATURE_NAMES, FrameContext, N_FEATURES, ShadingDirection, contained, features, parts,
    shading_direction,
};
use crate::integral::{Integral, MaskedArea};
use crate::{FusedError, FusedParams};

/// The verifier model shipped with the crate, trained by `cargo xtask train` on procedural
/// analogues (seeds 1000–1999) and the real stills in `fixtures/` (see the crate README).
pub const DEFAULT_MODEL_JSON: &str = include_str!("../model/default.json");

/// The candidates of one frame with their feature vectors (what training needs).
#[derive(Debug, Clone)]
pub struct FrameCandidates {
    /// Candidates outside the scene mask, in generation order.
    pub candidates: Vec<Candidate>,
    /// One feature vector per candidate (names in [`FEATURE_NAMES`]).
    pub features: Vec<[f64; N_FEATURES]>,
    /// Hu invariants of each candidate's pixels.
    pub hu: Vec<[f64; 7]>,
    /// The scene mask of the frame.
    pub scene: SceneMask,
    /// The frame's shading direction.
    pub shading: ShadingDirection,
    /// The robust noise scale σ of the detrended frame.
    pub sigma: f64,
}

/// A candidate with its verifier score.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoredCandidate {
    /// The candidate.
    pub candidate: Candidate,
    /// Verifier probability in `[0, 1]`.
    pub score: f64,
    /// Whether it survived non-maximum suppression.
    pub kept: bool,
}

/// Everything the fused detector found on one frame.
#[derive(Debug, Clone)]
pub struct FusedFrame {
    /// Every candidate with its score, in generation order.
    pub scored: Vec<ScoredCandidate>,
    /// Non-maximum-suppression survivors, best first, confidence = score (for AP and PR
    /// curves).
    pub ranked: Vec<Detection>,
    /// The reported detections: `ranked` with confidence ≥ `min_confidence`, best first.
    pub detections: Vec<Detection>,
    /// The scene mask of the frame.
    pub scene: SceneMask,
    /// The frame's shading direction.
    pub shading: ShadingDirection,
    /// The robust noise scale σ of the detrended frame.
    pub sigma: f64,
}

/// The candidate stage of the fused detector (scene mask, candidates, features) without the
/// verifier: what training needs.
#[derive(Debug, Clone)]
pub struct CandidateStage {
    params: FusedParams,
    scene: SceneAnalyzer,
    saliency: Option<SaliencyDetector>,
}

/// Validated [`FusedParams`] with the verifier model and the saliency stage built once.
#[derive(Debug, Clone)]
pub struct FusedDetector {
    stage: CandidateStage,
    model: Model,
}

impl FusedDetector {
    /// Validates `params`, the scene parameters and `model` (which must have been trained on
    /// [`FEATURE_NAMES`]).
    ///
    /// # Errors
    /// [`FusedError::InvalidParam`], [`FusedError::Model`] for a model of other features,
    /// [`FusedError::Scene`] / [`FusedError::Saliency`] for invalid stage parameters.
    pub fn new(params: FusedParams, scene: SceneParams, model: Model) -> Result<Self, FusedError> {
        let stage = CandidateStage::new(params, scene)?;
        model
            .check_features(&FEATURE_NAMES)
            .map_err(|e| FusedError::Model(e.to_string()))?;
        Ok(Self { stage, model })
    }

    /// The detector with the crate's shipped model ([`DEFAULT_MODEL_JSON`]).
    ///
    /// # Errors
    /// As [`FusedDetector::new`].
    pub fn with_default_model(params: FusedParams, scene: SceneParams) -> Result<Self, FusedError> {
        Self::new(params, scene, default_model()?)
    }

    /// The parameters in use.
    pub fn params(&self) -> &FusedParams {
        &self.stage.params
    }

    /// The candidate stage.
    pub fn stage(&self) -> &CandidateStage {
        &self.stage
    }

    /// The verifier model in use.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Scored detections on `frame`.
    ///
    /// # Errors
    /// As [`CandidateStage::candidates`].
    ///
    /// # Panics
    /// If the frame is empty.
    pub fn detect(
        &self,
        frame: &Frame,
        static_mask: Option<&Mask>,
    ) -> Result<FusedFrame, FusedError> {
        let fc = self.stage.candidates(frame, static_mask)?;
        let scores: Vec<f64> = fc.features.iter().map(|f| self.model.predict(f)).collect();
        Ok(rank(fc, scores, &self.stage.params))
    }
}

impl CandidateStage {
    /// Validates `params` and the scene parameters and builds the saliency stage.
    ///
    /// # Errors
    /// [`FusedError::InvalidParam`], [`FusedError::Scene`], [`FusedError::Saliency`].
    pub fn new(params: FusedParams, scene: SceneParams) -> Result<Self, FusedError> {
        params.validate()?;
        let scene = SceneAnalyzer::new(scene).map_err(|e| FusedError::Scene(e.to_string()))?;
        let saliency = match params.saliency_level {
            0 => None,
            level => Some(
                SaliencyDetector::new(SaliencyParams {
                    map_level: level,
                    ..SaliencyParams::default()
                })
                .map_err(|e| FusedError::Saliency(e.to_string()))?,
            ),
        };
        Ok(Self {
            params,
            scene,
            saliency,
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &FusedParams {
        &self.params
    }

    /// Candidates and their features on `frame` (no scoring). `static_mask` marks camera
    /// hardware (true = not ground) and must have the frame's shape.
    ///
    /// # Errors
    /// [`FusedError::Scene`] when `static_mask` has another shape than the frame.
    ///
    /// # Panics
    /// If the frame is empty.
    pub fn candidates(
        &self,
        frame: &Frame,
        static_mask: Option<&Mask>,
    ) -> Result<FrameCandidates, FusedError> {
        let full = grey_u8_from_frame(frame);
        let scene = self
            .scene
            .analyze(full.mapv(f32::from).view(), static_mask)
            .map_err(|e| FusedError::Scene(e.to_string()))?;
        // Candidates and features live on the reduced frame; boxes go back to frame pixels.
        let (h, w) = full.dim();
        let f = self.params.working_factor(h, w);
        let ground: Mask = reduce_mask_any(&scene.masked, f).mapv(|m| !m);
        let mut prep = Prepared::new(reduce_u8(full.view(), f), &ground, &self.params);
        if let Frame::Rgb(rgb) = frame
            && self.params.colour
        {
            let chroma = chroma_u8(rgb, f);
            prep = prep.with_chroma(chroma, &ground, &self.params);
        }
        let (saliency_mask, saliency_sum) = match &self.saliency {
            Some(d) => {
                let out = d.detect(frame);
                let map = reduce_u8(out.rois.u8_map.view(), f);
                let values: Vec<f64> = map.iter().map(|&v| f64::from(v)).collect();
                let sum = Integral::from_rows(map.nrows(), map.ncols(), &values);
                (Some(reduce_mask_any(&out.rois.mask, f)), Some(sum))
            }
            None => (None, None),
        };
        let mut candidates = collect(&prep, &ground, saliency_mask.as_ref(), &self.params, f);
        let scale = f as f64;
        let to_frame = |b: &BBox| BBox {
            x: b.x * scale,
            y: b.y * scale,
            width: b.width * scale,
            height: b.height * scale,
        };
        let max_masked = self.scene.params().max_masked_fraction;
        let masked_area = MaskedArea::new(&scene);
        candidates.retain(|c| masked_area.fraction(&to_frame(&c.bbox)) <= max_masked);
        cap(&mut candidates, self.params.max_candidates);
        let all_parts: Vec<_> = candidates.iter().map(|c| parts(c, &prep)).collect();
        let shading = shading_direction(&candidates, &all_parts);
        let to_frame_point = |p: Point| {
            Point::new(
                p.x * scale + (scale - 1.0) / 2.0,
                p.y * scale + (scale - 1.0) / 2.0,
            )
        };
        let scene_of = |c: &Candidate| {
            (
                scene.depth_below_horizon(to_frame_point(c.centroid)),
                masked_area.fraction(&to_frame(&c.bbox)),
            )
        };
        let (wh, ww) = prep.dim();
        let frame_texture = prep.sum_grad.sum(0, 0, ww, wh) / (wh * ww) as f64 / prep.sigma;
        let ctx = FrameContext {
            frame_texture,
            prep: &prep,
            shading,
            saliency: saliency_sum.as_ref(),
            scene: &scene_of,
        };
        let (features, hu): (Vec<_>, Vec<_>) = candidates
            .iter()
            .zip(&all_parts)
            .map(|(c, p)| features(c, p, &ctx))
            .unzip();
        for c in &mut candidates {
            c.bbox = to_frame(&c.bbox);
            c.centroid = to_frame_point(c.centroid);
            c.area *= scale * scale;
            c.scale = f;
        }
        Ok(FrameCandidates {
            candidates,
            features,
            hu,
            scene,
            shading,
            sigma: prep.sigma,
        })
    }
}

/// Ranks scored candidates: non-maximum suppression in score order, detections best first
/// (confidence = score, Hu invariants as the shape descriptor), the reported ones those with
/// confidence ≥ `params.min_confidence`. `scores` holds one score per candidate of `fc`.
///
/// # Panics
/// If `scores` and the candidates differ in length.
pub fn rank(fc: FrameCandidates, scores: Vec<f64>, params: &FusedParams) -> FusedFrame {
    assert_eq!(fc.candidates.len(), scores.len(), "one score per candidate");
    let kept = suppress(&fc.candidates, &scores, params);
    let mut order: Vec<usize> = (0..fc.candidates.len()).filter(|&i| kept[i]).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    let ranked: Vec<Detection> = order
        .iter()
        .map(|&i| {
            let c = &fc.candidates[i];
            let mut d = Detection::new(c.bbox, c.centroid, c.area);
            d.confidence = scores[i];
            d.shape = Some(ShapeDescriptor { hu: fc.hu[i] });
            d
        })
        .collect();
    let detections = ranked
        .iter()
        .filter(|d| d.confidence >= params.min_confidence)
        .cloned()
        .collect();
    let scored = fc
        .candidates
        .into_iter()
        .zip(scores)
        .zip(kept)
        .map(|((candidate, score), kept)| ScoredCandidate {
            candidate,
            score,
            kept,
        })
        .collect();
    FusedFrame {
        scored,
        ranked,
        detections,
        scene: fc.scene,
        shading: fc.shading,
        sigma: fc.sigma,
    }
}

/// The shipped verifier model.
///
/// # Errors
/// [`FusedError::Model`] if the embedded file does not parse (a build defect).
pub fn default_model() -> Result<Model, FusedError> {
    Model::from_json(DEFAULT_MODEL_JSON)
        .map_err(|e| FusedError::Model(format!("built-in model: {e}")))
}

/// Greedy non-maximum suppression in score order (ties by index): a candidate survives when
/// no better survivor overlaps it with IoU above `nms_iou` or holds, or is held by, it for
/// more than `nms_containment` of the smaller box.
fn suppress(cands: &[Candidate], scores: &[f64], params: &FusedParams) -> Vec<bool> {
    let mut order: Vec<usize> = (0..cands.len()).collect();
    order.sort_by(|&a, &b| scores[b].total_cmp(&scores[a]).then(a.cmp(&b)));
    let mut kept = vec![false; cands.len()];
    let mut survivors: Vec<usize> = Vec::new();
    for i in order {
        let b = &cands[i].bbox;
        let clash = survivors.iter().any(|&j| {
            let o = &cands[j].bbox;
            b.iou(o) > params.nms_iou
                || contained(b, o, params.nms_containment)
                || contained(o, b, params.nms_containment)
        });
        if !clash {
            kept[i] = true;
            survivors.push(i);
        }
    }
    kept
}
