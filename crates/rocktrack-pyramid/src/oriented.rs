//! Orientation pyramids O(σ, θ), spec §1.3: the DEFAULT Gabor realisation (item 2,
//! SaliencyToolbox / iNVT `GaborPyrBuilder`) and Itti's own Greenspan steerable realisation
//! (item 1, iNVT `buildPyrOriented` / `orientedFilter`; Greenspan et al. 1994), both as used
//! by Itti, Koch & Niebur 1998.

use std::ops::{Range, RangeInclusive};

use ndarray::{ArrayView2, Zip};
use rayon::prelude::*;
use rocktrack_core::Plane;
use serde::{Deserialize, Serialize};

use crate::gabor::GaborPlan;
use crate::{Border, GaborPair, GaborParams, Kernel1d, Pyramid, PyramidError, convolve_separable};

/// Which oriented filter realises O(σ, θ). In a config: `filter = "gabor"` with `period`,
/// `sigma`, `size`, or `filter = "greenspan"` with `k` (default 2.6).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "filter", rename_all = "snake_case", deny_unknown_fields)]
pub enum OrientationFilter {
    /// Spec §1.3 item 2 (DEFAULT): at every Gaussian level, `|I ⋆ even| + |I ⋆ odd|` with the
    /// [`GaborPair`] of these parameters at each θ, reflect-101 borders (the spec names no
    /// border; this is the one of `filter.json` and the saliency reference).
    Gabor {
        /// Carrier period in pixels (7).
        period: f32,
        /// Envelope σ in pixels (7/3).
        sigma: f32,
        /// Kernel side, odd (9).
        size: usize,
    },
    /// Spec §1.3 item 1: Laplacian levels `L(σ) = D(σ) − LPF9(D(σ))` of the 9-tap binomial
    /// pyramid D of level 0, modulated by `cos φ` and `sin φ`, `φ = k (x − w/2) cos(θ + 90°) +
    /// k (y − h/2) sin(θ + 90°)`, both low-passed with the 9-tap binomial, quadrature energy
    /// `sqrt(re² + im²)`, then a 5-pixel linear border attenuation (iNVT
    /// `inplaceAttenuateBorders`: row/column `i` from the edge scaled by `(i + 1) / 6`).
    ///
    /// Deviations from iNVT, both so the maps line up with the rest of this crate: D uses
    /// reflect-101 borders and the size rule of the given pyramid (iNVT renormalises the
    /// kernel at the border and floors sizes); no "Gabor intensity" gain is applied (a
    /// constant factor, removed by the normalisation N(·) of spec §1.5).
    Greenspan {
        /// Carrier wave number in rad/pixel (2.6 for the 9-tap filters).
        #[serde(default = "default_greenspan_k")]
        k: f32,
    },
}

/// Greenspan's wave number for the 9-tap filters.
fn default_greenspan_k() -> f32 {
    2.6
}

impl Default for OrientationFilter {
    /// The spec DEFAULT: Gabor, period 7, σ = 7/3, 9×9.
    fn default() -> Self {
        Self::Gabor {
            period: 7.0,
            sigma: 7.0 / 3.0,
            size: 9,
        }
    }
}

/// The orientation maps of one θ over a contiguous range of pyramid levels.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientedPyramid {
    theta_deg: f32,
    first_level: usize,
    maps: Vec<Plane>,
}

impl OrientedPyramid {
    /// The orientation θ in degrees.
    pub fn theta_deg(&self) -> f32 {
        self.theta_deg
    }

    /// The pyramid levels held, as a half-open range (e.g. `2..9` for levels 2..=8).
    pub fn level_range(&self) -> Range<usize> {
        self.first_level..self.first_level + self.maps.len()
    }

    /// The map at pyramid level `k`, or `None` when that level was not computed.
    pub fn get(&self, k: usize) -> Option<ArrayView2<'_, f32>> {
        k.checked_sub(self.first_level)
            .and_then(|i| self.maps.get(i))
            .map(|m| m.view())
    }

    /// The map at pyramid level `k` (same shape as the Gaussian level `k`).
    ///
    /// # Panics
    /// If `k` is outside [`Self::level_range`].
    pub fn level(&self, k: usize) -> ArrayView2<'_, f32> {
        let range = self.level_range();
        match self.get(k) {
            Some(m) => m,
            None => panic!("orientation level {k} requested, levels {range:?} were computed"),
        }
    }

    /// The maps, finest level first (index 0 is level `level_range().start`).
    pub fn maps(&self) -> &[Plane] {
        &self.maps
    }
}

