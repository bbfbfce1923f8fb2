//! Stage tests on small synthetic scenes (spec §1): pop-out in each channel and the ROI
//! extraction's edge cases.

use rocktrack_core::{Frame, Plane, RgbFrame};
use rocktrack_saliency::{
    AcrossScaleInterpolation, OrientationFilter, SaliencyDetector, SaliencyParams,
};

fn detector() -> SaliencyDetector {
    SaliencyDetector::new(SaliencyParams::default()).expect("defaults are valid")
}

fn disc(h: usize, w: usize, cx: f32, cy: f32, r: f32, inside: f32, outside: f32) -> Plane {
    Plane::from_shape_fn((h, w), |(y, x)| {
        let d2 = (x as f32 - cx).powi(2) + (y as f32 - cy).powi(2);
        if d2 <= r * r { inside } else { outside }
    })
}

/// `[y, x]` of the maximum of a map (first in raster order).
fn argmax(m: &Plane) -> (usize, usize) {
    let mut best = ((0, 0), f32::NEG_INFINITY);
    for ((y, x), &v) in m.indexed_iter() {
        if v > best.1 {
            best = ((y, x), v);
        }
    }
    best.0
}

/// The level-`l` map pixel whose REDUCE sample sits on level-0 pixel `(x, y)`: level-`l`
/// pixel `j` is the even sample at level-0 column `2^l · j`.
fn map_cell(x: f32, y: f32, level: u32) -> (f32, f32) {
    let f = (1u32 << level) as f32;
    (y / f, x / f)
}

#[track_caller]
fn assert_peak_near(m: &Plane, x: f32, y: f32, level: u32) {
    let (py, px) = argmax(m);
    let (ey, ex) = map_cell(x, y, level);
    let d = ((py as f32 - ey).powi(2) + (px as f32 - ex).powi(2)).sqrt();
    assert!(
        d <= 1.5,
        "peak at map [{py}, {px}], expected near [{ey}, {ex}] (distance {d})"
    );
}

#[test]
fn single_bright_disc_is_the_only_roi() {
    let (cx, cy) = (100.0f64, 60.0f64);
    let img = disc(128, 160, cx as f32, cy as f32, 10.0, 200.0, 50.0);
    let out = detector().detect(&Frame::Grey(img));
    assert_eq!(out.rois.detections.len(), 1, "{:?}", out.rois.detections);
    let d = &out.rois.detections[0];
    assert!(d.bbox.x <= cx && d.bbox.right() > cx, "{:?}", d.bbox);
    assert!(d.bbox.y <= cy && d.bbox.bottom() > cy, "{:?}", d.bbox);
    // Level-4 samples sit on level-0 pixels 16·j, while the half-pixel bilinear upsampling
    // of spec §1.7 places them at 16·j + 7.5: the ROI is shifted by up to 7.5 px towards
    // the bottom right (the reference pipeline has the same shift).
    assert!((d.centroid.x - cx).abs() <= 9.0, "{:?}", d.centroid);
    assert!((d.centroid.y - cy).abs() <= 9.0, "{:?}", d.centroid);
    assert_eq!(out.rois.mask.iter().filter(|m| **m).count() as f64, d.area);
}

#[test]
fn sample_grid_upsampling_removes_the_half_pixel_shift() {
    let (cx, cy) = (100.0f64, 60.0f64);
    let img = disc(128, 160, cx as f32, cy as f32, 10.0, 200.0, 50.0);
    let mut params = SaliencyParams::default();
    params.roi.upsample = AcrossScaleInterpolation::BilinearSampleGrid;
    let det = SaliencyDetector::new(params).expect("valid");
    let out = det.detect(&Frame::Grey(img));
    assert_eq!(out.rois.detections.len(), 1, "{:?}", out.rois.detections);
    let c = out.rois.detections[0].centroid;
    assert!((c.x - cx).abs() <= 2.0 && (c.y - cy).abs() <= 2.0, "{c:?}");
}

#[test]
fn uniform_images_give_no_roi_and_no_nan() {
    let det = detector();
    for v in [0.0f32, 1.0, 128.0, 255.0] {
        let grey = Frame::Grey(Plane::from_elem((64, 80), v));
        let rgb = Frame::Rgb(
            RgbFrame::new(
                Plane::from_elem((64, 80), v),
                Plane::from_elem((64, 80), v * 0.5),
                Plane::from_elem((64, 80), 255.0 - v),
            )
            .expect("same shapes"),
        );
        for frame in [grey, rgb] {
            let out = det.detect(&frame);
            assert!(out.rois.detections.is_empty(), "value {v}");
            assert!(
                out.result.saliency.iter().all(|s| s.is_finite()),
                "value {v}"
            );
            assert!(out.rois.mask.iter().all(|m| !m));
        }
    }
}

