//! Runtime dispatch of hot loops to AVX2 when the CPU has it.
//!
//! The crates' hot loops are plain Rust written so that the compiler vectorises them. Built
//! for baseline x86-64 that means SSE2 (4 `f32` lanes); [`dispatch`] compiles a [`Kernel`]
//! again with AVX2 and FMA enabled (pulp's `x86-v3`: 8 lanes) and runs that copy when the
//! CPU has them (through [`pulp`], which keeps the dispatch safe: no `unsafe` in rocktrack, no
//! `target-cpu` flag, and the binaries still run on any x86-64 or AArch64 machine).
//! [`set_simd_cap`] (or the `ROCKTRACK_SIMD` environment variable) caps the level, for
//! comparisons.
//!
//! There is no AVX-512 level: the AVX-512 kernels were removed (issue 18: an AVX-512 kernel
//! stays only where it saves at least 10 % of a whole frame on an AVX-512 host and is tested
//! there, and none was measured so). Each monomorphised copy of a kernel costs compile time,
//! so a dispatched loop has two: baseline and AVX2.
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
}

impl SimdLevel {
    /// Every level, narrowest first.
    pub const ALL: [SimdLevel; 2] = [SimdLevel::Baseline, SimdLevel::Avx2];

    /// Parses `baseline` or `avx2` (the values of `ROCKTRACK_SIMD`).
    pub fn from_name(name: &str) -> Option<Self> {
        match name.trim().to_ascii_lowercase().as_str() {
            "baseline" | "portable" | "scalar" => Some(Self::Baseline),
            "avx2" | "v3" => Some(Self::Avx2),
            _ => None,
        }
    }

    /// The lowercase name [`SimdLevel::from_name`] parses.
    pub fn name(self) -> &'static str {
        match self {
            Self::Baseline => "baseline",
            Self::Avx2 => "avx2",
        }
    }

    /// Whether this CPU can run the level (whatever the cap).
    pub fn is_available(self) -> bool {
        match self {
            Self::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Self::Avx2 => pulp::x86::V3::try_new().is_some(),
            #[cfg(not(target_arch = "x86_64"))]
            Self::Avx2 => false,
        }
    }
}

/// The levels of [`SimdLevel::ALL`] this CPU cannot run: a test that compares the paths at
/// every level runs the others and reports these with [`report_levels_not_run`].
pub fn levels_not_run() -> Vec<SimdLevel> {
    SimdLevel::ALL
        .into_iter()
        .filter(|l| !l.is_available())
        .collect()
}

/// Prints (to stderr, shown by `cargo test -- --nocapture` and by `cargo xtask ci`'s SIMD
/// report) which levels `test` could not run on this CPU, and returns them.
pub fn report_levels_not_run(test: &str) -> Vec<SimdLevel> {
    let missing = levels_not_run();
    for l in &missing {
        eprintln!(
            "simd: {test}: level {} not run (this CPU lacks it)",
            l.name()
        );
    }
    missing
}

/// The cap as `SimdLevel as u8`; `UNSET` until first read.
static CAP: AtomicU8 = AtomicU8::new(UNSET);
const UNSET: u8 = u8::MAX;

/// Caps the instruction set of [`dispatch`], [`dispatch_avx2`] and [`dispatch_add`] (the
/// CPU's widest set is used up to `level`). Results are the same at every level; only speed
/// changes.
pub fn set_simd_cap(level: SimdLevel) {
    CAP.store(level as u8, Ordering::Relaxed);
}

