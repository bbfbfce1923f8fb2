//! rocktrack-kernels: the one home of rocktrack's SIMD. [`simd`] runs a hot loop compiled for
//! AVX2 when the CPU has it (safe runtime dispatch through `pulp`; [`simd::set_simd_cap`] or
//! `ROCKTRACK_SIMD=baseline|avx2` caps it), and the modules beside it hold the few loops
//! written with explicit AVX2 operations, each next to the portable loop it must agree with
//! bit for bit, and a test that compares the two at every level the host has (a level the CPU
//! lacks is reported by [`simd::report_levels_not_run`], never silently compared with itself).
//!
//! It deliberately knows no image type: kernels take slices, so that the algorithm crates
//! (`rocktrack-pyramid`, `rocktrack-segment`, `rocktrack-saliency`) keep their primitives and
//! call in here only for the inner loops. `rocktrack-core` does not depend on it, so a user of
//! contours or Hu moments compiles no SIMD crate.
//!
//! # Example
//!
//! ```
//! use rocktrack_kernels::simd::{Kernel, SimdLevel, dispatch, set_simd_cap};
//!
//! struct Scale<'a>(&'a mut [f32], f32);
//!
//! impl Kernel for Scale<'_> {
//!     type Output = ();
//!     #[inline(always)]
//!     fn run(self) {
//!         for v in self.0.iter_mut() {
//!             *v *= self.1;
//!         }
//!     }
//! }
//!
//! let mut fast: Vec<f32> = (0..100).map(|i| i as f32 / 3.0).collect();
//! let mut plain = fast.clone();
//! dispatch(Scale(&mut fast, 0.7));
//! set_simd_cap(SimdLevel::Baseline);
//! dispatch(Scale(&mut plain, 0.7));
//! set_simd_cap(SimdLevel::Avx2);
//! assert_eq!(fast, plain); // same bits on every level
//! ```

pub mod arith;
pub mod interleaved;
pub mod maxima;
pub mod simd;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
