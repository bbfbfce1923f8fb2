use serde::{Deserialize, Serialize};

use crate::CoreError;

/// A point in continuous pixel coordinates (see the crate docs for the pixel-centre rule).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Point {
    /// Column coordinate, growing to the right.
    pub x: f64,
    /// Row coordinate, growing downwards.
    pub y: f64,
}

impl Point {
    /// A point at `(x, y)`.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance to `other`, in pixels.
    pub fn distance(&self, other: &Point) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// An axis-aligned box `[x, x + width) × [y, y + height)` in pixels.
///
/// Coordinates are finite and sizes non-negative by construction ([`BBox::new`]); the fields
/// are public for reading and pattern matching, so code that writes them directly must keep
/// that invariant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BBox {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width (≥ 0).
    pub width: f64,
    /// Height (≥ 0).
    pub height: f64,
}

impl BBox {
    /// A validated box.
    ///
    /// # Errors
    /// [`CoreError::InvalidBox`] when a value is not finite or a size is negative.
    pub fn new(x: f64, y: f64, width: f64, height: f64) -> Result<Self, CoreError> {
        let reason = if !(x.is_finite() && y.is_finite() && width.is_finite() && height.is_finite())
        {
            Some("values must be finite")
        } else if width < 0.0 || height < 0.0 {
            Some("width and height must be non-negative")
        } else {
            None
        };
        match reason {
            Some(reason) => Err(CoreError::InvalidBox {
                x,
                y,
                width,
                height,
                reason,
            }),
            None => Ok(Self {
                x,
                y,
                width,
                height,
            }),
        }
    }

    /// The tight box of the integer pixel range `x_min ..= x_max`, `y_min ..= y_max`.
    ///
    /// # Panics
    /// If `x_max < x_min` or `y_max < y_min`.
    pub fn from_pixel_range(x_min: usize, y_min: usize, x_max: usize, y_max: usize) -> Self {
        assert!(x_max >= x_min && y_max >= y_min, "empty pixel range");
        Self {
            x: x_min as f64,
            y: y_min as f64,
            width: (x_max - x_min + 1) as f64,
            height: (y_max - y_min + 1) as f64,
        }
    }

    /// Right edge `x + width` (exclusive).
    pub fn right(&self) -> f64 {
        self.x + self.width
    }

    /// Bottom edge `y + height` (exclusive).
    pub fn bottom(&self) -> f64 {
        self.y + self.height
    }

    /// Area `width · height`.
    pub fn area(&self) -> f64 {
        self.width * self.height
    }

    /// Centre `(x + width/2, y + height/2)` in continuous coordinates.
    ///
    /// For an integer box of pixels this is half a pixel right of and below the mean
    /// pixel-centre coordinate; the mean is `(x + (width - 1)/2, y + (height - 1)/2)`.
    pub fn centre(&self) -> Point {
        Point::new(self.x + self.width / 2.0, self.y + self.height / 2.0)
    }

    /// Area of the intersection with `other` (0 when disjoint).
    pub fn intersection_area(&self, other: &BBox) -> f64 {
        let w = self.right().min(other.right()) - self.x.max(other.x);
        let h = self.bottom().min(other.bottom()) - self.y.max(other.y);
        if w <= 0.0 || h <= 0.0 { 0.0 } else { w * h }
    }

    /// Intersection over union (paper eq. 11), in `[0, 1]`; 0 when the union is empty.
    ///
    /// Areas are computed from the edges (`(right − x)·(bottom − y)`), the same arithmetic as
    /// the intersection, so a box's IoU with itself is exactly 1 even for fractional boxes.
    pub fn iou(&self, other: &BBox) -> f64 {
        let inter = self.intersection_area(other);
        let edge_area = |b: &BBox| (b.right() - b.x) * (b.bottom() - b.y);
        let union = edge_area(self) + edge_area(other) - inter;
        if union <= 0.0 { 0.0 } else { inter / union }
    }

    /// The part of the box inside `[0, width) × [0, height)`, or `None` if nothing is left.
    pub fn clip(&self, width: f64, height: f64) -> Option<BBox> {
        let x0 = self.x.max(0.0);
        let y0 = self.y.max(0.0);
        let x1 = self.right().min(width);
        let y1 = self.bottom().min(height);
        (x1 > x0 && y1 > y0).then_some(BBox {
            x: x0,
            y: y0,
            width: x1 - x0,
            height: y1 - y0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_of_known_boxes() {
        let a = BBox::new(0.0, 0.0, 4.0, 4.0).unwrap();
        let b = BBox::new(2.0, 2.0, 4.0, 4.0).unwrap();
        assert_eq!(a.intersection_area(&b), 4.0);
        assert!((a.iou(&b) - 4.0 / 28.0).abs() < 1e-15);
        assert_eq!(a.iou(&a), 1.0);
        let far = BBox::new(10.0, 10.0, 1.0, 1.0).unwrap();
        assert_eq!(a.iou(&far), 0.0);
        // Touching edges share no area under the half-open rule.
        let touching = BBox::new(4.0, 0.0, 4.0, 4.0).unwrap();
        assert_eq!(a.iou(&touching), 0.0);
    }

    #[test]
    fn fractional_box_has_unit_self_iou() {
        let b = BBox::new(399.1, 182.7, 121.3, 229.9).unwrap();
        assert_eq!(b.iou(&b), 1.0);
    }

    #[test]
    fn degenerate_boxes_have_zero_iou() {
        let empty = BBox::new(1.0, 1.0, 0.0, 0.0).unwrap();
        assert_eq!(empty.iou(&empty), 0.0);
    }

    #[test]
    fn invalid_boxes_are_errors() {
        assert!(matches!(
            BBox::new(0.0, 0.0, -1.0, 1.0),
            Err(CoreError::InvalidBox { .. })
        ));
        assert!(BBox::new(f64::NAN, 0.0, 1.0, 1.0).is_err());
    }

    #[test]
    fn pixel_range_box() {
        let b = BBox::from_pixel_range(2, 3, 4, 3);
        assert_eq!(b, BBox::new(2.0, 3.0, 3.0, 1.0).unwrap());
        assert_eq!(b.area(), 3.0);
    }

    #[test]
    fn clip_to_frame() {
        let b = BBox::new(-2.0, 5.0, 4.0, 10.0).unwrap();
        assert_eq!(
            b.clip(10.0, 8.0),
            Some(BBox::new(0.0, 5.0, 2.0, 3.0).unwrap())
        );
        assert_eq!(b.clip(10.0, 5.0), None);
    }

    #[test]
    fn point_distance() {
        assert_eq!(Point::new(0.0, 0.0).distance(&Point::new(3.0, 4.0)), 5.0);
    }
}
