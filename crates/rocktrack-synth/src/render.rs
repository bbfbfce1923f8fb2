//! Frame rendering, sensor simulation and ground truth from the object-id buffer.
//!
//! Each pixel casts one ray through its centre: rocks are ray-tested only when their
//! projected bounds cover the pixel's 16 × 16 tile, the terrain is ray-marched with
//! per-tile height maxima for empty-space skipping, and shadows come from a precomputed
//! terrain self-shadow map plus shadow rays against the rocks whose shadow footprint covers
//! the point. Ground truth (paper §5.4 describes the human annotation this imitates) is the
//! tight box of each rock's pixels in the id buffer.

use ndarray::Array2;
use rayon::prelude::*;
use rocktrack_core::{BBox, FrameLabels, FrameNumber, LabelledBox, Plane, RgbFrame, TrackId};

use crate::noise::{fbm2, mix64, value2, value3};
use crate::params::Reflectance;
use crate::scene::{Body, Scene, V3, add_scaled, dot, normalize, sub};

/// Visibility of one rock in one frame (every rock whose projection reaches the frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RockVisibility {
    /// Persistent id (rock index + 1).
    pub id: TrackId,
    /// Tight box of the visible pixels, `None` when no pixel is visible.
    pub bbox: Option<BBox>,
    /// Number of pixels showing this rock.
    pub visible_px: u64,
    /// Number of in-frame pixels whose ray hits the rock above the ground, whatever is in
    /// front of it (the area it would have without occlusion).
    pub unoccluded_px: u64,
    /// `visible_px / unoccluded_px` (0 when both are 0).
    pub visible_fraction: f64,
    /// Estimated fraction of the rock's image outside the frame, from its projected
    /// bounding sphere.
    pub truncation: f64,
    /// Whether the annotation rule ([`crate::AnnotationParams`]) labels it.
    pub annotated: bool,
}

/// One rendered frame with its id buffer and labels.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderedFrame {
    /// The image, integer values in [0, 255] (exactly what an 8-bit PNG stores).
    pub image: RgbFrame,
    /// Object id per pixel: `k + 1` for rock `k`, 0 for terrain, pebbles and sky.
    pub ids: Array2<u32>,
    /// The annotated rocks' boxes, in id order, confidence 1.
    pub gt: FrameLabels,
    /// Visibility of every rock that reaches the frame, in id order.
    pub visibility: Vec<RockVisibility>,
}

/// A sequence of frames with ground truth, as produced by [`Scene::render_sequence`] or
/// [`crate::pan_sequence`].
#[derive(Debug, Clone, PartialEq)]
pub struct SyntheticSequence {
    /// Sequence name (the MOTChallenge folder name).
    pub name: String,
    /// Frame rate, frames per second.
    pub fps: f64,
    /// The frames.
    pub frames: Vec<RgbFrame>,
    /// Ground truth per frame (frame numbers from 1).
    pub labels: Vec<FrameLabels>,
    /// Richer per-rock visibility per frame.
    pub visibility: Vec<Vec<RockVisibility>>,
    /// The full generating parameter set (TOML), to be written beside the sequence. For a
    /// scene it is `seed = N` followed by [`crate::SceneParams::to_toml_string`] (read it
    /// back with [`crate::SceneParams::from_sequence_toml`]); for a pan, the
    /// [`crate::PanParams`].
    pub params_toml: String,
}

impl SyntheticSequence {
    /// `(height, width)` of the frames (`(0, 0)` when empty).
    pub fn dim(&self) -> (usize, usize) {
        self.frames.first().map_or((0, 0), RgbFrame::dim)
    }

    /// Mean number of annotated boxes per frame.
    pub fn mean_boxes_per_frame(&self) -> f64 {
        if self.labels.is_empty() {
            return 0.0;
        }
        self.labels.iter().map(|l| l.boxes.len()).sum::<usize>() as f64 / self.labels.len() as f64
    }
}

const TILE: usize = 16;

