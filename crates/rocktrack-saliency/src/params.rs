//! Saliency and ROI parameters: spec §5.1 (defaults), §6 (every ambiguity that touches
//! saliency is a typed option here) and §4 (the authors' port preset).

use rocktrack_pyramid::{AcrossScaleInterpolation, OrientationFilter, SizeRule};
use serde::{Deserialize, Serialize};

use crate::SaliencyError;

/// Range `M` to which N(·) stretches every map before weighting (spec §1.5; iNVT, STB, GBVS).
pub const NORM_RANGE: f32 = 10.0;

/// Parameters of the Itti–Koch–Niebur saliency model (spec §1, table §5.1).
///
/// Every field has the spec DEFAULT ([`Default`]); in a config file any field may be omitted.
/// Levels are 0-based: level 0 is the input, level σ has been reduced σ times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SaliencyParams {
    /// Number of pyramid levels, levels `0 ..= n_levels - 1`. DEFAULT 9 (Itti 1998).
    pub n_levels: usize,
    /// Size rule of one REDUCE step (spec §1.2, §6.9). DEFAULT `⌈n/2⌉` (OpenCV).
    pub pyramid_size: PyramidSize,
    /// Centre levels `c`. DEFAULT `[2, 3, 4]`.
    pub centre_levels: Vec<usize>,
    /// Centre–surround deltas `δ` (surround `s = c + δ`). DEFAULT `[3, 4]`.
    pub deltas: Vec<usize>,
    /// Level at which feature maps are combined and S is produced. DEFAULT 4
    /// (authors' port: 1).
    pub map_level: usize,
    /// Where colour is normalised by intensity (spec §1.1, §6.8). DEFAULT relative.
    pub colour_mask: ColourMask,
    /// Form of the colour double-opponency centre–surround (spec §1.4, §6.4). DEFAULT iNVT.
    pub opponency: Opponency,
    /// Orientation filter (spec §1.3, §6.5). DEFAULT Gabor 9×9, period 7, σ 7/3.
    pub orientation: OrientationFilter,
    /// Orientations θ in degrees (0 = horizontal bars). DEFAULT `[0, 45, 90, 135]`.
    pub orientations_deg: Vec<f32>,
    /// The normalisation operator N(·) (spec §1.5, §6.6). DEFAULT Itti 1998, global maximum
    /// excluded from the mean.
    pub normalization: Normalization,
    /// Order of N(·) and the rescaling to the map level (spec §1.6, §6.7). DEFAULT N first.
    pub order: NormalizationOrder,
    /// Interpolation of the surround onto the centre grid in `⊖` (spec §1.4). DEFAULT bilinear
    /// with half-pixel centres (OpenCV `INTER_LINEAR`).
    pub across_scale: AcrossScaleInterpolation,
    /// How feature maps are brought to the map level (spec §1.6). DEFAULT REDUCE steps.
    pub rescale: Rescale,
    /// Keep the 42 raw centre–surround feature maps in the result (for figures). DEFAULT false.
    pub keep_feature_maps: bool,
    /// ROI extraction from S (spec §1.7).
    pub roi: RoiParams,
}

/// Size of a reduced axis of `n` samples (spec §1.2): `rocktrack_pyramid`'s [`SizeRule`]
/// (`ceil`, OpenCV `pyrDown`, DEFAULT; `floor`, iNVT, same kernel and reflect-101 borders).
pub type PyramidSize = SizeRule;

/// Where the colour planes are normalised by intensity; elsewhere `r = g = b = 0`.
///
/// The decision is made in exact arithmetic on the channel sum `r + g + b` (spec §1.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColourMask {
    /// Itti 1998: keep a pixel iff `I > max(I)/10`, i.e. `10·(r+g+b) > max(r+g+b)` over the
    /// whole level-0 image (strict). DEFAULT.
    Relative,
    /// iNVT: keep a pixel iff `I > 25.5`, i.e. `10·(r+g+b) > 765`.
    Absolute,
}

/// Form of the colour centre–surround difference (spec §1.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Opponency {
    /// iNVT / SaliencyToolbox: `|(R−G)(c) ⊖ (R−G)(s)|`, `|(B−Y)(c) ⊖ (B−Y)(s)|`. DEFAULT.
    DoubleOpponent,
    /// Itti 1998 eq. 2–3 read literally (authors' port): `|(R−G)(c) ⊖ (G−R)(s)|`, which adds
    /// the surround instead of subtracting it.
    Literal,
}

