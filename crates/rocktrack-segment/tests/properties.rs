//! Property tests: percentile levels monotone in H, Otsu level within [min, max],
//! components partition the foreground into connected, maximal pieces, 4-connected
//! components at least as many as 8-connected ones.

use std::collections::VecDeque;

use ndarray::Array2;
use proptest::prelude::*;

use rocktrack_testkit::arb_mask;

use rocktrack_segment::{
    Connectivity, Histogram, TailFraction, connected_components, filter_blobs, label_runs,
    otsu_level, percentile_levels,
};

/// Images with values in a random narrow or wide range, so flat and near-flat histograms
/// (few distinct levels) are common, unlike `rocktrack_testkit::arb_u8_image`.
fn arb_u8_image() -> impl Strategy<Value = Array2<u8>> {
    (1usize..=32, 1usize..=32, 0u8..=255, 0u8..=255).prop_flat_map(|(h, w, a, b)| {
        let (lo, hi) = (a.min(b), a.max(b));
        proptest::collection::vec(lo..=hi, h * w)
            .prop_map(move |v| Array2::from_shape_vec((h, w), v).unwrap())
    })
}

fn neighbours(conn: Connectivity) -> &'static [(isize, isize)] {
    match conn {
        Connectivity::Four => &[(0, 1), (1, 0), (0, -1), (-1, 0)],
        Connectivity::Eight => &[
            (0, 1),
            (1, 0),
            (0, -1),
            (-1, 0),
            (1, 1),
            (1, -1),
            (-1, 1),
            (-1, -1),
        ],
    }
}

fn check_partition(mask: &Array2<bool>, conn: Connectivity) -> Result<(), TestCaseError> {
    let (h, w) = mask.dim();
    let c = connected_components(mask.view(), conn);
    // Foreground pixels carry a label, background pixels 0.
    for ((y, x), &m) in mask.indexed_iter() {
        prop_assert_eq!(m, c.labels[[y, x]] != 0);
    }
    let total: usize = c.blobs.iter().map(|b| b.area).sum();
    prop_assert_eq!(total, mask.iter().filter(|&&b| b).count());
    // Maximality: adjacent foreground pixels share a label.
    for ((y, x), &l) in c.labels.indexed_iter() {
        if l == 0 {
            continue;
        }
        for &(dy, dx) in neighbours(conn) {
            let (ny, nx) = (y as isize + dy, x as isize + dx);
            if ny >= 0 && nx >= 0 && (ny as usize) < h && (nx as usize) < w {
                let n = c.labels[[ny as usize, nx as usize]];
                prop_assert!(n == 0 || n == l);
            }
        }
    }
    // Connectedness: a flood fill from each blob's first pixel reaches its whole area, and
    // the stats agree with the label image; blobs come in raster order of first pixels.
    let mut prev_first = None;
    for (i, b) in c.blobs.iter().enumerate() {
        prop_assert_eq!(b.label as usize, i + 1);
        let key = (b.first_pixel.y, b.first_pixel.x);
        prop_assert!(prev_first < Some(key));
        prev_first = Some(key);
        let mut seen = Array2::from_elem((h, w), false);
        let mut queue = VecDeque::from([key]);
        seen[key] = true;
        let (mut n, mut sx, mut sy) = (0usize, 0usize, 0usize);
        let (mut x0, mut y0, mut x1, mut y1) = (w, h, 0, 0);
        while let Some((y, x)) = queue.pop_front() {
            n += 1;
            sx += x;
            sy += y;
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
            for &(dy, dx) in neighbours(conn) {
                let (ny, nx) = (y as isize + dy, x as isize + dx);
                if ny >= 0 && nx >= 0 && (ny as usize) < h && (nx as usize) < w {
                    let p = (ny as usize, nx as usize);
                    if !seen[p] && c.labels[p] == b.label {
                        seen[p] = true;
                        queue.push_back(p);
                    }
                }
            }
        }
        prop_assert_eq!(n, b.area);
        prop_assert_eq!(b.pixel_bounds(), (x0, y0, x1, y1));
        prop_assert_eq!(y0, b.first_pixel.y);
        prop_assert!((b.centroid.x - sx as f64 / n as f64).abs() < 1e-12);
        prop_assert!((b.centroid.y - sy as f64 / n as f64).abs() < 1e-12);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn percentile_levels_are_monotone_in_h(
        img in arb_u8_image(),
        a in 1u64..500,
        b in 1u64..500,
    ) {
        let (lo, hi) = (a.min(b), a.max(b));
        let hist = Histogram::from_u8(img.view());
        let small = percentile_levels(&hist, TailFraction::from_ratio(lo, 1000).unwrap());
        let large = percentile_levels(&hist, TailFraction::from_ratio(hi, 1000).unwrap());
        prop_assert!(small.t0 <= large.t0);
        prop_assert!(small.t1 >= large.t1);
        // Both levels are occupied and lie within [min, max].
        let (mn, mx) = (hist.min_level().unwrap(), hist.max_level().unwrap());
        prop_assert!(mn <= small.t0 && small.t0 <= mx && mn <= small.t1 && small.t1 <= mx);
        prop_assert!(hist.counts()[usize::from(small.t0)] > 0);
        prop_assert!(hist.counts()[usize::from(small.t1)] > 0);
    }

    #[test]
    fn otsu_level_lies_within_min_max(img in arb_u8_image()) {
        let hist = Histogram::from_u8(img.view());
        let t = otsu_level(&hist);
        let (mn, mx) = (hist.min_level().unwrap(), hist.max_level().unwrap());
        if mn == mx {
            prop_assert_eq!(t, 0);
        } else {
            // The split is proper: some pixels at or below t, some above.
            prop_assert!(mn <= t && t < mx);
        }
    }

    #[test]
    fn components_partition_the_foreground(mask in arb_mask(32, 32)) {
        check_partition(&mask, Connectivity::Four)?;
        check_partition(&mask, Connectivity::Eight)?;
    }

    #[test]
    fn four_connectivity_splits_at_least_as_much(mask in arb_mask(32, 32)) {
        let n4 = connected_components(mask.view(), Connectivity::Four).blobs.len();
        let n8 = connected_components(mask.view(), Connectivity::Eight).blobs.len();
        prop_assert!(n4 >= n8);
        // Every 4-component lies inside one 8-component.
        let c4 = connected_components(mask.view(), Connectivity::Four);
        let c8 = label_runs(mask.view(), Connectivity::Eight).label_image();
        for b in &c4.blobs {
            let l8 = c8[[b.first_pixel.y, b.first_pixel.x]];
            for ((y, x), &l) in c4.labels.indexed_iter() {
                if l == b.label {
                    prop_assert_eq!(c8[[y, x]], l8);
                }
            }
        }
    }

    #[test]
    fn filter_keeps_the_largest(mask in arb_mask(32, 32), min_area in 0usize..6, n in 0usize..6) {
        let blobs = connected_components(mask.view(), Connectivity::Eight).blobs;
        let kept = filter_blobs(&blobs, min_area, Some(n));
        let eligible: Vec<_> = blobs.iter().filter(|b| b.area >= min_area).collect();
        prop_assert_eq!(kept.len(), eligible.len().min(n));
        prop_assert!(kept.windows(2).all(|w| w[0].label < w[1].label));
        if let Some(smallest_kept) = kept.iter().map(|b| b.area).min() {
            let dropped_max = eligible
                .iter()
                .filter(|b| !kept.iter().any(|k| k.label == b.label))
                .map(|b| b.area)
                .max();
            prop_assert!(dropped_max.is_none_or(|d| d <= smallest_kept));
        }
    }
}
