//! Interleaved samples to `f32` planes: the first three channels of `u8` or `u16` pixels
//! (RGB, RGBA, ...) each to a plane of its own, and grey samples to one plane, appended to
//! `Vec<f32>`s (no zero-filled buffer is written first).
//!
//! The definition (and the portable twin): pixel `i` of `src` is `src[c·i .. c·i + c]` for
//! `c` channels; its sample `k < 3` becomes `f32::from(s)` (for `u8`) or `f32::from(s) / div`
//! (for `u16`, one IEEE division: `div = 257` maps `0..=65535` onto `[0, 255]` as a 16-bit
//! file is decoded) and is appended to plane `k`; channels from the fourth on are skipped.
//! Every `u8` and `u16` converts to `f32` exactly and an IEEE division is correctly rounded,
//! so the AVX2 kernels (a byte shuffle widening each sample into its own 32-bit lane, then one
//! conversion and, for `u16`, one division per eight samples) give the same bits as the
//! portable loop on every input.
//!
//! ```
//! use rocktrack_kernels::interleaved::{split_u8, widen_u16};
//!
//! let rgb = [10u8, 20, 30, 11, 21, 31];
//! let (mut r, mut g, mut b) = (Vec::new(), Vec::new(), Vec::new());
//! split_u8(&rgb, 3, [&mut r, &mut g, &mut b]);
//! assert_eq!((r, g, b), (vec![10.0, 11.0], vec![20.0, 21.0], vec![30.0, 31.0]));
//!
//! let mut grey = Vec::new();
//! widen_u16(&[0, 257, 65535], 257.0, &mut grey);
//! assert_eq!(grey, [0.0, 1.0, 255.0]);
//! ```

use crate::simd::{Avx2Kernel, Kernel, dispatch, dispatch_avx2};

/// Appends channels 0, 1 and 2 of the `channels`-sample `u8` pixels of `src` to `out` as
/// `f32` (see the [module docs](self)). `channels` is at least 3 (a fourth and further
/// channels, such as alpha, are skipped); `src.len()` is a multiple of it.
///
/// # Panics
/// If `channels < 3` or `src.len()` is not a multiple of `channels` (a caller's bug: the
/// planes would not line up).
pub fn split_u8(src: &[u8], channels: usize, out: [&mut Vec<f32>; 3]) {
    check(src.len(), channels);
    dispatch_avx2(Split {
        src,
        channels,
        div: 1.0,
        out,
    });
}

/// Appends channels 0, 1 and 2 of the `channels`-sample `u16` pixels of `src` to `out`, each
/// sample `s` as `f32::from(s) / div` (see the [module docs](self)); as [`split_u8`]
/// otherwise.
///
/// # Panics
/// As [`split_u8`].
pub fn split_u16(src: &[u16], channels: usize, div: f32, out: [&mut Vec<f32>; 3]) {
    check(src.len(), channels);
    dispatch_avx2(Split {
        src,
        channels,
        div,
        out,
    });
}

/// Appends the `u8` samples of `src` to `out` as `f32` (a grey plane).
pub fn widen_u8(src: &[u8], out: &mut Vec<f32>) {
    out.reserve(src.len());
    dispatch(Widen { src, div: 1.0, out });
}

/// Appends the `u16` samples `s` of `src` to `out` as `f32::from(s) / div` (a grey plane).
pub fn widen_u16(src: &[u16], div: f32, out: &mut Vec<f32>) {
    out.reserve(src.len());
    dispatch(Widen { src, div, out });
}

fn check(len: usize, channels: usize) {
    assert!(
        channels >= 3 && len.is_multiple_of(channels),
        "interleaved: {len} samples do not make whole pixels of {channels} >= 3 channels"
    );
}

/// The sample types: `u8` (no division) and `u16` (divided by `div`).
trait Sample: Copy {
    /// The sample as `f32`, divided by `div` where the type scales.
    fn to_f32(self, div: f32) -> f32;
}

impl Sample for u8 {
    #[inline(always)]
    fn to_f32(self, _div: f32) -> f32 {
        f32::from(self)
    }
}

