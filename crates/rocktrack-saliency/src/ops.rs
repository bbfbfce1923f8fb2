//! Private image primitives tuned for the saliency hot path: REDUCE, half-pixel resize, the
//! fused across-scale difference and a separable quadrature-Gabor bank.
//!
//! Each reproduces an OpenCV operation to float32 rounding (spec §1.2–§1.4); the parity
//! tests against `rocktrack-pyramid` and the OpenCV references live in the test suite.

use ndarray::{Array2, ArrayView2};
use rocktrack_core::Plane;

use crate::params::{AcrossScaleInterpolation, PyramidSize};

/// Reflect-101 index (`… 2 1 | 0 1 2 … n−1 | n−2 …`), repeated as often as needed; a
/// 1-pixel axis reflects onto itself.
pub(crate) fn reflect101(i: isize, n: usize) -> usize {
    if n == 1 {
        return 0;
    }
    let period = 2 * (n as isize - 1);
    let m = i.rem_euclid(period);
    if m >= n as isize {
        (period - m) as usize
    } else {
        m as usize
    }
}

/// One REDUCE step (OpenCV `pyrDown`): `[1 4 6 4 1]/16` in y then x, reflect-101, even
/// samples kept, output `⌈h/2⌉ × ⌈w/2⌉`.
pub(crate) fn pyr_down(src: ArrayView2<'_, f32>) -> Plane {
    let (h, w) = src.dim();
    let [out] = pyr_down_fused(h, w, |y, [dst]: [&mut [f32]; 1]| {
        let row = src.row(y);
        match row.as_slice() {
            Some(r) => dst.copy_from_slice(r),
            None => dst.iter_mut().zip(row.iter()).for_each(|(d, &v)| *d = v),
        }
    });
    out
}

/// One REDUCE step with the size rule `rule`: [`pyr_down`] for `⌈n/2⌉`,
/// `rocktrack_pyramid::reduce` with the same kernel for `⌊n/2⌋`.
pub(crate) fn reduce_step(src: ArrayView2<'_, f32>, rule: PyramidSize) -> Plane {
    match rule {
        PyramidSize::Ceil => pyr_down(src),
        PyramidSize::Floor => rocktrack_pyramid::reduce(
            src,
            &rocktrack_pyramid::Kernel1d::binomial5(),
            rocktrack_pyramid::SizeRule::Floor,
        ),
    }
}

/// REDUCE of `N` planes of shape `(h, w)` whose rows are produced on demand by
/// `fill(y, rows)`: each source row is produced once (a 5-row cache), so level-0 planes that
/// are only needed for their reduction are never stored whole.
pub(crate) fn pyr_down_fused<const N: usize>(
    h: usize,
    w: usize,
    mut fill: impl FnMut(usize, [&mut [f32]; N]),
) -> [Plane; N] {
    let (oh, ow) = (h.div_ceil(2), w.div_ceil(2));
    let mut outs: [Plane; N] = std::array::from_fn(|_| Array2::<f32>::zeros((oh, ow)));
    // cache[slot][channel]: the source row `cached[slot]`; rows of one 5-row window are
    // distinct modulo 5.
    let mut cache: Vec<Vec<Vec<f32>>> = (0..5).map(|_| vec![vec![0.0f32; w]; N]).collect();
    let mut cached = [usize::MAX; 5];
    let mut tmp = vec![0.0f32; w];
    let (mut even, mut odd) = (Vec::with_capacity(w / 2 + 1), Vec::with_capacity(w / 2 + 1));
    for i in 0..oh {
        let c = 2 * i as isize;
        let rows = [-2, -1, 0, 1, 2].map(|d| reflect101(c + d, h));
        for &r in &rows {
            let slot = r % 5;
            if cached[slot] != r {
                let bufs: [&mut [f32]; N] = {
                    let mut it = cache[slot].iter_mut();
                    // Invariant: the slot holds exactly N channel rows.
                    std::array::from_fn(|_| it.next().expect("N rows").as_mut_slice())
                };
                fill(r, bufs);
                cached[slot] = r;
            }
        }
        let s = rows.map(|r| r % 5);
        for (ch, out) in outs.iter_mut().enumerate() {
            let (a, b, m, d, e) = (
                &cache[s[0]][ch],
                &cache[s[1]][ch],
                &cache[s[2]][ch],
                &cache[s[3]][ch],
                &cache[s[4]][ch],
            );
            let it = tmp.iter_mut().zip(a).zip(b).zip(m).zip(d).zip(e);
            for (((((t, &a), &b), &m), &d), &e) in it {
                *t = ((a + e) + 4.0 * (b + d) + 6.0 * m) * (1.0 / 16.0);
            }
            let mut orow = out.row_mut(i);
            // Invariant: rows of a freshly allocated plane are contiguous.
            hpass_even(
                &tmp,
                orow.as_slice_mut().expect("contiguous row"),
                &mut even,
                &mut odd,
            );
        }
    }
    outs
}

