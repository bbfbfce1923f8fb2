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
//! * **Unique optimum** (non-positive costs, the general case): the negative entries of any
//!   optimal assignment form a minimum-weight matching of the bipartite graph of negative
//!   entries (zeros fill the rest at no cost), and that problem splits into the graph's
//!   connected components. When every component is small, we enumerate its matchings; if each
//!   component's minimum beats every other matching of the component by a clear margin
//!   ([`UNIQUE_MARGIN`], far above the solver's rounding error), the minimum is the only
//!   optimum, so it is what SciPy's solver returns whatever its tie rule. Near-ties and large
//!   components fall back to the solver.
//!
//! Otherwise the full solver runs. The unit tests compare both paths on random matrices.

use std::cell::RefCell;

use ndarray::Array2;
use rocktrack_assign::linear_sum_assignment;

/// The pairs `(row, col)` of `linear_sum_assignment(cost)` with `cost < 0`, sorted by row, for
/// a matrix whose entries are all `≤ 0`.
pub(crate) fn negative_entry_pairs(cost: &Array2<f64>) -> Vec<(usize, usize)> {
    SCRATCH
        .with(|s| unique_optimum_pairs(cost, &mut s.borrow_mut()))
        .unwrap_or_else(|| full_negative_pairs(cost))
}

/// The negative-entry pairs of the full solver's assignment.
fn full_negative_pairs(cost: &Array2<f64>) -> Vec<(usize, usize)> {
    linear_sum_assignment(cost.view())
        .into_iter()
        .filter(|&(i, j)| cost[[i, j]] < 0.0)
        .collect()
}

/// Relative margin by which a component's best matching must beat every other matching of
/// the component for [`unique_optimum_pairs`] to answer. The solver's floating-point error on
/// these matrices (entries of magnitude ≤ ~10³, a few dozen rows) is below 10⁻¹⁰.
const UNIQUE_MARGIN: f64 = 1e-7;

/// Most search nodes spent enumerating the matchings of one matrix before giving up.
const ENUMERATION_LIMIT: usize = 4096;

/// Work vectors of [`unique_optimum_pairs`], reused across calls on a thread (each is reset
/// before use, so results never depend on earlier calls).
#[derive(Default)]
struct Scratch {
    /// Negative entries `(row, col, cost)`, grouped by row.
    edges: Vec<(usize, usize, f64)>,
    /// Edge range of each row.
    row_edges: Vec<(usize, usize)>,
    /// Union–find parents over rows `0..nr` and columns `nr..nr + nc`.
    parent: Vec<usize>,
    /// `(component root, row)` of every row with an edge.
    comp_rows: Vec<(usize, usize)>,
    /// Lower bounds of the remaining rows of a component.
    bound: Vec<f64>,
    col_used: Vec<bool>,
    /// The matching being built and the best one found, by row.
    current: Vec<Option<usize>>,
    best: Vec<Option<usize>>,
    /// Rows of the component being searched.
    rows: Vec<usize>,
    /// Column per row of the answer.
    chosen: Vec<Option<usize>>,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// The unique minimum-weight matching of the negative entries of a matrix whose other entries
/// are zero, sorted by row; `None` if some entry is positive, the minimum is not unique by
/// [`UNIQUE_MARGIN`], or the components are too large to enumerate. A matrix whose negative
/// entries already form a matching answers at once (the first shortcut of the module docs).
fn unique_optimum_pairs(cost: &Array2<f64>, s: &mut Scratch) -> Option<Vec<(usize, usize)>> {
    let (nr, nc) = cost.dim();
    s.edges.clear();
    s.row_edges.clear();
    s.row_edges.resize(nr, (0, 0));
    s.col_used.clear();
    s.col_used.resize(nc, false);
    let mut is_matching = true;
    // A matrix not in standard layout goes to the full solver (none is, in this crate).
    let flat = cost.as_slice()?;
    for (i, row) in flat.chunks_exact(nc.max(1)).take(nr).enumerate() {
        let start = s.edges.len();
        for (j, &c) in row.iter().enumerate() {
            if c < 0.0 {
                is_matching &= !s.col_used[j] && s.edges.len() == start;
                s.col_used[j] = true;
                s.edges.push((i, j, c));
            } else if c != 0.0 {
                return None;
            }
        }
        s.row_edges[i] = (start, s.edges.len());
    }
    if is_matching {
        return Some(s.edges.iter().map(|&(i, j, _)| (i, j)).collect());
    }
    s.col_used.fill(false);
    s.parent.clear();
    s.parent.extend(0..nr + nc);
    for &(i, j, _) in &s.edges {
        let (a, b) = (find(&mut s.parent, i), find(&mut s.parent, nr + j));
        if a != b {
            s.parent[a.max(b)] = a.min(b);
        }
    }
    s.comp_rows.clear();
    for i in 0..nr {
        let (start, end) = s.row_edges[i];
        if end > start {
            let root = find(&mut s.parent, i);
            s.comp_rows.push((root, i));
            // Most negative first, so that good matchings are found early and prune the rest.
            s.edges[start..end].sort_unstable_by(|a, b| a.2.total_cmp(&b.2));
        }
    }
    s.comp_rows.sort_unstable();
    s.current.clear();
    s.current.resize(nr, None);
    s.best.clear();
    s.best.resize(nr, None);
    s.chosen.clear();
    s.chosen.resize(nr, None);
    let mut budget = ENUMERATION_LIMIT;
    let mut g = 0;
    while g < s.comp_rows.len() {
        let root = s.comp_rows[g].0;
        s.rows.clear();
        while g < s.comp_rows.len() && s.comp_rows[g].0 == root {
            s.rows.push(s.comp_rows[g].1);
            g += 1;
        }
        if let [row] = s.rows[..] {
            // A single row: its most negative entry (forced if it is the only one, as in the
            // first shortcut), unique unless the next one is as low.
            let (start, end) = s.row_edges[row];
            let best = s.edges[start].2;
            if end > start + 1 && s.edges[start + 1].2 - best <= UNIQUE_MARGIN * (1.0 + best.abs())
            {
                return None;
            }
            s.chosen[row] = Some(s.edges[start].1);
            continue;
        }
        // bound[p]: the lowest sum rows p.. could add (each row's most negative entry).
        s.bound.clear();
        s.bound.resize(s.rows.len() + 1, 0.0);
        for p in (0..s.rows.len()).rev() {
            s.bound[p] = s.bound[p + 1] + s.edges[s.row_edges[s.rows[p]].0].2;
        }
        let mut search = Search {
            edges: &s.edges,
            row_edges: &s.row_edges,
            rows: &s.rows,
            bound: &s.bound,
            col_used: &mut s.col_used,
            current: &mut s.current,
            best_choice: &mut s.best,
            best: f64::INFINITY,
            second: f64::INFINITY,
            budget: &mut budget,
        };
        if !search.run(0, 0.0) {
            return None;
        }
        let (best, second) = (search.best, search.second);
        if second - best <= UNIQUE_MARGIN * (1.0 + best.abs()) {
            return None;
        }
        for &r in &s.rows {
            s.chosen[r] = s.best[r];
        }
    }
    Some(
        s.chosen
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.map(|j| (i, j)))
            .collect(),
    )
}

