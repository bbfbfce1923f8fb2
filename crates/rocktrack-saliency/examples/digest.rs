//! Bit-exact fingerprints of the detector's outputs, for optimisation work: `digest` prints one
//! FNV-1a hash per (configuration, frame) over every bit of S, the conspicuity maps, the
//! feature maps, the normalisation log, the quantised map, Otsu's level and the ROIs. Run it
//! before and after a change that must not alter any output and diff the two listings.
//!
//! The frames are the nine saliency parity fixtures, odd-sized crops of them (borders and
//! ⌈n/2⌉ sizes), their grey versions and a procedural rocky plane.

use std::path::Path;

use rocktrack_core::{Frame, RgbFrame};
use rocktrack_io::{ReadOptions, read_frame};
use rocktrack_saliency::{
    AcrossScaleInterpolation, ColourMask, Normalization, NormalizationOrder, Opponency,
    SaliencyDetector, SaliencyParams,
};

use rocktrack_testkit::Fnv64 as Fnv;

fn frames() -> Vec<(String, Frame)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/opencv/saliency/frames");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .expect("fixture frames")
        .map(|e| e.expect("entry").path())
        .collect();
    names.sort();
    let mut out = Vec::new();
    for p in names {
        let name = p.file_stem().expect("stem").to_string_lossy().into_owned();
        let frame = read_frame(&p, &ReadOptions::default()).expect("fixture frame");
        let rgb = frame.to_rgb();
        let (h, w) = rgb.dim();
        let crop = |q: ndarray::ArrayView2<'_, f32>| {
            ndarray::Array2::from_shape_fn((h - 5, w - 5), |(y, x)| q[[y + 3, x + 1]])
        };
        let cropped = RgbFrame::new(crop(rgb.r()), crop(rgb.g()), crop(rgb.b())).expect("crop");
        let grey = (rgb.r().to_owned() + rgb.g() + rgb.b()) / 3.0;
        out.push((format!("{name}_crop"), Frame::Rgb(cropped)));
        out.push((format!("{name}_grey"), Frame::Grey(grey)));
        out.push((name, frame));
    }
    out.push((
        "rocky_plane_301x419".into(),
        Frame::Grey(rocktrack_testkit::rocky_plane(301, 419)),
    ));
    out
}

fn configs() -> Vec<(&'static str, SaliencyParams)> {
    let d = SaliencyParams::default;
    vec![
        ("default", d()),
        (
            "feature_maps",
            SaliencyParams {
                keep_feature_maps: true,
                ..d()
            },
        ),
        ("authors_port", SaliencyParams::authors_port()),
        (
            "level2_literal_absolute_grid",
            SaliencyParams {
                map_level: 2,
                opponency: Opponency::Literal,
                colour_mask: ColourMask::Absolute,
                across_scale: AcrossScaleInterpolation::BilinearSampleGrid,
                ..d()
            },
        ),
        (
            "iterative_reduce_then_n",
            SaliencyParams {
                normalization: Normalization::Iterative { n_iterations: 3 },
                order: NormalizationOrder::ReduceThenN,
                ..d()
            },
        ),
    ]
}

fn main() {
    let frames = frames();
    for (cname, params) in configs() {
        let det = SaliencyDetector::new(params).expect("valid params");
        for (fname, frame) in &frames {
            let out = det.detect(frame);
            let r = &out.result;
            let mut h = Fnv::new();
            h.f32s(r.saliency.iter());
            h.f32s(r.intensity.iter());
            if let Some(c) = &r.colour {
                h.f32s(c.iter());
            }
            h.f32s(r.orientation.iter());
            for m in r.feature_maps.iter().flatten() {
                h.bytes(format!("{:?}", (m.kind, m.c, m.s, m.theta_deg)).as_bytes());
                h.f32s(m.map.iter());
            }
            h.bytes(format!("{:?}", r.normalization_log).as_bytes());
            h.bytes(out.rois.u8_map.as_slice().expect("contiguous"));
            h.bytes(&[out.rois.level]);
            for d in &out.rois.detections {
                for v in [d.bbox.x, d.bbox.y, d.bbox.width, d.bbox.height] {
                    h.f64(v);
                }
                h.f64(d.centroid.x);
                h.f64(d.centroid.y);
                h.f64(d.area);
            }
            println!(
                "{cname:<30} {fname:<26} {:016x} rois={}",
                h.finish(),
                out.rois.detections.len()
            );
        }
    }
}
