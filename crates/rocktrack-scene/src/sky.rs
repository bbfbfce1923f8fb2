//! Sky detection on a 4× reduced grey image: block texture, runs of smooth blocks hanging from
//! the top border, coherence checks, then a per-column scan for the horizon.

use ndarray::ArrayView2;

use rocktrack_core::{Mask, row_slice};

use crate::SceneParams;

/// Frame pixels per reduced cell side (the reduction is a 4×4 block mean; `reduce` sums a
/// cell's four columns explicitly).
pub(crate) const CELL: usize = 4;
/// Reduced cells per block side (a block is 16×16 frame pixels).
pub(crate) const BLOCK: usize = 4;
/// Reduced columns on each side of a column in the horizon's median smoothing.
const MEDIAN_HALF_WINDOW: usize = 2;
/// A block is noise-like when its reduced-image texture is at most this many times its
/// frame-resolution texture divided by [`CELL`] (exactly 1 for white noise).
const NOISE_LIKE: f32 = 1.5;

/// What the sky detector found: for every frame column the number of sky rows from the top.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Sky {
    /// `sky_rows[x]`: rows `0 .. sky_rows[x]` of column `x` are sky.
    pub(crate) sky_rows: Vec<usize>,
}

/// The reduced image and its texture planes, row-major `rh × rw`.
struct Reduced {
    rh: usize,
    rw: usize,
    /// 4×4 block means.
    mean: Vec<f32>,
    /// `|R[x−1] − 2R[x] + R[x+1]|` (edges copy their inner neighbour).
    tex_h: Vec<f32>,
    /// `|R[y−1] − 2R[y] + R[y+1]|` (edges copy their inner neighbour).
    tex_v: Vec<f32>,
    /// The same texture measured on the frame itself (`|Δ²ₓ| + |Δ²ᵧ|` of frame pixels),
    /// sampled on the second frame row of each cell; 0 where the cell has no such interior row.
    fine: Vec<f32>,
}

fn reduce(grey: ArrayView2<'_, f32>) -> Reduced {
    let (h, w) = grey.dim();
    let rh = h.div_ceil(CELL);
    let rw = w.div_ceil(CELL);
    // Column sums of each cell row first (a vectorisable row add), then four columns at a time;
    // the summation order is fixed: rows top to bottom, then columns left to right.
    let mut sums = vec![0.0f32; rh * rw];
    let mut scratch = Vec::new();
    let mut colsum = vec![0.0f32; w];
    let cell_sums = |colsum: &[f32], out: &mut [f32]| {
        let full = colsum.chunks_exact(CELL);
        let tail = full.remainder();
        for (o, c) in out.iter_mut().zip(full) {
            *o = ((c[0] + c[1]) + c[2]) + c[3];
        }
        if !tail.is_empty() {
            out[colsum.len() / CELL] = tail.iter().fold(0.0f32, |s, &v| s + v);
        }
    };
    for ry in 0..rh {
        colsum.fill(0.0);
        for y in ry * CELL..((ry + 1) * CELL).min(h) {
            let row = row_slice(grey, y, &mut scratch);
            for (c, &v) in colsum.iter_mut().zip(row) {
                *c += v;
            }
        }
        cell_sums(&colsum, &mut sums[ry * rw..(ry + 1) * rw]);
    }
    // Frame-resolution texture on one row per cell (the second), interior pixels only.
    let mut fine = vec![0.0f32; rh * rw];
    if w >= 3 {
        let (mut up, mut mid, mut down) = (Vec::new(), Vec::new(), Vec::new());
        let mut t = vec![0.0f32; w];
        for ry in 0..rh {
            let y = ry * CELL + 1;
            if y + 1 >= h {
                continue;
            }
            let a = row_slice(grey, y - 1, &mut up);
            let b = row_slice(grey, y, &mut mid);
            let c = row_slice(grey, y + 1, &mut down);
            for x in 1..w - 1 {
                t[x] = (b[x - 1] - 2.0 * b[x] + b[x + 1]).abs() + (a[x] - 2.0 * b[x] + c[x]).abs();
            }
            // The border pixels have no texture sample: t[0] and t[w − 1] stay 0.
            let acc = &mut fine[ry * rw..(ry + 1) * rw];
            cell_sums(&t, acc);
            for (rx, v) in acc.iter_mut().enumerate() {
                let x_lo = (rx * CELL).max(1);
                let x_hi = ((rx + 1) * CELL).min(w - 1);
                if x_hi > x_lo {
                    *v /= (x_hi - x_lo) as f32;
                }
            }
        }
    }
    let mut mean = sums;
    for ry in 0..rh {
        let ny = (h - ry * CELL).min(CELL) as f32;
        for rx in 0..rw {
            let nx = (w - rx * CELL).min(CELL) as f32;
            mean[ry * rw + rx] /= ny * nx;
        }
    }
    let mut tex_h = vec![0.0f32; rh * rw];
    let mut tex_v = vec![0.0f32; rh * rw];
    if rw >= 3 {
        for ry in 0..rh {
            let m = &mean[ry * rw..(ry + 1) * rw];
            let t = &mut tex_h[ry * rw..(ry + 1) * rw];
            for x in 1..rw - 1 {
                t[x] = (m[x - 1] - 2.0 * m[x] + m[x + 1]).abs();
            }
            t[0] = t[1];
            t[rw - 1] = t[rw - 2];
        }
    }
    if rh >= 3 {
        for ry in 1..rh - 1 {
            for x in 0..rw {
                let i = ry * rw + x;
                tex_v[i] = (mean[i - rw] - 2.0 * mean[i] + mean[i + rw]).abs();
            }
        }
        let (first, last) = (0, (rh - 1) * rw);
        tex_v.copy_within(rw..2 * rw, first);
        tex_v.copy_within(last - rw..last, last);
    }
    Reduced {
        rh,
        rw,
        mean,
        tex_h,
        tex_v,
        fine,
    }
}

