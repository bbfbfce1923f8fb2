//! Render time of one frame of each preset (full size), and of scene generation.
//!
//! `cargo bench -p rocktrack-synth --bench render -- --warm-up-time 1 --measurement-time 3`

use criterion::{Criterion, criterion_group, criterion_main};
use rocktrack_synth::{Preset, Scene};

fn bench_presets(c: &mut Criterion) {
    let mut group = c.benchmark_group("synth");
    group.sample_size(10);
    for preset in Preset::ALL {
        let params = preset.params();
        let scene = Scene::generate(&params, 1).expect("preset is valid");
        let mid = scene.n_frames() / 2;
        group.bench_function(format!("{}_frame", preset.name()), |b| {
            b.iter(|| scene.render_frame(mid))
        });
        group.bench_function(format!("{}_generate", preset.name()), |b| {
            b.iter(|| Scene::generate(&params, 1).expect("valid"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_presets);
criterion_main!(benches);
