use super::*;

#[test]
fn running_extremum_matches_brute_force() {
    let row: Vec<f32> = (0..23).map(|i| ((i * 7919) % 31) as f32).collect();
    let mut scratch = (Vec::new(), Vec::new());
    for d in [0usize, 1, 3, 9, 30] {
        let mut out = vec![0.0; row.len()];
        running_extremum(&row, d, f32::max, f32::NEG_INFINITY, &mut out, &mut scratch);
        for (x, &o) in out.iter().enumerate() {
            let lo = x.saturating_sub(d);
            let hi = (x + d).min(row.len() - 1);
            let want = row[lo..=hi]
                .iter()
                .fold(f32::NEG_INFINITY, |m, &v| m.max(v));
            assert_eq!(o, want, "d={d} x={x}");
        }
    }
}

#[test]
fn ellipse_matches_opencv_19() {
    // Row widths 2·round(√(81 − dy²)) + 1 of OpenCV's 19×19 MORPH_ELLIPSE, top to bottom.
    let widths: Vec<usize> = ellipse_half_widths(19)
        .iter()
        .map(|&(_, dx)| 2 * dx + 1)
        .collect();
    assert_eq!(
        widths,
        [
            1, 9, 13, 15, 15, 17, 17, 19, 19, 19, 19, 19, 17, 17, 15, 15, 13, 9, 1
        ]
    );
}

#[test]
fn closing_fills_a_one_pixel_pit() {
    let mut p = Plane::from_elem((7, 7), 5.0);
    p[[3, 3]] = 0.0;
    let c = grey_closing(p.view(), 3);
    assert!(c.iter().all(|v| *v == 5.0));
    let d = grey_dilate(p.view(), 3);
    assert_eq!(d[[3, 3]], 5.0);
    let e = grey_erode(p.view(), 3);
    assert_eq!(
        (e[[3, 3]], e[[2, 3]], e[[2, 2]], e[[0, 0]]),
        (0.0, 0.0, 5.0, 5.0)
    );
}

#[test]
fn quantization_agrees_with_segment() {
    let p = Plane::from_shape_fn((17, 23), |(y, x)| ((x * 31 + y * 17) % 97) as f32 * 0.37);
    let ours = quantize_minmax(p.view());
    let theirs = rocktrack_segment::u8_from_plane_minmax(p.view());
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
        quantize_minmax(Plane::from_elem((3, 3), 4.0).view())
            .iter()
            .all(|v| *v == 0)
    );
    let ties = [0.5, 1.5, 2.5, 254.5, 255.5, -3.0, 300.0, 7.49, f64::NAN];
    let got = ties.map(round_half_even_u8);
    assert_eq!(got, [0, 2, 2, 254, 255, 0, 255, 7, 0]);
}

#[test]
fn streamed_and_stored_quantisation_agree() {
    use crate::params::AcrossScaleInterpolation as I;
    let maps = [
        Plane::from_shape_fn((6, 8), |(y, x)| ((x * 13 + y * 7) % 11) as f32 + 0.25),
        Plane::from_shape_fn((1, 9), |(_, x)| (x as f32 * 0.7).sin() * 3.0),
        Plane::from_shape_fn((7, 1), |(y, _)| 1.0e6 + y as f32 * 0.125),
        Plane::from_shape_fn((30, 40), |(y, x)| ((x * x + 3 * y) % 17) as f32 * 0.01),
    ];
    for s in &maps {
        for upsample in [I::Bilinear, I::BilinearSampleGrid, I::Nearest] {
            for dim in [(50, 70), (1, 1), (3, 129), (480, 640)] {
                let params = RoiParams {
                    upsample,
                    ..RoiParams::default()
                };
                let (streamed, hist) = quantize_streamed(s.view(), dim, &params);
                let up = ops::resize(s.view(), dim, params.upsample);
                let stored = quantize_minmax(up.view());
                assert_eq!(streamed, stored, "{:?} -> {dim:?} {upsample:?}", s.dim());
                assert_eq!(hist, Histogram::from_u8(stored.view()));
            }
        }
    }
}

#[test]
fn dispatched_and_portable_quantisation_agree() {
    use crate::params::AcrossScaleInterpolation as I;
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
                let rs = ops::RowResizer::new(s.view(), dim, upsample);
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
/// `lo` and scale of [`quantize_streamed`] (`rs`'s extrema are assumed to differ).
fn both_ways(
    rs: &ops::RowResizer,
    dim: (usize, usize),
) -> (Vec<u8>, Histogram, Vec<u8>, Histogram) {
    let (lo, hi) = rs.extrema();
    let kernel = QuantizeRows {
        rs,
        h: dim.0,
        w: dim.1,
        lo,
        k: (255.0 / (f64::from(hi) - f64::from(lo))) as f32,
    };
    let (fast, fast_hist) = rocktrack_core::simd::dispatch_avx2(kernel);
    let (plain, plain_hist) = rocktrack_core::simd::dispatch_portable(kernel);
    (fast, fast_hist.finish(), plain, plain_hist.finish())
}

/// [`both_ways`] for a map at frame size (no upsampling, so that the levels are the
/// quantised samples themselves).
fn quantise_both_ways(s: &Plane) -> (Vec<u8>, Histogram, Vec<u8>, Histogram) {
    let rs = ops::RowResizer::new(
        s.view(),
        s.dim(),
        crate::params::AcrossScaleInterpolation::Nearest,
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
        let rs = ops::RowResizer::new(
            s.view(),
            dim,
            crate::params::AcrossScaleInterpolation::Bilinear,
        );
        let (fast, fast_hist, plain, plain_hist) = both_ways(&rs, dim);
        assert!(plain.contains(&0x37), "{dim:?}");
        assert_eq!(fast, plain, "{dim:?}");
        assert_eq!(fast_hist, plain_hist, "{dim:?}");
    }
}

#[test]
fn flat_map_gives_no_roi() {
    let s = Plane::from_elem((4, 5), 2.5);
    let r = extract_rois(s.view(), (16, 20), &RoiParams::default());
    assert!(r.detections.is_empty());
    assert!(r.mask.iter().all(|m| !m));
    assert_eq!(r.level, 0);
}
