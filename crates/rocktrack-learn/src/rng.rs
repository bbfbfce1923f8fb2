//! SplitMix64, the seeded generator behind the fold shuffle.

/// Sebastiano Vigna's SplitMix64 (the seeding generator of the xoshiro family,
/// <https://prng.di.unimi.it/splitmix64.c>): a 64-bit counter advanced by the golden-ratio
/// increment `0x9E3779B97F4A7C15` and passed through a fixed mixing function. It is tiny, has a
/// full 2^64 period and its output is a pure function of the seed, on every machine, which is
/// all the fold shuffle needs. Not for cryptography.
///
/// ```
/// use rocktrack_learn::SplitMix64;
///
/// let mut rng = SplitMix64::new(0);
/// assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
/// assert!(rng.below(10) < 10);
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose first output is the mix of `seed + 0x9E3779B97F4A7C15`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform value in `[0, 1)`: the top 53 bits of [`Self::next_u64`] times 2⁻⁵³.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// An index in `0..n` by Lemire's multiply-shift, `(next_u64() · n) >> 64` (bias below
    /// n / 2⁶⁴, no rejection loop). Returns 0 when `n` is 0.
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }

    /// A standard normal value (Box–Muller from two [`Self::next_f64`] draws); handy for tests
    /// and synthetic data.
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.next_f64(); // (0, 1]
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}
