//! Synthetic frames with a known horizon: value-noise ground, a flat or graded sky, sensor
//! noise, all from integer hashes (no generator state, so every pixel is reproducible).
#![allow(dead_code)]

use ndarray::Array2;

/// A 64-bit mix of `(seed, a, b)` (SplitMix64 finaliser).
pub fn hash(seed: u64, a: u64, b: u64) -> u64 {
    let mut z = seed
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(a.wrapping_mul(0xBF58_476D_1CE4_E5B9))
        .wrapping_add(b.wrapping_mul(0x94D0_49BB_1331_11EB));
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform in `[-1, 1)`.
pub fn unit(seed: u64, a: u64, b: u64) -> f32 {
    (hash(seed, a, b) >> 40) as f32 / (1u64 << 23) as f32 - 1.0
}

/// Approximately standard normal (sum of four uniforms, scaled).
pub fn gauss(seed: u64, a: u64, b: u64) -> f32 {
    let s: f32 = (0..4)
        .map(|k| unit(seed.wrapping_add(k * 7919), a, b))
        .sum();
    s * (3.0f32 / 4.0).sqrt()
}

/// Bilinear value noise with cells of `cell` pixels, in `[-1, 1]`.
pub fn value_noise(seed: u64, x: usize, y: usize, cell: usize) -> f32 {
    let (cx, cy) = ((x / cell) as u64, (y / cell) as u64);
    let (fx, fy) = (
        (x % cell) as f32 / cell as f32,
        (y % cell) as f32 / cell as f32,
    );
    let v = |i: u64, j: u64| unit(seed, i, j);
    let top = v(cx, cy) * (1.0 - fx) + v(cx + 1, cy) * fx;
    let bottom = v(cx, cy + 1) * (1.0 - fx) + v(cx + 1, cy + 1) * fx;
    top * (1.0 - fy) + bottom * fy
}

/// Rocky ground texture around `mean` with amplitude `amp` (three octaves).
pub fn ground(seed: u64, x: usize, y: usize, mean: f32, amp: f32) -> f32 {
    mean + amp
        * (0.5 * value_noise(seed, x, y, 3)
            + 0.3 * value_noise(seed + 1, x, y, 7)
            + 0.2 * value_noise(seed + 2, x, y, 17))
}

/// How a synthetic frame is made.
#[derive(Debug, Clone, Copy)]
pub struct Spec {
    pub height: usize,
    pub width: usize,
    pub seed: u64,
    /// Sky value at the top row and its change per row.
    pub sky_top: f32,
    pub sky_gradient: f32,
    pub ground_mean: f32,
    pub ground_amp: f32,
    /// Standard deviation of the additive sensor noise (the result is clamped to [0, 255]).
    pub noise: f32,
}

impl Default for Spec {
    fn default() -> Self {
        Self {
            height: 240,
            width: 320,
            seed: 1,
            sky_top: 200.0,
            sky_gradient: 0.0,
            ground_mean: 110.0,
            ground_amp: 60.0,
            noise: 1.0,
        }
    }
}

/// A frame whose column `x` is sky for rows `y < horizon(x)` (continuous), ground below; and
/// the first ground row of every column.
pub fn frame_with_horizon(
    spec: &Spec,
    horizon: impl Fn(usize) -> f32,
) -> (Array2<f32>, Vec<usize>) {
    let first_ground: Vec<usize> = (0..spec.width)
        .map(|x| (horizon(x).max(0.0).ceil() as usize).min(spec.height))
        .collect();
    let img = Array2::from_shape_fn((spec.height, spec.width), |(y, x)| {
        let clean = if y < first_ground[x] {
            spec.sky_top + spec.sky_gradient * y as f32
        } else {
            ground(spec.seed, x, y, spec.ground_mean, spec.ground_amp)
        };
        let n = spec.noise * gauss(spec.seed + 100, x as u64, y as u64);
        (clean + n).clamp(0.0, 255.0)
    });
    (img, first_ground)
}
