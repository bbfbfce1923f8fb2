//! Runtime dispatch of autovectorised loops to the widest instruction set the CPU has.
//!
//! The crates' hot loops are plain Rust written so that the compiler vectorises them. Built
//! for baseline x86-64 that means SSE2 (4 `f32` lanes); [`dispatch`] compiles a [`Kernel`]
//! again with AVX-512 (pulp's `x86-v4`: 16 lanes) and with AVX2 (8 lanes) enabled and picks
//! the widest copy the CPU runs (through [`pulp`], which keeps the dispatch safe: no `unsafe`
//! in rocktrack, no `target-cpu` flag, and the binaries still run on any x86-64 or AArch64
//! machine). [`set_simd_cap`] (or the `ROCKTRACK_SIMD` environment variable) caps the width,
//! for comparisons and for CPUs that slow their clock down for 512-bit code.
//!
//! **Outputs do not depend on the path taken.** Vectorising never reorders floating-point
//! operations (Rust forbids the compiler to reassociate or to fuse a multiply and an add), so
//! each lane performs the same IEEE-754 operations on the same values in the same order as
//! the scalar code: the results are identical bit for bit on every machine. Reductions that
//! must be vectorised are written with explicit lanes and a fixed combining order.

use std::sync::atomic::{AtomicU8, Ordering};

/// The instruction sets [`dispatch`] can use, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdLevel {
    /// The baseline of the build target (SSE2 on x86-64, NEON on AArch64).
    Baseline,
    /// AVX2 and FMA (pulp's `x86::V3`).
    Avx2,
    /// AVX-512 F/BW/CD/DQ/VL (pulp's `x86::V4`).
    Avx512,
}

impl SimdLevel {
    /// Parses `baseline`, `avx2` or `avx512` (the values of `ROCKTRACK_SIMD`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name.trim().to_ascii_lowercase().as_str() {
            "baseline" | "portable" | "scalar" => Some(Self::Baseline),
            "avx2" | "v3" => Some(Self::Avx2),
            "avx512" | "v4" => Some(Self::Avx512),
            _ => None,
        }
    }
}

/// The cap as `SimdLevel as u8`; `UNSET` until first read.
static CAP: AtomicU8 = AtomicU8::new(UNSET);
const UNSET: u8 = u8::MAX;

/// Caps the instruction set of [`dispatch`] and [`dispatch_avx2`] (the CPU's widest set is
/// used up to `level`). Results are the same at every level; only speed changes.
pub fn set_simd_cap(level: SimdLevel) {
    CAP.store(level as u8, Ordering::Relaxed);
}

/// The current cap: the last [`set_simd_cap`], else `ROCKTRACK_SIMD` when it names a level,
/// else [`SimdLevel::Avx512`] (no cap).
pub fn simd_cap() -> SimdLevel {
    match CAP.load(Ordering::Relaxed) {
        0 => SimdLevel::Baseline,
        1 => SimdLevel::Avx2,
        2 => SimdLevel::Avx512,
        _ => {
            let level = std::env::var("ROCKTRACK_SIMD")
                .ok()
                .and_then(|v| SimdLevel::from_name(&v))
                .unwrap_or(SimdLevel::Avx512);
            // A concurrent `set_simd_cap` wins over the environment.
            let _ = CAP.compare_exchange(UNSET, level as u8, Ordering::Relaxed, Ordering::Relaxed);
            simd_cap()
        }
    }
}

/// The widest level `dispatch` takes on this CPU under the current cap.
pub fn simd_level() -> SimdLevel {
    let cap = simd_cap();
    #[cfg(target_arch = "x86_64")]
    {
        if cap >= SimdLevel::Avx512 && pulp::x86::V4::try_new().is_some() {
            return SimdLevel::Avx512;
        }
        if cap >= SimdLevel::Avx2 && pulp::x86::V3::try_new().is_some() {
            return SimdLevel::Avx2;
        }
        SimdLevel::Baseline
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = cap;
        SimdLevel::Baseline
    }
}

/// A loop to run through [`dispatch`]: its inputs as fields, the loop in [`Kernel::run`].
///
/// Mark `run` and every loop function it calls `#[inline(always)]`: only code inlined into
/// `run` is compiled for AVX2 (an out-of-line call runs its baseline copy, which is correct,
/// only slower). A struct rather than a closure, because a closure's body is a function of
/// its own that the compiler may decline to inline into the AVX2 entry point.
pub trait Kernel {
    /// What the loop returns.
    type Output;
    /// The loop.
    fn run(self) -> Self::Output;
}

