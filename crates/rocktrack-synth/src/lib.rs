//! rocktrack-synth renders the built-in data of rocktrack: deterministic, seeded image
//! sequences of a rover's monocular camera driving over rocky terrain, with pixel-exact
//! ground truth, as analogues of the paper's three datasets (Shaukat et al., §5: the SSC
//! lab test-bed, PANGU and RAL SEEKER), plus pans over real still images with their boxes.
//!
//! A [`Scene`] is generated from [`SceneParams`] (a [`Preset`] TOML file, optionally with
//! TOML overrides) and a seed: a fractal heightfield with craters and albedo texture,
//! convex faceted rocks sized by the Golombek & Rapp (1997) Mars law, clutter pebbles, a
//! sun or lamp with cast shadows, and a camera trajectory. [`Scene::render_frame`] ray-casts
//! one frame with an object-id buffer; the ground truth of each frame is the tight box of
//! every rock's visible pixels, kept when the [`AnnotationParams`] rule (an imitation of a
//! human annotator) accepts it. Rendering is parallel over frames and rows and gives the same
//! bytes on any thread count.
//!
//! The paper only describes its data (§5, Fig. 7; annotation in §5.4) and the algorithm
//! spec has no section on data generation, so the models here are rocktrack's own: Golombek
//! & Rapp (1997) rock sizes, bowl-and-rim craters, Lambert and Lommel–Seeliger reflectance,
//! a shot/read-noise sensor. Preset box counts are calibrated to the paper's Tables 1–2
//! (about 4.5, 2.5 and 3.3 annotated rocks per frame); the presets' annotator labels rocks
//! with at least 300 visible pixels (navigation-relevant rocks, median boxes of roughly
//! 700–1600 px), and their terrain keeps its texture fine and low in contrast so that rocks,
//! their shading and their cast shadows are the main features, as in the paper's Fig. 7.
//!
//! It deliberately does no file IO (writing MOTChallenge folders is `rocktrack-io`'s job and
//! composing the two is the pipeline's) and implements no detection or tracking.
//!
//! # Example
//!
//! ```
//! use rocktrack_synth::{Preset, Scene};
//!
//! let params = Preset::Lab
//!     .params()
//!     .with_overrides("[image]\nwidth = 96\nheight = 72\nn_frames = 2")
//!     .unwrap();
//! let scene = Scene::generate(&params, 7).unwrap();
//! let frame = scene.render_frame(1);
//! assert_eq!(frame.image.dim(), (72, 96));
//! for b in &frame.gt.boxes {
//!     assert!(b.bbox.right() <= 96.0 && b.bbox.bottom() <= 72.0);
//! }
//! ```

mod error;
mod noise;
mod pan;
mod params;
mod render;
mod scene;
mod sheet;

pub use error::SynthError;
pub use pan::{PanParams, boxes_from_mask, pan_sequence};
pub use params::{
    AnnotationParams, CameraParams, ImageParams, LightingParams, Placement, Preset, Reflectance,
    RockParams, SceneParams, SensorParams, TerrainParams, TrajectoryParams,
};
pub use render::{RenderedFrame, RockVisibility, SyntheticSequence};
pub use scene::{CameraPose, RockSpec, Scene};
pub use sheet::contact_sheet;

/// The README's example, compiled and run as a doctest.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctest;