/// Per-block statistics, row-major `bh × bw`.
struct Blocks {
    bh: usize,
    bw: usize,
    /// Mean of `tex_h + tex_v` over the block's cells.
    tex: Vec<f32>,
    /// Mean of `tex_h` over the block's cells.
    tex_h: Vec<f32>,
    /// Mean grey level.
    mean: Vec<f32>,
    /// Mean of the frame-resolution texture over the block's cells.
    fine: Vec<f32>,
    /// More than half of the block's frame pixels are in the static mask.
    hardware: Vec<bool>,
}

fn blocks(red: &Reduced, static_mask: Option<&Mask>, frame: (usize, usize)) -> Blocks {
    let (rh, rw) = (red.rh, red.rw);
    let bh = rh.div_ceil(BLOCK);
    let bw = rw.div_ceil(BLOCK);
    let mut tex = vec![0.0f32; bh * bw];
    let mut tex_h = vec![0.0f32; bh * bw];
    let mut mean = vec![0.0f32; bh * bw];
    let mut fine = vec![0.0f32; bh * bw];
    let mut cells = vec![0u32; bh * bw];
    for ry in 0..rh {
        for rx in 0..rw {
            let i = ry * rw + rx;
            let b = (ry / BLOCK) * bw + rx / BLOCK;
            tex[b] += red.tex_h[i] + red.tex_v[i];
            tex_h[b] += red.tex_h[i];
            mean[b] += red.mean[i];
            fine[b] += red.fine[i];
            cells[b] += 1;
        }
    }
    for b in 0..bh * bw {
        let n = cells[b] as f32;
        tex[b] /= n;
        tex_h[b] /= n;
        mean[b] /= n;
        fine[b] /= n;
    }
    let mut hardware = vec![false; bh * bw];
    if let Some(m) = static_mask {
        let (h, w) = frame;
        let side = CELL * BLOCK;
        let mut count = vec![0u32; bh * bw];
        for ((y, x), &v) in m.indexed_iter() {
            if v {
                count[(y / side) * bw + x / side] += 1;
            }
        }
        for by in 0..bh {
            let ny = (h - by * side).min(side);
            for bx in 0..bw {
                let nx = (w - bx * side).min(side);
                let b = by * bw + bx;
                hardware[b] = 2 * count[b] as usize > ny * nx;
            }
        }
    }
    Blocks {
        bh,
        bw,
        tex,
        tex_h,
        mean,
        fine,
        hardware,
    }
}

/// The lower median (element `(n − 1) / 2` in ascending total order); `None` when empty.
fn lower_median(mut v: Vec<f32>) -> Option<f32> {
    if v.is_empty() {
        return None;
    }
    v.sort_unstable_by(f32::total_cmp);
    Some(v[(v.len() - 1) / 2])
}

