//! Test helpers for rocktrack (a dev-dependency only, never published): tiny images drawn as
//! ASCII pictures, and proptest strategies for small masks, planes, images, frames and boxes.
//!
//! Pictures are read row by row: each non-empty line (after trimming whitespace) is one row
//! `y`, each character one column `x`, so `mask[[y, x]]` is the character at line `y`, column
//! `x`. Malformed pictures panic with a message saying what is wrong: these are test inputs
//! written by hand, and a panic points at the test. Strategies keep every image between 1×1
//! and 32×32 pixels so property tests stay fast. This crate does no IO and computes nothing
//! about images beyond building them.
//!
//! # Example
//!
//! ```
//! use rocktrack_testkit::{mask_from_ascii, mask_to_ascii, plane_from_ascii};
//!
//! let mask = mask_from_ascii(
//!     "
//!     ..##.
//!     .##..
//!     ",
//! );
//! assert_eq!(mask.dim(), (2, 5));
//! assert!(mask[[0, 2]] && !mask[[1, 0]]);
//! assert_eq!(mask_to_ascii(mask.view()), "..##.\n.##..");
//!
//! let plane = plane_from_ascii("019\n550", 10.0);
//! assert_eq!(plane[[0, 2]], 90.0);
//! ```

use ndarray::{Array2, ArrayView2};
use proptest::prelude::*;
use rocktrack_core::{BBox, Mask, Plane, RgbFrame};

/// Largest side of any image a strategy of this crate generates.
pub const MAX_SIDE: usize = 32;

/// A mask from an ASCII picture: `#` is foreground, `.` background; lines are trimmed and
/// blank lines skipped.
///
/// # Panics
/// If the picture has no rows, rows of different lengths, or another character.
#[track_caller]
pub fn mask_from_ascii(picture: &str) -> Mask {
    grid_from_ascii(
        picture,
        |c| match c {
            '#' => Some(true),
            '.' => Some(false),
            _ => None,
        },
        "'#' (foreground) or '.' (background)",
    )
}

/// The ASCII picture of a mask: `#` foreground, `.` background, rows joined by `\n` (no
/// trailing newline). The inverse of [`mask_from_ascii`].
pub fn mask_to_ascii(mask: ArrayView2<'_, bool>) -> String {
    grid_to_ascii(mask, |&m| if m { '#' } else { '.' })
}

/// A plane from a picture of digits: `d` becomes `d · scale`; `.` is 0.
///
/// # Panics
/// As [`mask_from_ascii`], for characters other than `0-9` and `.`.
#[track_caller]
pub fn plane_from_ascii(picture: &str, scale: f32) -> Plane {
    grid_from_ascii(
        picture,
        |c| digit(c).map(|d| f32::from(d) * scale),
        "a digit 0-9 or '.'",
    )
}

/// An 8-bit image from a picture of digits: `d` becomes `d · scale`; `.` is 0.
///
/// # Panics
/// As [`mask_from_ascii`], for characters other than `0-9` and `.`, or if `9 · scale > 255`.
#[track_caller]
pub fn u8_from_ascii(picture: &str, scale: u8) -> Array2<u8> {
    assert!(
        u16::from(scale) * 9 <= 255,
        "scale {scale} overflows u8 for the digit 9"
    );
    grid_from_ascii(
        picture,
        |c| digit(c).map(|d| d * scale),
        "a digit 0-9 or '.'",
    )
}

/// A label image from a picture: `.` and `0` are 0, `1-9` are 1-9, `a-z` are 10-35.
///
/// # Panics
/// As [`mask_from_ascii`], for other characters.
#[track_caller]
pub fn labels_from_ascii(picture: &str) -> Array2<u32> {
    grid_from_ascii(picture, label_value, "'.', a digit or a lower-case letter")
}

/// The picture of a label image (the inverse of [`labels_from_ascii`], 0 drawn as `.`).
///
/// # Panics
/// If a label is above 35.
pub fn labels_to_ascii(labels: ArrayView2<'_, u32>) -> String {
    grid_to_ascii(labels, |&v| match v {
        0 => '.',
        // Invariant: 1..=35 are valid base-36 digits.
        1..=35 => char::from_digit(v, 36).expect("label <= 35"),
        _ => panic!("label {v} cannot be drawn (at most 35)"),
    })
}

