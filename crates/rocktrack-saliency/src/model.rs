//! The Itti–Koch–Niebur saliency model (Itti, Koch & Niebur 1998, TPAMI 20(11); spec §1.2–
//! §1.6): Gaussian pyramids, centre–surround feature maps, N(·), across-scale addition,
//! conspicuity maps and S.

use std::collections::BTreeMap;

use ndarray::{ArrayView2, CowArray, Ix2};
use rocktrack_core::{Frame, Plane};
use rocktrack_pyramid::{
    AcrossScaleInterpolation, OrientationFilter, Pyramid, Resampler, SizeRule, reduce_step,
};
use serde::{Deserialize, Serialize};

use crate::channels;
use crate::error::SaliencyError;
use crate::normalize::{NormStats, normalize_add, normalize_in_place};
use crate::params::{NormalizationOrder, Opponency, Rescale, SaliencyParams};

/// The feature a centre–surround map measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FeatureKind {
    /// Intensity contrast `I(c, s)`.
    Intensity,
    /// Red/green double opponency `RG(c, s)`.
    RedGreen,
    /// Blue/yellow double opponency `BY(c, s)`.
    BlueYellow,
    /// Orientation contrast `O(c, s, θ)`.
    Orientation,
}

/// One raw centre–surround feature map `|A(c) ⊖ B(s)|` at the centre level `c`, before N(·).
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureMap {
    /// What it measures.
    pub kind: FeatureKind,
    /// Centre level.
    pub c: usize,
    /// Surround level `c + δ`.
    pub s: usize,
    /// Orientation in degrees for [`FeatureKind::Orientation`], else `None`.
    pub theta_deg: Option<f32>,
    /// The map, at the size of level `c`.
    pub map: Plane,
}

/// The map an N(·) call was applied to.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "target", rename_all = "snake_case")]
pub enum NormTarget {
    /// A centre–surround feature map.
    Feature {
        /// Feature kind.
        kind: FeatureKind,
        /// Centre level.
        c: usize,
        /// Surround level.
        s: usize,
        /// Orientation in degrees (orientation maps only).
        theta_deg: Option<f32>,
    },
    /// The across-scale sum of one orientation at the map level.
    OrientationSum {
        /// Orientation in degrees.
        theta_deg: f32,
    },
    /// Ī, at the map level.
    IntensityConspicuity,
    /// C̄, at the map level.
    ColourConspicuity,
    /// Ō, at the map level.
    OrientationConspicuity,
}

impl NormTarget {
    /// The reference's label for this row: `I`, `RG`, `BY`, `O<θ>`, `O<θ>_sum`, `I_bar`,
    /// `C_bar`, `O_bar`.
    pub fn label(&self) -> String {
        match self {
            NormTarget::Feature {
                kind, theta_deg, ..
            } => match kind {
                FeatureKind::Intensity => "I".into(),
                FeatureKind::RedGreen => "RG".into(),
                FeatureKind::BlueYellow => "BY".into(),
                FeatureKind::Orientation => format!("O{}", theta_deg.unwrap_or(0.0)),
            },
            NormTarget::OrientationSum { theta_deg } => format!("O{theta_deg}_sum"),
            NormTarget::IntensityConspicuity => "I_bar".into(),
            NormTarget::ColourConspicuity => "C_bar".into(),
            NormTarget::OrientationConspicuity => "O_bar".into(),
        }
    }
}

/// One row of the normalisation log.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NormRecord {
    /// Which map.
    pub target: NormTarget,
    /// What N(·) saw and did.
    pub stats: NormStats,
}

/// Everything the saliency model produced for one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct SaliencyResult {
    /// The saliency map S at the map level (≥ 0, finite).
    pub saliency: Plane,
    /// Intensity conspicuity Ī at the map level (before its final N).
    pub intensity: Plane,
    /// Colour conspicuity C̄ (before its final N); `None` for grey input.
    pub colour: Option<Plane>,
    /// Orientation conspicuity Ō (before its final N).
    pub orientation: Plane,
    /// The raw centre–surround maps (6 intensity, 12 colour, 24 orientation with the
    /// defaults), when [`SaliencyParams::keep_feature_maps`] is set.
    pub feature_maps: Option<Vec<FeatureMap>>,
    /// One row per N(·) call, in evaluation order.
    pub normalization_log: Vec<NormRecord>,
    /// The level of S and the conspicuity maps.
    pub map_level: usize,
    /// `(height, width)` of every pyramid level, level 0 first.
    pub level_dims: Vec<(usize, usize)>,
}

