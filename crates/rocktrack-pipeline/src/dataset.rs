//! Datasets of an experiment: built-in synthetic sequences (cached by parameter hash), MOT
//! sequence folders, directories of labelled stills, and pans over a labelled real image.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use rocktrack_core::{Frame, FrameLabels, FrameNumber, LabelledBox, TrackId};
use rocktrack_synth::{PanParams, Preset, SceneParams};

use crate::PipelineError;
use crate::stages::{FileFrames, FrameSource};

/// Where an experiment's frames and ground truth come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DatasetSpec {
    /// A built-in procedural sequence (`rocktrack-synth`).
    Synth {
        /// `lab`, `pangu` or `seeker`.
        preset: String,
        /// Random seed.
        #[serde(default = "default_seed")]
        seed: u64,
        /// Number of frames; DEFAULT the preset's (230, 111, 54).
        #[serde(default)]
        frames: Option<usize>,
        /// Any scene parameter, as a TOML table merged over the preset.
        #[serde(default)]
        overrides: Option<toml::Table>,
    },
    /// A MOTChallenge sequence folder (`img1/`, `gt/gt.txt`).
    Mot {
        /// The folder, relative to the experiment file.
        path: PathBuf,
    },
    /// A directory of unrelated labelled stills: detection metrics only.
    Stills {
        /// Image directory, relative to the experiment file.
        images: PathBuf,
        /// Label directory (YOLO `.txt` per image, or instance masks with the image's stem).
        labels: PathBuf,
        /// How labels are stored.
        format: LabelFormat,
    },
    /// A sequence made by panning and zooming over one labelled real image.
    Pan {
        /// The image, relative to the experiment file.
        image: PathBuf,
        /// Its instance mask (each rock one grey value), relative to the experiment file.
        mask: PathBuf,
        /// Number of frames.
        frames: usize,
        /// Camera path and output size; DEFAULT `rocktrack_synth::PanParams::default()`.
        #[serde(default)]
        pan: Option<PanParams>,
    },
}

/// Label storage of a [`DatasetSpec::Stills`] directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LabelFormat {
    /// YOLO boxes or polygons, normalised coordinates, one `.txt` per image.
    Yolo,
    /// Instance masks (`<stem>.png`): boxes are the 8-connected components of each instance.
    Mask,
}

fn default_seed() -> u64 {
    1
}

/// A loaded dataset: frames (lazy) and ground truth.
pub struct Dataset {
    /// The frames.
    pub source: Box<dyn FrameSource>,
    /// Ground truth per frame (one entry per frame, frame numbers 1..).
    pub gt: Vec<FrameLabels>,
    /// `true` when frames form one sequence (tracking metrics apply).
    pub is_sequence: bool,
    /// A short description for reports.
    pub description: String,
}

impl DatasetSpec {
    /// Loads the dataset. Synthetic sequences are rendered once into `cache_dir`, keyed by a
    /// hash of every scene parameter, and reused afterwards; `max_frames` truncates.
    ///
    /// # Errors
    /// IO errors naming the file, invalid parameters.
    pub fn load(
        &self,
        base: &Path,
        cache_dir: &Path,
        max_frames: Option<usize>,
    ) -> Result<Dataset, PipelineError> {
        match self {
            DatasetSpec::Synth {
                preset,
                seed,
                frames,
                ..
            } => {
                let params = self.scene_params(base)?;
                let n = frames
                    .unwrap_or(params.image.n_frames)
                    .min(max_frames.unwrap_or(usize::MAX));
                let key = format!(
                    "{preset}-s{seed}-n{n}-{:016x}",
                    fnv1a(&format!(
                        "{}\n{seed}\n{n}\nsynth {}",
                        params.to_toml_string(),
                        env!("CARGO_PKG_VERSION")
                    ))
                );
                let dir = cache_dir.join(key);
                let complete =
                    |d: &Path| d.join("gt/gt.txt").exists() && d.join("seqinfo.ini").exists();
                if !complete(&dir) {
                    // Streamed to disk and renamed into place at the end: a killed run leaves
                    // no partial entry (an incomplete one from older versions is replaced), and
                    // a concurrent writer of the same entry is waited for, not duplicated.
                    crate::synthetic::stream_synthetic_cached(
                        &dir, complete, preset, &params, *seed, n,
                    )?;
                }
                load_mot_dir(&dir, max_frames, format!("synthetic {preset}, seed {seed}"))
            }
            DatasetSpec::Mot { path } => {
                let dir = base.join(path);
                load_mot_dir(&dir, max_frames, format!("MOT sequence {}", path.display()))
            }
            DatasetSpec::Stills {
                images,
                labels,
                format,
            } => load_stills(&base.join(images), &base.join(labels), *format, max_frames),
            DatasetSpec::Pan {
                image,
                mask,
                frames,
                pan,
            } => {
                let n = (*frames).min(max_frames.unwrap_or(usize::MAX));
                let params = pan.clone().unwrap_or_default();
                load_pan(&base.join(image), &base.join(mask), n, &params)
            }
        }
    }

    /// The scene parameters of a synthetic dataset (preset with overrides applied).
    ///
    /// # Errors
    /// [`PipelineError::Invalid`] for an unknown preset or a bad override; other kinds of
    /// dataset are an error too.
    pub fn scene_params(&self, base: &Path) -> Result<SceneParams, PipelineError> {
        let DatasetSpec::Synth {
            preset, overrides, ..
        } = self
        else {
            return Err(PipelineError::invalid(base, "dataset is not synthetic"));
        };
        let preset = Preset::from_name(preset).map_err(|e| PipelineError::invalid(base, e))?;
        let params = preset.params();
        match overrides {
            Some(table) => params
                .with_overrides(&toml::to_string(table).unwrap_or_default())
                .map_err(|e| PipelineError::invalid(base, format!("dataset.overrides: {e}"))),
            None => Ok(params),
        }
    }
}

