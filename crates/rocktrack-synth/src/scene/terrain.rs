//! The terrain of a [`super::Scene`]: a world-space heightfield with gradients, craters, a
//! self-shadow map and per-tile maxima, and the spatial grid of rocks. Moved out of
//! `scene.rs` unchanged.

use super::*;

/// A world-space heightfield with gradients, a terrain self-shadow map and per-tile maxima.
#[derive(Debug, Clone)]
pub(crate) struct Terrain {
    pub(crate) x0: f64,
    pub(crate) y0: f64,
    pub(crate) cell: f64,
    pub(crate) nx: usize,
    pub(crate) ny: usize,
    pub(crate) h: Vec<f32>,
    pub(crate) gx: Vec<f32>,
    pub(crate) gy: Vec<f32>,
    pub(crate) lit: Vec<f32>,
    pub(crate) hmin: f64,
    pub(crate) hmax: f64,
    pub(crate) tile: usize,
    pub(crate) ntx: usize,
    /// Max height over each tile and its 8 neighbours.
    pub(crate) tile_max: Vec<f32>,
    /// Bound on the surface slope over each tile and its 8 neighbours.
    pub(crate) tile_slope: Vec<f32>,
    pub(crate) mean: f64,
    /// Largest gradient magnitude: rays descending more steeply cross the surface once.
    pub(crate) max_slope: f64,
}