impl Sample for u16 {
    #[inline(always)]
    fn to_f32(self, div: f32) -> f32 {
        f32::from(self) / div
    }
}

/// A grey plane: a plain loop, vectorised by [`dispatch`].
struct Widen<'a, T> {
    src: &'a [T],
    div: f32,
    out: &'a mut Vec<f32>,
}

impl<T: Sample> Kernel for Widen<'_, T> {
    type Output = ();

    #[inline(always)]
    fn run(self) {
        let div = self.div;
        self.out.extend(self.src.iter().map(|&s| s.to_f32(div)));
    }
}

/// Three planes of interleaved pixels.
struct Split<'a, T> {
    src: &'a [T],
    channels: usize,
    div: f32,
    out: [&'a mut Vec<f32>; 3],
}

/// The portable loop over `src`'s pixels (also the AVX2 kernels' tail).
#[inline(always)]
fn split_portable<T: Sample>(src: &[T], channels: usize, div: f32, out: [&mut Vec<f32>; 3]) {
    let [r, g, b] = out;
    let n = src.len() / channels;
    r.reserve(n);
    g.reserve(n);
    b.reserve(n);
    for px in src.chunks_exact(channels) {
        r.push(px[0].to_f32(div));
        g.push(px[1].to_f32(div));
        b.push(px[2].to_f32(div));
    }
}

impl Avx2Kernel for Split<'_, u8> {
    type Output = ();

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: crate::simd::pulp::x86::V3) {
        let Self {
            src, channels, out, ..
        } = self;
        match channels {
            3 => avx2::split_u8::<3, 24>(simd, src, out),
            4 => avx2::split_u8::<4, 32>(simd, src, out),
            _ => split_portable(src, channels, 1.0, out),
        }
    }

    fn portable(self) {
        split_portable(self.src, self.channels, self.div, self.out);
    }
}

impl Avx2Kernel for Split<'_, u16> {
    type Output = ();

    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    fn avx2(self, simd: crate::simd::pulp::x86::V3) {
        let Self {
            src,
            channels,
            div,
            out,
        } = self;
        match channels {
            3 => avx2::split_u16::<3, 48>(simd, src, div, out),
            4 => avx2::split_u16::<4, 64>(simd, src, div, out),
            _ => split_portable(src, channels, div, out),
        }
    }

    fn portable(self) {
        split_portable(self.src, self.channels, self.div, self.out);
    }
}

