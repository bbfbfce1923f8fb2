//! Gabor quadrature pairs and orientation energy, spec §1.3 realisation 2 (the DEFAULT):
//! SaliencyToolbox `makeGaborFilter.m` / iNVT `GaborPyrBuilder(θ, 7, 1, 9)` numbers, the
//! "oriented Gabor pyramids" of Itti, Koch & Niebur 1998.
//!
//! Kernel (rows `y = -r..=r`, columns `x = -r..=r`, `r = size / 2`):
//! `g(x, y) = exp(-(x² + y²) / (2σ²)) · cos(2π u / period + phase)`, `u = y cos θ − x sin θ`
//! (θ is the bar orientation, 0° = horizontal bars), then the mean is subtracted and the
//! kernel divided by its L2 norm. Phase 0 gives the even kernel, 90° the odd one. This is
//! exactly `filter.json`'s `meta.gabor` definition.
//!
//! Speed: the raw kernel is a sum of two separable products,
//! `cos(ωyc + φ − ωxs) = cos(ωyc + φ) cos(ωxs) + sin(ωyc + φ) sin(ωxs)` (ω = 2π/period,
//! c = cos θ, s = sin θ), and the mean is a constant (separable) kernel, so
//! [`gabor_energy`] runs 1-D passes (two x passes shared by both phases, up to four y passes,
//! plus one box filter) instead of two 9×9 correlations; factors that vanish (for θ = 0° and
//! 90°) are skipped. The result equals [`filter_2d`](crate::filter_2d) with the pair's kernels
//! up to `f32` rounding (tested).

use ndarray::{Array2, ArrayView2, Zip};
use rocktrack_core::Plane;

use crate::convolve::{as_slice, contiguous, h_pass, plane_from_vec, row_border, v_pass};
use crate::{Border, Kernel2d, PyramidError};

/// Parameters of one Gabor pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaborParams {
    /// Carrier period in pixels (spec DEFAULT 7).
    pub period: f32,
    /// Standard deviation of the isotropic Gaussian envelope in pixels (DEFAULT 7/3).
    pub sigma: f32,
    /// Bar orientation in degrees, 0 = horizontal bars, counter-clockwise on screen is
    /// increasing θ as defined by `u = y cos θ − x sin θ` with y down.
    pub theta_deg: f32,
    /// Kernel side in pixels, odd (DEFAULT 9).
    pub size: usize,
}

impl GaborParams {
    /// The spec DEFAULT (§1.3 item 2, §5.1) at orientation `theta_deg`: period 7, σ = 7/3,
    /// 9×9.
    pub fn with_theta(theta_deg: f32) -> Self {
        Self {
            period: 7.0,
            sigma: 7.0 / 3.0,
            theta_deg,
            size: 9,
        }
    }
}

impl Default for GaborParams {
    /// [`GaborParams::with_theta`]`(0.0)`.
    fn default() -> Self {
        Self::with_theta(0.0)
    }
}

/// An even (phase 0°) and odd (phase 90°) Gabor kernel, each zero-mean and of unit L2 norm
/// (in `f64`, then rounded to `f32`), with their separable decomposition for fast filtering.
#[derive(Debug, Clone, PartialEq)]
pub struct GaborPair {
    params: GaborParams,
    even: Kernel2d,
    odd: Kernel2d,
    sep: Separable,
}

impl GaborPair {
    /// Builds the pair for `p`.
    ///
    /// # Errors
    /// [`PyramidError::InvalidParameter`] for a non-positive or non-finite `period` or `sigma`,
    /// a non-finite `theta_deg`, or an even or zero `size`; [`PyramidError::DegenerateGabor`]
    /// when a kernel is zero after mean subtraction (for example `size = 1`).
    pub fn new(p: &GaborParams) -> Result<Self, PyramidError> {
        check_positive("period", p.period)?;
        check_positive("sigma", p.sigma)?;
        if !p.theta_deg.is_finite() {
            return Err(PyramidError::InvalidParameter {
                name: "theta_deg",
                value: f64::from(p.theta_deg),
                reason: "must be finite",
            });
        }
        if p.size % 2 == 0 {
            return Err(PyramidError::InvalidParameter {
                name: "size",
                value: p.size as f64,
                reason: "must be odd and >= 1",
            });
        }
        let factors = Factors::new(p);
        let even = factors.kernel(0, p)?;
        let odd = factors.kernel(1, p)?;
        let sep = Separable::new(&factors, &even, &odd);
        Ok(Self {
            params: *p,
            even: even.kernel,
            odd: odd.kernel,
            sep,
        })
    }

    /// The parameters the pair was built from.
    pub fn params(&self) -> &GaborParams {
        &self.params
    }

    /// The even (cosine, phase 0°) kernel.
    pub fn even(&self) -> &Kernel2d {
        &self.even
    }

    /// The odd (sine, phase 90°) kernel.
    pub fn odd(&self) -> &Kernel2d {
        &self.odd
    }
}

