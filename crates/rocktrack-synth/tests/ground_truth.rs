//! Ground-truth invariants of rendered scenes: determinism across thread counts, tight boxes
//! that cover only their own id, persistent ids, occlusion and per-preset box statistics.

use rocktrack_core::TrackId;
use rocktrack_synth::{Preset, RenderedFrame, RockSpec, Scene, SceneParams, contact_sheet};

fn small(preset: Preset, frames: usize) -> SceneParams {
    preset
        .params()
        .with_overrides(&format!(
            "[image]\nwidth = 160\nheight = 120\nn_frames = {frames}"
        ))
        .unwrap()
}

/// Every annotated box is inside the frame and is exactly the tight box of its id's pixels;
/// visibility records agree with the id buffer.
#[track_caller]
fn check_frame(f: &RenderedFrame) {
    let (h, w) = f.ids.dim();
    for b in &f.gt.boxes {
        let bb = b.bbox;
        assert!(
            bb.x >= 0.0 && bb.y >= 0.0 && bb.right() <= w as f64 && bb.bottom() <= h as f64,
            "{bb:?} outside {w}x{h}"
        );
        let id = b.id.0 as u32;
        let (mut x0, mut y0, mut x1, mut y1, mut n) = (usize::MAX, usize::MAX, 0, 0, 0u64);
        for ((y, x), &v) in f.ids.indexed_iter() {
            if v == id {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
                n += 1;
            }
        }
        assert!(n > 0, "annotated id {id} has no pixels");
        assert_eq!(
            bb,
            rocktrack_core::BBox::from_pixel_range(x0, y0, x1, y1),
            "box of id {id} is not tight"
        );
        let vis = f
            .visibility
            .iter()
            .find(|v| v.id == b.id)
            .expect("annotated rock has a visibility record");
        assert!(vis.annotated && vis.visible_px == n && vis.visible_px <= vis.unoccluded_px);
        assert!(vis.visible_fraction > 0.0 && vis.visible_fraction <= 1.0);
    }
    // Boxes are in id order and ids are unique.
    assert!(f.gt.boxes.windows(2).all(|p| p[0].id < p[1].id));
}

#[test]
fn same_seed_gives_identical_frames_on_one_and_two_threads() {
    let params = small(Preset::Lab, 4);
    let render = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| Scene::generate(&params, seed).unwrap().render_sequence())
    };
    let one = render(1, 5);
    let two = render(2, 5);
    assert_eq!(one.frames.len(), 4);
    for (a, b) in one.frames.iter().zip(&two.frames) {
        let bits = |f: &rocktrack_core::RgbFrame| -> Vec<u32> {
            f.r()
                .iter()
                .chain(f.g().iter())
                .chain(f.b().iter())
                .map(|v| v.to_bits())
                .collect()
        };
        assert_eq!(bits(a), bits(b));
    }
    assert_eq!(one.labels, two.labels);
    assert_eq!(one.visibility, two.visibility);
    assert_eq!(one.params_toml, two.params_toml);
    // Values are 8-bit integers (what a PNG stores) and another seed gives another scene.
    assert!(
        one.frames[0]
            .r()
            .iter()
            .all(|v| v.fract() == 0.0 && (0.0..=255.0).contains(v))
    );
    // The parameters written beside the sequence reproduce it.
    let (back, seed) = SceneParams::from_sequence_toml(&one.params_toml).unwrap();
    assert_eq!((back, seed), (params.clone(), 5));
    let other = render(2, 6);
    assert_ne!(other.frames[0], one.frames[0]);
}

#[test]
fn ids_persist_while_a_rock_stays_visible() {
    let params = Preset::Lab
        .params()
        .with_overrides("[image]\nwidth = 320\nheight = 240")
        .unwrap();
    let scene = Scene::generate(&params, 3).unwrap();
    let frames = scene.render_frames(100..130);
    let mut pairs = 0;
    for w in frames.windows(2) {
        check_frame(&w[0]);
        for b in &w[0].gt.boxes {
            let Some(next) = w[1].gt.boxes.iter().find(|c| c.id == b.id) else {
                continue;
            };
            // Small frame-to-frame motion: the same physical rock keeps its id.
            let iou = b.bbox.iou(&next.bbox);
            if b.bbox.area() >= 100.0 {
                assert!(
                    iou > 0.4,
                    "id {:?} jumped: {:?} -> {:?}",
                    b.id,
                    b.bbox,
                    next.bbox
                );
                pairs += 1;
            }
        }
        // No id is ever used by two different rocks: ids index the scene's rock list.
        for b in &w[1].gt.boxes {
            assert!(b.id.0 >= 1 && b.id.0 as usize <= scene.n_rocks());
        }
    }
    assert!(
        pairs >= 5,
        "too few tracked pairs: {pairs}: {:?}",
        frames
            .iter()
            .map(|f| f
                .gt
                .boxes
                .iter()
                .map(|b| (b.id.0, b.bbox.area()))
                .collect::<Vec<_>>())
            .collect::<Vec<_>>()
    );
}

