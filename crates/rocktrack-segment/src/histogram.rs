//! 256-bin histograms of 8-bit images (the input of Otsu 1979 and of the percentile levels of
//! spec §2.2).

use ndarray::ArrayView2;

/// Pixel counts per 8-bit level `0 ..= 255`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Histogram {
    counts: [u64; 256],
}

impl Histogram {
    /// The histogram of an 8-bit image (any memory layout).
    pub fn from_u8(img: ArrayView2<'_, u8>) -> Self {
        let mut counts = [0u64; 256];
        match img.as_slice_memory_order() {
            Some(slice) => {
                // Four interleaved sub-histograms break the store-to-load dependency on runs of
                // equal values; they are summed in a fixed order, so the result is exact.
                let mut sub = [[0u64; 256]; 4];
                let mut chunks = slice.chunks_exact(4);
                for c in &mut chunks {
                    sub[0][c[0] as usize] += 1;
                    sub[1][c[1] as usize] += 1;
                    sub[2][c[2] as usize] += 1;
                    sub[3][c[3] as usize] += 1;
                }
                for &v in chunks.remainder() {
                    counts[v as usize] += 1;
                }
                for s in &sub {
                    for (c, v) in counts.iter_mut().zip(s) {
                        *c += v;
                    }
                }
            }
            None => {
                for &v in img.iter() {
                    counts[v as usize] += 1;
                }
            }
        }
        Self { counts }
    }

    /// A histogram from explicit counts (`counts[v]` pixels at level `v`).
    pub fn from_counts(counts: [u64; 256]) -> Self {
        Self { counts }
    }

    /// The counts, indexed by level.
    pub fn counts(&self) -> &[u64; 256] {
        &self.counts
    }

    /// Number of pixels `N`.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// Lowest level with a non-zero count, `None` for an empty histogram.
    pub fn min_level(&self) -> Option<u8> {
        self.counts.iter().position(|&c| c > 0).map(level)
    }

    /// Highest level with a non-zero count, `None` for an empty histogram.
    pub fn max_level(&self) -> Option<u8> {
        self.counts.iter().rposition(|&c| c > 0).map(level)
    }

    /// `true` when at most one level is occupied (an empty or constant image).
    pub fn is_flat(&self) -> bool {
        self.min_level() == self.max_level()
    }

    /// Mean level μ = Σ v·h(v) / N (0 for an empty histogram).
    pub fn mean(&self) -> f64 {
        let n = self.total();
        if n == 0 {
            return 0.0;
        }
        let s: u64 = self
            .counts
            .iter()
            .enumerate()
            .map(|(v, &c)| v as u64 * c)
            .sum();
        s as f64 / n as f64
    }

    /// Population standard deviation σ = sqrt(Σ (v − μ)²·h(v) / N) (0 for an empty histogram).
    pub fn std_dev(&self) -> f64 {
        let n = self.total();
        if n == 0 {
            return 0.0;
        }
        let mu = self.mean();
        let ss: f64 = self
            .counts
            .iter()
            .enumerate()
            .map(|(v, &c)| (v as f64 - mu).powi(2) * c as f64)
            .sum();
        (ss / n as f64).sqrt()
    }
}

fn level(idx: usize) -> u8 {
    // Invariant: indices come from a 256-element array.
    u8::try_from(idx).expect("histogram index below 256")
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn counts_levels_and_extremes() {
        let img = array![[3u8, 3, 200], [0, 3, 255]];
        let h = Histogram::from_u8(img.view());
        assert_eq!(h.total(), 6);
        assert_eq!(h.counts()[3], 3);
        assert_eq!(h.min_level(), Some(0));
        assert_eq!(h.max_level(), Some(255));
        assert!(!h.is_flat());
        let t = img.t();
        assert_eq!(Histogram::from_u8(t), h);
    }

    #[test]
    fn empty_histogram() {
        let h = Histogram::from_counts([0; 256]);
        assert_eq!((h.total(), h.min_level(), h.max_level()), (0, None, None));
        assert!(h.is_flat());
        assert_eq!(h.mean(), 0.0);
    }

    #[test]
    fn mean_and_std() {
        let mut c = [0u64; 256];
        c[10] = 2;
        c[20] = 2;
        let h = Histogram::from_counts(c);
        assert_eq!(h.mean(), 15.0);
        assert_eq!(h.std_dev(), 5.0);
    }
}