impl Terrain {
    pub(super) fn generate(
        p: &SceneParams,
        seed: u64,
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
    ) -> Terrain {
        let t = &p.terrain;
        let cell = t.cell_m;
        let nx = ((x1 - x0) / cell).ceil() as usize + 2;
        let ny = ((y1 - y0) / cell).ceil() as usize + 2;
        let relief_seed = crate::noise::mix64(seed ^ 0x7E44_A1D0);
        let mut h = vec![0f32; nx * ny];
        let (scale, rough, amp) = (
            t.relief_scale_m as f32,
            t.roughness as f32,
            t.relief_m as f32,
        );
        // The fBm sum is normalised to about unit amplitude; scale to relief_m.
        h.iter_mut().enumerate().for_each(|(i, v)| {
            let (ix, iy) = (i % nx, i / nx);
            let (x, y) = (
                (x0 + ix as f64 * cell) as f32,
                (y0 + iy as f64 * cell) as f32,
            );
            *v = amp * 1.6 * fbm2(relief_seed, x, y, scale, rough, 0.5 * cell as f32, 12);
        });
        // Craters: bowl with a raised rim and ejecta falloff.
        let mut rng = Rng::new(seed, 4);
        let area = (x1 - x0) * (y1 - y0);
        let n_craters = rng.poisson(t.crater_density_per_m2 * area);
        let (dmin, dmax) = (t.crater_diameter_min_m, t.crater_diameter_max_m);
        for _ in 0..n_craters {
            let u = rng.uniform();
            let d = 1.0 / ((1.0 - u) / (dmin * dmin) + u / (dmax * dmax)).sqrt();
            let (cx, cy) = (rng.range(x0, x1), rng.range(y0, y1));
            let r = d / 2.0;
            let depth = t.crater_depth_ratio * d;
            let rim = t.crater_rim_ratio * d;
            let reach = 2.5 * r;
            let ix0 = (((cx - reach - x0) / cell).floor().max(0.0)) as usize;
            let ix1 = ((((cx + reach - x0) / cell).ceil()) as usize).min(nx - 1);
            let iy0 = (((cy - reach - y0) / cell).floor().max(0.0)) as usize;
            let iy1 = ((((cy + reach - y0) / cell).ceil()) as usize).min(ny - 1);
            for iy in iy0..=iy1 {
                for ix in ix0..=ix1 {
                    let (x, y) = (x0 + ix as f64 * cell, y0 + iy as f64 * cell);
                    let q = (x - cx).hypot(y - cy) / r;
                    let dz = if q < 1.0 {
                        rim - (depth + rim) * (1.0 - q * q) * (1.0 - 0.3 * q * q)
                    } else if q < 2.5 {
                        rim * ((1.0 / q).powi(3) - (0.4f64).powi(3) * (q - 1.0) / 1.5).max(0.0)
                    } else {
                        0.0
                    };
                    h[iy * nx + ix] += dz as f32;
                }
            }
        }
        let mean = h.iter().map(|&v| v as f64).sum::<f64>() / h.len() as f64;
        let idx = |ix: usize, iy: usize| iy * nx + ix;
        let mut gx = vec![0f32; nx * ny];
        let mut gy = vec![0f32; nx * ny];
        for iy in 0..ny {
            for ix in 0..nx {
                let (xa, xb) = (ix.saturating_sub(1), (ix + 1).min(nx - 1));
                let (ya, yb) = (iy.saturating_sub(1), (iy + 1).min(ny - 1));
                gx[idx(ix, iy)] =
                    (h[idx(xb, iy)] - h[idx(xa, iy)]) / ((xb - xa) as f64 * cell) as f32;
                gy[idx(ix, iy)] =
                    (h[idx(ix, yb)] - h[idx(ix, ya)]) / ((yb - ya) as f64 * cell) as f32;
            }
        }
        let hmin = h.iter().copied().fold(f32::MAX, f32::min) as f64;
        let hmax = h.iter().copied().fold(f32::MIN, f32::max) as f64;
        let tile = 16;
        let ntx = nx.div_ceil(tile);
        let nty = ny.div_ceil(tile);
        let mut own = vec![f32::MIN; ntx * nty];
        for iy in 0..ny {
            for ix in 0..nx {
                let k = (iy / tile) * ntx + ix / tile;
                own[k] = own[k].max(h[idx(ix, iy)]);
            }
        }
        let mut tile_max = vec![f32::MIN; ntx * nty];
        for ty in 0..nty {
            for tx in 0..ntx {
                let mut m = f32::MIN;
                for dy in ty.saturating_sub(1)..=(ty + 1).min(nty - 1) {
                    for dx in tx.saturating_sub(1)..=(tx + 1).min(ntx - 1) {
                        m = m.max(own[dy * ntx + dx]);
                    }
                }
                tile_max[ty * ntx + tx] = m;
            }
        }
        // Per-tile bound on the bilinear surface's slope (forward differences), maximised over
        // the 3 × 3 tile neighbourhood like `tile_max`.
        let mut own_slope = vec![0f32; ntx * nty];
        for iy in 0..ny - 1 {
            for ix in 0..nx - 1 {
                let k = (iy / tile) * ntx + ix / tile;
                let sx = (h[idx(ix + 1, iy)] - h[idx(ix, iy)])
                    .abs()
                    .max((h[idx(ix + 1, iy + 1)] - h[idx(ix, iy + 1)]).abs());
                let sy = (h[idx(ix, iy + 1)] - h[idx(ix, iy)])
                    .abs()
                    .max((h[idx(ix + 1, iy + 1)] - h[idx(ix + 1, iy)]).abs());
                own_slope[k] = own_slope[k].max(sx.hypot(sy) / cell as f32);
            }
        }
        let mut tile_slope = vec![0f32; ntx * nty];
        for ty in 0..nty {
            for tx in 0..ntx {
                let mut m = 0f32;
                for dy in ty.saturating_sub(1)..=(ty + 1).min(nty - 1) {
                    for dx in tx.saturating_sub(1)..=(tx + 1).min(ntx - 1) {
                        m = m.max(own_slope[dy * ntx + dx]);
                    }
                }
                tile_slope[ty * ntx + tx] = 1.2 * m;
            }
        }
        let max_slope = gx
            .iter()
            .zip(&gy)
            .map(|(a, b)| a.hypot(*b))
            .fold(0f32, f32::max) as f64;
        Terrain {
            x0,
            y0,
            cell,
            nx,
            ny,
            h,
            gx,
            gy,
            lit: Vec::new(),
            hmin,
            hmax,
            tile,
            ntx,
            tile_max,
            tile_slope,
            mean,
            max_slope,
        }
    }

