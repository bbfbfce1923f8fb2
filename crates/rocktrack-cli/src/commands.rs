//! The subcommands.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use rocktrack_core::FrameNumber;
use rocktrack_pipeline::{
    FileFrames, FrameSource, Pipeline, PipelineConfig, PipelineError, set_dotted,
};
use rocktrack_viz::{Canvas, Rgb, id_colour};

use crate::output::{CocoIds, FrameRows, format_for, frame_names, render as render_rows};
use crate::{
    EvalArgs, ExperimentArgs, Failure, Globals, PipelineArg, PresetArg, RenderArgs, RunArgs,
    SaliencyArgs, SynthArgs, TrainArgs,
};

/// `detect` and `track`.
pub(crate) fn detect(args: &RunArgs, g: &Globals, track: bool) -> Result<(), Failure> {
    if args.manifest.is_some() || args.shard.is_some() {
        return crate::archive::run_shard(args, g, track);
    }
    let mut named = Vec::new();
    if let Some(h) = args.tail_fraction {
        named.push(("shape.tail".to_string(), toml::Value::Float(h)));
    }
    if let Some(px) = args.gate_px {
        let mut t = toml::Table::new();
        t.insert("kind".into(), toml::Value::String("pixels".into()));
        t.insert("value".into(), toml::Value::Float(px));
        named.push(("centroid_tracker.gate".to_string(), toml::Value::Table(t)));
    }
    if let Some(c) = args.max_cost {
        named.push(("shape_tracker.max_cost".to_string(), toml::Value::Float(c)));
    }
    if let Some(crate::ParamPresetArg::AuthorsPort) = args.preset {
        named.push((
            "preset".to_string(),
            toml::Value::String("authors_port".into()),
        ));
    }
    for (key, path) in [("fused_model", &args.model), ("scene.mask", &args.mask)] {
        if let Some(path) = path {
            let abs = std::path::absolute(path).unwrap_or_else(|_| path.clone());
            named.push((
                key.to_string(),
                toml::Value::String(abs.display().to_string()),
            ));
        }
    }
    let (config, source) =
        pipeline_config(args.config.as_deref(), args.pipeline, &args.set, named)?;
    let pipeline = Pipeline::new(config, &source)?;
    let options = read_options(args.max_pixels)?;
    let input = input_frames(&args.input)?;
    let mut protected = input.protected();
    protected.extend(args.coco_gt.clone());
    crate::guard::refuse_input_as_output(&args.output, &protected)?;
    let out_format = format_for(&args.output, args.format, args.coco_gt.is_some());
    if args.coco_gt.is_some() && out_format != crate::OutFormat::Coco {
        return Err(Failure::input(
            "--coco-gt: applies only to --format coco (COCO image ids)",
        ));
    }
    let names = frame_names(&args.input, &input.frames);
    let coco_ids = CocoIds::new(args.coco_gt.as_deref(), &names)?;
    rocktrack_io::check_colour_kinds(&input.frames)?;
    let frames = FileFrames {
        paths: input.frames,
        options,
    };
    let bar = progress_bar(frames.len() as u64, g.quiet);
    let progress = |n: usize| bar.set_position(n as u64);
    let (results, mut timings) = if track {
        let run = pipeline.run(&frames, &progress)?;
        if run.n_capped_frames > 0 && !g.quiet {
            bar.suspend(|| {
                eprintln!(
                    "rocktrack: note: {} frames had more detections than shape_tracker.max_detections = {}; \
                     the smallest were given fresh ids without association",
                    run.n_capped_frames, pipeline.config().shape_tracker.max_detections
                )
            });
        }
        (run.frames, run.timings)
    } else {
        pipeline.detect_all(&frames, &progress)?
    };
    bar.finish_and_clear();
    let rows: Vec<FrameRows<'_>> = results
        .iter()
        .zip(&names)
        .enumerate()
        .map(|(i, (r, file))| FrameRows {
            frame: FrameNumber::from_index(i),
            file,
            detections: r.detections.as_slice(),
        })
        .collect();
    let t = std::time::Instant::now();
    let text = render_rows(&rows, out_format, &coco_ids);
    rocktrack_io::write_atomic(&args.output, text.as_bytes())?;
    if g.timings {
        // One write for the whole sequence, shared out over its frames.
        let per_frame = t.elapsed() / u32::try_from(rows.len().max(1)).unwrap_or(u32::MAX);
        for _ in 0..rows.len() {
            timings.record("write", per_frame);
        }
        eprint!("{}", timings.render());
    }
    Ok(())
}