/// The normalisation operator N(·) (spec §1.5).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case", deny_unknown_fields)]
pub enum Normalization {
    /// Itti 1998: rectify, stretch to `[0, M]`, multiply by `(M − m̄)²` with `m̄` the mean of
    /// the local maxima (interior, ≥ 4-neighbours, ≥ M/10). DEFAULT.
    Itti1998 {
        /// Include the global maximum in `m̄` (iNVT / STB / GBVS parity). DEFAULT false
        /// (Itti 1998: "other" maxima).
        #[serde(default)]
        include_global_max: bool,
    },
    /// Itti & Koch 2001 iterative difference-of-Gaussians competition.
    Iterative {
        /// Number of iterations. DEFAULT 3.
        #[serde(default = "default_iterations")]
        n_iterations: u32,
    },
    /// Authors' ROS port: divide the map by its maximum (no competition at all).
    DivideByMax,
}

/// Order of N(·) and rescaling to the map level (spec §1.6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalizationOrder {
    /// Equation order: N at the map's own centre scale c, then rescale. DEFAULT.
    NThenReduce,
    /// iNVT / authors' port: rescale each centre–surround map to the map level, then N.
    ReduceThenN,
}

/// How a map at level `c` is brought to the map level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Rescale {
    /// Repeated REDUCE steps with the pyramid kernel when going coarser (lands exactly on the
    /// level size); bilinear when the map level is finer than `c`. DEFAULT.
    Reduce,
    /// One half-pixel bilinear resize (authors' port).
    Bilinear,
}

/// How S becomes an 8-bit image before Otsu (spec §1.7 step 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Quantization {
    /// `round(255 · (S − min)/(max − min))`, half to even. A flat map gives no ROI. DEFAULT.
    MinMax,
    /// `round(255 · S)` saturated to `0 ..= 255` (OpenCV `convertTo(CV_8U, 255)` as in the
    /// authors' port, whose S lies in `[0, 1]`).
    Scale255,
}

/// Pixel connectivity of ROI blobs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoiConnectivity {
    /// 4-connected.
    Four,
    /// 8-connected. DEFAULT.
    Eight,
}

/// Which point of a blob is reported as its centroid (spec §1.7 step 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CentroidRule {
    /// Mean pixel-centre coordinate of the blob pixels. DEFAULT.
    Mean,
    /// Centre of the bounding box, `x + (width − 1)/2` (authors' tracker used the box
    /// centre; pixel-centre convention of `rocktrack-core`).
    BBoxCentre,
}

/// ROI extraction parameters (spec §1.7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoiParams {
    /// Interpolation used to bring S to the frame size. DEFAULT bilinear.
    pub upsample: AcrossScaleInterpolation,
    /// Side of an elliptical structuring element for a grey closing (dilate then erode) of the
    /// upsampled S before quantisation; `None` = no closing. DEFAULT `None` (authors' port 19).
    pub closing_size: Option<usize>,
    /// Quantisation of S to 8 bits. DEFAULT min–max with rounding.
    pub quantization: Quantization,
    /// Blob connectivity. DEFAULT 8.
    pub connectivity: RoiConnectivity,
    /// Centroid reported for each ROI. DEFAULT mean of the pixels.
    pub centroid: CentroidRule,
}

impl Default for Normalization {
    fn default() -> Self {
        Normalization::Itti1998 {
            include_global_max: false,
        }
    }
}

impl Default for RoiParams {
    fn default() -> Self {
        Self {
            upsample: AcrossScaleInterpolation::Bilinear,
            closing_size: None,
            quantization: Quantization::MinMax,
            connectivity: RoiConnectivity::Eight,
            centroid: CentroidRule::Mean,
        }
    }
}

impl Default for SaliencyParams {
    fn default() -> Self {
        Self {
            n_levels: 9,
            pyramid_size: PyramidSize::Ceil,
            centre_levels: vec![2, 3, 4],
            deltas: vec![3, 4],
            map_level: 4,
            colour_mask: ColourMask::Relative,
            opponency: Opponency::DoubleOpponent,
            orientation: OrientationFilter::default(),
            orientations_deg: vec![0.0, 45.0, 90.0, 135.0],
            normalization: Normalization::default(),
            order: NormalizationOrder::NThenReduce,
            across_scale: AcrossScaleInterpolation::Bilinear,
            rescale: Rescale::Reduce,
            keep_feature_maps: false,
            roi: RoiParams::default(),
        }
    }
}

