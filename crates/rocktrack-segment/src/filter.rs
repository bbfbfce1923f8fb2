//! Blob area filter and keep-the-N-largest (spec §2.3).

use serde::{Deserialize, Serialize};

use crate::{Blob, SegmentError};

/// The smallest blob area kept, `A_min` of spec §2.3.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum MinArea {
    /// An absolute number of pixels, whatever the frame size.
    Pixels(usize),
    /// A fraction of the frame area, in `[0, 1]`: `A_min = ⌈fraction · width · height⌉`.
    FractionOfFrame(f64),
    /// `pixels` at a `reference_width × reference_height` frame, scaled with the frame area in
    /// exact integer arithmetic: `A_min = ⌈pixels · W · H / (W_ref · H_ref)⌉`.
    Scaled {
        /// Pixels at the reference size.
        pixels: u64,
        /// Reference frame width.
        reference_width: u64,
        /// Reference frame height.
        reference_height: u64,
    },
}

impl MinArea {
    /// The spec DEFAULT: 100 px at 640×480, scaled with the frame area.
    pub const DEFAULT: MinArea = MinArea::Scaled {
        pixels: 100,
        reference_width: 640,
        reference_height: 480,
    };

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`SegmentError::InvalidAreaFraction`] for a fraction outside `[0, 1]`,
    /// [`SegmentError::EmptyReferenceFrame`] for a zero reference size.
    pub fn validate(&self) -> Result<(), SegmentError> {
        match *self {
            MinArea::FractionOfFrame(f) if !(f.is_finite() && (0.0..=1.0).contains(&f)) => {
                Err(SegmentError::InvalidAreaFraction { fraction: f })
            }
            MinArea::Scaled {
                reference_width,
                reference_height,
                ..
            } if reference_width == 0 || reference_height == 0 => {
                Err(SegmentError::EmptyReferenceFrame {
                    width: reference_width,
                    height: reference_height,
                })
            }
            _ => Ok(()),
        }
    }

    /// `A_min` in pixels for a `width × height` frame (an invalid value resolves to 0 for a
    /// degenerate reference and saturates for a fraction; validate first).
    pub fn pixels_for(&self, width: usize, height: usize) -> usize {
        let n = width as u128 * height as u128;
        match *self {
            MinArea::Pixels(p) => p,
            MinArea::FractionOfFrame(f) => (f * n as f64).ceil() as usize,
            MinArea::Scaled {
                pixels,
                reference_width,
                reference_height,
            } => {
                let d = u128::from(reference_width) * u128::from(reference_height);
                if d == 0 {
                    0
                } else {
                    usize::try_from((u128::from(pixels) * n).div_ceil(d)).unwrap_or(usize::MAX)
                }
            }
        }
    }
}

impl Default for MinArea {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Keeps the blobs with `area ≥ min_area_px`, then, if `max_blobs` is set, only the
/// `max_blobs` largest of those (equal areas: the earlier blob in canonical order wins).
/// The result stays in canonical order and keeps the original labels.
pub fn filter_blobs(blobs: &[Blob], min_area_px: usize, max_blobs: Option<usize>) -> Vec<Blob> {
    let mut kept: Vec<&Blob> = blobs.iter().filter(|b| b.area >= min_area_px).collect();
    if let Some(n) = max_blobs
        && kept.len() > n
    {
        // A stable sort by decreasing area keeps canonical order among equal areas.
        kept.sort_by_key(|b| std::cmp::Reverse(b.area));
        kept.truncate(n);
        kept.sort_by_key(|b| b.label);
    }
    kept.into_iter().cloned().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Connectivity, connected_components};
    use ndarray::array;

    #[test]
    fn default_min_area_scales_exactly() {
        assert_eq!(MinArea::DEFAULT.pixels_for(640, 480), 100);
        assert_eq!(MinArea::DEFAULT.pixels_for(320, 240), 25);
        assert_eq!(MinArea::DEFAULT.pixels_for(321, 240), 26);
        assert_eq!(MinArea::FractionOfFrame(0.5).pixels_for(3, 3), 5);
        assert_eq!(MinArea::Pixels(7).pixels_for(1, 1), 7);
        assert!(MinArea::FractionOfFrame(1.5).validate().is_err());
        assert!(
            MinArea::Scaled {
                pixels: 1,
                reference_width: 0,
                reference_height: 4
            }
            .validate()
            .is_err()
        );
        let m: MinArea = serde_json::from_str(r#"{"pixels":12}"#).unwrap();
        assert_eq!(m, MinArea::Pixels(12));
    }

    #[test]
    fn keeps_largest_with_canonical_ties() {
        // Areas in canonical order: 2, 1, 2, 3.
        let m = array![
            [true, true, false, true, false, true, true],
            [false, false, false, false, false, false, false],
            [true, true, true, false, false, false, false],
        ];
        let blobs = connected_components(m.view(), Connectivity::Eight).blobs;
        let areas = |v: &[Blob]| v.iter().map(|b| (b.label, b.area)).collect::<Vec<_>>();
        assert_eq!(areas(&blobs), [(1, 2), (2, 1), (3, 2), (4, 3)]);
        assert_eq!(
            areas(&filter_blobs(&blobs, 2, None)),
            [(1, 2), (3, 2), (4, 3)]
        );
        assert_eq!(areas(&filter_blobs(&blobs, 0, Some(2))), [(1, 2), (4, 3)]);
        assert_eq!(areas(&filter_blobs(&blobs, 0, Some(0))), []);
        assert_eq!(filter_blobs(&blobs, 0, Some(9)).len(), 4);
    }
}
