//! Differential test: `find_contours` against a plain, unoptimised transcription of Suzuki &
//! Abe's Algorithm 1 as written in spec §2.4 (per-pixel raster scan, explicit neighbour searches
//! on an `i32` image with a zero frame), on random masks. It checks the optimised scans (run
//! skipping, Algorithm 2 for `External`) and the output ordering rules against the definition.

use ndarray::Array2;
use proptest::prelude::*;
use rocktrack_contour::{BorderKind, ChainApprox, PixelPoint, RetrievalMode, find_contours};

/// Neighbour offsets (dx, dy) counter-clockwise on screen from "right".
const DIRS: [(i64, i64); 8] = [
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

struct RefBorder {
    points: Vec<PixelPoint>,
    kind: BorderKind,
    parent: Option<usize>,
}

fn reference(mask: &Array2<bool>) -> Vec<RefBorder> {
    let (h, w) = mask.dim();
    let (h, w) = (h as i64, w as i64);
    // f[y + 1][x + 1], with a zero frame.
    let mut f = vec![vec![0i64; (w + 2) as usize]; (h + 2) as usize];
    for y in 0..h {
        for x in 0..w {
            f[(y + 1) as usize][(x + 1) as usize] = i64::from(mask[[y as usize, x as usize]]);
        }
    }
    let at = |f: &Vec<Vec<i64>>, (x, y): (i64, i64)| f[y as usize][x as usize];
    let dir_of = |from: (i64, i64), to: (i64, i64)| {
        DIRS.iter()
            .position(|&(dx, dy)| (from.0 + dx, from.1 + dy) == to)
            .unwrap()
    };
    let mut borders: Vec<RefBorder> = Vec::new();
    let mut nbd = 1i64;
    for y in 1..=h {
        let mut lnbd = 1i64;
        for x in 1..=w {
            let v = f[y as usize][x as usize];
            let mut start = None;
            if v == 1 && f[y as usize][(x - 1) as usize] == 0 {
                start = Some((BorderKind::Outer, (x - 1, y)));
            } else if v >= 1 && f[y as usize][(x + 1) as usize] == 0 {
                if v > 1 {
                    lnbd = v;
                }
                start = Some((BorderKind::Hole, (x + 1, y)));
            }
            if let Some((kind, from)) = start {
                nbd += 1;
                let (bk, bp, bi) = if lnbd == 1 {
                    (BorderKind::Hole, None, None)
                } else {
                    let b = &borders[(lnbd - 2) as usize];
                    (b.kind, b.parent, Some((lnbd - 2) as usize))
                };
                let parent = if bk == kind { bp } else { bi };
                let p0 = (x, y);
                let mut points = Vec::new();
                // (3.1) clockwise from `from` for a non-zero pixel.
                let d0 = dir_of(p0, from);
                let first = (1..8)
                    .map(|k| (d0 + 8 - k) % 8)
                    .map(|d| (p0.0 + DIRS[d].0, p0.1 + DIRS[d].1))
                    .find(|&q| at(&f, q) != 0);
                match first {
                    None => {
                        f[y as usize][x as usize] = -nbd;
                        points.push(PixelPoint::new((x - 1) as i32, (y - 1) as i32));
                    }
                    Some(p1) => {
                        let (mut p2, mut p3) = (p1, p0);
                        loop {
                            // (3.3) counter-clockwise from the neighbour after p2.
                            let d2 = dir_of(p3, p2);
                            let mut right_zero = false;
                            let mut p4 = p3;
                            for k in 1..=8 {
                                let d = (d2 + k) % 8;
                                let q = (p3.0 + DIRS[d].0, p3.1 + DIRS[d].1);
                                if at(&f, q) != 0 {
                                    p4 = q;
                                    break;
                                }
                                if d == 0 {
                                    right_zero = true;
                                }
                            }
                            // (3.4)
                            let cell = &mut f[p3.1 as usize][p3.0 as usize];
                            if right_zero {
                                *cell = -nbd;
                            } else if *cell == 1 {
                                *cell = nbd;
                            }
                            points.push(PixelPoint::new((p3.0 - 1) as i32, (p3.1 - 1) as i32));
                            // (3.5)
                            if p4 == p0 && p3 == p1 {
                                break;
                            }
                            p2 = p3;
                            p3 = p4;
                        }
                    }
                }
                borders.push(RefBorder {
                    points,
                    kind,
                    parent,
                });
            }
            let v = f[y as usize][x as usize];
            if v != 1 && v != 0 {
                lnbd = v.abs();
            }
        }
    }
    borders
}

fn mask_strategy() -> impl Strategy<Value = Array2<bool>> {
    (1usize..=24, 1usize..=24, 0.3f64..0.75).prop_flat_map(|(h, w, p)| {
        proptest::collection::vec(proptest::bool::weighted(p), h * w)
            .prop_map(move |v| Array2::from_shape_vec((h, w), v).unwrap())
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn find_contours_agrees_with_the_plain_algorithm(mask in mask_strategy()) {
        let reference = reference(&mask);
        let n = reference.len();
        // LIST: every border, reverse discovery order.
        let list = find_contours(mask.view(), RetrievalMode::List, ChainApprox::None);
        prop_assert_eq!(list.len(), n);
        for (c, r) in list.iter().zip(reference.iter().rev()) {
            prop_assert_eq!(&c.points, &r.points);
            prop_assert_eq!(c.kind, r.kind);
        }
        // TREE: the same parents; map output indices back to discovery indices by position in
        // the reversed LIST (start point and kind identify a border).
        let tree = find_contours(mask.view(), RetrievalMode::Tree, ChainApprox::None);
        let discovery = |c: &rocktrack_contour::Contour| {
            reference
                .iter()
                .position(|r| r.kind == c.kind && r.points == c.points)
                .unwrap()
        };
        let tree_disc: Vec<usize> = tree.iter().map(discovery).collect();
        for (i, c) in tree.iter().enumerate() {
            let k = tree_disc[i];
            prop_assert_eq!(c.parent.map(|p| tree_disc[p]), reference[k].parent);
            // Siblings follow in reverse discovery order.
            if let Some(nx) = c.next {
                prop_assert!(tree_disc[nx] < k);
                prop_assert_eq!(tree[nx].parent, c.parent);
            }
        }
        // EXTERNAL: the top-level outer borders, reverse discovery order.
        let ext = find_contours(mask.view(), RetrievalMode::External, ChainApprox::None);
        let want: Vec<&Vec<PixelPoint>> = reference
            .iter()
            .rev()
            .filter(|r| r.kind == BorderKind::Outer && r.parent.is_none())
            .map(|r| &r.points)
            .collect();
        let got: Vec<&Vec<PixelPoint>> = ext.iter().map(|c| &c.points).collect();
        prop_assert_eq!(got, want);
    }
}
