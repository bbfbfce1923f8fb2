//! Gabor quadrature pairs and orientation energy, spec §1.3 realisation 2 (the DEFAULT):
//! SaliencyToolbox `makeGaborFilter.m` / iNVT `GaborPyrBuilder(θ, 7, 1, 9)` numbers, the
//! "oriented Gabor pyramids" of Itti, Koch & Niebur 1998.
//!
//! Kernel (rows `y = -r..=r`, columns `x = -r..=r`, `r = size / 2`):
//! `g(x, y) = exp(-(x² + y²) / (2σ²)) · cos(2π u / period + phase)`, `u = y cos θ − x sin θ`
//! (θ is the bar orientation, 0° = horizontal bars), then the mean is subtracted and the
//! kernel divided by its L2 norm. Phase 0 gives the even kernel, 90° the odd one. This is
//! exactly `filter.json`'s `meta.gabor` definition.
//!
//! Speed: the raw kernel is a sum of two separable products,
//! `cos(ωyc + φ − ωxs) = cos(ωyc + φ) cos(ωxs) + sin(ωyc + φ) sin(ωxs)` (ω = 2π/period,
//! c = cos θ, s = sin θ), and the mean is a constant (separable) box kernel, so the energy is
//! computed from 1-D passes. [`gabor_energies`] shares every pass that several kernels have
//! in common: the box, x factors that are equal (θ = 45° and 135° have the same ones) and
//! products that are equal up to sign (the y factors of 45° and 135° are equal or opposite,
//! since sines and cosines are evaluated on exactly mirrored angles). Factors that vanish
//! exactly (θ = 0° and 90°) are skipped. The result equals [`filter_2d`](crate::filter_2d)
//! with the pair's kernels up to `f32` rounding (tested against both).

use std::sync::Mutex;

use ndarray::{Array2, ArrayView2};
use rayon::prelude::*;
use rocktrack_core::Plane;

use crate::convolve::{
    PAR_MIN_SAMPLES, as_slice, collect_rows, contiguous, pad_row, plane_from_vec, row_border,
};
use crate::lanes::{
    AddKernel, Adder, LANES, PlainAdd, RowGroup, Taps, correlate_rows_grouped, dispatch_add,
    row_groups,
};
use crate::{Border, Kernel2d, PyramidError};

/// Parameters of one Gabor pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaborParams {
    /// Carrier period in pixels (spec DEFAULT 7).
    pub period: f32,
    /// Standard deviation of the isotropic Gaussian envelope in pixels (DEFAULT 7/3).
    pub sigma: f32,
    /// Bar orientation in degrees, 0 = horizontal bars, counter-clockwise on screen is
    /// increasing θ as defined by `u = y cos θ − x sin θ` with y down.
    pub theta_deg: f32,
    /// Kernel side in pixels, odd (DEFAULT 9).
    pub size: usize,
}

impl GaborParams {
    /// The spec DEFAULT (§1.3 item 2, §5.1) at orientation `theta_deg`: period 7, σ = 7/3,
    /// 9×9.
    pub fn with_theta(theta_deg: f32) -> Self {
        Self {
            period: 7.0,
            sigma: 7.0 / 3.0,
            theta_deg,
            size: 9,
        }
    }
}

impl Default for GaborParams {
    /// [`GaborParams::with_theta`]`(0.0)`.
    fn default() -> Self {
        Self::with_theta(0.0)
    }
}

/// An even (phase 0°) and odd (phase 90°) Gabor kernel, each zero-mean and of unit L2 norm
/// (in `f64`, then rounded to `f32`), with their separable decomposition for fast filtering.
#[derive(Debug, Clone, PartialEq)]
pub struct GaborPair {
    params: GaborParams,
    even: Kernel2d,
    odd: Kernel2d,
    sep: Separable,
}

/// The raw separable terms of both kernels and their normalisation, in `f32`.
#[derive(Debug, Clone, PartialEq)]
struct Separable {
    /// Per phase (even, odd): the non-vanishing terms `(y factor, x factor)` of the raw kernel.
    terms: [Vec<(Vec<f32>, Vec<f32>)>; 2],
    /// Per phase: `1 / norm`, the weight of every raw term.
    inv_norm: [f32; 2],
    /// Per phase: `−mean / norm`, the weight of the box (all-ones) filter.
    box_coeff: [f32; 2],
}

