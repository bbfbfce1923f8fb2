use super::*;
use crate::simd::{dispatch_portable, report_levels_not_run};

/// Pseudo-random samples (xorshift), every value of the type reachable.
fn samples(n: usize, seed: u64) -> Vec<u64> {
    let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
    (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        })
        .collect()
}

/// The definition, written out: sample `k < 3` of pixel `i` is `src[c·i + k]`.
fn definition<T: Copy>(src: &[T], c: usize, f: impl Fn(T) -> f32) -> [Vec<f32>; 3] {
    let n = src.len() / c;
    [0, 1, 2].map(|k| (0..n).map(|i| f(src[c * i + k])).collect())
}

fn bits(v: &[f32]) -> Vec<u32> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Pixel counts around the step sizes (8 pixels) and the tails.
const PIXELS: [usize; 12] = [0, 1, 2, 7, 8, 9, 15, 16, 17, 63, 64, 1001];

/// Runs `split` through `dispatch_avx2` (or `dispatch_portable`) into planes that already
/// hold a value (the kernels append).
fn run_split<T: Copy>(
    src: &[T],
    c: usize,
    div: f32,
    split: impl FnOnce(&[T], usize, f32, [&mut Vec<f32>; 3]),
) -> [Vec<f32>; 3] {
    let mut planes = [vec![-7.0f32], vec![-7.0f32], vec![-7.0f32]];
    let [r, g, b] = &mut planes;
    split(src, c, div, [r, g, b]);
    planes.map(|mut p| {
        assert_eq!(
            p.remove(0),
            -7.0,
            "the value already there is kept, in front"
        );
        p
    })
}

fn fast_u8(src: &[u8], c: usize, _div: f32, out: [&mut Vec<f32>; 3]) {
    split_u8(src, c, out);
}

fn plain_u8(src: &[u8], c: usize, _div: f32, out: [&mut Vec<f32>; 3]) {
    dispatch_portable(Split {
        src,
        channels: c,
        div: 1.0,
        out,
    });
}

fn fast_u16(src: &[u16], c: usize, div: f32, out: [&mut Vec<f32>; 3]) {
    split_u16(src, c, div, out);
}

fn plain_u16(src: &[u16], c: usize, div: f32, out: [&mut Vec<f32>; 3]) {
    dispatch_portable(Split {
        src,
        channels: c,
        div,
        out,
    });
}

#[test]
fn u8_pixels_split_as_defined_on_every_path() {
    report_levels_not_run("u8_pixels_split_as_defined_on_every_path");
    for c in [3, 4, 5] {
        for (seed, &n) in PIXELS.iter().enumerate() {
            let src: Vec<u8> = samples(n * c, seed as u64 + 1)
                .into_iter()
                .map(|v| v as u8)
                .collect();
            let want = definition(&src, c, f32::from);
            let plain = run_split(&src, c, 1.0, plain_u8);
            let fast = run_split(&src, c, 1.0, fast_u8);
            for k in 0..3 {
                assert_eq!(
                    bits(&plain[k]),
                    bits(&want[k]),
                    "portable c {c} n {n} k {k}"
                );
                assert_eq!(
                    bits(&fast[k]),
                    bits(&want[k]),
                    "dispatched c {c} n {n} k {k}"
                );
            }
        }
    }
}

#[test]
fn u16_pixels_split_as_defined_on_every_path() {
    report_levels_not_run("u16_pixels_split_as_defined_on_every_path");
    for div in [257.0f32, 1.0, 3.0] {
        for c in [3, 4, 6] {
            for (seed, &n) in PIXELS.iter().enumerate() {
                let mut src: Vec<u16> = samples(n * c, seed as u64 + 11)
                    .into_iter()
                    .map(|v| v as u16)
                    .collect();
                if let Some(first) = src.first_mut() {
                    *first = u16::MAX;
                }
                let want = definition(&src, c, |s| f32::from(s) / div);
                let plain = run_split(&src, c, div, plain_u16);
                let fast = run_split(&src, c, div, fast_u16);
                for k in 0..3 {
                    assert_eq!(
                        bits(&plain[k]),
                        bits(&want[k]),
                        "portable c {c} n {n} k {k}"
                    );
                    assert_eq!(
                        bits(&fast[k]),
                        bits(&want[k]),
                        "dispatched c {c} n {n} k {k}"
                    );
                }
            }
        }
    }
}