/// Masks of 1×1 to `max_h`×`max_w` pixels (each capped at [`MAX_SIDE`]), pixels
/// independently foreground with probability 1/2.
pub fn arb_mask(max_h: usize, max_w: usize) -> impl Strategy<Value = Mask> {
    arb_grid(max_h, max_w, any::<bool>())
}

/// Planes of 1×1 to `max_h`×`max_w` pixels (capped at [`MAX_SIDE`]) with values uniform in
/// `[lo, hi)`.
///
/// # Panics
/// If `lo >= hi` or either is not finite.
pub fn arb_plane(max_h: usize, max_w: usize, lo: f32, hi: f32) -> impl Strategy<Value = Plane> {
    assert!(
        lo.is_finite() && hi.is_finite() && lo < hi,
        "need finite lo < hi, got {lo}..{hi}"
    );
    arb_grid(max_h, max_w, lo..hi)
}

/// 8-bit images of 1×1 to `max_h`×`max_w` pixels (capped at [`MAX_SIDE`]), any values.
pub fn arb_u8_image(max_h: usize, max_w: usize) -> impl Strategy<Value = Array2<u8>> {
    arb_grid(max_h, max_w, any::<u8>())
}

/// Colour frames of 1×1 to `max_h`×`max_w` pixels (capped at [`MAX_SIDE`]) whose values are
/// whole numbers in `[0, 255]`, as decoded from an 8-bit image.
pub fn arb_rgb_frame(max_h: usize, max_w: usize) -> impl Strategy<Value = RgbFrame> {
    dims(max_h, max_w).prop_flat_map(|(h, w)| {
        let plane = || {
            prop::collection::vec(any::<u8>(), h * w).prop_map(move |v| {
                // Invariant: the vector has exactly h·w elements.
                Array2::from_shape_vec((h, w), v.into_iter().map(f32::from).collect())
                    .expect("h*w values")
            })
        };
        (plane(), plane(), plane()).prop_map(|(r, g, b)| {
            // Invariant: the three planes share the shape (h, w).
            RgbFrame::new(r, g, b).expect("planes share one shape")
        })
    })
}

/// Integer-aligned boxes inside a `width`×`height` image (each at least 1×1): the boxes of
/// pixel blobs.
///
/// # Panics
/// If a dimension is 0.
pub fn arb_bbox(width: usize, height: usize) -> impl Strategy<Value = BBox> {
    assert!(width > 0 && height > 0, "image size must be positive");
    (0..width, 0..height).prop_flat_map(move |(x, y)| {
        (Just(x), Just(y), x..width, y..height)
            .prop_map(|(x0, y0, x1, y1)| BBox::from_pixel_range(x0, y0, x1, y1))
    })
}

/// Boxes with real-valued corners in `[0, width) × [0, height)` and sizes that keep them
/// inside, including zero-size boxes.
///
/// # Panics
/// If a dimension is not positive and finite.
pub fn arb_bbox_f64(width: f64, height: f64) -> impl Strategy<Value = BBox> {
    assert!(width > 0.0 && height > 0.0 && width.is_finite() && height.is_finite());
    (0.0..width, 0.0..height, 0.0..=1.0f64, 0.0..=1.0f64).prop_map(move |(x, y, fw, fh)| BBox {
        x,
        y,
        width: fw * (width - x),
        height: fh * (height - y),
    })
}

fn dims(max_h: usize, max_w: usize) -> impl Strategy<Value = (usize, usize)> {
    (1..=max_h.clamp(1, MAX_SIDE), 1..=max_w.clamp(1, MAX_SIDE))
}

fn arb_grid<T, S>(max_h: usize, max_w: usize, element: S) -> impl Strategy<Value = Array2<T>>
where
    T: std::fmt::Debug,
    S: Strategy<Value = T> + Clone,
{
    dims(max_h, max_w).prop_flat_map(move |(h, w)| {
        prop::collection::vec(element.clone(), h * w).prop_map(move |v| {
            // Invariant: the vector has exactly h·w elements.
            Array2::from_shape_vec((h, w), v).expect("h*w values")
        })
    })
}

fn digit(c: char) -> Option<u8> {
    match c {
        '.' => Some(0),
        // Invariant: an ASCII digit's value is below 10.
        '0'..='9' => Some(c.to_digit(10).expect("ascii digit") as u8),
        _ => None,
    }
}

fn label_value(c: char) -> Option<u32> {
    match c {
        '.' => Some(0),
        '0'..='9' | 'a'..='z' => c.to_digit(36),
        _ => None,
    }
}

