//! The saliency model written as spec §1 states it, for the spec DEFAULTs
//! ([`SaliencyParams::default`](crate::SaliencyParams::default)): `f64` throughout, no lanes,
//! no rayon, one plain loop per formula, readable top to bottom as the algorithm.
//!
//! **The spec defines the answer.** [`crate::SaliencyDetector`] is the fast path (`f32`, fused
//! passes, SIMD); its tests compare it with this module with stated tolerances on the maps
//! and exact equality of Otsu's level and the ROI boxes (`tests/reference.rs`). The `digest`
//! example guards the bits of the fast path itself across optimisations; this module guards
//! its meaning.
//!
//! ```
//! use rocktrack_core::{Frame, Plane};
//! use rocktrack_saliency::reference;
//!
//! let img = Plane::from_shape_fn((64, 80), |(y, x)| {
//!     let d2 = (x as f32 - 50.0).powi(2) + (y as f32 - 30.0).powi(2);
//!     if d2 < 64.0 { 200.0 } else { 50.0 }
//! });
//! let s = reference::saliency(&Frame::Grey(img));
//! assert_eq!(s.saliency.dim(), (4, 5)); // level 4 = 1/16
//! let rois = reference::rois(&s.saliency, (64, 80));
//! assert_eq!(rois.boxes.len(), 1);
//! ```

use ndarray::Array2;
use rocktrack_core::{BBox, Frame};
use rocktrack_segment::{Connectivity, Histogram, connected_components, otsu_level};

/// A map in `f64`, indexed `[y, x]`.
pub type Map = Array2<f64>;

/// The range `M` of N(·) (spec §1.5).
const M: f64 = 10.0;
/// Centre levels and centre–surround distances (spec §1.4).
const CENTRES: [usize; 3] = [2, 3, 4];
const DELTAS: [usize; 2] = [3, 4];
/// The level of the conspicuity maps and S (spec §1.6).
const MAP_LEVEL: usize = 4;
/// Orientations in degrees (spec §1.3).
const THETAS: [f64; 4] = [0.0, 45.0, 90.0, 135.0];

/// The reference's maps of one frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceSaliency {
    /// S at level 4.
    pub saliency: Map,
    /// Ī, C̄ (`None` for grey frames) and Ō at level 4, before their final N.
    pub intensity: Map,
    /// C̄.
    pub colour: Option<Map>,
    /// Ō.
    pub orientation: Map,
}

/// The reference's ROIs of one frame (spec §1.7).
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceRois {
    /// The quantised frame-size map.
    pub u8_map: Array2<u8>,
    /// Otsu's level `t*` (0 for a flat map); the foreground is `u8_map > level`.
    pub level: u8,
    /// One box per 8-connected blob, in raster order of the blobs' first pixels.
    pub boxes: Vec<BBox>,
}

