//! Rendering synthetic sequences and writing them in the MOTChallenge layout.

use std::path::Path;

use rayon::prelude::*;

use rocktrack_core::{FrameLabels, RgbFrame};
use rocktrack_synth::{Scene, SceneParams};

use crate::PipelineError;

/// The most frames a synthetic sequence may have (the bound of `image.n_frames`).
pub const MAX_SYNTH_FRAMES: usize = 100_000;

/// A rendered synthetic sequence.
#[derive(Debug, Clone)]
pub struct RenderedSequence {
    /// Frames.
    pub frames: Vec<RgbFrame>,
    /// Ground truth per frame.
    pub gt: Vec<FrameLabels>,
}

/// What [`stream_synthetic`] wrote.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SynthSummary {
    /// Frames written.
    pub n_frames: usize,
    /// Annotated boxes over all frames.
    pub n_boxes: usize,
}

/// Renders `n` frames of the scene `params` with `seed`, in parallel; `progress` gets the
/// number of frames done. Identical output on any thread count. Holds the whole sequence in
/// memory: to write a sequence to disk use [`stream_synthetic`], whose memory does not grow
/// with `n`.
///
/// The scene's trajectory covers `max(n, params.image.n_frames)` frames: asking for fewer
/// frames than the parameters' renders the first `n` of the same scene.
///
/// # Errors
/// [`PipelineError::Invalid`] for invalid scene parameters or `n` outside
/// `1..=`[`MAX_SYNTH_FRAMES`].
pub fn render_synthetic(
    params: &SceneParams,
    seed: u64,
    n: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<RenderedSequence, PipelineError> {
    let scene = scene_for(params, seed, n)?;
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

/// Renders `n` frames and writes them to the sequence folder `dir` as they are rendered
/// (a few frames per worker thread in memory at a time), in the layout of
/// [`write_synthetic`]. The folder is written atomically ([`rocktrack_io::OutputDir`]): into
/// a sibling temporary folder renamed into place at the end, refusing an existing `dir`
/// unless `force` (which replaces it whole) and a concurrent writer. Every parameter is
/// checked before anything is rendered. Output is byte-identical to
/// [`render_synthetic`] + [`write_synthetic`] on any thread count.
///
/// # Errors
/// As [`render_synthetic`]; IO errors naming the file or folder.
pub fn stream_synthetic(
    dir: &Path,
    force: bool,
    name: &str,
    params: &SceneParams,
    seed: u64,
    n: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SynthSummary, PipelineError> {
    check_frames(n)?;
    params
        .validate()
        .map_err(|e| PipelineError::invalid(Path::new("<scene>"), e))?;
    let out = rocktrack_io::OutputDir::create(dir, force)?;
    write_stream(out, name, params, seed, n, progress)
}

/// As [`stream_synthetic`] for a shared cache entry: waits for a concurrent writer of `dir`
/// (another thread or process) instead of refusing, and renders nothing when `is_complete`
/// holds once the lock is held (that writer produced it); replaces an incomplete `dir`.
pub(crate) fn stream_synthetic_cached(
    dir: &Path,
    is_complete: impl Fn(&Path) -> bool,
    name: &str,
    params: &SceneParams,
    seed: u64,
    n: usize,
) -> Result<(), PipelineError> {
    check_frames(n)?;
    let out = rocktrack_io::OutputDir::create_waiting(dir, true)?;
    if is_complete(dir) {
        return Ok(());
    }
    write_stream(out, name, params, seed, n, &|_| {})?;
    Ok(())
}

fn write_stream(
    out: rocktrack_io::OutputDir,
    name: &str,
    params: &SceneParams,
    seed: u64,
    n: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SynthSummary, PipelineError> {
    let scene = scene_for(params, seed, n)?;
    let info = rocktrack_io::SeqInfo::new(name, params.image.fps, n, (0, 0));
    let mut writer =
        rocktrack_io::MotSequenceWriter::create(out.path(), &info, rocktrack_io::BitDepth::Eight)?;
    let batch = (rayon::current_num_threads() * 2).max(2);
    let mut gt = Vec::with_capacity(n);
    let mut n_boxes = 0;
    for start in (0..n).step_by(batch) {
        let end = (start + batch).min(n);
        let rendered: Vec<_> = (start..end)
            .into_par_iter()
            .map(|i| scene.render_frame(i))
            .collect();
        for r in rendered {
            writer.push(&r.image)?;
            n_boxes += r.gt.boxes.len();
            gt.push(r.gt);
        }
        progress(end);
    }
    writer.finish(Some(&gt))?;
    rocktrack_io::write_atomic(
        &out.path().join("scene.toml"),
        params.to_toml_string().as_bytes(),
    )?;
    out.commit()?;
    Ok(SynthSummary {
        n_frames: n,
        n_boxes,
    })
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

/// `n` is a valid frame count.
fn check_frames(n: usize) -> Result<(), PipelineError> {
    if (1..=MAX_SYNTH_FRAMES).contains(&n) {
        Ok(())
    } else {
        Err(PipelineError::invalid(
            Path::new("<scene>"),
            format!("frame count {n} must be in 1..={MAX_SYNTH_FRAMES}"),
        ))
    }
}

/// The scene whose trajectory covers `max(n, params.image.n_frames)` frames (fewer frames than
/// the parameters' keep the parameters' scene, so a short run renders a prefix of the long
/// one).
fn scene_for(params: &SceneParams, seed: u64, n: usize) -> Result<Scene, PipelineError> {
    check_frames(n)?;
    let mut p = params.clone();
    p.image.n_frames = p.image.n_frames.max(n);
    Scene::generate(&p, seed).map_err(|e| PipelineError::invalid(Path::new("<scene>"), e))
}
