use super::*;
use rocktrack_core::Plane;
use rocktrack_pyramid::RowResizer;

/// A [`RowResizer`] of a map to `dim`, as [`LerpRows`].
struct Rows<'a>(&'a RowResizer, (usize, usize));

impl LerpRows for Rows<'_> {
    fn dim(&self) -> (usize, usize) {
        self.1
    }
    fn taps(&self, y: usize) -> (usize, usize, f32) {
        self.0.source_rows(y)
    }
    fn source_row(&self, i: usize) -> &[f32] {
        self.0.source_row(i)
    }
}

/// The former `min_max` (NaN-ignoring `f32::min`/`max` lanes), for bit-exact comparison.
fn min_max_reference(map: ArrayView2<'_, f32>) -> (f32, f32) {
    let mut lo = [f32::INFINITY; 8];
    let mut hi = [f32::NEG_INFINITY; 8];
    let v: Vec<f32> = map.iter().copied().collect();
    let mut chunks = v.chunks_exact(8);
    for c in &mut chunks {
        for k in 0..8 {
            lo[k] = lo[k].min(c[k]);
            hi[k] = hi[k].max(c[k]);
        }
    }
    for &x in chunks.remainder() {
        lo[0] = lo[0].min(x);
        hi[0] = hi[0].max(x);
    }
    let lo = lo.iter().fold(f32::INFINITY, |a, &b| a.min(b));
    let hi = hi.iter().fold(f32::NEG_INFINITY, |a, &b| a.max(b));
    if lo > hi { (0.0, 0.0) } else { (lo, hi) }
}

/// Pseudo-random maps with plateaus (values on a coarse grid), of shape `(h, w)`.
fn plateau_map(h: usize, w: usize, seed: u64, levels: u64, offset: f32) -> Plane {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    Plane::from_shape_fn((h, w), |_| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % levels) as f32 * 0.75 + offset
    })
}

#[test]
fn f32_quantisation_is_within_one_level_of_the_f64_quotient() {
    let p = Plane::from_shape_fn((17, 23), |(y, x)| ((x * 31 + y * 17) % 97) as f32 * 0.37);
    let ours = u8_from_plane_minmax_f32(p.view());
    let theirs = crate::u8_from_plane_minmax(p.view());
    let max_diff = ours
        .iter()
        .zip(theirs.iter())
        .map(|(a, b)| a.abs_diff(*b))
        .max();
    assert!(max_diff <= Some(1));
    let n_diff = ours
        .iter()
        .zip(theirs.iter())
        .filter(|(a, b)| a != b)
        .count();
    assert!(n_diff * 100 <= ours.len(), "{n_diff} differing levels");
    assert!(
        u8_from_plane_minmax_f32(Plane::from_elem((3, 3), 4.0).view())
            .iter()
            .all(|v| *v == 0)
    );
}

#[test]
fn dispatched_and_portable_quantisation_agree() {
    rocktrack_kernels::simd::report_levels_not_run("dispatched_and_portable_quantisation_agree");
    use rocktrack_pyramid::AcrossScaleInterpolation as I;
    // Smooth maps (quads within the quad table almost everywhere), maps with steep
    // rows (a jump of the whole range within a few pixels: quads counted level by
    // level) and a single spike; widths with and without partial 32-level chunks;
    // 480 × 640 flushes the 16-bit quad counters once mid-frame.
    let maps = [
        Plane::from_shape_fn((30, 40), |(y, x)| {
            ((x as f32) * 0.3).sin() + y as f32 * 0.01
        }),
        Plane::from_shape_fn((6, 8), |(y, x)| ((x * 13 + y * 7) % 11) as f32 + 0.25),
        Plane::from_shape_fn((5, 9), |(y, x)| if (x + y) % 3 == 0 { 1.0e3 } else { 0.0 }),
        Plane::from_shape_fn((4, 4), |(y, x)| f32::from(u8::from(x == 2 && y == 1))),
    ];
    for s in &maps {
        for upsample in [I::Bilinear, I::Nearest] {
            for dim in [(1, 1), (3, 31), (7, 32), (5, 97), (64, 200), (480, 640)] {
                let rs = RowResizer::new(s.view(), dim, upsample);
                let (lo, hi) = rs.extrema();
                if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
                    continue;
                }
                let (fast, fast_hist, plain, plain_hist) = both_ways(&rs, dim);
                let what = format!("{:?} -> {dim:?} {upsample:?}", s.dim());
                assert_eq!(fast, plain, "{what}");
                let naive = Histogram::from_u8(
                    ndarray::ArrayView2::from_shape(dim, &plain).expect("h · w levels"),
                );
                assert_eq!(fast_hist, naive, "{what}");
                assert_eq!(plain_hist, naive, "{what}");
            }
        }
    }
}