/// Spec §1.1–§1.6: S, Ī, C̄ and Ō of `frame` (levels 0 … 8, Gabor orientation, N then
/// REDUCE, S the mean of the normalised conspicuity maps).
///
/// # Panics
/// If the frame is empty.
pub fn saliency(frame: &Frame) -> ReferenceSaliency {
    let (h, w) = frame.dim();
    assert!(h > 0 && w > 0, "saliency of an empty frame");
    let (intensity, opponents) = channels(frame);
    let pyr_i = pyramid(intensity);
    // Ī = ⊕ N(I(c, s)).
    let i_bar = across_scales(|c, s| centre_surround(&pyr_i[c], &pyr_i[s]), &pyr_i);
    // C̄ = ⊕ [N(RG(c, s)) + N(BY(c, s))], double opponency |(R−G)(c) ⊖ (R−G)(s)|.
    let c_bar = opponents.map(|(rg, by)| {
        let (pyr_rg, pyr_by) = (pyramid(rg), pyramid(by));
        let rg_bar = across_scales(|c, s| centre_surround(&pyr_rg[c], &pyr_rg[s]), &pyr_i);
        let by_bar = across_scales(|c, s| centre_surround(&pyr_by[c], &pyr_by[s]), &pyr_i);
        rg_bar + by_bar
    });
    // Ō = Σ_θ N(⊕ N(O(c, s, θ))), O(σ, θ) the Gabor energy of I(σ) for σ = 2 … 8.
    let mut o_bar = Map::zeros(pyr_i[MAP_LEVEL].dim());
    for theta in THETAS {
        let pair = gabor_pair(theta);
        let o: Vec<Map> = pyr_i
            .iter()
            .enumerate()
            .map(|(l, level)| {
                if l >= 2 {
                    gabor_energy(level, &pair)
                } else {
                    Map::zeros((0, 0))
                }
            })
            .collect();
        let sum = across_scales(|c, s| centre_surround(&o[c], &o[s]), &pyr_i);
        o_bar = o_bar + normalize(&sum);
    }
    // S = (N(Ī) + N(C̄) + N(Ō)) / 3, or the mean of two for grey input.
    let mut s = normalize(&i_bar) + normalize(&o_bar);
    let mut n = 2.0;
    if let Some(c) = &c_bar {
        s = s + normalize(c);
        n += 1.0;
    }
    ReferenceSaliency {
        saliency: s / n,
        intensity: i_bar,
        colour: c_bar,
        orientation: o_bar,
    }
}

/// Spec §1.7–§1.8: S upsampled to `frame_dim` (half-pixel bilinear), min–max stretched to
/// `[0, 255]` and rounded half to even, Otsu's level, the foreground `> t*` and its
/// 8-connected blobs' boxes. A flat map gives no ROI.
pub fn rois(saliency: &Map, frame_dim: (usize, usize)) -> ReferenceRois {
    let up = resize(saliency, frame_dim);
    let lo = up.iter().fold(f64::INFINITY, |m, &v| m.min(v));
    let hi = up.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    let u8_map = if hi > lo {
        up.mapv(|v| (255.0 * (v - lo) / (hi - lo)).round_ties_even() as u8)
    } else {
        Array2::zeros(frame_dim)
    };
    let hist = Histogram::from_u8(u8_map.view());
    if hi <= lo {
        return ReferenceRois {
            u8_map,
            level: 0,
            boxes: Vec::new(),
        };
    }
    let level = otsu_level(&hist);
    let mask = u8_map.mapv(|v| v > level);
    let boxes = connected_components(mask.view(), Connectivity::Eight)
        .blobs
        .iter()
        .map(|b| b.bbox)
        .collect();
    ReferenceRois {
        u8_map,
        level,
        boxes,
    }
}

/// Spec §1.1: `I = (r + g + b)/3`; where `10·(r + g + b) > max(r + g + b)` the colours are
/// divided by I, elsewhere they are 0; the broadly tuned `R, G, B, Y` (negative values
/// clamped to 0) give the opponent planes `R − G` and `B − Y`. Grey frames have no colour.
fn channels(frame: &Frame) -> (Map, Option<(Map, Map)>) {
    let rgb = match frame {
        Frame::Grey(p) => return (p.mapv(f64::from), None),
        Frame::Rgb(rgb) => rgb,
    };
    let (r, g, b) = (
        rgb.r().mapv(f64::from),
        rgb.g().mapv(f64::from),
        rgb.b().mapv(f64::from),
    );
    let sum = &r + &g + &b;
    let max_sum = sum.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    let (h, w) = sum.dim();
    let (mut rg, mut by) = (Map::zeros((h, w)), Map::zeros((h, w)));
    for y in 0..h {
        for x in 0..w {
            if 10.0 * sum[[y, x]] > max_sum {
                let i = sum[[y, x]] / 3.0;
                let (rn, gn, bn) = (r[[y, x]] / i, g[[y, x]] / i, b[[y, x]] / i);
                let big_r = (rn - (gn + bn) / 2.0).max(0.0);
                let big_g = (gn - (rn + bn) / 2.0).max(0.0);
                let big_b = (bn - (rn + gn) / 2.0).max(0.0);
                let big_y = ((rn + gn) / 2.0 - (rn - gn).abs() / 2.0 - bn).max(0.0);
                rg[[y, x]] = big_r - big_g;
                by[[y, x]] = big_b - big_y;
            }
        }
    }
    (sum / 3.0, Some((rg, by)))
}

