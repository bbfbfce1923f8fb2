//! Figures for rocktrack, drawn in memory: an 8-bit RGB [`Canvas`], heat-map colouring
//! ([`heat_colour`], [`Canvas::from_plane_heat`]), box and track-id overlays in colours that are
//! stable per id ([`id_colour`], [`Canvas::draw_labelled_box`]), text in DejaVu Sans
//! ([`Canvas::draw_text`]), contact sheets ([`tile`]), line plots ([`line_plot`]), and figure
//! parts: maps upsampled to the frame with a colour bar ([`map_figure`]), mask outlines
//! ([`Canvas::outline_mask`]) and histograms with marked levels ([`histogram_figure`]).
//!
//! It deliberately does not encode files: convert with [`Canvas::to_rgb_frame`] and write with
//! `rocktrack-io`. Drawing clips at the canvas edges and never panics on out-of-range
//! coordinates.
//!
//! # Example
//!
//! ```
//! use rocktrack_core::{BBox, TrackId};
//! use rocktrack_viz::{Canvas, Rgb, id_colour};
//!
//! let mut canvas = Canvas::new(120, 80, Rgb(20, 20, 20));
//! let bbox = BBox::new(10.0, 10.0, 40.0, 30.0).unwrap();
//! canvas.draw_labelled_box(&bbox, &format!("{}", 7), id_colour(TrackId(7)));
//! assert_eq!(canvas.get(10, 39), id_colour(TrackId(7)));
//! let frame = canvas.to_rgb_frame();
//! assert_eq!(frame.dim(), (80, 120));
//! ```

mod figure;
mod plot;

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use rocktrack_core::ndarray::{Array2, ArrayView2};
use rocktrack_core::{BBox, Plane, RgbFrame, TrackId};

pub use figure::{
    COLOUR_BAR_WIDTH, Colouring, Mark, histogram_figure, map_figure, upsample_bilinear, value_range,
};
pub use plot::{PlotError, Series, line_plot};

/// An 8-bit RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

/// An 8-bit interleaved RGB image, `width × height`, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    width: usize,
    height: usize,
    data: Vec<u8>,
}

impl Canvas {
    /// A canvas filled with `fill`.
    pub fn new(width: usize, height: usize, fill: Rgb) -> Self {
        let mut data = Vec::with_capacity(width * height * 3);
        for _ in 0..width * height {
            data.extend_from_slice(&[fill.0, fill.1, fill.2]);
        }
        Self {
            width,
            height,
            data,
        }
    }

    /// Wraps interleaved RGB bytes.
    ///
    /// # Panics
    /// If `data.len() != width * height * 3`.
    pub fn from_raw(width: usize, height: usize, data: Vec<u8>) -> Self {
        assert_eq!(data.len(), width * height * 3, "canvas buffer size");
        Self {
            width,
            height,
            data,
        }
    }

    /// A canvas showing `frame` (values rounded and saturated to `[0, 255]`).
    pub fn from_rgb_frame(frame: &RgbFrame) -> Self {
        let (h, w) = frame.dim();
        let (r, g, b) = (frame.r(), frame.g(), frame.b());
        let mut data = Vec::with_capacity(w * h * 3);
        for y in 0..h {
            for x in 0..w {
                data.extend_from_slice(&[to_u8(r[[y, x]]), to_u8(g[[y, x]]), to_u8(b[[y, x]])]);
            }
        }
        Self::from_raw(w, h, data)
    }

    /// A grey canvas of `plane` min–max stretched to `[0, 255]` (a flat plane is black).
    pub fn from_plane_grey(plane: ArrayView2<'_, f32>) -> Self {
        let (h, w) = plane.dim();
        let norm = normalise(plane);
        let mut data = Vec::with_capacity(w * h * 3);
        for v in norm.iter() {
            let g = to_u8(v * 255.0);
            data.extend_from_slice(&[g, g, g]);
        }
        Self::from_raw(w, h, data)
    }

