//! Archive runs from Python (`rocktrack.dask`): a manifest's entries, the check of a
//! sequence's files against its entry, `.done` records and the output protocol of the command
//! line's `--manifest` runs ([`rocktrack_io::SequenceOutput`]), so that a Dask run writes
//! exactly the files a `rocktrack track --manifest` run writes and either resumes the other.
//!
//! Entries cross into Python as their manifest JSON line, and back the same way.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use rocktrack_io::{DoneRecord, ManifestEntry, SequenceOutput};

use crate::detect::PyPipeline;
use crate::errors::Failure;

fn entry_from(json: &str) -> Result<ManifestEntry, Failure> {
    serde_json::from_str(json).map_err(|e| Failure::value(format!("manifest entry: {e}")))
}

fn record_from(text: &str) -> Result<DoneRecord, Failure> {
    DoneRecord::parse(text).ok_or_else(|| Failure::value(format!("not a .done record: {text:?}")))
}

/// _archive_entries(manifest)
/// --
///
/// `(line, entry JSON)` for each entry of a manifest, refused as `rocktrack track --manifest`
/// refuses it (malformed line, repeated id, two sequences writing one output).
#[pyfunction]
pub(crate) fn _archive_entries(manifest: PathBuf) -> PyResult<Vec<(usize, String)>> {
    if !manifest.is_file() {
        return Err(Failure::NotFound(format!(
            "{}: no such file (the manifest)",
            manifest.display()
        ))
        .into());
    }
    let text = std::fs::read_to_string(&manifest)
        .map_err(|e| Failure::value(format!("{}: {e}", manifest.display())))?;
    let entries = rocktrack_io::parse_manifest(&text, &manifest).map_err(Failure::from)?;
    rocktrack_io::check_output_names(&entries, &manifest).map_err(Failure::from)?;
    let lines = rocktrack_io::entry_lines(&text);
    Ok(entries
        .iter()
        .zip(lines)
        .map(|(e, line)| {
            (
                line,
                rocktrack_io::manifest_to_string(std::slice::from_ref(e)),
            )
        })
        .map(|(line, json)| (line, json.trim_end().to_string()))
        .collect())
}

/// _archive_frames(root, entry, manifest, line)
/// --
///
/// The frame files of an entry's sequence under `root`, after checking they are still those
/// the manifest lists (`ValueError` naming the manifest line otherwise).
#[pyfunction]
pub(crate) fn _archive_frames(
    root: PathBuf,
    entry: &str,
    manifest: PathBuf,
    line: usize,
) -> PyResult<Vec<PathBuf>> {
    let e = entry_from(entry)?;
    Ok(rocktrack_io::verify(&root, &e, &manifest, line).map_err(Failure::from)?)
}

/// _archive_record(entry, pipeline, track=True)
/// --
///
/// The `.done` record line of an entry run by `pipeline` (MOT output): the record
/// `rocktrack track --manifest` writes for the same resolved config.
#[pyfunction]
#[pyo3(signature = (entry, pipeline, track=true))]
pub(crate) fn _archive_record(entry: &str, pipeline: &PyPipeline, track: bool) -> PyResult<String> {
    let e = entry_from(entry)?;
    let json = serde_json::to_string(pipeline.resolved())
        .map_err(|err| Failure::value(format!("config: {err}")))?;
    let mode = if track { "track" } else { "detect" };
    let digest = rocktrack_io::options_digest(&rocktrack_io::run_options(mode, &json, "mot", ""));
    Ok(DoneRecord::new(&e, &digest).to_line())
}

/// _archive_outputs(out_dir, entry)
/// --
///
/// `(predictions, record)`: where the entry's files go in `out_dir`.
#[pyfunction]
pub(crate) fn _archive_outputs(out_dir: PathBuf, entry: &str) -> PyResult<(PathBuf, PathBuf)> {
    let o = SequenceOutput::new(&out_dir, &entry_from(entry)?.id);
    Ok((o.predictions(), o.record()))
}

/// _archive_finished(out_dir, entry, record)
/// --
///
/// Whether the entry's sequence is finished in `out_dir` with exactly this record; if so,
/// leftovers of killed runs are removed, as the command line does before skipping it.
#[pyfunction]
pub(crate) fn _archive_finished(out_dir: PathBuf, entry: &str, record: &str) -> PyResult<bool> {
    let o = SequenceOutput::new(&out_dir, &entry_from(entry)?.id);
    let finished = o.is_finished(&record_from(record)?);
    if finished {
        o.remove_leftovers().map_err(Failure::from)?;
    }
    Ok(finished)
}

/// _archive_write(out_dir, entry, rows, record)
/// --
///
/// Writes the entry's predictions (MOT rows `frame, id, x, y, w, h[, conf]`) and then its
/// record through a scratch folder, as the command line does.
#[pyfunction]
pub(crate) fn _archive_write(
    py: Python<'_>,
    out_dir: PathBuf,
    entry: &str,
    rows: &Bound<'_, PyAny>,
    record: &str,
) -> PyResult<()> {
    let o = SequenceOutput::new(&out_dir, &entry_from(entry)?.id);
    let record = record_from(record)?;
    let (labels, _) = crate::eval::labels_from(rows, "rows")?;
    py.detach(|| {
        o.write(
            |p: &Path| rocktrack_io::write_mot(p, &labels).map_err(Failure::from),
            &record,
        )
    })?;
    Ok(())
}