/// Reflect-101 (`… 2 1 | 0 1 2 … n−1 | n−2 …`, repeated; a 1-sample axis reflects onto
/// itself).
fn reflect101(i: isize, n: usize) -> usize {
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

/// Spec §1.2: levels 0 … 8, each REDUCE of the one before: `[1 4 6 4 1]/16` in y and x,
/// reflect-101, the even samples kept (`⌈n/2⌉`).
fn pyramid(level0: Map) -> Vec<Map> {
    let mut levels = vec![level0];
    while levels.len() < 9 {
        // Invariant: `levels` starts with level 0.
        let next = reduce(levels.last().expect("level 0"));
        levels.push(next);
    }
    levels
}

/// One REDUCE step (spec §1.2).
fn reduce(src: &Map) -> Map {
    const K: [f64; 5] = [1.0, 4.0, 6.0, 4.0, 1.0];
    let (h, w) = src.dim();
    let (oh, ow) = (h.div_ceil(2), w.div_ceil(2));
    let vertical = Map::from_shape_fn((oh, w), |(i, x)| {
        (0..5)
            .map(|t| K[t] * src[[reflect101(2 * i as isize + t as isize - 2, h), x]])
            .sum::<f64>()
            / 16.0
    });
    Map::from_shape_fn((oh, ow), |(i, j)| {
        (0..5)
            .map(|t| K[t] * vertical[[i, reflect101(2 * j as isize + t as isize - 2, w)]])
            .sum::<f64>()
            / 16.0
    })
}

/// Spec §1.3 item 2: the 9 × 9 Gabor pair at `theta_deg` (period 7, σ = 7/3, phases 0° and
/// 90°, carrier along `u = y cos θ − x sin θ`), each kernel made zero-mean, then unit L2.
fn gabor_pair(theta_deg: f64) -> [Map; 2] {
    let (period, sigma, r) = (7.0f64, 7.0f64 / 3.0, 4isize);
    let (s, c) = theta_deg.to_radians().sin_cos();
    [0.0, std::f64::consts::FRAC_PI_2].map(|phase| {
        let raw = Map::from_shape_fn((9, 9), |(i, j)| {
            let (y, x) = ((i as isize - r) as f64, (j as isize - r) as f64);
            let u = y * c - x * s;
            let envelope = (-(x * x + y * y) / (2.0 * sigma * sigma)).exp();
            envelope * (2.0 * std::f64::consts::PI * u / period + phase).cos()
        });
        let mean = raw.sum() / 81.0;
        let centred = raw.mapv(|v| v - mean);
        let norm = centred.iter().map(|v| v * v).sum::<f64>().sqrt();
        centred / norm
    })
}

/// `|level ⋆ even| + |level ⋆ odd|` (correlation, reflect-101 borders).
fn gabor_energy(level: &Map, [even, odd]: &[Map; 2]) -> Map {
    let (h, w) = level.dim();
    Map::from_shape_fn((h, w), |(y, x)| {
        let (mut e, mut o) = (0.0, 0.0);
        for i in 0..9 {
            for j in 0..9 {
                let sy = reflect101(y as isize + i as isize - 4, h);
                let sx = reflect101(x as isize + j as isize - 4, w);
                e += even[[i, j]] * level[[sy, sx]];
                o += odd[[i, j]] * level[[sy, sx]];
            }
        }
        e.abs() + o.abs()
    })
}

/// Spec §1.4–§1.6: `⊕_{c, s} N(f(c, s))`: each centre–surround map normalised at its centre
/// level `c`, brought to level 4 by REDUCE steps, and added up.
fn across_scales(f: impl Fn(usize, usize) -> Map, pyr: &[Map]) -> Map {
    let mut sum = Map::zeros(pyr[MAP_LEVEL].dim());
    for c in CENTRES {
        for d in DELTAS {
            let mut m = normalize(&f(c, c + d));
            for _ in c..MAP_LEVEL {
                m = reduce(&m);
            }
            sum = sum + m;
        }
    }
    sum
}

/// Spec §1.4: `|A(c) ⊖ B(s)|`, the surround upsampled onto the centre's grid.
fn centre_surround(centre: &Map, surround: &Map) -> Map {
    let up = resize(surround, centre.dim());
    (centre - &up).mapv(f64::abs)
}

/// Half-pixel bilinear resampling (OpenCV `INTER_LINEAR`: `src = (dst + 0.5)·in/out − 0.5`,
/// clamped to the edge samples).
fn resize(src: &Map, (h, w): (usize, usize)) -> Map {
    let (sh, sw) = src.dim();
    let taps = |d: usize, n_in: usize, n_out: usize| {
        let s = ((d as f64 + 0.5) * n_in as f64 / n_out as f64 - 0.5).max(0.0);
        let i0 = (s.floor() as usize).min(n_in - 1);
        let i1 = (i0 + 1).min(n_in - 1);
        let f = if i0 == n_in - 1 { 0.0 } else { s - i0 as f64 };
        (i0, i1, f)
    };
    Map::from_shape_fn((h, w), |(y, x)| {
        let (y0, y1, fy) = taps(y, sh, h);
        let (x0, x1, fx) = taps(x, sw, w);
        let row = |yy: usize| src[[yy, x0]] * (1.0 - fx) + src[[yy, x1]] * fx;
        row(y0) * (1.0 - fy) + row(y1) * fy
    })
}

/// Spec §1.5, Itti 1998's N(·): rectify; stretch linearly to `[0, M]` (a flat map becomes
/// 0); the local maxima are the interior pixels `≥` their four neighbours and `≥ M/10`; `m̄`
/// is their mean without the first pixel (raster order) attaining the global maximum, when
/// that pixel is one of them; the map is multiplied by `(M − m̄)²` for two or more maxima,
/// by `M²` for one, and left as it is for none.
pub fn normalize(map: &Map) -> Map {
    let rect = map.mapv(|v| v.max(0.0));
    let lo = rect.iter().fold(f64::INFINITY, |m, &v| m.min(v));
    let hi = rect.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
    if hi <= lo {
        return Map::zeros(map.dim());
    }
    let x = rect.mapv(|v| (v - lo) * M / (hi - lo));
    let (h, w) = x.dim();
    let mut maxima = Vec::new();
    for y in 1..h.saturating_sub(1) {
        for c in 1..w.saturating_sub(1) {
            let v = x[[y, c]];
            let neighbours = [x[[y - 1, c]], x[[y + 1, c]], x[[y, c - 1]], x[[y, c + 1]]];
            if v >= M / 10.0 && neighbours.iter().all(|&n| v >= n) {
                maxima.push((y, c));
            }
        }
    }
    // The first pixel in raster order that attains the global maximum.
    let first_global = rect
        .indexed_iter()
        .find(|(_, v)| **v == hi)
        .map(|((y, c), _)| (y, c));
    let factor = match maxima.len() {
        0 => 1.0,
        1 => M * M,
        n => {
            let sum: f64 = maxima.iter().map(|&p| x[p]).sum();
            let excluded = first_global.filter(|g| maxima.contains(g));
            let mean = match excluded {
                Some(g) => (sum - x[g]) / (n - 1) as f64,
                None => sum / n as f64,
            };
            (M - mean) * (M - mean)
        }
    };
    x * factor
}