/// One rendered row: linear radiance, ids and per-slot unoccluded hit counts.
type RowOutput = (Vec<[f32; 3]>, Vec<u32>, Vec<u32>);
const NO_SLOT: u32 = u32::MAX;

impl Scene {
    /// Renders frame `idx` (0-based). Rows are rendered in parallel; the result does not
    /// depend on the thread count.
    ///
    /// # Panics
    /// If `idx >= n_frames()`.
    pub fn render_frame(&self, idx: usize) -> RenderedFrame {
        assert!(idx < self.n_frames(), "frame index {idx} out of range");
        let p = &self.params;
        let (w, h) = (p.image.width, p.image.height);
        let pose = self.poses[idx];
        let o = pose.position;
        let fpx = self.focal_px;
        let (cx, cy) = ((w as f64 - 1.0) / 2.0, (h as f64 - 1.0) / 2.0);

        // Candidate bodies per tile.
        let (ntx, nty) = (w.div_ceil(TILE), h.div_ceil(TILE));
        let mut tiles: Vec<Vec<(u32, u32)>> = vec![Vec::new(); ntx * nty];
        let mut slots: Vec<(usize, f64)> = Vec::new(); // (rock index, truncation)
        for (k, b) in self.bodies.iter().enumerate() {
            let Some((bx0, by0, bx1, by1)) = project_bounds(b, &pose, fpx, cx, cy, w, h) else {
                continue;
            };
            let radius_px = 0.5 * (bx1 - bx0).min(by1 - by0);
            if radius_px < if b.pebble { 0.7 } else { 0.5 } {
                continue;
            }
            let (fx0, fy0, fx1, fy1) = (
                bx0.max(-0.5),
                by0.max(-0.5),
                bx1.min(w as f64 - 0.5),
                by1.min(h as f64 - 0.5),
            );
            if fx1 <= fx0 || fy1 <= fy0 {
                continue;
            }
            let slot = if k < self.n_rocks {
                slots.push((k, truncation(b, &pose, fpx, cx, cy, w, h)));
                (slots.len() - 1) as u32
            } else {
                NO_SLOT
            };
            let (tx0, tx1) = (
                ((fx0 + 0.5) as usize) / TILE,
                (((fx1 + 0.5) as usize).min(w - 1)) / TILE,
            );
            let (ty0, ty1) = (
                ((fy0 + 0.5) as usize) / TILE,
                (((fy1 + 0.5) as usize).min(h - 1)) / TILE,
            );
            for ty in ty0..=ty1 {
                for tx in tx0..=tx1 {
                    tiles[ty * ntx + tx].push((k as u32, slot));
                }
            }
        }

        let ctx = Ctx {
            scene: self,
            o,
            pixel_angle: 1.0 / fpx,
        };
        let rows: Vec<RowOutput> = (0..h)
            .into_par_iter()
            .map(|y| {
                let mut rad = vec![[0f32; 3]; w];
                let mut ids = vec![0u32; w];
                let mut unocc = vec![0u32; slots.len()];
                for x in 0..w {
                    let (u, v) = ((x as f64 - cx) / fpx, (y as f64 - cy) / fpx);
                    let d = normalize(add_scaled(
                        add_scaled(pose.forward, pose.right, u),
                        pose.up,
                        -v,
                    ));
                    let tile = &tiles[(y / TILE) * ntx + x / TILE];
                    let (c, id) = ctx.pixel(d, tile, &mut unocc);
                    rad[x] = c;
                    ids[x] = id;
                }
                (rad, ids, unocc)
            })
            .collect();

        let mut ids = Array2::<u32>::zeros((h, w));
        let mut planes = [
            Plane::zeros((h, w)),
            Plane::zeros((h, w)),
            Plane::zeros((h, w)),
        ];
        let mut unocc = vec![0u64; slots.len()];
        for (y, (rad, row_ids, row_unocc)) in rows.into_iter().enumerate() {
            for x in 0..w {
                ids[[y, x]] = row_ids[x];
                for c in 0..3 {
                    planes[c][[y, x]] = rad[x][c];
                }
            }
            for (a, b) in unocc.iter_mut().zip(row_unocc) {
                *a += b as u64;
            }
        }
        let image = self.sensor(planes, idx);
        let (gt, visibility) = self.ground_truth(idx, &ids, &slots, &unocc);
        RenderedFrame {
            image,
            ids,
            gt,
            visibility,
        }
    }

