//! Shortest augmenting path linear sum assignment (Crouse 2016), step for step as SciPy's
//! `rectangular_lsap.cpp` (SciPy ≥ 1.6, the version behind py-motmetrics and TrackEval).
//!
//! # Tie rule
//!
//! Ties are resolved exactly as SciPy resolves them because every floating-point operation and
//! every comparison is done in the same order:
//!
//! 1. a tall matrix (`n_rows > n_cols`) is transposed first, so the shorter side is augmented;
//! 2. rows of the (possibly transposed) matrix are augmented in increasing index order, each by
//!    one Dijkstra-like search over reduced costs `min_val + c[i][j] − u[i] − v[j]`;
//! 3. within a search the unvisited columns are scanned in the order of a work list that starts
//!    as `n_cols − 1, …, 1, 0` and from which a visited column is removed by moving the last
//!    entry into its slot; the column with the strictly smallest tentative distance wins, and on
//!    an exact tie a later-scanned column wins only if it is unassigned (a sink);
//! 4. a column's predecessor row is replaced only on a strict improvement.
//!
//! A consequence (SciPy issue #11602): a constant matrix yields the identity assignment.

use std::borrow::Cow;
use std::cell::RefCell;

use ndarray::ArrayView2;

use crate::AssignError;

/// Minimum-total-cost one-to-one assignment, with non-finite entries treated as forbidden.
///
/// Returns `min(n_rows, n_cols)` pairs `(row, col)` sorted by row when the finite entries admit
/// a complete assignment; otherwise fewer pairs (never a forbidden one).
///
/// * All entries finite: the result is exactly SciPy's `linear_sum_assignment(cost)`
///   (same pairs, same tie-breaking; see the module docs).
/// * Some entries `NaN`/`±inf`: they are *forbidden*. Following py-motmetrics'
///   `lsa_solve_scipy` bit for bit, each forbidden entry is replaced by the prohibitive cost
///   `l = 2·r·c + 1` with `r = min(n_rows, n_cols)` and `c = max|finite entry| + 1`, the
///   finite matrix is solved, and pairs that landed on a forbidden entry are dropped. Hence the
///   result has the largest possible number of allowed pairs and, among those, the minimum
///   total cost.
/// * No finite entry at all, or an empty side: no pairs.
///
/// Use [`try_linear_sum_assignment`] for SciPy's strict contract instead.
pub fn linear_sum_assignment(cost: ArrayView2<'_, f64>) -> Vec<(usize, usize)> {
    let (n_rows, n_cols) = cost.dim();
    if n_rows == 0 || n_cols == 0 {
        return Vec::new();
    }
    // Row-major entries, borrowed when the view is already contiguous.
    let flat: Cow<'_, [f64]> = match cost.as_slice() {
        Some(s) => Cow::Borrowed(s),
        None => Cow::Owned(cost.iter().copied().collect()),
    };
    if flat.iter().all(|c| c.is_finite()) {
        // Invariant: a finite matrix always has a complete assignment.
        return solve(n_rows, n_cols, &flat).unwrap_or_default();
    }
    let mut n_valid = 0usize;
    let mut max_abs = 0.0f64;
    for &c in flat.iter() {
        if c.is_finite() {
            n_valid += 1;
            max_abs = max_abs.max(c.abs());
        }
    }
    if n_valid == 0 {
        return Vec::new();
    }
    let r = n_rows.min(n_cols);
    let c = max_abs + 1.0;
    let prohibitive = (2 * r) as f64 * c + 1.0;
    let substituted: Vec<f64> = flat
        .iter()
        .map(|&x| if x.is_finite() { x } else { prohibitive })
        .collect();
    // Invariant: the substituted matrix is finite, so `solve` always succeeds.
    let pairs = solve(n_rows, n_cols, &substituted).unwrap_or_default();
    pairs
        .into_iter()
        .filter(|&(i, j)| flat[i * n_cols + j].is_finite())
        .collect()
}