/// Horizontal `[1 4 6 4 1]/16` at the even columns of `row`, reflect-101.
fn hpass_even(row: &[f32], out: &mut [f32], even: &mut Vec<f32>, odd: &mut Vec<f32>) {
    let w = row.len();
    let tap = |c: isize| row[reflect101(c, w)];
    let at = |j: usize| {
        let c = 2 * j as isize;
        ((tap(c - 2) + tap(c + 2)) + 4.0 * (tap(c - 1) + tap(c + 1)) + 6.0 * tap(c)) * (1.0 / 16.0)
    };
    let ow = out.len();
    // Interior columns 2j − 2 ≥ 0 and 2j + 2 ≤ w − 1 read the row directly.
    let j_lo = 1.min(ow);
    let j_hi = if w >= 3 {
        ((w - 3) / 2 + 1).clamp(j_lo, ow)
    } else {
        j_lo
    };
    for (j, o) in out.iter_mut().enumerate().take(j_lo) {
        *o = at(j);
    }
    if j_hi > j_lo {
        // out[j] = (E[j−1] + E[j+1]) + 4·(O[j−1] + O[j]) + 6·E[j] with E, O the even and odd
        // samples: contiguous slices, so the loop vectorises.
        let n = j_hi - j_lo;
        even.resize(row.len().div_ceil(2), 0.0);
        odd.resize(row.len() / 2, 0.0);
        for ((e, o), pair) in even.iter_mut().zip(odd.iter_mut()).zip(row.chunks_exact(2)) {
            *e = pair[0];
            *o = pair[1];
        }
        if row.len() % 2 == 1 {
            even[row.len() / 2] = row[row.len() - 1];
        }
        let (em, e0, ep) = (&even[j_lo - 1..], &even[j_lo..], &even[j_lo + 1..]);
        let (om, o0) = (&odd[j_lo - 1..], &odd[j_lo..]);
        let it = out[j_lo..j_hi]
            .iter_mut()
            .zip(em)
            .zip(e0)
            .zip(ep)
            .zip(om)
            .zip(o0)
            .take(n);
        for (((((o, &em), &e0), &ep), &om), &o0) in it {
            *o = ((em + ep) + 4.0 * (om + o0) + 6.0 * e0) * (1.0 / 16.0);
        }
    }
    for (j, o) in out.iter_mut().enumerate().skip(j_hi) {
        *o = at(j);
    }
}

/// Sampling table of one axis: for each output index, two source indices and the weight of
/// the second (bilinear), or one index with weight 0 (nearest).
pub(crate) struct AxisMap {
    idx0: Vec<usize>,
    idx1: Vec<usize>,
    frac: Vec<f32>,
}

