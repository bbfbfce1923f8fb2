//! Scene construction: trajectory, terrain heightfield, rocks, pebbles and the light.
//!
//! Rock sizes follow the Golombek & Rapp (1997) Mars rock size–frequency model: the
//! cumulative fractional area covered by rocks wider than `D` is `F(D) = k·exp(−q·D)`, so
//! the number density of diameters is `n(D) ∝ exp(−q·D)/D²` (heavy-tailed towards small
//! rocks). Craters use the usual bowl-plus-raised-rim profile with a power-law size
//! distribution `N(>D) ∝ D⁻²`. The paper (Shaukat et al., §5) only describes its datasets;
//! this module is rocktrack's own analogue of them.

use crate::SynthError;
use crate::noise::{Rng, fbm2};
use crate::params::{Placement, SceneParams};

mod terrain;
pub(crate) use terrain::{CellGrid, Terrain};

pub(crate) type V3 = [f64; 3];

#[inline]
pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn add_scaled(a: V3, b: V3, s: f64) -> V3 {
    [a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s]
}
#[inline]
pub(crate) fn normalize(a: V3) -> V3 {
    let n = dot(a, a).sqrt();
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        [0.0, 0.0, 1.0]
    }
}
#[inline]
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// An explicitly placed rock, for hand-built test scenes ([`Scene::with_rocks`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RockSpec {
    /// World x of the centre, metres.
    pub x: f64,
    /// World y of the centre, metres.
    pub y: f64,
    /// Diameter (largest horizontal extent before faceting), metres.
    pub diameter_m: f64,
    /// Height over diameter.
    pub height_ratio: f64,
    /// Buried fraction of the height, in [0, 1).
    pub embed_fraction: f64,
}

/// The camera of one frame: optical centre and orthonormal axes in world coordinates
/// (x, y horizontal, z up, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// Optical centre.
    pub position: [f64; 3],
    /// Optical axis (unit).
    pub forward: [f64; 3],
    /// Image x axis (unit).
    pub right: [f64; 3],
    /// Image up axis (unit), opposite to the image row direction.
    pub up: [f64; 3],
}

/// A generated scene: terrain, rocks, light and the camera pose of every frame.
///
/// Rock `k` (0-based) has the persistent ground-truth id `k + 1`.
#[derive(Debug, Clone)]
pub struct Scene {
    pub(crate) params: SceneParams,
    pub(crate) seed: u64,
    pub(crate) terrain: Terrain,
    /// Annotated rocks first (`0..n_rocks`), then pebbles.
    pub(crate) bodies: Vec<Body>,
    pub(crate) n_rocks: usize,
    pub(crate) poses: Vec<CameraPose>,
    pub(crate) sun: V3,
    pub(crate) shadow_grid: CellGrid,
    pub(crate) focal_px: f64,
}

impl Scene {
    /// Generates a scene from validated parameters and a seed.
    ///
    /// # Errors
    /// [`SynthError::InvalidParam`] when `params` fail [`SceneParams::validate`];
    /// [`SynthError::InvalidInput`] when the ground the trajectory sees is too large (over
    /// 2²⁵ heightfield cells, 200 000 rocks or 20 000 000 pebbles), checked before anything
    /// is allocated.
    pub fn generate(params: &SceneParams, seed: u64) -> Result<Scene, SynthError> {
        Self::build(params, seed, None)
    }

    /// A scene with the generated terrain, pebbles and trajectory of `(params, seed)` but with
    /// exactly the given rocks instead of random ones (shapes and albedos still come from the
    /// seed). Useful to construct occlusion cases.
    ///
    /// # Errors
    /// As [`Scene::generate`]; [`SynthError::InvalidInput`] for a non-positive or non-finite
    /// rock size.
    pub fn with_rocks(
        params: &SceneParams,
        seed: u64,
        rocks: &[RockSpec],
    ) -> Result<Scene, SynthError> {
        for (k, r) in rocks.iter().enumerate() {
            let ok = [r.x, r.y, r.diameter_m, r.height_ratio, r.embed_fraction]
                .iter()
                .all(|v| v.is_finite())
                && r.diameter_m > 0.0
                && r.height_ratio > 0.0
                && (0.0..1.0).contains(&r.embed_fraction);
            if !ok {
                return Err(SynthError::InvalidInput(format!(
                    "rock spec {k} has an invalid size or position: {r:?}"
                )));
            }
        }
        Self::build(params, seed, Some(rocks))
    }