#[test]
fn a_fully_occluded_rock_is_not_annotated() {
    // The lab annotator's minimum size is for 640×480 frames: relax it at 160×120.
    let params = small(Preset::Lab, 1)
        .with_overrides("terrain.pebble_density_per_m2 = 0.0\nannotation.min_visible_px = 20")
        .unwrap();
    let probe = Scene::with_rocks(&params, 2, &[]).unwrap();
    let cam = probe.camera(0);
    // Ground point seen at the image centre, then a big rock there and a small one right
    // behind it along the line of sight.
    let o = cam.position;
    let f = cam.forward;
    let t = (o[2] - probe.terrain_height(o[0], o[1])) / -f[2];
    let (hx, hy) = (f[0] / f[0].hypot(f[1]), f[1] / f[0].hypot(f[1]));
    let (gx, gy) = (o[0] + f[0] * t, o[1] + f[1] * t);
    let big = RockSpec {
        x: gx,
        y: gy,
        diameter_m: 0.3,
        height_ratio: 1.0,
        embed_fraction: 0.1,
    };
    let hidden = RockSpec {
        x: gx + 0.2 * hx,
        y: gy + 0.2 * hy,
        diameter_m: 0.05,
        height_ratio: 0.6,
        embed_fraction: 0.1,
    };
    let alone = Scene::with_rocks(&params, 2, &[hidden])
        .unwrap()
        .render_frame(0);
    assert_eq!(
        alone.gt.boxes.iter().map(|b| b.id).collect::<Vec<_>>(),
        vec![TrackId(1)],
        "the small rock is visible on its own"
    );
    let scene = Scene::with_rocks(&params, 2, &[big, hidden]).unwrap();
    let frame = scene.render_frame(0);
    check_frame(&frame);
    let ids: Vec<_> = frame.gt.boxes.iter().map(|b| b.id).collect();
    assert_eq!(ids, vec![TrackId(1)], "only the front rock is annotated");
    let v = frame
        .visibility
        .iter()
        .find(|v| v.id == TrackId(2))
        .expect("hidden rock is in view");
    assert_eq!(v.visible_px, 0);
    assert!(
        v.unoccluded_px > 0 && !v.annotated && v.bbox.is_none(),
        "{v:?}"
    );
}

#[test]
fn preset_box_statistics_match_the_paper() {
    // Targets: the paper's annotated objects per frame (Tables 1-2, about 4.5, 2.5 and 3.3)
    // within ±20 %, measured on every 10th frame at full size.
    for (preset, target) in [
        (Preset::Lab, 4.5),
        (Preset::Pangu, 2.5),
        (Preset::Seeker, 3.3),
    ] {
        let params = preset.params();
        let scene = Scene::generate(&params, 1).unwrap();
        let idx: Vec<usize> = (0..scene.n_frames()).step_by(10).collect();
        let frames: Vec<RenderedFrame> = {
            use rayon::prelude::*;
            idx.par_iter().map(|&i| scene.render_frame(i)).collect()
        };
        let mut total = 0;
        for f in &frames {
            check_frame(f);
            assert_eq!(f.image.dim(), (params.image.height, params.image.width));
            total += f.gt.boxes.len();
        }
        let mean = total as f64 / frames.len() as f64;
        assert!(
            (mean - target).abs() <= 0.2 * target,
            "{}: {mean:.2} boxes per frame, target {target}",
            preset.name()
        );
    }
}

#[test]
fn contact_sheet_tiles_the_sequence() {
    let seq = Scene::generate(&small(Preset::Pangu, 5), 1)
        .unwrap()
        .render_sequence();
    let sheet = contact_sheet(&seq, 4, 80);
    // 2 × 2 tiles of 80 × 60 with 2-pixel gutters.
    assert_eq!(sheet.dim(), (2 * 60 + 3 * 2, 2 * 80 + 3 * 2));
    assert_eq!(
        seq.labels.iter().map(|l| l.frame.get()).collect::<Vec<_>>(),
        vec![1, 2, 3, 4, 5]
    );
}