/// Each output sample comes from its own input sample: a wrong shuffle control (a swapped
/// channel or pixel) would show on a ramp, which has no repeated values.
#[test]
fn every_sample_lands_in_its_own_place() {
    let src: Vec<u16> = (0..3 * 40).map(|v| v as u16 * 7).collect();
    let mut planes = [Vec::new(), Vec::new(), Vec::new()];
    let [r, g, b] = &mut planes;
    split_u16(&src, 3, 1.0, [r, g, b]);
    for (k, p) in planes.iter().enumerate() {
        let want: Vec<f32> = (0..40).map(|i| ((3 * i + k) * 7) as f32).collect();
        assert_eq!(p, &want, "channel {k}");
    }
    let src: Vec<u8> = (0..4 * 40).map(|v| v as u8).collect();
    let mut planes = [Vec::new(), Vec::new(), Vec::new()];
    let [r, g, b] = &mut planes;
    split_u8(&src, 4, [r, g, b]);
    for (k, p) in planes.iter().enumerate() {
        let want: Vec<f32> = (0..40).map(|i| (4 * i + k) as f32).collect();
        assert_eq!(p, &want, "channel {k}");
    }
}

/// The AVX2 kernels themselves (called directly, whatever the process-wide cap another test
/// may have set) against the portable loop.
#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_kernels_equal_the_portable_loop_bit_for_bit() {
    use crate::simd::pulp::{NullaryFnOnce, x86::V3};
    struct Call<K>(K, V3);
    impl<K: Avx2Kernel> NullaryFnOnce for Call<K> {
        type Output = K::Output;
        #[inline(always)]
        fn call(self) -> K::Output {
            self.0.avx2(self.1)
        }
    }
    let Some(simd) = V3::try_new() else {
        report_levels_not_run("avx2_kernels_equal_the_portable_loop_bit_for_bit");
        return;
    };
    for c in [3, 4] {
        for &n in &PIXELS {
            let src8: Vec<u8> = samples(c * n, 5 + n as u64)
                .into_iter()
                .map(|v| v as u8)
                .collect();
            let src16: Vec<u16> = samples(c * n, 6 + n as u64)
                .into_iter()
                .map(|v| v as u16)
                .collect();
            let avx8 = run_split(&src8, c, 1.0, |src, channels, div, out| {
                simd.vectorize(Call(
                    Split {
                        src,
                        channels,
                        div,
                        out,
                    },
                    simd,
                ))
            });
            let avx16 = run_split(&src16, c, 257.0, |src, channels, div, out| {
                simd.vectorize(Call(
                    Split {
                        src,
                        channels,
                        div,
                        out,
                    },
                    simd,
                ))
            });
            let plain8 = run_split(&src8, c, 1.0, plain_u8);
            let plain16 = run_split(&src16, c, 257.0, plain_u16);
            assert_eq!(
                avx8.map(|p| bits(&p)),
                plain8.map(|p| bits(&p)),
                "u8 c {c} n {n}"
            );
            assert_eq!(
                avx16.map(|p| bits(&p)),
                plain16.map(|p| bits(&p)),
                "u16 c {c} n {n}"
            );
        }
    }
}

#[test]
fn grey_samples_widen_as_defined() {
    for &n in &PIXELS {
        let src: Vec<u16> = samples(n, n as u64 + 3)
            .into_iter()
            .map(|v| v as u16)
            .collect();
        let mut out = vec![1.5f32];
        widen_u16(&src, 257.0, &mut out);
        let want: Vec<f32> = std::iter::once(1.5)
            .chain(src.iter().map(|&s| f32::from(s) / 257.0))
            .collect();
        assert_eq!(bits(&out), bits(&want));
        let src8: Vec<u8> = src.iter().map(|&s| (s >> 8) as u8).collect();
        let mut out = Vec::new();
        widen_u8(&src8, &mut out);
        assert_eq!(out, src8.iter().map(|&s| f32::from(s)).collect::<Vec<_>>());
    }
}

#[test]
#[should_panic(expected = "do not make whole pixels")]
fn a_partial_pixel_is_refused() {
    let (mut r, mut g, mut b) = (Vec::new(), Vec::new(), Vec::new());
    split_u8(&[1, 2, 3, 4], 3, [&mut r, &mut g, &mut b]);
}
