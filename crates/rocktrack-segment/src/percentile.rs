//! Two percentile ("p-tile") levels t0 and t1 of a 256-bin histogram: the reading of the
//! paper's "MAT algorithm" (Shaukat et al. 2013, eq. 5–6) given in spec §2.2.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::{Histogram, SegmentError};

/// The fraction H of the pixels in each histogram tail, a rational number in `(0, 1/2)`.
///
/// It is kept as an exact reduced fraction so that `k = ⌈H·N⌉` is computed in integer
/// arithmetic: in floating point `0.07 · 100` is `7.000000000000001`, whose ceiling 8 would move
/// the level. Serialised as a number (or read from
/// a decimal string); an `f64` is read through its shortest round-trip decimal, so `0.05`
/// means exactly 5/100.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TailFraction {
    num: u64,
    den: u64,
}

impl TailFraction {
    /// The spec DEFAULT, H = 5 % per tail.
    pub const DEFAULT: TailFraction = TailFraction { num: 1, den: 20 };

    /// The fraction `numerator / denominator`, reduced.
    ///
    /// # Errors
    /// [`SegmentError::ZeroDenominator`], or [`SegmentError::TailFractionOutOfRange`] unless
    /// `0 < numerator / denominator < 1/2`.
    pub fn from_ratio(numerator: u64, denominator: u64) -> Result<Self, SegmentError> {
        if denominator == 0 {
            return Err(SegmentError::ZeroDenominator {
                numerator,
                denominator,
            });
        }
        if numerator == 0 || u128::from(numerator) * 2 >= u128::from(denominator) {
            return Err(SegmentError::TailFractionOutOfRange {
                value: format!("{numerator}/{denominator}"),
            });
        }
        let g = gcd(numerator, denominator);
        Ok(Self {
            num: numerator / g,
            den: denominator / g,
        })
    }

    /// The fraction written as a plain decimal (`"0.05"`, `".025"`, `"0.10"`), exactly.
    ///
    /// # Errors
    /// [`SegmentError::InvalidDecimal`] for anything but digits with at most one `.` (at most
    /// 18 fractional digits), then as [`TailFraction::from_ratio`].
    pub fn from_decimal(text: &str) -> Result<Self, SegmentError> {
        let bad = |reason| SegmentError::InvalidDecimal {
            text: text.to_owned(),
            reason,
        };
        let t = text.trim();
        let (int_part, frac_part) = t.split_once('.').unwrap_or((t, ""));
        if int_part.is_empty() && frac_part.is_empty() {
            return Err(bad("no digits"));
        }
        if !int_part
            .bytes()
            .chain(frac_part.bytes())
            .all(|b| b.is_ascii_digit())
        {
            return Err(bad("only digits and one decimal point are allowed"));
        }
        if frac_part.len() > 18 {
            return Err(bad("more than 18 fractional digits"));
        }
        let int_value: u64 = if int_part.is_empty() {
            0
        } else {
            int_part
                .parse()
                .map_err(|_| bad("integer part too large"))?
        };
        let den = 10u64.pow(frac_part.len() as u32);
        let frac_value: u64 = if frac_part.is_empty() {
            0
        } else {
            frac_part
                .parse()
                .map_err(|_| bad("fractional part too large"))?
        };
        let num = int_value
            .checked_mul(den)
            .and_then(|v| v.checked_add(frac_value))
            .ok_or_else(|| bad("value too large"))?;
        Self::from_ratio(num, den).map_err(|_| SegmentError::TailFractionOutOfRange {
            value: text.to_owned(),
        })
    }

    /// The fraction given as a float, read through its shortest round-trip decimal
    /// (`0.05_f64` → 5/100).
    ///
    /// # Errors
    /// As [`TailFraction::from_decimal`]; non-finite and negative values are rejected.
    pub fn from_f64(value: f64) -> Result<Self, SegmentError> {
        if !value.is_finite() || value <= 0.0 || value >= 0.5 {
            return Err(SegmentError::TailFractionOutOfRange {
                value: value.to_string(),
            });
        }
        // `Display` for f64 never uses exponent notation, and prints the shortest decimal
        // that reads back to the same float.
        Self::from_decimal(&value.to_string())
    }

    /// Numerator of the reduced fraction.
    pub fn numerator(&self) -> u64 {
        self.num
    }

    /// Denominator of the reduced fraction.
    pub fn denominator(&self) -> u64 {
        self.den
    }

    /// The fraction as the nearest `f64`.
    pub fn as_f64(&self) -> f64 {
        self.num as f64 / self.den as f64
    }

    /// `k = ⌈H·N⌉`, computed exactly.
    pub fn tail_count(&self, n_pixels: u64) -> u64 {
        let p = u128::from(self.num) * u128::from(n_pixels);
        let d = u128::from(self.den);
        // Invariant: H < 1/2, so k ≤ N fits in u64.
        u64::try_from(p.div_ceil(d)).expect("tail count at most N")
    }
}