    /// The parameters.
    pub fn params(&self) -> &SceneParams {
        &self.params
    }

    /// The seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Number of frames.
    pub fn n_frames(&self) -> usize {
        self.poses.len()
    }

    /// Number of annotatable rocks (ids `1 ..= n_rocks`).
    pub fn n_rocks(&self) -> usize {
        self.n_rocks
    }

    /// The camera of frame `idx` (0-based).
    ///
    /// # Panics
    /// If `idx >= n_frames()`.
    pub fn camera(&self, idx: usize) -> CameraPose {
        self.poses[idx]
    }

    /// The rocks as placed (centre x, y, diameter, height ratio, buried fraction), in id
    /// order.
    pub fn rocks(&self) -> Vec<RockSpec> {
        self.bodies[..self.n_rocks].iter().map(|b| b.spec).collect()
    }

    /// Terrain height at world `(x, y)`, metres (bilinear in the heightfield; clamped
    /// outside the generated area).
    pub fn terrain_height(&self, x: f64, y: f64) -> f64 {
        self.terrain.height(x, y)
    }

    fn build(
        params: &SceneParams,
        seed: u64,
        rocks: Option<&[RockSpec]>,
    ) -> Result<Scene, SynthError> {
        params.validate()?;
        let p = params;
        let n = p.image.n_frames;
        let (w, h) = (p.image.width as f64, p.image.height as f64);
        let focal_px = (w / 2.0) / (p.camera.hfov_deg.to_radians() / 2.0).tan();

        // Trajectory in the plane (x, y, yaw) plus pitch and roll jitter.
        let mut rng = Rng::new(seed, 1);
        let tr = &p.trajectory;
        let wobble_phase = rng.range(0.0, std::f64::consts::TAU);
        let jitter: Vec<(f64, f64, f64)> = (0..6)
            .map(|_| {
                (
                    rng.range(0.6, 1.6),
                    rng.range(0.0, 6.3),
                    rng.range(0.5, 1.0),
                )
            })
            .collect();
        let dt = 1.0 / p.image.fps;
        let yaw_at = |t: f64| {
            tr.yaw_rate_dps.to_radians() * t
                + tr.yaw_wobble_deg.to_radians()
                    * ((std::f64::consts::TAU * t / tr.yaw_wobble_period_s + wobble_phase).sin()
                        - wobble_phase.sin())
        };
        let smooth_jitter = |t: f64, offset: usize| {
            let mut s = 0.0;
            for (k, &(fm, ph, a)) in jitter[offset..offset + 3].iter().enumerate() {
                s += a
                    * (std::f64::consts::TAU * t * fm * (k as f64 + 1.0) / tr.jitter_period_s + ph)
                        .sin();
            }
            s / 1.7
        };
        let mut xy = Vec::with_capacity(n);
        let (mut x, mut y) = (0.0f64, 0.0f64);
        for k in 0..n {
            xy.push((x, y, yaw_at(k as f64 * dt)));
            let sub_steps = 8;
            for s in 0..sub_steps {
                let yaw = yaw_at((k as f64 + (s as f64 + 0.5) / sub_steps as f64) * dt);
                x += tr.speed_mps * dt / sub_steps as f64 * yaw.cos();
                y += tr.speed_mps * dt / sub_steps as f64 * yaw.sin();
            }
        }
        let orient = |k: usize| {
            let t = k as f64 * dt;
            let pitch =
                (p.camera.pitch_deg + tr.pitch_jitter_deg * smooth_jitter(t, 0)).to_radians();
            let roll = (tr.roll_jitter_deg * smooth_jitter(t, 3)).to_radians();
            (pitch, roll)
        };
        let basis = |yaw: f64, pitch: f64, roll: f64| {
            let f = [
                yaw.cos() * pitch.cos(),
                yaw.sin() * pitch.cos(),
                -pitch.sin(),
            ];
            let r0 = [yaw.sin(), -yaw.cos(), 0.0];
            let u0 = cross(r0, f);
            let (sr, cr) = roll.sin_cos();
            let r = [
                r0[0] * cr + u0[0] * sr,
                r0[1] * cr + u0[1] * sr,
                r0[2] * cr + u0[2] * sr,
            ];
            let u = [
                u0[0] * cr - r0[0] * sr,
                u0[1] * cr - r0[1] * sr,
                u0[2] * cr - r0[2] * sr,
            ];
            (f, r, u)
        };

        // The ground area the camera can see, plus a margin for shadows and rock sizes.
        let far = p.camera.far_m;
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (k, &(cx, cy, yaw)) in xy.iter().enumerate() {
            let (pitch, roll) = orient(k);
            let (f, r, u) = basis(yaw, pitch, roll);
            let o = [cx, cy, p.camera.height_m];
            let mut grow = |q: [f64; 2]| {
                x0 = x0.min(q[0]);
                x1 = x1.max(q[0]);
                y0 = y0.min(q[1]);
                y1 = y1.max(q[1]);
            };
            grow([cx, cy]);
            for (su, sv) in [
                (-1.0, -1.0),
                (1.0, -1.0),
                (-1.0, 1.0),
                (1.0, 1.0),
                (0.0, 1.0),
                (0.0, -1.0),
                (-1.0, 0.0),
                (1.0, 0.0),
            ] {
                let d = normalize(add_scaled(
                    add_scaled(f, r, su * w / 2.0 / focal_px),
                    u,
                    -sv * h / 2.0 / focal_px,
                ));
                let horiz = (d[0] * d[0] + d[1] * d[1]).sqrt().max(1e-9);
                let t = if d[2] < -1e-9 {
                    (o[2] / -d[2]).min(far / horiz)
                } else {
                    far / horiz
                };
                grow([o[0] + d[0] * t, o[1] + d[1] * t]);
            }
        }
        let sun_el = p.lighting.sun_elevation_deg.to_radians();
        let margin =
            2.0 * p.rocks.diameter_max_m + (p.rocks.diameter_max_m / sun_el.tan()).min(4.0) + 0.2;
        let (x0, x1, y0, y1) = (x0 - margin, x1 + margin, y0 - margin, y1 + margin);
        check_extent(p, [x0, y0, x1, y1])?;

        let terrain = Terrain::generate(p, seed, x0, y0, x1, y1);
        let sun_az = p.lighting.sun_azimuth_deg.to_radians();
        let sun = [
            sun_el.cos() * sun_az.cos(),
            sun_el.cos() * sun_az.sin(),
            sun_el.sin(),
        ];
        let terrain = terrain.with_self_shadow(sun);

        let poses: Vec<CameraPose> = xy
            .iter()
            .enumerate()
            .map(|(k, &(cx, cy, yaw))| {
                let (pitch, roll) = orient(k);
                let (f, r, u) = basis(yaw, pitch, roll);
                // The rover rests on the ground: average the height under its wheelbase.
                let l = p.camera.height_m * 0.5;
                let g = (terrain.height(cx, cy)
                    + terrain.height(cx + l, cy)
                    + terrain.height(cx - l, cy)
                    + terrain.height(cx, cy + l)
                    + terrain.height(cx, cy - l))
                    / 5.0;
                CameraPose {
                    position: [cx, cy, g + p.camera.height_m],
                    forward: f,
                    right: r,
                    up: u,
                }
            })
            .collect();

        // Rocks.
        let mut rng = Rng::new(seed, 2);
        let area = (x1 - x0) * (y1 - y0);
        let specs: Vec<RockSpec> = match rocks {
            Some(r) => r.to_vec(),
            None => {
                let candidates = place_rocks(p, &mut rng, [x0, y0, x1, y1], area, &xy);
                if p.rocks.target_per_frame > 0.0 {
                    thin_to_target(p, &mut rng, candidates, &poses, &terrain, focal_px)
                } else {
                    candidates
                }
            }
        };
        let mut bodies: Vec<Body> = specs
            .iter()
            .enumerate()
            .map(|(k, s)| Body::new(*s, &terrain, p, seed, k as u64, false))
            .collect();
        let n_rocks = bodies.len();
        let mut rng = Rng::new(seed, 3);
        let n_pebbles = rng.poisson(p.terrain.pebble_density_per_m2 * area);
        let (pmin, pmax) = (
            p.terrain.pebble_diameter_min_m,
            p.terrain.pebble_diameter_max_m,
        );
        // Pebbles farther from the path than where the largest one shrinks below 1.5 px
        // are invisible: skip them (the albedo texture stands in for them).
        let pebble_range = focal_px * pmax / 1.5 + p.camera.height_m;
        for k in 0..n_pebbles {
            let (px, py) = (rng.range(x0, x1), rng.range(y0, y1));
            let u = rng.uniform();
            let (hr, ef) = (rng.range(0.35, 0.7), rng.range(0.15, 0.45));
            if !xy
                .iter()
                .step_by(4)
                .any(|&(cx, cy, _)| (cx - px).hypot(cy - py) < pebble_range)
            {
                continue;
            }
            // Diameter density ∝ D⁻³ between the bounds: many grains, few large pebbles.
            let d = 1.0 / ((1.0 - u) / (pmin * pmin) + u / (pmax * pmax)).sqrt();
            let spec = RockSpec {
                x: px,
                y: py,
                diameter_m: d,
                height_ratio: hr,
                embed_fraction: ef,
            };
            bodies.push(Body::new(
                spec,
                &terrain,
                p,
                seed,
                (n_rocks + k) as u64,
                true,
            ));
        }

        let shadow_grid = CellGrid::build(&bodies, &terrain, sun, [x0, y0, x1, y1]);
        Ok(Scene {
            params: p.clone(),
            seed,
            terrain,
            bodies,
            n_rocks,
            poses,
            sun,
            shadow_grid,
            focal_px,
        })
    }
}

