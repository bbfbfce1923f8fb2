//! The verifier's feature vector of a candidate (issue #17, step 4). Every feature is
//! dimensionless (normalised by the frame's noise scale σ, the candidate's size or the frame
//! size) so that one model serves frames of any size, exposure and bit depth.

use rocktrack_contour::{hu_moments, span_moments};
use rocktrack_core::{BBox, Point};

use crate::candidates::{Candidate, Prepared};
use crate::integral::Integral;

/// Names of the features, in vector order; a model file records them and is refused when
/// they differ.
pub const FEATURE_NAMES: [&str; 35] = [
    "log_area",
    "log_box_area",
    "rel_size",
    "log_aspect",
    "fill",
    "mean_abs_detrended",
    "bright_fraction",
    "ring_contrast",
    "ring_texture",
    "inside_std",
    "edge_ratio",
    "edge_strength",
    "otsu_separability",
    "eccentricity",
    "solidity",
    "hu1",
    "hu2",
    "shadow_alignment",
    "shadow_separation",
    "saliency_mean",
    "saliency_ratio",
    "depth_below_horizon",
    "y_rel",
    "masked_fraction",
    "kind",
    "threshold_sigma",
    "frame_log_sigma",
    "frame_texture",
    "bright_up_sun",
    "dark_up_sun",
    "bright_down_sun",
    "dark_down_sun",
    "colour",
    "chroma_contrast",
    "chroma_abs",
];

/// Number of features.
pub const N_FEATURES: usize = FEATURE_NAMES.len();

/// The frame's shading direction: the mean unit vector from the bright part to the dark part
/// of the merged candidates (a proxy for the sun's azimuth in the image), and its consistency
/// (length of the mean vector, 0 = no agreement, 1 = all candidates agree).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ShadingDirection {
    /// Unit vector, or zero when no candidate has both parts.
    pub direction: Point,
    /// In `[0, 1]`.
    pub consistency: f64,
}

/// Per-frame inputs of the features besides the candidate itself.
pub(crate) struct FrameContext<'a> {
    pub prep: &'a Prepared,
    pub shading: ShadingDirection,
    pub saliency: Option<&'a Integral>,
    /// Mean gradient of the ground over σ: how textured the terrain is.
    pub frame_texture: f64,
    /// `(depth below horizon, masked fraction)` of a candidate.
    pub scene: &'a dyn Fn(&Candidate) -> (f64, f64),
}

/// Bright and dark pixel counts and centroids of a candidate.
pub(crate) struct Parts {
    n_bright: f64,
    n_dark: f64,
    bright: Point,
    dark: Point,
}

pub(crate) fn parts(c: &Candidate, prep: &Prepared) -> Parts {
    let (mut nb, mut nd) = (0.0, 0.0);
    let (mut bx, mut by, mut dx, mut dy) = (0.0, 0.0, 0.0, 0.0);
    for r in c.runs() {
        for x in r.x_start..r.x_end {
            if prep.detrended[[r.y, x]] >= 0.0 {
                nb += 1.0;
                bx += x as f64;
                by += r.y as f64;
            } else {
                nd += 1.0;
                dx += x as f64;
                dy += r.y as f64;
            }
        }
    }
    let mean = |s: f64, n: f64| if n > 0.0 { s / n } else { 0.0 };
    Parts {
        n_bright: nb,
        n_dark: nd,
        bright: Point::new(mean(bx, nb), mean(by, nb)),
        dark: Point::new(mean(dx, nd), mean(dy, nd)),
    }
}

/// The shading direction of a frame from its merged candidates (weights: the smaller part).
pub(crate) fn shading_direction(cands: &[Candidate], parts: &[Parts]) -> ShadingDirection {
    let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
    for (c, p) in cands.iter().zip(parts) {
        if c.kind != crate::CandidateKind::Merged || p.n_bright == 0.0 || p.n_dark == 0.0 {
            continue;
        }
        let (vx, vy) = (p.dark.x - p.bright.x, p.dark.y - p.bright.y);
        let len = vx.hypot(vy);
        if len < 1e-9 {
            continue;
        }
        let weight = p.n_bright.min(p.n_dark);
        sx += weight * vx / len;
        sy += weight * vy / len;
        sw += weight;
    }
    let len = sx.hypot(sy);
    if sw == 0.0 || len < 1e-12 {
        return ShadingDirection::default();
    }
    ShadingDirection {
        direction: Point::new(sx / len, sy / len),
        consistency: len / sw,
    }
}

