//! Integer pixel coordinates of contour points.

use serde::{Deserialize, Serialize};

/// An integer pixel centre: column `x`, row `y` (origin at the centre of the top-left pixel,
/// `y` downwards), as OpenCV's `cv::Point`. Contours are sequences of these.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Default, Serialize, Deserialize,
)]
pub struct PixelPoint {
    /// Column.
    pub x: i32,
    /// Row.
    pub y: i32,
}

impl PixelPoint {
    /// The point `(x, y)`.
    pub const fn new(x: i32, y: i32) -> Self {
        Self { x, y }
    }
}