impl SaliencyParams {
    /// The behaviour of the authors' ROS port (AbhinavBajpai/saliency, spec §4), for
    /// comparison runs.
    ///
    /// * N(·) replaced by division by the map maximum, applied after each map has been
    ///   resized bilinearly to the map level (`order = reduce_then_n`, `rescale = bilinear`);
    /// * maps combined at pyramid level 1;
    /// * literal colour opponency;
    /// * a 19×19 elliptical grey closing of the upsampled S, then `round(255·S)` to 8 bits
    ///   and Otsu (the port's `TOZERO|OTSU` then `BINARY|OTSU` pair is taken as one Otsu,
    ///   spec §1.7 step 4);
    /// * ROI centroids are box centres.
    ///
    /// Not reproduced: the port's CvGabor filter (real part only, each response stretched to
    /// 8 bits) is approximated by a Gabor pair with the same carrier and envelope (period 4 px,
    /// σ 4 px, 25×25, `|even| + |odd|`); its `RETR_LIST` contours (which also report hole
    /// borders) are replaced by 8-connected blobs. The port's tracking gate (32 px at 640 px
    /// width, area ratio 4, t−2 fallback) belongs to `rocktrack-track`, not here.
    pub fn authors_port() -> Self {
        Self {
            map_level: 1,
            opponency: Opponency::Literal,
            orientation: OrientationFilter::Gabor {
                period: 4.0,
                sigma: 4.0,
                size: 25,
            },
            normalization: Normalization::DivideByMax,
            order: NormalizationOrder::ReduceThenN,
            rescale: Rescale::Bilinear,
            roi: RoiParams {
                closing_size: Some(19),
                quantization: Quantization::Scale255,
                centroid: CentroidRule::BBoxCentre,
                ..RoiParams::default()
            },
            ..Self::default()
        }
    }

    /// Checks every range and cross-field constraint.
    ///
    /// # Errors
    /// [`SaliencyError::InvalidParameter`] for an out-of-range value,
    /// [`SaliencyError::SurroundOutOfPyramid`] when some `c + δ` is not a pyramid level.
    pub fn validate(&self) -> Result<(), SaliencyError> {
        let invalid = |name: &'static str, value: String, reason: &'static str| {
            Err(SaliencyError::InvalidParameter {
                name,
                value,
                reason,
            })
        };
        if !(2..=16).contains(&self.n_levels) {
            return invalid("n_levels", self.n_levels.to_string(), "must be in 2 ..= 16");
        }
        let last = self.n_levels - 1;
        if self.centre_levels.is_empty() {
            return invalid("centre_levels", "[]".into(), "must not be empty");
        }
        if self.deltas.is_empty() || self.deltas.contains(&0) {
            return invalid(
                "deltas",
                format!("{:?}", self.deltas),
                "must be non-empty and every delta at least 1",
            );
        }
        for &centre in &self.centre_levels {
            for &delta in &self.deltas {
                let surround = centre + delta;
                if surround > last {
                    return Err(SaliencyError::SurroundOutOfPyramid {
                        centre,
                        delta,
                        surround,
                        last,
                    });
                }
            }
        }
        if self.map_level > last {
            return invalid(
                "map_level",
                self.map_level.to_string(),
                "must be a pyramid level (below n_levels)",
            );
        }
        if self.orientations_deg.iter().any(|t| !t.is_finite()) {
            return invalid(
                "orientations_deg",
                format!("{:?}", self.orientations_deg),
                "must be finite",
            );
        }
        match self.orientation {
            OrientationFilter::Gabor {
                period,
                sigma,
                size,
            } => {
                if !(period.is_finite() && period > 0.0) {
                    return invalid(
                        "orientation.period",
                        period.to_string(),
                        "must be finite and > 0",
                    );
                }
                if !(sigma.is_finite() && sigma > 0.0) {
                    return invalid(
                        "orientation.sigma",
                        sigma.to_string(),
                        "must be finite and > 0",
                    );
                }
                if size % 2 == 0 || size > 63 {
                    return invalid(
                        "orientation.size",
                        size.to_string(),
                        "must be odd and at most 63",
                    );
                }
            }
            OrientationFilter::Greenspan { k } => {
                if !(k.is_finite() && k > 0.0) {
                    return invalid("orientation.k", k.to_string(), "must be finite and > 0");
                }
            }
        }
        if let Normalization::Iterative { n_iterations } = self.normalization
            && !(1..=100).contains(&n_iterations)
        {
            return invalid(
                "normalization.n_iterations",
                n_iterations.to_string(),
                "must be in 1 ..= 100",
            );
        }
        if let Some(size) = self.roi.closing_size
            && (size % 2 == 0 || size > 255)
        {
            return invalid(
                "roi.closing_size",
                size.to_string(),
                "must be odd and at most 255",
            );
        }
        Ok(())
    }
}

fn default_iterations() -> u32 {
    3
}