/// Runs `kernel`, compiled for AVX-512 or AVX2 when the CPU supports them (up to
/// [`simd_cap`]) and for the baseline otherwise.
///
/// ```
/// use rocktrack_core::simd::{Kernel, dispatch};
///
/// struct Halve<'a>(&'a mut [f32]);
///
/// impl Kernel for Halve<'_> {
///     type Output = ();
///     #[inline(always)]
///     fn run(self) {
///         for x in self.0.iter_mut() {
///             *x = *x * 0.5 + 1.0;
///         }
///     }
/// }
///
/// let mut v: Vec<f32> = (0..1000).map(|i| i as f32).collect();
/// dispatch(Halve(&mut v));
/// assert_eq!(v[10], 6.0);
/// ```
#[inline(always)]
pub fn dispatch<K: Kernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        let cap = simd_cap();
        if cap >= SimdLevel::Avx512
            && let Some(simd) = pulp::x86::V4::try_new()
        {
            return pulp::Simd::vectorize(simd, Adapter(kernel));
        }
        if cap >= SimdLevel::Avx2
            && let Some(simd) = pulp::x86::V3::try_new()
        {
            return pulp::Simd::vectorize(simd, Adapter(kernel));
        }
        kernel.run()
    }
    #[cfg(not(target_arch = "x86_64"))]
    pulp::Arch::new().dispatch(Adapter(kernel))
}

/// Runs `kernel` compiled for the baseline instruction set only: the reference [`dispatch`]
/// is tested against.
#[inline(always)]
pub fn dispatch_baseline<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}

/// A [`Kernel`] as a [`pulp::WithSimd`] operation; `with_simd` is inlined into pulp's
/// feature-enabled entry points, and `run` into it.
struct Adapter<K>(K);

impl<K: Kernel> pulp::WithSimd for Adapter<K> {
    type Output = K::Output;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> K::Output {
        self.0.run()
    }
}

/// The [`pulp`] crate, for the vector types and operations of [`Avx2Kernel`]s.
pub use pulp;

/// A loop written with explicit AVX2 operations (through [`pulp::x86::V3`], whose methods are
/// safe), for the few loops the compiler does not vectorise on its own (per-lane reductions
/// with selects, say), plus the portable code it must agree with bit for bit.
///
/// Keep the lane structure of the portable code: a sum kept in eight lanes there is kept in
/// the eight lanes of one `f32x8` here, so both produce the same bits.
pub trait Avx2Kernel {
    /// What the loop returns.
    type Output;
    /// The loop with AVX2 operations; mark it `#[inline(always)]`.
    #[cfg(target_arch = "x86_64")]
    fn avx2(self, simd: pulp::x86::V3) -> Self::Output;
    /// The loop in plain Rust, for CPUs without AVX2 (and the reference in tests).
    fn portable(self) -> Self::Output;
}

/// Runs `kernel`'s AVX2 loop when the CPU has AVX2 and FMA, its portable loop otherwise.
#[inline(always)]
pub fn dispatch_avx2<K: Avx2Kernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    if simd_cap() >= SimdLevel::Avx2
        && let Some(simd) = pulp::x86::V3::try_new()
    {
        return simd.vectorize(Avx2Call { kernel, simd });
    }
    kernel.portable()
}

/// Runs `kernel`'s portable loop (the reference [`dispatch_avx2`] is tested against).
#[inline(always)]
pub fn dispatch_portable<K: Avx2Kernel>(kernel: K) -> K::Output {
    kernel.portable()
}

/// An [`Avx2Kernel`] as the function [`pulp::x86::V3::vectorize`] compiles with AVX2.
#[cfg(target_arch = "x86_64")]
struct Avx2Call<K> {
    kernel: K,
    simd: pulp::x86::V3,
}

#[cfg(target_arch = "x86_64")]
impl<K: Avx2Kernel> pulp::NullaryFnOnce for Avx2Call<K> {
    type Output = K::Output;