impl GaborPair {
    /// Builds the pair for `p`.
    ///
    /// # Errors
    /// [`PyramidError::InvalidParameter`] for a non-positive or non-finite `period` or `sigma`,
    /// a non-finite `theta_deg`, or an even or zero `size`; [`PyramidError::DegenerateGabor`]
    /// when a kernel is zero after mean subtraction (for example `size = 1`).
    pub fn new(p: &GaborParams) -> Result<Self, PyramidError> {
        check_positive("period", p.period)?;
        check_positive("sigma", p.sigma)?;
        if !p.theta_deg.is_finite() {
            return Err(PyramidError::InvalidParameter {
                name: "theta_deg",
                value: f64::from(p.theta_deg),
                reason: "must be finite",
            });
        }
        if p.size.is_multiple_of(2) {
            return Err(PyramidError::InvalidParameter {
                name: "size",
                value: p.size as f64,
                reason: "must be odd and >= 1",
            });
        }
        let factors = Factors::new(p);
        let even = factors.kernel(0, p)?;
        let odd = factors.kernel(1, p)?;
        let sep = factors.separable(&even, &odd);
        Ok(Self {
            params: *p,
            even: even.kernel,
            odd: odd.kernel,
            sep,
        })
    }

    /// The parameters the pair was built from.
    pub fn params(&self) -> &GaborParams {
        &self.params
    }

    /// The even (cosine, phase 0°) kernel.
    pub fn even(&self) -> &Kernel2d {
        &self.even
    }

    /// The odd (sine, phase 90°) kernel.
    pub fn odd(&self) -> &Kernel2d {
        &self.odd
    }
}

/// Orientation energy `|src ⋆ even| + |src ⋆ odd|` (⋆ = correlation, OpenCV `filter2D`
/// semantics, `border` outside the image), spec §1.3 item 2. Output shape = input shape.
pub fn gabor_energy(src: ArrayView2<'_, f32>, pair: &GaborPair, border: Border) -> Plane {
    gabor_energies(src, std::slice::from_ref(pair), border)
        .pop()
        // Invariant: one pair in, one plane out.
        .expect("one energy map per pair")
}

/// [`gabor_energy`] for several pairs on one plane, sharing the 1-D passes they have in
/// common; one output per pair, in order.
///
/// The shared-pass plan is built for this call; a caller that filters many planes with the
/// same pairs keeps it in an [`OrientationBank`](crate::OrientationBank) instead
/// ([`OrientationBank::gabor_energies`](crate::OrientationBank::gabor_energies)): no state is
/// kept between calls.
pub fn gabor_energies(src: ArrayView2<'_, f32>, pairs: &[GaborPair], border: Border) -> Vec<Plane> {
    GaborPlan::new(pairs).energies(src, border)
}

/// The shared 1-D passes of a set of Gabor pairs, built once (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct GaborPlan {
    /// Distinct x factors; each is one x pass.
    x: Vec<Taps>,
    /// How the x passes share sweeps over the rows.
    x_groups: Vec<RowGroup>,
    /// Largest radius of the y factors: the border rows of every x plane.
    y_radius: usize,
    /// Distinct products `(x factor index, y factor)`; each is one y pass.
    products: Vec<(usize, Taps)>,
    /// Per pair, per phase: `(product index, weight)`, summed in this order.
    combos: Vec<[Vec<(usize, f32)>; 2]>,
    /// The combines in run order: every pair once, mirrored pairs together.
    combine_steps: Vec<CombineStep>,
    /// The y passes in run order: one product, or a symmetric and an antisymmetric product
    /// on the same x plane swept together (the values of two separate passes, up to the sign
    /// of a zero: see [`crate::lanes::dot_rows_sym_anti`]).
    passes: Vec<Pass>,
    /// Buffers of finished calls, reused by the next ones (see [`ScratchPool`]).
    scratch: ScratchPool,
}

/// One y pass of [`GaborPlan`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Pass {
    Single(usize),
    /// `(symmetric product, antisymmetric product)`, both 9 taps on one x plane.
    Pair(usize, usize),
}