/// Exhaustive search over the matchings of one component, keeping the two smallest sums.
/// A branch is cut when even its lower bound cannot go below the second smallest sum, so the
/// two values found are exact.
struct Search<'a> {
    edges: &'a [(usize, usize, f64)],
    row_edges: &'a [(usize, usize)],
    rows: &'a [usize],
    bound: &'a [f64],
    col_used: &'a mut [bool],
    /// Partial matching, by matrix row.
    current: &'a mut [Option<usize>],
    /// Best matching found, by matrix row.
    best_choice: &'a mut [Option<usize>],
    best: f64,
    second: f64,
    budget: &'a mut usize,
}

impl Search<'_> {
    /// Extends the partial matching from component row `pos`; `false` when over budget.
    fn run(&mut self, pos: usize, sum: f64) -> bool {
        if sum + self.bound[pos] >= self.second {
            return true;
        }
        if *self.budget == 0 {
            return false;
        }
        *self.budget -= 1;
        if pos == self.rows.len() {
            if sum < self.best {
                self.second = self.best;
                self.best = sum;
                for &r in self.rows {
                    self.best_choice[r] = self.current[r];
                }
            } else if sum < self.second {
                self.second = sum;
            }
            return true;
        }
        let row = self.rows[pos];
        let (start, end) = self.row_edges[row];
        for e in start..end {
            let (_, j, c) = self.edges[e];
            if self.col_used[j] {
                continue;
            }
            self.col_used[j] = true;
            self.current[row] = Some(j);
            let ok = self.run(pos + 1, sum + c);
            self.col_used[j] = false;
            self.current[row] = None;
            if !ok {
                return false;
            }
        }
        self.run(pos + 1, sum)
    }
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

    /// Sparse matrices with continuous values: ties are rare, so the unique-optimum path runs.
    fn sparse_continuous() -> impl Strategy<Value = Array2<f64>> {
        (1usize..9, 1usize..9).prop_flat_map(|(r, c)| {
            proptest::collection::vec(proptest::option::weighted(0.35, 0.001f64..1.0), r * c)
                .prop_map(move |v| {
                    let data = v.into_iter().map(|x| x.map_or(0.0, |k| -k));
                    Array2::from_shape_vec((r, c), data.collect()).unwrap()
                })
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        #[test]
        fn unique_optimum_equals_the_full_solver(cost in sparse_continuous()) {
            if let Some(pairs) = unique_optimum_pairs(&cost, &mut Scratch::default()) {
                prop_assert_eq!(pairs, full_negative_pairs(&cost));
            }
            prop_assert_eq!(negative_entry_pairs(&cost), full_negative_pairs(&cost));
        }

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
        assert_eq!(
            unique_optimum_pairs(&crowded, &mut Scratch::default()),
            Some(vec![(0, 0), (1, 1)])
        );
    }

    #[test]
    fn ties_and_positive_entries_fall_back() {
        // Two optimal matchings of equal weight: the solver's tie rule decides.
        let tied = ndarray::array![[-0.5, -0.5], [-0.5, -0.5]];
        assert_eq!(unique_optimum_pairs(&tied, &mut Scratch::default()), None);
        assert_eq!(negative_entry_pairs(&tied), vec![(0, 0), (1, 1)]);
        let positive = ndarray::array![[-0.5, 0.1], [-0.5, -0.2]];
        assert_eq!(
            unique_optimum_pairs(&positive, &mut Scratch::default()),
            None
        );
        // Two components, one forced and one with a choice.
        let two = ndarray::array![
            [-0.9, 0.0, 0.0, 0.0],
            [0.0, -0.3, -0.6, 0.0],
            [0.0, -0.5, 0.0, 0.0],
        ];
        assert_eq!(
            unique_optimum_pairs(&two, &mut Scratch::default()),
            Some(vec![(0, 0), (1, 2), (2, 1)])
        );
        assert_eq!(negative_entry_pairs(&two), full_negative_pairs(&two));
    }
}
