use super::*;
use rocktrack_kernels::simd::FmaAdd;

#[test]
fn classification() {
    assert!(matches!(
        Taps::new(&[1.0, 2.0, 1.0]),
        Taps::Symmetric { .. }
    ));
    assert!(matches!(
        Taps::new(&[1.0, 0.0, -1.0]),
        Taps::Antisymmetric { .. }
    ));
    assert!(matches!(Taps::new(&[1.0, 1.0, 1.0]), Taps::Ones { n: 3 }));
    assert!(matches!(Taps::new(&[1.0, 2.0, 3.0]), Taps::General { .. }));
    assert!(matches!(Taps::new(&[1.0]), Taps::General { .. }));
}

#[test]
fn block_and_scalar_paths_agree_bit_for_bit() {
    let src: Vec<f32> = (0..53)
        .map(|i| ((i * 37) % 17) as f32 * 0.37 - 2.0)
        .collect();
    let kernels: Vec<Vec<f32>> = vec![
        vec![0.5],
        vec![0.25, 0.5, 0.25],
        vec![1.0, 1.0, 1.0, 1.0, 1.0],
        vec![0.3, -0.7, 0.0, 0.7, -0.3],
        vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9],
        vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.4, 0.3, 0.2, 0.1],
        (0..11).map(|t| 0.1 + t as f32 * 0.013).collect(),
    ];
    for k in kernels {
        let taps = Taps::new(&k);
        let n = k.len();
        let m = src.len() - n + 1;
        let mut fast = vec![0.0; m];
        taps.correlate_valid(&src, &mut fast);
        let slow: Vec<f32> = (0..m).map(|i| taps.eval(|t| src[i + t])).collect();
        assert_eq!(fast, slow, "{k:?}");
        let rows: Vec<&[f32]> = (0..n).map(|t| &src[t..t + m]).collect();
        let mut via_rows = vec![0.0; m];
        taps.dot_rows(&rows, &mut via_rows);
        assert_eq!(via_rows, slow, "{k:?}");
        let mut via_fma = vec![0.0; m];
        taps.dot_rows_with(FmaAdd::new(), &rows, &mut via_fma);
        assert_eq!(via_fma, slow, "{k:?}");
        if let Taps::Symmetric { half, .. } = &taps
            && half.len() == 4
        {
            let anti = Taps::new(&[0.3, -0.7, 0.2, 0.9, 0.0, -0.9, -0.2, 0.7, -0.3]);
            let mut want_a = vec![0.0; m];
            anti.dot_rows(&rows, &mut want_a);
            let (mut got_s, mut got_a) = (vec![0.0; m], vec![0.0; m]);
            dot_rows_sym_anti(PlainAdd, &taps, &anti, &rows, &mut got_s, &mut got_a)
                .expect("9-tap symmetric and antisymmetric pair");
            assert_eq!(got_s, slow, "{k:?}");
            assert_eq!(got_a, want_a, "{k:?}");
            let (mut fma_s, mut fma_a) = (vec![0.0; m], vec![0.0; m]);
            dot_rows_sym_anti(FmaAdd::new(), &taps, &anti, &rows, &mut fma_s, &mut fma_a)
                .expect("9-tap symmetric and antisymmetric pair");
            assert_eq!(fma_s, slow, "{k:?}");
            assert_eq!(fma_a, want_a, "{k:?}");
        }
        // And the value is the correlation up to rounding.
        for (i, v) in slow.iter().enumerate() {
            let exact: f64 = (0..n)
                .map(|t| f64::from(k[t]) * f64::from(src[i + t]))
                .sum();
            assert!((f64::from(*v) - exact).abs() < 1e-5, "{k:?}");
        }
    }
}

#[test]
fn shared_sweeps_match_separate_passes() {
    // Every subset of these kernels, grouped by `row_groups` (shared sweeps of each shape,
    // kernels alone), gives the planes of one `correlate_rows` per kernel, bit for bit.
    let kernels: Vec<Taps> = [
        vec![1.0; 9],
        vec![0.2, -0.4, 0.7, 0.9, 1.0, 0.9, 0.7, -0.4, 0.2],
        vec![-0.1, 0.3, -0.5, 0.6, 1.3, 0.6, -0.5, 0.3, -0.1],
        vec![0.05, 0.1, 0.2, 0.4, -0.8, 0.4, 0.2, 0.1, 0.05],
        vec![0.3, 0.3, 0.3, 0.3, 0.25, 0.3, 0.3, 0.3, 0.3],
        vec![0.3, -0.7, 0.2, 0.9, 0.0, -0.9, -0.2, 0.7, -0.3],
        vec![-0.6, 0.1, 0.5, -0.2, 0.0, 0.2, -0.5, -0.1, 0.6],
        vec![0.11, 0.22, 0.33, 0.44, 0.0, -0.44, -0.33, -0.22, -0.11],
        vec![0.25, 0.5, 1.0, 0.5, 0.25],
        vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9],
    ]
    .iter()
    .map(|k| Taps::new(k))
    .collect();
    let (h, pitch, r_max, base) = (3, 32, 4, 5);
    let stride = pitch + 2 * r_max;
    let src: Vec<f32> = (0..h * stride)
        .map(|i| ((i * 37) % 29) as f32 * 0.37 - 4.0)
        .collect();
    let mut shapes = std::collections::BTreeSet::new();
    for mask in 1u32..1 << kernels.len() {
        let taps: Vec<Taps> = (0..kernels.len())
            .filter(|i| mask >> i & 1 == 1)
            .map(|i| kernels[i].clone())
            .collect();
        let groups = row_groups(&taps);
        let mut covered = vec![0; taps.len()];
        for g in &groups {
            match g {
                RowGroup::Single(k) => covered[*k] += 1,
                RowGroup::Shared9 { ones, sym, anti } => {
                    shapes.insert((ones.is_some(), sym.len(), anti.len()));
                    for k in ones.iter().chain(sym).chain(anti) {
                        covered[*k] += 1;
                    }
                }
            }
        }
        assert!(covered.iter().all(|&c| c == 1), "{groups:?}");
        let mut planes = vec![vec![f32::NAN; base + h * pitch + 3]; taps.len()];
        // With some sums as FMAs.
        let mut fused = planes.clone();
        correlate_rows_grouped(
            FmaAdd::new(),
            &groups,
            &taps,
            &src,
            stride,
            r_max,
            h,
            &mut fused,
            base,
            pitch,
        );
        correlate_rows_grouped(
            PlainAdd,
            &groups,
            &taps,
            &src,
            stride,
            r_max,
            h,
            &mut planes,
            base,
            pitch,
        );
        for (t, plane) in taps.iter().zip(&planes) {
            let mut want = vec![0.0; h * pitch];
            t.correlate_rows(&src, stride, r_max - t.len() / 2, h, &mut want, pitch);
            let got = &plane[base..base + h * pitch];
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(got), bits(&want), "mask {mask:b} {t:?}");
        }
        for (p, f) in planes.iter().zip(&fused) {
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(f), bits(p), "mask {mask:b}, FmaAdd");
        }
    }
    // Every shape of the shared sweep was run.
    assert_eq!(shapes.len(), 20, "{shapes:?}");
}