/// Pairs the products that [`crate::lanes::dot_rows_sym_anti`] can sweep together.
fn plan_passes(products: &[(usize, Taps)]) -> Vec<Pass> {
    let nine = |t: &Taps| t.len() == 9;
    let mut used = vec![false; products.len()];
    let mut passes = Vec::with_capacity(products.len());
    for (i, (xi, ti)) in products.iter().enumerate() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let partner = products.iter().enumerate().position(|(j, (xj, tj))| {
            !used[j]
                && xj == xi
                && nine(ti)
                && nine(tj)
                && matches!(
                    (ti, tj),
                    (Taps::Symmetric { .. }, Taps::Antisymmetric { .. })
                        | (Taps::Antisymmetric { .. }, Taps::Symmetric { .. })
                )
        });
        passes.push(match partner {
            Some(j) => {
                used[j] = true;
                if matches!(ti, Taps::Symmetric { .. }) {
                    Pass::Pair(i, j)
                } else {
                    Pass::Pair(j, i)
                }
            }
            None => Pass::Single(i),
        });
    }
    passes
}

/// One combine step of [`GaborPlan`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CombineStep {
    /// One pair ([`combine`]).
    Single(usize),
    /// Two mirrored pairs, the first before the second in the pair list
    /// ([`combine_mirror`]).
    Mirror(usize, usize),
}

/// Most even terms of a [`CombineStep::Mirror`].
const MAX_MIRROR_TERMS: usize = 3;

/// Pairs the combines that [`combine_mirror`] can run together: those of θ and 180° − θ,
/// whose even sums have the same terms but for the sign of the last weight (the y factor
/// `G sin(ωy cos θ)` changes sign, the x factors stay), and whose odd sums of two terms
/// differ in the sign of the first weight. Everything else is combined alone.
fn plan_combines(combos: &[[Vec<(usize, f32)>; 2]]) -> Vec<CombineStep> {
    let same = |a: &(usize, f32), b: &(usize, f32)| a.0 == b.0 && a.1.to_bits() == b.1.to_bits();
    let negated =
        |a: &(usize, f32), b: &(usize, f32)| a.0 == b.0 && a.1.to_bits() == (-b.1).to_bits();
    let mirrored = |a: &[Vec<(usize, f32)>; 2], b: &[Vec<(usize, f32)>; 2]| {
        let ((ea, da), (eb, db)) = ((&a[0], &a[1]), (&b[0], &b[1]));
        let n = ea.len();
        (1..=MAX_MIRROR_TERMS).contains(&n)
            && eb.len() == n
            && ea[..n - 1]
                .iter()
                .zip(&eb[..n - 1])
                .all(|(x, y)| same(x, y))
            && negated(&ea[n - 1], &eb[n - 1])
            && da.len() == 2
            && db.len() == 2
            && negated(&da[0], &db[0])
            && same(&da[1], &db[1])
    };
    let mut used = vec![false; combos.len()];
    let mut steps = Vec::with_capacity(combos.len());
    for i in 0..combos.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let partner = (i + 1..combos.len()).find(|&j| !used[j] && mirrored(&combos[i], &combos[j]));
        steps.push(match partner {
            Some(j) => {
                used[j] = true;
                CombineStep::Mirror(i, j)
            }
            None => CombineStep::Single(i),
        });
    }
    steps
}

impl GaborPlan {
    pub(crate) fn new(pairs: &[GaborPair]) -> Self {
        let mut x_taps: Vec<Vec<f32>> = Vec::new();
        let mut products: Vec<(usize, Vec<f32>)> = Vec::new();
        let mut intern_x = |v: &[f32]| match x_taps.iter().position(|t| t.as_slice() == v) {
            Some(i) => i,
            None => {
                x_taps.push(v.to_vec());
                x_taps.len() - 1
            }
        };
        let mut combos = Vec::with_capacity(pairs.len());
        for pair in pairs {
            let sep = &pair.sep;
            let n = pair.params.size;
            let ones = vec![1.0f32; n];
            let combo = [0, 1].map(|p| {
                let mut list = Vec::new();
                let mut add = |xi: usize, y: &[f32], weight: f32| {
                    let neg: Vec<f32> = y.iter().map(|v| -v).collect();
                    let found = products.iter().enumerate().find_map(|(j, (pxi, py))| {
                        if *pxi != xi {
                            None
                        } else if py.as_slice() == y {
                            Some((j, weight))
                        } else if py == &neg {
                            Some((j, -weight))
                        } else {
                            None
                        }
                    });
                    list.push(found.unwrap_or_else(|| {
                        products.push((xi, y.to_vec()));
                        (products.len() - 1, weight)
                    }));
                };
                // The mean of a kernel that is zero-mean in exact arithmetic (the odd kernels)
                // comes out near 1e-18 of its peak: below f32 resolution, so no box pass.
                if sep.box_coeff[p].abs() > 1e-9 * sep.inv_norm[p] {
                    let box_x = intern_x(&ones);
                    add(box_x, &ones, sep.box_coeff[p]);
                }
                for (y, x) in &sep.terms[p] {
                    let xi = intern_x(x);
                    add(xi, y, sep.inv_norm[p]);
                }
                list
            });
            combos.push(combo);
        }
        let products: Vec<(usize, Taps)> =
            products.iter().map(|(xi, y)| (*xi, Taps::new(y))).collect();
        let x: Vec<Taps> = x_taps.iter().map(|t| Taps::new(t)).collect();
        Self {
            x_groups: row_groups(&x),
            y_radius: products.iter().map(|(_, t)| t.len() / 2).max().unwrap_or(0),
            x,
            passes: plan_passes(&products),
            products,
            combine_steps: plan_combines(&combos),
            combos,
            scratch: ScratchPool::default(),
        }
    }

