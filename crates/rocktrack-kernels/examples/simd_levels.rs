//! Prints the SIMD levels this host runs and those it cannot (which the kernels' tests then
//! skip): `cargo run -p rocktrack-kernels --example simd_levels`. `cargo xtask ci` prints it.

use rocktrack_kernels::simd::{SimdLevel, levels_not_run, simd_level};

fn main() {
    let run: Vec<&str> = SimdLevel::ALL
        .into_iter()
        .filter(|l| l.is_available())
        .map(SimdLevel::name)
        .collect();
    let not_run: Vec<&str> = levels_not_run().into_iter().map(SimdLevel::name).collect();
    println!(
        "simd levels tested: {}; not tested on this host: {}; dispatch uses {}",
        run.join(", "),
        if not_run.is_empty() {
            "none".to_string()
        } else {
            not_run.join(", ")
        },
        simd_level().name()
    );
}