impl AxisMap {
    /// OpenCV `INTER_LINEAR` (`src = (dst + 0.5)·in/out − 0.5`, clamped) or `INTER_NEAREST`
    /// (`src = floor(dst·in/out)`).
    pub(crate) fn new(n_in: usize, n_out: usize, interp: AcrossScaleInterpolation) -> Self {
        let scale = n_in as f64 / n_out as f64;
        let mut idx0 = Vec::with_capacity(n_out);
        let mut idx1 = Vec::with_capacity(n_out);
        let mut frac = Vec::with_capacity(n_out);
        for d in 0..n_out {
            match interp {
                AcrossScaleInterpolation::Bilinear => {
                    let s = (d as f64 + 0.5) * scale - 0.5;
                    let (i0, f) = if s <= 0.0 {
                        (0, 0.0)
                    } else {
                        let i0 = s.floor() as usize;
                        if i0 >= n_in - 1 {
                            (n_in - 1, 0.0)
                        } else {
                            (i0, s - i0 as f64)
                        }
                    };
                    idx0.push(i0);
                    idx1.push((i0 + 1).min(n_in - 1));
                    frac.push(f as f32);
                }
                AcrossScaleInterpolation::BilinearSampleGrid => {
                    let s = (d as f64 * scale).min((n_in - 1) as f64);
                    let i0 = s.floor() as usize;
                    idx0.push(i0);
                    idx1.push((i0 + 1).min(n_in - 1));
                    frac.push((s - i0 as f64) as f32);
                }
                AcrossScaleInterpolation::Nearest => {
                    let i0 = ((d as f64 * scale).floor() as usize).min(n_in - 1);
                    idx0.push(i0);
                    idx1.push(i0);
                    frac.push(0.0);
                }
            }
        }
        Self { idx0, idx1, frac }
    }
}

/// Resizes `src` to `(h, w)` with OpenCV's `INTER_LINEAR` or `INTER_NEAREST` rule.
pub(crate) fn resize(
    src: ArrayView2<'_, f32>,
    (h, w): (usize, usize),
    interp: AcrossScaleInterpolation,
) -> Plane {
    let mut out = Array2::<f32>::zeros((h, w));
    resize_apply(src, &mut out, interp, |_, v| v);
    out
}

/// `out[y, x] = f(out[y, x], resized_src[y, x])`: resizing fused with a pointwise operation so
/// that the across-scale difference needs no intermediate plane.
///
/// Every source row is first resampled horizontally once (sources are the coarser maps, so
/// this is cheap); each output row is then one vectorisable lerp between two of them.
pub(crate) fn resize_apply(
    src: ArrayView2<'_, f32>,
    out: &mut Plane,
    interp: AcrossScaleInterpolation,
    f: impl Fn(f32, f32) -> f32,
) {
    let (h, w) = out.dim();
    let (sh, sw) = src.dim();
    let xm = AxisMap::new(sw, w, interp);
    let ym = AxisMap::new(sh, h, interp);
    // Horizontally resampled source rows, row-major `sh × w`.
    let mut rows = vec![0.0f32; sh * w];
    for (sy, dst) in rows.chunks_exact_mut(w).enumerate() {
        let r = src.row(sy);
        for (x, d) in dst.iter_mut().enumerate() {
            let (a, b, fx) = (xm.idx0[x], xm.idx1[x], xm.frac[x]);
            *d = r[a] + (r[b] - r[a]) * fx;
        }
    }
    for y in 0..h {
        let r0 = &rows[ym.idx0[y] * w..(ym.idx0[y] + 1) * w];
        let r1 = &rows[ym.idx1[y] * w..(ym.idx1[y] + 1) * w];
        let fy = ym.frac[y];
        let mut orow = out.row_mut(y);
        match orow.as_slice_mut() {
            Some(o) => {
                for ((o, &a), &b) in o.iter_mut().zip(r0).zip(r1) {
                    *o = f(*o, a + (b - a) * fy);
                }
            }
            None => {
                for ((o, &a), &b) in orow.iter_mut().zip(r0).zip(r1) {
                    *o = f(*o, a + (b - a) * fy);
                }
            }
        }
    }
}