    /// `plane` min–max stretched and coloured with [`heat_colour`].
    pub fn from_plane_heat(plane: ArrayView2<'_, f32>) -> Self {
        let (h, w) = plane.dim();
        let norm = normalise(plane);
        let mut data = Vec::with_capacity(w * h * 3);
        for &v in norm.iter() {
            let c = heat_colour(v);
            data.extend_from_slice(&[c.0, c.1, c.2]);
        }
        Self::from_raw(w, h, data)
    }

    /// White foreground on black.
    pub fn from_mask(mask: ArrayView2<'_, bool>) -> Self {
        let (h, w) = mask.dim();
        let mut data = Vec::with_capacity(w * h * 3);
        for &m in mask.iter() {
            let v = if m { 255 } else { 0 };
            data.extend_from_slice(&[v, v, v]);
        }
        Self::from_raw(w, h, data)
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The interleaved bytes.
    pub fn as_raw(&self) -> &[u8] {
        &self.data
    }

    /// The colour at `(x, y)`.
    ///
    /// # Panics
    /// If `(x, y)` is outside the canvas.
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        assert!(x < self.width && y < self.height, "pixel outside canvas");
        let i = (y * self.width + x) * 3;
        Rgb(self.data[i], self.data[i + 1], self.data[i + 2])
    }