    /// Adds the self-shadow map: a cell is dark when the heightfield blocks the sun.
    pub(super) fn with_self_shadow(mut self, sun: V3) -> Terrain {
        let horiz = (sun[0] * sun[0] + sun[1] * sun[1]).sqrt().max(1e-9);
        let (ux, uy) = (sun[0] / horiz, sun[1] / horiz);
        let slope = sun[2] / horiz;
        let relief = self.hmax - self.hmin;
        let max_len = (relief / slope.max(1e-3)).min(50.0);
        let step = self.cell;
        let n_steps = (max_len / step).ceil() as usize;
        let mut lit = vec![1f32; self.nx * self.ny];
        let band = 0.5 * self.cell * slope.max(0.2);
        if relief > 0.0 {
            for iy in 0..self.ny {
                for ix in 0..self.nx {
                    let z0 = self.h[iy * self.nx + ix] as f64;
                    let (x, y) = (
                        self.x0 + ix as f64 * self.cell,
                        self.y0 + iy as f64 * self.cell,
                    );
                    // Soft edge: the light fraction falls from 1 to 0 as the highest
                    // blocker rises through one cell-sized band above the sun ray.
                    let mut excess = f64::MIN;
                    for s in 1..=n_steps {
                        let l = s as f64 * step;
                        let zr = z0 + l * slope;
                        if zr > self.hmax {
                            break;
                        }
                        excess = excess.max(self.height(x + ux * l, y + uy * l) - zr);
                        if excess > band {
                            break;
                        }
                    }
                    lit[iy * self.nx + ix] = (0.5 - excess / band).clamp(0.0, 1.0) as f32;
                }
            }
        }
        self.lit = lit;
        self
    }

    #[inline]
    fn coords(&self, x: f64, y: f64) -> (usize, usize, f32, f32) {
        let fx = ((x - self.x0) / self.cell).clamp(0.0, (self.nx - 2) as f64);
        let fy = ((y - self.y0) / self.cell).clamp(0.0, (self.ny - 2) as f64);
        let (ix, iy) = (fx as usize, fy as usize);
        (
            ix.min(self.nx - 2),
            iy.min(self.ny - 2),
            (fx - ix as f64) as f32,
            (fy - iy as f64) as f32,
        )
    }

    #[inline]
    fn bilinear(&self, v: &[f32], ix: usize, iy: usize, tx: f32, ty: f32) -> f32 {
        let i = iy * self.nx + ix;
        let a = v[i] + (v[i + 1] - v[i]) * tx;
        let b = v[i + self.nx] + (v[i + self.nx + 1] - v[i + self.nx]) * tx;
        a + (b - a) * ty
    }

    /// Height at `(x, y)`.
    #[inline]
    pub(crate) fn height(&self, x: f64, y: f64) -> f64 {
        let (ix, iy, tx, ty) = self.coords(x, y);
        self.bilinear(&self.h, ix, iy, tx, ty) as f64
    }

    /// Unit normal at `(x, y)`.
    #[inline]
    pub(crate) fn normal(&self, x: f64, y: f64) -> V3 {
        let (ix, iy, tx, ty) = self.coords(x, y);
        let gx = self.bilinear(&self.gx, ix, iy, tx, ty) as f64;
        let gy = self.bilinear(&self.gy, ix, iy, tx, ty) as f64;
        normalize([-gx, -gy, 1.0])
    }

    /// Fraction of direct light not blocked by the heightfield, in [0, 1].
    #[inline]
    pub(crate) fn lit(&self, x: f64, y: f64) -> f64 {
        let (ix, iy, tx, ty) = self.coords(x, y);
        self.bilinear(&self.lit, ix, iy, tx, ty) as f64
    }

    /// Max height within one tile width of `(x, y)`.
    #[inline]
    fn local_max(&self, x: f64, y: f64) -> (f64, f64) {
        let fx = ((x - self.x0) / self.cell).clamp(0.0, (self.nx - 1) as f64) as usize;
        let fy = ((y - self.y0) / self.cell).clamp(0.0, (self.ny - 1) as f64) as usize;
        let k = (fy / self.tile) * self.ntx + fx / self.tile;
        (self.tile_max[k] as f64, self.tile_slope[k] as f64)
    }