/// A resize that is never stored: calls `f(y, row)` with each output row in order, so a
/// frame-size upsampling can be consumed row by row (spec §1.7) without a frame-size plane.
pub(crate) struct RowResizer {
    xm: AxisMap,
    ym: AxisMap,
    /// Horizontally resampled source rows, row-major `sh × w`.
    rows: Vec<f32>,
    w: usize,
}

impl RowResizer {
    pub(crate) fn new(
        src: ArrayView2<'_, f32>,
        (h, w): (usize, usize),
        interp: AcrossScaleInterpolation,
    ) -> Self {
        let (sh, sw) = src.dim();
        let xm = AxisMap::new(sw, w, interp);
        let ym = AxisMap::new(sh, h, interp);
        let mut rows = vec![0.0f32; sh * w];
        for (sy, dst) in rows.chunks_exact_mut(w).enumerate() {
            let r = src.row(sy);
            for (x, d) in dst.iter_mut().enumerate() {
                let (a, b, fx) = (xm.idx0[x], xm.idx1[x], xm.frac[x]);
                *d = r[a] + (r[b] - r[a]) * fx;
            }
        }
        Self { xm, ym, rows, w }
    }

    /// Output row `y` into `out` (`w` long).
    pub(crate) fn row(&self, y: usize, out: &mut [f32]) {
        let w = self.w;
        let (i0, i1) = (self.ym.idx0[y], self.ym.idx1[y]);
        let (r0, r1) = (
            &self.rows[i0 * w..(i0 + 1) * w],
            &self.rows[i1 * w..(i1 + 1) * w],
        );
        let fy = self.ym.frac[y];
        for ((o, &a), &b) in out.iter_mut().zip(r0).zip(r1) {
            *o = a + (b - a) * fy;
        }
        debug_assert_eq!(self.xm.idx0.len(), w);
    }
}

/// A bank of quadrature Gabor pairs (spec §1.3 realisation 2), one per orientation, applied
/// separably.
///
/// The 2-D kernel `E(x, y)·cos(2πu/T + φ)`, `u = y cosθ − x sinθ`, is the real (φ = 0) or
/// negated imaginary (φ = 90°) part of `g(y)e^{iαy cosθ} · g(x)e^{−iαx sinθ}` with `α = 2π/T`:
/// a separable complex kernel. Zero-meaning the even kernel subtracts `μ·box(src)`; the odd
/// kernel has zero mean exactly. Both are then divided by their L2 norms, so the responses
/// equal a direct 2-D correlation with the normalised kernels up to float rounding, at a
/// quarter to a third of the cost.
#[derive(Debug, Clone)]
pub(crate) struct GaborBank {
    half: usize,
    /// Real envelope `g(d)`, `d = −half ..= half` (the box filter shares its support).
    orients: Vec<GaborOrient>,
}

#[derive(Debug, Clone)]
struct GaborOrient {
    /// Horizontal complex kernel `b(dx)`; `im` is `None` when it is real.
    hx_re: Vec<f32>,
    hx_im: Option<Vec<f32>>,
    /// Vertical complex kernel `a(dy)`.
    vy_re: Vec<f32>,
    vy_im: Option<Vec<f32>>,
    /// Mean of the un-normalised even kernel.
    even_mean: f32,
    /// 1 / L2 norm of the zero-mean even and odd kernels.
    even_inv_norm: f32,
    odd_inv_norm: f32,
}

