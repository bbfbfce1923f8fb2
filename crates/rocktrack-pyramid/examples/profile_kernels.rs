//! A small driver for instruction counting (`valgrind --tool=callgrind`) of the benchmarked
//! kernels: `profile_kernels pyramid|gabor [iterations]` on a 640×480 pseudo-random plane.

use std::hint::black_box;

use rocktrack_core::Plane;
use rocktrack_pyramid::{OrientationBank, OrientationFilter, Pyramid};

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
    let frame = test_plane(480, 640);
    match what {
        "pyramid" => {
            for _ in 0..n {
                black_box(Pyramid::gaussian(black_box(frame.view()), 9));
            }
        }
        _ => {
            let gauss = Pyramid::gaussian(frame.view(), 9);
            let bank =
                OrientationBank::new(&OrientationFilter::default(), &[0.0, 45.0, 90.0, 135.0])
                    .expect("default bank");
            for _ in 0..n {
                black_box(
                    bank.pyramids(black_box(&gauss), 2..=8)
                        .expect("levels exist"),
                );
            }
        }
    }
}