    /// Sets `(x, y)` to `c`; coordinates outside the canvas are ignored.
    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            self.data[i..i + 3].copy_from_slice(&[c.0, c.1, c.2]);
        }
    }

    /// Blends `c` into `(x, y)` with opacity `alpha` in `[0, 1]`; outside pixels are ignored.
    pub fn blend(&mut self, x: i64, y: i64, c: Rgb, alpha: f32) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            let i = (y as usize * self.width + x as usize) * 3;
            let a = alpha.clamp(0.0, 1.0);
            for (k, v) in [c.0, c.1, c.2].into_iter().enumerate() {
                let old = f32::from(self.data[i + k]);
                self.data[i + k] = to_u8(old + (f32::from(v) - old) * a);
            }
        }
    }

    /// Overlays `map` (any size; sampled bilinearly with half-pixel centres to the canvas
    /// size, so a coarse saliency map looks smooth) as a heat map with opacity `alpha`.
    pub fn overlay_heat(&mut self, map: ArrayView2<'_, f32>, alpha: f32) {
        let norm = normalise(map);
        let (mh, mw) = norm.dim();
        if mh == 0 || mw == 0 || self.width == 0 || self.height == 0 {
            return;
        }
        let sample = |pos: f32, n: usize| {
            let p = pos.clamp(0.0, (n - 1) as f32);
            let i0 = p.floor() as usize;
            let i1 = (i0 + 1).min(n - 1);
            (i0, i1, p - i0 as f32)
        };
        for y in 0..self.height {
            let sy = (y as f32 + 0.5) * mh as f32 / self.height as f32 - 0.5;
            let (y0, y1, fy) = sample(sy, mh);
            for x in 0..self.width {
                let sx = (x as f32 + 0.5) * mw as f32 / self.width as f32 - 0.5;
                let (x0, x1, fx) = sample(sx, mw);
                let top = norm[[y0, x0]] * (1.0 - fx) + norm[[y0, x1]] * fx;
                let bottom = norm[[y1, x0]] * (1.0 - fx) + norm[[y1, x1]] * fx;
                let v = top * (1.0 - fy) + bottom * fy;
                self.blend(x as i64, y as i64, heat_colour(v), alpha);
            }
        }
    }

    /// Tints the foreground of `mask` (same size as the canvas) with `c` at opacity `alpha`.
    ///
    /// # Panics
    /// If the mask and canvas sizes differ.
    pub fn overlay_mask(&mut self, mask: ArrayView2<'_, bool>, c: Rgb, alpha: f32) {
        assert_eq!(mask.dim(), (self.height, self.width), "mask size");
        for ((y, x), &m) in mask.indexed_iter() {
            if m {
                self.blend(x as i64, y as i64, c, alpha);
            }
        }
    }

    /// Draws the outline of the pixel rectangle with top-left `(x, y)` and size `w × h`,
    /// `thickness` pixels wide, inside the rectangle. Only the part on the canvas is drawn,
    /// so the cost is bounded by the canvas size whatever the rectangle's (a box of 1e308
    /// pixels costs as much as one the canvas's size).
    pub fn draw_rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb, thickness: i64) {
        let (cw, ch) = (self.width as i64, self.height as i64);
        for t in 0..thickness.clamp(1, 1 << 16) {
            let x0 = x.saturating_add(t);
            let y0 = y.saturating_add(t);
            let x1 = x.saturating_add(w).saturating_sub(1).saturating_sub(t);
            let y1 = y.saturating_add(h).saturating_sub(1).saturating_sub(t);
            if x1 < x0 || y1 < y0 {
                break;
            }
            // The visible span of each edge.
            let (vx0, vx1) = (x0.max(0), x1.min(cw - 1));
            let (vy0, vy1) = (y0.max(0), y1.min(ch - 1));
            for xx in vx0..=vx1 {
                self.put(xx, y0, c);
                self.put(xx, y1, c);
            }
            for yy in vy0..=vy1 {
                self.put(x0, yy, c);
                self.put(x1, yy, c);
            }
        }
    }

    /// Fills the rectangle with top-left `(x, y)` and size `w × h` (clipped to the canvas).
    pub fn fill_rect(&mut self, x: i64, y: i64, w: i64, h: i64, c: Rgb) {
        let (cw, ch) = (self.width as i64, self.height as i64);
        let (x0, x1) = (x.max(0), x.saturating_add(w).min(cw));
        let (y0, y1) = (y.max(0), y.saturating_add(h).min(ch));
        for yy in y0..y1 {
            for xx in x0..x1 {
                self.put(xx, yy, c);
            }
        }
    }

    /// Draws `bbox` (rounded outward to whole pixels) with a label in a filled tab above it.
    pub fn draw_labelled_box(&mut self, bbox: &BBox, label: &str, c: Rgb) {
        // Edges far off the canvas are moved to a margin (2^20 px) beyond it before the integer
        // conversion, so a box of 1e308 px keeps its visible edges and the arithmetic below
        // cannot overflow (`as` maps NaN to 0).
        let margin = f64::from(1u32 << 20);
        let clamp = |v: f64, size: usize| v.clamp(-margin, size as f64 + margin) as i64;
        let x = clamp(bbox.x.floor(), self.width);
        let y = clamp(bbox.y.floor(), self.height);
        let w = (clamp(bbox.right().ceil(), self.width) - x).max(1);
        let h = (clamp(bbox.bottom().ceil(), self.height) - y).max(1);
        self.draw_rect(x, y, w, h, c, 2);
        if !label.is_empty() {
            let px = 13.0;
            let tw = text_width(label, px).ceil() as i64 + 4;
            let ty = if y >= 16 { y - 16 } else { y.saturating_add(h) };
            self.fill_rect(x, ty, tw, 16, c);
            let fg = if luminance(c) > 140.0 {
                Rgb(0, 0, 0)
            } else {
                Rgb(255, 255, 255)
            };
            self.draw_text(x.saturating_add(2), ty.saturating_add(1), label, px, fg);
        }
    }

    /// Draws `text` with its top-left corner at `(x, y)`, glyphs `px` pixels high.
    pub fn draw_text(&mut self, x: i64, y: i64, text: &str, px: f32, c: Rgb) {
        let font = font();
        let scaled = font.as_scaled(PxScale::from(px));
        let mut caret = x as f32;
        let baseline = y as f32 + scaled.ascent();
        for ch in text.chars() {
            let id = font.glyph_id(ch);
            let glyph = id.with_scale_and_position(PxScale::from(px), point(caret, baseline));
            caret += scaled.h_advance(id);
            if let Some(outline) = font.outline_glyph(glyph) {
                let bounds = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    self.blend(
                        bounds.min.x as i64 + i64::from(gx),
                        bounds.min.y as i64 + i64::from(gy),
                        c,
                        coverage,
                    );
                });
            }
        }
    }

    /// Copies `other` with its top-left corner at `(x, y)` (clipped).
    pub fn paste(&mut self, other: &Canvas, x: i64, y: i64) {
        for yy in 0..other.height {
            for xx in 0..other.width {
                self.put(x + xx as i64, y + yy as i64, other.get(xx, yy));
            }
        }
    }

    /// A nearest-neighbour resampled copy of size `width × height`.
    pub fn resized(&self, width: usize, height: usize) -> Canvas {
        let mut out = Canvas::new(width, height, Rgb(0, 0, 0));
        if self.width == 0 || self.height == 0 {
            return out;
        }
        for y in 0..height {
            let sy = (y * self.height / height.max(1)).min(self.height - 1);
            for x in 0..width {
                let sx = (x * self.width / width.max(1)).min(self.width - 1);
                out.put(x as i64, y as i64, self.get(sx, sy));
            }
        }
        out
    }

    /// The canvas as a planar [`RgbFrame`] with values in `[0, 255]`.
    pub fn to_rgb_frame(&self) -> RgbFrame {
        let plane = |k: usize| {
            Array2::from_shape_fn((self.height, self.width), |(y, x)| {
                f32::from(self.data[(y * self.width + x) * 3 + k])
            })
        };
        // Invariant: the three planes share the canvas shape.
        RgbFrame::new(plane(0), plane(1), plane(2)).expect("planes of one canvas share a shape")
    }
}