/// Validated orientation filters for a list of θ, ready to run on any pyramid.
#[derive(Debug, Clone, PartialEq)]
pub struct OrientationBank {
    thetas_deg: Vec<f32>,
    kind: BankKind,
}

#[derive(Debug, Clone, PartialEq)]
enum BankKind {
    /// The pairs (kept for inspection) and their shared-pass plan.
    Gabor {
        pairs: Vec<GaborPair>,
        plan: GaborPlan,
    },
    Greenspan {
        k: f32,
    },
}

impl OrientationBank {
    /// Builds the filters of `filter` for every θ in `thetas_deg` (degrees, 0 = horizontal
    /// bars).
    ///
    /// # Errors
    /// The [`GaborPair::new`] errors for a Gabor filter; [`PyramidError::InvalidParameter`]
    /// for a non-finite θ or a non-positive or non-finite Greenspan `k`.
    pub fn new(filter: &OrientationFilter, thetas_deg: &[f32]) -> Result<Self, PyramidError> {
        if let Some(&t) = thetas_deg.iter().find(|t| !t.is_finite()) {
            return Err(PyramidError::InvalidParameter {
                name: "theta_deg",
                value: f64::from(t),
                reason: "must be finite",
            });
        }
        let kind = match *filter {
            OrientationFilter::Gabor {
                period,
                sigma,
                size,
            } => {
                let pairs: Vec<GaborPair> = thetas_deg
                    .iter()
                    .map(|&theta_deg| {
                        GaborPair::new(&GaborParams {
                            period,
                            sigma,
                            theta_deg,
                            size,
                        })
                    })
                    .collect::<Result<_, _>>()?;
                let plan = GaborPlan::new(&pairs);
                BankKind::Gabor { pairs, plan }
            }
            OrientationFilter::Greenspan { k } => {
                if !(k.is_finite() && k > 0.0) {
                    return Err(PyramidError::InvalidParameter {
                        name: "k",
                        value: f64::from(k),
                        reason: "must be finite and > 0",
                    });
                }
                BankKind::Greenspan { k }
            }
        };
        Ok(Self {
            thetas_deg: thetas_deg.to_vec(),
            kind,
        })
    }

    /// The Gabor pairs, one per θ (empty for the Greenspan filter).
    pub fn gabor_pairs(&self) -> &[GaborPair] {
        match &self.kind {
            BankKind::Gabor { pairs, .. } => pairs,
            BankKind::Greenspan { .. } => &[],
        }
    }

    /// The Gabor energies `|src ⋆ even| + |src ⋆ odd|` of one plane for every θ (in
    /// [`Self::thetas_deg`] order) with the bank's shared-pass plan, built once with the bank
    /// (so a caller that keeps the bank never rebuilds it); `None` for the Greenspan filter.
    /// Equal to [`gabor_energies`](crate::gabor_energies) of [`Self::gabor_pairs`].
    pub fn gabor_energies(&self, src: ArrayView2<'_, f32>, border: Border) -> Option<Vec<Plane>> {
        match &self.kind {
            BankKind::Gabor { plan, .. } => Some(plan.energies(src, border)),
            BankKind::Greenspan { .. } => None,
        }
    }

    /// The orientations, in output order.
    pub fn thetas_deg(&self) -> &[f32] {
        &self.thetas_deg
    }

