//! Runs the fused detector repeatedly on one frame, for profilers (callgrind, perf):
//!
//! ```text
//! cargo build --release -p rocktrack-fused --example fused_profile
//! RAYON_NUM_THREADS=1 valgrind --tool=callgrind target/release/examples/fused_profile lab 2
//! ```
//!
//! Arguments: the frame (`lab`, `pangu`, `seeker`: the preset's middle frame of seed 1;
//! `procedural`: the testkit's rocky 640×480 plane; or an image file, decoded with
//! `rocktrack-io`) and the number of runs (default 5). Add
//! `--toggle-collect='*FusedDetector::detect*'` to callgrind to count the detector only.

use rocktrack_core::Frame;
use rocktrack_fused::{FusedDetector, FusedParams};
use rocktrack_scene::SceneParams;
use rocktrack_synth::{Preset, Scene};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let which = args.first().map_or("lab", String::as_str);
    let runs: usize = args.get(1).map_or(Ok(5), |s| s.parse())?;
    let frame = match which {
        "procedural" => Frame::Grey(rocktrack_testkit::rocky_plane(480, 640)),
        path if std::path::Path::new(path).is_file() => rocktrack_io::read_frame(
            std::path::Path::new(path),
            &rocktrack_io::ReadOptions::default(),
        )?,
        name => {
            let preset = Preset::from_name(name)?;
            let scene = Scene::generate(&preset.params(), 1)?;
            Frame::Rgb(scene.render_frame(scene.n_frames() / 2).image)
        }
    };
    let detector =
        FusedDetector::with_default_model(FusedParams::default(), SceneParams::default())?;
    let t = std::time::Instant::now();
    let mut n = 0;
    for _ in 0..runs {
        n += detector.detect(&frame, None)?.scored.len();
    }
    let (h, w) = frame.dim();
    println!(
        "{which} {w}x{h}: {runs} runs, {} candidates per run, {:.1} ms per run",
        n / runs.max(1),
        t.elapsed().as_secs_f64() * 1e3 / runs.max(1) as f64
    );
    Ok(())
}
