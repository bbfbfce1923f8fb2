//! `rocktrack manifest`: the sequences of an archive, one JSON line each (issue 20), for
//! sharded batch runs (`assign_shards`) on a job array or a Dask cluster.

use std::path::PathBuf;

use clap::Args;

use crate::{Failure, Globals};

#[derive(Debug, Args)]
pub(crate) struct ManifestArgs {
    /// Root of the archive: MOTChallenge folders, folders of frames and `*.lst` image lists
    /// anywhere below it.
    root: PathBuf,
    /// Where to write the manifest (JSON Lines; default: standard output).
    #[arg(short, long)]
    output: Option<PathBuf>,
}

pub(crate) fn manifest(args: &ManifestArgs, g: &Globals) -> Result<(), Failure> {
    if !args.root.is_dir() {
        return Err(Failure::input(format!(
            "{}: not a folder (the archive root)",
            args.root.display()
        )));
    }
    if let Some(out) = &args.output {
        crate::guard::refuse_input_as_output(out, std::slice::from_ref(&args.root))?;
    }
    let entries = rocktrack_io::discover(&args.root)?;
    let text = rocktrack_io::manifest_to_string(&entries);
    match &args.output {
        Some(out) => {
            rocktrack_io::write_atomic(out, text.as_bytes())?;
            if !g.quiet {
                let frames: usize = entries.iter().map(|e| e.frames).sum();
                eprintln!(
                    "rocktrack: {} sequences, {frames} frames -> {}",
                    entries.len(),
                    out.display()
                );
            }
        }
        None => print!("{text}"),
    }
    Ok(())
}