    /// One [`OrientedPyramid`] per θ (in [`Self::thetas_deg`] order) holding the maps of
    /// `levels` (an empty range gives empty pyramids); each map has the shape of the
    /// Gaussian level it belongs to.
    ///
    /// # Errors
    /// [`PyramidError::LevelOutOfRange`] when `levels` ends beyond the last level of `gauss`.
    pub fn pyramids(
        &self,
        gauss: &Pyramid,
        levels: RangeInclusive<usize>,
    ) -> Result<Vec<OrientedPyramid>, PyramidError> {
        let (first, last) = (*levels.start(), *levels.end());
        let max_level = gauss.n_levels() - 1;
        if first <= last && last > max_level {
            return Err(PyramidError::LevelOutOfRange {
                level: last,
                max_level,
            });
        }
        let n_thetas = self.thetas_deg.len();
        let mut per_theta: Vec<Vec<Plane>> = vec![Vec::new(); n_thetas];
        if first <= last {
            // [level][theta]; levels are independent, so they run in parallel.
            let by_level: Vec<Vec<Plane>> = match &self.kind {
                BankKind::Gabor { plan, .. } => map_levels(first..=last, |lev| {
                    plan.energies(gauss.level(lev), Border::Reflect101)
                }),
                BankKind::Greenspan { k } => {
                    let lp = Kernel1d::binomial9();
                    let d = Pyramid::with_kernel(gauss.level(0), last + 1, &lp, gauss.size_rule());
                    map_levels(first..=last, |lev| {
                        let lap = laplacian(d.level(lev), &lp);
                        self.thetas_deg
                            .iter()
                            .map(|&theta| greenspan_energy(lap.view(), *k, theta))
                            .collect()
                    })
                }
            };
            for maps in by_level {
                for (dst, m) in per_theta.iter_mut().zip(maps) {
                    dst.push(m);
                }
            }
        }
        Ok(self
            .thetas_deg
            .iter()
            .zip(per_theta)
            .map(|(&theta_deg, maps)| OrientedPyramid {
                theta_deg,
                first_level: first,
                maps,
            })
            .collect())
    }
}

/// `f` over `levels` in order: in parallel on a multi-thread pool, sequentially on a
/// one-thread pool (where handing work to the pool's thread would only add a cross-thread
/// wake-up per call). Results are in level order either way.
fn map_levels<T: Send>(
    levels: RangeInclusive<usize>,
    f: impl Fn(usize) -> T + Sync + Send,
) -> Vec<T> {
    if rayon::current_num_threads() > 1 {
        levels.into_par_iter().map(f).collect()
    } else {
        levels.map(f).collect()
    }
}

/// [`OrientationBank::new`] followed by [`OrientationBank::pyramids`]: the orientation
/// pyramids of `gauss` for each θ, output `[theta]` with maps for `levels` (spec: θ ∈ {0, 45,
/// 90, 135}, levels 2..=8).
///
/// # Errors
/// As [`OrientationBank::new`] and [`OrientationBank::pyramids`].
pub fn orientation_pyramids(
    gauss: &Pyramid,
    filter: &OrientationFilter,
    thetas_deg: &[f32],
    levels: RangeInclusive<usize>,
) -> Result<Vec<OrientedPyramid>, PyramidError> {
    OrientationBank::new(filter, thetas_deg)?.pyramids(gauss, levels)
}

/// Greenspan quadrature energy of one Laplacian level at orientation `theta_deg`, border
/// attenuated (see [`OrientationFilter::Greenspan`]).
pub fn greenspan_energy(lap: ArrayView2<'_, f32>, k: f32, theta_deg: f32) -> Plane {
    let (h, w) = lap.dim();
    let angle = (f64::from(theta_deg) + 90.0).to_radians();
    let (kx, ky) = (f64::from(k) * angle.cos(), f64::from(k) * angle.sin());
    let (w2, h2) = ((w / 2) as f64, (h / 2) as f64);
    let mut re = Plane::zeros((h, w));
    let mut im = Plane::zeros((h, w));
    Zip::indexed(&mut re)
        .and(&mut im)
        .and(&lap)
        .for_each(|(y, x), r, i, &v| {
            let phi = kx * (x as f64 - w2) + ky * (y as f64 - h2);
            let (s, c) = phi.sin_cos();
            *r = v * c as f32;
            *i = v * s as f32;
        });
    let lp = Kernel1d::binomial9();
    let re = convolve_separable(re.view(), &lp, &lp, Border::Reflect101);
    let im = convolve_separable(im.view(), &lp, &lp, Border::Reflect101);
    let mut out = re;
    Zip::from(&mut out)
        .and(&im)
        .for_each(|r, &i| *r = (*r * *r + i * i).sqrt());
    attenuate_borders(&mut out, 5);
    out
}

/// The Laplacian level `D(σ) − LPF9(D(σ))` of one level of the 9-tap binomial pyramid D
/// (built from `gauss`'s level 0 with `gauss`'s size rule, so shapes match `gauss`).
fn laplacian(level: ArrayView2<'_, f32>, lp: &Kernel1d) -> Plane {
    let blur = convolve_separable(level, lp, lp, Border::Reflect101);
    &level - &blur
}

