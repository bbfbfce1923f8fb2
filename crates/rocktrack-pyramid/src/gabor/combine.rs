//! The combine step of [`GaborPlan`](super::GaborPlan): each pair's energy from the shared
//! separable products, `|Σ_even c_j P_j| + |Σ_odd c_j P_j|`, in [`LANES`] lanes with the
//! sums accumulated from 0 in list order (code moved unchanged from `gabor.rs`).

use super::*;

/// `out[x] = |Σ_even c_j P_j[off + x]| + |Σ_odd c_j P_j[off + x]|` for one pair over the
/// product rows `prods` (each at least `off` plus `out.len()` rounded up to [`LANES`] samples,
/// the samples past `off + out.len()` finite filler), each sum accumulated from 0 in list
/// order.
#[inline(always)]
pub(super) fn combine(
    prods: &[Vec<f32>],
    off: usize,
    combo: &[Vec<(usize, f32)>; 2],
    out: &mut [f32],
) {
    macro_rules! fixed {
        ($($e:literal, $d:literal);*) => {
            match (combo[0].len(), combo[1].len()) {
                $(($e, $d) => combine_fixed::<$e, $d>(prods, off, combo, out),)*
                _ => combine_blocks(prods, off, combo, out),
            }
        };
    }
    fixed!(1, 1; 1, 2; 1, 3; 2, 1; 2, 2; 2, 3; 3, 1; 3, 2; 3, 3)
}

/// [`combine`] for sums of `E` and `D` terms, in blocks of [`LANES`] columns with the terms
/// fixed. Every block is a whole one, read from the pitched product rows (the last block of a
/// row whose width is not a multiple of [`LANES`] is formed in full and only its first
/// samples are kept): a plain loop over `x` left a scalar epilogue of up to 32 samples per
/// row, which cost more than the vectorised body on these narrow rows. (A `step_by` loop over
/// blocks, as in the lanes module: over `as_chunks` blocks the compiler vectorised across
/// blocks, with gathers.)
#[inline(always)]
pub(super) fn combine_fixed<const E: usize, const D: usize>(
    prods: &[Vec<f32>],
    off: usize,
    combo: &[Vec<(usize, f32)>; 2],
    out: &mut [f32],
) {
    let w = out.len();
    let pitch = w.next_multiple_of(LANES);
    // (Plain loops rather than `array::from_fn`, which may stay out of line in AVX2 code.)
    let mut te: [(&[f32], f32); E] = [(&[], 0.0); E];
    let mut td: [(&[f32], f32); D] = [(&[], 0.0); D];
    for (slot, &(j, c)) in te.iter_mut().zip(&combo[0]) {
        *slot = (&prods[j][off..off + pitch], c);
    }
    for (slot, &(j, c)) in td.iter_mut().zip(&combo[1]) {
        *slot = (&prods[j][off..off + pitch], c);
    }
    let full = w - w % LANES;
    for x in (0..full).step_by(LANES) {
        let block = combine_block(&te, &td, x);
        out[x..x + LANES].copy_from_slice(&block);
    }
    if full < w {
        let block = combine_block(&te, &td, full);
        out[full..].copy_from_slice(&block[..w - full]);
    }
}

/// The [`LANES`] columns from `x` of [`combine_fixed`]: per lane `e = c₀·P₀; e += c₁·P₁; …`
/// and the same for `d`, then `|e| + |d|` (the order of [`weighted_sum`], without its leading
/// `0 +`).
#[inline(always)]
pub(super) fn combine_block<const E: usize, const D: usize>(
    te: &[(&[f32], f32); E],
    td: &[(&[f32], f32); D],
    x: usize,
) -> [f32; LANES] {
    let (e, d) = (block_sum(te, x), block_sum(td, x));
    let mut out = [0.0f32; LANES];
    for l in 0..LANES {
        out[l] = e[l].abs() + d[l].abs();
    }
    out
}