/// The dispatched and portable kernels' levels and histograms of `rs` at `dim`, with the
/// `lo` and scale of the saliency detector (`rs`'s extrema are assumed to differ).
fn both_ways(rs: &RowResizer, dim: (usize, usize)) -> (Vec<u8>, Histogram, Vec<u8>, Histogram) {
    let (lo, hi) = rs.extrema();
    let k = (255.0 / (f64::from(hi) - f64::from(lo))) as f32;
    let rows = Rows(rs, dim);
    let mut scratch = QuantizeScratch::new();
    let (fast, fast_hist) = quantize_lerp_rows(&rows, lo, k, &mut scratch);
    // The same scratch again: it comes back cleared.
    let (plain, plain_hist) = quantize_lerp_rows_portable(&rows, lo, k, &mut scratch);
    (fast, fast_hist, plain, plain_hist)
}

/// [`both_ways`] for a map at frame size (no upsampling, so that the levels are the
/// quantised samples themselves).
fn quantise_both_ways(s: &Plane) -> (Vec<u8>, Histogram, Vec<u8>, Histogram) {
    let rs = RowResizer::new(
        s.view(),
        s.dim(),
        rocktrack_pyramid::AcrossScaleInterpolation::Nearest,
    );
    both_ways(&rs, s.dim())
}

#[test]
fn every_quad_code_counts_its_levels() {
    // Each row: quads of every code (t₁, t₂, t₃) from first levels at both ends of the
    // range, so that many steps wrap modulo 256 (a quad 2, 254, 250, 246 has the code
    // of steps −4, −4, −4); quads that fit no code (counted level by level) between
    // them; a tail of 4 levels past the last 32-level chunk.
    let firsts = [0u8, 1, 3, 4, 11, 128, 250, 251, 252, 254, 255];
    let mut rows: Vec<Vec<u8>> = Vec::new();
    for &l0 in &firsts {
        let mut row = vec![0u8, 255, 7, 200];
        for code in 0..QUAD_CODES {
            let d1 = (code / 9) as i32 - 4;
            let d2 = d1 + ((code / 3) % 3) as i32 - 1;
            let d3 = d1 + (code % 3) as i32 - 1;
            let l1 = (i32::from(l0) + d1).rem_euclid(256);
            let l2 = (l1 + d2).rem_euclid(256);
            let l3 = (l2 + d3).rem_euclid(256);
            row.extend([l0, l1 as u8, l2 as u8, l3 as u8]);
            if code % 5 == 0 {
                row.extend([l0, l0.wrapping_add(9), l0, l0.wrapping_sub(2)]);
                // A first step of 4, one past the codes'.
                row.extend([
                    l0,
                    l0.wrapping_add(4),
                    l0.wrapping_add(8),
                    l0.wrapping_add(12),
                ]);
            }
        }
        rows.push(row);
    }
    let w = rows
        .iter()
        .map(Vec::len)
        .max()
        .expect("rows")
        .next_multiple_of(32)
        + 4;
    let levels = Array2::from_shape_fn((rows.len(), w), |(y, x)| {
        rows[y].get(x).copied().unwrap_or((x * 37 % 256) as u8)
    });
    let s = levels.mapv(f32::from);
    let (fast, fast_hist, plain, plain_hist) = quantise_both_ways(&s);
    assert_eq!(plain, levels.iter().copied().collect::<Vec<_>>());
    assert_eq!(fast, plain);
    assert_eq!(fast_hist, Histogram::from_u8(levels.view()));
    assert_eq!(plain_hist, fast_hist);
}