    /// First intersection of the ray `o + t d` (unit `d`) with the heightfield for
    /// `t < t_max`. `pixel_angle` sets the fine step (one pixel footprint).
    pub(crate) fn march(&self, o: V3, d: V3, t_max: f64, pixel_angle: f64) -> Option<f64> {
        if d[2] >= -1e-9 {
            return None;
        }
        let dz = -d[2];
        let t_enter = ((o[2] - self.hmax) / dz).max(0.0);
        let t_exit = ((o[2] - self.hmin) / dz).min(t_max);
        if t_enter >= t_exit {
            return None;
        }
        let dxy = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-9);
        let reach = self.tile as f64 * self.cell / dxy;
        let f = |t: f64| o[2] + d[2] * t - self.height(o[0] + d[0] * t, o[1] + d[1] * t);
        // A ray steeper than every terrain slope crosses the surface exactly once, and the
        // fixed-point iteration t ← (o_z − h(t)) / d_z contracts with factor
        // slope · d_xy / d_z < 1: a few iterations replace the march.
        let contraction = self.max_slope * dxy / dz;
        if contraction < 0.5 {
            if t_exit < (o[2] - self.hmin) / dz && f(t_exit) > 0.0 {
                return None;
            }
            let mut t = (o[2] - self.mean) / dz;
            for _ in 0..8 {
                let t_new = (o[2] - self.height(o[0] + d[0] * t, o[1] + d[1] * t)) / dz;
                let done = (t_new - t).abs() < 1e-5 * t_new.max(1e-3);
                t = t_new;
                if done {
                    break;
                }
            }
            return (t < t_max).then_some(t.max(0.0));
        }
        let mut t = t_enter;
        let mut f_prev = f(t);
        if f_prev <= 0.0 {
            return Some(t);
        }
        while t < t_exit {
            let (x, y, z) = (o[0] + d[0] * t, o[1] + d[1] * t, o[2] + d[2] * t);
            // Steps of about 1.5 pixel footprints; thinner occluders may be missed.
            let fine = (self.cell / dxy).max(1.5 * t * pixel_angle);
            let (local_max, local_slope) = self.local_max(x, y);
            let gap = z - local_max;
            if gap > 0.0 {
                let skip = (gap / dz).min(reach);
                if skip > fine {
                    t += skip;
                    f_prev = f(t.min(t_exit));
                    continue;
                }
            }
            // Within one tile of here the ray is steeper than the surface, so f is monotone
            // and has at most one root in [t, t + reach]: find it by fixed-point iteration,
            // falling back to marching if the iterate leaves the neighbourhood.
            if local_slope * dxy / dz < 0.5 {
                let limit = (t + reach).min(t_exit);
                let mut tk = t;
                let mut found = None;
                for _ in 0..10 {
                    let tn = (o[2] - self.height(o[0] + d[0] * tk, o[1] + d[1] * tk)) / dz;
                    if tn > limit {
                        break;
                    }
                    if (tn - tk).abs() < 1e-5 * tn.max(1e-3) {
                        found = Some(tn);
                        break;
                    }
                    tk = tn;
                }
                if let Some(th) = found {
                    return (th < t_max).then_some(th);
                }
            }
            let t_new = (t + fine).min(t_exit);
            let f_new = f(t_new);
            if f_new <= 0.0 {
                // Bisection, then a final secant step.
                let (mut a, mut b, mut fa, mut fb) = (t, t_new, f_prev, f_new);
                for _ in 0..3 {
                    let m = 0.5 * (a + b);
                    let fm = f(m);
                    if fm > 0.0 {
                        a = m;
                        fa = fm;
                    } else {
                        b = m;
                        fb = fm;
                    }
                }
                let denom = fa - fb;
                return Some(if denom > 0.0 {
                    a + (b - a) * fa / denom
                } else {
                    b
                });
            }
            if t_new >= t_exit {
                break;
            }
            t = t_new;
            f_prev = f_new;
        }
        None
    }
}

