//! A validated saliency detector for the pipeline: parameters checked once, orientation
//! filters built once, `detect` per frame.

use rocktrack_core::Frame;

use crate::SaliencyError;
use crate::model::{Model, SaliencyResult};
use crate::params::SaliencyParams;
use crate::roi::{Rois, extract_rois};

/// Saliency maps and ROIs of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SaliencyDetection {
    /// The model's maps.
    pub result: SaliencyResult,
    /// ROIs extracted from `result.saliency`.
    pub rois: Rois,
}

/// Validated [`SaliencyParams`] plus the filters built from them.
#[derive(Debug, Clone)]
pub struct SaliencyDetector {
    model: Model,
}

impl SaliencyDetector {
    /// Validates `params` and builds the orientation filter bank.
    ///
    /// # Errors
    /// Whatever [`SaliencyParams::validate`] reports.
    pub fn new(params: SaliencyParams) -> Result<Self, SaliencyError> {
        params.validate()?;
        Ok(Self {
            model: Model::new(params)?,
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &SaliencyParams {
        &self.model.params
    }

    /// The saliency model on one frame (no ROI extraction).
    ///
    /// # Panics
    /// If the frame is empty.
    pub fn saliency(&self, frame: &Frame) -> SaliencyResult {
        self.model.run(frame)
    }

    /// Saliency maps and ROIs of one frame.
    ///
    /// # Panics
    /// If the frame is empty.
    pub fn detect(&self, frame: &Frame) -> SaliencyDetection {
        let result = self.model.run(frame);
        let rois = extract_rois(result.saliency.view(), frame.dim(), &self.model.params.roi);
        SaliencyDetection { result, rois }
    }
}