/// The feature vector of `c` (names in [`FEATURE_NAMES`]).
pub(crate) fn features(
    c: &Candidate,
    p: &Parts,
    ctx: &FrameContext<'_>,
) -> ([f64; N_FEATURES], [f64; 7]) {
    let prep = ctx.prep;
    let (h, w) = prep.dim();
    let sigma = prep.sigma;
    let b = c.bbox;
    let (x0, y0) = (b.x as usize, b.y as usize);
    let (x1, y1) = (b.right() as usize, b.bottom() as usize);
    let box_area = b.area().max(1.0);
    let pad = (0.35 * box_area.sqrt()).max(3.0) as usize;
    let (px0, py0) = (x0.saturating_sub(pad), y0.saturating_sub(pad));
    let (px1, py1) = ((x1 + pad).min(w), (y1 + pad).min(h));
    let padded_area = ((px1 - px0) * (py1 - py0)) as f64;
    let ring_area = (padded_area - box_area).max(1.0);

    let stats = |t: &Integral| {
        let inner = t.sum(x0, y0, x1, y1);
        let outer = t.sum(px0, py0, px1, py1) - inner;
        (inner / box_area, outer / ring_area)
    };
    let (g_in, g_ring) = stats(&prep.sum_grey);
    let (g2_in, g2_ring) = stats(&prep.sum_grey2);
    let (grad_in, grad_ring) = stats(&prep.sum_grad);
    let std_in = (g2_in - g_in * g_in).max(0.0).sqrt();
    let std_ring = (g2_ring - g_ring * g_ring).max(0.0).sqrt();

    // Pixel statistics and moments of the candidate's own pixels.
    let mut abs_d = 0.0;
    for r in c.runs() {
        for x in r.x_start..r.x_end {
            abs_d += f64::from(prep.detrended[[r.y, x]].abs());
        }
    }
    let moments = span_moments(c.runs().iter().map(|r| (r.y, r.x_start..r.x_end)));
    let hu = hu_moments(&moments);
    let (mu20, mu02, mu11) = (moments.mu20, moments.mu02, moments.mu11);
    let root = ((mu20 - mu02).powi(2) + 4.0 * mu11 * mu11).sqrt();
    let (l_max, l_min) = ((mu20 + mu02 + root) / 2.0, (mu20 + mu02 - root) / 2.0);
    let eccentricity = if l_max > 0.0 {
        (1.0 - (l_min / l_max).max(0.0)).sqrt()
    } else {
        0.0
    };
    let hull = hull_area(c);
    let solidity = if hull > 0.0 {
        (c.area / hull).min(1.0)
    } else {
        1.0
    };

    // Shadow pairing: the bright → dark vector against the frame's shading direction.
    let n_parts = p.n_bright + p.n_dark;
    let (alignment, separation) = if p.n_bright > 0.0 && p.n_dark > 0.0 {
        let (vx, vy) = (p.dark.x - p.bright.x, p.dark.y - p.bright.y);
        let len = vx.hypot(vy);
        let cos = if len > 1e-9 {
            (vx * ctx.shading.direction.x + vy * ctx.shading.direction.y) / len
        } else {
            0.0
        };
        (cos * ctx.shading.consistency, len / c.area.sqrt())
    } else {
        (0.0, 0.0)
    };

    let (sal_mean, sal_ratio) = match ctx.saliency {
        Some(t) => {
            let inner = t.sum(x0, y0, x1, y1) / box_area;
            let outer = (t.sum(px0, py0, px1, py1) - t.sum(x0, y0, x1, y1)) / ring_area;
            (inner / 255.0, (inner + 1.0) / (outer + 1.0))
        }
        None => (0.0, 1.0),
    };
    let (depth, masked) = (ctx.scene)(c);
    let otsu = otsu_separability(prep, px0, py0, px1, py1);
    // What lies beside the candidate towards the sun and away from it: a rock casts its
    // shadow down-sun; a cast shadow has its rock up-sun; a crater is lit on its far wall.
    let side = |sign: f64| {
        let reach = 0.75 * b.width.max(b.height);
        let dx = sign * ctx.shading.direction.x * reach;
        let dy = sign * ctx.shading.direction.y * reach;
        let clamp = |v: f64, hi: usize| v.round().clamp(0.0, hi as f64) as usize;
        let (sx0, sy0) = (clamp(b.x + dx, w), clamp(b.y + dy, h));
        let (sx1, sy1) = (clamp(b.right() + dx, w), clamp(b.bottom() + dy, h));
        let n = ((sx1.saturating_sub(sx0)) * (sy1.saturating_sub(sy0))).max(1) as f64;
        (
            prep.sum_bright.sum(sx0, sy0, sx1, sy1) / n,
            prep.sum_dark.sum(sx0, sy0, sx1, sy1) / n,
        )
    };
    let (bright_up, dark_up) = side(-1.0);
    let (bright_down, dark_down) = side(1.0);
    // Colour: how the candidate's chromaticity differs from its ring's and from the local
    // background (0 on grey frames, which the `colour` feature tells apart).
    let (colour, chroma_contrast, chroma_abs) = match &prep.chroma {
        Some(ch) => {
            let (c_in, c_ring) = stats(&ch.sum);
            let mut abs_c = 0.0;
            for r in c.runs() {
                for x in r.x_start..r.x_end {
                    abs_c += f64::from(ch.detrended[[r.y, x]].abs());
                }
            }
            (1.0, (c_in - c_ring) / ch.sigma, abs_c / c.area / ch.sigma)
        }
        None => (0.0, 0.0, 0.0),
    };
    let log_hu = |v: f64| v.abs().max(1e-12).log10();
    let values = [
        c.area.ln(),
        box_area.ln(),
        box_area.sqrt() / (w.max(h) as f64),
        (b.width / b.height).ln(),
        c.area / box_area,
        abs_d / c.area / sigma,
        if n_parts > 0.0 {
            p.n_bright / n_parts
        } else {
            0.5
        },
        (g_in - g_ring) / sigma,
        std_ring / sigma,
        std_in / sigma,
        (grad_in + 1.0) / (grad_ring + 1.0),
        grad_in / sigma,
        otsu,
        eccentricity,
        solidity,
        log_hu(hu[0]),
        log_hu(hu[1]),
        alignment,
        separation,
        sal_mean,
        sal_ratio,
        depth,
        c.centroid.y / h as f64,
        masked,
        c.kind.code(),
        c.threshold_sigma,
        sigma.ln(),
        ctx.frame_texture,
        bright_up,
        dark_up,
        bright_down,
        dark_down,
        colour,
        chroma_contrast,
        chroma_abs,
    ];
    (values, hu)
}