/// A uniform world grid listing, per cell, the bodies that may shadow or darken (contact
/// occlusion) points in it.
#[derive(Debug, Clone)]
pub(crate) struct CellGrid {
    x0: f64,
    y0: f64,
    cell: f64,
    nx: usize,
    ny: usize,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl CellGrid {
    pub(super) fn build(bodies: &[Body], terrain: &Terrain, sun: V3, bounds: [f64; 4]) -> CellGrid {
        let [x0, y0, x1, y1] = bounds;
        let area = (x1 - x0) * (y1 - y0);
        let cell = (area / (bodies.len().max(1) as f64))
            .sqrt()
            .clamp(4.0 * terrain.cell, 2.0);
        let nx = ((x1 - x0) / cell).ceil() as usize + 1;
        let ny = ((y1 - y0) / cell).ceil() as usize + 1;
        let horiz = (sun[0] * sun[0] + sun[1] * sun[1]).sqrt().max(1e-9);
        let (ux, uy) = (sun[0] / horiz, sun[1] / horiz);
        let slope = sun[2] / horiz;
        let mut lists: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
        for (k, b) in bodies.iter().enumerate() {
            let top = b.centre[2] + b.bound_r - terrain.hmin;
            let len = (top / slope.max(1e-3)).min(20.0);
            let r = b.bound_r * 1.6;
            let (ex, ey) = (b.centre[0] - ux * len, b.centre[1] - uy * len);
            let (bx0, bx1) = (b.centre[0].min(ex) - r, b.centre[0].max(ex) + r);
            let (by0, by1) = (b.centre[1].min(ey) - r, b.centre[1].max(ey) + r);
            let cx0 = (((bx0 - x0) / cell).floor().max(0.0) as usize).min(nx - 1);
            let cx1 = (((bx1 - x0) / cell).floor().max(0.0) as usize).min(nx - 1);
            let cy0 = (((by0 - y0) / cell).floor().max(0.0) as usize).min(ny - 1);
            let cy1 = (((by1 - y0) / cell).floor().max(0.0) as usize).min(ny - 1);
            for cy in cy0..=cy1 {
                for cx in cx0..=cx1 {
                    // Keep only cells within r of the shadow capsule's axis.
                    let (qx, qy) = (x0 + (cx as f64 + 0.5) * cell, y0 + (cy as f64 + 0.5) * cell);
                    let (vx, vy) = (ex - b.centre[0], ey - b.centre[1]);
                    let l2 = vx * vx + vy * vy;
                    let s = if l2 > 0.0 {
                        (((qx - b.centre[0]) * vx + (qy - b.centre[1]) * vy) / l2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let dist = (qx - b.centre[0] - s * vx).hypot(qy - b.centre[1] - s * vy);
                    if dist <= r + cell * std::f64::consts::FRAC_1_SQRT_2 {
                        lists[cy * nx + cx].push(k as u32);
                    }
                }
            }
        }
        let mut start = Vec::with_capacity(nx * ny + 1);
        let mut items = Vec::new();
        for l in &lists {
            start.push(items.len() as u32);
            items.extend_from_slice(l);
        }
        start.push(items.len() as u32);
        CellGrid {
            x0,
            y0,
            cell,
            nx,
            ny,
            start,
            items,
        }
    }

    /// Bodies listed for the cell containing `(x, y)`.
    #[inline]
    pub(crate) fn at(&self, x: f64, y: f64) -> &[u32] {
        let cx = ((x - self.x0) / self.cell).floor();
        let cy = ((y - self.y0) / self.cell).floor();
        if cx < 0.0 || cy < 0.0 || cx >= self.nx as f64 || cy >= self.ny as f64 {
            return &[];
        }
        let k = cy as usize * self.nx + cx as usize;
        &self.items[self.start[k] as usize..self.start[k + 1] as usize]
    }
}