/// `Σ c_j P_j` over the [`LANES`] columns from `x` of the product rows `terms` (`N ≥ 1`), the
/// first term a product and the others added in order.
#[inline(always)]
pub(super) fn block_sum<const N: usize>(terms: &[(&[f32], f32); N], x: usize) -> [f32; LANES] {
    let block = |p: &[f32]| -> [f32; LANES] {
        // Invariant: x < w and every product row holds w rounded up to LANES samples.
        p[x..x + LANES].try_into().expect("block of LANES")
    };
    let (p, c) = terms[0];
    let p = block(p);
    let mut acc = [0.0f32; LANES];
    for l in 0..LANES {
        acc[l] = c * p[l];
    }
    for &(p, c) in &terms[1..] {
        let p = block(p);
        for l in 0..LANES {
            acc[l] += c * p[l];
        }
    }
    acc
}

/// [`combine`] of two mirrored pairs (see [`plan_combines`]; `combo` is the first one's)
/// into `out_a` and `out_b`, sharing their products: with `u = c·P` the last even term of the
/// first pair and `pre` the sum of its other terms, the even sums are `pre + u` and
/// `pre − u` (`pre + (−c)·P` exactly: a product's sign is symmetric and `x − y` is
/// `x + (−y)`), and with `v = c·Q`, `z = c'·Z` the odd ones are `v + z` and `(−v) + z`.
#[inline(always)]
pub(super) fn combine_mirror(
    prods: &[Vec<f32>],
    off: usize,
    combo: &[Vec<(usize, f32)>; 2],
    out_a: &mut [f32],
    out_b: &mut [f32],
) {
    match combo[0].len() {
        1 => combine_mirror_fixed::<1>(prods, off, combo, out_a, out_b),
        2 => combine_mirror_fixed::<2>(prods, off, combo, out_a, out_b),
        3 => combine_mirror_fixed::<3>(prods, off, combo, out_a, out_b),
        // Invariant: `plan_combines` pairs at most `MAX_MIRROR_TERMS` even terms.
        _ => unreachable!("mirrored combine of an unplanned shape"),
    }
}

/// [`combine_mirror`] for `E` even terms, in whole blocks as in [`combine_fixed`].
#[inline(always)]
pub(super) fn combine_mirror_fixed<const E: usize>(
    prods: &[Vec<f32>],
    off: usize,
    combo: &[Vec<(usize, f32)>; 2],
    out_a: &mut [f32],
    out_b: &mut [f32],
) {
    let w = out_a.len();
    let out_b = &mut out_b[..w];
    let pitch = w.next_multiple_of(LANES);
    let mut te: [(&[f32], f32); E] = [(&[], 0.0); E];
    let mut td: [(&[f32], f32); 2] = [(&[], 0.0); 2];
    for (slot, &(j, c)) in te.iter_mut().zip(&combo[0]) {
        *slot = (&prods[j][off..off + pitch], c);
    }
    for (slot, &(j, c)) in td.iter_mut().zip(&combo[1]) {
        *slot = (&prods[j][off..off + pitch], c);
    }
    let full = w - w % LANES;
    for x in (0..full).step_by(LANES) {
        let (a, b) = mirror_block(&te, &td, x);
        out_a[x..x + LANES].copy_from_slice(&a);
        out_b[x..x + LANES].copy_from_slice(&b);
    }
    if full < w {
        let (a, b) = mirror_block(&te, &td, full);
        out_a[full..].copy_from_slice(&a[..w - full]);
        out_b[full..].copy_from_slice(&b[..w - full]);
    }
}

