//! Figure parts: maps upsampled to the frame for display, colour bars, mask outlines and
//! histograms with marked levels (the paper's Fig. 2–4).

use rocktrack_core::Plane;
use rocktrack_core::ndarray::{Array2, ArrayView2};

use crate::{Canvas, Rgb, heat_colour, normalise, text_width, to_u8};

/// How a map's values become colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colouring {
    /// Black (minimum) to white (maximum).
    Grey,
    /// [`heat_colour`] from minimum to maximum.
    Heat,
}

impl Colouring {
    fn colour(self, v: f32) -> Rgb {
        match self {
            Colouring::Grey => {
                let g = to_u8(v * 255.0);
                Rgb(g, g, g)
            }
            Colouring::Heat => heat_colour(v),
        }
    }
}

/// `map` resampled bilinearly (half-pixel centres, edges clamped) to `height × width`: how a
/// coarse pyramid-level map is shown over its frame. Non-finite samples count as 0.
pub fn upsample_bilinear(map: ArrayView2<'_, f32>, height: usize, width: usize) -> Plane {
    let (mh, mw) = map.dim();
    if mh == 0 || mw == 0 {
        return Plane::zeros((height, width));
    }
    let at = |y: usize, x: usize| {
        let v = map[[y, x]];
        if v.is_finite() { v } else { 0.0 }
    };
    let sample = |pos: f32, n: usize| {
        let p = pos.clamp(0.0, (n - 1) as f32);
        let i0 = p.floor() as usize;
        let i1 = (i0 + 1).min(n - 1);
        (i0, i1, p - i0 as f32)
    };
    Array2::from_shape_fn((height, width), |(y, x)| {
        let sy = (y as f32 + 0.5) * mh as f32 / height as f32 - 0.5;
        let sx = (x as f32 + 0.5) * mw as f32 / width as f32 - 0.5;
        let (y0, y1, fy) = sample(sy, mh);
        let (x0, x1, fx) = sample(sx, mw);
        let top = at(y0, x0) * (1.0 - fx) + at(y0, x1) * fx;
        let bottom = at(y1, x0) * (1.0 - fx) + at(y1, x1) * fx;
        top * (1.0 - fy) + bottom * fy
    })
}

/// The finite minimum and maximum of `plane` (`(0, 0)` when it has no finite value).
pub fn value_range(plane: ArrayView2<'_, f32>) -> (f32, f32) {
    let (lo, hi) = plane
        .iter()
        .filter(|v| v.is_finite())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if lo.is_finite() { (lo, hi) } else { (0.0, 0.0) }
}

/// Width in pixels [`map_figure`] adds on the right for its colour bar.
pub const COLOUR_BAR_WIDTH: usize = 90;

/// A map figure: `map` upsampled to `height × width` (the frame size), min–max coloured, with
/// a colour bar on the right labelled with the map's own minimum, middle and maximum values
/// (`label` above it, e.g. the map's name). The map part is `width` pixels wide; the whole
/// figure is `width + COLOUR_BAR_WIDTH`.
pub fn map_figure(
    map: ArrayView2<'_, f32>,
    height: usize,
    width: usize,
    colouring: Colouring,
    label: &str,
) -> Canvas {
    let (lo, hi) = value_range(map);
    let up = normalise(upsample_bilinear(map, height, width).view());
    let mut out = Canvas::new(width + COLOUR_BAR_WIDTH, height, Rgb(255, 255, 255));
    for ((y, x), &v) in up.indexed_iter() {
        out.put(x as i64, y as i64, colouring.colour(v));
    }
    draw_colour_bar(&mut out, width as i64 + 8, lo, hi, colouring, label);
    out
}