#[track_caller]
fn grid_from_ascii<T>(picture: &str, cell: impl Fn(char) -> Option<T>, allowed: &str) -> Array2<T> {
    let rows: Vec<&str> = picture
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    assert!(!rows.is_empty(), "ASCII picture has no rows");
    let width = rows[0].chars().count();
    let mut values = Vec::with_capacity(rows.len() * width);
    for (y, row) in rows.iter().enumerate() {
        let n = row.chars().count();
        assert!(
            n == width,
            "ASCII picture row {y} ({row:?}) has {n} columns but row 0 has {width}"
        );
        for (x, c) in row.chars().enumerate() {
            match cell(c) {
                Some(v) => values.push(v),
                None => panic!("ASCII picture row {y} column {x}: {c:?} is not {allowed}"),
            }
        }
    }
    // Invariant: every row contributed exactly `width` values.
    Array2::from_shape_vec((rows.len(), width), values).expect("rows of equal width")
}

fn grid_to_ascii<T>(grid: ArrayView2<'_, T>, draw: impl Fn(&T) -> char) -> String {
    grid.rows()
        .into_iter()
        .map(|row| row.iter().map(&draw).collect::<String>())
        .collect::<Vec<_>>()
        .join("\n")
}

/// 64-bit FNV-1a over bytes, for bit-exact fingerprints of outputs (the `digest` examples
/// hash every output bit before and after an optimisation).
///
/// ```
/// let mut h = rocktrack_testkit::Fnv64::new();
/// h.bytes(b"a");
/// assert_eq!(h.finish(), 0xaf63_dc4c_8601_ec8c);
/// ```
#[derive(Debug, Clone)]
pub struct Fnv64(u64);