/// The most heightfield cells a scene may have (each costs about 16 bytes over the
/// heightfield, its gradients and the self-shadow map).
pub const MAX_TERRAIN_CELLS: f64 = (1u64 << 25) as f64;

/// The most rock candidates (expected rocks before thinning) a scene may place.
pub const MAX_ROCK_CANDIDATES: f64 = 200_000.0;

/// The most pebbles (expected) a scene may scatter.
pub const MAX_PEBBLES: f64 = 20_000_000.0;

/// Refuses a scene whose ground area (the area every camera of the trajectory sees, out to
/// `far_m`) would need more memory or time than a sequence is worth, before anything is
/// allocated: a large `speed_mps`, `height_m`, `far_m` or `n_frames`, or a small `cell_m`,
/// grows it.
fn check_extent(p: &SceneParams, [x0, y0, x1, y1]: [f64; 4]) -> Result<(), SynthError> {
    let (wx, wy) = (x1 - x0, y1 - y0);
    let cells = (wx / p.terrain.cell_m).ceil() * (wy / p.terrain.cell_m).ceil();
    let area = wx * wy;
    let too_big = |what: String| {
        Err(SynthError::InvalidInput(format!(
            "the scene's ground ({wx:.0} m x {wy:.0} m) needs {what}; lower \
             trajectory.speed_mps, camera.far_m, camera.height_m, image.n_frames or the \
             densities, or raise terrain.cell_m"
        )))
    };
    if !(cells.is_finite() && cells <= MAX_TERRAIN_CELLS) {
        return too_big(format!(
            "{cells:.3e} heightfield cells at terrain.cell_m = {} m, over the limit of {MAX_TERRAIN_CELLS:.3e}",
            p.terrain.cell_m
        ));
    }
    let rocks = p.rocks.density_per_m2 * area;
    if !(rocks.is_finite() && rocks <= MAX_ROCK_CANDIDATES) {
        return too_big(format!(
            "{rocks:.3e} rock candidates, over the limit of {MAX_ROCK_CANDIDATES:.0}"
        ));
    }
    if let Placement::Clustered {
        rocks_per_cluster, ..
    } = p.rocks.placement
    {
        // The jittered grid has at least one cluster, and each holds about this many rocks.
        let clustered = rocks.max(rocks_per_cluster);
        if !(clustered.is_finite() && clustered <= MAX_ROCK_CANDIDATES) {
            return too_big(format!(
                "{clustered:.3e} clustered rock candidates, over the limit of {MAX_ROCK_CANDIDATES:.0}"
            ));
        }
    }
    let pebbles = p.terrain.pebble_density_per_m2 * area;
    if !(pebbles.is_finite() && pebbles <= MAX_PEBBLES) {
        return too_big(format!(
            "{pebbles:.3e} pebbles, over the limit of {MAX_PEBBLES:.0}"
        ));
    }
    Ok(())
}

