//! Exact shortcuts around [`linear_sum_assignment`] for the sparse matrices of per-frame
//! matching. A frame's cost matrix is given by its listed entries `(row, col, cost)` (every
//! other cell is zero, or forbidden); only pairs of boxes that overlap are listed, so memory and
//! time follow the overlapping pairs, not GT × predictions.
//!
//! * **Non-positive costs** (`−IoU`, `−score`): if the negative entries form a matching (at
//!   most one per row and per column) and every other entry is zero, every optimal
//!   assignment contains all negative entries — taking them all reaches the lower bound
//!   Σ(negative entries), and omitting one raises the sum because its row has no other
//!   negative entry. So SciPy's pairs on negative entries are exactly those entries.
//! * **Forbidden entries** (`NaN`, py-motmetrics): with the prohibitive-cost substitution an
//!   optimum maximises the number of allowed pairs first; if the allowed entries form a
//!   matching, all of them are in every optimum, and they are the only allowed pairs.
//! * **Unique optimum** (non-positive costs, the general case): the negative entries of any
//!   optimal assignment form a minimum-weight matching of the bipartite graph of negative
//!   entries (zeros fill the rest at no cost), and that problem splits into the graph's
//!   connected components. When a component is small, we enumerate its matchings; if its
//!   minimum beats every other matching of the component by a clear margin
//!   ([`UNIQUE_MARGIN`], far above the solver's rounding error), the minimum is the only
//!   optimum, so it is what SciPy's solver returns whatever its tie rule.
//!
//! **Tie rule** (the only case where the solver's choice shows): when some component has
//! near-tied optima, or is too large to enumerate, a frame of at most [`DENSE_FALLBACK_CELLS`]
//! cells is solved whole by [`linear_sum_assignment`] on its dense matrix, exactly as the
//! reference tools do (same pairs, SciPy's tie rule). A larger frame — beyond what those tools
//! handle in memory — solves each such component alone, on the dense sub-matrix of its rows
//! and columns (in increasing index order), so the optimum value is the same but, among
//! exactly tied optima, the pairs are those SciPy picks on the sub-matrix. The unit tests
//! check both paths against the whole-matrix solver on random matrices, ties included.

use std::cell::RefCell;

use ndarray::Array2;
use rocktrack_assign::linear_sum_assignment;

/// Largest frame (GT × predictions) whose ambiguous components are solved on the whole dense
/// matrix (8 MB of costs), as the reference tools solve every frame.
pub(crate) const DENSE_FALLBACK_CELLS: usize = 1 << 20;

/// `dense_cells` value of the reference path: every frame goes to the whole-matrix solver,
/// without shortcuts (the dense reference of the tests).
pub(crate) const ALWAYS_DENSE: usize = usize::MAX;

/// A frame's cost matrix: `n_rows × n_cols`, the listed entries `(row, col, cost)` (sorted by
/// row, then column, each cell at most once) and every other cell zero (or forbidden).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SparseCost<'a> {
    pub n_rows: usize,
    pub n_cols: usize,
    pub entries: &'a [(usize, usize, f64)],
    /// Frames of at most this many cells take the whole-matrix fallback (see the module
    /// docs); [`DENSE_FALLBACK_CELLS`] except in tests of the per-component path.
    pub dense_cells: usize,
}

impl SparseCost<'_> {
    fn dense(&self, fill: f64) -> Array2<f64> {
        let mut m = Array2::from_elem((self.n_rows, self.n_cols), fill);
        for &(i, j, c) in self.entries {
            m[[i, j]] = c;
        }
        m
    }

    fn is_small(&self) -> bool {
        self.n_rows
            .checked_mul(self.n_cols)
            .is_some_and(|c| c <= self.dense_cells)
    }
}

