//! Bit-exact fingerprints of every public output of the crate, for optimisation work: `digest`
//! prints one FNV-1a hash per (function, configuration, input) over every bit of the result,
//! on a one-thread and a two-thread rayon pool. Run it before and after a change that must not
//! alter any output and diff the two listings.
//!
//! Inputs: 1×1, 1×N, N×1, small odd sizes, 37×53, 240×320 and 480×640 planes of 8-bit
//! integer values and of fractional values, plus a transposed (non-standard layout) view.

use rocktrack_core::Plane;
use rocktrack_pyramid::{
    Border, GaborPair, GaborParams, Interpolation, Kernel1d, Kernel2d, OrientationBank,
    OrientationFilter, Pyramid, SizeRule, across_scale_diff, convolve_separable, filter_2d,
    gabor_energies, gabor_energy, greenspan_energy, pyr_down, pyr_down_into, reduce, reduce_into,
    resize,
};

use rocktrack_testkit::Fnv64 as Fnv;

fn hash_planes<'a>(ps: impl IntoIterator<Item = &'a Plane>) -> u64 {
    let mut f = Fnv::new();
    for p in ps {
        f.plane(p);
    }
    f.finish()
}

/// Deterministic xorshift plane; `frac` adds a fractional part.
fn test_plane(h: usize, w: usize, seed: u64, frac: bool) -> Plane {
    let mut state = 0x2545_f491_4f6c_dd1du64 ^ seed.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    Plane::from_shape_simple_fn((h, w), || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        let v = (state % 256) as f32;
        if frac {
            v + ((state >> 20) % 1000) as f32 / 1000.0 - 0.3
        } else {
            v
        }
    })
}

fn inputs() -> Vec<(String, Plane)> {
    let sizes = [
        (1, 1),
        (1, 2),
        (1, 7),
        (1, 40),
        (2, 1),
        (9, 1),
        (2, 2),
        (3, 5),
        (5, 3),
        (13, 17),
        (16, 33),
        (31, 300),
        (37, 53),
        (53, 37),
        (240, 320),
        (480, 640),
    ];
    let mut out = Vec::new();
    for (i, &(h, w)) in sizes.iter().enumerate() {
        out.push((format!("{h}x{w}_int"), test_plane(h, w, i as u64, false)));
        out.push((
            format!("{h}x{w}_frac"),
            test_plane(h, w, 100 + i as u64, true),
        ));
    }
    out
}

