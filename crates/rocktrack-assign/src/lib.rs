//! Deterministic linear sum assignment for rocktrack: the shortest-augmenting-path solver of
//! `scipy.optimize.linear_sum_assignment` (Crouse 2016, as implemented in SciPy's
//! `rectangular_lsap.cpp`), reproduced operation for operation so that **ties resolve exactly
//! as SciPy resolves them** — and therefore as py-motmetrics and TrackEval, which both call
//! SciPy — plus a greedy matcher.
//!
//! The crate deliberately knows nothing about boxes, IoU or thresholds: callers build the cost
//! matrix (for a maximisation, negate it, as the Python tools do) and interpret the pairs.
//!
//! * [`linear_sum_assignment`] never fails: a non-finite entry is a *forbidden* pair, handled
//!   the way py-motmetrics' `lsa_solve_scipy` handles it (see the function docs).
//! * [`try_linear_sum_assignment`] has SciPy's exact contract: `NaN`/`-inf` are errors,
//!   `+inf` is forbidden and an infeasible matrix is an error.
//! * [`greedy_assignment`] picks pairs in increasing cost order.
//!
//! Reference: D. F. Crouse, "On implementing 2D rectangular assignment algorithms",
//! IEEE Trans. Aerospace and Electronic Systems 52(4):1679–1696, 2016. Spec §3.1 (mapping).
//!
//! # Example
//!
//! ```
//! use ndarray::array;
//! use rocktrack_assign::{greedy_assignment, linear_sum_assignment};
//!
//! let cost = array![[4.0, 1.0, 3.0], [2.0, 0.0, 5.0], [3.0, 2.0, 2.0]];
//! assert_eq!(linear_sum_assignment(cost.view()), vec![(0, 1), (1, 0), (2, 2)]);
//! // Rectangular: one pair per row of the shorter side.
//! let wide = array![[1.0, 0.0, 5.0]];
//! assert_eq!(linear_sum_assignment(wide.view()), vec![(0, 1)]);
//! // Greedy takes the cheapest pair first.
//! assert_eq!(greedy_assignment(cost.view(), 2.5), vec![(1, 1), (2, 2)]);
//! ```

mod error;
mod greedy;
mod lsap;

pub use error::AssignError;
pub use greedy::greedy_assignment;
pub use lsap::{linear_sum_assignment, try_linear_sum_assignment};

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