    /// One energy map per pair, in order.
    pub(crate) fn energies(&self, src: ArrayView2<'_, f32>, border: Border) -> Vec<Plane> {
        let (h, w) = src.dim();
        let n_pairs = self.combos.len();
        if h == 0 || w == 0 {
            return (0..n_pairs).map(|_| Plane::zeros((h, w))).collect();
        }
        let src = contiguous(src);
        let s = as_slice(&src);
        let x_parallel =
            h * w.next_multiple_of(LANES) >= PAR_MIN_SAMPLES && rayon::current_num_threads() > 1;
        let parallel = h * w * n_pairs >= PAR_MIN_SAMPLES && rayon::current_num_threads() > 1;
        let mut scratch = self.scratch.take();
        let planes = if x_parallel || parallel {
            self.energies_body(
                s,
                h,
                w,
                border,
                x_parallel,
                parallel,
                &mut scratch,
                PlainAdd,
            )
        } else {
            // One thread: the whole computation through a runtime dispatch (AVX-512 or AVX2
            // when the CPU has it, with part of the sums on the FMA ports; the same operations
            // in the same order either way).
            dispatch_add(SerialEnergies {
                plan: self,
                s,
                h,
                w,
                border,
                scratch: &mut scratch,
            })
        };
        self.scratch.give_back(scratch);
        planes
            .into_iter()
            .map(|p| plane_from_vec(h, w, p))
            .collect()
    }