impl GaborBank {
    /// Builds the bank; `size` is odd, `period` and `sigma` positive (checked by
    /// [`crate::SaliencyParams::validate`]).
    pub(crate) fn new(period: f32, sigma: f32, size: usize, thetas_deg: &[f32]) -> Self {
        let half = size / 2;
        let n = size;
        let sigma = f64::from(sigma);
        let alpha = 2.0 * std::f64::consts::PI / f64::from(period);
        let g: Vec<f64> = (0..n)
            .map(|k| {
                let d = k as f64 - half as f64;
                (-(d * d) / (2.0 * sigma * sigma)).exp()
            })
            .collect();
        let orients = thetas_deg
            .iter()
            .map(|&theta| {
                let t = f64::from(theta).to_radians();
                let (s, c) = t.sin_cos();
                // Exact 2-D kernel statistics in f64, as the reference builds them.
                let mut sum_e = 0.0;
                let mut sum_o = 0.0;
                let mut sq_e = 0.0;
                let mut sq_o = 0.0;
                for i in 0..n {
                    for j in 0..n {
                        let (y, x) = (i as f64 - half as f64, j as f64 - half as f64);
                        let u = y * c - x * s;
                        let env = g[i] * g[j];
                        let e = env * (alpha * u).cos();
                        let o = -env * (alpha * u).sin();
                        sum_e += e;
                        sum_o += o;
                        sq_e += e * e;
                        sq_o += o * o;
                    }
                }
                let nn = (n * n) as f64;
                let mean_e = sum_e / nn;
                let mean_o = sum_o / nn;
                let norm_e = (sq_e - nn * mean_e * mean_e).max(0.0).sqrt();
                let norm_o = (sq_o - nn * mean_o * mean_o).max(0.0).sqrt();
                let is_zero = |v: &[f64]| v.iter().all(|x| x.abs() < 1e-12);
                let hx_re: Vec<f64> = (0..n)
                    .map(|j| g[j] * (-alpha * (j as f64 - half as f64) * s).cos())
                    .collect();
                let hx_im: Vec<f64> = (0..n)
                    .map(|j| g[j] * (-alpha * (j as f64 - half as f64) * s).sin())
                    .collect();
                let vy_re: Vec<f64> = (0..n)
                    .map(|i| g[i] * (alpha * (i as f64 - half as f64) * c).cos())
                    .collect();
                let vy_im: Vec<f64> = (0..n)
                    .map(|i| g[i] * (alpha * (i as f64 - half as f64) * c).sin())
                    .collect();
                let to32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
                GaborOrient {
                    hx_im: (!is_zero(&hx_im)).then(|| to32(&hx_im)),
                    hx_re: to32(&hx_re),
                    vy_im: (!is_zero(&vy_im)).then(|| to32(&vy_im)),
                    vy_re: to32(&vy_re),
                    even_mean: mean_e as f32,
                    even_inv_norm: if norm_e > 0.0 {
                        (1.0 / norm_e) as f32
                    } else {
                        0.0
                    },
                    odd_inv_norm: if norm_o > 0.0 {
                        (1.0 / norm_o) as f32
                    } else {
                        0.0
                    },
                }
            })
            .collect();
        Self { half, orients }
    }