    /// Renders the frames `range` (0-based), frames in parallel.
    ///
    /// # Panics
    /// If the range exceeds `n_frames()`.
    pub fn render_frames(&self, range: std::ops::Range<usize>) -> Vec<RenderedFrame> {
        range
            .into_par_iter()
            .map(|i| self.render_frame(i))
            .collect()
    }

    /// Renders the whole sequence (frames in parallel), dropping the id buffers.
    pub fn render_sequence(&self) -> SyntheticSequence {
        let frames = self.render_frames(0..self.n_frames());
        let mut seq = SyntheticSequence {
            name: self.params.name.clone(),
            fps: self.params.image.fps,
            frames: Vec::with_capacity(frames.len()),
            labels: Vec::with_capacity(frames.len()),
            visibility: Vec::with_capacity(frames.len()),
            params_toml: format!("seed = {}\n{}", self.seed, self.params.to_toml_string()),
        };
        for f in frames {
            seq.frames.push(f.image);
            seq.labels.push(f.gt);
            seq.visibility.push(f.visibility);
        }
        seq
    }

    fn ground_truth(
        &self,
        idx: usize,
        ids: &Array2<u32>,
        slots: &[(usize, f64)],
        unocc: &[u64],
    ) -> (FrameLabels, Vec<RockVisibility>) {
        // Per-rock pixel bounds from the id buffer.
        let mut slot_of = vec![NO_SLOT; self.n_rocks + 1];
        for (s, &(k, _)) in slots.iter().enumerate() {
            slot_of[k + 1] = s as u32;
        }
        let mut bounds = vec![(usize::MAX, usize::MAX, 0usize, 0usize, 0u64); slots.len()];
        for ((y, x), &id) in ids.indexed_iter() {
            if id == 0 {
                continue;
            }
            let s = slot_of[id as usize];
            if s == NO_SLOT {
                continue;
            }
            let b = &mut bounds[s as usize];
            b.0 = b.0.min(x);
            b.1 = b.1.min(y);
            b.2 = b.2.max(x);
            b.3 = b.3.max(y);
            b.4 += 1;
        }
        let a = &self.params.annotation;
        let mut vis: Vec<RockVisibility> = slots
            .iter()
            .zip(&bounds)
            .zip(unocc)
            .filter(|((_, b), u)| b.4 > 0 || **u > 0)
            .map(|((&(k, truncation), b), &u)| {
                let visible_px = b.4;
                let unoccluded_px = u.max(visible_px);
                let visible_fraction = if unoccluded_px > 0 {
                    visible_px as f64 / unoccluded_px as f64
                } else {
                    0.0
                };
                let bbox = (visible_px > 0).then(|| BBox::from_pixel_range(b.0, b.1, b.2, b.3));
                let annotated = visible_px >= a.min_visible_px.max(1)
                    && visible_fraction >= a.min_visible_fraction
                    && truncation <= a.max_truncation;
                RockVisibility {
                    id: TrackId(k as u64 + 1),
                    bbox,
                    visible_px,
                    unoccluded_px,
                    visible_fraction,
                    truncation,
                    annotated,
                }
            })
            .collect();
        vis.sort_by_key(|v| v.id);
        let boxes = vis
            .iter()
            .filter(|v| v.annotated)
            .filter_map(|v| {
                v.bbox.map(|bbox| LabelledBox {
                    id: v.id,
                    bbox,
                    confidence: 1.0,
                })
            })
            .collect();
        (
            FrameLabels {
                frame: FrameNumber::from_index(idx),
                boxes,
            },
            vis,
        )
    }

