//! The subcommands.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use rocktrack_core::FrameNumber;
use rocktrack_pipeline::{FrameSource, Pipeline, PipelineConfig, PipelineError, set_dotted};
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
    let (config, source) = run_config(args)?;
    crate::applies::check_run(args, &config, track)?;
    let pipeline = Pipeline::new(config, &source)?;
    let options = read_options(args.max_pixels)?;
    let stretch = crate::stretch::parse(args.stretch.as_deref())?;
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
    let frames = crate::stretch::StretchedFiles {
        paths: input.frames,
        options,
        stretch,
        low: crate::stretch::LowRange::default(),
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
    if let Some(w) = frames.low.warning(frames.len()) {
        eprintln!("{w}");
    }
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
    if !g.quiet {
        println!("{}", run_summary(&results, track, &args.output));
    }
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

/// The pipeline config of `detect`/`track`: the config file, `--pipeline`, the named flags
/// (`--tail-fraction`, `--gate-px`, ...) and `--set`, with the path relative paths resolve
/// against.
pub(crate) fn run_config(args: &RunArgs) -> Result<(PipelineConfig, PathBuf), Failure> {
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
    pipeline_config(args.config.as_deref(), args.pipeline, &args.set, named)
}

/// `N frames, M detections[, K tracks] -> OUT`: what `detect` and `track` print on success.
fn run_summary(results: &[rocktrack_pipeline::FrameResult], track: bool, output: &Path) -> String {
    let detections: usize = results.iter().map(|r| r.detections.len()).sum();
    let tracks = if track {
        let ids: std::collections::BTreeSet<_> = results
            .iter()
            .flat_map(|r| r.detections.iter().filter_map(|d| d.track_id))
            .collect();
        format!(", {} tracks", ids.len())
    } else {
        String::new()
    };
    format!(
        "{} frames, {detections} detections{tracks} -> {}",
        results.len(),
        output.display()
    )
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
pub(crate) fn eval(args: &EvalArgs, g: &Globals) -> Result<(), Failure> {
    crate::eval_options::refuse_inapplicable(args, g)?;
    if let Some(path) = &args.output {
        let mut inputs = vec![args.gt.clone(), args.pred.clone()];
        match args.manifest.as_deref() {
            Some(manifest) => {
                for (_, gt, pred) in
                    crate::archive::eval_pairs(Some(manifest), &args.gt, &args.pred, false)?
                {
                    inputs.push(gt);
                    inputs.push(pred);
                }
            }
            None => inputs.extend(crate::labels::eval_input_files(
                &args.gt,
                &args.pred,
                args.gt_format,
            )?),
        }
        crate::guard::refuse_input_as_output(path, &inputs)?;
    }
    let report = crate::evaluate::run(args, g.quiet)?;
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
pub(crate) fn saliency(args: &SaliencyArgs, g: &Globals) -> Result<(), Failure> {
    crate::applies::check_saliency_set(&args.set)?;
    if let Some(item) = args.set.iter().find(|i| {
        i.split('=')
            .next()
            .is_some_and(|k| k.trim() == "saliency.keep_feature_maps")
    }) {
        return Err(Failure::input(format!(
            "--set {item}: `rocktrack saliency` writes no feature maps, so keeping them changes nothing"
        )));
    }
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
    let stretch = crate::stretch::parse(args.stretch.as_deref())?;
    crate::guard::refuse_input_as_output(&args.output, std::slice::from_ref(&args.image))?;
    let source = crate::stretch::StretchedFiles {
        paths: vec![args.image.clone()],
        options,
        stretch,
        low: crate::stretch::LowRange::default(),
    };
    let frame = source.read(0)?;
    if let Some(w) = source.low.warning(1) {
        eprintln!("{w}");
    }
    let out = rocktrack_io::OutputDir::create(&args.output, args.force)?;
    let det = detector.detect(&frame);
    let base = Canvas::from_rgb_frame(&frame.to_rgb());
    for (name, canvas) in crate::figures::saliency_figures(&base, &det) {
        rocktrack_io::write_png_rgb(&out.path().join(name), &canvas.to_rgb_frame())?;
    }
    if args.npy {
        for (name, bytes) in crate::figures::saliency_arrays(&det) {
            rocktrack_io::write_atomic(&out.path().join(name), &bytes)?;
        }
    }
    out.commit()?;
    if !g.quiet {
        println!(
            "otsu level {}, {} ROIs, map {}x{}",
            det.rois.level,
            det.rois.detections.len(),
            det.result.saliency.ncols(),
            det.result.saliency.nrows()
        );
    }
    Ok(())
}

/// `render`: boxes and track ids over every frame (the paper's Fig. 6).
pub(crate) fn render(args: &RenderArgs, g: &Globals) -> Result<(), Failure> {
    let options = read_options(args.max_pixels)?;
    let stretch = crate::stretch::parse(args.stretch.as_deref())?;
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
    let source = crate::stretch::StretchedFiles {
        paths: paths.clone(),
        options,
        stretch,
        low: crate::stretch::LowRange::default(),
    };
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
        let frame = source.read(i)?;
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
    if let Some(w) = source.low.warning(paths.len()) {
        eprintln!("{w}");
    }
    if !g.quiet {
        println!(
            "{} frames, {} boxes drawn -> {}",
            paths.len(),
            pred.values().map(Vec::len).sum::<usize>() + gt.values().map(Vec::len).sum::<usize>(),
            args.output.display()
        );
    }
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
    if !g.quiet {
        println!(
            "{} frames, {} annotated boxes -> {}",
            summary.n_frames,
            summary.n_boxes,
            args.output.display()
        );
    }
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
    if args.force && args.report.is_none() {
        return Err(Failure::input(
            "--force: replaces the --report folder, and no --report is given",
        ));
    }
    let cache = args
        .cache
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/rocktrack-cache"));
    // Parse every file before running any, so a typo in the last one fails at once.
    let mut overrides = Vec::with_capacity(args.set.len());
    for item in &args.set {
        let (key, value) = item
            .split_once('=')
            .ok_or_else(|| Failure::input(format!("--set {item}: expected KEY=VALUE")))?;
        overrides.push((key.trim().to_string(), parse_value(value.trim())));
    }
    let mut experiments = Vec::with_capacity(files.len());
    for file in &files {
        let mut exp = rocktrack_pipeline::Experiment::from_file(file)?;
        for (key, value) in &overrides {
            if key == "sweep" || key.starts_with("sweep.") {
                return Err(Failure::input(format!(
                    "--set {key}: sweeps are not set from the command line (use --no-sweep, or edit [sweep])"
                )));
            }
            exp = exp.with_override(key, value.clone())?;
        }
        experiments.push(exp);
    }
    let sweeps = !args.no_sweep;
    if (args.no_sweep || args.sweep) && experiments.iter().all(|e| e.spec.sweep.is_none()) {
        return Err(Failure::input(format!(
            "--{}: none of the experiments has a [sweep]",
            if args.no_sweep { "no-sweep" } else { "sweep" }
        )));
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
        sweeps,
    };
    let show = !g.quiet && (args.progress || std::io::stderr().is_terminal());
    let n = experiments.len();
    let mut results = Vec::new();
    for (k, exp) in experiments.into_iter().enumerate() {
        let t = std::time::Instant::now();
        let bar = experiment_bar(show, &format!("[{}/{n}] {}", k + 1, exp.name));
        let result = rocktrack_pipeline::run_experiment_with_progress(&exp, &ctx, &|p| {
            bar.set_length((p.frames * p.runs) as u64);
            bar.set_position((p.run * p.frames + p.frames_done) as u64);
        })?;
        bar.finish_and_clear();
        if show {
            eprintln!(
                "rocktrack: {}",
                experiment_summary(k, n, &exp, &result, t.elapsed())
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

/// A progress bar for one experiment on stderr (hidden unless `show`; indicatif draws it only
/// when stderr is a terminal).
fn experiment_bar(show: bool, name: &str) -> ProgressBar {
    if !show {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(name.to_string());
    bar
}

/// The line printed when experiment `k` of `n` is done: its runs, frames, time and headline
/// scores.
fn experiment_summary(
    k: usize,
    n: usize,
    exp: &rocktrack_pipeline::Experiment,
    result: &rocktrack_pipeline::ExperimentResult,
    elapsed: std::time::Duration,
) -> String {
    let num = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.3}"));
    let sweep = match result.sweep.len() {
        0 => String::new(),
        s => format!(" + {s} sweep runs"),
    };
    format!(
        "[{}/{n}] {}: {} frames{sweep}, N-MODA {} MOTA {} TPR {} in {:.1} s",
        k + 1,
        exp.name,
        result.n_frames,
        num(result.scores.n_moda),
        num(result.scores.mota),
        num(result.scores.tpr),
        elapsed.as_secs_f64()
    )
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
