use ndarray::{Array2, ArrayView2};

use crate::CoreError;

/// A single-channel image, indexed `[y, x]`, shape `(height, width)`, values in `[0, 255]`
/// for intensities (see the crate docs).
pub type Plane = Array2<f32>;

/// Row `y` of `p` as a slice: borrowed when the row is contiguous (any standard-layout
/// array), else copied into `scratch`. For row loops that take views of any layout.
///
/// ```
/// let p = ndarray::arr2(&[[1.0f32, 2.0], [3.0, 4.0]]);
/// let mut scratch = Vec::new();
/// assert_eq!(rocktrack_core::row_slice(p.view(), 1, &mut scratch), &[3.0, 4.0]);
/// let t = p.t(); // columns as rows: not contiguous, copied
/// assert_eq!(rocktrack_core::row_slice(t, 0, &mut scratch), &[1.0, 3.0]);
/// ```
///
/// # Panics
/// If `y` is not a row of `p`.
#[inline(always)]
pub fn row_slice<'a, T: Copy>(p: ArrayView2<'a, T>, y: usize, scratch: &'a mut Vec<T>) -> &'a [T] {
    let row = p.index_axis_move(ndarray::Axis(0), y);
    match row.to_slice() {
        Some(s) => s,
        None => {
            scratch.clear();
            scratch.extend(row.iter().copied());
            scratch
        }
    }
}

/// A binary image, indexed `[y, x]`, shape `(height, width)`; `true` is foreground.
pub type Mask = Array2<bool>;

/// A planar RGB frame: three planes of the same shape, values in `[0, 255]`.
///
/// The planes are private so the shape invariant holds by construction.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbFrame {
    r: Plane,
    g: Plane,
    b: Plane,
}

impl RgbFrame {
    /// Builds a frame from its red, green and blue planes.
    ///
    /// # Errors
    /// [`CoreError::PlaneShapeMismatch`] when the three planes do not share one shape.
    pub fn new(r: Plane, g: Plane, b: Plane) -> Result<Self, CoreError> {
        if r.dim() != g.dim() || r.dim() != b.dim() {
            return Err(CoreError::PlaneShapeMismatch {
                r: r.dim(),
                g: g.dim(),
                b: b.dim(),
            });
        }
        Ok(Self { r, g, b })
    }

    /// A frame whose three channels all equal `grey`.
    pub fn from_grey(grey: &Plane) -> Self {
        Self {
            r: grey.clone(),
            g: grey.clone(),
            b: grey.clone(),
        }
    }

    /// `(height, width)` in pixels.
    pub fn dim(&self) -> (usize, usize) {
        self.r.dim()
    }

    /// Red plane.
    pub fn r(&self) -> ArrayView2<'_, f32> {
        self.r.view()
    }

    /// Green plane.
    pub fn g(&self) -> ArrayView2<'_, f32> {
        self.g.view()
    }

    /// Blue plane.
    pub fn b(&self) -> ArrayView2<'_, f32> {
        self.b.view()
    }

    /// The three planes, consuming the frame.
    pub fn into_planes(self) -> (Plane, Plane, Plane) {
        (self.r, self.g, self.b)
    }
}

/// A decoded camera frame: grey or colour. Alpha channels are dropped on decoding.
#[derive(Debug, Clone, PartialEq)]
pub enum Frame {
    /// One intensity plane.
    Grey(Plane),
    /// Three colour planes.
    Rgb(RgbFrame),
}

impl Frame {
    /// `(height, width)` in pixels.
    pub fn dim(&self) -> (usize, usize) {
        match self {
            Frame::Grey(p) => p.dim(),
            Frame::Rgb(f) => f.dim(),
        }
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.dim().1
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.dim().0
    }

    /// `true` for a colour frame.
    pub fn is_rgb(&self) -> bool {
        matches!(self, Frame::Rgb(_))
    }

    /// The frame as colour planes (a grey frame repeated in all three), for drawing.
    pub fn to_rgb(&self) -> RgbFrame {
        match self {
            Frame::Rgb(f) => f.clone(),
            Frame::Grey(p) => RgbFrame::from_grey(p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rgb_frame_rejects_mismatched_planes() {
        let err = RgbFrame::new(
            Plane::zeros((2, 3)),
            Plane::zeros((2, 3)),
            Plane::zeros((3, 2)),
        )
        .unwrap_err();
        assert_eq!(
            err,
            CoreError::PlaneShapeMismatch {
                r: (2, 3),
                g: (2, 3),
                b: (3, 2)
            }
        );
        assert!(err.to_string().contains("(3, 2)"));
    }

    #[test]
    fn frame_dims() {
        let f = Frame::Rgb(RgbFrame::from_grey(&Plane::zeros((4, 7))));
        assert_eq!((f.height(), f.width()), (4, 7));
        assert!(f.is_rgb());
        assert!(!Frame::Grey(Plane::zeros((1, 1))).is_rgb());
        let grey = Frame::Grey(Plane::from_elem((2, 2), 7.0));
        assert_eq!(grey.to_rgb().b()[[1, 1]], 7.0);
    }
}