/// Draws rock positions and sizes (Golombek & Rapp law; uniform or Thomas-clustered).
fn place_rocks(
    p: &SceneParams,
    rng: &mut Rng,
    bounds: [f64; 4],
    area: f64,
    path: &[(f64, f64, f64)],
) -> Vec<RockSpec> {
    let r = &p.rocks;
    let [x0, y0, x1, y1] = bounds;
    let expected = r.density_per_m2 * area;
    let _ = expected;
    let mut centres: Vec<(f64, f64)> = Vec::new();
    // One point per cell of a jittered grid with cells of `cell_area`.
    let jittered = |rng: &mut Rng, cell_area: f64| {
        let s = cell_area.sqrt();
        let (nx, ny) = (
            ((x1 - x0) / s).ceil() as usize,
            ((y1 - y0) / s).ceil() as usize,
        );
        let mut pts = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                pts.push((
                    x0 + (i as f64 + rng.uniform()) * s,
                    y0 + (j as f64 + rng.uniform()) * s,
                ));
            }
        }
        pts
    };
    if r.density_per_m2 > 0.0 {
        match r.placement {
            Placement::Uniform => centres = jittered(rng, 1.0 / r.density_per_m2),
            Placement::Clustered {
                rocks_per_cluster,
                radius_m,
            } => {
                for (cx, cy) in jittered(rng, rocks_per_cluster / r.density_per_m2) {
                    let n = (rocks_per_cluster + rng.range(-1.0, 1.0)).round().max(1.0) as usize;
                    for _ in 0..n {
                        centres.push((cx + radius_m * rng.normal(), cy + radius_m * rng.normal()));
                    }
                }
            }
        }
    }
    let mut placed: Vec<RockSpec> = Vec::new();
    for (cx, cy) in centres {
        let d = sample_diameter(
            rng,
            r.diameter_min_m,
            r.diameter_max_m,
            r.size_decay / r.size_scale,
        );
        let spec = RockSpec {
            x: cx,
            y: cy,
            diameter_m: d,
            height_ratio: rng.range(r.height_ratio[0], r.height_ratio[1]),
            embed_fraction: rng.range(r.embed_fraction[0], r.embed_fraction[1]),
        };
        let clear = p.trajectory.clearance_m + d / 2.0;
        let near_path = path
            .iter()
            .any(|&(px, py, _)| (px - cx).hypot(py - cy) < clear);
        let overlaps = placed
            .iter()
            .any(|q| (q.x - cx).hypot(q.y - cy) < 0.45 * (q.diameter_m + d));
        if !near_path && !overlaps {
            placed.push(spec);
        }
    }
    placed
}

