//! Binarisation: apply levels to an 8-bit image (spec §1.7 step 3 for Otsu, spec §2.2 and the
//! repaired paper eq. 7 for the percentile levels).

use ndarray::{ArrayView2, Zip};
use serde::{Deserialize, Serialize};

use crate::{Histogram, Mask, PercentileLevels, SegmentError, TailFraction, percentile_levels};

/// Which pixels the two levels select as foreground (spec §2.2).
///
/// Serialised tagged by `mode`: `{"mode": "both_tails"}`, `{"mode": "mean_std", "k": 1.645}`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case", deny_unknown_fields)]
pub enum ThresholdMode {
    /// `src ≤ t0 or src ≥ t1` (spec DEFAULT, repair (a) of eq. 7): dark and bright tails.
    #[default]
    BothTails,
    /// `t0 ≤ src ≤ t1` (repair (b) of eq. 7): the middle band.
    MiddleBand,
    /// `src ≤ t0`: the dark tail only.
    DarkTail,
    /// `src ≥ t1`: the bright tail only.
    BrightTail,
    /// Both tails with t0,1 = μ ∓ kσ of the image instead of percentiles (spec §2.2 option).
    MeanStd {
        /// The factor k (> 0); 1.645 matches H = 5 % for a Gaussian background.
        k: f64,
    },
}

impl ThresholdMode {
    /// The factor of [`ThresholdMode::MeanStd`] recommended by the spec, Φ⁻¹(0.95).
    pub const DEFAULT_MEAN_STD_K: f64 = 1.645;

    /// Checks the mode's parameters.
    ///
    /// # Errors
    /// [`SegmentError::InvalidMeanStdFactor`] unless `k` is finite and positive.
    pub fn validate(&self) -> Result<(), SegmentError> {
        match *self {
            ThresholdMode::MeanStd { k } if !(k.is_finite() && k > 0.0) => {
                Err(SegmentError::InvalidMeanStdFactor { k })
            }
            _ => Ok(()),
        }
    }
}

/// The integer decision values applied by [`binarize`]: dark tail `src ≤ t0`, bright tail
/// `src ≥ t1`.
///
/// `t0` ranges over `-1 ..= 255` (−1: no pixel is dark) and `t1` over `0 ..= 256` (256: no
/// pixel is bright), so the real-valued μ ∓ kσ levels are represented exactly on 8-bit data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Thresholds {
    /// Dark-tail level: `src ≤ t0` is dark.
    pub t0: i16,
    /// Bright-tail level: `src ≥ t1` is bright.
    pub t1: i16,
}

impl Thresholds {
    /// `t0 ≥ t1`: no separate tails; [`binarize`] returns an empty mask (spec §2.2).
    pub fn is_degenerate(&self) -> bool {
        self.t0 >= self.t1
    }

    /// The levels μ − kσ and μ + kσ of a histogram as integer levels: `t0 = ⌊μ − kσ⌋`,
    /// `t1 = ⌈μ + kσ⌉`, clamped to `-1 ..= 255` and `0 ..= 256`.
    pub fn from_mean_std(hist: &Histogram, k: f64) -> Self {
        let (mu, sigma) = (hist.mean(), hist.std_dev());
        let lo = (mu - k * sigma).floor().clamp(-1.0, 255.0);
        let hi = (mu + k * sigma).ceil().clamp(0.0, 256.0);
        // Both values are clamped integers well inside i16.
        Self {
            t0: lo as i16,
            t1: hi as i16,
        }
    }
}

impl From<PercentileLevels> for Thresholds {
    fn from(l: PercentileLevels) -> Self {
        Self {
            t0: i16::from(l.t0),
            t1: i16::from(l.t1),
        }
    }
}

/// The thresholds a mode applies: percentile levels with tail fraction `tail` for every mode
/// except [`ThresholdMode::MeanStd`], which uses [`Thresholds::from_mean_std`].
pub fn thresholds_for(hist: &Histogram, tail: TailFraction, mode: ThresholdMode) -> Thresholds {
    match mode {
        ThresholdMode::MeanStd { k } => Thresholds::from_mean_std(hist, k),
        _ => percentile_levels(hist, tail).into(),
    }
}

