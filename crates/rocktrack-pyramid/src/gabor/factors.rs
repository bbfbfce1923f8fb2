//! The 1-D factors of the Gabor kernels in `f64` and the normalised 2-D kernels built from
//! them (code moved unchanged from `gabor.rs`).

use super::*;

/// The 1-D factors of the raw (not yet normalised) kernels, in `f64`.
pub(super) struct Factors {
    /// `G(x) cos(ω x s)` and `G(x) sin(ω x s)`.
    x: [Vec<f64>; 2],
    /// For phase index `p`: the y factors multiplying `x[0]` and `x[1]`. Phase 0°:
    /// `G cos(ωyc)`, `G sin(ωyc)`; phase 90° (`cos(A + 90°) = −sin A`, `sin(A + 90°) = cos A`):
    /// `−G sin(ωyc)`, `G cos(ωyc)`.
    y: [[Vec<f64>; 2]; 2],
}

impl Factors {
    pub(super) fn new(p: &GaborParams) -> Self {
        let r = (p.size / 2) as f64;
        let omega = 2.0 * std::f64::consts::PI / f64::from(p.period);
        let sigma = f64::from(p.sigma);
        let (s, c) = sin_cos_deg(f64::from(p.theta_deg));
        let g = |t: f64| (-t * t / (2.0 * sigma * sigma)).exp();
        let coords: Vec<f64> = (0..p.size).map(|i| i as f64 - r).collect();
        let along = |k: f64, f: fn(f64) -> f64, sign: f64| -> Vec<f64> {
            coords
                .iter()
                .map(|&t| sign * g(t) * f(omega * t * k))
                .collect()
        };
        Self {
            x: [along(s, f64::cos, 1.0), along(s, f64::sin, 1.0)],
            y: [
                [along(c, f64::cos, 1.0), along(c, f64::sin, 1.0)],
                [along(c, f64::sin, -1.0), along(c, f64::cos, 1.0)],
            ],
        }
    }

    /// The normalised kernel of phase index `phase`, with its mean and norm.
    pub(super) fn kernel(&self, phase: usize, p: &GaborParams) -> Result<Normalised, PyramidError> {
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

    /// The `f32` separable form; terms with an identically zero factor are dropped.
    pub(super) fn separable(&self, even: &Normalised, odd: &Normalised) -> Separable {
        let to_f32 = |v: &[f64]| -> Vec<f32> { v.iter().map(|&t| t as f32).collect() };
        let nonzero = |v: &[f32]| v.iter().any(|&t| t != 0.0);
        let terms = [0, 1].map(|p| {
            (0..2)
                .map(|k| (to_f32(&self.y[p][k]), to_f32(&self.x[k])))
                .filter(|(y, x)| nonzero(y) && nonzero(x))
                .collect()
        });
        Separable {
            terms,
            inv_norm: [(1.0 / even.norm) as f32, (1.0 / odd.norm) as f32],
            box_coeff: [
                (-even.mean / even.norm) as f32,
                (-odd.mean / odd.norm) as f32,
            ],
        }
    }
}

/// `(sin θ, cos θ)` for θ in degrees, exact at multiples of 90° and exactly mirrored under
/// θ → 180° − θ (sine kept, cosine negated) and θ → θ + 180° (both negated).
pub(super) fn sin_cos_deg(theta: f64) -> (f64, f64) {
    let quarter = |r: f64| {
        if r == 0.0 {
            (0.0, 1.0)
        } else if r == 90.0 {
            (1.0, 0.0)
        } else {
            r.to_radians().sin_cos()
        }
    };
    let half = |r: f64| {
        if r > 90.0 {
            let (s, c) = quarter(180.0 - r);
            (s, -c)
        } else {
            quarter(r)
        }
    };
    let r = theta.rem_euclid(360.0);
    if r >= 180.0 {
        let (s, c) = half(r - 180.0);
        (-s, -c)
    } else {
        half(r)
    }
}

pub(super) struct Normalised {
    pub(super) kernel: Kernel2d,
    pub(super) mean: f64,
    pub(super) norm: f64,
}