/// The current cap: the last [`set_simd_cap`], else `ROCKTRACK_SIMD` when it names a level,
/// else [`SimdLevel::Avx2`] (no cap).
pub fn simd_cap() -> SimdLevel {
    match CAP.load(Ordering::Relaxed) {
        0 => SimdLevel::Baseline,
        1 => SimdLevel::Avx2,
        _ => {
            let level = std::env::var("ROCKTRACK_SIMD")
                .ok()
                .and_then(|v| SimdLevel::from_name(&v))
                .unwrap_or(SimdLevel::Avx2);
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

/// Runs `kernel`, compiled for AVX2 when the CPU supports it (up to [`simd_cap`]) and for the
/// baseline otherwise.
///
/// ```
/// use rocktrack_kernels::simd::{Kernel, dispatch};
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
        if simd_cap() >= SimdLevel::Avx2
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

/// How a loop adds two samples, for [`dispatch_add`]. In passes whose sums outnumber their
/// products, and on CPUs whose adds run on fewer ports than their multiplies and FMAs (AMD
/// Zen 4: two ports each), the adds bound the pass. [`FmaAdd`] computes some of them as
/// `x · 1 + y` on the multiply ports instead: the same IEEE result, since `x · 1` is exact and
/// an FMA rounds once. Loops use it only for sums whose order and operands stay the same, so
/// every output keeps its bits.
pub trait Adder: Copy + Send + Sync {
    /// `a + b`.
    fn add(self, a: f32, b: f32) -> f32;
}

/// `a + b` as written.
#[derive(Debug, Clone, Copy)]
pub struct PlainAdd;

impl Adder for PlainAdd {
    #[inline(always)]
    fn add(self, a: f32, b: f32) -> f32 {
        a + b
    }
}

/// `a + b` as the fused multiply-add `a · one + b` with `one == 1.0` (the same value, see
/// [`Adder`]). Only for code compiled with FMA (run through [`dispatch_add`]): elsewhere
/// `mul_add` is a library call.
#[derive(Debug, Clone, Copy)]
pub struct FmaAdd {
    /// 1.0, hidden from the optimiser, which would otherwise turn `a · 1 + b` back into an add.
    one: f32,
}

impl FmaAdd {
    /// The adder (its `1.0` behind [`std::hint::black_box`]).
    #[inline(always)]
    pub fn new() -> Self {
        Self {
            one: std::hint::black_box(1.0),
        }
    }
}

impl Default for FmaAdd {
    fn default() -> Self {
        Self::new()
    }
}

impl Adder for FmaAdd {
    #[inline(always)]
    fn add(self, a: f32, b: f32) -> f32 {
        a.mul_add(self.one, b)
    }
}

/// A loop generic over its [`Adder`], for [`dispatch_add`].
pub trait AddKernel {
    /// What the loop returns.
    type Output;
    /// The loop; mark it `#[inline(always)]` (see [`Kernel`]).
    fn run<A: Adder>(self, add: A) -> Self::Output;
}

/// Runs `kernel` as [`dispatch`] would (AVX2 when the CPU has it, up to [`simd_cap`]), with
/// [`FmaAdd`] in the AVX2 copy (AVX2 hosts have FMA) and [`PlainAdd`] in the baseline one.
/// Same bits on every path.
#[inline(always)]
pub fn dispatch_add<K: AddKernel>(kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    {
        if simd_cap() >= SimdLevel::Avx2
            && let Some(simd) = pulp::x86::V3::try_new()
        {
            return pulp::Simd::vectorize(simd, FmaAdapter(kernel));
        }
        kernel.run(PlainAdd)
    }
    #[cfg(not(target_arch = "x86_64"))]
    dispatch(PlainAdapter(kernel))
}

/// Runs `kernel` with [`PlainAdd`] compiled for the baseline only: the reference
/// [`dispatch_add`] is tested against.
#[inline(always)]
pub fn dispatch_add_baseline<K: AddKernel>(kernel: K) -> K::Output {
    kernel.run(PlainAdd)
}

/// An [`AddKernel`] with [`FmaAdd`], inlined into pulp's AVX2 entry point.
#[cfg(target_arch = "x86_64")]
struct FmaAdapter<K>(K);

#[cfg(target_arch = "x86_64")]
impl<K: AddKernel> pulp::WithSimd for FmaAdapter<K> {
    type Output = K::Output;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) -> K::Output {
        self.0.run(FmaAdd::new())
    }
}

/// An [`AddKernel`] with [`PlainAdd`], as a [`Kernel`].
#[cfg(not(target_arch = "x86_64"))]
struct PlainAdapter<K>(K);

#[cfg(not(target_arch = "x86_64"))]
impl<K: AddKernel> Kernel for PlainAdapter<K> {
    type Output = K::Output;

    #[inline(always)]
    fn run(self) -> K::Output {
        self.0.run(PlainAdd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Serialises the tests that move the process-wide cap.
    static CAP_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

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
        let _cap = CAP_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        report_levels_not_run("every_level_agrees_bit_for_bit");
        for level in SimdLevel::ALL {
            set_simd_cap(level);
            assert!(simd_level() <= level);
            let mut fast = vec![0.0f32; src.len()];
            dispatch(Run(&src, &mut fast));
            for (a, b) in fast.iter().zip(&plain) {
                assert_eq!(a.to_bits(), b.to_bits(), "{level:?}: {a} vs {b}");
            }
        }
        set_simd_cap(SimdLevel::Avx2);
    }

    #[test]
    fn level_names_parse() {
        assert_eq!(SimdLevel::from_name(" AVX2 "), Some(SimdLevel::Avx2));
        assert_eq!(SimdLevel::from_name("baseline"), Some(SimdLevel::Baseline));
        assert_eq!(SimdLevel::from_name("avx512"), None);
        assert_eq!(SimdLevel::from_name("sse9"), None);
        for l in SimdLevel::ALL {
            assert_eq!(SimdLevel::from_name(l.name()), Some(l));
        }
        assert!(SimdLevel::Baseline < SimdLevel::Avx2);
        assert!(SimdLevel::Baseline.is_available());
        assert!(!levels_not_run().contains(&SimdLevel::Baseline));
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

    /// Sums in a fixed order through the [`Adder`].
    struct AddSums<'a>(&'a [f32]);

    impl AddKernel for AddSums<'_> {
        type Output = Vec<f32>;
        #[inline(always)]
        fn run<A: Adder>(self, add: A) -> Vec<f32> {
            self.0
                .windows(3)
                .map(|w| add.add(add.add(w[0], w[1]), w[2]))
                .collect()
        }
    }

    #[test]
    fn fma_adds_equal_plain_adds_at_every_level() {
        let src: Vec<f32> = (0..2049)
            .map(|i| (i as f32 * 0.913).cos() * 1e4 + (i % 7) as f32 * 1e-3)
            .chain([0.0, -0.0, 1e-40, -1e-40, f32::MAX, f32::MAX, f32::NAN])
            .collect();
        let plain = dispatch_add_baseline(AddSums(&src));
        let _cap = CAP_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        report_levels_not_run("fma_adds_equal_plain_adds_at_every_level");
        for level in SimdLevel::ALL.into_iter().filter(|l| l.is_available()) {
            set_simd_cap(level);
            let fast = dispatch_add(AddSums(&src));
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&plain), "{level:?}");
        }
        set_simd_cap(SimdLevel::Avx2);
        // FmaAdd itself (a library call where FMA is not compiled in) gives the same sums.
        let fma = AddSums(&src).run(FmaAdd::new());
        assert_eq!(fma.len(), plain.len());
        for (a, b) in fma.iter().zip(&plain) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }
}