fn load_mot_dir(
    dir: &Path,
    max_frames: Option<usize>,
    description: String,
) -> Result<Dataset, PipelineError> {
    // `Sequence::open` honours `imDir`, checks `seqLength` against the frames present and
    // refuses a folder an interrupted writer left behind.
    let seq = rocktrack_io::Sequence::open(dir)?;
    let mut paths = seq.frame_paths;
    paths.truncate(max_frames.unwrap_or(usize::MAX));
    let gt_all = seq.gt.unwrap_or_default();
    let gt = dense_labels(gt_all, paths.len());
    Ok(Dataset {
        source: Box::new(FileFrames {
            paths,
            options: rocktrack_io::ReadOptions::default(),
        }),
        gt,
        is_sequence: true,
        description,
    })
}

/// One [`FrameLabels`] per frame `1..=n` (missing frames empty, frames beyond `n` dropped).
pub fn dense_labels(labels: Vec<FrameLabels>, n: usize) -> Vec<FrameLabels> {
    let mut out: Vec<FrameLabels> = (0..n)
        .map(|i| FrameLabels {
            frame: FrameNumber::from_index(i),
            boxes: Vec::new(),
        })
        .collect();
    for fl in labels {
        if let Some(slot) = out.get_mut(fl.frame.index()) {
            slot.boxes = fl.boxes;
        }
    }
    out
}

fn load_stills(
    images: &Path,
    labels: &Path,
    format: LabelFormat,
    max_frames: Option<usize>,
) -> Result<Dataset, PipelineError> {
    let mut paths = rocktrack_io::list_frames(images)?;
    paths.truncate(max_frames.unwrap_or(usize::MAX));
    let mut gt = Vec::with_capacity(paths.len());
    for (i, path) in paths.iter().enumerate() {
        let stem = path.file_stem().unwrap_or_default().to_string_lossy();
        let (h, w) = rocktrack_io::read_image_dim(path)?;
        let boxes = match format {
            LabelFormat::Yolo => {
                let file = labels.join(format!("{stem}.txt"));
                if file.exists() {
                    rocktrack_io::read_yolo(&file, (h, w))?
                        .into_iter()
                        .enumerate()
                        .map(|(k, y)| LabelledBox {
                            id: TrackId(k as u64 + 1),
                            bbox: y.bbox,
                            confidence: 1.0,
                        })
                        .collect()
                } else {
                    Vec::new()
                }
            }
            LabelFormat::Mask => {
                let file = labels.join(format!("{stem}.png"));
                let ids = rocktrack_io::read_label_mask(&file)?;
                instance_boxes(&ids)
            }
        };
        gt.push(FrameLabels {
            frame: FrameNumber::from_index(i),
            boxes,
        });
    }
    Ok(Dataset {
        source: Box::new(FileFrames {
            paths,
            options: rocktrack_io::ReadOptions::default(),
        }),
        gt,
        is_sequence: false,
        description: format!("stills in {}", images.display()),
    })
}

/// Boxes of the 8-connected components of every instance of a label mask (0 = background),
/// ids numbered in canonical component order.
pub fn instance_boxes(ids: &rocktrack_core::ndarray::Array2<u32>) -> Vec<LabelledBox> {
    let mut values: Vec<u32> = ids.iter().copied().filter(|&v| v != 0).collect();
    values.sort_unstable();
    values.dedup();
    let mut boxes = Vec::new();
    for v in values {
        let mask = ids.mapv(|x| x == v);
        let comps = rocktrack_segment::connected_components(
            mask.view(),
            rocktrack_segment::Connectivity::Eight,
        );
        for blob in comps.blobs {
            boxes.push(blob.bbox);
        }
    }
    boxes
        .into_iter()
        .enumerate()
        .map(|(i, bbox)| LabelledBox {
            id: TrackId(i as u64 + 1),
            bbox,
            confidence: 1.0,
        })
        .collect()
}

fn load_pan(
    image: &Path,
    mask: &Path,
    n: usize,
    params: &PanParams,
) -> Result<Dataset, PipelineError> {
    let frame = rocktrack_io::read_frame(image, &rocktrack_io::ReadOptions::default())?;
    let rgb = frame.to_rgb();
    let ids = rocktrack_io::read_label_mask(mask)?;
    let boxes = instance_boxes(&ids);
    let seq = rocktrack_synth::pan_sequence(&rgb, &boxes, params, n)
        .map_err(|e| PipelineError::invalid(image, e))?;
    let gt = seq.labels.clone();
    let frames = seq.frames.into_iter().map(Frame::Rgb).collect();
    Ok(Dataset {
        source: Box::new(crate::stages::MemoryFrames(frames)),
        gt,
        is_sequence: true,
        description: format!("pan over {}", image.display()),
    })
}

/// 64-bit FNV-1a: a stable, dependency-free hash for cache keys (not for security); the one
/// definition is `rocktrack-io`'s, which also hashes archive file lists.
pub use rocktrack_io::fnv1a;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv_is_stable() {
        assert_eq!(fnv1a(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a("a"), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn dense_labels_fill_gaps() {
        let fl = FrameLabels {
            frame: FrameNumber::new(3).unwrap(),
            boxes: vec![],
        };
        let d = dense_labels(vec![fl], 4);
        assert_eq!(d.len(), 4);
        assert_eq!(d[2].frame.get(), 3);
    }
}
