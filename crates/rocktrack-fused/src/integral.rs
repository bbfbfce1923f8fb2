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
        let stride = width + 1;
        let mut data = vec![0.0; (height + 1) * stride];
        for (y, row_values) in values.chunks_exact(width.max(1)).enumerate().take(height) {
            let (above, below) = data.split_at_mut((y + 1) * stride);
            let above = &above[y * stride..];
            let below = &mut below[..stride];
            let mut row = 0.0;
            for x in 0..width {
                row += row_values[x];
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
}
