//! Renders the three presets, reports timing and box statistics, and writes contact sheets.
//!
//! `cargo run --release -p rocktrack-synth --example synth_preview -- [OUT_DIR] [SEED] [PRESET...]`
//!
//! Writes `OUT_DIR/<preset>.jpg` (default `docs/synth`); with `--frames`, also the sheet as
//! PNG and every 10th rendered frame as `OUT_DIR/<preset>_NNNNNN.png`; with `--mot`, the
//! whole sequence as a MOTChallenge folder `OUT_DIR/<preset>/` (`img1/`, `gt/gt.txt`,
//! `seqinfo.ini`) with the generating parameters in `params.toml` beside it.
//! `--every=N` renders only every N-th frame (for quick looks).

use std::path::PathBuf;
use std::time::Instant;

use rocktrack_io::{BitDepth, SeqInfo, write_atomic, write_frame, write_mot_sequence};
use rocktrack_synth::{Preset, Scene, contact_sheet};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let frames = args.iter().any(|a| a == "--frames");
    let mot = args.iter().any(|a| a == "--mot");
    let every: usize = args
        .iter()
        .find_map(|a| a.strip_prefix("--every="))
        .map_or(Ok(1), str::parse)?;
    let positional: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let out = PathBuf::from(positional.first().map_or("docs/synth", |s| s.as_str()));
    let seed: u64 = positional.get(1).map_or(Ok(1), |s| s.parse())?;
    let presets: Vec<Preset> = if positional.len() > 2 {
        positional[2..]
            .iter()
            .map(|s| Preset::from_name(s))
            .collect::<Result<_, _>>()?
    } else {
        Preset::ALL.to_vec()
    };
    std::fs::create_dir_all(&out)?;
    let total = Instant::now();
    let mut n_total = 0;
    for preset in presets {
        let params = preset.params();
        let t0 = Instant::now();
        let scene = Scene::generate(&params, seed)?;
        let t_gen = t0.elapsed().as_secs_f64();
        let seq = if every <= 1 {
            scene.render_sequence()
        } else {
            use rayon::prelude::*;
            let idx: Vec<usize> = (0..scene.n_frames()).step_by(every).collect();
            let rendered: Vec<_> = idx.par_iter().map(|&i| scene.render_frame(i)).collect();
            let mut seq = scene.render_frames(0..0).into_iter().fold(
                rocktrack_synth::SyntheticSequence {
                    name: params.name.clone(),
                    fps: params.image.fps,
                    frames: vec![],
                    labels: vec![],
                    visibility: vec![],
                    params_toml: String::new(),
                },
                |s, _| s,
            );
            for f in rendered {
                seq.frames.push(f.image);
                seq.labels.push(f.gt);
                seq.visibility.push(f.visibility);
            }
            seq
        };
        let t_all = t0.elapsed().as_secs_f64();
        n_total += seq.frames.len();
        let counts: Vec<usize> = seq.labels.iter().map(|l| l.boxes.len()).collect();
        let max = counts.iter().max().copied().unwrap_or(0);
        let empty = counts.iter().filter(|&&c| c == 0).count();
        let ids: std::collections::BTreeSet<u64> = seq
            .labels
            .iter()
            .flat_map(|l| l.boxes.iter().map(|b| b.id.0))
            .collect();
        let mut areas: Vec<f64> = seq
            .labels
            .iter()
            .flat_map(|l| l.boxes.iter().map(|b| b.bbox.area()))
            .collect();
        areas.sort_by(f64::total_cmp);
        let q = |f: f64| {
            areas
                .get((f * (areas.len().max(1) - 1) as f64) as usize)
                .copied()
                .unwrap_or(0.0)
        };
        println!(
            "{:>6}: box area px p10 {:.0} median {:.0} p90 {:.0} (n {})",
            preset.name(),
            q(0.1),
            q(0.5),
            q(0.9),
            areas.len()
        );
        println!(
            "{:>6}: {} frames {}x{}: generate {:.2} s, total {:.2} s ({:.1} ms/frame); rocks {}, distinct annotated {}, boxes/frame mean {:.2} max {} empty frames {}",
            preset.name(),
            seq.frames.len(),
            params.image.width,
            params.image.height,
            t_gen,
            t_all,
            1000.0 * (t_all - t_gen) / seq.frames.len() as f64,
            scene.n_rocks(),
            ids.len(),
            seq.mean_boxes_per_frame(),
            max,
            empty
        );
        let sheet = contact_sheet(&seq, 9, 256);
        write_frame(
            &out.join(format!("{}.jpg", preset.name())),
            &sheet,
            BitDepth::Eight,
        )?;
        if frames {
            write_frame(
                &out.join(format!("{}.png", preset.name())),
                &sheet,
                BitDepth::Eight,
            )?;
        }
        if mot {
            let dir = out.join(preset.name());
            let info = SeqInfo::new(&seq.name, seq.fps, seq.frames.len(), seq.dim());
            write_mot_sequence(&dir, &info, &seq.frames, &seq.labels)?;
            write_atomic(&dir.join("params.toml"), seq.params_toml.as_bytes())?;
        }
        if frames {
            for (i, f) in seq.frames.iter().enumerate().step_by(10) {
                write_frame(
                    &out.join(format!("{}_{:06}.png", preset.name(), i + 1)),
                    f,
                    BitDepth::Eight,
                )?;
            }
        }
    }
    println!(
        "all: {} frames in {:.2} s",
        n_total,
        total.elapsed().as_secs_f64()
    );
    Ok(())
}
