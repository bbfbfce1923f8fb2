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
        /// Label directory (YOLO `.txt` per image, or instance masks with the image's stem), or
        /// the COCO JSON file, relative to the experiment file.
        labels: PathBuf,
        /// How labels are stored (*required*, no default: `yolo`, `mask` or `coco`).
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
    /// A COCO dataset JSON (`labels` is the file): every annotation's `bbox`, all categories;
    /// each image is looked up by file name (exactly, then by last path component, then by
    /// stem), and an image the file does not list is an error.
    Coco,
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

/// How [`load_stills`] finds an image's labels.
enum StillLabels {
    Yolo,
    Mask,
    /// The COCO file read once, its images indexed by file name.
    Coco(Box<(rocktrack_io::LabelSet, rocktrack_io::NameIndex)>),
}

fn load_stills(
    images: &Path,
    labels: &Path,
    format: LabelFormat,
    max_frames: Option<usize>,
) -> Result<Dataset, PipelineError> {
    let mut paths = rocktrack_io::list_frames(images)?;
    paths.truncate(max_frames.unwrap_or(usize::MAX));
    let reader = match format {
        LabelFormat::Yolo => StillLabels::Yolo,
        LabelFormat::Mask => StillLabels::Mask,
        LabelFormat::Coco => {
            let set = rocktrack_io::read_labels(labels, Some(rocktrack_io::LabelFormat::Coco))?;
            let index = rocktrack_io::NameIndex::new(
                set.images.iter().map(|i| i.file.as_deref().unwrap_or("")),
            );
            StillLabels::Coco(Box::new((set, index)))
        }
    };
    let mut gt = Vec::with_capacity(paths.len());
    for (i, path) in paths.iter().enumerate() {
        let stem = path.file_stem().unwrap_or_default().to_string_lossy();
        let (h, w) = rocktrack_io::read_image_dim(path)?;
        let boxes = match &reader {
            StillLabels::Yolo => {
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
            StillLabels::Coco(coco) => {
                let (coco, index) = &**coco;
                let name = path.file_name().unwrap_or_default().to_string_lossy();
                let k = index.get(&name).ok_or_else(|| {
                    PipelineError::invalid(
                        labels,
                        format!("has no image {name:?} (of {})", images.display()),
                    )
                })?;
                coco.images[k].boxes.clone()
            }
            StillLabels::Mask => {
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

    /// `format = "coco"` in an experiment's stills dataset: each image's boxes come from the
    /// COCO file by file name (not by position), the same boxes as YOLO labels of them give;
    /// an image the file does not list is an error naming both.
    #[test]
    fn stills_read_coco_labels_by_file_name() {
        use rocktrack_core::BBox;
        let dir = tempfile::tempdir().unwrap();
        let images = dir.path().join("images");
        std::fs::create_dir_all(&images).unwrap();
        let plane = rocktrack_core::Plane::from_elem((40, 60), 100.0);
        for name in ["b10.png", "b2.png"] {
            rocktrack_io::write_frame(&images.join(name), &plane, rocktrack_io::BitDepth::Eight)
                .unwrap();
        }
        let b = |x: f64| rocktrack_io::CocoBox {
            bbox: BBox::new(x, 4.0, 12.0, 8.0).unwrap(),
            category_id: 1,
            score: None,
        };
        let img = |id, name: &str, boxes| rocktrack_io::CocoImage {
            id,
            file_name: name.into(),
            width: 60,
            height: 40,
            boxes,
        };
        let coco = rocktrack_io::CocoDataset {
            // File order differs from natural order on purpose.
            images: vec![
                img(7, "b10.png", vec![b(30.0)]),
                img(3, "b2.png", vec![b(6.0), b(18.0)]),
            ],
            categories: vec![rocktrack_io::CocoCategory {
                id: 1,
                name: "rock".into(),
            }],
        };
        rocktrack_io::write_coco(&dir.path().join("coco.json"), &coco).unwrap();
        let spec: DatasetSpec = toml::from_str(
            "kind = \"stills\"\nimages = \"images\"\nlabels = \"coco.json\"\nformat = \"coco\"\n",
        )
        .unwrap();
        let data = spec.load(dir.path(), dir.path(), None).unwrap();
        let xs: Vec<Vec<f64>> = data
            .gt
            .iter()
            .map(|f| f.boxes.iter().map(|b| b.bbox.x).collect())
            .collect();
        // Natural order: b2.png is frame 1, b10.png frame 2.
        assert_eq!(xs, vec![vec![6.0, 18.0], vec![30.0]]);

        // The same boxes as YOLO labels.
        let labels = dir.path().join("labels");
        std::fs::create_dir_all(&labels).unwrap();
        for im in &coco.images {
            let boxes: Vec<rocktrack_io::YoloBox> = im
                .boxes
                .iter()
                .map(|c| rocktrack_io::YoloBox {
                    class: 0,
                    bbox: c.bbox,
                    shape: rocktrack_io::YoloShape::Box,
                })
                .collect();
            let stem = im.file_name.trim_end_matches(".png");
            rocktrack_io::write_yolo(&labels.join(format!("{stem}.txt")), &boxes, (40, 60))
                .unwrap();
        }
        let yolo: DatasetSpec = toml::from_str(
            "kind = \"stills\"\nimages = \"images\"\nlabels = \"labels\"\nformat = \"yolo\"\n",
        )
        .unwrap();
        let y = yolo.load(dir.path(), dir.path(), None).unwrap();
        for (a, c) in y.gt.iter().zip(&data.gt) {
            assert_eq!(a.boxes.len(), c.boxes.len());
            for (p, q) in a.boxes.iter().zip(&c.boxes) {
                assert!(
                    (p.bbox.x - q.bbox.x).abs() < 1e-9
                        && (p.bbox.width - q.bbox.width).abs() < 1e-9
                );
            }
        }

        rocktrack_io::write_frame(
            &images.join("extra.png"),
            &plane,
            rocktrack_io::BitDepth::Eight,
        )
        .unwrap();
        let err = spec
            .load(dir.path(), dir.path(), None)
            .err()
            .unwrap()
            .to_string();
        assert!(
            err.contains("coco.json") && err.contains("extra.png"),
            "{err}"
        );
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
