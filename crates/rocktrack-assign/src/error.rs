use thiserror::Error;

/// Why [`crate::try_linear_sum_assignment`] rejected a cost matrix.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AssignError {
    /// An entry is `NaN` or `-inf` (SciPy: "matrix contains invalid numeric entries").
    #[error("cost matrix contains an invalid entry {value} at row {row}, column {col}")]
    InvalidEntry {
        /// Row of the first offending entry (row-major scan).
        row: usize,
        /// Column of the first offending entry.
        col: usize,
        /// The entry.
        value: f64,
    },
    /// No assignment of `min(n_rows, n_cols)` pairs avoids the `+inf` entries
    /// (SciPy: "cost matrix is infeasible").
    #[error("cost matrix of shape {n_rows}x{n_cols} is infeasible")]
    Infeasible {
        /// Number of rows.
        n_rows: usize,
        /// Number of columns.
        n_cols: usize,
    },
}
