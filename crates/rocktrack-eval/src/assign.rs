//! Exact shortcuts around [`linear_sum_assignment`] for the sparse matrices of per-frame
//! matching. In a typical frame each ground-truth box overlaps at most one prediction, and
//! then the pairs we keep from SciPy's solution are forced, whatever its tie-breaking:
//!
//! * **Non-positive costs** (`−IoU`, `−score`): if the negative entries form a matching (at
//!   most one per row and per column) and every other entry is zero, every optimal
//!   assignment contains all negative entries — taking them all reaches the lower bound
//!   Σ(negative entries), and omitting one raises the sum because its row has no other
//!   negative entry. So SciPy's pairs on negative entries are exactly those entries.
//! * **Forbidden entries** (`NaN`, py-motmetrics): with the prohibitive-cost substitution an
//!   optimum maximises the number of allowed pairs first; if the allowed entries form a
//!   matching, all of them are in every optimum, and they are the only allowed pairs.
//!
//! Otherwise the full solver runs. The unit tests compare both paths on random matrices.

use ndarray::Array2;
use rocktrack_assign::linear_sum_assignment;

/// The pairs `(row, col)` of `linear_sum_assignment(cost)` with `cost < 0`, sorted by row, for
/// a matrix whose entries are all `≤ 0`.
pub(crate) fn negative_entry_pairs(cost: &Array2<f64>) -> Vec<(usize, usize)> {
    forced_pairs(cost, |c| c < 0.0, |c| c == 0.0).unwrap_or_else(|| {
        linear_sum_assignment(cost.view())
            .into_iter()
            .filter(|&(i, j)| cost[[i, j]] < 0.0)
            .collect()
    })
}

/// The pairs of `linear_sum_assignment(cost)` (forbidden = non-finite), sorted by row.
pub(crate) fn finite_entry_pairs(cost: &Array2<f64>) -> Vec<(usize, usize)> {
    forced_pairs(cost, f64::is_finite, |_| true)
        .unwrap_or_else(|| linear_sum_assignment(cost.view()))
}

/// The `candidate` entries if they form a matching and every other entry satisfies `rest`.
fn forced_pairs(
    cost: &Array2<f64>,
    candidate: impl Fn(f64) -> bool,
    rest: impl Fn(f64) -> bool,
) -> Option<Vec<(usize, usize)>> {
    let mut col_used = vec![false; cost.ncols()];
    let mut pairs = Vec::new();
    for (i, row) in cost.rows().into_iter().enumerate() {
        let mut row_used = false;
        for (j, &c) in row.iter().enumerate() {
            if candidate(c) {
                if row_used || col_used[j] {
                    return None;
                }
                row_used = true;
                col_used[j] = true;
                pairs.push((i, j));
            } else if !rest(c) {
                return None;
            }
        }
    }
    Some(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Sparse matrices: mostly zero (or forbidden), a few negative (or allowed) entries.
    fn sparse() -> impl Strategy<Value = Array2<f64>> {
        (1usize..6, 1usize..6).prop_flat_map(|(r, c)| {
            proptest::collection::vec(proptest::option::weighted(0.25, 1u8..4), r * c).prop_map(
                move |v| {
                    let data = v
                        .into_iter()
                        .map(|x| x.map_or(0.0, |k| -f64::from(k) / 4.0));
                    Array2::from_shape_vec((r, c), data.collect()).unwrap()
                },
            )
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        #[test]
        fn shortcut_equals_the_full_solver(cost in sparse()) {
            let full: Vec<(usize, usize)> = linear_sum_assignment(cost.view())
                .into_iter()
                .filter(|&(i, j)| cost[[i, j]] < 0.0)
                .collect();
            prop_assert_eq!(negative_entry_pairs(&cost), full);
            let forbidden = cost.mapv(|c| if c < 0.0 { 1.0 + c } else { f64::NAN });
            prop_assert_eq!(
                finite_entry_pairs(&forbidden),
                linear_sum_assignment(forbidden.view())
            );
        }
    }

    #[test]
    fn shortcut_applies_only_to_matchings() {
        let disjoint = ndarray::array![[-0.5, 0.0], [0.0, -0.2]];
        assert_eq!(
            forced_pairs(&disjoint, |c| c < 0.0, |c| c == 0.0),
            Some(vec![(0, 0), (1, 1)])
        );
        let crowded = ndarray::array![[-0.5, -0.4], [0.0, -0.2]];
        assert_eq!(forced_pairs(&crowded, |c| c < 0.0, |c| c == 0.0), None);
        assert_eq!(negative_entry_pairs(&crowded), vec![(0, 0), (1, 1)]);
    }
}