/// Computes the saliency model for one frame.
///
/// Grey frames run with the colour channel omitted; S is then the mean of the two remaining
/// normalised conspicuity maps. For repeated calls prefer [`crate::SaliencyDetector`], which
/// validates once and builds the orientation filters once.
///
/// # Panics
/// If `params` fails [`SaliencyParams::validate`] (a contract violation: validate user
/// input first), or if the frame is empty.
pub fn saliency(frame: &Frame, params: &SaliencyParams) -> SaliencyResult {
    if let Err(e) = params.validate() {
        panic!("saliency called with invalid parameters: {e}");
    }
    match Model::new(params.clone()) {
        Ok(model) => model.run(frame),
        Err(e) => panic!("saliency called with an unusable orientation filter: {e}"),
    }
}

/// Validated parameters plus the filters built from them.
#[derive(Debug, Clone)]
pub(crate) struct Model {
    pub(crate) params: SaliencyParams,
    orient: Orient,
    /// The resampling tables of the across-scale steps, kept between frames.
    pub(crate) resampler: Resampler,
}

/// The orientation filters, built once per parameter set.
#[derive(Debug, Clone)]
enum Orient {
    /// A Gabor bank: its pairs and the shared-pass plan, built once.
    Gabor(rocktrack_pyramid::OrientationBank),
    Greenspan(rocktrack_pyramid::OrientationBank),
}

impl Model {
    /// `params` must be valid.
    ///
    /// # Errors
    /// [`SaliencyError::Filter`] when `rocktrack-pyramid` rejects the orientation filter.
    pub(crate) fn new(params: SaliencyParams) -> Result<Self, SaliencyError> {
        let orient = match params.orientation {
            OrientationFilter::Gabor { .. } => Orient::Gabor(
                rocktrack_pyramid::OrientationBank::new(
                    &params.orientation,
                    &params.orientations_deg,
                )
                .map_err(|e| SaliencyError::Filter {
                    what: "gabor pair",
                    detail: e.to_string(),
                })?,
            ),
            OrientationFilter::Greenspan { k } => {
                let bank = rocktrack_pyramid::OrientationBank::new(
                    &OrientationFilter::Greenspan { k },
                    &params.orientations_deg,
                )
                .map_err(|e| SaliencyError::Filter {
                    what: "greenspan wave number",
                    detail: e.to_string(),
                })?;
                Orient::Greenspan(bank)
            }
        };
        Ok(Self {
            params,
            orient,
            resampler: Resampler::new(),
        })
    }

    fn n_orientations(&self) -> usize {
        self.params.orientations_deg.len()
    }

    /// `[level] → [θ]` orientation maps for the requested levels.
    fn orientation_maps(
        &self,
        frame: &Frame,
        pyr_i: &Pyramid,
        levels: &[usize],
        top: usize,
    ) -> Vec<Vec<Plane>> {
        match &self.orient {
            Orient::Gabor(bank) => rayon_map(levels, |&l| {
                bank.gabor_energies(pyr_i.level(l), rocktrack_pyramid::Border::Reflect101)
                    // Invariant: `Orient::Gabor` holds a Gabor bank.
                    .expect("a Gabor bank")
            }),
            Orient::Greenspan(bank) => {
                // The steerable filters start from the 9-tap pyramid of level 0.
                let i0 = match frame {
                    Frame::Grey(p) => CowArray::from(p.view()),
                    Frame::Rgb(f) => CowArray::from(channels::intensity(f.r(), f.g(), f.b())),
                };
                let gauss = Pyramid::with_kernel(
                    i0.view(),
                    top + 1,
                    &rocktrack_pyramid::Kernel1d::binomial5(),
                    self.params.pyramid_size,
                );
                let (lo, hi) = (levels[0], levels[levels.len() - 1]);
                // Invariant: `hi ≤ top` is a level of `gauss`.
                let per_theta = bank
                    .pyramids(&gauss, lo..=hi)
                    .expect("levels within pyramid");
                levels
                    .iter()
                    .map(|&l| per_theta.iter().map(|o| o.level(l).to_owned()).collect())
                    .collect()
            }
        }
    }

