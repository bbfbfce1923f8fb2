//! Property tests: contour points are foreground border pixels, each 8-connected component has
//! exactly one outer border, and Hu moments are invariant to translation, 90° rotation and (h1–h6)
//! reflection, for contour and raster moments.

use ndarray::Array2;
use proptest::prelude::*;
use rocktrack_contour::{
    BorderKind, ChainApprox, Moments, RetrievalMode, find_contours, hu_moments, polygon_moments,
    raster_moments, span_moments,
};

fn mask_strategy(max: usize) -> impl Strategy<Value = Array2<bool>> {
    (1..=max, 1..=max, 0.2f64..0.8).prop_flat_map(|(h, w, p)| {
        proptest::collection::vec(proptest::bool::weighted(p), h * w)
            .prop_map(move |v| Array2::from_shape_vec((h, w), v).unwrap())
    })
}

fn fg(mask: &Array2<bool>, x: i64, y: i64) -> bool {
    let (h, w) = mask.dim();
    x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h && mask[[y as usize, x as usize]]
}

/// 8-connected component labels by breadth-first search (0 = background).
fn components(mask: &Array2<bool>) -> (Array2<usize>, usize) {
    let (h, w) = mask.dim();
    let mut labels = Array2::zeros((h, w));
    let mut n = 0;
    for y0 in 0..h {
        for x0 in 0..w {
            if !mask[[y0, x0]] || labels[[y0, x0]] != 0 {
                continue;
            }
            n += 1;
            labels[[y0, x0]] = n;
            let mut queue = std::collections::VecDeque::from([(x0 as i64, y0 as i64)]);
            while let Some((x, y)) = queue.pop_front() {
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (nx, ny) = (x + dx, y + dy);
                        if fg(mask, nx, ny) && labels[[ny as usize, nx as usize]] == 0 {
                            labels[[ny as usize, nx as usize]] = n;
                            queue.push_back((nx, ny));
                        }
                    }
                }
            }
        }
    }
    (labels, n)
}

/// Sum of the spatial moments of all external contours, completed: moments of the union of the
/// polygons, which transform exactly like the mask.
fn external_moments(mask: &Array2<bool>) -> Moments {
    let mut s = [0.0; 10];
    for c in find_contours(mask.view(), RetrievalMode::External, ChainApprox::None) {
        let m = polygon_moments(&c.points);
        for (acc, v) in s.iter_mut().zip(&m.to_array()[..10]) {
            *acc += v;
        }
    }
    Moments::from_spatial(s)
}