/// The frames of an input, with the files and folders an output must not replace.
pub(crate) struct InputFrames {
    /// Frame files in order.
    pub frames: Vec<PathBuf>,
    /// The input itself, its image folder and (for a MOT folder) `gt/gt.txt` and
    /// `seqinfo.ini`.
    pub others: Vec<PathBuf>,
}

impl InputFrames {
    /// Every path an output must not be or hold.
    pub fn protected(&self) -> Vec<PathBuf> {
        self.others.iter().chain(&self.frames).cloned().collect()
    }
}

/// The frames of an input: an image, a `*.lst` image list, a directory of frames, or a MOT
/// sequence folder (whose `seqinfo.ini`, when present, names the image folder and must count
/// the frames present).
fn input_frames(input: &Path) -> Result<InputFrames, Failure> {
    match std::fs::metadata(input) {
        Err(e) if std::fs::symlink_metadata(input).is_ok() => {
            return Err(Failure::input(format!(
                "{}: cannot follow the symlink: {e}",
                input.display()
            )));
        }
        Err(_) => {
            return Err(Failure::input(format!(
                "{}: no such file or directory",
                input.display()
            )));
        }
        Ok(m) if m.is_file() && input.extension().is_some_and(|e| e == "lst") => {
            return Ok(InputFrames {
                frames: rocktrack_io::read_image_list(input)?,
                others: vec![input.to_path_buf()],
            });
        }
        Ok(m) if m.is_file() => {
            return Ok(InputFrames {
                frames: vec![input.to_path_buf()],
                others: Vec::new(),
            });
        }
        Ok(_) => {}
    }
    let seq = rocktrack_io::Sequence::open(input)?;
    let mut others = vec![input.to_path_buf()];
    if let Some(parent) = seq.frame_paths.first().and_then(|p| p.parent()) {
        others.push(parent.to_path_buf());
    }
    others.push(input.join("gt").join("gt.txt"));
    others.push(input.join("seqinfo.ini"));
    Ok(InputFrames {
        frames: seq.frame_paths,
        others,
    })
}

/// Read options with an optional `--max-pixels` (at least 1).
fn read_options(max_pixels: Option<u64>) -> Result<rocktrack_io::ReadOptions, Failure> {
    let mut options = rocktrack_io::ReadOptions::default();
    if let Some(n) = max_pixels {
        if n == 0 {
            return Err(Failure::input(
                "--max-pixels 0: must be at least 1 (pixels per decoded image)",
            ));
        }
        options.max_pixels = n;
    }
    Ok(options)
}

/// Builds the pipeline config: the file (if any), then `--pipeline`, named flags and `--set`.
fn pipeline_config(
    file: Option<&Path>,
    pipeline: Option<PipelineArg>,
    set: &[String],
    named: Vec<(String, toml::Value)>,
) -> Result<(PipelineConfig, PathBuf), Failure> {
    let cli = PathBuf::from("<command line>");
    let (mut table, source) = match file {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                Failure::input(format!("{}: cannot read config: {e}", path.display()))
            })?;
            // Parse once as a config so schema errors carry the file's line numbers.
            PipelineConfig::from_toml_str(&text, path)?;
            let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
                Failure::input(format!("{}: {}", path.display(), e.message()))
            })?;
            (table, path.to_path_buf())
        }
        None => (toml::Table::new(), cli.clone()),
    };
    if let Some(p) = pipeline {
        let name = match p {
            PipelineArg::Saliency => "saliency",
            PipelineArg::Shape => "shape",
            PipelineArg::Fused => "fused",
        };
        table.insert("detector".into(), toml::Value::String(name.into()));
    }
    let mut overrides = named;
    for item in set {
        let (key, value) = item
            .split_once('=')
            .ok_or_else(|| Failure::input(format!("--set {item}: expected KEY=VALUE")))?;
        overrides.push((key.trim().to_string(), parse_value(value.trim())));
    }
    let had_overrides = !overrides.is_empty();
    for (key, value) in overrides {
        let shown = format!("{key}={value}");
        set_dotted(&mut table, &key, value, &cli)?;
        // Check after each override, so an error names the flag that caused it rather than a
        // position in text the user never wrote.
        let text = toml::to_string(&table).map_err(Failure::internal)?;
        if let Err(e) = PipelineConfig::from_toml_str(&text, &cli) {
            let message = match e {
                PipelineError::Config { message, .. } | PipelineError::Invalid { message, .. } => {
                    message
                }
                other => other.to_string(),
            };
            return Err(Failure::input(format!(
                "<command line>: {}: {}",
                cut(&shown, 80),
                cut(&message, 300)
            )));
        }
    }
    let text = toml::to_string(&table).map_err(Failure::internal)?;
    let origin = if had_overrides { cli } else { source.clone() };
    let config = PipelineConfig::from_toml_str(&text, &origin)?;
    Ok((config, source))
}

