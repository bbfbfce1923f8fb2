//! Speed of the scene-mask stage on a 640×480 frame with and without a sky.

use criterion::{Criterion, criterion_group, criterion_main};
use ndarray::Array2;
use rocktrack_scene::{SceneAnalyzer, SceneParams};

/// A noisy bright sky over the top `sky_rows` rows, white-noise ground below.
fn frame(sky_rows: usize) -> Array2<f32> {
    let mut state = 12345u64;
    Array2::from_shape_fn((480, 640), |(y, _x)| {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let r = (state >> 40) as f32 / (1u64 << 24) as f32;
        if y < sky_rows {
            190.0 + 2.0 * r
        } else {
            70.0 + 60.0 * r
        }
    })
}

fn bench(c: &mut Criterion) {
    let analyzer = SceneAnalyzer::new(SceneParams::default()).expect("default parameters");
    for (name, sky_rows) in [("with sky", 150), ("without sky", 0)] {
        let grey = frame(sky_rows);
        c.bench_function(&format!("analyze 640x480 {name}"), |b| {
            b.iter(|| analyzer.analyze(grey.view(), None).expect("no static mask"))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