    pub(crate) fn run(&self, frame: &Frame) -> SaliencyResult {
        let p = &self.params;
        let (h, w) = frame.dim();
        assert!(h > 0 && w > 0, "saliency of an empty frame");
        let top = p
            .centre_levels
            .iter()
            .flat_map(|&c| p.deltas.iter().map(move |&d| c + d))
            .chain(std::iter::once(p.map_level))
            .max()
            .unwrap_or(p.map_level);

        // Level 0 is only needed when a centre level or the map level is 0; otherwise the
        // colour planes go straight to level 1 without being stored whole.
        let needs_level0 =
            p.map_level == 0 || p.centre_levels.contains(&0) || p.pyramid_size != SizeRule::Ceil;
        let rule = p.pyramid_size;
        let (pyr_i, pyr_c) = match frame {
            Frame::Grey(plane) => (pyramid_of(CowArray::from(plane.view()), top, rule), None),
            Frame::Rgb(rgb) if !needs_level0 => {
                let [i1, rg1, by1] =
                    channels::level1_opponents(rgb.r(), rgb.g(), rgb.b(), p.colour_mask);
                let (pi, pc) = join(
                    || Pyramid::from_level1(i1, top + 1, rule),
                    || {
                        join(
                            || Pyramid::from_level1(rg1, top + 1, rule),
                            || Pyramid::from_level1(by1, top + 1, rule),
                        )
                    },
                );
                (pi, Some(pc))
            }
            Frame::Rgb(rgb) => {
                let o = channels::opponents(rgb.r(), rgb.g(), rgb.b(), p.colour_mask);
                let (pi, pc) = join(
                    || Pyramid::binomial5(o.intensity, top + 1, rule),
                    || {
                        join(
                            || Pyramid::binomial5(o.red_green, top + 1, rule),
                            || Pyramid::binomial5(o.blue_yellow, top + 1, rule),
                        )
                    },
                );
                (pi, Some(pc))
            }
        };
        let level_dims: Vec<(usize, usize)> = std::iter::once(frame.dim())
            .chain((1..=top).map(|l| pyr_i.level(l).dim()))
            .collect();
        let map_dim = level_dims[p.map_level];

        // Orientation energies at every centre and surround level.
        let mut o_levels: BTreeMap<usize, Vec<Plane>> = BTreeMap::new();
        for &c in &p.centre_levels {
            for l in std::iter::once(c).chain(p.deltas.iter().map(|d| c + d)) {
                o_levels.entry(l).or_default();
            }
        }
        {
            let levels: Vec<usize> = o_levels.keys().copied().collect();
            let energies = self.orientation_maps(frame, &pyr_i, &levels, top);
            for (l, e) in levels.into_iter().zip(energies) {
                o_levels.insert(l, e);
            }
        }

        let ctx = Ctx {
            params: p,
            resampler: &self.resampler,
            level_dims: &level_dims,
            map_dim,
        };
        // Each centre level with its surround levels, in the order of the (c, s) pairs.
        let by_centre: Vec<(usize, Vec<usize>)> = p
            .centre_levels
            .iter()
            .map(|&c| (c, p.deltas.iter().map(|&d| c + d).collect()))
            .collect();

        // Intensity.
        let intensity_group = || {
            let mut g = Group::new(&ctx);
            for (c, ss) in &by_centre {
                let surrounds: Vec<_> = ss.iter().map(|&s| pyr_i.level(s)).collect();
                let maps = centre_surround(&ctx, pyr_i.level(*c), &surrounds, 1.0);
                for (&s, map) in ss.iter().zip(maps) {
                    g.push(FeatureKind::Intensity, *c, s, None, map);
                }
            }
            g.finish()
        };
        // Colour.
        let colour_group = || {
            pyr_c.as_ref().map(|(rg, by)| {
                let sign = match p.opponency {
                    Opponency::DoubleOpponent => 1.0,
                    Opponency::Literal => -1.0,
                };
                let mut g = Group::new(&ctx);
                for (c, ss) in &by_centre {
                    let each = |pyr: &Pyramid| {
                        let surrounds: Vec<_> = ss.iter().map(|&s| pyr.level(s)).collect();
                        centre_surround(&ctx, pyr.level(*c), &surrounds, sign)
                    };
                    let (maps_rg, maps_by) = (each(rg), each(by));
                    for ((&s, m_rg), m_by) in ss.iter().zip(maps_rg).zip(maps_by) {
                        g.push(FeatureKind::RedGreen, *c, s, None, m_rg);
                        g.push(FeatureKind::BlueYellow, *c, s, None, m_by);
                    }
                }
                g.finish()
            })
        };
        // Orientation: one group per θ, each normalised again after its across-scale sum.
        let orientation_group = |t_idx: usize| {
            let theta = p.orientations_deg[t_idx];
            let mut g = Group::new(&ctx);
            for (c, ss) in &by_centre {
                let surrounds: Vec<_> = ss.iter().map(|s| o_levels[s][t_idx].view()).collect();
                let maps = centre_surround(&ctx, o_levels[c][t_idx].view(), &surrounds, 1.0);
                for (&s, map) in ss.iter().zip(maps) {
                    g.push(FeatureKind::Orientation, *c, s, Some(theta), map);
                }
            }
            let mut out = g.finish();
            let stats = normalize_in_place(&mut out.sum, &p.normalization);
            out.log.push(NormRecord {
                target: NormTarget::OrientationSum { theta_deg: theta },
                stats,
            });
            out
        };

        let theta_idx: Vec<usize> = (0..self.n_orientations()).collect();
        let ((gi, gc), go) = join(
            || join(intensity_group, colour_group),
            || rayon_map(&theta_idx, |&t| orientation_group(t)),
        );

        let mut log = Vec::new();
        let mut feature_maps = p.keep_feature_maps.then(Vec::new);
        let mut absorb = |g: &mut GroupOut| {
            log.append(&mut g.log);
            if let Some(f) = feature_maps.as_mut() {
                f.append(&mut g.maps);
            }
        };
        let mut gi = gi;
        absorb(&mut gi);
        let mut gc = gc;
        if let Some(g) = gc.as_mut() {
            absorb(g);
        }
        let mut go = go;
        let mut o_bar = Plane::zeros(map_dim);
        for g in go.iter_mut() {
            absorb(g);
            add_assign(&mut o_bar, &g.sum);
        }

        let i_bar = gi.sum;
        let c_bar = gc.map(|g| g.sum);
        let mut s_map = Plane::zeros(map_dim);
        let mut n_channels = 0.0f32;
        let mut add_conspicuity = |m: &Plane, target: NormTarget, log: &mut Vec<NormRecord>| {
            let mut n = m.clone();
            let stats = normalize_add(&mut n, &p.normalization, &mut s_map);
            log.push(NormRecord { target, stats });
            n_channels += 1.0;
        };
        add_conspicuity(&i_bar, NormTarget::IntensityConspicuity, &mut log);
        if let Some(c) = &c_bar {
            add_conspicuity(c, NormTarget::ColourConspicuity, &mut log);
        }
        add_conspicuity(&o_bar, NormTarget::OrientationConspicuity, &mut log);
        s_map.mapv_inplace(|v| v / n_channels);

        SaliencyResult {
            saliency: s_map,
            intensity: i_bar,
            colour: c_bar,
            orientation: o_bar,
            feature_maps,
            normalization_log: log,
            map_level: p.map_level,
            level_dims,
        }
    }
}