/// A colour for `v` in `[0, 1]` (clamped) on a perceptually ordered dark-blue → red → yellow →
/// white scale, like the heat maps of the paper's Fig. 3.
pub fn heat_colour(v: f32) -> Rgb {
    const STOPS: [(f32, [f32; 3]); 5] = [
        (0.0, [0.0, 0.0, 40.0]),
        (0.3, [90.0, 20.0, 140.0]),
        (0.55, [220.0, 50.0, 50.0]),
        (0.8, [250.0, 180.0, 30.0]),
        (1.0, [255.0, 255.0, 230.0]),
    ];
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    for pair in STOPS.windows(2) {
        let ((a, ca), (b, cb)) = (pair[0], pair[1]);
        if v <= b {
            let t = (v - a) / (b - a);
            let mix = |k: usize| to_u8(ca[k] + (cb[k] - ca[k]) * t);
            return Rgb(mix(0), mix(1), mix(2));
        }
    }
    Rgb(255, 255, 230)
}

/// A saturated colour derived from the id alone, so a track keeps its colour in every frame
/// and every run.
pub fn id_colour(id: TrackId) -> Rgb {
    // Golden-ratio hue stepping spreads consecutive ids around the colour wheel.
    let hue = (id.0 as f64 * 0.618_033_988_749_895).fract();
    hsv_to_rgb(hue, 0.85, 1.0)
}

/// Width in pixels of `text` drawn at `px` pixels.
pub fn text_width(text: &str, px: f32) -> f32 {
    let font = font();
    let scaled = font.as_scaled(PxScale::from(px));
    text.chars()
        .map(|c| scaled.h_advance(font.glyph_id(c)))
        .sum()
}