/// A vertical colour bar at `x` spanning most of the canvas height, ticks at the minimum,
/// middle and maximum.
fn draw_colour_bar(c: &mut Canvas, x: i64, lo: f32, hi: f32, colouring: Colouring, label: &str) {
    let h = c.height() as i64;
    let px = 12.0;
    let (top, bottom) = (22_i64, h - 10);
    if bottom - top < 8 {
        return;
    }
    let bar_w = 16;
    c.draw_text(x, 4, label, px, Rgb(0, 0, 0));
    for y in top..bottom {
        let v = (bottom - 1 - y) as f32 / (bottom - 1 - top).max(1) as f32;
        for dx in 0..bar_w {
            c.put(x + dx, y, colouring.colour(v));
        }
    }
    c.draw_rect(x - 1, top - 1, bar_w + 2, bottom - top + 2, Rgb(0, 0, 0), 1);
    for (v, y) in [
        (hi, top),
        ((lo + hi) / 2.0, (top + bottom) / 2),
        (lo, bottom - 1),
    ] {
        c.fill_rect(x + bar_w, y, 4, 1, Rgb(0, 0, 0));
        c.draw_text(x + bar_w + 6, y - 6, &tick(v), px, Rgb(0, 0, 0));
    }
}

/// A tick label: 3 significant digits, scientific for very small or large values.
fn tick(v: f32) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !(1e-2..1e4).contains(&a) {
        format!("{v:.2e}")
    } else {
        let digits = (2 - a.log10().floor() as i32).clamp(0, 4) as usize;
        format!("{v:.digits$}")
    }
}

impl Canvas {
    /// Draws the outline of `mask` (same size as the canvas): every foreground pixel with a
    /// background or out-of-image 4-neighbour gets colour `c`.
    ///
    /// # Panics
    /// If the mask and canvas sizes differ.
    pub fn outline_mask(&mut self, mask: ArrayView2<'_, bool>, c: Rgb) {
        assert_eq!(mask.dim(), (self.height(), self.width()), "mask size");
        let (h, w) = mask.dim();
        for ((y, x), &m) in mask.indexed_iter() {
            if !m {
                continue;
            }
            let edge = y == 0
                || x == 0
                || y + 1 == h
                || x + 1 == w
                || !mask[[y - 1, x]]
                || !mask[[y + 1, x]]
                || !mask[[y, x - 1]]
                || !mask[[y, x + 1]];
            if edge {
                self.put(x as i64, y as i64, c);
            }
        }
    }
}

/// A level marked on a [`histogram_figure`].
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// The bin (grey level) marked.
    pub level: usize,
    /// Its label, e.g. `t0 = 41`.
    pub label: String,
    /// Its colour.
    pub colour: Rgb,
}

