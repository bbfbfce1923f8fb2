//! Writes a frame with its scene mask tinted red (and the horizon in green) and prints the
//! sky fraction: `cargo run -p rocktrack-scene --example overlay -- IN OUT.png`, or
//! `... -- --preset lab|pangu|seeker FRAME OUT.png` for a rendered analogue frame.

use std::path::Path;

use rocktrack_core::{Frame, RgbFrame};
use rocktrack_scene::{SceneAnalyzer, SceneParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (frame, out) = match args.as_slice() {
        [flag, name, idx, out] if flag == "--preset" => {
            let mut params = rocktrack_synth::Preset::from_name(name)?.params();
            if let Ok(o) = std::env::var("SYNTH_OVERRIDES") {
                params = params.with_overrides(&o.replace("\\n", "\n"))?;
            }
            let scene = rocktrack_synth::Scene::generate(&params, 1)?;
            (
                Frame::Rgb(scene.render_frame(idx.parse()?).image),
                out.clone(),
            )
        }
        [input, out] => (
            rocktrack_io::read_frame(Path::new(input), &Default::default())?,
            out.clone(),
        ),
        _ => return Err("usage: overlay IN OUT.png | overlay --preset NAME FRAME OUT.png".into()),
    };
    let grey = rocktrack_segment::grey_u8_from_frame(&frame).mapv(f32::from);
    let analyzer = SceneAnalyzer::new(SceneParams::default())?;
    let t = std::time::Instant::now();
    let scene = analyzer.analyze(grey.view(), None)?;
    let dt = t.elapsed();
    println!(
        "sky_fraction {:.4} horizon {:?} ({dt:?})",
        scene.sky_fraction,
        scene.horizon.as_ref().map(|h| (
            h.iter().cloned().fold(f32::INFINITY, f32::min),
            h.iter().cloned().fold(0.0, f32::max)
        ))
    );
    let rgb = frame.to_rgb();
    let (mut r, mut g, mut b) = rgb.into_planes();
    for ((y, x), &m) in scene.masked.indexed_iter() {
        if m {
            r[[y, x]] = 0.5 * r[[y, x]] + 127.0;
            g[[y, x]] *= 0.5;
            b[[y, x]] *= 0.5;
        }
    }
    if let Some(hz) = &scene.horizon {
        for (x, &h) in hz.iter().enumerate() {
            let y = (h + 0.5).round() as usize;
            if y < r.nrows() {
                r[[y, x]] = 0.0;
                g[[y, x]] = 255.0;
                b[[y, x]] = 0.0;
            }
        }
    }
    rocktrack_io::write_png_rgb(Path::new(&out), &RgbFrame::new(r, g, b)?)?;
    Ok(())
}