/// Area of the convex hull of the candidate's pixel squares (corner points of each run).
fn hull_area(c: &Candidate) -> f64 {
    let mut pts: Vec<(f64, f64)> = Vec::with_capacity(c.runs().len() * 4);
    for r in c.runs() {
        let (a, e, y) = (r.x_start as f64, r.x_end as f64, r.y as f64);
        pts.extend([(a, y), (e, y), (a, y + 1.0), (e, y + 1.0)]);
    }
    pts.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    pts.dedup();
    if pts.len() < 3 {
        return 0.0;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut hull: Vec<(f64, f64)> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &(f64, f64)>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    let n = hull.len();
    let mut twice = 0.0;
    for i in 0..n {
        let (a, b) = (hull[i], hull[(i + 1) % n]);
        twice += a.0 * b.1 - b.0 * a.1;
    }
    twice.abs() / 2.0
}

/// Otsu's between-class variance over the total variance of the grey window
/// `[x0, x1) × [y0, y1)` (0 for a flat window): how well one threshold splits the
/// candidate's neighbourhood into two populations.
fn otsu_separability(prep: &Prepared, x0: usize, y0: usize, x1: usize, y1: usize) -> f64 {
    let mut hist = [0u64; 256];
    for y in y0..y1 {
        for x in x0..x1 {
            hist[usize::from(prep.grey[[y, x]])] += 1;
        }
    }
    let n: u64 = hist.iter().sum();
    if n == 0 {
        return 0.0;
    }
    let n = n as f64;
    let mean: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &c)| i as f64 * c as f64)
        .sum::<f64>()
        / n;
    let var: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &c)| (i as f64 - mean).powi(2) * c as f64)
        .sum::<f64>()
        / n;
    if var <= 0.0 {
        return 0.0;
    }
    let (mut w0, mut s0, mut best) = (0.0, 0.0, 0.0f64);
    for (i, &c) in hist.iter().enumerate() {
        w0 += c as f64 / n;
        s0 += i as f64 * c as f64 / n;
        let w1 = 1.0 - w0;
        if w0 <= 0.0 || w1 <= 0.0 {
            continue;
        }
        let m0 = s0 / w0;
        let m1 = (mean - s0) / w1;
        best = best.max(w0 * w1 * (m0 - m1).powi(2));
    }
    best / var
}

/// Whether `b` lies mostly (more than `frac` of its area) inside `other`.
pub(crate) fn contained(b: &BBox, other: &BBox, frac: f64) -> bool {
    b.area() > 0.0 && b.intersection_area(other) > frac * b.area()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::CandidateKind;
    use rocktrack_segment::Run;

    fn square(n: usize) -> Candidate {
        let runs: Vec<Run> = (0..n)
            .map(|y| Run {
                y: y + 2,
                x_start: 3,
                x_end: 3 + n,
                label: 1,
            })
            .collect();
        Candidate {
            kind: CandidateKind::Bright,
            threshold_sigma: 3.0,
            bbox: BBox::from_pixel_range(3, 2, 2 + n, 1 + n),
            centroid: Point::new(3.0 + (n as f64 - 1.0) / 2.0, 2.0 + (n as f64 - 1.0) / 2.0),
            area: (n * n) as f64,
            runs,
            scale: 1,
        }
    }

    #[test]
    fn a_square_is_solid_and_round() {
        let c = square(6);
        assert_eq!(hull_area(&c), 36.0);
        // An L shape: 2 of a 3×3 block's rows cut short → hull larger than the area.
        let mut l = square(3);
        l.runs[0].x_end = 4;
        l.runs[1].x_end = 4;
        l.area = 5.0;
        let hull = hull_area(&l);
        assert!(hull > 5.0 && hull < 9.0, "{hull}");
    }

    #[test]
    fn containment_is_relative_to_the_smaller_box() {
        let big = BBox::new(0.0, 0.0, 10.0, 10.0).unwrap();
        let small = BBox::new(2.0, 2.0, 4.0, 4.0).unwrap();
        assert!(contained(&small, &big, 0.7));
        assert!(!contained(&big, &small, 0.7));
    }
}