/// iNVT `inplaceAttenuateBorders(a, size)`: the `i`-th row and column from each edge
/// (i = 0 .. size−1) is multiplied by `(i + 1) / (size + 1)`, corners twice; `size` shrinks to
/// half the smaller side for small maps.
fn attenuate_borders(a: &mut Plane, size: usize) {
    let (h, w) = a.dim();
    let size = size.min(w / 2).min(h / 2);
    if size == 0 {
        return;
    }
    let inc = 1.0 / (size as f32 + 1.0);
    for i in 0..size {
        let coeff = inc * (i as f32 + 1.0);
        a.row_mut(i).mapv_inplace(|v| v * coeff);
        a.row_mut(h - 1 - i).mapv_inplace(|v| v * coeff);
        a.column_mut(i).mapv_inplace(|v| v * coeff);
        a.column_mut(w - 1 - i).mapv_inplace(|v| v * coeff);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stripes(h: usize, w: usize, horizontal: bool) -> Plane {
        Plane::from_shape_fn((h, w), |(y, x)| {
            let t = if horizontal { y } else { x };
            if (t / 3) % 2 == 0 { 200.0 } else { 20.0 }
        })
    }

    #[test]
    fn gabor_prefers_the_bar_orientation() {
        // Horizontal bars excite θ = 0 far more than θ = 90, vertical bars the reverse.
        for (horizontal, best, worst) in [(true, 0, 2), (false, 2, 0)] {
            let g = Pyramid::gaussian(stripes(64, 64, horizontal).view(), 3);
            let o = orientation_pyramids(
                &g,
                &OrientationFilter::default(),
                &[0.0, 45.0, 90.0, 135.0],
                0..=0,
            )
            .unwrap();
            let mean = |k: usize| o[k].level(0).mean().unwrap();
            assert!(
                mean(best) > 5.0 * mean(worst),
                "{} vs {}",
                mean(best),
                mean(worst)
            );
        }
    }

    #[test]
    fn greenspan_prefers_the_bar_orientation() {
        // Period-2 stripes lie near the k = 2.6 rad/px carrier.
        for (horizontal, best, worst) in [(true, 0, 2), (false, 2, 0)] {
            let img = Plane::from_shape_fn((64, 64), |(y, x)| {
                let t = if horizontal { y } else { x };
                if t % 2 == 0 { 200.0 } else { 20.0 }
            });
            let g = Pyramid::gaussian(img.view(), 2);
            let o = orientation_pyramids(
                &g,
                &OrientationFilter::Greenspan { k: 2.6 },
                &[0.0, 45.0, 90.0, 135.0],
                0..=0,
            )
            .unwrap();
            let mean = |k: usize| o[k].level(0).mean().unwrap();
            assert!(
                mean(best) > 5.0 * mean(worst),
                "{} vs {}",
                mean(best),
                mean(worst)
            );
        }
    }

    #[test]
    fn levels_and_errors() {
        let g = Pyramid::gaussian(Plane::zeros((48, 64)).view(), 9);
        let o =
            orientation_pyramids(&g, &OrientationFilter::default(), &[0.0, 90.0], 2..=8).unwrap();
        assert_eq!(o.len(), 2);
        assert_eq!(o[1].theta_deg(), 90.0);
        assert_eq!(o[0].level_range(), 2..9);
        for k in 2..=8 {
            assert_eq!(o[0].level(k).dim(), g.level(k).dim());
        }
        assert!(o[0].get(1).is_none());
        assert_eq!(
            orientation_pyramids(&g, &OrientationFilter::default(), &[0.0], 2..=9),
            Err(PyramidError::LevelOutOfRange {
                level: 9,
                max_level: 8
            })
        );
        assert!(matches!(
            OrientationBank::new(&OrientationFilter::Greenspan { k: 0.0 }, &[0.0]),
            Err(PyramidError::InvalidParameter { name: "k", .. })
        ));
    }

    #[test]
    fn attenuation_ramp() {
        let mut a = Plane::from_elem((12, 12), 1.0);
        attenuate_borders(&mut a, 5);
        assert!((a[[0, 6]] - 1.0 / 6.0).abs() < 1e-6);
        assert!((a[[4, 6]] - 5.0 / 6.0).abs() < 1e-6);
        assert_eq!(a[[6, 6]], 1.0);
        assert!((a[[0, 0]] - 1.0 / 36.0).abs() < 1e-6);
    }
}
