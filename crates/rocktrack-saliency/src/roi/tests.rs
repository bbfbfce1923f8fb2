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
fn streamed_and_stored_quantisation_agree() {
    use rocktrack_pyramid::AcrossScaleInterpolation as I;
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
                let mut scratch = RoiScratch::default();
                let (streamed, hist) = quantize_streamed(s.view(), dim, &params, &mut scratch);
                let up = rocktrack_pyramid::resample(s.view(), dim, params.upsample);
                let stored = u8_from_plane_minmax_f32(up.view());
                assert_eq!(streamed, stored, "{:?} -> {dim:?} {upsample:?}", s.dim());
                assert_eq!(hist, Histogram::from_u8(stored.view()));
            }
        }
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