    /// Exposure, vignetting, blur, shot and read noise, gamma and 8-bit quantisation.
    fn sensor(&self, mut planes: [Plane; 3], idx: usize) -> RgbFrame {
        let s = &self.params.sensor;
        if s.blur_sigma_px > 0.0 {
            for pl in planes.iter_mut() {
                *pl = gaussian_blur(pl, s.blur_sigma_px as f32);
            }
        }
        let (h, w) = planes[0].dim();
        let frame_seed = mix64(self.seed ^ mix64(0x5E45_0000 + idx as u64));
        let (cx, cy) = ((w as f32 - 1.0) / 2.0, (h as f32 - 1.0) / 2.0);
        let r2max = cx * cx + cy * cy;
        let full = s.full_well_e as f32;
        let read = s.read_noise_e as f32;
        let lut = gamma_lut(s.gamma);
        let exposure = s.exposure as f32;
        let vig = s.vignetting as f32;
        let out: Vec<Plane> = planes
            .into_par_iter()
            .enumerate()
            .map(|(c, pl)| {
                let mut o = pl;
                let seed_c = mix64(frame_seed ^ (c as u64 + 1));
                let read2 = read * read;
                let scale = exposure * full;
                for (y, mut row) in o.rows_mut().into_iter().enumerate() {
                    let dy = y as f32 - cy;
                    let row_seed = mix64(seed_c ^ (y as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
                    for (x, v) in row.iter_mut().enumerate() {
                        let dx = x as f32 - cx;
                        let r2 = (dx * dx + dy * dy) / r2max;
                        let fall = 1.0 - vig * r2 * (1.0 - 0.3 * r2);
                        let e = (*v * scale * fall).max(0.0);
                        let g = approx_gauss(mix64(row_seed ^ x as u64));
                        let e = e + (e + read2).sqrt() * g;
                        let sig = (e / full).clamp(0.0, 1.0);
                        *v = lut[(sig * (LUT_SIZE - 1) as f32) as usize] as f32;
                    }
                }
                o
            })
            .collect();
        let mut it = out.into_iter();
        // Invariant: three planes in, three planes of one shape out.
        let (r, g, b) = (
            it.next().expect("red"),
            it.next().expect("green"),
            it.next().expect("blue"),
        );
        RgbFrame::new(r, g, b).expect("planes share a shape")
    }
}

const LUT_SIZE: usize = 1 << 14;

/// `round(255 · s^(1/gamma))` for `s = i / (LUT_SIZE − 1)`.
fn gamma_lut(gamma: f64) -> Vec<u8> {
    (0..LUT_SIZE)
        .map(|i| (255.0 * (i as f64 / (LUT_SIZE - 1) as f64).powf(1.0 / gamma)).round() as u8)
        .collect()
}

/// An approximately standard-normal deviate from 64 random bits: the sum of four 16-bit
/// uniforms (Irwin–Hall), centred and scaled to unit variance.
#[inline]
fn approx_gauss(h: u64) -> f32 {
    let s = (h & 0xFFFF) + ((h >> 16) & 0xFFFF) + ((h >> 32) & 0xFFFF) + (h >> 48);
    (s as f32 / 65535.0 - 2.0) * 1.732_050_8
}

/// Per-frame shading context.
struct Ctx<'a> {
    scene: &'a Scene,
    o: V3,
    pixel_angle: f64,
}

impl Ctx<'_> {
    /// Radiance and id of one ray.
    #[inline]
    fn pixel(&self, d: V3, tile: &[(u32, u32)], unocc: &mut [u32]) -> ([f32; 3], u32) {
        let sc = self.scene;
        let terrain = &sc.terrain;
        let mut best: Option<(f64, V3, usize, u32)> = None;
        for &(k, slot) in tile {
            let b = &sc.bodies[k as usize];
            if let Some((t, n)) = b.intersect(self.o, d, 1e-4) {
                if slot != NO_SLOT {
                    let q = add_scaled(self.o, d, t);
                    if q[2] >= terrain.height(q[0], q[1]) - 1e-4 {
                        unocc[slot as usize] += 1;
                    }
                }
                if best.is_none_or(|bb| t < bb.0) {
                    best = Some((t, n, k as usize, slot));
                }
            }
        }
        let far = sc.params.camera.far_m;
        let t_max = best.map_or(far, |b| b.0.min(far));
        if let Some(t) = terrain.march(self.o, d, t_max, self.pixel_angle) {
            let q = add_scaled(self.o, d, t);
            return (self.shade_ground(q, d, t, terrain.normal(q[0], q[1])), 0);
        }
        if let Some((t, n, k, _)) = best {
            let b = &sc.bodies[k];
            let q = add_scaled(self.o, d, t);
            let id = if b.pebble { 0 } else { k as u32 + 1 };
            return (self.shade_rock(b, k, q, d, t, n), id);
        }
        if d[2] < -1e-6 {
            // Beyond the far distance: a flat plane at the mean height, under haze.
            let t = (self.o[2] - terrain.mean) / -d[2];
            let q = add_scaled(self.o, d, t);
            return (self.shade_ground(q, d, t, [0.0, 0.0, 1.0]), 0);
        }
        (self.sky(d), 0)
    }