    /// Orientation energy `|even| + |odd|` of `src` for every orientation of the bank,
    /// reflect-101 borders.
    pub(crate) fn energies(&self, src: ArrayView2<'_, f32>) -> Vec<Plane> {
        let (h, w) = src.dim();
        let r = self.half;
        let n = 2 * r + 1;
        let (ph, pw) = (h + 2 * r, w + 2 * r);
        // Reflect-101 padded copy, row-major.
        let mut pad = vec![0.0f32; ph * pw];
        for py in 0..ph {
            let sy = reflect101(py as isize - r as isize, h);
            let srow = src.row(sy);
            for px in 0..pw {
                pad[py * pw + px] = srow[reflect101(px as isize - r as isize, w)];
            }
        }
        // 9×9 (n×n) box sums for the even kernel's mean term: horizontal then vertical.
        let mut box_h = vec![0.0f32; ph * w];
        for py in 0..ph {
            let prow = &pad[py * pw..(py + 1) * pw];
            let brow = &mut box_h[py * w..(py + 1) * w];
            for k in 0..n {
                let seg = &prow[k..k + w];
                for (b, &v) in brow.iter_mut().zip(seg) {
                    *b += v;
                }
            }
        }
        let mut boxs = vec![0.0f32; h * w];
        for y in 0..h {
            let orow = &mut boxs[y * w..(y + 1) * w];
            for k in 0..n {
                let seg = &box_h[(y + k) * w..(y + k + 1) * w];
                for (o, &v) in orow.iter_mut().zip(seg) {
                    *o += v;
                }
            }
        }
        let mut hre = vec![0.0f32; ph * w];
        let mut him = vec![0.0f32; ph * w];
        let mut zre = vec![0.0f32; w];
        let mut zim = vec![0.0f32; w];
        let mut out = Vec::with_capacity(self.orients.len());
        for (idx, o) in self.orients.iter().enumerate() {
            // Orientations with the same horizontal kernel (θ and 180° − θ share sin θ) reuse
            // the horizontal pass of the previous one.
            let shared = idx > 0 && {
                let p = &self.orients[idx - 1];
                p.hx_re == o.hx_re && p.hx_im == o.hx_im
            };
            if !shared {
                horizontal(o, &pad, pw, w, &mut hre, &mut him);
            }
            let mut plane = Array2::<f32>::zeros((h, w));
            for y in 0..h {
                zre.iter_mut().for_each(|v| *v = 0.0);
                zim.iter_mut().for_each(|v| *v = 0.0);
                for k in 0..n {
                    let hr = &hre[(y + k) * w..(y + k + 1) * w];
                    let hi = &him[(y + k) * w..(y + k + 1) * w];
                    let ar = o.vy_re[k];
                    // One fused pass per tap; the imaginary parts that are identically zero
                    // (θ = 0 has a real horizontal kernel, θ = 90° a real vertical one) are
                    // skipped.
                    match (o.hx_im.is_some(), &o.vy_im) {
                        (true, Some(vy_im)) => {
                            let ai = vy_im[k];
                            let it = zre.iter_mut().zip(zim.iter_mut()).zip(hr).zip(hi);
                            for (((zr, zi), &r), &i) in it {
                                *zr += ar * r - ai * i;
                                *zi += ar * i + ai * r;
                            }
                        }
                        (true, None) => {
                            let it = zre.iter_mut().zip(zim.iter_mut()).zip(hr).zip(hi);
                            for (((zr, zi), &r), &i) in it {
                                *zr += ar * r;
                                *zi += ar * i;
                            }
                        }
                        (false, Some(vy_im)) => {
                            let ai = vy_im[k];
                            let it = zre.iter_mut().zip(zim.iter_mut()).zip(hr);
                            for ((zr, zi), &r) in it {
                                *zr += ar * r;
                                *zi += ai * r;
                            }
                        }
                        (false, None) => {
                            for (zr, &r) in zre.iter_mut().zip(hr) {
                                *zr += ar * r;
                            }
                        }
                    }
                }
                let brow = &boxs[y * w..(y + 1) * w];
                let mut orow = plane.row_mut(y);
                // Invariant: rows of a freshly allocated plane are contiguous.
                let orow = orow.as_slice_mut().expect("contiguous row");
                let it = orow.iter_mut().zip(&zre).zip(&zim).zip(brow);
                for (((out, &zr), &zi), &bx) in it {
                    let even = (zr - o.even_mean * bx) * o.even_inv_norm;
                    let odd = zi * o.odd_inv_norm;
                    *out = even.abs() + odd.abs();
                }
            }
            out.push(plane);
        }
        out
    }
}