/// Minimum-total-cost one-to-one assignment with SciPy's exact contract.
///
/// `+inf` entries are forbidden pairs; the result has `min(n_rows, n_cols)` pairs `(row, col)`
/// sorted by row, identical to `scipy.optimize.linear_sum_assignment(cost)`.
///
/// # Errors
/// * [`AssignError::InvalidEntry`] if an entry is `NaN` or `-inf`;
/// * [`AssignError::Infeasible`] if no complete assignment avoids the `+inf` entries.
pub fn try_linear_sum_assignment(
    cost: ArrayView2<'_, f64>,
) -> Result<Vec<(usize, usize)>, AssignError> {
    let (n_rows, n_cols) = cost.dim();
    if let Some(((row, col), &value)) = cost
        .indexed_iter()
        .find(|&(_, &c)| c.is_nan() || c == f64::NEG_INFINITY)
    {
        return Err(AssignError::InvalidEntry { row, col, value });
    }
    if n_rows == 0 || n_cols == 0 {
        return Ok(Vec::new());
    }
    let flat: Vec<f64> = cost.iter().copied().collect();
    solve(n_rows, n_cols, &flat).ok_or(AssignError::Infeasible { n_rows, n_cols })
}

/// Marker for "no row / no column".
const NONE: usize = usize::MAX;

/// SciPy's `solve`: `cost` is row-major `n_rows × n_cols`, free of `NaN` and `-inf`.
/// Returns `None` when infeasible.
fn solve(n_rows: usize, n_cols: usize, cost: &[f64]) -> Option<Vec<(usize, usize)>> {
    let transpose = n_cols < n_rows;
    let transposed;
    let (nr, nc, c) = if transpose {
        let mut t = vec![0.0; n_rows * n_cols];
        for i in 0..n_rows {
            for j in 0..n_cols {
                t[j * n_rows + i] = cost[i * n_cols + j];
            }
        }
        transposed = t;
        (n_cols, n_rows, transposed.as_slice())
    } else {
        (n_rows, n_cols, cost)
    };

    // Small solves are dominated by allocation: reuse this thread's work vectors. Every
    // vector is reset before use, so results never depend on earlier calls.
    let mut s = Solver::new(c, nr, nc, BUFFERS.with(RefCell::take));
    for cur_row in 0..nr {
        let (sink, min_val) = s.augmenting_path(cur_row)?;
        // Update the dual variables.
        s.u[cur_row] += min_val;
        for i in 0..nr {
            if s.sr[i] && i != cur_row {
                s.u[i] += min_val - s.shortest[s.col4row[i]];
            }
        }
        for j in 0..nc {
            if s.sc[j] {
                s.v[j] -= min_val - s.shortest[j];
            }
        }
        // Augment the previous solution along the path.
        let mut j = sink;
        loop {
            let i = s.path[j];
            s.row4col[j] = i;
            std::mem::swap(&mut s.col4row[i], &mut j);
            if i == cur_row {
                break;
            }
        }
    }

    let mut pairs: Vec<(usize, usize)> = if transpose {
        // Rows of the transposed problem are columns of the original.
        (0..nr).map(|t_row| (s.col4row[t_row], t_row)).collect()
    } else {
        (0..nr).map(|i| (i, s.col4row[i])).collect()
    };
    pairs.sort_unstable();
    BUFFERS.with(|b| b.replace(s.into_buffers()));
    Some(pairs)
}

/// Reusable allocations of [`Solver`].
#[derive(Default)]
struct Buffers {
    u: Vec<f64>,
    v: Vec<f64>,
    shortest: Vec<f64>,
    path: Vec<usize>,
    col4row: Vec<usize>,
    row4col: Vec<usize>,
    sr: Vec<bool>,
    sc: Vec<bool>,
    remaining: Vec<usize>,
}

thread_local! {
    static BUFFERS: RefCell<Buffers> = RefCell::new(Buffers::default());
}

/// State of the successive shortest path solver (names follow Crouse's pseudocode).
struct Solver<'a> {
    cost: &'a [f64],
    nc: usize,
    u: Vec<f64>,
    v: Vec<f64>,
    shortest: Vec<f64>,
    path: Vec<usize>,
    col4row: Vec<usize>,
    row4col: Vec<usize>,
    sr: Vec<bool>,
    sc: Vec<bool>,
    remaining: Vec<usize>,
}

impl<'a> Solver<'a> {
    /// A solver for an `nr × nc` problem whose work vectors reuse `b`'s allocations.
    fn new(cost: &'a [f64], nr: usize, nc: usize, b: Buffers) -> Self {
        fn reset<T: Clone>(mut v: Vec<T>, n: usize, value: T) -> Vec<T> {
            v.clear();
            v.resize(n, value);
            v
        }
        Self {
            cost,
            nc,
            u: reset(b.u, nr, 0.0),
            v: reset(b.v, nc, 0.0),
            shortest: reset(b.shortest, nc, f64::INFINITY),
            path: reset(b.path, nc, NONE),
            col4row: reset(b.col4row, nr, NONE),
            row4col: reset(b.row4col, nc, NONE),
            sr: reset(b.sr, nr, false),
            sc: reset(b.sc, nc, false),
            remaining: reset(b.remaining, nc, 0),
        }
    }