/// Keeps candidates that enter the view in random order until the estimated mean number of
/// annotatable rocks per frame reaches `rocks.target_per_frame`; drops the rest of those and
/// keeps every candidate that never gets large enough in view.
fn thin_to_target(
    p: &SceneParams,
    rng: &mut Rng,
    candidates: Vec<RockSpec>,
    poses: &[CameraPose],
    terrain: &Terrain,
    fpx: f64,
) -> Vec<RockSpec> {
    let (w, h) = (p.image.width as f64, p.image.height as f64);
    let (cx, cy) = ((w - 1.0) / 2.0, (h - 1.0) / 2.0);
    let min_px = p.annotation.min_visible_px.max(1) as f64;
    let n_frames = poses.len() as f64;
    // Frames (as a count) in which each candidate is estimated annotatable.
    let seen: Vec<f64> = candidates
        .iter()
        .map(|r| {
            let z =
                terrain.height(r.x, r.y) + r.diameter_m * r.height_ratio * (0.5 - r.embed_fraction);
            let q0 = [r.x, r.y, z];
            poses
                .iter()
                .filter(|pose| {
                    let q = sub(q0, pose.position);
                    let zc = dot(q, pose.forward);
                    if zc <= 1e-3 {
                        return false;
                    }
                    let u = cx + fpx * dot(q, pose.right) / zc;
                    let v = cy - fpx * dot(q, pose.up) / zc;
                    let d_px = fpx * r.diameter_m / zc;
                    let area = 0.6 * d_px * d_px * r.height_ratio.min(1.0) * 1.3;
                    (0.0..w).contains(&u) && (0.0..h).contains(&v) && area >= min_px
                })
                .count() as f64
        })
        .collect();
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    // Fisher–Yates with the scene's generator.
    for i in (1..order.len()).rev() {
        let j = (rng.uniform() * (i + 1) as f64) as usize;
        order.swap(i, j.min(i));
    }
    let target = p.rocks.target_per_frame * n_frames;
    let mut total = 0.0;
    let mut keep = vec![false; candidates.len()];
    for k in order {
        if seen[k] == 0.0 {
            // Never large enough to annotate: keep it as scenery.
            keep[k] = true;
            continue;
        }
        // Keep the rock if that brings the total closer to the target.
        if (total + seen[k] - target).abs() <= (total - target).abs() {
            total += seen[k];
            keep[k] = true;
        }
    }
    candidates
        .into_iter()
        .zip(keep)
        .filter_map(|(r, k)| k.then_some(r))
        .collect()
}

