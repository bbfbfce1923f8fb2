//! Greedy one-to-one matching in increasing cost order (spec §1.9 / §2.8 "greedy one-to-one").

use ndarray::ArrayView2;

/// Greedy one-to-one matching: repeatedly take the cheapest remaining pair whose row and
/// column are both still free.
///
/// Only entries with `cost <= max_cost` are candidates (non-finite entries never are; pass
/// `f64::INFINITY` to allow every finite entry). Candidates are visited in increasing cost;
/// equal costs are broken by `(row, col)` in lexicographic order, so the result is
/// deterministic. Returns `(row, col)` pairs sorted by row. Not optimal in general — use
/// [`crate::linear_sum_assignment`] for the minimum total cost.
pub fn greedy_assignment(cost: ArrayView2<'_, f64>, max_cost: f64) -> Vec<(usize, usize)> {
    let (n_rows, n_cols) = cost.dim();
    let mut candidates: Vec<(f64, usize, usize)> = cost
        .indexed_iter()
        .filter(|&(_, &c)| c.is_finite() && c <= max_cost)
        .map(|((r, c_idx), &c)| (c, r, c_idx))
        .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut row_used = vec![false; n_rows];
    let mut col_used = vec![false; n_cols];
    let mut pairs = Vec::new();
    for (_, r, c) in candidates {
        if !row_used[r] && !col_used[c] {
            row_used[r] = true;
            col_used[c] = true;
            pairs.push((r, c));
        }
    }
    pairs.sort_unstable();
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn ties_break_by_row_then_column() {
        let cost = array![[1.0, 1.0], [1.0, 1.0]];
        assert_eq!(greedy_assignment(cost.view(), 10.0), vec![(0, 0), (1, 1)]);
    }

    #[test]
    fn max_cost_is_inclusive_and_non_finite_is_skipped() {
        let cost = array![[2.0, f64::NAN], [f64::INFINITY, 3.0]];
        assert_eq!(greedy_assignment(cost.view(), 2.0), vec![(0, 0)]);
        assert_eq!(
            greedy_assignment(cost.view(), f64::INFINITY),
            vec![(0, 0), (1, 1)]
        );
    }

    #[test]
    fn greedy_is_not_optimal() {
        // Greedy takes (0,0)=0 and then must take (1,1)=10; optimum is 1+1.
        let cost = array![[0.0, 1.0], [1.0, 10.0]];
        assert_eq!(greedy_assignment(cost.view(), 100.0), vec![(0, 0), (1, 1)]);
    }
}