    /// The body of [`Self::energies`] on the row-major `(h, w)` plane `s`: the x passes (in
    /// parallel over the kernels if `x_parallel`), then the rows (in parallel if `parallel`),
    /// with the internal buffers of `scratch`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn energies_body<A: Adder>(
        &self,
        s: &[f32],
        h: usize,
        w: usize,
        border: Border,
        x_parallel: bool,
        parallel: bool,
        scratch: &mut Scratch,
        add: A,
    ) -> Vec<Vec<f32>> {
        let n_pairs = self.combos.len();
        // Internal rows have a pitch rounded up to whole blocks, so every pass runs in full
        // vectorised blocks; the samples past `w` are finite filler that no output reads.
        let pitch = w.next_multiple_of(LANES);
        let r = self.y_radius;
        let Scratch {
            x_planes,
            padded,
            prods,
        } = scratch;
        let x = XPasses {
            taps: &self.x,
            groups: &self.x_groups,
            border,
            r_y: r,
        };
        x.run(s, h, w, pitch, x_parallel, x_planes, padded, add);
        let ctx = RowPasses {
            plan: self,
            x_planes,
            pitch,
            r,
        };
        let n_products = self.products.len();
        let new_prods =
            || -> Vec<Vec<f32>> { (0..n_products).map(|_| vec![0.0f32; pitch]).collect() };
        if parallel {
            let mut planes: Vec<Vec<f32>> = (0..n_pairs).map(|_| vec![0.0f32; h * w]).collect();
            // Row y of every output plane, so rows can be processed independently.
            let mut rows_by_y: Vec<Vec<&mut [f32]>> =
                (0..h).map(|_| Vec::with_capacity(n_pairs)).collect();
            for plane in planes.iter_mut() {
                for (y, row) in plane.chunks_exact_mut(w).enumerate() {
                    rows_by_y[y].push(row);
                }
            }
            rows_by_y.par_iter_mut().enumerate().for_each_init(
                new_prods,
                |prods, (y, out_rows)| {
                    ctx.products_of_strip(y, 1, prods, add);
                    self.combine_all(prods, 0, out_rows, 0, w);
                },
            );
            drop(rows_by_y);
            planes
        } else {
            // Rows appended one by one: no zero-fill of planes that are overwritten.
            let mut planes: Vec<Vec<f32>> =
                (0..n_pairs).map(|_| Vec::with_capacity(h * w)).collect();
            // The rows go in strips of up to `strip` rows (see
            // [`RowPasses::products_of_strip`]).
            let strip = (STRIP_SAMPLES / pitch).max(1);
            // Every product sample is overwritten before it is read: only buffers that grow
            // since the last call (a larger level) are zero-filled, and only in their new part.
            prods.resize_with(n_products, Vec::new);
            for row in prods.iter_mut() {
                if row.len() < strip * pitch {
                    row.resize(strip * pitch, 0.0);
                }
            }
            let mut y = 0;
            while y < h {
                let n = strip.min(h - y);
                ctx.products_of_strip(y, n, prods, add);
                if w == pitch {
                    // The strip's product rows and output rows have the same layout: the
                    // strip's outputs are appended in one go.
                    self.append_all(prods, &mut planes, n * w);
                } else {
                    for plane in planes.iter_mut() {
                        // Zero-filling a few rows (hot in cache) is cheaper than the whole
                        // plane; row by row, each fill stays a short vector loop (a strip's
                        // fill at once was a `rep stosb`, 330k steps per frame under callgrind
                        // and no faster).
                        for k in 1..=n {
                            plane.resize((y + k) * w, 0.0);
                        }
                    }
                    for k in 0..n {
                        self.combine_all(prods, k * pitch, &mut planes, (y + k) * w, w);
                    }
                }
                y += n;
            }
            planes
        }
    }

    /// [`Self::combine_all`] of the first `len` product samples, appended to the planes
    /// `outs`. The pairs of two even terms and one odd term (θ = 0° and 90° of the default
    /// set) are appended as they are formed ([`combine_append`]: zero-filling the outputs
    /// before writing them was a tenth of the time of the largest level); the others are
    /// zero-filled first, then combined.
    #[inline(always)]
    fn append_all(&self, prods: &[Vec<f32>], outs: &mut [Vec<f32>], len: usize) {
        for step in &self.combine_steps {
            match *step {
                CombineStep::Single(i)
                    if self.combos[i][0].len() == 2 && self.combos[i][1].len() == 1 =>
                {
                    combine_append(prods, &self.combos[i], &mut outs[i], len);
                }
                CombineStep::Single(i) => {
                    let out = &mut outs[i];
                    let start = out.len();
                    out.resize(start + len, 0.0);
                    combine(prods, 0, &self.combos[i], &mut out[start..]);
                }
                CombineStep::Mirror(i, j) => {
                    let start = outs[i].len();
                    for k in [i, j] {
                        outs[k].resize(start + len, 0.0);
                    }
                    let (lo, hi) = outs.split_at_mut(j);
                    let a = &mut lo[i][start..];
                    let b = &mut hi[0][start..];
                    combine_mirror(prods, 0, &self.combos[i], a, b);
                }
            }
        }
    }

    /// Every pair's output samples `start..start + len` of `outs[pair]` from the product rows
    /// `prods` at `off`, by [`Self::combine_steps`].
    #[inline(always)]
    fn combine_all<T: AsMut<[f32]>>(
        &self,
        prods: &[Vec<f32>],
        off: usize,
        outs: &mut [T],
        start: usize,
        len: usize,
    ) {
        for step in &self.combine_steps {
            match *step {
                CombineStep::Single(i) => {
                    let out = &mut outs[i].as_mut()[start..start + len];
                    combine(prods, off, &self.combos[i], out);
                }
                CombineStep::Mirror(i, j) => {
                    let (lo, hi) = outs.split_at_mut(j);
                    let a = &mut lo[i].as_mut()[start..start + len];
                    let b = &mut hi[0].as_mut()[start..start + len];
                    combine_mirror(prods, off, &self.combos[i], a, b);
                }
            }
        }
    }
}

/// [`GaborPlan::energies`] on one thread, as a [`Kernel`] for [`dispatch`].
struct SerialEnergies<'a> {
    plan: &'a GaborPlan,
    s: &'a [f32],
    h: usize,
    w: usize,
    border: Border,
    scratch: &'a mut Scratch,
}