/// Horizontal complex pass of `o` over every padded row (`pw` wide) into `hre`, `him`
/// (`w` wide).
fn horizontal(o: &GaborOrient, pad: &[f32], pw: usize, w: usize, hre: &mut [f32], him: &mut [f32]) {
    hre.iter_mut().for_each(|v| *v = 0.0);
    him.iter_mut().for_each(|v| *v = 0.0);
    for (prow, (rrow, irow)) in pad
        .chunks_exact(pw)
        .zip(hre.chunks_exact_mut(w).zip(him.chunks_exact_mut(w)))
    {
        for (k, &kr) in o.hx_re.iter().enumerate() {
            for (a, &v) in rrow.iter_mut().zip(&prow[k..k + w]) {
                *a += kr * v;
            }
        }
        if let Some(hx_im) = &o.hx_im {
            for (k, &ki) in hx_im.iter().enumerate() {
                for (a, &v) in irow.iter_mut().zip(&prow[k..k + w]) {
                    *a += ki * v;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rocktrack_pyramid as pyr;

    fn sample(h: usize, w: usize) -> Plane {
        Plane::from_shape_fn((h, w), |(y, x)| ((x * 37 + y * 91 + x * y) % 256) as f32)
    }

    fn max_abs_diff(a: &Plane, b: &Plane) -> f32 {
        assert_eq!(a.dim(), b.dim());
        a.iter()
            .zip(b.iter())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f32::max)
    }

    #[test]
    fn reflect101_repeats() {
        let got: Vec<usize> = (-5..8).map(|i| reflect101(i, 3)).collect();
        assert_eq!(got, [1, 0, 1, 2, 1, 0, 1, 2, 1, 0, 1, 2, 1]);
        assert_eq!(reflect101(-3, 1), 0);
    }

    #[test]
    fn pyr_down_matches_rocktrack_pyramid() {
        for (h, w) in [(1, 1), (1, 5), (2, 3), (7, 4), (13, 22), (48, 64)] {
            let s = sample(h, w);
            let d = max_abs_diff(&pyr_down(s.view()), &pyr::pyr_down(s.view()));
            assert!(d <= 1e-4, "{h}x{w}: {d}");
        }
    }

    #[test]
    fn resize_matches_rocktrack_pyramid() {
        for ((h, w), (oh, ow)) in [((2, 3), (7, 5)), ((5, 4), (40, 30)), ((30, 40), (480, 640))] {
            let s = sample(h, w);
            for (ours, theirs) in [
                (
                    AcrossScaleInterpolation::Bilinear,
                    pyr::Interpolation::Bilinear,
                ),
                (
                    AcrossScaleInterpolation::Nearest,
                    pyr::Interpolation::Nearest,
                ),
            ] {
                let a = resize(s.view(), (oh, ow), ours);
                let b = pyr::resize(s.view(), (oh, ow), theirs);
                let d = max_abs_diff(&a, &b);
                assert!(d <= 1e-3, "{h}x{w} -> {oh}x{ow} {ours:?}: {d}");
            }
        }
    }

    #[test]
    fn separable_gabor_bank_matches_direct_filters() {
        let thetas = [0.0f32, 45.0, 90.0, 135.0, 30.0];
        let bank = GaborBank::new(7.0, 7.0 / 3.0, 9, &thetas);
        let pairs: Vec<pyr::GaborPair> = thetas
            .iter()
            .map(|&t| pyr::GaborPair::new(&pyr::GaborParams::with_theta(t)).expect("valid"))
            .collect();
        for (h, w) in [(1, 1), (2, 3), (4, 5), (15, 20), (40, 31)] {
            let s = sample(h, w);
            let ours = bank.energies(s.view());
            let theirs = pyr::gabor_energies(s.view(), &pairs, pyr::Border::Reflect101);
            for (k, (a, b)) in ours.iter().zip(&theirs).enumerate() {
                // 2e-6 · L1 norm (≤ 9 for these kernels) · max |src| per kernel, two kernels.
                let d = max_abs_diff(a, b);
                assert!(
                    d <= 2.0 * 2e-6 * 9.0 * 255.0,
                    "{h}x{w} theta {}: {d}",
                    thetas[k]
                );
            }
        }
    }
}
