//! rocktrack-pyramid: the linear filtering layer of the Itti–Koch–Niebur saliency pipeline
//! (spec §1.2–1.4, §1.6). It provides correlation of `f32` planes with validated kernels and
//! OpenCV border rules ([`convolve_separable`], [`filter_2d`]), the REDUCE step exactly like
//! OpenCV `pyrDown` ([`pyr_down`], [`reduce`]), Gaussian pyramids whose level invariant holds
//! by construction ([`Pyramid`]), Gabor quadrature pairs and orientation pyramids
//! ([`GaborPair`], [`gabor_energy`], [`orientation_pyramids`]; Greenspan's steerable variant as
//! an alternative), and OpenCV-compatible resampling with the across-scale difference
//! ([`resize`], [`across_scale_diff`]). Results are checked against OpenCV's own outputs.
//!
//! It deliberately does not normalise maps (N(·), spec §1.5), combine features or threshold:
//! that is `rocktrack-saliency`'s job. It does no IO and knows nothing of colour.
//!
//! Planes are `rocktrack_core::Plane` (`Array2<f32>`, `[y, x]`); inputs are read through
//! `ArrayView2`, outputs are owned. Parallel execution (rayon, large planes only) never changes
//! an output bit: each sample is computed by the same operations in the same order.
//!
//! # Example
//!
//! ```
//! use rocktrack_core::Plane;
//! use rocktrack_pyramid::{
//!     Interpolation, OrientationFilter, Pyramid, across_scale_diff, orientation_pyramids,
//! };
//!
//! let frame = Plane::from_shape_fn((48, 64), |(y, x)| ((x * 7 + y * 3) % 255) as f32);
//! let gauss = Pyramid::gaussian(frame.view(), 9);
//! assert_eq!(gauss.level(4).dim(), (3, 4)); // ⌈n/2⌉ at each step
//!
//! // Intensity feature map I(2, 5) = |I(2) ⊖ I(5)|.
//! let i25 = across_scale_diff(gauss.level(2), gauss.level(5), Interpolation::Bilinear);
//! assert_eq!(i25.dim(), gauss.level(2).dim());
//!
//! // Gabor orientation pyramids for θ ∈ {0, 45, 90, 135} on levels 2..=8.
//! let thetas = [0.0, 45.0, 90.0, 135.0];
//! let o = orientation_pyramids(&gauss, &OrientationFilter::default(), &thetas, 2..=8).unwrap();
//! assert_eq!(o[1].theta_deg(), 45.0);
//! assert_eq!(o[1].level(3).dim(), gauss.level(3).dim());
//! ```

mod border;
mod convolve;
mod error;
mod fused;
mod gabor;
mod kernel;
mod lanes;
mod oriented;
mod pyramid;
mod resample;
mod resize;

pub use border::{Border, reflect101};
pub use convolve::{convolve_preserve_energy, convolve_separable, filter_2d};
pub use error::PyramidError;
pub use fused::{RowFill, pyr_down_rows};
pub use gabor::{GaborPair, GaborParams, gabor_energies, gabor_energy};
pub use kernel::{Kernel1d, Kernel2d};
pub use oriented::{
    OrientationBank, OrientationFilter, OrientedPyramid, greenspan_energy, orientation_pyramids,
};
pub use pyramid::{Pyramid, SizeRule, pyr_down, pyr_down_into, reduce, reduce_into, reduce_step};
pub use resample::{AcrossScaleInterpolation, AxisMap, Resampler, RowResizer, resample};
pub use resize::{Interpolation, across_scale_diff, resize};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