/// `text` cut to at most `max` characters (with `…` when cut): long fields never flood a
/// one-line message.
pub(crate) fn cut(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        text.to_string()
    } else {
        let head: String = text.chars().take(max).collect();
        format!("{head}… ({} bytes)", text.len())
    }
}

/// A `--set` value: TOML if it parses as a value, else a bare string.
fn parse_value(text: &str) -> toml::Value {
    format!("v = {text}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(text.to_string()))
}

fn progress_bar(len: u64, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    if let Ok(style) =
        ProgressStyle::with_template("{spinner} {msg} [{bar:40}] {pos}/{len} frames ({eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// `eval`.
pub(crate) fn eval(args: &EvalArgs) -> Result<(), Failure> {
    if let Some(path) = &args.output {
        let mut inputs = vec![args.gt.clone(), args.pred.clone()];
        inputs.extend(crate::labels::eval_input_files(
            &args.gt,
            &args.pred,
            args.gt_format,
        )?);
        crate::guard::refuse_input_as_output(path, &inputs)?;
    }
    let report = crate::evaluate::run(args)?;
    // Write first, so a failed write does not print a report and then fail.
    if let Some(path) = &args.output {
        rocktrack_io::write_atomic(path, report.as_bytes())?;
    }
    // A reader that went away (`| head`) is not an error; `print!` would panic on it.
    let mut stdout = std::io::stdout().lock();
    match std::io::Write::write_all(&mut stdout, report.as_bytes())
        .and_then(|()| std::io::Write::flush(&mut stdout))
    {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(Failure::input(format!(
            "cannot write the report to standard output: {e}"
        ))),
        _ => Ok(()),
    }
}

/// `saliency`: the paper's Fig. 2 and 3 for one image.
pub(crate) fn saliency(args: &SaliencyArgs) -> Result<(), Failure> {
    let named = vec![(
        "detector".to_string(),
        toml::Value::String("saliency".into()),
    )];
    let (config, source) = pipeline_config(args.config.as_deref(), None, &args.set, named)?;
    let mut params = config.saliency.clone();
    params.keep_feature_maps = false;
    let detector =
        rocktrack_saliency::SaliencyDetector::new(params).map_err(|e| PipelineError::Invalid {
            path: source,
            message: format!("saliency: {e}"),
        })?;
    let options = read_options(args.max_pixels)?;
    crate::guard::refuse_input_as_output(&args.output, std::slice::from_ref(&args.image))?;
    let out = rocktrack_io::OutputDir::create(&args.output, args.force)?;
    let frame = rocktrack_io::read_frame(&args.image, &options)?;
    let det = detector.detect(&frame);
    let base = Canvas::from_rgb_frame(&frame.to_rgb());
    let mut files: Vec<(&str, Canvas)> = Vec::new();
    let mut heat = base.clone();
    heat.overlay_heat(det.result.saliency.view(), 0.55);
    files.push(("saliency_overlay.png", heat));
    files.push((
        "saliency_map.png",
        Canvas::from_plane_heat(det.result.saliency.view()),
    ));
    files.push((
        "conspicuity_intensity.png",
        Canvas::from_plane_grey(det.result.intensity.view()),
    ));
    if let Some(c) = &det.result.colour {
        files.push(("conspicuity_colour.png", Canvas::from_plane_grey(c.view())));
    }
    files.push((
        "conspicuity_orientation.png",
        Canvas::from_plane_grey(det.result.orientation.view()),
    ));
    files.push(("roi_mask.png", Canvas::from_mask(det.rois.mask.view())));
    let mut rois = base;
    for (i, d) in det.rois.detections.iter().enumerate() {
        rois.draw_labelled_box(&d.bbox, &format!("{}", i + 1), Rgb(255, 60, 60));
    }
    files.push(("rois.png", rois));
    for (name, canvas) in files {
        rocktrack_io::write_png_rgb(&out.path().join(name), &canvas.to_rgb_frame())?;
    }
    out.commit()?;
    println!(
        "otsu level {}, {} ROIs, map {}x{}",
        det.rois.level,
        det.rois.detections.len(),
        det.result.saliency.ncols(),
        det.result.saliency.nrows()
    );
    Ok(())
}

/// `render`: boxes and track ids over every frame (the paper's Fig. 6).
pub(crate) fn render(args: &RenderArgs, g: &Globals) -> Result<(), Failure> {
    let options = read_options(args.max_pixels)?;
    let input = input_frames(&args.input)?;
    let (pred, gt) = crate::labels::for_render(
        &args.pred,
        args.pred_format,
        args.gt.as_deref(),
        args.gt_format,
        &frame_names(&args.input, &input.frames),
    )?;
    let mut protected = input.protected();
    protected.push(args.pred.clone());
    protected.extend(args.gt.clone());
    crate::guard::refuse_input_as_output(&args.output, &protected)?;
    let out = rocktrack_io::OutputDir::create(&args.output, args.force)?;
    let paths = input.frames;
    let bar = progress_bar(paths.len() as u64, g.quiet);
    // Boxes by frame number, looked up once per frame.
    let by_frame = |labels: Vec<rocktrack_core::FrameLabels>| {
        labels
            .into_iter()
            .map(|f| (f.frame, f.boxes))
            .collect::<std::collections::BTreeMap<_, _>>()
    };
    let (gt, pred) = (by_frame(gt), by_frame(pred));
    let none = Vec::new();
    rocktrack_pipeline::par_try_map(paths.len(), |i| -> Result<(), Failure> {
        let n = FrameNumber::from_index(i);
        let frame = rocktrack_io::read_frame(&paths[i], &options)?;
        let mut canvas = Canvas::from_rgb_frame(&frame.to_rgb());
        for b in gt.get(&n).unwrap_or(&none) {
            canvas.draw_labelled_box(&b.bbox, "", Rgb(255, 255, 255));
        }
        for b in pred.get(&n).unwrap_or(&none) {
            // Untracked detections (id -1, detect's output) carry no id to show.
            let label = if rocktrack_io::is_untracked(b.id) {
                String::new()
            } else {
                b.id.0.to_string()
            };
            canvas.draw_labelled_box(&b.bbox, &label, id_colour(b.id));
        }
        let file = out.path().join(format!("{:06}.png", n.get()));
        rocktrack_io::write_png_rgb(&file, &canvas.to_rgb_frame())?;
        bar.inc(1);
        Ok(())
    })?;
    out.commit()?;
    bar.finish_and_clear();
    Ok(())
}

/// `synth`: a synthetic sequence in the MOTChallenge layout.
pub(crate) fn synth(args: &SynthArgs, g: &Globals) -> Result<(), Failure> {
    let preset = match args.preset {
        PresetArg::Lab => rocktrack_synth::Preset::Lab,
        PresetArg::Pangu => rocktrack_synth::Preset::Pangu,
        PresetArg::Seeker => rocktrack_synth::Preset::Seeker,
    };
    let mut params = preset.params();
    if let Some(path) = &args.params {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Failure::input(format!("{}: cannot read: {e}", path.display())))?;
        params = params
            .with_overrides(&text)
            .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    }
    let n = args.frames.unwrap_or(params.image.n_frames);
    let max = rocktrack_pipeline::MAX_SYNTH_FRAMES;
    if !(1..=max).contains(&n) {
        return Err(Failure::input(format!(
            "--frames {n}: must be in 1..={max}"
        )));
    }
    // Every parameter is checked (and the output folder claimed) before rendering starts.
    let mut checked = params.clone();
    checked.image.n_frames = checked.image.n_frames.max(n);
    checked.validate().map_err(Failure::input)?;
    let bar = progress_bar(n as u64, g.quiet);
    let summary = rocktrack_pipeline::stream_synthetic(
        &args.output,
        args.force,
        preset.name(),
        &params,
        args.seed,
        n,
        &|k| bar.set_position(k as u64),
    )?;
    bar.finish_and_clear();
    println!(
        "{} frames, {} annotated boxes -> {}",
        summary.n_frames,
        summary.n_boxes,
        args.output.display()
    );
    Ok(())
}

/// `experiment`: run experiments, print the tables, optionally write the report.
pub(crate) fn experiment(args: &ExperimentArgs, g: &Globals) -> Result<(), Failure> {
    let mut files = Vec::new();
    for p in &args.paths {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| Failure::input(format!("{}: {e}", p.display())))?
                .flatten()
                .map(|e| e.path())
                .filter(|f| f.extension().is_some_and(|e| e == "toml"))
                .collect();
            found.sort();
            if found.is_empty() {
                return Err(Failure::input(format!(
                    "{}: no experiment files (*.toml) in this folder",
                    p.display()
                )));
            }
            files.extend(found);
        } else if p.exists() {
            files.push(p.clone());
        } else {
            return Err(Failure::input(format!(
                "{}: no such file or directory",
                p.display()
            )));
        }
    }
    if args.max_frames == Some(0) {
        return Err(Failure::input(
            "--max-frames 0: must be at least 1 (frames per dataset)",
        ));
    }
    let cache = args
        .cache
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/rocktrack-cache"));
    // Parse every file before running any, so a typo in the last one fails at once.
    let mut experiments = Vec::with_capacity(files.len());
    for file in &files {
        experiments.push(rocktrack_pipeline::Experiment::from_file(file)?);
    }
    let report = match &args.report {
        Some(dir) => {
            let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
            if abs(&cache).starts_with(abs(dir)) {
                return Err(Failure::input(format!(
                    "--cache {} is inside --report {}: the report folder is replaced whole; \
                     put the cache elsewhere",
                    cache.display(),
                    dir.display()
                )));
            }
            let mut inputs = args.paths.clone();
            inputs.push(cache.clone());
            crate::guard::refuse_input_as_output(dir, &inputs)?;
            Some(rocktrack_io::OutputDir::create(dir, args.force)?)
        }
        None => None,
    };
    let ctx = rocktrack_pipeline::RunContext {
        cache_dir: cache,
        max_frames: args.max_frames,
        sweeps: true,
    };
    let mut results = Vec::new();
    for exp in experiments {
        if !g.quiet {
            eprintln!("rocktrack: running {}", exp.name);
        }
        let t = std::time::Instant::now();
        let result = rocktrack_pipeline::run_experiment(&exp, &ctx)?;
        if !g.quiet {
            eprintln!(
                "rocktrack: {} done in {:.1} s ({} frames)",
                exp.name,
                t.elapsed().as_secs_f64(),
                result.n_frames
            );
        }
        if g.timings {
            eprint!("{}", result.timings.render());
        }
        results.push((exp, result));
    }
    print!("{}", rocktrack_pipeline::render_tables(&results));
    if let Some(out) = report {
        rocktrack_pipeline::write_report(&results, out.path(), &ctx)?;
        let path = out.dest().join("REPORT.md");
        out.commit()?;
        println!("report: {}", path.display());
    }
    Ok(())
}

/// `train`: the fused detector's verifier.
pub(crate) fn train(args: &TrainArgs, g: &Globals) -> Result<(), Failure> {
    use rocktrack_pipeline::train::{TrainSpec, train};
    let spec = TrainSpec::from_file(&args.spec)?;
    let cache = args
        .cache
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/rocktrack-cache"));
    let quiet = g.quiet;
    let say = |line: &str| {
        if !quiet {
            eprintln!("{line}");
        }
    };
    let outcome = train(&spec, &args.spec, &cache, &say)?;
    let report = rocktrack_pipeline::train::render_report(&spec, &outcome);
    if let Some(path) = &args.report {
        rocktrack_io::write_atomic(path, report.as_bytes())?;
    }
    if let Some(path) = &args.output {
        rocktrack_io::write_atomic(path, (outcome.model.to_json() + "\n").as_bytes())?;
    }
    print!("{report}");
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_values_parse_as_toml_or_string() {
        assert_eq!(parse_value("3"), toml::Value::Integer(3));
        assert_eq!(parse_value("0.5"), toml::Value::Float(0.5));
        assert_eq!(parse_value("\"x\""), toml::Value::String("x".into()));
        assert_eq!(parse_value("greedy"), toml::Value::String("greedy".into()));
    }
}