/// Levels `0 ..= top` of the 5-tap pyramid of `level0` under `rule` (spec §1.2); a borrowed
/// level 0 is copied while the first REDUCE streams it (`Pyramid::gaussian`).
fn pyramid_of(level0: CowArray<'_, f32, Ix2>, top: usize, rule: SizeRule) -> Pyramid {
    match (level0.is_view(), rule) {
        (true, SizeRule::Ceil) => Pyramid::gaussian(level0.view(), top + 1),
        _ => Pyramid::binomial5(level0.into_owned(), top + 1, rule),
    }
}

struct Ctx<'a> {
    params: &'a SaliencyParams,
    resampler: &'a Resampler,
    level_dims: &'a [(usize, usize)],
    map_dim: (usize, usize),
}

/// Accumulates the normalised feature maps of one conspicuity group.
struct Group<'a> {
    ctx: &'a Ctx<'a>,
    /// Per centre level, the sum of N(maps) at that level (N-then-reduce order).
    by_level: BTreeMap<usize, Plane>,
    /// Sum at the map level (reduce-then-N order).
    at_map: Plane,
    log: Vec<NormRecord>,
    maps: Vec<FeatureMap>,
}

struct GroupOut {
    sum: Plane,
    log: Vec<NormRecord>,
    maps: Vec<FeatureMap>,
}

impl<'a> Group<'a> {
    fn new(ctx: &'a Ctx<'a>) -> Self {
        Self {
            ctx,
            by_level: BTreeMap::new(),
            at_map: Plane::zeros(ctx.map_dim),
            log: Vec::new(),
            maps: Vec::new(),
        }
    }

    fn push(&mut self, kind: FeatureKind, c: usize, s: usize, theta_deg: Option<f32>, map: Plane) {
        let p = self.ctx.params;
        if p.keep_feature_maps {
            self.maps.push(FeatureMap {
                kind,
                c,
                s,
                theta_deg,
                map: map.clone(),
            });
        }
        let target = NormTarget::Feature {
            kind,
            c,
            s,
            theta_deg,
        };
        match p.order {
            NormalizationOrder::NThenReduce => {
                let mut map = map;
                // N's last scaling goes straight into the level's sum (same bits as N, then +=).
                let stats = match self.by_level.get_mut(&c) {
                    Some(acc) => normalize_add(&mut map, &p.normalization, acc),
                    None => {
                        let stats = normalize_in_place(&mut map, &p.normalization);
                        self.by_level.insert(c, map);
                        stats
                    }
                };
                self.log.push(NormRecord { target, stats });
            }
            NormalizationOrder::ReduceThenN => {
                let mut m = rescale(map, c, p.map_level, self.ctx);
                let stats = normalize_add(&mut m, &p.normalization, &mut self.at_map);
                self.log.push(NormRecord { target, stats });
            }
        }
    }