fn run(lines: &mut Vec<String>, tag: &str) {
    let mut emit = |name: &str, input: &str, h: u64| {
        lines.push(format!("{tag} {name:<40} {input:<16} {h:016x}"));
    };
    let kernels: Vec<(&str, Kernel1d)> = vec![
        ("bin5", Kernel1d::binomial5()),
        ("bin9", Kernel1d::binomial9()),
        ("gauss1.5", Kernel1d::gaussian(1.5, None).expect("sigma")),
        ("gauss3", Kernel1d::gaussian(3.0, None).expect("sigma")),
        (
            "general5",
            Kernel1d::new(vec![1.0, -2.0, 0.5, 3.0, 1.0]).expect("k"),
        ),
        (
            "anti5",
            Kernel1d::new(vec![0.3, -0.7, 0.0, 0.7, -0.3]).expect("k"),
        ),
        ("ones3", Kernel1d::new(vec![1.0, 1.0, 1.0]).expect("k")),
        ("single", Kernel1d::new(vec![0.5]).expect("k")),
    ];
    let borders = [
        ("r101", Border::Reflect101),
        ("repl", Border::Replicate),
        ("const", Border::Constant(37.5)),
    ];
    let thetas = [0.0f32, 45.0, 90.0, 135.0];
    let pairs: Vec<GaborPair> = thetas
        .iter()
        .map(|&t| GaborPair::new(&GaborParams::with_theta(t)).expect("pair"))
        .collect();
    let odd_pairs: Vec<GaborPair> = [30.0f32, 100.0]
        .iter()
        .map(|&t| {
            GaborPair::new(&GaborParams {
                period: 5.0,
                sigma: 1.5,
                theta_deg: t,
                size: 7,
            })
            .expect("pair")
        })
        .collect();
    // Kernels wider than the shared-window fast path (MAX_WIN = 15 rows) and an 11-tap one.
    let wide_pairs: Vec<GaborPair> = [(0.0f32, 25usize, 7.0f32), (60.0, 11, 4.0)]
        .iter()
        .map(|&(t, size, sigma)| {
            GaborPair::new(&GaborParams {
                period: 9.0,
                sigma,
                theta_deg: t,
                size,
            })
            .expect("pair")
        })
        .collect();
    let gabor_bank =
        OrientationBank::new(&OrientationFilter::default(), &thetas).expect("gabor bank");
    let green_bank =
        OrientationBank::new(&OrientationFilter::Greenspan { k: 2.6 }, &thetas).expect("bank");
    let k2 = Kernel2d::new(ndarray::Array2::from_shape_fn((3, 5), |(i, j)| {
        (i as f32 - 1.2) * (j as f32 * 0.7 - 1.0)
    }))
    .expect("k2");
    let mut other = test_plane(480, 640, 999, true);
    for (name, p) in inputs() {
        let v = p.view();
        let (h, w) = p.dim();
        let big = h * w > 100_000;
        // Pyramids.
        let g = Pyramid::gaussian(v, 9);
        emit("gaussian9", &name, hash_planes(g.levels()));
        let g3 = Pyramid::gaussian(v, 3);
        emit("gaussian3", &name, hash_planes(g3.levels()));
        let g1 = Pyramid::gaussian(v, 1);
        emit("gaussian1", &name, hash_planes(g1.levels()));
        let go = Pyramid::gaussian_from_plane(p.clone(), 9);
        emit("gaussian_from_plane9", &name, hash_planes(go.levels()));
        let gk = Pyramid::with_kernel(v, 6, &Kernel1d::binomial9(), SizeRule::Floor);
        emit("with_kernel_bin9_floor", &name, hash_planes(gk.levels()));
        let gk5 = Pyramid::with_kernel(v, 5, &Kernel1d::binomial5(), SizeRule::Ceil);
        emit("with_kernel_bin5_ceil", &name, hash_planes(gk5.levels()));
        // Refill: same shape, then a different shape.
        let mut r = Pyramid::gaussian(other.view(), 9);
        r.refill(v);
        emit("refill_from_other", &name, hash_planes(r.levels()));
        let mut r2 = Pyramid::gaussian(v, 9);
        let q = p.mapv(|x| 255.0 - x * 0.7);
        r2.refill(q.view());
        emit("refill_same_shape", &name, hash_planes(r2.levels()));
        let mut rk = Pyramid::with_kernel(v, 6, &Kernel1d::binomial9(), SizeRule::Floor);
        rk.refill(q.view());
        emit("refill_with_kernel", &name, hash_planes(rk.levels()));
        // REDUCE.
        let pd = pyr_down(v);
        emit("pyr_down", &name, hash_planes([&pd]));
        let mut pdi = Plane::from_elem(pd.dim(), -1.0);
        pyr_down_into(v, &mut pdi);
        emit("pyr_down_into", &name, hash_planes([&pdi]));
        let pt = pyr_down(v.t());
        emit("pyr_down_transposed", &name, hash_planes([&pt]));
        for (kn, k) in &kernels[..3] {
            for rule in [SizeRule::Ceil, SizeRule::Floor] {
                let rd = reduce(v, k, rule);
                let mut ri = Plane::from_elem(rd.dim(), -1.0);
                reduce_into(v, k, rule, &mut ri);
                emit(
                    &format!("reduce_{kn}_{rule:?}"),
                    &name,
                    hash_planes([&rd, &ri]),
                );
            }
        }
        // Convolution.
        for (bn, b) in borders {
            for (kxn, kx) in &kernels {
                let ks: &[(&str, Kernel1d)] = if big { &kernels[..2] } else { &kernels };
                for (kyn, ky) in ks {
                    let c = convolve_separable(v, kx, ky, b);
                    emit(&format!("sep_{kxn}_{kyn}_{bn}"), &name, hash_planes([&c]));
                }
            }
            let ct = convolve_separable(v.t(), &kernels[1].1, &kernels[0].1, b);
            emit(&format!("sep_transposed_{bn}"), &name, hash_planes([&ct]));
            let f2 = filter_2d(v, &k2, b);
            emit(&format!("filter_2d_{bn}"), &name, hash_planes([&f2]));
            if !big || bn == "r101" {
                let f9 = filter_2d(v, pairs[1].even(), b);
                emit(
                    &format!("filter_2d_gabor45_{bn}"),
                    &name,
                    hash_planes([&f9]),
                );
            }
            // Gabor.
            let es = gabor_energies(v, &pairs, b);
            emit(&format!("gabor_energies4_{bn}"), &name, hash_planes(&es));
            for (i, pair) in pairs.iter().enumerate() {
                let e = gabor_energy(v, pair, b);
                emit(&format!("gabor_energy{i}_{bn}"), &name, hash_planes([&e]));
            }
            let eo = gabor_energies(v, &odd_pairs, b);
            emit(&format!("gabor_energies_odd_{bn}"), &name, hash_planes(&eo));
            let ew = gabor_energies(v, &wide_pairs, b);
            emit(
                &format!("gabor_energies_wide_{bn}"),
                &name,
                hash_planes(&ew),
            );
            let et = gabor_energies(v.t(), &pairs[..2], b);
            emit(&format!("gabor_energies_t_{bn}"), &name, hash_planes(&et));
        }
        let ge = greenspan_energy(v, 2.6, 45.0);
        emit("greenspan_energy45", &name, hash_planes([&ge]));
        // Orientation banks.
        for (bn, bank) in [("gabor", &gabor_bank), ("greenspan", &green_bank)] {
            for (lo, hi) in [(2usize, 8usize), (0, 3), (0, 0)] {
                let o = bank.pyramids(&g, lo..=hi).expect("levels");
                let mut f = Fnv::new();
                for op in &o {
                    f.bytes(&op.theta_deg().to_bits().to_le_bytes());
                    for m in op.maps() {
                        f.plane(m);
                    }
                }
                emit(&format!("bank_{bn}_{lo}_{hi}"), &name, f.finish());
            }
        }
        // Resampling.
        for interp in [Interpolation::Bilinear, Interpolation::Nearest] {
            for target in [
                (1, 1),
                (h * 2 + 1, w * 2 + 1),
                (h.div_ceil(3), w + 5),
                (7, 13),
            ] {
                let rs = resize(v, target, interp);
                emit(
                    &format!("resize_{interp:?}_{}x{}", target.0, target.1),
                    &name,
                    hash_planes([&rs]),
                );
            }
            let rt = resize(v.t(), (5, 9), interp);
            emit(&format!("resize_t_{interp:?}"), &name, hash_planes([&rt]));
            for (cl, sl) in [(0usize, 3usize), (2, 5), (4, 8)] {
                let d = across_scale_diff(g.level(cl), g.level(sl), interp);
                emit(
                    &format!("across_{interp:?}_{cl}_{sl}"),
                    &name,
                    hash_planes([&d]),
                );
            }
        }
        other = p;
    }
}

fn main() {
    let mut lines = Vec::new();
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        pool.install(|| run(&mut lines, &format!("t{threads}")));
    }
    for l in lines {
        println!("{l}");
    }
}