    #[inline(always)]
    fn call(self) -> K::Output {
        self.kernel.avx2(self.simd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A loop with the operations the hot paths use (division, min/max, abs, select).
    #[inline(always)]
    fn kernel(src: &[f32], dst: &mut [f32]) {
        for (d, &s) in dst.iter_mut().zip(src) {
            let inv = 3.0 / (s + 1.0);
            let a = (s * inv - 0.5 * s).max(0.0);
            let b = (s - 100.0).abs() * 0.25;
            *d = if s > 50.0 { a - b } else { a + b };
        }
    }

    /// [`kernel`] as a dispatchable loop.
    struct Run<'a>(&'a [f32], &'a mut [f32]);

    impl Kernel for Run<'_> {
        type Output = ();
        #[inline(always)]
        fn run(self) {
            kernel(self.0, self.1);
        }
    }

    #[test]
    fn dispatched_and_baseline_agree_bit_for_bit() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let src: Vec<f32> = (0..4099)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state % 100_000) as f32 / 37.0 - 200.0
            })
            .chain([
                0.0,
                -0.0,
                -1.0,
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                1e-40,
            ])
            .collect();
        let mut fast = vec![0.0f32; src.len()];
        let mut plain = vec![0.0f32; src.len()];
        dispatch(Run(&src, &mut fast));
        dispatch_baseline(Run(&src, &mut plain));
        for (a, b) in fast.iter().zip(&plain) {
            assert_eq!(a.to_bits(), b.to_bits(), "{a} vs {b}");
        }
    }

    #[test]
    fn every_level_agrees_bit_for_bit() {
        let src: Vec<f32> = (0..4133)
            .map(|i| (i as f32 * 0.731).sin() * 300.0)
            .chain([0.0, -0.0, f32::NAN, f32::INFINITY, -1e-40])
            .collect();
        let mut plain = vec![0.0f32; src.len()];
        dispatch_baseline(Run(&src, &mut plain));
        for level in [SimdLevel::Baseline, SimdLevel::Avx2, SimdLevel::Avx512] {
            set_simd_cap(level);
            assert!(simd_level() <= level);
            let mut fast = vec![0.0f32; src.len()];
            dispatch(Run(&src, &mut fast));
            for (a, b) in fast.iter().zip(&plain) {
                assert_eq!(a.to_bits(), b.to_bits(), "{level:?}: {a} vs {b}");
            }
        }
        set_simd_cap(SimdLevel::Avx512);
    }

    #[test]
    fn level_names_parse() {
        assert_eq!(SimdLevel::from_name(" AVX512 "), Some(SimdLevel::Avx512));
        assert_eq!(SimdLevel::from_name("avx2"), Some(SimdLevel::Avx2));
        assert_eq!(SimdLevel::from_name("baseline"), Some(SimdLevel::Baseline));
        assert_eq!(SimdLevel::from_name("sse9"), None);
        assert!(SimdLevel::Baseline < SimdLevel::Avx2 && SimdLevel::Avx2 < SimdLevel::Avx512);
    }

    /// Sums in eight lanes (`i mod 8`), the tail in lane 0, through both paths.
    struct LaneSums<'a>(&'a [f32]);

    impl Avx2Kernel for LaneSums<'_> {
        type Output = [f32; 8];

        #[cfg(target_arch = "x86_64")]
        #[inline(always)]
        fn avx2(self, simd: pulp::x86::V3) -> [f32; 8] {
            let (chunks, tail) = self.0.as_chunks::<8>();
            let mut acc = simd.splat_f32x8(0.0);
            for c in chunks {
                acc = simd.add_f32x8(acc, pulp::cast(*c));
            }
            let mut out: [f32; 8] = pulp::cast(acc);
            for &v in tail {
                out[0] += v;
            }
            out
        }

        fn portable(self) -> [f32; 8] {
            let (chunks, tail) = self.0.as_chunks::<8>();
            let mut out = [0.0f32; 8];
            for c in chunks {
                for k in 0..8 {
                    out[k] += c[k];
                }
            }
            for &v in tail {
                out[0] += v;
            }
            out
        }
    }

    #[test]
    fn avx2_and_portable_kernels_agree_bit_for_bit() {
        let src: Vec<f32> = (0..1003).map(|i| (i as f32 * 0.37).sin() * 1e3).collect();
        let fast = dispatch_avx2(LaneSums(&src));
        let plain = dispatch_portable(LaneSums(&src));
        assert_eq!(fast.map(f32::to_bits), plain.map(f32::to_bits));
        // A wrong lane structure would differ: the lanes are not all equal.
        assert_ne!(plain[0].to_bits(), plain[1].to_bits());
    }
}
