//! Rendering synthetic sequences and writing them in the MOTChallenge layout.

use std::path::Path;

use rayon::prelude::*;

use rocktrack_core::{FrameLabels, RgbFrame};
use rocktrack_synth::{Scene, SceneParams};

use crate::PipelineError;

/// A rendered synthetic sequence.
#[derive(Debug, Clone)]
pub struct RenderedSequence {
    /// Frames.
    pub frames: Vec<RgbFrame>,
    /// Ground truth per frame.
    pub gt: Vec<FrameLabels>,
}

/// Renders `n` frames of the scene `params` with `seed`, in parallel; `progress` gets the
/// number of frames done. Identical output on any thread count.
///
/// # Errors
/// [`PipelineError::Invalid`] for invalid scene parameters.
pub fn render_synthetic(
    params: &SceneParams,
    seed: u64,
    n: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<RenderedSequence, PipelineError> {
    let scene = Scene::generate(params, seed)
        .map_err(|e| PipelineError::invalid(Path::new("<scene>"), e))?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rendered: Vec<_> = (0..n)
        .into_par_iter()
        .map(|i| {
            let r = scene.render_frame(i);
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
            r
        })
        .collect();
    let (frames, gt) = rendered.into_iter().map(|r| (r.image, r.gt)).unzip();
    Ok(RenderedSequence { frames, gt })
}

/// Writes `seq` to `dir` in the MOTChallenge layout (`img1/000001.png`, `gt/gt.txt`,
/// `seqinfo.ini`) with the full parameter set beside it (`scene.toml`).
///
/// # Errors
/// IO errors naming the file.
pub fn write_synthetic(
    dir: &Path,
    name: &str,
    params: &SceneParams,
    seq: &RenderedSequence,
) -> Result<(), PipelineError> {
    let (h, w) = seq.frames.first().map_or((0, 0), RgbFrame::dim);
    let info = rocktrack_io::SeqInfo::new(name, params.image.fps, seq.frames.len(), (h, w));
    rocktrack_io::write_mot_sequence(dir, &info, seq.frames.iter(), &seq.gt)?;
    rocktrack_io::write_atomic(&dir.join("scene.toml"), params.to_toml_string().as_bytes())?;
    Ok(())
}