fn assert_hu_close(
    a: &[f64; 7],
    b: &[f64; 7],
    upto: usize,
    what: &str,
) -> Result<(), TestCaseError> {
    for i in 0..upto {
        let tol = 1e-6 * a[i].abs().max(b[i].abs()) + 1e-14;
        prop_assert!(
            (a[i] - b[i]).abs() <= tol,
            "{what} h{}: {} vs {}",
            i + 1,
            a[i],
            b[i]
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn contour_points_are_foreground_border_pixels(mask in mask_strategy(24)) {
        for mode in [RetrievalMode::External, RetrievalMode::List, RetrievalMode::CComp, RetrievalMode::Tree] {
            for approx in [ChainApprox::None, ChainApprox::Simple] {
                for c in find_contours(mask.view(), mode, approx) {
                    prop_assert!(!c.points.is_empty());
                    for p in &c.points {
                        let (x, y) = (i64::from(p.x), i64::from(p.y));
                        prop_assert!(fg(&mask, x, y), "{p:?} is background");
                        let border = [(1, 0), (-1, 0), (0, 1), (0, -1)]
                            .iter()
                            .any(|(dx, dy)| !fg(&mask, x + dx, y + dy));
                        prop_assert!(border, "{p:?} has no background 4-neighbour");
                    }
                    if approx == ChainApprox::None {
                        // Consecutive points (cyclically) are distinct 8-neighbours.
                        let n = c.points.len();
                        for k in 0..n.min(if n == 1 { 0 } else { n }) {
                            let (a, b) = (c.points[k], c.points[(k + 1) % n]);
                            prop_assert!((a.x - b.x).abs() <= 1 && (a.y - b.y).abs() <= 1 && a != b);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn each_component_has_exactly_one_outer_border(mask in mask_strategy(24)) {
        let (labels, n) = components(&mask);
        let list = find_contours(mask.view(), RetrievalMode::List, ChainApprox::None);
        let mut seen = vec![0; n + 1];
        for c in list.iter().filter(|c| c.kind == BorderKind::Outer) {
            let p = c.points[0];
            let l = labels[[p.y as usize, p.x as usize]];
            // Every point of an outer border lies on one component.
            for q in &c.points {
                prop_assert_eq!(labels[[q.y as usize, q.x as usize]], l);
            }
            seen[l] += 1;
        }
        prop_assert!(seen[1..].iter().all(|&k| k == 1), "outer borders per component: {:?}", &seen[1..]);
        // Tree: components without an enclosing border are exactly the External ones.
        let tree = find_contours(mask.view(), RetrievalMode::Tree, ChainApprox::None);
        let top: Vec<_> = tree.iter().filter(|c| c.parent.is_none()).map(|c| c.points.clone()).collect();
        let ext: Vec<_> = find_contours(mask.view(), RetrievalMode::External, ChainApprox::None)
            .into_iter().map(|c| c.points).collect();
        prop_assert_eq!(top, ext);
    }

    #[test]
    fn raster_moments_equal_pixel_sums(mask in mask_strategy(32)) {
        let mut s = [0.0f64; 10];
        for ((y, x), &v) in mask.indexed_iter() {
            if v {
                let (x, y) = (x as f64, y as f64);
                let terms = [1.0, x, y, x * x, x * y, y * y, x * x * x, x * x * y, x * y * y, y * y * y];
                for (acc, t) in s.iter_mut().zip(terms) {
                    *acc += t;
                }
            }
        }
        prop_assert_eq!(raster_moments(mask.view()), Moments::from_spatial(s));
        prop_assert_eq!(raster_moments(mask.t()), raster_moments(mask.t().to_owned().view()));
        // The same region as single-pixel spans in reverse raster order.
        let pixels: Vec<(usize, std::ops::Range<usize>)> = mask
            .indexed_iter()
            .filter(|(_, v)| **v)
            .map(|((y, x), _)| (y, x..x + 1))
            .collect();
        prop_assert_eq!(span_moments(pixels.into_iter().rev()), Moments::from_spatial(s));
    }

    #[test]
    fn strided_views_give_the_same_contours(mask in mask_strategy(20)) {
        let t = mask.t();
        let owned = t.to_owned();
        for mode in [RetrievalMode::External, RetrievalMode::Tree] {
            prop_assert_eq!(
                find_contours(t, mode, ChainApprox::Simple),
                find_contours(owned.view(), mode, ChainApprox::Simple)
            );
        }
    }

    #[test]
    fn hu_invariant_to_translation_rotation_reflection(
        blob in mask_strategy(12),
        dx in 0usize..=20,
        dy in 0usize..=20,
    ) {
        let (h, w) = blob.dim();
        let at = |y: usize, x: usize, oy: usize, ox: usize| {
            y >= oy && x >= ox && y - oy < h && x - ox < w && blob[[y - oy, x - ox]]
        };
        let canvas = Array2::from_shape_fn((32, 32), |(y, x)| at(y, x, dy, dx));
        let origin = Array2::from_shape_fn((h + 2, w + 2), |(y, x)| at(y, x, 1, 1));
        // 90° rotation and a mirror image of `origin`.
        let rot = Array2::from_shape_fn((w + 2, h + 2), |(y, x)| origin[[h + 1 - x, y]]);
        let mirror = Array2::from_shape_fn((h + 2, w + 2), |(y, x)| origin[[y, w + 1 - x]]);

        for (moments, kind) in [(external_moments as fn(&Array2<bool>) -> Moments, "contour"),
                                (|m: &Array2<bool>| raster_moments(m.view()), "raster")] {
            let h0 = hu_moments(&moments(&origin));
            assert_hu_close(&h0, &hu_moments(&moments(&canvas)), 7, &format!("{kind} translation"))?;
            assert_hu_close(&h0, &hu_moments(&moments(&rot)), 7, &format!("{kind} rotation"))?;
            let hm = hu_moments(&moments(&mirror));
            assert_hu_close(&h0, &hm, 6, &format!("{kind} reflection"))?;
            let neg7 = [-hm[6]; 7];
            assert_hu_close(&[h0[6]; 7], &neg7, 1, &format!("{kind} reflection h7"))?;
        }
    }
}