/// Finds the sky of a frame, or `None` when no coherent, distinct sky hangs from the top
/// border (the conservative answer).
pub(crate) fn detect_sky(
    grey: ArrayView2<'_, f32>,
    static_mask: Option<&Mask>,
    p: &SceneParams,
) -> Option<Sky> {
    let (h, w) = grey.dim();
    // Too small to hold two block rows of sky and ground, or two block columns.
    if h < 2 * CELL * BLOCK || w < 2 * CELL * BLOCK {
        return None;
    }
    let red = reduce(grey);
    let blk = blocks(&red, static_mask, (h, w));
    let (bh, bw) = (blk.bh, blk.bw);

    // Ground reference: the bottom half's median block texture, floored at the noise level.
    let ground: Vec<usize> = (bh / 2 * bw..bh * bw)
        .filter(|&b| !blk.hardware[b])
        .collect();
    let ground_tex = lower_median(ground.iter().map(|&b| blk.tex[b]).collect())?;
    let ground_tex_h = lower_median(ground.iter().map(|&b| blk.tex_h[b]).collect())?;
    let reference = f64::from(ground_tex).max(p.noise_floor);
    let smooth_below = (p.smooth_ratio * reference) as f32;

    // Runs of sky-like blocks hanging from the top border, per block column: smooth (far
    // below the ground's texture) or noise-like (no structure beyond the frame-resolution
    // noise: white noise's texture drops exactly CELL-fold under the CELL×CELL mean), and no
    // brightness step from the block above.
    let sky_like = |b: usize| {
        !blk.hardware[b]
            && (blk.tex[b] < smooth_below || blk.tex[b] <= NOISE_LIKE * blk.fine[b] / CELL as f32)
    };
    let step = p.min_contrast.max(1.0) as f32;
    let run: Vec<usize> = (0..bw)
        .map(|bx| {
            (0..bh)
                .take_while(|&by| {
                    let b = by * bw + bx;
                    sky_like(b) && (by == 0 || (blk.mean[b] - blk.mean[b - bw]).abs() <= step)
                })
                .count()
        })
        .collect();

    // Coherence: the sky spans most columns whose top is not hardware.
    let counted = (0..bw).filter(|&bx| !blk.hardware[bx]).count();
    let sky_cols: Vec<usize> = (0..bw).filter(|&bx| run[bx] > 0).collect();
    if sky_cols.is_empty() || (sky_cols.len() as f64) < p.min_sky_columns * counted as f64 {
        return None;
    }
    // There is ground below it.
    let median_run = lower_median(sky_cols.iter().map(|&bx| run[bx] as f32).collect())?;
    if f64::from(median_run) * (CELL * BLOCK) as f64 > p.max_horizon_fraction * h as f64 {
        return None;
    }
    // Distinct from the ground just below: brighter or darker, or far smoother.
    let sky_blocks: Vec<usize> = sky_cols
        .iter()
        .flat_map(|&bx| (0..run[bx]).map(move |by| by * bw + bx))
        .collect();
    let sky_mean = sky_blocks
        .iter()
        .fold(0.0f64, |s, &b| s + f64::from(blk.mean[b]))
        / sky_blocks.len() as f64;
    let sky_tex = lower_median(sky_blocks.iter().map(|&b| blk.tex[b]).collect())?;
    let sky_tex_h = lower_median(sky_blocks.iter().map(|&b| blk.tex_h[b]).collect())?;
    // The band below skips the first block under the run, which may still hold the horizon.
    let below: Vec<usize> = sky_cols
        .iter()
        .filter(|&&bx| run[bx] < bh)
        .map(|&bx| (run[bx] + 1).min(bh - 1) * bw + bx)
        .filter(|&b| !blk.hardware[b])
        .collect();
    if below.is_empty() {
        return None;
    }
    let below_mean = below
        .iter()
        .fold(0.0f64, |s, &b| s + f64::from(blk.mean[b]))
        / below.len() as f64;
    let contrast = (sky_mean - below_mean).abs();
    let strong_contrast = contrast >= p.min_contrast;
    let far_smoother = f64::from(sky_tex) <= p.distinct_texture_ratio * reference;
    if !strong_contrast && !far_smoother {
        return None;
    }

    // Per reduced column: the first of two consecutive rows that look like ground (row
    // texture above the midpoint of sky and ground, or a brightness step from the sky above).
    let ground_row_tex = f64::from(ground_tex_h).max(0.5 * reference);
    // Row texture marks ground only where the ground is clearly more textured than the sky.
    let row_tex_above = if ground_row_tex > 2.0 * f64::from(sky_tex_h) {
        (0.5 * (f64::from(sky_tex_h) + ground_row_tex)) as f32
    } else {
        f32::INFINITY
    };
    let step_above = (0.5 * p.min_contrast).max(1.0) as f32;
    let (rh, rw) = (red.rh, red.rw);
    let mut est = vec![0usize; rw];
    let mut flags = vec![false; rh + 1];
    let mut refs = vec![0.0f32; rh];
    for (rx, e) in est.iter_mut().enumerate() {
        // The scan may follow the sky down to one block below the deepest run of this and the
        // neighbouring block columns (a noisy block can cut a column's run short); when it
        // finds no ground it falls back to this column's own run.
        let bx = rx / BLOCK;
        let run_b = run[bx];
        let run_near = run[bx.saturating_sub(1)..=(bx + 1).min(bw - 1)]
            .iter()
            .copied()
            .max()
            .unwrap_or(0);
        if run_near == 0 {
            continue;
        }
        let limit = rh.min((run_near + 1) * BLOCK + 1);
        let mut bright = [false; 2];
        for r in 0..limit {
            let tex = red.tex_h[r * rw + rx];
            let v = red.mean[r * rw + rx];
            refs[r] = if r < 2 {
                red.mean[rx]
            } else if flags[r - 2] {
                refs[r - 2]
            } else {
                red.mean[(r - 2) * rw + rx]
            };
            let is_bright = (v - refs[r]).abs() > step_above;
            flags[r] = tex > row_tex_above || is_bright;
            if r > 0 && flags[r - 1] && flags[r] {
                bright = [bright[1], is_bright];
                break;
            }
            bright = [bright[1], is_bright];
        }
        // The end of the scan counts as ground.
        flags[limit] = true;
        let found = (0..limit).find(|&r| flags[r] && flags[r + 1]);
        let boundary = found.unwrap_or(run_b * BLOCK);
        // A reduced row flagged as ground may hold up to three sky rows, and the row above
        // it up to three ground rows: the first ground row is at least 4·boundary − 3.
        let coarse = (CELL * boundary).saturating_sub(CELL - 1).min(h);
        // Where a brightness step marked the boundary, find it on the frame's own rows: the
        // first row (from the coarse bound down to the end of the flagged pair) with a pixel
        // of the cell column more than twice the step, or a mean more than the step, away
        // from the sky above.
        *e = match found {
            Some(b) if strong_contrast && b > 0 && (bright[0] || bright[1]) => {
                let sky_ref = refs[b];
                let (xa, xb) = (rx * CELL, ((rx + 1) * CELL).min(w));
                (coarse..(CELL * (b + 2)).min(h))
                    .find(|&y| {
                        let row = grey.row(y);
                        let (mut sum, mut dev) = (0.0f32, 0.0f32);
                        for x in xa..xb {
                            sum += row[x];
                            dev = dev.max((row[x] - sky_ref).abs());
                        }
                        let mean = sum / (xb - xa) as f32;
                        (mean - sky_ref).abs() > step_above || dev > 2.0 * step_above
                    })
                    // One row of safety: the row above may hold ground as bright as the sky.
                    .map_or(coarse, |y| y.saturating_sub(1).max(coarse))
            }
            _ => coarse,
        };
    }
    // Median over neighbouring columns removes deep spikes; shallow values are kept.
    let smoothed: Vec<usize> = (0..rw)
        .map(|rx| {
            let lo = rx.saturating_sub(MEDIAN_HALF_WINDOW);
            let hi = (rx + MEDIAN_HALF_WINDOW).min(rw - 1);
            let mut win: Vec<usize> = est[lo..=hi].to_vec();
            win.sort_unstable();
            win[(win.len() - 1) / 2].min(est[rx])
        })
        .collect();
    let sky_rx = smoothed.iter().filter(|&&s| s > 0).count();
    if (sky_rx as f64) < p.min_sky_columns * (counted * BLOCK).min(rw) as f64 {
        return None;
    }
    let sky_rows = (0..w).map(|x| smoothed[x / CELL]).collect();
    Some(Sky { sky_rows })
}