/// Lays `tiles` out in a grid of `columns` columns, each cell as large as the largest tile,
/// with `captions` (may be shorter than `tiles`) written under each tile.
pub fn tile(tiles: &[Canvas], captions: &[String], columns: usize) -> Canvas {
    let columns = columns.max(1);
    let cell_w = tiles.iter().map(Canvas::width).max().unwrap_or(0);
    let cell_h = tiles.iter().map(Canvas::height).max().unwrap_or(0);
    let caption_h = if captions.is_empty() { 0 } else { 20 };
    let gap = 4;
    let rows = tiles.len().div_ceil(columns);
    let width = columns * (cell_w + gap) + gap;
    let height = rows * (cell_h + caption_h + gap) + gap;
    let mut out = Canvas::new(width, height, Rgb(255, 255, 255));
    for (i, t) in tiles.iter().enumerate() {
        let x = (gap + (i % columns) * (cell_w + gap)) as i64;
        let y = (gap + (i / columns) * (cell_h + caption_h + gap)) as i64;
        out.paste(t, x, y);
        if let Some(caption) = captions.get(i) {
            out.draw_text(x, y + cell_h as i64 + 3, caption, 14.0, Rgb(0, 0, 0));
        }
    }
    out
}

fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    // Invariant: the embedded DejaVu Sans file is a valid TrueType font.
    FONT.get_or_init(|| FontRef::try_from_slice(dejavu::sans::regular()).expect("valid font"))
}

fn normalise(plane: ArrayView2<'_, f32>) -> Plane {
    let (lo, hi) = plane
        .iter()
        .filter(|v| v.is_finite())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if hi <= lo || !hi.is_finite() {
        return Plane::zeros(plane.dim());
    }
    plane.mapv(|v| {
        if v.is_finite() {
            (v - lo) / (hi - lo)
        } else {
            0.0
        }
    })
}

fn to_u8(v: f32) -> u8 {
    if v.is_finite() {
        v.round().clamp(0.0, 255.0) as u8
    } else {
        0
    }
}

fn luminance(c: Rgb) -> f32 {
    0.299 * f32::from(c.0) + 0.587 * f32::from(c.1) + 0.114 * f32::from(c.2)
}

fn hsv_to_rgb(h: f64, s: f64, v: f64) -> Rgb {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - f * s), v * (1.0 - (1.0 - f) * s));
    let (r, g, b) = match (i as i64).rem_euclid(6) {
        0 => (v, t, p),
        1 => (q, v, p),
        2 => (p, v, t),
        3 => (p, q, v),
        4 => (t, p, v),
        _ => (v, p, q),
    };
    let c = |x: f64| (x * 255.0).round().clamp(0.0, 255.0) as u8;
    Rgb(c(r), c(g), c(b))
}

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;

#[cfg(test)]
mod tests {
    use super::*;
    use rocktrack_core::ndarray::array;

    #[test]
    fn rect_outline_is_drawn_inside_its_box() {
        let mut c = Canvas::new(10, 10, Rgb(0, 0, 0));
        c.draw_rect(2, 3, 4, 3, Rgb(9, 9, 9), 1);
        assert_eq!(c.get(2, 3), Rgb(9, 9, 9));
        assert_eq!(c.get(5, 5), Rgb(9, 9, 9));
        assert_eq!(c.get(3, 4), Rgb(0, 0, 0)); // interior untouched
        assert_eq!(c.get(6, 5), Rgb(0, 0, 0)); // one past the right edge untouched
    }

    #[test]
    fn drawing_outside_is_clipped() {
        let mut c = Canvas::new(4, 4, Rgb(0, 0, 0));
        c.draw_rect(-10, -10, 100, 100, Rgb(1, 1, 1), 3);
        c.draw_text(-50, 200, "clipped", 20.0, Rgb(255, 0, 0));
        assert_eq!(c.get(0, 0), Rgb(0, 0, 0));
    }