/// The AVX2 kernels, eight pixels per step. A step loads 16-byte windows of its pixels into
/// the two 128-bit lanes of a register, and one byte shuffle per channel moves each sample of
/// that channel into the low bytes of its own 32-bit lane (zeros above): eight integers,
/// converted to `f32` in one instruction (exact), divided for `u16`, appended to the plane.
/// Every window lies inside its step's pixels (a window that would run past them is moved
/// back and its shuffle control shifted to match), so no step reads past the input.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use crate::simd::pulp::cast;
    use crate::simd::pulp::x86::V3;
    use core::arch::x86_64::{__m128i, __m256i};

    /// Where a lane's window starts in a step of `step` bytes, for a lane whose first pixel
    /// starts at byte `pixel`, and that pixel's offset inside the window.
    const fn window_at(pixel: usize, step: usize) -> (usize, usize) {
        let at = if pixel + 16 <= step { pixel } else { step - 16 };
        (at, pixel - at)
    }

    /// A shuffle control: in lane `l`, the `width`-byte sample at byte
    /// `skip[l] + first + stride·(j − slots[0])` of the window goes to 32-bit lane `j`, for
    /// `j` in `slots[0]..slots[1]`; every other byte is zeroed (control byte `0x80`).
    const fn control(
        skip: [usize; 2],
        first: usize,
        stride: usize,
        width: usize,
        slots: [usize; 2],
    ) -> [u8; 32] {
        let mut m = [0x80u8; 32];
        let mut lane = 0;
        while lane < 2 {
            let mut j = slots[0];
            while j < slots[1] {
                let mut byte = 0;
                while byte < width {
                    let src = skip[lane] + first + stride * (j - slots[0]) + byte;
                    assert!(src < 16);
                    m[16 * lane + 4 * j + byte] = src as u8;
                    byte += 1;
                }
                j += 1;
            }
            lane += 1;
        }
        m
    }

    /// One register's plan: the window of each lane and the controls of channels 0, 1, 2.
    struct Plan {
        at: [usize; 2],
        controls: [[u8; 32]; 3],
    }

    /// `u8` pixels of `c` bytes: lanes hold pixels 0–3 and 4–7, in 32-bit lanes 0–3.
    const fn plan_u8(c: usize) -> Plan {
        let (lo, s0) = window_at(0, 8 * c);
        let (hi, s1) = window_at(4 * c, 8 * c);
        let skip = [s0, s1];
        Plan {
            at: [lo, hi],
            controls: [
                control(skip, 0, c, 1, [0, 4]),
                control(skip, 1, c, 1, [0, 4]),
                control(skip, 2, c, 1, [0, 4]),
            ],
        }
    }

    /// `u16` pixels of `c` samples (`2c` bytes): the lanes hold pixels `p, p + 1` and
    /// `p + 4, p + 5` in 32-bit lanes `slots` (`p` = 0 for slots 0–1, 2 for slots 2–3).
    const fn plan_u16(c: usize, p: usize, slots: [usize; 2]) -> Plan {
        let (lo, s0) = window_at(2 * c * p, 16 * c);
        let (hi, s1) = window_at(2 * c * (p + 4), 16 * c);
        let skip = [s0, s1];
        Plan {
            at: [lo, hi],
            controls: [
                control(skip, 0, 2 * c, 2, slots),
                control(skip, 2, 2 * c, 2, slots),
                control(skip, 4, 2 * c, 2, slots),
            ],
        }
    }

    const U8_3: Plan = plan_u8(3);
    const U8_4: Plan = plan_u8(4);
    const U16_3: [Plan; 2] = [plan_u16(3, 0, [0, 2]), plan_u16(3, 2, [2, 4])];
    const U16_4: [Plan; 2] = [plan_u16(4, 0, [0, 2]), plan_u16(4, 2, [2, 4])];

    /// The 16 bytes of `step` at `at` (`at + 16 <= N` by construction of the plans, so the
    /// fallback is never taken and the check folds away).
    #[inline(always)]
    fn window<const N: usize>(step: &[u8; N], at: usize) -> __m128i {
        let w: [u8; 16] = match step.get(at..at + 16) {
            Some(s) => s.try_into().unwrap_or([0; 16]),
            None => [0; 16],
        };
        cast(w)
    }

    /// The register of `plan` for one step.
    #[inline(always)]
    fn load<const N: usize>(simd: V3, step: &[u8; N], plan: &Plan) -> __m256i {
        simd.avx
            ._mm256_set_m128i(window(step, plan.at[1]), window(step, plan.at[0]))
    }

    /// Steps per block. The kernels grow each plane by one block of zeros (1.9 KiB: it stays
    /// in the L1 cache, and below the size at which glibc's `memset` turns to `rep stosb`) and overwrite it with the block's results. Appending each step
    /// to the `Vec` instead costs a capacity check and a reload of its length per store (more
    /// than the conversion), zero-filling the whole plane first costs a pass over memory, and
    /// an iterator closure would not be compiled for AVX2 (so the loops are plain `for`
    /// loops).
    const BLOCK: usize = 60;

    /// Grows `plane` by `n` groups of eight zeros and returns them.
    #[inline(always)]
    fn grow(plane: &mut Vec<f32>, n: usize) -> &mut [[f32; 8]] {
        let at = plane.len();
        plane.resize(at + 8 * n, 0.0);
        plane[at..].as_chunks_mut::<8>().0
    }

    /// One step of `u8` pixels: the three planes' eight samples.
    #[inline(always)]
    fn step_u8<const STEP: usize>(
        simd: V3,
        step: &[u8; STEP],
        plan: &Plan,
        k: &[__m256i; 3],
    ) -> [[f32; 8]; 3] {
        let v = load(simd, step, plan);
        k.map(|k| {
            cast(
                simd.avx
                    ._mm256_cvtepi32_ps(simd.avx2._mm256_shuffle_epi8(v, k)),
            )
        })
    }

    /// `u8` pixels of `C` ∈ {3, 4} bytes, eight (`STEP = 8C` bytes) per step.
    #[inline(always)]
    pub(super) fn split_u8<const C: usize, const STEP: usize>(
        simd: V3,
        src: &[u8],
        out: [&mut Vec<f32>; 3],
    ) {
        const { assert!((C == 3 || C == 4) && STEP == 8 * C) };
        let plan = if C == 3 { &U8_3 } else { &U8_4 };
        let k: [__m256i; 3] = plan.controls.map(cast);
        let (steps, tail) = src.as_chunks::<STEP>();
        let mut out = out;
        for p in out.iter_mut() {
            p.reserve(src.len() / C);
        }
        for block in steps.chunks(BLOCK) {
            let [r, g, b] = &mut out;
            let (br, bg, bb) = (
                grow(r, block.len()),
                grow(g, block.len()),
                grow(b, block.len()),
            );
            // Two steps per iteration (the loop's own overhead is a quarter of a step).
            let (pairs, last) = block.as_chunks::<2>();
            let (r2, r1) = br.as_chunks_mut::<2>();
            let (g2, g1) = bg.as_chunks_mut::<2>();
            let (b2, b1) = bb.as_chunks_mut::<2>();
            for (pair, ((r, g), b)) in pairs
                .iter()
                .zip(r2.iter_mut().zip(g2.iter_mut()).zip(b2.iter_mut()))
            {
                for i in 0..2 {
                    [r[i], g[i], b[i]] = step_u8(simd, &pair[i], plan, &k);
                }
            }
            for (step, ((r, g), b)) in last
                .iter()
                .zip(r1.iter_mut().zip(g1.iter_mut()).zip(b1.iter_mut()))
            {
                [*r, *g, *b] = step_u8(simd, step, plan, &k);
            }
        }
        super::split_portable(tail, C, 1.0, out);
    }

    /// `u16` pixels of `C` ∈ {3, 4} samples, eight (`STEP = 16C` bytes) per step: two
    /// registers (pixels 0–1, 4–5 and 2–3, 6–7) shuffled into disjoint 32-bit lanes and
    /// combined by an OR.
    #[inline(always)]
    pub(super) fn split_u16<const C: usize, const STEP: usize>(
        simd: V3,
        src: &[u16],
        div: f32,
        out: [&mut Vec<f32>; 3],
    ) {
        const { assert!((C == 3 || C == 4) && STEP == 16 * C) };
        let plans = if C == 3 { &U16_3 } else { &U16_4 };
        let k0: [__m256i; 3] = plans[0].controls.map(cast);
        let k1: [__m256i; 3] = plans[1].controls.map(cast);
        let d = simd.avx._mm256_set1_ps(div);
        let whole = src.len() / (8 * C) * (8 * C);
        let (body, tail) = src.split_at(whole);
        let bytes: &[u8] = crate::simd::pulp::bytemuck::cast_slice(body);
        let (steps, _) = bytes.as_chunks::<STEP>();
        let mut out = out;
        for p in out.iter_mut() {
            p.reserve(src.len() / C);
        }
        for block in steps.chunks(BLOCK) {
            let [r, g, b] = &mut out;
            let (br, bg, bb) = (
                grow(r, block.len()),
                grow(g, block.len()),
                grow(b, block.len()),
            );
            for (step, ((r, g), b)) in block
                .iter()
                .zip(br.iter_mut().zip(bg.iter_mut()).zip(bb.iter_mut()))
            {
                let v0 = load(simd, step, &plans[0]);
                let v1 = load(simd, step, &plans[1]);
                let channel = |c: usize| {
                    let i = simd.avx2._mm256_or_si256(
                        simd.avx2._mm256_shuffle_epi8(v0, k0[c]),
                        simd.avx2._mm256_shuffle_epi8(v1, k1[c]),
                    );
                    cast(simd.avx._mm256_div_ps(simd.avx._mm256_cvtepi32_ps(i), d))
                };
                *r = channel(0);
                *g = channel(1);
                *b = channel(2);
            }
        }
        super::split_portable(tail, C, div, out);
    }
}

#[cfg(test)]
mod tests;