    fn sky(&self, d: V3) -> [f32; 3] {
        let l = &self.scene.params.lighting;
        let e = d[2].clamp(0.0, 1.0).powf(0.5);
        [0, 1, 2].map(|c| {
            (l.sky_horizon_rgb[c] + (l.sky_zenith_rgb[c] - l.sky_horizon_rgb[c]) * e) as f32
        })
    }

    /// Direct-light visibility at `q` from rocks (excluding `skip`).
    #[inline]
    fn rock_shadow(&self, q: V3, skip: usize) -> f64 {
        let sc = self.scene;
        for &k in sc.shadow_grid.at(q[0], q[1]) {
            let k = k as usize;
            if k == skip {
                continue;
            }
            if sc.bodies[k].intersect(q, sc.sun, 1e-5).is_some() {
                return 0.0;
            }
        }
        1.0
    }

    /// Reflected light factor for a surface with normal `n`, viewed along `d`.
    #[inline]
    fn light(&self, q: V3, n: V3, d: V3, skip: usize, ao: f64) -> f64 {
        let sc = self.scene;
        let l = &sc.params.lighting;
        let mu0 = dot(n, sc.sun);
        let mut direct = 0.0;
        if mu0 > 0.0 {
            let vis = sc.terrain.lit(q[0], q[1]) * self.rock_shadow(q, skip);
            if vis > 0.0 {
                let mu = (-dot(n, d)).max(0.05);
                let brdf = match l.reflectance {
                    Reflectance::Lambert => mu0,
                    Reflectance::LommelSeeliger => {
                        let w = l.lunar_lambert_l;
                        (1.0 - w) * mu0 + w * 2.0 * mu0 / (mu0 + mu) * (0.5 + 0.5 * mu0)
                    }
                };
                direct = l.sun_irradiance * brdf * vis;
            }
        }
        let ambient = l.ambient * (0.55 + 0.45 * n[2]) * ao;
        direct * ao.sqrt() + ambient
    }

    fn haze(&self, c: [f32; 3], t: f64) -> [f32; 3] {
        let l = &self.scene.params.lighting;
        if l.haze_distance_m <= 0.0 {
            return c;
        }
        let a = (1.0 - (-t / l.haze_distance_m).exp()) as f32;
        [0, 1, 2].map(|i| c[i] * (1.0 - a) + a * l.sky_horizon_rgb[i] as f32 * 0.9)
    }