    /// Hands the work vectors back for the next solve on this thread.
    fn into_buffers(self) -> Buffers {
        Buffers {
            u: self.u,
            v: self.v,
            shortest: self.shortest,
            path: self.path,
            col4row: self.col4row,
            row4col: self.row4col,
            sr: self.sr,
            sc: self.sc,
            remaining: self.remaining,
        }
    }

    /// One shortest augmenting path search from row `start`; `(sink column, min_val)`, or
    /// `None` if every remaining column is at infinite distance.
    fn augmenting_path(&mut self, start: usize) -> Option<(usize, f64)> {
        let nc = self.nc;
        let mut min_val = 0.0f64;
        let mut num_remaining = nc;
        for (it, slot) in self.remaining.iter_mut().enumerate() {
            *slot = nc - it - 1;
        }
        self.sr.fill(false);
        self.sc.fill(false);
        self.shortest.fill(f64::INFINITY);

        let mut i = start;
        loop {
            let mut index = NONE;
            let mut lowest = f64::INFINITY;
            self.sr[i] = true;
            let row = &self.cost[i * nc..(i + 1) * nc];
            let u_i = self.u[i];
            for it in 0..num_remaining {
                let j = self.remaining[it];
                let r = min_val + row[j] - u_i - self.v[j];
                if r < self.shortest[j] {
                    self.path[j] = i;
                    self.shortest[j] = r;
                }
                if self.shortest[j] < lowest
                    || (self.shortest[j] == lowest && self.row4col[j] == NONE)
                {
                    lowest = self.shortest[j];
                    index = it;
                }
            }
            min_val = lowest;
            if min_val == f64::INFINITY {
                return None;
            }
            let j = self.remaining[index];
            self.sc[j] = true;
            num_remaining -= 1;
            self.remaining[index] = self.remaining[num_remaining];
            if self.row4col[j] == NONE {
                return Some((j, min_val));
            }
            i = self.row4col[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::array;

    #[test]
    fn constant_matrix_gives_identity() {
        let cost = ndarray::Array2::<f64>::zeros((4, 4));
        assert_eq!(
            linear_sum_assignment(cost.view()),
            vec![(0, 0), (1, 1), (2, 2), (3, 3)]
        );
    }

    #[test]
    fn scipy_doc_example() {
        // scipy.optimize.linear_sum_assignment docstring: rows [0,1,2] -> cols [1,0,2], cost 5.
        let cost = array![[4.0, 1.0, 3.0], [2.0, 0.0, 5.0], [3.0, 2.0, 2.0]];
        assert_eq!(
            linear_sum_assignment(cost.view()),
            vec![(0, 1), (1, 0), (2, 2)]
        );
    }

    #[test]
    fn strict_contract_errors() {
        let nan = array![[1.0, f64::NAN]];
        assert!(matches!(
            try_linear_sum_assignment(nan.view()),
            Err(AssignError::InvalidEntry { row: 0, col: 1, value }) if value.is_nan()
        ));
        let neg = array![[f64::NEG_INFINITY], [0.0]];
        assert!(matches!(
            try_linear_sum_assignment(neg.view()),
            Err(AssignError::InvalidEntry { row: 0, col: 0, .. })
        ));
        let infeasible = array![[f64::INFINITY, f64::INFINITY], [1.0, 2.0]];
        assert_eq!(
            try_linear_sum_assignment(infeasible.view()),
            Err(AssignError::Infeasible {
                n_rows: 2,
                n_cols: 2
            })
        );
        let feasible = array![[f64::INFINITY, 1.0], [1.0, 2.0]];
        assert_eq!(
            try_linear_sum_assignment(feasible.view()),
            Ok(vec![(0, 1), (1, 0)])
        );
    }

    #[test]
    fn forbidden_entries_are_dropped() {
        let cost = array![[f64::INFINITY, f64::INFINITY], [1.0, f64::NAN]];
        assert_eq!(linear_sum_assignment(cost.view()), vec![(1, 0)]);
        let none = array![[f64::NAN, f64::INFINITY]];
        assert!(linear_sum_assignment(none.view()).is_empty());
    }
}