/// Inverse-CDF sample of `D⁻²` on `[a, b]`, thinned by `exp(−q (D − a))`.
fn sample_diameter(rng: &mut Rng, a: f64, b: f64, q: f64) -> f64 {
    if b <= a {
        return a;
    }
    loop {
        let u = rng.uniform();
        let d = 1.0 / (1.0 / a - u * (1.0 / a - 1.0 / b));
        if rng.uniform() < (-q * (d - a)).exp() {
            return d;
        }
    }
}

/// A convex rock body: an ellipsoid cut by random planes, in a local frame.
#[derive(Debug, Clone)]
pub(crate) struct Body {
    pub(crate) spec: RockSpec,
    pub(crate) centre: V3,
    /// Columns: local axes in world coordinates.
    pub(crate) axes: [V3; 3],
    pub(crate) radii: V3,
    /// `1 / radii`.
    pub(crate) inv_radii: V3,
    /// Planes `n · q <= d` in the unit-sphere space.
    pub(crate) planes: Vec<(V3, f64)>,
    pub(crate) bound_r: f64,
    pub(crate) albedo: [f32; 3],
    pub(crate) tex_seed: u64,
    pub(crate) pebble: bool,
    /// Radius of the footprint where the body emerges from the ground.
    pub(crate) foot_r: f64,
}

impl Body {
    fn new(
        spec: RockSpec,
        terrain: &Terrain,
        p: &SceneParams,
        seed: u64,
        k: u64,
        pebble: bool,
    ) -> Body {
        let mut rng = Rng::new(seed ^ 0xA5A5_0000, 1000 + k);
        let a = spec.diameter_m / 2.0;
        let b = a * rng.range(0.6, 1.0);
        let c = a * 2.0 * spec.height_ratio / 2.0 * 1.0;
        let yaw = rng.range(0.0, std::f64::consts::TAU);
        let tilt = rng.range(-0.25, 0.25);
        let (sy, cy) = yaw.sin_cos();
        let (st, ct) = tilt.sin_cos();
        let ax0 = [cy * ct, sy * ct, st];
        let ax1 = [-sy, cy, 0.0];
        let ax2 = cross(ax0, ax1);
        let n_facets = if pebble { 4 } else { p.rocks.n_facets };
        let planes = (0..n_facets)
            .map(|_| {
                let mut n = rng.unit_vector();
                // Facets on the buried underside are wasted: bias them upwards.
                n[2] = n[2].abs() * 0.8 - 0.1;
                (normalize(n), rng.range(0.55, 0.92))
            })
            .collect();
        let ground_z = terrain.height(spec.x, spec.y);
        let centre = [spec.x, spec.y, ground_z + c - 2.0 * c * spec.embed_fraction];
        let (base, spread) = if pebble {
            (p.terrain.albedo_rgb, 0.35)
        } else {
            (p.rocks.albedo_rgb, p.rocks.albedo_spread)
        };
        let level = 1.0 + spread * rng.range(-1.0, 1.0);
        let warm = rng.range(-0.4, 1.0);
        let tint = [
            0.12 * warm + rng.range(-0.03, 0.03),
            0.03 * warm,
            -0.12 * warm + rng.range(-0.03, 0.03),
        ];
        let albedo =
            [0, 1, 2].map(|i| ((base[i] * level * (1.0 + tint[i])).clamp(0.02, 0.95)) as f32);
        let depth = (centre[2] - ground_z) / c;
        let foot_r = 0.5 * (a + b) * (1.0 - depth * depth).max(0.05).sqrt();
        Body {
            spec,
            centre,
            axes: [ax0, ax1, ax2],
            radii: [a, b, c],
            inv_radii: [1.0 / a, 1.0 / b, 1.0 / c],
            planes,
            bound_r: a.max(b).max(c),
            albedo,
            tex_seed: rng.next_u64(),
            pebble,
            foot_r,
        }
    }