/// The [`LANES`] columns from `x` of both pairs of [`combine_mirror_fixed`].
#[inline(always)]
pub(super) fn mirror_block<const E: usize>(
    te: &[(&[f32], f32); E],
    td: &[(&[f32], f32); 2],
    x: usize,
) -> ([f32; LANES], [f32; LANES]) {
    let block = |p: &[f32]| -> [f32; LANES] {
        // Invariant: x < w and every product row holds w rounded up to LANES samples.
        p[x..x + LANES].try_into().expect("block of LANES")
    };
    let (p, c) = te[E - 1];
    let p = block(p);
    let mut u = [0.0f32; LANES];
    for l in 0..LANES {
        u[l] = c * p[l];
    }
    let (mut ea, mut eb) = (u, [0.0f32; LANES]);
    if E == 1 {
        for l in 0..LANES {
            eb[l] = -u[l];
        }
    } else {
        // `pre`, in the order of `block_sum`.
        let (p, c) = te[0];
        let p = block(p);
        let mut pre = [0.0f32; LANES];
        for l in 0..LANES {
            pre[l] = c * p[l];
        }
        for &(p, c) in &te[1..E - 1] {
            let p = block(p);
            for l in 0..LANES {
                pre[l] += c * p[l];
            }
        }
        for l in 0..LANES {
            ea[l] = pre[l] + u[l];
            eb[l] = pre[l] - u[l];
        }
    }
    let ((q, cq), (z, cz)) = (td[0], td[1]);
    let (q, z) = (block(q), block(z));
    let (mut a, mut b) = ([0.0f32; LANES], [0.0f32; LANES]);
    for l in 0..LANES {
        let (v, z) = (cq * q[l], cz * z[l]);
        // `z − v` is `(−v) + z` (NaN payloads aside, which Rust leaves unspecified anyway).
        let (da, db) = (v + z, z - v);
        a[l] = ea[l].abs() + da.abs();
        b[l] = eb[l].abs() + db.abs();
    }
    (a, b)
}

/// [`combine`] of a pair with two even terms and one odd term over the first `len` product
/// samples, appended to `out` (no zero-fill of the output first).
#[inline(always)]
pub(super) fn combine_append(
    prods: &[Vec<f32>],
    combo: &[Vec<(usize, f32)>; 2],
    out: &mut Vec<f32>,
    len: usize,
) {
    let [(e0, c0), (e1, c1)] = [combo[0][0], combo[0][1]];
    let (d0, k0) = combo[1][0];
    let (p0, p1, q0) = (&prods[e0][..len], &prods[e1][..len], &prods[d0][..len]);
    out.extend(p0.iter().zip(p1).zip(q0).map(|((&p0, &p1), &q0)| {
        let mut e = c0 * p0;
        e += c1 * p1;
        let d = k0 * q0;
        e.abs() + d.abs()
    }));
}

/// [`combine`] for any list lengths, in blocks of [`LANES`] columns with both sums in
/// registers.
#[inline(always)]
pub(super) fn combine_blocks(
    prods: &[Vec<f32>],
    off: usize,
    combo: &[Vec<(usize, f32)>; 2],
    out: &mut [f32],
) {
    let w = out.len();
    for x in (0..w).step_by(LANES) {
        let n = LANES.min(w - x);
        let e = weighted_sum(prods, &combo[0], off + x);
        let d = weighted_sum(prods, &combo[1], off + x);
        for l in 0..n {
            out[x + l] = e[l].abs() + d[l].abs();
        }
    }
}

/// `Σ c_j P_j[x + l]` for the [`LANES`] columns from `x`, accumulated from 0 in list order.
#[inline(always)]
pub(super) fn weighted_sum(prods: &[Vec<f32>], list: &[(usize, f32)], x: usize) -> [f32; LANES] {
    let p = |j: usize| -> &[f32; LANES] {
        // Invariant: x < w and every product row holds w rounded up to LANES samples.
        (&prods[j][x..x + LANES])
            .try_into()
            .expect("block of LANES")
    };
    let mut acc = [0.0f32; LANES];
    // `0 + c·p` is `c·p` up to the sign of a zero, which the caller's `abs` removes.
    if let Some((&(j, c), rest)) = list.split_first() {
        let pj = p(j);
        for l in 0..LANES {
            acc[l] = c * pj[l];
        }
        for &(j, c) in rest {
            let pj = p(j);
            for l in 0..LANES {
                acc[l] += c * pj[l];
            }
        }
    }
    acc
}