impl Default for TailFraction {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl fmt::Display for TailFraction {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.as_f64())
    }
}

impl FromStr for TailFraction {
    type Err = SegmentError;

    fn from_str(s: &str) -> Result<Self, SegmentError> {
        Self::from_decimal(s)
    }
}

impl Serialize for TailFraction {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_f64(self.as_f64())
    }
}

impl<'de> Deserialize<'de> for TailFraction {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Repr {
            Number(f64),
            Text(String),
        }
        match Repr::deserialize(deserializer)? {
            Repr::Number(v) => Self::from_f64(v),
            Repr::Text(t) => Self::from_decimal(&t),
        }
        .map_err(serde::de::Error::custom)
    }
}

/// The two percentile levels of spec §2.2.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PercentileLevels {
    /// Smallest level `v` with `#(src ≤ v) ≥ k` (the dark tail holds at least `k` pixels).
    pub t0: u8,
    /// Largest level `v` with `#(src ≥ v) ≥ k` (the bright tail holds at least `k` pixels).
    pub t1: u8,
}

impl PercentileLevels {
    /// `t0 ≥ t1`: the histogram is too narrow for two separate tails; binarisation then
    /// returns an empty mask (spec §2.2).
    pub fn is_degenerate(&self) -> bool {
        self.t0 >= self.t1
    }
}

/// The levels t0, t1 of spec §2.2 with `k = ⌈H·N⌉` in exact integer arithmetic.
///
/// For an empty histogram (`N = 0`, `k = 0`) this returns `t0 = 0`, `t1 = 255`.
pub fn percentile_levels(hist: &Histogram, tail: TailFraction) -> PercentileLevels {
    let h = hist.counts();
    let k = tail.tail_count(hist.total());
    let mut acc = 0u64;
    let mut t0 = 255usize;
    for (v, &c) in h.iter().enumerate() {
        acc += c;
        if acc >= k {
            t0 = v;
            break;
        }
    }
    let mut acc = 0u64;
    let mut t1 = 0usize;
    for (v, &c) in h.iter().enumerate().rev() {
        acc += c;
        if acc >= k {
            t1 = v;
            break;
        }
    }
    // Invariant: both are indices into a 256-bin histogram.
    PercentileLevels {
        t0: u8::try_from(t0).expect("level below 256"),
        t1: u8::try_from(t1).expect("level below 256"),
    }
}

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decimals_are_exact() {
        let h = TailFraction::from_decimal("0.10").unwrap();
        assert_eq!((h.numerator(), h.denominator()), (1, 10));
        assert_eq!(h.tail_count(30), 3);
        assert_eq!(h.tail_count(31), 4);
        assert_eq!(
            TailFraction::from_decimal("0.07").unwrap().tail_count(100),
            7
        );
        assert_eq!(TailFraction::from_f64(0.1).unwrap(), h);
        assert_eq!(
            TailFraction::from_decimal(".025").unwrap().denominator(),
            40
        );
        assert_eq!(
            "0.05".parse::<TailFraction>().unwrap(),
            TailFraction::DEFAULT
        );
    }

    #[test]
    fn out_of_range_fractions_are_errors() {
        for bad in ["0", "0.5", "0.75", "1", "-0.1", "abc", ".", "0.1.2", "1e-3"] {
            assert!(TailFraction::from_decimal(bad).is_err(), "{bad}");
        }
        assert!(matches!(
            TailFraction::from_ratio(1, 0),
            Err(SegmentError::ZeroDenominator { .. })
        ));
        assert!(TailFraction::from_ratio(1, 2).is_err());
        assert!(TailFraction::from_ratio(49, 100).is_ok());
        assert!(TailFraction::from_f64(f64::NAN).is_err());
        let e = TailFraction::from_decimal("0.6").unwrap_err();
        assert_eq!(
            e.to_string(),
            "tail fraction 0.6 must lie strictly between 0 and 0.5"
        );
    }

    #[test]
    fn serde_reads_numbers_and_strings() {
        let a: TailFraction = serde_json::from_str("0.05").unwrap();
        let b: TailFraction = serde_json::from_str("\"0.05\"").unwrap();
        assert_eq!(a, TailFraction::DEFAULT);
        assert_eq!(b, a);
        assert_eq!(serde_json::to_string(&a).unwrap(), "0.05");
        assert!(serde_json::from_str::<TailFraction>("0.7").is_err());
    }

    #[test]
    fn levels_of_a_small_histogram() {
        let mut c = [0u64; 256];
        c[10] = 5;
        c[50] = 10;
        c[90] = 5;
        let h = Histogram::from_counts(c);
        let l = percentile_levels(&h, TailFraction::from_ratio(1, 4).unwrap());
        assert_eq!(l, PercentileLevels { t0: 10, t1: 90 });
        let l = percentile_levels(&h, TailFraction::from_ratio(3, 10).unwrap());
        assert_eq!(l, PercentileLevels { t0: 50, t1: 50 });
        assert!(l.is_degenerate());
    }
}