    /// Entry distance and outward unit normal of the ray `o + t d` (t > `t_min`), if it
    /// hits the body.
    #[inline]
    pub(crate) fn intersect(&self, o: V3, d: V3, t_min: f64) -> Option<(f64, V3)> {
        // Bounding-sphere rejection first.
        let oc = sub(o, self.centre);
        let b = dot(oc, d);
        let c = dot(oc, oc) - self.bound_r * self.bound_r;
        if b > 0.0 && c > 0.0 {
            return None;
        }
        if b * b - c * dot(d, d) < 0.0 {
            return None;
        }
        let inv = self.inv_radii;
        let ol = [
            dot(oc, self.axes[0]) * inv[0],
            dot(oc, self.axes[1]) * inv[1],
            dot(oc, self.axes[2]) * inv[2],
        ];
        let dl = [
            dot(d, self.axes[0]) * inv[0],
            dot(d, self.axes[1]) * inv[1],
            dot(d, self.axes[2]) * inv[2],
        ];
        let qa = dot(dl, dl);
        let qb = dot(ol, dl);
        let qc = dot(ol, ol) - 1.0;
        let disc = qb * qb - qa * qc;
        if disc < 0.0 {
            return None;
        }
        let s = disc.sqrt();
        let mut t0 = (-qb - s) / qa;
        let mut t1 = (-qb + s) / qa;
        let mut entry: Option<usize> = None;
        for (k, (n, dk)) in self.planes.iter().enumerate() {
            let denom = dot(*n, dl);
            let num = dk - dot(*n, ol);
            if denom.abs() < 1e-12 {
                if num < 0.0 {
                    return None;
                }
            } else if denom > 0.0 {
                t1 = t1.min(num / denom);
            } else {
                let t = num / denom;
                if t > t0 {
                    t0 = t;
                    entry = Some(k);
                }
            }
            if t0 > t1 {
                return None;
            }
        }
        if t0 <= t_min || t1 <= t0 {
            return None;
        }
        let nl = match entry {
            Some(k) => self.planes[k].0,
            None => add_scaled(ol, dl, t0),
        };
        let nl = [nl[0] * inv[0], nl[1] * inv[1], nl[2] * inv[2]];
        let nw = [
            self.axes[0][0] * nl[0] + self.axes[1][0] * nl[1] + self.axes[2][0] * nl[2],
            self.axes[0][1] * nl[0] + self.axes[1][1] * nl[1] + self.axes[2][1] * nl[2],
            self.axes[0][2] * nl[0] + self.axes[1][2] * nl[1] + self.axes[2][2] * nl[2],
        ];
        Some((t0, normalize(nw)))
    }

    /// Point in the body's local (unscaled) frame, for solid texturing.
    #[inline]
    pub(crate) fn local(&self, p: V3) -> V3 {
        let q = sub(p, self.centre);
        [
            dot(q, self.axes[0]),
            dot(q, self.axes[1]),
            dot(q, self.axes[2]),
        ]
    }
}
