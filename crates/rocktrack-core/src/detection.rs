use serde::{Deserialize, Serialize};

use crate::{BBox, CoreError, Point};

/// A persistent object identity, assigned by a tracker or read from ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(transparent)]
pub struct TrackId(pub u64);

/// A 1-based frame number, as in MOTChallenge files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(try_from = "u32", into = "u32")]
pub struct FrameNumber(u32);

impl FrameNumber {
    /// The first frame.
    pub const FIRST: FrameNumber = FrameNumber(1);

    /// A frame number.
    ///
    /// # Errors
    /// [`CoreError::ZeroFrameNumber`] for 0.
    pub fn new(n: u32) -> Result<Self, CoreError> {
        if n == 0 {
            Err(CoreError::ZeroFrameNumber(n))
        } else {
            Ok(Self(n))
        }
    }

    /// The frame number of the 0-based position `idx` in a sequence.
    ///
    /// # Panics
    /// If `idx + 1` does not fit in `u32`.
    pub fn from_index(idx: usize) -> Self {
        let n = u32::try_from(idx + 1).expect("frame index fits in u32");
        Self(n)
    }

    /// The number, ≥ 1.
    pub fn get(self) -> u32 {
        self.0
    }

    /// The 0-based position in a sequence, `get() - 1`.
    pub fn index(self) -> usize {
        (self.0 - 1) as usize
    }
}

impl TryFrom<u32> for FrameNumber {
    type Error = CoreError;

    fn try_from(n: u32) -> Result<Self, CoreError> {
        Self::new(n)
    }
}

impl From<FrameNumber> for u32 {
    fn from(f: FrameNumber) -> u32 {
        f.0
    }
}

/// Hu's seven moment invariants of a detection's outer contour (Hu 1962), in OpenCV order
/// `h1 ..= h7`, computed from normalised central moments.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ShapeDescriptor {
    /// `h1 ..= h7`.
    pub hu: [f64; 7],
}

/// One detected object in one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// Tight box of the object's pixels.
    pub bbox: BBox,
    /// Centroid: mean pixel-centre coordinate of the object's pixels.
    pub centroid: Point,
    /// Area in pixels (zeroth raster moment).
    pub area: f64,
    /// Track identity, set by a tracker.
    pub track_id: Option<TrackId>,
    /// Shape descriptor, set by the shape pipeline.
    pub shape: Option<ShapeDescriptor>,
    /// Detector confidence in `[0, 1]`; 1 when the detector has no notion of it.
    pub confidence: f64,
}

impl Detection {
    /// A detection with no track id, no shape and confidence 1.
    pub fn new(bbox: BBox, centroid: Point, area: f64) -> Self {
        Self {
            bbox,
            centroid,
            area,
            track_id: None,
            shape: None,
            confidence: 1.0,
        }
    }
}

/// A box with an identity: a ground-truth annotation or a tracker output row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LabelledBox {
    /// Object identity (unique within a frame).
    pub id: TrackId,
    /// The box.
    pub bbox: BBox,
    /// Confidence or score; 1 for ground truth.
    pub confidence: f64,
}

/// All labelled boxes of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameLabels {
    /// The frame.
    pub frame: FrameNumber,
    /// Its boxes, in file order.
    pub boxes: Vec<LabelledBox>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_numbers_start_at_one() {
        assert_eq!(FrameNumber::new(0), Err(CoreError::ZeroFrameNumber(0)));
        let f = FrameNumber::from_index(0);
        assert_eq!((f.get(), f.index()), (1, 0));
        let parsed: Result<FrameNumber, _> = serde_json::from_str("0");
        assert!(parsed.is_err());
        let ok: FrameNumber = serde_json::from_str("7").unwrap();
        assert_eq!(ok.get(), 7);
    }
}