impl Fnv64 {
    /// The FNV offset basis.
    pub fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    /// Adds `b`.
    pub fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// Adds the bits of each `f32` (little-endian).
    pub fn f32s<'a>(&mut self, v: impl IntoIterator<Item = &'a f32>) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }

    /// Adds the bits of `v` (little-endian).
    pub fn f64(&mut self, v: f64) {
        self.bytes(&v.to_bits().to_le_bytes());
    }

    /// Adds a plane: its shape, then every sample's bits in row-major order.
    pub fn plane(&mut self, p: &Plane) {
        let (h, w) = p.dim();
        self.bytes(&(h as u64).to_le_bytes());
        self.bytes(&(w as u64).to_le_bytes());
        self.f32s(p.iter());
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv64 {
    fn default() -> Self {
        Self::new()
    }
}

/// A deterministic rocky-looking grey plane of `h × w` for benchmarks, values in `[0, 255]`:
/// smooth value noise (bilinear on a 32-px grid) plus 40 shaded discs, half dark and half
/// bright, of radius 4–22 px; deterministic (xorshift with a fixed seed).
pub fn rocky_plane(h: usize, w: usize) -> Plane {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut rnd = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let gw = w / 32 + 2;
    let grid: Vec<f64> = (0..(h / 32 + 2) * gw).map(|_| rnd()).collect();
    let discs: Vec<(f64, f64, f64, f64)> = (0..40)
        .map(|i| {
            let v = if i % 2 == 0 { -70.0 } else { 70.0 };
            (rnd() * w as f64, rnd() * h as f64, 4.0 + rnd() * 18.0, v)
        })
        .collect();
    Array2::from_shape_fn((h, w), |(y, x)| {
        let (fx, fy) = (x as f64 / 32.0, y as f64 / 32.0);
        let (ix, iy) = (fx as usize, fy as usize);
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let g = |a: usize, b: usize| grid[b * gw + a];
        let n = g(ix, iy) * (1.0 - tx) * (1.0 - ty)
            + g(ix + 1, iy) * tx * (1.0 - ty)
            + g(ix, iy + 1) * (1.0 - tx) * ty
            + g(ix + 1, iy + 1) * tx * ty;
        let mut v = 100.0 + 40.0 * n;
        for &(cx, cy, r, dv) in &discs {
            let d2 = (x as f64 - cx).powi(2) + (y as f64 - cy).powi(2);
            if d2 < r * r {
                // Shading across the disc keeps the tails from being single levels.
                v += dv * (1.0 - 0.3 * d2 / (r * r));
            }
        }
        v.clamp(0.0, 255.0) as f32
    })
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rocky_plane_is_deterministic_and_has_both_tails() {
        let a = rocky_plane(48, 64);
        assert_eq!(a, rocky_plane(48, 64));
        assert!(a.iter().all(|v| (0.0..=255.0).contains(v)));
        let (lo, hi) = a
            .iter()
            .fold((f32::MAX, f32::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        assert!(lo < 90.0 && hi > 150.0, "range {lo}..{hi}");
    }

    #[test]
    fn mask_pictures_are_y_then_x() {
        let m = mask_from_ascii("#..\n.#.\n   ..#  \n\n");
        assert_eq!(m.dim(), (3, 3));
        let on: Vec<(usize, usize)> = m
            .indexed_iter()
            .filter(|(_, v)| **v)
            .map(|(i, _)| i)
            .collect();
        assert_eq!(on, [(0, 0), (1, 1), (2, 2)]);
        let wide = mask_from_ascii("##..#");
        assert_eq!(
            (wide.dim(), wide[[0, 4]], wide[[0, 3]]),
            ((1, 5), true, false)
        );
    }

    #[test]
    fn ragged_rows_panic_with_a_clear_message() {
        let err = std::panic::catch_unwind(|| mask_from_ascii("..#\n.#")).unwrap_err();
        let msg = err.downcast_ref::<String>().unwrap();
        assert!(
            msg.contains("row 1") && msg.contains("2 columns") && msg.contains("has 3"),
            "{msg}"
        );
        let err = std::panic::catch_unwind(|| mask_from_ascii("..x")).unwrap_err();
        let msg = err.downcast_ref::<String>().unwrap();
        assert!(msg.contains("column 2") && msg.contains("'x'"), "{msg}");
        assert!(std::panic::catch_unwind(|| mask_from_ascii("  \n ")).is_err());
    }

    #[test]
    fn digit_pictures() {
        let p = plane_from_ascii("0.9\n123", 2.5);
        assert_eq!(p.as_slice().unwrap(), &[0.0, 0.0, 22.5, 2.5, 5.0, 7.5]);
        let u = u8_from_ascii("09\n.1", 28);
        assert_eq!(u.as_slice().unwrap(), &[0, 252, 0, 28]);
        assert!(std::panic::catch_unwind(|| u8_from_ascii("1", 29)).is_err());
        assert!(std::panic::catch_unwind(|| plane_from_ascii("#", 1.0)).is_err());
    }

    #[test]
    fn label_pictures_round_trip() {
        let text = "..11.\n.a.2z";
        let l = labels_from_ascii(text);
        assert_eq!(l[[1, 1]], 10);
        assert_eq!(l[[1, 4]], 35);
        assert_eq!(labels_to_ascii(l.view()), text);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]

        #[test]
        fn mask_ascii_round_trips(m in arb_mask(40, 7)) {
            prop_assert!(m.nrows() >= 1 && m.nrows() <= MAX_SIDE && m.ncols() >= 1 && m.ncols() <= 7);
            prop_assert_eq!(mask_from_ascii(&mask_to_ascii(m.view())), m);
        }

        #[test]
        fn planes_respect_bounds(p in arb_plane(5, 6, -3.0, 4.0)) {
            prop_assert!(p.nrows() <= 5 && p.ncols() <= 6 && !p.is_empty());
            prop_assert!(p.iter().all(|&v| (-3.0..4.0).contains(&v)));
        }

        #[test]
        fn images_and_frames_stay_small(u in arb_u8_image(100, 100), f in arb_rgb_frame(3, 4)) {
            prop_assert!(u.nrows() <= MAX_SIDE && u.ncols() <= MAX_SIDE && !u.is_empty());
            let (h, w) = f.dim();
            prop_assert!((1..=3).contains(&h) && (1..=4).contains(&w));
            prop_assert!(f.r().iter().chain(f.b().iter()).all(|&v| v.fract() == 0.0 && (0.0..=255.0).contains(&v)));
        }

        #[test]
        fn boxes_lie_inside_the_image(b in arb_bbox(7, 5), c in arb_bbox_f64(10.0, 3.0)) {
            prop_assert!(b.width >= 1.0 && b.height >= 1.0 && b.right() <= 7.0 && b.bottom() <= 5.0);
            prop_assert!(b.x.fract() == 0.0 && b.y.fract() == 0.0);
            prop_assert!(c.width >= 0.0 && c.right() <= 10.0 + 1e-12 && c.bottom() <= 3.0 + 1e-12);
        }
    }
}