#[test]
fn red_patch_among_green_patches_wins_the_colour_map() {
    let (h, w) = (192usize, 192usize);
    let (mut r, mut g, b) = (
        Plane::from_elem((h, w), 60.0),
        Plane::from_elem((h, w), 60.0),
        Plane::from_elem((h, w), 60.0),
    );
    // A 4×4 grid of 12×12 patches of equal intensity: green everywhere except one red.
    let red = (2usize, 1usize);
    for gy in 0..4 {
        for gx in 0..4 {
            let (y0, x0) = (24 + gy * 44, 24 + gx * 44);
            for y in y0..y0 + 12 {
                for x in x0..x0 + 12 {
                    if (gy, gx) == red {
                        r[[y, x]] = 180.0;
                        g[[y, x]] = 0.0;
                    } else {
                        r[[y, x]] = 0.0;
                        g[[y, x]] = 180.0;
                    }
                }
            }
        }
    }
    let frame = Frame::Rgb(RgbFrame::new(r, g, b).expect("same shapes"));
    let out = detector().saliency(&frame);
    let c_bar = out.colour.as_ref().expect("colour frame has C̄");
    let (cx, cy) = (24.0 + 44.0 + 5.5, 24.0 + 88.0 + 5.5);
    assert_peak_near(c_bar, cx, cy, 4);
}

#[test]
fn oriented_bar_among_orthogonal_bars_wins_the_orientation_map() {
    // Bars sized for the Gabor carrier (period 7 px at levels 2–4, i.e. 28–112 px at level
    // 0): 16×64 bars on a 4×4 grid with a 96 px pitch, horizontal except one vertical. (On
    // 256 px frames the 2×2 and 1×1 surround levels 7–8 dominate instead: spec §1.2 quotes
    // GBVS on δ = 4 being problematic for small images.)
    let size = 384usize;
    let mut img = Plane::from_elem((size, size), 40.0);
    let odd = (1usize, 2usize);
    for gy in 0..4 {
        for gx in 0..4 {
            let (cy, cx) = (48 + gy * 96, 48 + gx * 96);
            let (hy, hx) = if (gy, gx) == odd { (32, 8) } else { (8, 32) };
            for y in cy - hy..cy + hy {
                for x in cx - hx..cx + hx {
                    img[[y, x]] = 220.0;
                }
            }
        }
    }
    let frame = Frame::Grey(img);
    let out = detector().saliency(&frame);
    assert!(out.colour.is_none());
    assert_peak_near(&out.orientation, 48.0 + 192.0, 48.0 + 96.0, 4);
    // The odd bar is also the most salient location overall.
    assert_peak_near(&out.saliency, 48.0 + 192.0, 48.0 + 96.0, 4);
    // Itti's steerable (Greenspan) filters find it too.
    let greenspan = SaliencyDetector::new(SaliencyParams {
        orientation: OrientationFilter::Greenspan { k: 2.6 },
        ..SaliencyParams::default()
    })
    .expect("valid");
    let out = greenspan.saliency(&frame);
    assert_peak_near(&out.orientation, 48.0 + 192.0, 48.0 + 96.0, 4);
}

#[test]
fn all_42_feature_maps_on_request() {
    let params = SaliencyParams {
        keep_feature_maps: true,
        ..SaliencyParams::default()
    };
    let det = SaliencyDetector::new(params).expect("valid");
    let frame = Frame::Rgb(RgbFrame::from_grey(&disc(
        96, 128, 40.0, 40.0, 8.0, 200.0, 20.0,
    )));
    let res = det.saliency(&frame);
    let maps = res.feature_maps.expect("requested");
    assert_eq!(maps.len(), 42);
    use rocktrack_saliency::FeatureKind::*;
    let count = |k| maps.iter().filter(|m| m.kind == k).count();
    assert_eq!(
        (
            count(Intensity),
            count(RedGreen),
            count(BlueYellow),
            count(Orientation)
        ),
        (6, 6, 6, 24)
    );
    for m in &maps {
        assert_eq!(
            m.map.dim(),
            res.level_dims[m.c],
            "{:?} c={} s={}",
            m.kind,
            m.c,
            m.s
        );
    }
    // Without the request none are kept.
    assert!(detector().saliency(&frame).feature_maps.is_none());
}
