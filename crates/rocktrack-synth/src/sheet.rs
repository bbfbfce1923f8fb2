//! Bilinear resampling, box drawing and contact sheets for looking at sequences.

use ndarray::ArrayView2;
use rocktrack_core::{BBox, Plane, RgbFrame};

use crate::SyntheticSequence;
use crate::noise::mix64;

/// Samples `src` bilinearly at continuous pixel coordinates `(x, y)` (pixel centres at
/// integers, edges clamped).
#[inline]
pub(crate) fn sample_bilinear(src: &ArrayView2<'_, f32>, x: f64, y: f64) -> f32 {
    let (h, w) = src.dim();
    let x = x.clamp(0.0, (w - 1) as f64);
    let y = y.clamp(0.0, (h - 1) as f64);
    let (x0, y0) = (x.floor() as usize, y.floor() as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (tx, ty) = ((x - x0 as f64) as f32, (y - y0 as f64) as f32);
    let a = src[[y0, x0]] + (src[[y0, x1]] - src[[y0, x0]]) * tx;
    let b = src[[y1, x0]] + (src[[y1, x1]] - src[[y1, x0]]) * tx;
    a + (b - a) * ty
}

/// Resamples the window `[wx, wx + ww) × [wy, wy + wh)` of `src` (continuous coordinates,
/// pixel `k` covering `[k − 0.5, k + 0.5)`) to `out_w × out_h` pixels, with bilinear
/// interpolation of a pre-averaged source when shrinking by more than 2×.
pub(crate) fn resample_window(
    src: &ArrayView2<'_, f32>,
    window: [f64; 4],
    out_w: usize,
    out_h: usize,
) -> Plane {
    let [wx, wy, ww, wh] = window;
    let (sx, sy) = (ww / out_w as f64, wh / out_h as f64);
    // Box pre-filter taps when shrinking: average n×n bilinear samples per output pixel.
    let n = (sx.max(sy)).ceil().clamp(1.0, 8.0) as usize;
    let mut out = Plane::zeros((out_h, out_w));
    for ((y, x), v) in out.indexed_iter_mut() {
        let mut acc = 0.0;
        for j in 0..n {
            for i in 0..n {
                let fx = wx + (x as f64 + (i as f64 + 0.5) / n as f64) * sx - 0.5;
                let fy = wy + (y as f64 + (j as f64 + 0.5) / n as f64) * sy - 0.5;
                acc += sample_bilinear(src, fx, fy);
            }
        }
        *v = acc / (n * n) as f32;
    }
    out
}

/// A frame resized to `width` pixels wide (height scaled to keep the aspect).
pub(crate) fn resize_frame(frame: &RgbFrame, width: usize) -> RgbFrame {
    let (h, w) = frame.dim();
    let height = ((h as f64 * width as f64 / w as f64).round() as usize).max(1);
    let win = [0.0, 0.0, w as f64, h as f64];
    let r = resample_window(&frame.r(), win, width, height);
    let g = resample_window(&frame.g(), win, width, height);
    let b = resample_window(&frame.b(), win, width, height);
    // Invariant: three planes of one shape.
    RgbFrame::new(r, g, b).expect("same shape")
}

/// A distinct saturated colour for an id.
pub(crate) fn id_colour(id: u64) -> [f32; 3] {
    let hsh = mix64(id.wrapping_mul(0x9E37));
    let hue = (hsh % 360) as f32 / 60.0;
    let x = 1.0 - (hue % 2.0 - 1.0).abs();
    let (r, g, b) = match hue as u32 {
        0 => (1.0, x, 0.0),
        1 => (x, 1.0, 0.0),
        2 => (0.0, 1.0, x),
        3 => (0.0, x, 1.0),
        4 => (x, 0.0, 1.0),
        _ => (1.0, 0.0, x),
    };
    [r * 255.0, g * 255.0, b * 255.0]
}

/// Draws the outline of `bbox` (`thickness` px, inside the box) in `colour` on the planes.
pub(crate) fn draw_box(planes: &mut [Plane; 3], bbox: &BBox, colour: [f32; 3], thickness: usize) {
    let (h, w) = planes[0].dim();
    let x0 = bbox.x.floor().max(0.0) as usize;
    let y0 = bbox.y.floor().max(0.0) as usize;
    let x1 = (bbox.right().ceil() as usize).min(w);
    let y1 = (bbox.bottom().ceil() as usize).min(h);
    if x1 <= x0 || y1 <= y0 {
        return;
    }
    for y in y0..y1 {
        for x in x0..x1 {
            let edge = x < x0 + thickness
                || x + thickness >= x1
                || y < y0 + thickness
                || y + thickness >= y1;
            if edge {
                for c in 0..3 {
                    planes[c][[y, x]] = colour[c];
                }
            }
        }
    }
}

/// A grid of `n_tiles` evenly spaced frames of `seq`, each resized to `tile_width` pixels
/// wide, with the ground-truth boxes drawn in a colour per id and a 2-pixel dark gutter.
/// The grid has `ceil(sqrt(n_tiles))` columns. Returns a 1 × 1 black frame for an empty
/// sequence.
pub fn contact_sheet(seq: &SyntheticSequence, n_tiles: usize, tile_width: usize) -> RgbFrame {
    let n_frames = seq.frames.len();
    if n_frames == 0 || n_tiles == 0 || tile_width == 0 {
        return RgbFrame::from_grey(&Plane::zeros((1, 1)));
    }
    let n = n_tiles.min(n_frames);
    let cols = (n as f64).sqrt().ceil() as usize;
    let rows = n.div_ceil(cols);
    let (fh, fw) = seq.dim();
    let scale = tile_width as f64 / fw as f64;
    let tile_h = ((fh as f64 * scale).round() as usize).max(1);
    let gap = 2;
    let (sw, sh) = (
        cols * tile_width + (cols + 1) * gap,
        rows * tile_h + (rows + 1) * gap,
    );
    let mut sheet = [
        Plane::from_elem((sh, sw), 20.0),
        Plane::from_elem((sh, sw), 20.0),
        Plane::from_elem((sh, sw), 20.0),
    ];
    for t in 0..n {
        let idx = if n == 1 {
            0
        } else {
            t * (n_frames - 1) / (n - 1)
        };
        let tile = resize_frame(&seq.frames[idx], tile_width);
        let (th, tw) = tile.dim();
        let mut planes = [
            tile.r().to_owned(),
            tile.g().to_owned(),
            tile.b().to_owned(),
        ];
        if let Some(labels) = seq.labels.get(idx) {
            for b in &labels.boxes {
                let sb = BBox {
                    x: b.bbox.x * scale,
                    y: b.bbox.y * scale,
                    width: b.bbox.width * scale,
                    height: b.bbox.height * scale,
                };
                draw_box(&mut planes, &sb, id_colour(b.id.0), 1);
            }
        }
        let (ox, oy) = (
            gap + (t % cols) * (tile_width + gap),
            gap + (t / cols) * (tile_h + gap),
        );
        for y in 0..th.min(tile_h) {
            for x in 0..tw.min(tile_width) {
                for c in 0..3 {
                    sheet[c][[oy + y, ox + x]] = planes[c][[y, x]];
                }
            }
        }
    }
    let [r, g, b] = sheet;
    // Invariant: three planes of one shape.
    RgbFrame::new(r, g, b).expect("same shape")
}