    /// Brings the per-level sums to the map level and adds them. REDUCE is linear, so the
    /// sums of finer levels are carried down level by level (`acc₃ = REDUCE(acc₂) + …`)
    /// instead of reducing every map separately.
    fn finish(self) -> GroupOut {
        let p = self.ctx.params;
        let mut sum = self.at_map;
        let mut carry: Option<(usize, Plane)> = None;
        for (level, plane) in self.by_level {
            if level < p.map_level && p.rescale == Rescale::Reduce {
                let merged = match carry.take() {
                    Some((cl, cp)) => {
                        let mut down = rescale(cp, cl, level, self.ctx);
                        add_assign(&mut down, &plane);
                        down
                    }
                    None => plane,
                };
                carry = Some((level, merged));
            } else {
                add_assign(&mut sum, &rescale(plane, level, p.map_level, self.ctx));
            }
        }
        if let Some((cl, cp)) = carry {
            add_assign(&mut sum, &rescale(cp, cl, p.map_level, self.ctx));
        }
        GroupOut {
            sum,
            log: self.log,
            maps: self.maps,
        }
    }
}

/// `acc += x` element-wise (same shape), as one vectorised loop over contiguous samples;
/// the same IEEE additions as ndarray's `+=`, so the same bits.
fn add_assign(acc: &mut Plane, x: &Plane) {
    assert_eq!(acc.dim(), x.dim(), "accumulated maps share one shape");
    match (acc.as_slice_mut(), x.as_slice()) {
        (Some(a), Some(b)) => rocktrack_kernels::arith::add_assign(a, b),
        _ => *acc += x,
    }
}

/// `|A(c) − B(s)↑|` (`sign = 1`) or `|A(c) + B(s)↑|` (`sign = −1`, the literal opponency of
/// Itti 1998 eq. 2–3, where the surround term is `−B`), the surround interpolated onto the
/// centre grid (spec §1.4), for each of `surrounds` (in one pass over the centre).
fn centre_surround(
    ctx: &Ctx<'_>,
    centre: ArrayView2<'_, f32>,
    surrounds: &[ArrayView2<'_, f32>],
    sign: f32,
) -> Vec<Plane> {
    let (rs, interp) = (ctx.resampler, ctx.params.across_scale);
    if sign > 0.0 {
        rs.combine_each(centre, surrounds, interp, |c, s| (c - s).abs())
    } else {
        rs.combine_each(centre, surrounds, interp, |c, s| (c + s).abs())
    }
}

/// Moves a map from level `from` to level `to` (spec §1.6): REDUCE steps when going coarser
/// with [`Rescale::Reduce`], one bilinear resize otherwise.
fn rescale(map: Plane, from: usize, to: usize, ctx: &Ctx<'_>) -> Plane {
    let (p, level_dims) = (ctx.params, ctx.level_dims);
    if from == to {
        return map;
    }
    if from < to && p.rescale == Rescale::Reduce {
        let mut m = map;
        for _ in from..to {
            m = reduce_step(m.view(), p.pyramid_size);
        }
        m
    } else {
        ctx.resampler.resize(
            map.view(),
            level_dims[to],
            AcrossScaleInterpolation::Bilinear,
        )
    }
}

/// Order-preserving parallel map (results in input order, so outputs never depend on the
/// thread count); sequential on a one-thread pool, where handing work to the pool's thread
/// would only add a wake-up per call.
fn rayon_map<T: Sync, U: Send>(items: &[T], f: impl Fn(&T) -> U + Sync + Send) -> Vec<U> {
    use rayon::prelude::*;
    if rayon::current_num_threads() > 1 {
        items.par_iter().map(f).collect()
    } else {
        items.iter().map(f).collect()
    }
}

/// `rayon::join`, or the two closures in order on a one-thread pool (see [`rayon_map`]).
fn join<A: Send, B: Send>(a: impl FnOnce() -> A + Send, b: impl FnOnce() -> B + Send) -> (A, B) {
    if rayon::current_num_threads() > 1 {
        rayon::join(a, b)
    } else {
        (a(), b())
    }
}
