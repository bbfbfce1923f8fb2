//! A small driver for instruction counting (`valgrind --tool=callgrind`) of the benchmarked
//! kernels: `profile_kernels pyramid|owned|pyrdown|gabor [iterations] [--time] [--level L]`
//! (`owned`: [`Pyramid::gaussian_from_plane`] of a fresh clone) on a 640×480 pseudo-random
//! plane; `pyrdown`: the saliency pipeline's [`pyr_down`] calls of one plane, a chain from
//! 320×240 down to 3×2 plus 160×120 → 80×60 → 40×30 (many small calls: per-call cost
//! counts); `gabor`: the orientation energies of levels 2..=8 of its Gaussian pyramid (with
//! `--level L`, of level L alone). With `--time` it prints the median and minimum wall time
//! per iteration (a quick A/B check; criterion in `benches/` is the reference).

use std::hint::black_box;

use rocktrack_core::Plane;
use rocktrack_pyramid::{OrientationBank, OrientationFilter, Pyramid, pyr_down};

fn test_plane(h: usize, w: usize) -> Plane {
    let mut state = 0x2545_f491_4f6c_dd1du64;
    Plane::from_shape_simple_fn((h, w), || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state % 256) as f32
    })
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map_or("gabor", String::as_str);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(10);
    let time = args.iter().any(|a| a == "--time");
    // `--level L`: the Gabor energies of level L alone (per-level instruction counts).
    let levels = match args.iter().position(|a| a == "--level") {
        Some(i) => {
            let l: usize = args
                .get(i + 1)
                .and_then(|s| s.parse().ok())
                .expect("--level takes a level 2..=8");
            l..=l
        }
        None => 2..=8,
    };
    let frame = test_plane(480, 640);
    let gauss = Pyramid::gaussian(frame.view(), 9);
    let (half, quarter) = (test_plane(240, 320), test_plane(120, 160));
    let bank = OrientationBank::new(&OrientationFilter::default(), &[0.0, 45.0, 90.0, 135.0])
        .expect("default bank");
    let mut times = Vec::with_capacity(n);
    for _ in 0..n {
        let owned = (what == "owned").then(|| frame.clone());
        let start = std::time::Instant::now();
        if let Some(f) = owned {
            black_box(Pyramid::gaussian_from_plane(f, 9));
            times.push(start.elapsed());
            continue;
        }
        match what {
            "pyramid" => {
                black_box(Pyramid::gaussian(black_box(frame.view()), 9));
            }
            "pyrdown" => {
                let mut p = pyr_down(black_box(half.view()));
                while p.dim() != (2, 3) {
                    p = pyr_down(black_box(p.view()));
                }
                black_box(p);
                let p = pyr_down(black_box(quarter.view()));
                black_box(pyr_down(black_box(p.view())));
            }
            _ => {
                black_box(
                    bank.pyramids(black_box(&gauss), levels.clone())
                        .expect("levels exist"),
                );
            }
        }
        times.push(start.elapsed());
    }
    if time {
        times.sort();
        println!(
            "{what}: median {:.1} us, min {:.1} us over {n}",
            times[n / 2].as_secs_f64() * 1e6,
            times[0].as_secs_f64() * 1e6
        );
    }
}
