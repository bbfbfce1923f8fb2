//! The colour cue of the fused detector: chromaticity candidates and features on colour
//! frames, nothing on grey ones, and exactly the grey behaviour when it is turned off.

use rocktrack_core::{BBox, Frame, Plane, RgbFrame};
use rocktrack_fused::{CandidateKind, CandidateStage, FEATURE_NAMES, FusedParams};
use rocktrack_scene::SceneParams;

/// Reddish textured soil with grey rocks of the soil's brightness (OpenCV grey weights:
/// 0.299 · 160 + 0.587 · 130 + 0.114 · 100 = 135.6).
fn grey_rocks_on_red_soil() -> RgbFrame {
    let (h, w) = (120, 160);
    let rocks = [(30..46, 40..60), (70..84, 100..118)];
    let mut planes = [
        Plane::zeros((h, w)),
        Plane::zeros((h, w)),
        Plane::zeros((h, w)),
    ];
    for y in 0..h {
        for x in 0..w {
            let t = ((x * 7 + y * 13) % 9) as f32 - 4.0;
            let rock = rocks
                .iter()
                .any(|(ys, xs)| ys.contains(&y) && xs.contains(&x));
            let rgb = if rock {
                [135.6 + t; 3]
            } else {
                [160.0 + t, 130.0 + t, 100.0 + t]
            };
            for (p, v) in planes.iter_mut().zip(rgb) {
                p[[y, x]] = v;
            }
        }
    }
    let [r, g, b] = planes;
    RgbFrame::new(r, g, b).unwrap()
}

fn stage(colour: bool) -> CandidateStage {
    let params = FusedParams {
        colour,
        saliency_level: 0,
        min_area_px: 20,
        ..FusedParams::default()
    };
    CandidateStage::new(params, SceneParams::default()).unwrap()
}

fn feature(name: &str) -> usize {
    FEATURE_NAMES.iter().position(|n| *n == name).unwrap()
}

#[test]
fn grey_rocks_of_the_soils_brightness_are_found_by_colour() {
    let frame = Frame::Rgb(grey_rocks_on_red_soil());
    let rocks = [
        BBox::from_pixel_range(40, 30, 59, 45),
        BBox::from_pixel_range(100, 70, 117, 83),
    ];
    let on = stage(true).candidates(&frame, None).unwrap();
    for rock in &rocks {
        assert!(
            on.candidates
                .iter()
                .any(|c| c.kind == CandidateKind::Chroma && c.bbox.iou(rock) > 0.9),
            "no chroma candidate on {rock:?}: {:?}",
            on.candidates
        );
    }
    assert!(on.features.iter().all(|f| f[feature("colour")] == 1.0));
    // The rock candidates differ from their rings in colour by many noise scales.
    let best = on
        .candidates
        .iter()
        .zip(&on.features)
        .filter(|(c, _)| c.bbox.iou(&rocks[0]) > 0.9)
        .map(|(_, f)| f[feature("chroma_contrast")])
        .fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(best > 5.0, "{best}");
    // Without the colour cue, brightness alone misses them.
    let off = stage(false).candidates(&frame, None).unwrap();
    for rock in &rocks {
        assert!(!off.candidates.iter().any(|c| c.bbox.iou(rock) > 0.9));
    }
}

#[test]
fn without_colour_a_colour_frame_is_its_grey_image() {
    let rgb = grey_rocks_on_red_soil();
    let grey = rocktrack_segment::grey_u8_from_frame(&Frame::Rgb(rgb.clone())).mapv(f32::from);
    let off = stage(false).candidates(&Frame::Rgb(rgb), None).unwrap();
    let as_grey = stage(true).candidates(&Frame::Grey(grey), None).unwrap();
    assert_eq!(off.candidates, as_grey.candidates);
    assert_eq!(off.features, as_grey.features);
    assert!(as_grey.features.iter().all(|f| f[feature("colour")] == 0.0
        && f[feature("chroma_contrast")] == 0.0
        && f[feature("chroma_abs")] == 0.0));
}

#[test]
fn a_neutral_colour_frame_has_no_chroma_candidates() {
    // Grey soil with a bright rock, as a colour frame with R = G = B.
    let grey = Plane::from_shape_fn((120, 160), |(y, x)| {
        let rock = (40..60).contains(&y) && (50..72).contains(&x);
        if rock {
            210.0
        } else {
            110.0 + ((x * 7 + y * 13) % 9) as f32
        }
    });
    let neutral = Frame::Rgb(RgbFrame::from_grey(&grey));
    let out = stage(true).candidates(&neutral, None).unwrap();
    assert!(!out.candidates.is_empty());
    assert!(
        out.candidates
            .iter()
            .all(|c| c.kind != CandidateKind::Chroma)
    );
}