    #[test]
    fn huge_boxes_are_clipped_and_drawn_in_canvas_time() {
        // Before clipping, a 1e308 box walked its whole perimeter (never finished).
        let mut c = Canvas::new(8, 6, Rgb(0, 0, 0));
        let huge = BBox::new(-1e308, 2.0, f64::MAX, 1e308).unwrap();
        c.draw_labelled_box(&huge, "7", Rgb(200, 0, 0));
        // The left and right edges are off-canvas; the top edge (y = 2) crosses it.
        assert_eq!(c.get(0, 2), Rgb(200, 0, 0));
        assert_eq!(c.get(7, 2), Rgb(200, 0, 0));
        assert_eq!(c.get(3, 5), Rgb(0, 0, 0));
        let mut d = Canvas::new(8, 6, Rgb(0, 0, 0));
        d.draw_rect(
            i64::MIN,
            i64::MIN,
            i64::MAX,
            i64::MAX,
            Rgb(1, 1, 1),
            i64::MAX,
        );
        d.fill_rect(i64::MAX, 3, i64::MAX, i64::MAX, Rgb(1, 1, 1));
        d.fill_rect(1, 1, 2, 2, Rgb(5, 5, 5));
        assert_eq!(d.get(2, 2), Rgb(5, 5, 5));
        assert_eq!(d.get(3, 3), Rgb(0, 0, 0));
    }

    #[test]
    fn text_marks_pixels() {
        let mut c = Canvas::new(60, 20, Rgb(0, 0, 0));
        c.draw_text(1, 1, "42", 16.0, Rgb(255, 255, 255));
        let lit = c.as_raw().iter().filter(|&&v| v > 128).count();
        assert!(lit > 20, "text drew {lit} bright channel values");
        assert!(text_width("42", 16.0) > 10.0);
    }

    #[test]
    fn id_colours_are_stable_and_distinct() {
        assert_eq!(id_colour(TrackId(3)), id_colour(TrackId(3)));
        assert_ne!(id_colour(TrackId(3)), id_colour(TrackId(4)));
    }

    #[test]
    fn heat_scale_is_monotone_in_brightness() {
        let l: Vec<f32> = (0..=10)
            .map(|i| luminance(heat_colour(i as f32 / 10.0)))
            .collect();
        assert!(l.windows(2).all(|w| w[1] >= w[0] - 1.0), "{l:?}");
        assert_eq!(heat_colour(f32::NAN), heat_colour(0.0));
    }

    #[test]
    fn flat_plane_is_black_and_round_trip_to_frame() {
        let c = Canvas::from_plane_grey(Plane::from_elem((2, 3), 5.0).view());
        assert_eq!(c.get(2, 1), Rgb(0, 0, 0));
        let g = Canvas::from_plane_grey(array![[0.0f32, 10.0]].view());
        assert_eq!(g.get(1, 0), Rgb(255, 255, 255));
        let f = g.to_rgb_frame();
        assert_eq!(f.r()[[0, 1]], 255.0);
        assert_eq!(Canvas::from_rgb_frame(&f), g);
    }

    #[test]
    fn heat_overlay_is_smooth_and_ordered() {
        let mut c = Canvas::new(8, 1, Rgb(0, 0, 0));
        c.overlay_heat(array![[0.0f32, 1.0]].view(), 1.0);
        let l: Vec<f32> = (0..8).map(|x| luminance(c.get(x, 0))).collect();
        assert!(l.windows(2).all(|w| w[1] >= w[0]), "{l:?}");
        assert!(l[0] < l[7]);
        assert!(l[3] > l[0] && l[3] < l[7], "interpolated middle {l:?}");
    }

    #[test]
    fn tiles_are_placed_in_a_grid() {
        let a = Canvas::new(5, 5, Rgb(255, 0, 0));
        let b = Canvas::new(5, 5, Rgb(0, 255, 0));
        let sheet = tile(&[a, b], &[], 2);
        assert_eq!((sheet.width(), sheet.height()), (2 * 9 + 4, 13));
        assert_eq!(sheet.get(4, 4), Rgb(255, 0, 0));
        assert_eq!(sheet.get(13, 4), Rgb(0, 255, 0));
    }
}
