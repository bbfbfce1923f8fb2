//! The solver against exhaustive search on small matrices, and SciPy's tie behaviour.

use ndarray::{Array2, array};
use proptest::prelude::*;
use rocktrack_assign::{greedy_assignment, linear_sum_assignment, try_linear_sum_assignment};

/// Minimum total cost over all injections of the shorter side into the longer one.
fn brute_force_min(cost: &Array2<f64>) -> f64 {
    // Work on the wide orientation: every row of the shorter side gets a distinct column.
    let wide = if cost.nrows() <= cost.ncols() {
        cost.clone()
    } else {
        cost.t().to_owned()
    };
    fn rec(wide: &Array2<f64>, row: usize, used: &mut [bool], acc: f64, best: &mut f64) {
        if row == wide.nrows() {
            *best = best.min(acc);
            return;
        }
        for col in 0..wide.ncols() {
            if !used[col] {
                used[col] = true;
                rec(wide, row + 1, used, acc + wide[[row, col]], best);
                used[col] = false;
            }
        }
    }
    let mut best = f64::INFINITY;
    rec(&wide, 0, &mut vec![false; wide.ncols()], 0.0, &mut best);
    best
}

fn total(cost: &Array2<f64>, pairs: &[(usize, usize)]) -> f64 {
    pairs.iter().map(|&(i, j)| cost[[i, j]]).sum()
}

fn matrix() -> impl Strategy<Value = Array2<f64>> {
    (0usize..=5, 0usize..=5).prop_flat_map(|(nr, nc)| {
        // Small integers make exact ties frequent.
        proptest::collection::vec(0i32..6, nr * nc).prop_map(move |v| {
            Array2::from_shape_vec((nr, nc), v.into_iter().map(f64::from).collect())
                .expect("shape matches length")
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn optimal_total_equals_brute_force(cost in matrix()) {
        let pairs = linear_sum_assignment(cost.view());
        let (nr, nc) = cost.dim();
        prop_assert_eq!(pairs.len(), nr.min(nc));
        // Sorted by row, one-to-one.
        prop_assert!(pairs.windows(2).all(|w| w[0].0 < w[1].0));
        let mut cols: Vec<usize> = pairs.iter().map(|p| p.1).collect();
        cols.sort_unstable();
        cols.dedup();
        prop_assert_eq!(cols.len(), pairs.len());
        prop_assert_eq!(total(&cost, &pairs), brute_force_min(&cost));
        prop_assert_eq!(try_linear_sum_assignment(cost.view()).unwrap(), pairs);
    }

    #[test]
    fn continuous_costs_are_optimal(v in proptest::collection::vec(-10.0f64..10.0, 20)) {
        let cost = Array2::from_shape_vec((4, 5), v).unwrap();
        let pairs = linear_sum_assignment(cost.view());
        prop_assert!((total(&cost, &pairs) - brute_force_min(&cost)).abs() < 1e-9);
        let t = cost.t().to_owned();
        let tp = linear_sum_assignment(t.view());
        prop_assert!((total(&t, &tp) - brute_force_min(&cost)).abs() < 1e-9);
    }

    #[test]
    fn forbidden_entries_maximise_cardinality(
        v in proptest::collection::vec(proptest::option::weighted(0.6, 0i32..5), 16)
    ) {
        let cost = Array2::from_shape_vec(
            (4, 4),
            v.iter().map(|x| x.map_or(f64::INFINITY, f64::from)).collect(),
        ).unwrap();
        let pairs = linear_sum_assignment(cost.view());
        prop_assert!(pairs.iter().all(|&(i, j)| cost[[i, j]].is_finite()));
        // Brute force: maximum number of finite pairs, then minimum cost.
        let mut best = (0usize, 0.0f64);
        for perm in permutations(4) {
            let chosen: Vec<f64> = perm.iter().enumerate()
                .map(|(i, &j)| cost[[i, j]]).filter(|c| c.is_finite()).collect();
            let key = (chosen.len(), chosen.iter().sum::<f64>());
            if key.0 > best.0 || (key.0 == best.0 && key.1 < best.1) { best = key; }
        }
        prop_assert_eq!((pairs.len(), total(&cost, &pairs)), best);
        let g = greedy_assignment(cost.view(), f64::INFINITY);
        prop_assert!(g.iter().all(|&(i, j)| cost[[i, j]].is_finite()));
    }
}

fn permutations(n: usize) -> Vec<Vec<usize>> {
    if n == 0 {
        return vec![vec![]];
    }
    let mut out = Vec::new();
    for p in permutations(n - 1) {
        for pos in 0..=p.len() {
            let mut q = p.clone();
            q.insert(pos, n - 1);
            out.push(q);
        }
    }
    out
}

/// Expected results of `scipy.optimize.linear_sum_assignment` on tie-heavy inputs, obtained
/// by tracing SciPy's `rectangular_lsap.cpp` by hand (SciPy is not installed here); the
/// constant-matrix cases are SciPy's documented identity behaviour (issue #11602).
#[test]
fn scipy_ties() {
    // Constant matrices: identity (SciPy #11602), also rectangular.
    let wide = Array2::<f64>::ones((2, 4));
    assert_eq!(linear_sum_assignment(wide.view()), vec![(0, 0), (1, 1)]);
    let tall = Array2::<f64>::ones((4, 2));
    assert_eq!(linear_sum_assignment(tall.view()), vec![(0, 0), (1, 1)]);
    // One column equally good for two rows: the first row gets it, the second row
    // is displaced to its next-best column.
    let cost = array![[0.0, 1.0], [0.0, 1.0]];
    assert_eq!(linear_sum_assignment(cost.view()), vec![(0, 0), (1, 1)]);
    // A single row with equal costs takes the lowest column index.
    let row = array![[3.0, 3.0, 3.0]];
    assert_eq!(linear_sum_assignment(row.view()), vec![(0, 0)]);
    // One column, equal costs: the first row.
    let col = array![[2.0], [2.0], [2.0]];
    assert_eq!(linear_sum_assignment(col.view()), vec![(0, 0)]);
}

#[test]
fn empty_sides() {
    let e = Array2::<f64>::zeros((0, 3));
    assert!(linear_sum_assignment(e.view()).is_empty());
    let e = Array2::<f64>::zeros((3, 0));
    assert!(linear_sum_assignment(e.view()).is_empty());
}
