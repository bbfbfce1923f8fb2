//! Validated correlation kernels: the 5-tap binomial REDUCE kernel (spec §1.2), the 9-tap
//! binomial of Greenspan/iNVT (spec §1.3 item 1), sampled Gaussians, and general 2-D kernels.

use ndarray::Array2;

use crate::PyramidError;

/// A 1-D correlation kernel of odd length with finite taps; tap `len / 2` is the anchor.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel1d {
    taps: Vec<f32>,
}

impl Kernel1d {
    /// Wraps `taps` after checking them.
    ///
    /// # Errors
    /// [`PyramidError::EmptyKernel`], [`PyramidError::EvenKernelLength`] or
    /// [`PyramidError::NonFiniteTap`].
    pub fn new(taps: Vec<f32>) -> Result<Self, PyramidError> {
        if taps.is_empty() {
            return Err(PyramidError::EmptyKernel);
        }
        if taps.len().is_multiple_of(2) {
            return Err(PyramidError::EvenKernelLength { len: taps.len() });
        }
        if let Some((index, &value)) = taps.iter().enumerate().find(|(_, t)| !t.is_finite()) {
            return Err(PyramidError::NonFiniteTap { index, value });
        }
        Ok(Self { taps })
    }

    /// The 5-tap binomial `[1 4 6 4 1] / 16` of OpenCV `pyrDown` and Itti 1998 (spec §1.2).
    /// Every tap is exact in `f32`.
    pub fn binomial5() -> Self {
        Self {
            taps: [1.0, 4.0, 6.0, 4.0, 1.0].iter().map(|t| t / 16.0).collect(),
        }
    }

    /// The 9-tap binomial `[1 8 28 56 70 56 28 8 1] / 256` of iNVT's `lowPass9` (spec §1.3
    /// item 1). Every tap is exact in `f32`.
    pub fn binomial9() -> Self {
        Self {
            taps: [1.0, 8.0, 28.0, 56.0, 70.0, 56.0, 28.0, 8.0, 1.0]
                .iter()
                .map(|t| t / 256.0)
                .collect(),
        }
    }

    /// A sampled Gaussian `exp(-x² / (2 sigma²))` for `x = -radius ..= radius`, normalised to
    /// sum 1 (computed in `f64`, then rounded to `f32`).
    ///
    /// `radius` defaults to OpenCV's rule for float images (`GaussianBlur` with `ksize = 0`):
    /// `ksize = round(8 sigma + 1) | 1`, `radius = ksize / 2`.
    ///
    /// # Errors
    /// [`PyramidError::InvalidParameter`] when `sigma` is not finite and positive.
    pub fn gaussian(sigma: f32, radius: Option<usize>) -> Result<Self, PyramidError> {
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(PyramidError::InvalidParameter {
                name: "sigma",
                value: f64::from(sigma),
                reason: "must be finite and > 0",
            });
        }
        let s = f64::from(sigma);
        let radius = radius.unwrap_or_else(|| (((s * 8.0 + 1.0).round() as usize) | 1) / 2);
        let raw: Vec<f64> = (0..=2 * radius)
            .map(|i| {
                let x = i as f64 - radius as f64;
                (-x * x / (2.0 * s * s)).exp()
            })
            .collect();
        let sum: f64 = raw.iter().sum();
        Self::new(raw.iter().map(|v| (v / sum) as f32).collect())
    }

    /// The taps, anchor at index `len / 2`.
    pub fn taps(&self) -> &[f32] {
        &self.taps
    }

    /// Half-width: `len / 2`.
    pub fn radius(&self) -> usize {
        self.taps.len() / 2
    }
}

/// A 2-D correlation kernel with odd height and width and finite taps, indexed `[dy, dx]`;
/// the anchor is the centre tap.
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel2d {
    taps: Array2<f32>,
}

impl Kernel2d {
    /// Wraps `taps` after checking them.
    ///
    /// # Errors
    /// [`PyramidError::EmptyKernel`], [`PyramidError::EvenKernelShape`] or
    /// [`PyramidError::NonFiniteTap`] (index in row-major order).
    pub fn new(taps: Array2<f32>) -> Result<Self, PyramidError> {
        let (height, width) = taps.dim();
        if taps.is_empty() {
            return Err(PyramidError::EmptyKernel);
        }
        if height.is_multiple_of(2) || width.is_multiple_of(2) {
            return Err(PyramidError::EvenKernelShape { height, width });
        }
        if let Some((index, &value)) = taps.iter().enumerate().find(|(_, t)| !t.is_finite()) {
            return Err(PyramidError::NonFiniteTap { index, value });
        }
        Ok(Self {
            taps: taps.as_standard_layout().into_owned(),
        })
    }

    /// The taps, `[dy, dx]` with the anchor at the centre.
    pub fn taps(&self) -> ndarray::ArrayView2<'_, f32> {
        self.taps.view()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn construction_errors() {
        assert_eq!(Kernel1d::new(vec![]), Err(PyramidError::EmptyKernel));
        assert_eq!(
            Kernel1d::new(vec![1.0, 2.0]),
            Err(PyramidError::EvenKernelLength { len: 2 })
        );
        assert!(matches!(
            Kernel1d::new(vec![1.0, f32::NAN, 1.0]),
            Err(PyramidError::NonFiniteTap { index: 1, .. })
        ));
        assert!(matches!(
            Kernel1d::gaussian(0.0, None),
            Err(PyramidError::InvalidParameter { name: "sigma", .. })
        ));
        assert_eq!(
            Kernel2d::new(Array2::zeros((3, 4))),
            Err(PyramidError::EvenKernelShape {
                height: 3,
                width: 4
            })
        );
    }

    #[test]
    fn named_kernels_sum_to_one() {
        for k in [
            Kernel1d::binomial5(),
            Kernel1d::binomial9(),
            Kernel1d::gaussian(1.5, None).unwrap(),
        ] {
            let s: f32 = k.taps().iter().sum();
            assert!((s - 1.0).abs() < 1e-6, "{k:?}");
        }
        assert_eq!(Kernel1d::gaussian(1.0, None).unwrap().radius(), 4);
        assert_eq!(Kernel1d::gaussian(1.0, Some(2)).unwrap().taps().len(), 5);
    }
}
