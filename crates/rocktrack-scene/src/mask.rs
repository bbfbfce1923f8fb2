use rocktrack_core::{BBox, Detection, Mask, Point};

/// The result of [`crate::SceneAnalyzer::analyze`]: which pixels are not ground, and the
/// horizon.
///
/// The fields are public for reading; [`SceneMask::masked_fraction`] and the methods built on
/// it read [`SceneMask::masked`] directly, so they stay exact if the mask is edited.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneMask {
    /// `true` where the pixel is not ground (sky or static mask); shape of the frame.
    pub masked: Mask,
    /// Horizon row (y, pixels, may be fractional) for every column when a sky was found, else
    /// `None`.
    ///
    /// In a column with sky, pixel `(x, y)` is sky exactly when `y + 0.5 <= horizon[x]`: the
    /// value is the upper edge of the column's first ground pixel (pixel `y` spans
    /// `[y − 0.5, y + 0.5)`). In a column where no sky reaches the top border (a rock or
    /// hardware against the sky) nothing is masked as sky and the value is interpolated
    /// linearly between the nearest sky columns (held constant beyond the outermost ones).
    pub horizon: Option<Vec<f32>>,
    /// Fraction of the frame's pixels marked sky (the static mask is not counted).
    pub sky_fraction: f64,
}

impl SceneMask {
    /// Fraction of the box's area, clipped to the frame, that is masked, in `[0, 1]`.
    ///
    /// Pixel `(x, y)` covers `[x, x + 1) × [y, y + 1)` in box coordinates (so
    /// [`BBox::from_pixel_range`] covers exactly its pixels), and a fractional box counts each
    /// pixel by its overlap area. A box with no area inside the frame gives 0. Cost: the
    /// clipped box's pixel count.
    pub fn masked_fraction(&self, bbox: &BBox) -> f64 {
        let (h, w) = self.masked.dim();
        let Some(c) = bbox.clip(w as f64, h as f64) else {
            return 0.0;
        };
        let (x0, x1) = (c.x, c.right());
        let (y0, y1) = (c.y, c.bottom());
        // Invariant: the clipped box lies within [0, w) × [0, h), so these indices are valid.
        let (cx0, cx1) = (x0.floor() as usize, (x1.ceil() as usize).min(w));
        let (cy0, cy1) = (y0.floor() as usize, (y1.ceil() as usize).min(h));
        let overlap =
            |i: usize, lo: f64, hi: f64| (hi.min(i as f64 + 1.0) - lo.max(i as f64)).max(0.0);
        let col_weight: Vec<f64> = (cx0..cx1).map(|x| overlap(x, x0, x1)).collect();
        let mut masked = 0.0f64;
        for y in cy0..cy1 {
            let wy = overlap(y, y0, y1);
            let row = self.masked.row(y);
            let mut s = 0.0f64;
            for (k, x) in (cx0..cx1).enumerate() {
                if row[x] {
                    s += col_weight[k];
                }
            }
            masked += wy * s;
        }
        let area = (x1 - x0) * (y1 - y0);
        (masked / area).clamp(0.0, 1.0)
    }

    /// Whether a detection with this box is kept: at most `max_masked_fraction` of it is
    /// masked.
    pub fn keeps(&self, bbox: &BBox, max_masked_fraction: f64) -> bool {
        self.masked_fraction(bbox) <= max_masked_fraction
    }

    /// Signed height of `p` below the horizon in units of frame height: 0 at the horizon,
    /// positive below it, negative above it; `(p.y − horizon[x]) / height` with `x` the
    /// nearest column (clamped to the frame).
    ///
    /// Without a horizon the horizon is taken to lie one frame height above the top row, so
    /// the value is `p.y / height + 1` (every point of the frame is ≥ 1 below, further than
    /// any point of a frame with a visible horizon can be). An empty frame gives 0.
    pub fn depth_below_horizon(&self, p: Point) -> f64 {
        let (h, w) = self.masked.dim();
        if h == 0 || w == 0 {
            return 0.0;
        }
        match &self.horizon {
            Some(hz) => {
                let x = p.x.round().clamp(0.0, (w - 1) as f64) as usize;
                (p.y - f64::from(hz[x])) / h as f64
            }
            None => p.y / h as f64 + 1.0,
        }
    }

    /// The detections this mask keeps ([`SceneMask::keeps`] on each box), in their order.
    pub fn filter(&self, detections: Vec<Detection>, max_masked_fraction: f64) -> Vec<Detection> {
        detections
            .into_iter()
            .filter(|d| self.keeps(&d.bbox, max_masked_fraction))
            .collect()
    }
}