impl AddKernel for SerialEnergies<'_> {
    type Output = Vec<Vec<f32>>;

    #[inline(always)]
    fn run<A: Adder>(self, add: A) -> Vec<Vec<f32>> {
        let SerialEnergies {
            plan,
            s,
            h,
            w,
            border,
            scratch,
        } = self;
        plan.energies_body(s, h, w, border, false, false, scratch, add)
    }
}

/// The y passes of [`GaborPlan::energies`].
struct RowPasses<'a> {
    plan: &'a GaborPlan,
    /// Per x factor: the x-filtered plane, `h + 2r` rows of `pitch` samples (see
    /// [`XPasses`]).
    x_planes: &'a [Vec<f32>],
    pitch: usize,
    /// Rows of border above and below the image in every x plane.
    r: usize,
}

impl RowPasses<'_> {
    /// Products of the `n` rows from `y` into `prods` (`n · pitch` samples each, rows one
    /// after the other). With the border rows stored in the x planes, window row `t` of the
    /// `n` rows is one run of `n · pitch` samples of an x plane, so each pass is one loop over
    /// the whole strip, border rows included.
    #[inline(always)]
    fn products_of_strip<A: Adder>(&self, y: usize, n: usize, prods: &mut [Vec<f32>], add: A) {
        let pitch = self.pitch;
        let len = n * pitch;
        for pass in &self.plan.passes {
            let (first, second) = match *pass {
                Pass::Single(i) => (i, None),
                Pass::Pair(i, j) => (i, Some(j)),
            };
            let (xi, taps) = &self.plan.products[first];
            let plane = &self.x_planes[*xi][..];
            let n_win = taps.len();
            // Padded row of the window's first row (image row y − n_win / 2).
            let top = y + self.r - n_win / 2;
            let row = |t: usize| -> &[f32] {
                let start = (top + t) * pitch;
                &plane[start..start + len]
            };
            if n_win <= MAX_WIN {
                let mut rows: [&[f32]; MAX_WIN] = [&[]; MAX_WIN];
                for (t, slot) in rows[..n_win].iter_mut().enumerate() {
                    *slot = row(t);
                }
                self.run_pass(first, second, &rows[..n_win], prods, len, add);
            } else {
                let rows: Vec<&[f32]> = (0..n_win).map(row).collect();
                self.run_pass(first, second, &rows, prods, len, add);
            }
        }
    }

    /// Product `first` (and `second`, its partner on the same window) from the window `rows`,
    /// into the first `len` samples of its buffer.
    #[inline(always)]
    fn run_pass<A: Adder>(
        &self,
        first: usize,
        second: Option<usize>,
        rows: &[&[f32]],
        prods: &mut [Vec<f32>],
        len: usize,
        add: A,
    ) {
        let products = &self.plan.products;
        match second {
            None => products[first]
                .1
                .dot_rows_with(add, rows, &mut prods[first][..len]),
            Some(second) => {
                let (lo, hi) = prods.split_at_mut(first.max(second));
                let (a, b) = (&mut lo[first.min(second)][..len], &mut hi[0][..len]);
                let (ds, da) = if first < second { (a, b) } else { (b, a) };
                let (ts, ta) = (&products[first].1, &products[second].1);
                if crate::lanes::dot_rows_sym_anti(add, ts, ta, rows, ds, da).is_none() {
                    ts.dot_rows_with(add, rows, ds);
                    ta.dot_rows_with(add, rows, da);
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------

/// The x passes of [`GaborPlan::energies`], into planes of `h + 2 r_y` rows of `pitch`
/// samples: the `h` x-filtered image rows from row `r_y` on, and above and below them the
/// `r_y` rows every y window reaches beyond the image, through the y border (copies of image
/// rows, or the x-filtered constant row), so that the y passes need no border cases.
struct XPasses<'a> {
    taps: &'a [Taps],
    /// How the kernels share sweeps (see [`row_groups`]).
    groups: &'a [RowGroup],
    border: Border,
    r_y: usize,
}

impl XPasses<'_> {
    /// One thread: every source row is padded once (for the largest radius), then all
    /// kernels run over all rows in shared sweeps ([`correlate_rows_grouped`]), and the border
    /// rows are copied. If `parallel`: each plane on its own, its rows (border rows included,
    /// each filtered from its source row) in parallel. Same samples either way; samples
    /// `w..pitch` of each row are filler.
    ///
    /// The planes go to `planes` (one per kernel, each at least `(h + 2 r_y) · pitch`
    /// samples; buffers of an earlier call are reused and only zero-filled where they grow,
    /// since every sample read later is written here first), the padded rows to the scratch
    /// `padded`.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn run<A: Adder>(
        &self,
        src: &[f32],
        h: usize,
        w: usize,
        pitch: usize,
        parallel: bool,
        planes: &mut Vec<Vec<f32>>,
        padded: &mut Vec<f32>,
        add: A,
    ) {
        let (taps, border, r_y) = (self.taps, self.border, self.r_y);
        if parallel {
            *planes = taps
                .iter()
                .map(|t| self.plane_by_rows(src, h, w, pitch, t))
                .collect();
            return;
        }
        let r_max = taps.iter().map(|t| t.len() / 2).max().unwrap_or(0);
        let plane_len = (h + 2 * r_y) * pitch;
        planes.resize_with(taps.len(), Vec::new);
        for plane in planes.iter_mut() {
            if plane.len() < plane_len {
                plane.resize(plane_len, 0.0);
            }
        }
        // Every source row padded once, one after the other `stride` apart, then the kernels
        // run over all rows in one call per sweep (shapes resolved once per call, not once per
        // row).
        let stride = pitch + 2 * r_max;
        if padded.len() < h * stride {
            padded.resize(h * stride, 0.0);
        }
        let padded = &mut padded[..h * stride];
        for (y, prow) in padded.chunks_exact_mut(stride).enumerate() {
            pad_row_fast(
                &src[y * w..(y + 1) * w],
                r_max,
                border,
                &mut prow[..w + 2 * r_max],
            );
            // The filler past the padded row must be finite; it only feeds filler outputs.
            prow[w + 2 * r_max..].fill(0.0);
        }
        correlate_rows_grouped(
            add,
            self.groups,
            taps,
            padded,
            stride,
            r_max,
            h,
            planes,
            r_y * pitch,
            pitch,
        );
        self.border_rows(planes, taps, h, pitch);
    }

    /// The plane of kernel `t` row by row (in parallel for large planes): row `q` is the x
    /// pass of source row `q − r_y` through the y border, or the x-filtered constant row.
    fn plane_by_rows(&self, src: &[f32], h: usize, w: usize, pitch: usize, t: &Taps) -> Vec<f32> {
        let (border, r_y) = (self.border, self.r_y);
        let y_border = row_border(border, t);
        let r = t.len() / 2;
        collect_rows(h + 2 * r_y, pitch, pitch + 2 * r, |q, drow, padded| {
            match border_index(y_border, q as isize - r_y as isize, h) {
                Some(sy) => {
                    pad_row(
                        &src[sy * w..(sy + 1) * w],
                        r,
                        border,
                        &mut padded[..w + 2 * r],
                    );
                    // The filler past the padded row must be finite; it only feeds filler
                    // outputs.
                    padded[w + 2 * r..].fill(0.0);
                    t.correlate_valid(padded, drow);
                }
                None => drow.fill(crate::convolve::constant_of(y_border)),
            }
        })
    }

    /// Fills the `r_y` rows above and below the image rows of every plane (kernel `taps[k]`
    /// for `planes[k]`) through the border of its y passes. Each row's source row is found
    /// once for all planes: on the smallest levels the reflections need an integer division,
    /// which was a visible part of their time when done plane by plane.
    #[inline(always)]
    fn border_rows(&self, planes: &mut [Vec<f32>], taps: &[Taps], h: usize, pitch: usize) {
        let r = self.r_y;
        for q in (0..r).chain(r + h..h + 2 * r) {
            let dst = q * pitch;
            // The y border differs between planes only in a constant border's value.
            let source = border_index(self.border, q as isize - r as isize, h);
            for (plane, t) in planes.iter_mut().zip(taps) {
                match source {
                    Some(sy) => plane.copy_within((r + sy) * pitch..(r + sy + 1) * pitch, dst),
                    None => {
                        let c = crate::convolve::constant_of(row_border(self.border, t));
                        plane[dst..dst + pitch].fill(c);
                    }
                }
            }
        }
    }
}

/// [`Border::index`], with the single reflection of [`Border::Reflect101`] (every index of a
/// 9-tap window on a row or column of at least 5 samples) done without its `rem_euclid`: an
/// integer division that cost more wall time than the row it padded on the small levels.
#[inline(always)]
fn border_index(border: Border, p: isize, n: usize) -> Option<usize> {
    let ni = n as isize;
    if (0..ni).contains(&p) {
        return Some(p as usize);
    }
    if let Border::Reflect101 = border
        && n >= 2
        && -(ni - 1) <= p
        && p <= 2 * (ni - 1)
    {
        // `rem_euclid(p, 2(n − 1))` folded once: `−p` left of the row, `2(n − 1) − p` right.
        return Some(if p < 0 { -p } else { 2 * (ni - 1) - p } as usize);
    }
    border.index(p, n)
}

/// [`pad_row`], with the border samples of [`Border::Reflect101`] copied as mirrored runs
/// when the row is longer than `r` (each lies one reflection away, same samples).
#[inline(always)]
fn pad_row_fast(row: &[f32], r: usize, border: Border, dst: &mut [f32]) {
    let n = row.len();
    if !(matches!(border, Border::Reflect101) && n > r) {
        return pad_row(row, r, border, dst);
    }
    let (left, rest) = dst.split_at_mut(r);
    let (mid, right) = rest.split_at_mut(n);
    mid.copy_from_slice(row);
    // Left: `dst[i] = row[r − i]`; right: `dst[r + n + i] = row[n − 2 − i]`.
    for (d, &v) in left.iter_mut().zip(row[1..=r].iter().rev()) {
        *d = v;
    }
    for (d, &v) in right[..r]
        .iter_mut()
        .zip(row[n - 1 - r..n - 1].iter().rev())
    {
        *d = v;
    }
}

/// Internal buffers of [`GaborPlan::energies`], kept by the plan from one call to the next
/// (the levels of a frame and the next frames; see [`ScratchPool`]): allocating and
/// zero-filling them on every call cost about a tenth of the Gabor time on the small pyramid
/// levels (+8 % instructions for a whole 640×480 saliency frame). All contents on entry are
/// unspecified; each call writes every sample it reads, so no result depends on them.
#[derive(Default)]
struct Scratch {
    /// Per x factor: the x-filtered plane with its border rows (see [`XPasses`]), possibly
    /// longer.
    x_planes: Vec<Vec<f32>>,
    /// The padded source rows of [`XPasses::run`].
    padded: Vec<f32>,
    /// Per product: a strip of rows of `pitch` samples.
    prods: Vec<Vec<f32>>,
}

/// Largest x plane (in samples) kept in [`Scratch`] after a call: 4 MiB; the buffers of
/// larger images are freed rather than held by the plan.
const MAX_KEPT_PLANE: usize = 1 << 20;

/// Most [`Scratch`] sets a plan keeps (one per thread that calls it at the same time).
const MAX_KEPT_SCRATCH: usize = 8;

/// The [`Scratch`] sets of a [`GaborPlan`]: owned by the plan, so by the
/// [`OrientationBank`](crate::OrientationBank) and the detector that hold it (dropped with
/// them; no thread-local). A call takes a set (or starts with empty buffers when none is
/// free, e.g. on a thread calling the same plan concurrently) and gives it back when done.
/// Clones and comparisons ignore it: it holds no result. Boxed, so a plan stays small.
#[derive(Default)]
struct ScratchPool(Box<Mutex<Vec<Scratch>>>);

impl ScratchPool {
    fn take(&self) -> Scratch {
        // A poisoned lock (a panic inside a call) only means a lost buffer set.
        self.0
            .lock()
            .ok()
            .and_then(|mut v| v.pop())
            .unwrap_or_default()
    }

    fn give_back(&self, scratch: Scratch) {
        if scratch.x_planes.iter().all(|p| p.len() <= MAX_KEPT_PLANE)
            && let Ok(mut v) = self.0.lock()
            && v.len() < MAX_KEPT_SCRATCH
        {
            v.push(scratch);
        }
    }
}

impl Clone for ScratchPool {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl PartialEq for ScratchPool {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for ScratchPool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("ScratchPool")
    }
}

/// Samples per product buffer of a strip of rows in [`GaborPlan::energies`] (the rows of a
/// strip: this over the row pitch): 8 KiB per product keeps a strip's products in L2.
const STRIP_SAMPLES: usize = 2048;

/// Most window rows of a y pass kept on the stack (longer windows go in a `Vec`).
const MAX_WIN: usize = 15;

fn check_positive(name: &'static str, v: f32) -> Result<(), PyramidError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PyramidError::InvalidParameter {
            name,
            value: f64::from(v),
            reason: "must be finite and > 0",
        })
    }
}

mod combine;
mod factors;
use combine::*;
use factors::*;

#[cfg(test)]
mod tests;