    fn shade_ground(&self, q: V3, d: V3, t: f64, n: V3) -> [f32; 3] {
        let sc = self.scene;
        let tp = &sc.params.terrain;
        let foot = (t * self.pixel_angle / (-dot(n, d)).max(0.2)) as f32;
        let (x, y) = (q[0] as f32, q[1] as f32);
        let s = sc.seed;
        let big = fbm2(s ^ 11, x, y, tp.albedo_scale_m as f32, 0.55, foot, 4);
        let grain = fbm2(s ^ 12, x, y, tp.grain_scale_m as f32 * 4.0, 0.7, foot, 3);
        let tint = fbm2(s ^ 13, x, y, tp.albedo_scale_m as f32 * 2.7, 0.5, foot, 1);
        // Speckles: darker and lighter grains at the grain scale, band-limited.
        let cell = tp.grain_scale_m as f32;
        let speck = if foot < cell * 2.0 {
            let v = value2(s ^ 14, x / cell, y / cell);
            let w = (1.0 - foot / (cell * 2.0)).clamp(0.0, 1.0);
            if v.abs() > 0.8 {
                w * v.signum() * (v.abs() - 0.8) * 2.5
            } else {
                0.0
            }
        } else {
            0.0
        };
        let m = 1.0
            + tp.albedo_contrast as f32 * big * 1.6
            + tp.grain_contrast as f32 * (grain * 1.4 + speck);
        let alb = [
            tp.albedo_rgb[0] as f32 * m * (1.0 + 0.08 * tint),
            tp.albedo_rgb[1] as f32 * m,
            tp.albedo_rgb[2] as f32 * m * (1.0 - 0.08 * tint),
        ];
        // Contact occlusion near rock bases.
        let mut ao = 1.0;
        let k_ao = sc.params.lighting.contact_occlusion;
        if k_ao > 0.0 {
            for &k in sc.shadow_grid.at(q[0], q[1]) {
                let b = &sc.bodies[k as usize];
                if b.pebble {
                    // A pebble's contact darkening is below a pixel.
                    continue;
                }
                let rf = b.foot_r;
                let (ex, ey) = (q[0] - b.centre[0], q[1] - b.centre[1]);
                let dist = (ex * ex + ey * ey).sqrt();
                let u = ((dist - rf) / (0.6 * rf + 1e-6)).clamp(0.0, 1.0);
                if u < 1.0 {
                    ao *= 1.0 - k_ao * (1.0 - u) * (1.0 - u);
                }
            }
        }
        let light = self.light(q, n, d, usize::MAX, ao) as f32;
        self.haze(alb.map(|a| a.max(0.0) * light), t)
    }

    fn shade_rock(&self, b: &Body, k: usize, q: V3, d: V3, t: f64, n: V3) -> [f32; 3] {
        let sc = self.scene;
        let loc = b.local(q);
        let scale = (b.bound_r * 0.35) as f32;
        let (x, y, z) = (
            loc[0] as f32 / scale,
            loc[1] as f32 / scale,
            loc[2] as f32 / scale,
        );
        let foot = (t * self.pixel_angle) as f32 / scale;
        let mut tex = value3(b.tex_seed, x, y, z) * 0.6;
        if foot < 0.25 {
            tex += value3(b.tex_seed ^ 1, x * 4.1, y * 4.1, z * 4.1) * 0.4;
        }
        if foot < 0.06 {
            tex += value3(b.tex_seed ^ 2, x * 16.3, y * 16.3, z * 16.3) * 0.3;
        }
        let contrast = if b.pebble {
            0.2
        } else {
            sc.params.rocks.texture_contrast as f32
        };
        let m = 1.0 + contrast * tex * 1.5;
        // Dust settles on upward-facing facets.
        let dust = (n[2].max(0.0) * 0.25) as f32;
        let ground = sc.params.terrain.albedo_rgb;
        let alb = [0, 1, 2].map(|c| (b.albedo[c] * m) * (1.0 - dust) + ground[c] as f32 * dust);
        let light = self.light(q, n, d, k, 1.0) as f32;
        self.haze(alb.map(|a| a.max(0.0) * light), t)
    }
}