/// The listed entries of a dense matrix (every cell other than `fill`), row-major.
pub(crate) fn entries_of(
    cost: &Array2<f64>,
    keep: impl Fn(f64) -> bool,
) -> Vec<(usize, usize, f64)> {
    cost.indexed_iter()
        .filter(|&(_, &c)| keep(c))
        .map(|((i, j), &c)| (i, j, c))
        .collect()
}

/// The pairs `(row, col)` of `linear_sum_assignment(cost)` with `cost < 0`, sorted by row, for
/// a matrix whose entries are all `≤ 0` (other cells zero).
pub(crate) fn negative_entry_pairs(cost: SparseCost<'_>) -> Vec<(usize, usize)> {
    if cost.dense_cells == ALWAYS_DENSE {
        return full_negative_pairs(&cost.dense(-0.0));
    }
    let outcome = SCRATCH.with(|s| unique_optimum_pairs(cost, &mut s.borrow_mut()));
    match outcome {
        Outcome::Solved(pairs) => pairs,
        // `-0.0`, as the negated IoU and score matrices hold (the solver compares equal
        // zeros alike either way).
        Outcome::Ambiguous { .. } if cost.is_small() => full_negative_pairs(&cost.dense(-0.0)),
        Outcome::Ambiguous { mut solved, open } => {
            for rows in open {
                solved.extend(component_pairs(cost, &rows, -0.0, true));
            }
            solved.sort_unstable();
            solved
        }
    }
}

/// The negative-entry pairs of the full solver's assignment of a dense matrix.
pub(crate) fn full_negative_pairs(cost: &Array2<f64>) -> Vec<(usize, usize)> {
    linear_sum_assignment(cost.view())
        .into_iter()
        .filter(|&(i, j)| cost[[i, j]] < 0.0)
        .collect()
}

/// The solver's pairs on the dense sub-matrix of one component (its `rows`, and the columns
/// of their entries), mapped back; with `negative_only`, only pairs on negative entries.
fn component_pairs(
    cost: SparseCost<'_>,
    rows: &[usize],
    fill: f64,
    negative_only: bool,
) -> Vec<(usize, usize)> {
    let mut sub: Vec<(usize, usize, f64)> = Vec::new();
    for &r in rows {
        let a = cost.entries.partition_point(|e| e.0 < r);
        let b = cost.entries.partition_point(|e| e.0 <= r);
        sub.extend_from_slice(&cost.entries[a..b]);
    }
    let mut cols: Vec<usize> = sub.iter().map(|e| e.1).collect();
    cols.sort_unstable();
    cols.dedup();
    let mut rows = rows.to_vec();
    rows.sort_unstable();
    let mut m = Array2::from_elem((rows.len(), cols.len()), fill);
    for &(i, j, c) in &sub {
        // Invariant: every entry's row and column are in the component's lists.
        let (p, q) = (
            rows.binary_search(&i).unwrap_or_default(),
            cols.binary_search(&j).unwrap_or_default(),
        );
        m[[p, q]] = c;
    }
    linear_sum_assignment(m.view())
        .into_iter()
        .filter(|&(p, q)| !negative_only || m[[p, q]] < 0.0)
        .map(|(p, q)| (rows[p], cols[q]))
        .collect()
}

/// Relative margin by which a component's best matching must beat every other matching of
/// the component for [`unique_optimum_pairs`] to answer. The solver's floating-point error on
/// these matrices (entries of magnitude ≤ ~10³, a few dozen rows) is below 10⁻¹⁰.
const UNIQUE_MARGIN: f64 = 1e-7;

/// Most search nodes spent enumerating the matchings of one component before giving up.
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

/// What [`unique_optimum_pairs`] found.
#[derive(Debug, PartialEq)]
enum Outcome {
    /// The unique optimum's negative pairs, sorted by row.
    Solved(Vec<(usize, usize)>),
    /// Some components (their rows in `open`) have near-tied optima, are too large to
    /// enumerate, or hold a positive or `NaN` entry; `solved` holds the pairs of the others.
    Ambiguous {
        solved: Vec<(usize, usize)>,
        open: Vec<Vec<usize>>,
    },
}