/// Orientation energy `|src ⋆ even| + |src ⋆ odd|` (⋆ = correlation, OpenCV `filter2D`
/// semantics, `border` outside the image), spec §1.3 item 2. Output shape = input shape.
pub fn gabor_energy(src: ArrayView2<'_, f32>, pair: &GaborPair, border: Border) -> Plane {
    gabor_energies(src, std::slice::from_ref(pair), border)
        .pop()
        // Invariant: one pair in, one plane out.
        .expect("one energy map per pair")
}

/// [`gabor_energy`] for several pairs on one plane, sharing the box (mean) filter between
/// them; one output per pair, in order.
pub fn gabor_energies(src: ArrayView2<'_, f32>, pairs: &[GaborPair], border: Border) -> Vec<Plane> {
    let (h, w) = src.dim();
    if h == 0 || w == 0 {
        return pairs.iter().map(|_| Plane::zeros((h, w))).collect();
    }
    let src = contiguous(src);
    let s = as_slice(&src);
    // Box sums, one per distinct kernel size.
    let mut boxes: Vec<(usize, Vec<f32>)> = Vec::new();
    pairs
        .iter()
        .map(|pair| {
            let size = pair.params.size;
            let bx = match boxes.iter().position(|(n, _)| *n == size) {
                Some(i) => i,
                None => {
                    let ones = vec![1.0f32; size];
                    let t = h_pass(s, h, w, &ones, border);
                    boxes.push((size, v_pass(&t, h, w, &ones, row_border(border, &ones))));
                    boxes.len() - 1
                }
            };
            pair.sep.energy(s, h, w, &boxes[bx].1, border)
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------

/// The 1-D factors of the raw (not yet normalised) kernels, in `f64`.
struct Factors {
    /// `G(x) cos(ω x s)` and `G(x) sin(ω x s)`.
    x: [Vec<f64>; 2],
    /// For phase index `p` (0 → 0°, 1 → 90°): `G(y) cos(ω y c + φ)` and `G(y) sin(ω y c + φ)`.
    y: [[Vec<f64>; 2]; 2],
}

impl Factors {
    fn new(p: &GaborParams) -> Self {
        let r = (p.size / 2) as f64;
        let omega = 2.0 * std::f64::consts::PI / f64::from(p.period);
        let sigma = f64::from(p.sigma);
        let theta = f64::from(p.theta_deg).to_radians();
        let (s, c) = theta.sin_cos();
        let g = |t: f64| (-t * t / (2.0 * sigma * sigma)).exp();
        let coords: Vec<f64> = (0..p.size).map(|i| i as f64 - r).collect();
        let xf = |f: fn(f64) -> f64| coords.iter().map(|&x| g(x) * f(omega * x * s)).collect();
        let yf = |f: fn(f64) -> f64, phase: f64| {
            coords
                .iter()
                .map(|&y| g(y) * f(omega * y * c + phase))
                .collect()
        };
        let half_pi = std::f64::consts::FRAC_PI_2;
        Self {
            x: [xf(f64::cos), xf(f64::sin)],
            y: [
                [yf(f64::cos, 0.0), yf(f64::sin, 0.0)],
                [yf(f64::cos, half_pi), yf(f64::sin, half_pi)],
            ],
        }
    }

    /// The normalised kernel of phase index `phase`, with its mean and norm.
    fn kernel(&self, phase: usize, p: &GaborParams) -> Result<Normalised, PyramidError> {
        let n = p.size;
        let [yc, ys] = &self.y[phase];
        let raw =
            Array2::from_shape_fn((n, n), |(i, j)| yc[i] * self.x[0][j] + ys[i] * self.x[1][j]);
        let mean = raw.sum() / (n * n) as f64;
        let norm = raw
            .iter()
            .map(|v| (v - mean) * (v - mean))
            .sum::<f64>()
            .sqrt();
        let peak = raw.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if norm.is_nan() || norm <= 1e-9 * peak {
            return Err(PyramidError::DegenerateGabor {
                theta_deg: p.theta_deg,
                phase_deg: if phase == 0 { 0.0 } else { 90.0 },
                size: n,
            });
        }
        let taps = raw.mapv(|v| ((v - mean) / norm) as f32);
        Ok(Normalised {
            // Invariant: odd square shape and finite taps (norm > 0) by construction.
            kernel: Kernel2d::new(taps).expect("odd square finite kernel"),
            mean,
            norm,
        })
    }
}

struct Normalised {
    kernel: Kernel2d,
    mean: f64,
    norm: f64,
}

/// `kernel = Σ_t y_t ⊗ x_{src_t} + box_coeff · 1 ⊗ 1`, for the even and odd kernel.
#[derive(Debug, Clone, PartialEq)]
struct Separable {
    /// The x factors (`f32`), `None` when identically negligible.
    x: [Option<Vec<f32>>; 2],
    /// Per phase: y factors (already divided by the norm) applied to x pass 0 and 1.
    y: [[Option<Vec<f32>>; 2]; 2],
    /// Per phase: `−mean / norm`, the weight of the box filter.
    box_coeff: [f32; 2],
}

impl Separable {
    fn new(f: &Factors, even: &Normalised, odd: &Normalised) -> Self {
        // A factor is dropped when it is below 1e-12 of the envelope's peak (1): its
        // contribution is far below f32 resolution (for θ = 90° the cos θ factor is 6e-17).
        let keep = |v: &[f64]| v.iter().any(|t| t.abs() > 1e-12);
        let to_f32 = |v: &[f64], scale: f64| v.iter().map(|t| (t / scale) as f32).collect();
        let x = [0, 1].map(|k| keep(&f.x[k]).then(|| to_f32(&f.x[k], 1.0)));
        let norms = [even.norm, odd.norm];
        let y = [0, 1].map(|p| {
            [0, 1]
                .map(|k| (x[k].is_some() && keep(&f.y[p][k])).then(|| to_f32(&f.y[p][k], norms[p])))
        });
        Self {
            x,
            y,
            box_coeff: [
                (-even.mean / even.norm) as f32,
                (-odd.mean / odd.norm) as f32,
            ],
        }
    }

    fn energy(&self, s: &[f32], h: usize, w: usize, box_sum: &[f32], border: Border) -> Plane {
        let xs: Vec<Option<(Vec<f32>, Border)>> = self
            .x
            .iter()
            .map(|kx| {
                kx.as_ref()
                    .map(|kx| (h_pass(s, h, w, kx, border), row_border(border, kx)))
            })
            .collect();
        let phase = |p: usize| {
            let mut acc: Vec<f32> = box_sum.iter().map(|&b| self.box_coeff[p] * b).collect();
            for (ky, x) in self.y[p].iter().zip(&xs) {
                if let (Some(ky), Some((tmp, vb))) = (ky, x) {
                    let part = v_pass(tmp, h, w, ky, *vb);
                    acc.iter_mut().zip(&part).for_each(|(a, b)| *a += b);
                }
            }
            plane_from_vec(h, w, acc)
        };
        let mut even = phase(0);
        let odd = phase(1);
        Zip::from(&mut even)
            .and(&odd)
            .for_each(|e, &o| *e = e.abs() + o.abs());
        even
    }
}

fn check_positive(name: &'static str, v: f32) -> Result<(), PyramidError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PyramidError::InvalidParameter {
            name,
            value: f64::from(v),
            reason: "must be finite and > 0",
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter_2d;

    #[test]
    fn kernels_are_zero_mean_unit_norm() {
        for theta in [0.0, 45.0, 90.0, 135.0, 17.0] {
            let pair = GaborPair::new(&GaborParams::with_theta(theta)).unwrap();
            for k in [pair.even(), pair.odd()] {
                let sum: f64 = k.taps().iter().map(|&v| f64::from(v)).sum();
                let l2: f64 = k.taps().iter().map(|&v| f64::from(v).powi(2)).sum();
                assert!(sum.abs() < 1e-6, "theta {theta}: sum {sum}");
                assert!((l2 - 1.0).abs() < 1e-6, "theta {theta}: l2 {l2}");
            }
        }
    }

    #[test]
    fn invalid_parameters() {
        let mut p = GaborParams {
            size: 8,
            ..GaborParams::default()
        };
        assert!(matches!(
            GaborPair::new(&p),
            Err(PyramidError::InvalidParameter { name: "size", .. })
        ));
        p.size = 1;
        assert!(matches!(
            GaborPair::new(&p),
            Err(PyramidError::DegenerateGabor { size: 1, .. })
        ));
        p = GaborParams {
            sigma: -1.0,
            ..GaborParams::default()
        };
        assert!(matches!(
            GaborPair::new(&p),
            Err(PyramidError::InvalidParameter { name: "sigma", .. })
        ));
    }

    #[test]
    fn separable_energy_matches_direct_filtering() {
        let src = Plane::from_shape_fn((13, 17), |(y, x)| ((y * 31 + x * 17) % 23) as f32 * 10.0);
        for theta in [0.0, 45.0, 90.0, 135.0, 30.0] {
            let pair = GaborPair::new(&GaborParams::with_theta(theta)).unwrap();
            for border in [
                Border::Reflect101,
                Border::Replicate,
                Border::Constant(50.0),
            ] {
                let e = filter_2d(src.view(), pair.even(), border);
                let o = filter_2d(src.view(), pair.odd(), border);
                let fast = gabor_energy(src.view(), &pair, border);
                for ((f, a), b) in fast.iter().zip(&e).zip(&o) {
                    let want = a.abs() + b.abs();
                    assert!(
                        (f - want).abs() < 2e-3,
                        "theta {theta} {border:?}: {f} vs {want}"
                    );
                }
            }
        }
    }
}
