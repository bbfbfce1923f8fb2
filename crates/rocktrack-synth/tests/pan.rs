//! Pans over real Mars images (MarsData fixtures, CC BY 4.0) and over a drawn test card.

use std::path::Path;

use rocktrack_core::{BBox, Frame, LabelledBox, Plane, RgbFrame, TrackId};
use rocktrack_io::{ReadOptions, read_binary_mask, read_frame};
use rocktrack_synth::{PanParams, boxes_from_mask, pan_sequence};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../fixtures/synth/");

fn load(stem: &str) -> (RgbFrame, Vec<LabelledBox>) {
    let image = match read_frame(
        Path::new(&format!("{FIXTURES}{stem}.jpg")),
        &ReadOptions::default(),
    )
    .unwrap()
    {
        Frame::Rgb(f) => f,
        Frame::Grey(p) => RgbFrame::from_grey(&p),
    };
    let mask = read_binary_mask(Path::new(&format!("{FIXTURES}{stem}_mask.png"))).unwrap();
    assert_eq!(mask.dim(), image.dim());
    (image, boxes_from_mask(mask.view(), 20))
}

#[test]
fn pans_over_real_images_keep_boxes_inside_and_ids_persistent() {
    for stem in ["ex1", "1044_1044MR0045730180204466E01_DXXX"] {
        let (image, boxes) = load(stem);
        assert!(boxes.len() >= 5, "{stem}: {} components", boxes.len());
        let params = PanParams {
            out_width: 256,
            out_height: 192,
            ..PanParams::default()
        };
        let seq = pan_sequence(&image, &boxes, &params, 40).unwrap();
        assert_eq!(seq.frames.len(), 40);
        let mut prev: Vec<LabelledBox> = Vec::new();
        for labels in &seq.labels {
            for b in &labels.boxes {
                assert!(
                    b.bbox.x >= 0.0
                        && b.bbox.y >= 0.0
                        && b.bbox.right() <= 256.0
                        && b.bbox.bottom() <= 192.0
                );
                assert!(boxes.iter().any(|s| s.id == b.id), "unknown id");
                if let Some(p) = prev
                    .iter()
                    .find(|p| p.id == b.id && p.bbox.area() >= 100.0 && b.bbox.area() >= 100.0)
                {
                    // Smooth motion: the centre moves by a few pixels per frame.
                    let moved = p.bbox.centre().distance(&b.bbox.centre());
                    assert!(
                        moved < 8.0,
                        "{stem}: id {:?} jumped {:?} -> {:?}",
                        b.id,
                        p.bbox,
                        b.bbox
                    );
                }
            }
            prev = labels.boxes.clone();
        }
        // The approach zooms in: boxes grow.
        let area = |l: &rocktrack_core::FrameLabels, id: TrackId| {
            l.boxes.iter().find(|b| b.id == id).map(|b| b.bbox.area())
        };
        let grown = seq.labels[0]
            .boxes
            .iter()
            .filter(|b| area(&seq.labels[39], b.id).is_some_and(|a| a > b.bbox.area() * 1.5))
            .count();
        assert!(grown > 0, "{stem}: no box grew");
    }
}

#[test]
fn pan_boxes_follow_the_content() {
    // A test card: a bright rectangle on black; its box must track the bright pixels.
    let mut p = Plane::zeros((200, 300));
    for y in 80..120 {
        for x in 140..200 {
            p[[y, x]] = 255.0;
        }
    }
    let image = RgbFrame::from_grey(&p);
    let boxes = [LabelledBox {
        id: TrackId(9),
        bbox: BBox::new(140.0, 80.0, 60.0, 40.0).unwrap(),
        confidence: 1.0,
    }];
    let params = PanParams {
        out_width: 120,
        out_height: 80,
        start_centre: [0.5, 0.5],
        end_centre: [0.6, 0.5],
        ..PanParams::default()
    };
    let seq = pan_sequence(&image, &boxes, &params, 6).unwrap();
    for (f, l) in seq.frames.iter().zip(&seq.labels) {
        let b = l.boxes[0].bbox;
        let r = f.r();
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for ((y, x), &v) in r.indexed_iter() {
            if v > 127.0 {
                x0 = x0.min(x);
                y0 = y0.min(y);
                x1 = x1.max(x);
                y1 = y1.max(y);
            }
        }
        let bright = BBox::from_pixel_range(x0, y0, x1, y1);
        assert!(bright.iou(&b) > 0.8, "{bright:?} vs {b:?}");
    }
}

#[test]
fn pans_reject_bad_input() {
    let image = RgbFrame::from_grey(&Plane::zeros((10, 10)));
    let outside = [LabelledBox {
        id: TrackId(1),
        bbox: BBox::new(5.0, 5.0, 10.0, 2.0).unwrap(),
        confidence: 1.0,
    }];
    assert!(pan_sequence(&image, &outside, &PanParams::default(), 3).is_err());
    assert!(pan_sequence(&image, &[], &PanParams::default(), 0).is_err());
    let bad = PanParams {
        end_zoom: 0.0,
        ..PanParams::default()
    };
    assert!(pan_sequence(&image, &[], &bad, 3).is_err());
}