/// The minimum-weight matching of the negative entries of a matrix whose other entries are
/// zero, component by component (see the module docs). A matrix whose negative entries
/// already form a matching answers at once (the first shortcut of the module docs).
fn unique_optimum_pairs(cost: SparseCost<'_>, s: &mut Scratch) -> Outcome {
    let (nr, nc) = (cost.n_rows, cost.n_cols);
    s.edges.clear();
    s.row_edges.clear();
    s.row_edges.resize(nr, (0, 0));
    s.col_used.clear();
    s.col_used.resize(nc, false);
    let mut is_matching = true;
    // Rows holding an entry that is neither negative nor zero: their component is open.
    let mut odd_rows: Vec<usize> = Vec::new();
    let mut k = 0;
    for i in 0..nr {
        let start = s.edges.len();
        while k < cost.entries.len() && cost.entries[k].0 == i {
            let (_, j, c) = cost.entries[k];
            k += 1;
            if c < 0.0 {
                is_matching &= !s.col_used[j] && s.edges.len() == start;
                s.col_used[j] = true;
                s.edges.push((i, j, c));
            } else if c != 0.0 {
                // Positive or NaN: the component goes to the solver, with this entry.
                odd_rows.push(i);
                s.edges.push((i, j, 0.0));
                is_matching = false;
            }
        }
        s.row_edges[i] = (start, s.edges.len());
    }
    if is_matching {
        return Outcome::Solved(s.edges.iter().map(|&(i, j, _)| (i, j)).collect());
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
    let mut odd_roots: Vec<usize> = odd_rows.iter().map(|&i| find(&mut s.parent, i)).collect();
    odd_roots.sort_unstable();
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
    let mut solved: Vec<(usize, usize)> = Vec::new();
    let mut open: Vec<Vec<usize>> = Vec::new();
    let mut g = 0;
    while g < s.comp_rows.len() {
        let root = s.comp_rows[g].0;
        s.rows.clear();
        while g < s.comp_rows.len() && s.comp_rows[g].0 == root {
            s.rows.push(s.comp_rows[g].1);
            g += 1;
        }
        if odd_roots.binary_search(&root).is_ok() {
            open.push(s.rows.clone());
            continue;
        }
        if let [row] = s.rows[..] {
            // A single row: its most negative entry (forced if it is the only one, as in the
            // first shortcut), unique unless the next one is as low.
            let (start, end) = s.row_edges[row];
            let best = s.edges[start].2;
            if end > start + 1 && s.edges[start + 1].2 - best <= UNIQUE_MARGIN * (1.0 + best.abs())
            {
                open.push(vec![row]);
            } else {
                solved.push((row, s.edges[start].1));
            }
            continue;
        }
        // bound[p]: the lowest sum rows p.. could add (each row's most negative entry).
        s.bound.clear();
        s.bound.resize(s.rows.len() + 1, 0.0);
        for p in (0..s.rows.len()).rev() {
            s.bound[p] = s.bound[p + 1] + s.edges[s.row_edges[s.rows[p]].0].2;
        }
        let mut budget = ENUMERATION_LIMIT;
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
        let finished = search.run(0, 0.0);
        let (best, second) = (search.best, search.second);
        // An aborted search leaves `col_used` and `current` as they were (each step undoes
        // itself on the way out), so the next component starts clean.
        if !finished || second - best <= UNIQUE_MARGIN * (1.0 + best.abs()) {
            open.push(s.rows.clone());
            continue;
        }
        for &r in &s.rows {
            if let Some(j) = s.best[r] {
                solved.push((r, j));
            }
        }
    }
    if open.is_empty() {
        solved.sort_unstable();
        Outcome::Solved(solved)
    } else {
        Outcome::Ambiguous { solved, open }
    }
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

/// The pairs of `linear_sum_assignment(cost)` for a matrix whose listed entries are allowed
/// (finite) and every other cell forbidden, sorted by row.
pub(crate) fn finite_entry_pairs(cost: SparseCost<'_>) -> Vec<(usize, usize)> {
    if cost.dense_cells == ALWAYS_DENSE {
        return linear_sum_assignment(cost.dense(f64::NAN).view());
    }
    if let Some(pairs) = forced_pairs(cost) {
        return pairs;
    }
    if cost.is_small() {
        return linear_sum_assignment(cost.dense(f64::NAN).view());
    }
    let mut pairs = Vec::new();
    for rows in components(cost) {
        if let [r] = rows[..] {
            // One row with one allowed entry (and so a column no other row reaches): forced.
            let a = cost.entries.partition_point(|e| e.0 < r);
            let b = cost.entries.partition_point(|e| e.0 <= r);
            if let [_] = cost.entries[a..b] {
                pairs.push((r, cost.entries[a].1));
                continue;
            }
        }
        pairs.extend(component_pairs(cost, &rows, f64::NAN, false));
    }
    pairs.sort_unstable();
    pairs
}

/// Every pair of `linear_sum_assignment(cost)` (other cells `-0.0`), sorted by row: on the
/// whole matrix for a small frame, per component of the listed entries otherwise (a pair
/// outside every entry is then not reported; callers ignore such zero-cost pairs).
pub(crate) fn all_pairs(cost: SparseCost<'_>) -> Vec<(usize, usize)> {
    if cost.is_small() {
        return linear_sum_assignment(cost.dense(-0.0).view());
    }
    let mut pairs = Vec::new();
    for rows in components(cost) {
        pairs.extend(component_pairs(cost, &rows, -0.0, false));
    }
    pairs.sort_unstable();
    pairs
}

/// The rows of each connected component of the entries' bipartite graph (rows without an
/// entry are left out), components in order of their smallest row.
fn components(cost: SparseCost<'_>) -> Vec<Vec<usize>> {
    let (nr, nc) = (cost.n_rows, cost.n_cols);
    let mut parent: Vec<usize> = (0..nr + nc).collect();
    for &(i, j, _) in cost.entries {
        let (a, b) = (find(&mut parent, i), find(&mut parent, nr + j));
        if a != b {
            parent[a.max(b)] = a.min(b);
        }
    }
    let mut by_root: Vec<(usize, usize)> = Vec::new();
    let mut last = usize::MAX;
    for &(i, _, _) in cost.entries {
        if i != last {
            by_root.push((find(&mut parent, i), i));
            last = i;
        }
    }
    by_root.sort_unstable();
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut prev = usize::MAX;
    for (root, i) in by_root {
        if root != prev {
            out.push(Vec::new());
            prev = root;
        }
        if let Some(c) = out.last_mut() {
            c.push(i);
        }
    }
    out
}

/// The entries if they form a matching (at most one per row and per column).
fn forced_pairs(cost: SparseCost<'_>) -> Option<Vec<(usize, usize)>> {
    let mut col_used = vec![false; cost.n_cols];
    let mut pairs = Vec::with_capacity(cost.entries.len());
    let mut last_row = usize::MAX;
    for &(i, j, _) in cost.entries {
        if i == last_row || col_used[j] {
            return None;
        }
        last_row = i;
        col_used[j] = true;
        pairs.push((i, j));
    }
    Some(pairs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Sparse matrices: mostly zero (or forbidden), a few negative (or allowed) entries.
    fn sparse() -> impl Strategy<Value = Array2<f64>> {
        (1usize..7, 1usize..7).prop_flat_map(|(r, c)| {
            proptest::collection::vec(proptest::option::weighted(0.3, 1u8..4), r * c).prop_map(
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

    fn sparse_of(cost: &Array2<f64>, keep: impl Fn(f64) -> bool) -> Vec<(usize, usize, f64)> {
        entries_of(cost, keep)
    }

    fn view<'a>(cost: &Array2<f64>, entries: &'a [(usize, usize, f64)]) -> SparseCost<'a> {
        SparseCost {
            n_rows: cost.nrows(),
            n_cols: cost.ncols(),
            entries,
            dense_cells: DENSE_FALLBACK_CELLS,
        }
    }

    /// The same matrix, always solved per component.
    fn per_component<'a>(cost: &Array2<f64>, entries: &'a [(usize, usize, f64)]) -> SparseCost<'a> {
        SparseCost {
            dense_cells: 0,
            ..view(cost, entries)
        }
    }

    fn total(cost: &Array2<f64>, pairs: &[(usize, usize)]) -> f64 {
        pairs.iter().map(|&(i, j)| cost[[i, j]]).sum()
    }

    /// A set of pairs uses each row and each column at most once.
    fn is_matching(pairs: &[(usize, usize)]) -> bool {
        let mut rows: Vec<usize> = pairs.iter().map(|p| p.0).collect();
        let mut cols: Vec<usize> = pairs.iter().map(|p| p.1).collect();
        rows.sort_unstable();
        cols.sort_unstable();
        rows.windows(2).all(|w| w[0] != w[1]) && cols.windows(2).all(|w| w[0] != w[1])
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn unique_optimum_equals_the_full_solver(cost in sparse_continuous()) {
            let e = sparse_of(&cost, |c| c != 0.0);
            let full = full_negative_pairs(&cost);
            if let Outcome::Solved(pairs) = unique_optimum_pairs(view(&cost, &e), &mut Scratch::default()) {
                prop_assert_eq!(&pairs, &full);
            }
            prop_assert_eq!(&negative_entry_pairs(view(&cost, &e)), &full);
            // Without ties, solving components alone gives the same pairs too.
            prop_assert_eq!(&negative_entry_pairs(per_component(&cost, &e)), &full);
        }

        #[test]
        fn sparse_paths_equal_the_full_solver(cost in sparse()) {
            let e = sparse_of(&cost, |c| c != 0.0);
            let full = full_negative_pairs(&cost);
            // Small frames: the whole-matrix solver, ties included.
            prop_assert_eq!(&negative_entry_pairs(view(&cost, &e)), &full);
            // Large frames (forced here): per component; the same optimum, a matching of
            // negative entries, and the whole-matrix pairs wherever a component's optimum is
            // unique.
            let per = negative_entry_pairs(per_component(&cost, &e));
            prop_assert!(is_matching(&per));
            prop_assert!(per.iter().all(|&(i, j)| cost[[i, j]] < 0.0));
            prop_assert_eq!(total(&cost, &per), total(&cost, &full));
            if let Outcome::Solved(p) = unique_optimum_pairs(view(&cost, &e), &mut Scratch::default()) {
                prop_assert_eq!(&per, &p);
            }

            let forbidden = cost.mapv(|c| if c < 0.0 { 1.0 + c } else { f64::NAN });
            let fe = sparse_of(&forbidden, f64::is_finite);
            let full = linear_sum_assignment(forbidden.view());
            prop_assert_eq!(&finite_entry_pairs(view(&forbidden, &fe)), &full);
            let per = finite_entry_pairs(per_component(&forbidden, &fe));
            prop_assert!(is_matching(&per));
            prop_assert!(per.iter().all(|&(i, j)| forbidden[[i, j]].is_finite()));
            prop_assert_eq!(per.len(), full.len());
            prop_assert!((total(&forbidden, &per) - total(&forbidden, &full)).abs() < 1e-9);
        }

        #[test]
        fn forbidden_components_without_ties_equal_the_full_solver(cost in sparse_continuous()) {
            let forbidden = cost.mapv(|c| if c < 0.0 { 1.0 + c } else { f64::NAN });
            let fe = sparse_of(&forbidden, f64::is_finite);
            let full = linear_sum_assignment(forbidden.view());
            prop_assert_eq!(&finite_entry_pairs(view(&forbidden, &fe)), &full);
            let per = finite_entry_pairs(per_component(&forbidden, &fe));
            prop_assert_eq!(per.len(), full.len());
            prop_assert!((total(&forbidden, &per) - total(&forbidden, &full)).abs() < 1e-9);
        }
    }

    #[test]
    fn shortcut_applies_only_to_matchings() {
        let disjoint = ndarray::array![[-0.5, 0.0], [0.0, -0.2]];
        let e = sparse_of(&disjoint, |c| c != 0.0);
        assert_eq!(
            forced_pairs(view(&disjoint, &e)),
            Some(vec![(0, 0), (1, 1)])
        );
        let crowded = ndarray::array![[-0.5, -0.4], [0.0, -0.2]];
        let e = sparse_of(&crowded, |c| c != 0.0);
        assert_eq!(forced_pairs(view(&crowded, &e)), None);
        assert_eq!(
            negative_entry_pairs(view(&crowded, &e)),
            vec![(0, 0), (1, 1)]
        );
        assert_eq!(
            unique_optimum_pairs(view(&crowded, &e), &mut Scratch::default()),
            Outcome::Solved(vec![(0, 0), (1, 1)])
        );
    }

    #[test]
    fn ties_and_positive_entries_fall_back() {
        // Two optimal matchings of equal weight: the solver's tie rule decides.
        let tied = ndarray::array![[-0.5, -0.5], [-0.5, -0.5]];
        let e = sparse_of(&tied, |c| c != 0.0);
        assert!(matches!(
            unique_optimum_pairs(view(&tied, &e), &mut Scratch::default()),
            Outcome::Ambiguous { .. }
        ));
        assert_eq!(negative_entry_pairs(view(&tied, &e)), vec![(0, 0), (1, 1)]);
        // Per component: SciPy's choice on the component's sub-matrix (here the whole one).
        assert_eq!(
            negative_entry_pairs(per_component(&tied, &e)),
            vec![(0, 0), (1, 1)]
        );
        let positive = ndarray::array![[-0.5, 0.1], [-0.5, -0.2]];
        let e = sparse_of(&positive, |c| c != 0.0);
        assert!(matches!(
            unique_optimum_pairs(view(&positive, &e), &mut Scratch::default()),
            Outcome::Ambiguous { .. }
        ));
        assert_eq!(
            negative_entry_pairs(view(&positive, &e)),
            full_negative_pairs(&positive)
        );
        // Two components, one forced and one with a choice.
        let two = ndarray::array![
            [-0.9, 0.0, 0.0, 0.0],
            [0.0, -0.3, -0.6, 0.0],
            [0.0, -0.5, 0.0, 0.0],
        ];
        let e = sparse_of(&two, |c| c != 0.0);
        assert_eq!(
            unique_optimum_pairs(view(&two, &e), &mut Scratch::default()),
            Outcome::Solved(vec![(0, 0), (1, 2), (2, 1)])
        );
        assert_eq!(
            negative_entry_pairs(view(&two, &e)),
            full_negative_pairs(&two)
        );
        // A tied component next to a forced one: only the tied one is solved alone.
        let mixed = ndarray::array![[-0.9, 0.0, 0.0], [0.0, -0.5, -0.5], [0.0, -0.5, -0.5],];
        let e = sparse_of(&mixed, |c| c != 0.0);
        match unique_optimum_pairs(view(&mixed, &e), &mut Scratch::default()) {
            Outcome::Ambiguous { solved, open } => {
                assert_eq!(solved, vec![(0, 0)]);
                assert_eq!(open, vec![vec![1, 2]]);
            }
            other => panic!("expected an open component, got {other:?}"),
        }
        assert_eq!(
            negative_entry_pairs(per_component(&mixed, &e)),
            vec![(0, 0), (1, 1), (2, 2)]
        );
    }
}
