//! A validated saliency detector for the pipeline: parameters checked once, orientation
//! filters built once, `detect` per frame.

use rocktrack_core::Frame;

use crate::SaliencyError;
use crate::model::{Model, SaliencyResult};
use crate::params::SaliencyParams;
use crate::roi::{RoiScratch, Rois, extract_rois_with};

/// Saliency maps and ROIs of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SaliencyDetection {
    /// The model's maps.
    pub result: SaliencyResult,
    /// ROIs extracted from `result.saliency`.
    pub rois: Rois,
}

/// Validated [`SaliencyParams`] plus the filters built from them, and the tables and scratch
/// buffers the detector keeps between frames (its own values: no thread-local state; a clone
/// starts with empty ones, which give the same results).
#[derive(Debug)]
pub struct SaliencyDetector {
    model: Model,
    /// ROI scratch, kept between frames; a concurrent `detect` that finds it taken uses a
    /// fresh one.
    rois: std::sync::Mutex<RoiScratch>,
}

impl Clone for SaliencyDetector {
    fn clone(&self) -> Self {
        Self {
            model: self.model.clone(),
            rois: std::sync::Mutex::new(RoiScratch::default()),
        }
    }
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
            rois: std::sync::Mutex::new(RoiScratch::default()),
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
        let roi_params = &self.model.params.roi;
        let rois = match self.rois.try_lock() {
            Ok(mut scratch) => extract_rois_with(
                result.saliency.view(),
                frame.dim(),
                roi_params,
                &mut scratch,
            ),
            Err(_) => extract_rois_with(
                result.saliency.view(),
                frame.dim(),
                roi_params,
                &mut RoiScratch::default(),
            ),
        };
        SaliencyDetection { result, rois }
    }
}
