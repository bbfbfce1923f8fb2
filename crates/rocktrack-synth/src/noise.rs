//! Counter-based random numbers and value noise.
//!
//! Every random quantity in this crate is a pure function of a seed and integer coordinates
//! (SplitMix64-style hashing, Steele, Lea & Flood 2014), so rendering order and thread count
//! never change a pixel.

/// SplitMix64 finaliser: a fast, well-mixed 64-bit hash.
#[inline]
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform `[0, 1)` from the top 24 bits of a hash.
#[inline]
pub(crate) fn unit_f32(h: u64) -> f32 {
    (h >> 40) as f32 * (1.0 / 16_777_216.0)
}

/// A small sequential generator (SplitMix64) for scene construction.
#[derive(Debug, Clone)]
pub(crate) struct Rng {
    state: u64,
}

impl Rng {
    /// A generator for `seed` and a stream label (so independent parts of a scene draw from
    /// independent streams).
    pub(crate) fn new(seed: u64, stream: u64) -> Self {
        Self {
            state: mix64(seed ^ mix64(stream.wrapping_add(0x5851_F42D_4C95_7F2D))),
        }
    }

    /// Next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        mix64(self.state)
    }

    /// Uniform `[0, 1)`.
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
    }

    /// Uniform `[lo, hi)`.
    pub(crate) fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Standard normal (Box–Muller).
    pub(crate) fn normal(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }

    /// Poisson-distributed count with mean `lambda` (Knuth for small means, normal
    /// approximation above 50).
    pub(crate) fn poisson(&mut self, lambda: f64) -> usize {
        if lambda <= 0.0 {
            return 0;
        }
        if lambda > 50.0 {
            return (lambda + lambda.sqrt() * self.normal()).round().max(0.0) as usize;
        }
        let l = (-lambda).exp();
        let mut k = 0;
        let mut p = 1.0;
        loop {
            p *= self.uniform();
            if p <= l {
                return k;
            }
            k += 1;
        }
    }

    /// A uniformly distributed unit vector.
    pub(crate) fn unit_vector(&mut self) -> [f64; 3] {
        let z = self.range(-1.0, 1.0);
        let phi = self.range(0.0, std::f64::consts::TAU);
        let r = (1.0 - z * z).max(0.0).sqrt();
        [r * phi.cos(), r * phi.sin(), z]
    }
}

/// `floor` without a libm call (the standard one is not inlined on every target).
#[inline]
fn fast_floor(x: f32) -> f32 {
    let i = x as i64 as f32;
    if i > x { i - 1.0 } else { i }
}

#[inline]
fn smooth(t: f32) -> f32 {
    t * t * (3.0 - 2.0 * t)
}

/// A cheap lattice hash for value noise (one multiply–xorshift round; plenty for texture).
#[inline]
fn lattice_hash(seed: u64, x: i64, y: i64) -> u64 {
    let mut h = seed
        ^ (x as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (y as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    h = (h ^ (h >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^ (h >> 32)
}

#[inline]
fn lattice2(seed: u64, x: i64, y: i64) -> f32 {
    unit_f32(lattice_hash(seed, x, y)) * 2.0 - 1.0
}

/// 2-D value noise in `[-1, 1]` with unit lattice spacing.
#[inline]
pub(crate) fn value2(seed: u64, x: f32, y: f32) -> f32 {
    let xf = fast_floor(x);
    let yf = fast_floor(y);
    let (ix, iy) = (xf as i64, yf as i64);
    let (tx, ty) = (smooth(x - xf), smooth(y - yf));
    let a = lattice2(seed, ix, iy);
    let b = lattice2(seed, ix + 1, iy);
    let c = lattice2(seed, ix, iy + 1);
    let d = lattice2(seed, ix + 1, iy + 1);
    let ab = a + (b - a) * tx;
    let cd = c + (d - c) * tx;
    ab + (cd - ab) * ty
}

/// 3-D value noise in `[-1, 1]` with unit lattice spacing.
#[inline]
pub(crate) fn value3(seed: u64, x: f32, y: f32, z: f32) -> f32 {
    let (xf, yf, zf) = (fast_floor(x), fast_floor(y), fast_floor(z));
    let (ix, iy, iz) = (xf as i64, yf as i64, zf as i64);
    let (tx, ty, tz) = (smooth(x - xf), smooth(y - yf), smooth(z - zf));
    let l = |dx: i64, dy: i64, dz: i64| {
        let s = seed ^ ((iz + dz) as u64).wrapping_mul(0x94D0_49BB_1331_11EB);
        lattice2(s, ix + dx, iy + dy)
    };
    let lerp = |a: f32, b: f32, t: f32| a + (b - a) * t;
    let x00 = lerp(l(0, 0, 0), l(1, 0, 0), tx);
    let x10 = lerp(l(0, 1, 0), l(1, 1, 0), tx);
    let x01 = lerp(l(0, 0, 1), l(1, 0, 1), tx);
    let x11 = lerp(l(0, 1, 1), l(1, 1, 1), tx);
    lerp(lerp(x00, x10, ty), lerp(x01, x11, ty), tz)
}

/// Fractal (fBm) 2-D value noise: octaves of `value2` from wavelength `scale` down to the
/// `footprint` (the world size of one pixel), each octave's amplitude multiplied by
/// `persistence`, at most `max_octaves` of them. Octaves finer than the footprint are faded out, which band-limits the
/// texture and avoids aliasing in the far field. Roughly in `[-1, 1]`.
pub(crate) fn fbm2(
    seed: u64,
    x: f32,
    y: f32,
    scale: f32,
    persistence: f32,
    footprint: f32,
    max_octaves: u64,
) -> f32 {
    let mut sum = 0.0;
    let mut norm = 0.0;
    let mut amp = 1.0;
    let mut freq = 1.0 / scale;
    let mut k = 0u64;
    while k < max_octaves {
        let wavelength = 1.0 / freq;
        // Fade weight: 1 while the wavelength exceeds four footprints, 0 below two.
        let w = ((wavelength / footprint - 2.0) * 0.5).clamp(0.0, 1.0);
        if w <= 0.0 {
            break;
        }
        sum += amp * w * value2(seed.wrapping_add(k), x * freq, y * freq);
        norm += amp;
        amp *= persistence;
        freq *= 2.03;
        k += 1;
    }
    if norm > 0.0 { sum / norm } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_noise_is_bounded_and_continuous() {
        for i in 0..200 {
            let x = i as f32 * 0.137 - 7.0;
            let v = value2(3, x, 0.5 * x);
            assert!((-1.0..=1.0).contains(&v));
            let w = value2(3, x + 1e-3, 0.5 * x);
            assert!((v - w).abs() < 0.01);
            let v3 = value3(4, x, -x, 0.3 * x);
            assert!((-1.0..=1.0).contains(&v3));
        }
    }

    #[test]
    fn rng_streams_differ_and_repeat() {
        let a: Vec<u64> = (0..4).map(|_| Rng::new(1, 0).next_u64()).collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        assert_ne!(Rng::new(1, 0).next_u64(), Rng::new(1, 1).next_u64());
        let mut r = Rng::new(9, 9);
        let mean = (0..4000).map(|_| r.poisson(3.0) as f64).sum::<f64>() / 4000.0;
        assert!((mean - 3.0).abs() < 0.15, "{mean}");
    }
}