#[test]
fn nan_samples_are_quantised_as_the_portable_path_does() {
    // A NaN sample's level is the low byte of its payload (here 0x37), which the
    // integer conversion of the finite rows would turn into 0.
    let mut s = Plane::from_shape_fn((30, 40), |(y, x)| ((x as f32) * 0.3).sin() + y as f32);
    s[[7, 11]] = f32::from_bits(0x7fc0_0037);
    for dim in [(64, 200), (480, 640)] {
        let rs = RowResizer::new(
            s.view(),
            dim,
            rocktrack_pyramid::AcrossScaleInterpolation::Bilinear,
        );
        let (fast, fast_hist, plain, plain_hist) = both_ways(&rs, dim);
        assert!(plain.contains(&0x37), "{dim:?}");
        assert_eq!(fast, plain, "{dim:?}");
        assert_eq!(fast_hist, plain_hist, "{dim:?}");
    }
}

#[test]
fn min_max_matches_the_nan_ignoring_definition() {
    let cases: Vec<Vec<f32>> = vec![
        vec![0.0, -0.0, 0.0, -0.0, 1.0, -0.0, 0.0, 0.0, -0.0],
        vec![-0.0; 11],
        vec![
            0.0,
            -0.0,
            f32::NAN,
            3.0,
            -0.0,
            0.0,
            0.0,
            -0.0,
            0.0,
            f32::NAN,
        ],
        vec![f32::NAN; 3],
        vec![
            f32::NAN,
            2.0,
            -1.0,
            f32::INFINITY,
            0.5,
            -0.0,
            0.0,
            7.0,
            1.0,
            -5.0,
            0.0,
        ],
        vec![3.0],
        // Long enough for the 32-lane scan: a zero minimum (both signs) and a
        // non-zero one.
        (0..77)
            .map(|i| if i % 5 == 0 { -0.0 } else { (i % 7) as f32 })
            .collect(),
        (0..77).map(|i| ((i * 13) % 17) as f32 - 3.5).collect(),
        (0..70).map(|i| -((i % 4) as f32)).collect(),
    ];
    for c in cases {
        for w in [1, c.len()] {
            let m = Plane::from_shape_vec((c.len() / w, w), c[..c.len() / w * w].to_vec())
                .expect("shape");
            let (a, b) = min_max(m.view());
            let (ra, rb) = min_max_lanes8(m.view());
            assert_eq!((ra.to_bits(), rb.to_bits()), {
                let (x, y) = min_max_reference(m.view());
                (x.to_bits(), y.to_bits())
            });
            assert_eq!(
                (a.to_bits(), b.to_bits()),
                (ra.to_bits(), rb.to_bits()),
                "{c:?}"
            );
        }
    }
    let p = plateau_map(23, 19, 3, 50, -3.0);
    let (a, b) = min_max(p.view());
    assert_eq!((a, b), min_max_reference(p.view()));
    let (a, b) = min_max(p.t());
    assert_eq!((a, b), min_max_reference(p.t()));
}

#[test]
fn wide_min_max_paths_agree() {
    use rocktrack_kernels::simd::{dispatch_avx2, dispatch_portable, report_levels_not_run};
    report_levels_not_run("wide_min_max_paths_agree");
    for len in [0, 1, 7, 31, 32, 33, 64, 100, 131] {
        let base: Vec<f32> = (0..len).map(|i| ((i * 37) % 23) as f32 - 11.5).collect();
        let mut cases = vec![base.clone()];
        // NaN first, last and in every vector lane position; infinities; all NaN.
        let mut v = base.clone();
        for i in (0..len).step_by(5) {
            v[i] = f32::NAN;
        }
        if let Some(x) = v.last_mut() {
            *x = f32::NAN;
        }
        cases.push(v);
        let mut v = base.clone();
        if len > 2 {
            v[len / 2] = f32::INFINITY;
            v[len / 3] = f32::NEG_INFINITY;
        }
        cases.push(v);
        cases.push(vec![f32::NAN; len]);
        // The extremes only in the tail after the 32-lane blocks.
        let mut v = vec![1.0; len];
        if let Some(x) = v.last_mut() {
            *x = 9.0;
        }
        if len > 1 {
            v[len - 2] = -9.0;
        }
        cases.push(v);
        for c in &cases {
            let (a, b) = dispatch_avx2(WideMinMax(c));
            let (pa, pb) = dispatch_portable(WideMinMax(c));
            assert_eq!(
                (a.to_bits(), b.to_bits()),
                (pa.to_bits(), pb.to_bits()),
                "{c:?}"
            );
        }
    }
}
