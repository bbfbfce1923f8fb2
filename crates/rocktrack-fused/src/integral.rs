//! Summed-area tables (Crow 1984) for O(1) box means of the frame's planes.

/// A summed-area table of one plane: `sum(x0, y0, x1, y1)` is the sum over the half-open box
/// `[x0, x1) × [y0, y1)`, accumulated in `f64` in raster order (deterministic).
#[derive(Debug, Clone)]
pub(crate) struct Integral {
    width: usize,
    height: usize,
    data: Vec<f64>,
}

impl Integral {
    /// The table of `value(y, x)` over a `height × width` grid.
    #[cfg(test)]
    pub(crate) fn new(height: usize, width: usize, value: impl Fn(usize, usize) -> f64) -> Self {
        let values: Vec<f64> = (0..height * width)
            .map(|i| value(i / width, i % width))
            .collect();
        Self::from_rows(height, width, &values)
    }

    /// The table of a row-major `height × width` grid of values.
    ///
    /// # Panics
    /// If `values` does not hold `height · width` values.
    pub(crate) fn from_rows(height: usize, width: usize, values: &[f64]) -> Self {
        assert_eq!(values.len(), height * width, "one value per cell");
        Self::from_raster(height, width, values.iter().copied())
    }

    /// The table of a `height × width` grid whose values `values` yields in raster order
    /// (no intermediate plane; the same sums, in the same order, as [`Integral::from_rows`]).
    ///
    /// # Panics
    /// If `values` yields fewer than `height · width` values.
    pub(crate) fn from_raster(
        height: usize,
        width: usize,
        mut values: impl Iterator<Item = f64>,
    ) -> Self {
        let stride = width + 1;
        let mut data = vec![0.0; (height + 1) * stride];
        for y in 0..height {
            let (above, below) = data.split_at_mut((y + 1) * stride);
            let above = &above[y * stride..];
            let below = &mut below[..stride];
            let mut row = 0.0;
            for x in 0..width {
                // Invariant (documented panic): the caller yields height · width values.
                row += values.next().expect("one value per cell");
                below[x + 1] = above[x + 1] + row;
            }
        }
        Self {
            width,
            height,
            data,
        }
    }

    /// Sum over `[x0, x1) × [y0, y1)`, clamped to the grid; 0 for an empty box.
    pub(crate) fn sum(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> f64 {
        let (x1, y1) = (x1.min(self.width), y1.min(self.height));
        if x0 >= x1 || y0 >= y1 {
            return 0.0;
        }
        let s = self.width + 1;
        self.data[y1 * s + x1] - self.data[y0 * s + x1] - self.data[y1 * s + x0]
            + self.data[y0 * s + x0]
    }
}

/// Masked fractions of boxes on a frame's scene mask, the same values as
/// [`SceneMask::masked_fraction`](rocktrack_scene::SceneMask::masked_fraction) at O(1) per
/// box: a frame with no masked pixel gives 0 for every box, and a box on whole pixels (every
/// candidate box) is counted in a summed-area table of the mask (integer counts, exact in
/// `f64`). Other boxes fall back to the scene mask's own weighted count.
pub(crate) struct MaskedArea<'a> {
    scene: &'a rocktrack_scene::SceneMask,
    /// Masked-pixel counts, or `None` when nothing is masked.
    counts: Option<Integral>,
}

impl<'a> MaskedArea<'a> {
    pub(crate) fn new(scene: &'a rocktrack_scene::SceneMask) -> Self {
        let (h, w) = scene.masked.dim();
        let counts = scene.masked.iter().any(|&m| m).then(|| {
            Integral::from_raster(h, w, scene.masked.iter().map(|&m| f64::from(u8::from(m))))
        });
        Self { scene, counts }
    }

    /// Fraction of `bbox` (clipped to the frame) that is masked, in `[0, 1]`.
    pub(crate) fn fraction(&self, bbox: &rocktrack_core::BBox) -> f64 {
        let Some(counts) = &self.counts else {
            return 0.0;
        };
        let (h, w) = self.scene.masked.dim();
        let Some(c) = bbox.clip(w as f64, h as f64) else {
            return 0.0;
        };
        let (x0, x1, y0, y1) = (c.x, c.right(), c.y, c.bottom());
        if [x0, x1, y0, y1].iter().any(|v| v.fract() != 0.0) {
            return self.scene.masked_fraction(bbox);
        }
        let n = counts.sum(x0 as usize, y0 as usize, x1 as usize, y1 as usize);
        (n / ((x1 - x0) * (y1 - y0))).clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_sums_match_a_direct_sum() {
        let f = |y: usize, x: usize| (y * 7 + x * 3) as f64 % 5.0;
        let t = Integral::new(6, 9, f);
        for (x0, y0, x1, y1) in [
            (0, 0, 9, 6),
            (2, 1, 5, 4),
            (8, 5, 9, 6),
            (3, 3, 3, 5),
            (4, 2, 20, 20),
        ] {
            let mut direct = 0.0;
            for y in y0..y1.min(6) {
                for x in x0..x1.min(9) {
                    direct += f(y, x);
                }
            }
            assert_eq!(t.sum(x0, y0, x1, y1), direct, "{x0} {y0} {x1} {y1}");
        }
    }

    #[test]
    fn masked_area_equals_the_scene_masks_own_count() {
        use rocktrack_core::BBox;
        let mut masked = rocktrack_core::Mask::from_elem((12, 17), false);
        for y in 0..12 {
            for x in 0..17 {
                masked[[y, x]] = (x * 3 + y * 5) % 7 < 3 || y < 2;
            }
        }
        let scene = rocktrack_scene::SceneMask {
            masked,
            horizon: None,
            sky_fraction: 0.0,
        };
        let fast = MaskedArea::new(&scene);
        for (x, y, w, h) in [
            (0.0, 0.0, 17.0, 12.0),
            (3.0, 1.0, 5.0, 4.0),
            (15.0, 10.0, 6.0, 6.0),
            (-2.0, -3.0, 5.0, 5.0),
            (2.5, 1.25, 3.5, 2.0),
            (40.0, 40.0, 2.0, 2.0),
        ] {
            let b = BBox::new(x, y, w, h).unwrap();
            assert_eq!(fast.fraction(&b), scene.masked_fraction(&b), "{b:?}");
        }
        let clear = rocktrack_scene::SceneMask {
            masked: rocktrack_core::Mask::from_elem((12, 17), false),
            horizon: None,
            sky_fraction: 0.0,
        };
        let b = BBox::new(1.0, 1.0, 4.0, 4.0).unwrap();
        assert_eq!(MaskedArea::new(&clear).fraction(&b), 0.0);
    }
}