/// Conservative pixel bounds `(x0, y0, x1, y1)` of a body, from its bounding cube's
/// corners; `None` when it is entirely behind the camera. Bodies straddling the image plane
/// get the whole frame.
fn project_bounds(
    b: &Body,
    pose: &crate::CameraPose,
    fpx: f64,
    cx: f64,
    cy: f64,
    w: usize,
    h: usize,
) -> Option<(f64, f64, f64, f64)> {
    let q = sub(b.centre, pose.position);
    let zc = dot(q, pose.forward);
    let r = b.bound_r;
    if zc < -r * 1.8 {
        return None;
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for corner in 0..8 {
        let off = [
            if corner & 1 == 0 { -r } else { r },
            if corner & 2 == 0 { -r } else { r },
            if corner & 4 == 0 { -r } else { r },
        ];
        let p = [q[0] + off[0], q[1] + off[1], q[2] + off[2]];
        let z = dot(p, pose.forward);
        if z < 1e-3 {
            if b.pebble {
                return None;
            }
            return Some((-0.5, -0.5, w as f64 - 0.5, h as f64 - 0.5));
        }
        let u = cx + fpx * dot(p, pose.right) / z;
        let v = cy - fpx * dot(p, pose.up) / z;
        x0 = x0.min(u);
        x1 = x1.max(u);
        y0 = y0.min(v);
        y1 = y1.max(v);
    }
    Some((x0 - 0.5, y0 - 0.5, x1 + 0.5, y1 + 0.5))
}

/// Estimated fraction of a rock's image outside the frame: one minus the in-frame share of
/// the box of its projected bounding sphere (centre ± `fpx · r / depth`); 0 for a rock
/// straddling the image plane.
fn truncation(
    b: &Body,
    pose: &crate::CameraPose,
    fpx: f64,
    cx: f64,
    cy: f64,
    w: usize,
    h: usize,
) -> f64 {
    let q = sub(b.centre, pose.position);
    let zc = dot(q, pose.forward);
    let r = 0.5 * (b.radii[0] + b.radii[1]).max(b.radii[2]);
    if zc <= r {
        return 0.0;
    }
    let (u, v) = (
        cx + fpx * dot(q, pose.right) / zc,
        cy - fpx * dot(q, pose.up) / zc,
    );
    let rp = fpx * r / zc;
    let (x0, x1, y0, y1) = (u - rp, u + rp, v - rp, v + rp);
    let inside = (x1.min(w as f64 - 0.5) - x0.max(-0.5)).max(0.0)
        * (y1.min(h as f64 - 0.5) - y0.max(-0.5)).max(0.0);
    (1.0 - inside / (4.0 * rp * rp)).clamp(0.0, 1.0)
}

/// Separable Gaussian blur with edge clamping.
pub(crate) fn gaussian_blur(src: &Plane, sigma: f32) -> Plane {
    let radius = (3.0 * sigma).ceil() as usize;
    let kernel: Vec<f32> = (0..=2 * radius)
        .map(|i| {
            let d = i as f32 - radius as f32;
            (-(d * d) / (2.0 * sigma * sigma)).exp()
        })
        .collect();
    let sum: f32 = kernel.iter().sum();
    let kernel: Vec<f32> = kernel.iter().map(|k| k / sum).collect();
    let (h, w) = src.dim();
    // Invariant: planes built by this crate are in standard (row-major, contiguous) layout.
    let data = src.as_standard_layout();
    let data = data.as_slice().expect("contiguous plane");
    let clamp = |i: isize, n: usize| i.clamp(0, n as isize - 1) as usize;
    let mut tmp = vec![0f32; h * w];
    for y in 0..h {
        let row = &data[y * w..(y + 1) * w];
        let out = &mut tmp[y * w..(y + 1) * w];
        for (x, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            if x >= radius && x + radius < w {
                for (k, v) in kernel.iter().zip(&row[x - radius..=x + radius]) {
                    acc += k * v;
                }
            } else {
                for (i, k) in kernel.iter().enumerate() {
                    acc += k * row[clamp(x as isize + i as isize - radius as isize, w)];
                }
            }
            *o = acc;
        }
    }
    let mut out = vec![0f32; h * w];
    for y in 0..h {
        let dst = &mut out[y * w..(y + 1) * w];
        for (i, k) in kernel.iter().enumerate() {
            let yy = clamp(y as isize + i as isize - radius as isize, h);
            let src_row = &tmp[yy * w..(yy + 1) * w];
            for (d, v) in dst.iter_mut().zip(src_row) {
                *d += k * v;
            }
        }
    }
    // Invariant: `out` has exactly h * w elements.
    Plane::from_shape_vec((h, w), out).expect("shape matches")
}