/// A bar chart of `counts` (one bar per bin, e.g. 256 grey levels; linear counts) with each
/// of `marks` drawn as a labelled vertical line, `title` on top: the paper's Fig. 4 (the grey
/// histogram with the two percentile levels t0, t1), or a saliency histogram with Otsu's level.
pub fn histogram_figure(counts: &[u64], marks: &[Mark], title: &str) -> Canvas {
    let (left, right, top, bottom) = (56_i64, 16_i64, 30_i64, 36_i64);
    let bins = counts.len().max(1);
    let bar = (512 / bins).max(1) as i64;
    let plot_w = bar * bins as i64;
    let plot_h = 240_i64;
    let width = (left + plot_w + right) as usize;
    let height = (top + plot_h + bottom) as usize;
    let mut c = Canvas::new(width, height, Rgb(255, 255, 255));
    let black = Rgb(0, 0, 0);
    c.draw_text(left, 6, title, 14.0, black);
    let max = counts.iter().copied().max().unwrap_or(0).max(1);
    for (i, &n) in counts.iter().enumerate() {
        let hgt = ((n as f64 / max as f64) * plot_h as f64).round() as i64;
        if hgt > 0 {
            c.fill_rect(
                left + i as i64 * bar,
                top + plot_h - hgt,
                bar,
                hgt,
                Rgb(90, 90, 110),
            );
        }
    }
    // Axes, the count scale and the bin scale.
    c.fill_rect(left - 1, top, 1, plot_h + 1, black);
    c.fill_rect(left - 1, top + plot_h, plot_w + 1, 1, black);
    let max_label = max.to_string();
    c.draw_text(
        left - 6 - text_width(&max_label, 11.0).ceil() as i64,
        top - 6,
        &max_label,
        11.0,
        black,
    );
    c.draw_text(left - 14, top + plot_h - 6, "0", 11.0, black);
    for k in [0, bins / 4, bins / 2, 3 * bins / 4, bins - 1] {
        let x = left + k as i64 * bar;
        c.fill_rect(x, top + plot_h, 1, 4, black);
        c.draw_text(x - 6, top + plot_h + 6, &k.to_string(), 11.0, black);
    }
    for (j, m) in marks.iter().enumerate() {
        let x = left + m.level.min(bins - 1) as i64 * bar + bar / 2;
        c.fill_rect(x, top, 2, plot_h, m.colour);
        let y = top + 4 + 16 * j as i64;
        let w = text_width(&m.label, 12.0).ceil() as i64;
        // The first label sits left of its line (a lower level, e.g. t0), the others right,
        // unless that would leave the plot.
        let fits_left = x - 6 - w > left;
        let fits_right = x + 6 + w < left + plot_w;
        let lx = if (j == 0 && fits_left) || !fits_right {
            x - 6 - w
        } else {
            x + 6
        };
        c.draw_text(lx, y, &m.label, 12.0, m.colour);
    }
    c.draw_text(
        left + plot_w / 2 - 20,
        top + plot_h + 20,
        "level",
        12.0,
        black,
    );
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn upsampling_keeps_constant_maps_and_corners() {
        let flat = Plane::from_elem((3, 4), 2.5);
        assert!(
            upsample_bilinear(flat.view(), 30, 40)
                .iter()
                .all(|&v| v == 2.5)
        );
        let m = Array2::from_shape_fn((2, 2), |(y, x)| (2 * y + x) as f32);
        let up = upsample_bilinear(m.view(), 20, 20);
        assert_eq!(up.dim(), (20, 20));
        assert_eq!((up[[0, 0]], up[[19, 19]]), (0.0, 3.0));
        // Monotone along a row.
        assert!(up.row(10).windows(2).into_iter().all(|w| w[0] <= w[1]));
    }

    #[test]
    fn map_figure_is_frame_size_plus_bar() {
        let m = Array2::from_shape_fn((30, 40), |(y, x)| (x + y) as f32);
        let f = map_figure(m.view(), 480, 640, Colouring::Heat, "S");
        assert_eq!((f.width(), f.height()), (640 + COLOUR_BAR_WIDTH, 480));
        // Top-left is the minimum, bottom-right the maximum of the map.
        assert_eq!(f.get(0, 0), heat_colour(0.0));
        assert_eq!(f.get(639, 479), heat_colour(1.0));
        // The bar's top is the maximum colour.
        assert_eq!(f.get(640 + 8 + 4, 22), heat_colour(1.0));
        assert_eq!(tick(0.000_123), "1.23e-4");
        assert_eq!(tick(12.345), "12.3");
    }

    #[test]
    fn outlines_are_the_mask_border() {
        let mask = Array2::from_shape_fn((10, 10), |(y, x)| {
            (2..7).contains(&y) && (3..8).contains(&x)
        });
        let mut c = Canvas::new(10, 10, Rgb(0, 0, 0));
        c.outline_mask(mask.view(), Rgb(255, 0, 0));
        assert_eq!(c.get(3, 2), Rgb(255, 0, 0));
        assert_eq!(c.get(5, 4), Rgb(0, 0, 0), "interior stays");
        assert_eq!(c.get(1, 1), Rgb(0, 0, 0), "background stays");
    }

    #[test]
    fn histogram_marks_sit_at_their_level() {
        let mut counts = [0u64; 256];
        counts[100] = 50;
        let red = Rgb(220, 0, 0);
        let h = histogram_figure(
            &counts,
            &[Mark {
                level: 200,
                label: "t1 = 200".into(),
                colour: red,
            }],
            "grey levels",
        );
        // 2 px per bin, plot starts at x = 56; the mark line is at bin 200's centre.
        assert_eq!(h.get(56 + 200 * 2 + 1, 200), red);
        assert_eq!(h.get(56 + 100 * 2, 268), Rgb(90, 90, 110));
    }
}