/// Foreground mask of `img` under `thresholds` and `mode` (spec §2.2).
///
/// Degenerate thresholds (`t0 ≥ t1`) give an empty mask in every mode. [`ThresholdMode::MeanStd`]
/// selects both tails (the levels themselves come from [`thresholds_for`]).
pub fn binarize(
    img: ArrayView2<'_, u8>,
    thresholds: impl Into<Thresholds>,
    mode: ThresholdMode,
) -> Mask {
    let t = thresholds.into();
    if t.is_degenerate() {
        return Mask::from_elem(img.dim(), false);
    }
    // Plain comparisons (rather than a lookup table) let the per-pixel loop vectorise.
    let (t0, t1) = (t.t0, t.t1);
    let mut out = Mask::from_elem(img.dim(), false);
    let zip = Zip::from(&mut out).and(&img);
    match mode {
        ThresholdMode::BothTails | ThresholdMode::MeanStd { .. } => zip.for_each(|o, &v| {
            let v = i16::from(v);
            *o = (v <= t0) | (v >= t1);
        }),
        ThresholdMode::MiddleBand => zip.for_each(|o, &v| {
            let v = i16::from(v);
            *o = (v >= t0) & (v <= t1);
        }),
        ThresholdMode::DarkTail => zip.for_each(|o, &v| *o = i16::from(v) <= t0),
        ThresholdMode::BrightTail => zip.for_each(|o, &v| *o = i16::from(v) >= t1),
    }
    out
}

/// Foreground `src > level` (OpenCV `THRESH_BINARY`, the Otsu rule of spec §1.7 step 3).
///
/// No guard is applied: a constant image of value `v > level` is all foreground, as in
/// OpenCV. See [`crate::otsu_mask`] for the guarded form.
pub fn binarize_above(img: ArrayView2<'_, u8>, level: u8) -> Mask {
    let mut out = Mask::from_elem(img.dim(), false);
    Zip::from(&mut out)
        .and(&img)
        .for_each(|o, &v| *o = v > level);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn modes_select_their_pixels() {
        let img = array![[0u8, 10, 20, 30, 40]];
        let t = Thresholds { t0: 10, t1: 30 };
        let pick = |m| binarize(img.view(), t, m).row(0).to_vec();
        let (f, o) = (false, true);
        assert_eq!(pick(ThresholdMode::BothTails), [o, o, f, o, o]);
        assert_eq!(pick(ThresholdMode::MiddleBand), [f, o, o, o, f]);
        assert_eq!(pick(ThresholdMode::DarkTail), [o, o, f, f, f]);
        assert_eq!(pick(ThresholdMode::BrightTail), [f, f, f, o, o]);
    }

    #[test]
    fn degenerate_levels_give_empty_masks() {
        let img = array![[5u8, 5], [5, 5]];
        let l = PercentileLevels { t0: 5, t1: 5 };
        for m in [
            ThresholdMode::BothTails,
            ThresholdMode::DarkTail,
            ThresholdMode::MiddleBand,
        ] {
            assert!(binarize(img.view(), l, m).iter().all(|&b| !b));
        }
    }

    #[test]
    fn mean_std_levels() {
        let mut c = [0u64; 256];
        c[10] = 2;
        c[20] = 2;
        let h = Histogram::from_counts(c);
        // μ = 15, σ = 5.
        assert_eq!(
            Thresholds::from_mean_std(&h, 1.0),
            Thresholds { t0: 10, t1: 20 }
        );
        assert_eq!(
            Thresholds::from_mean_std(&h, 0.9),
            Thresholds { t0: 10, t1: 20 }
        );
        assert_eq!(
            Thresholds::from_mean_std(&h, 1.1),
            Thresholds { t0: 9, t1: 21 }
        );
        assert_eq!(
            Thresholds::from_mean_std(&h, 100.0),
            Thresholds { t0: -1, t1: 256 }
        );
        let img = array![[10u8, 20, 15]];
        let t = thresholds_for(&h, TailFraction::DEFAULT, ThresholdMode::MeanStd { k: 1.1 });
        assert!(
            binarize(img.view(), t, ThresholdMode::MeanStd { k: 1.1 })
                .iter()
                .all(|&b| !b)
        );
    }

    #[test]
    fn modes_serialise_tagged() {
        let m: ThresholdMode = serde_json::from_str(r#"{"mode":"mean_std","k":2.0}"#).unwrap();
        assert_eq!(m, ThresholdMode::MeanStd { k: 2.0 });
        assert_eq!(
            serde_json::to_string(&ThresholdMode::BothTails).unwrap(),
            r#"{"mode":"both_tails"}"#
        );
        assert!(ThresholdMode::MeanStd { k: -1.0 }.validate().is_err());
        assert!(ThresholdMode::default().validate().is_ok());
    }
}
