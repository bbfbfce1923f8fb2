//! `rocktrack saliency`'s figures (the paper's Fig. 2 and 3, and the saliency histogram with
//! Otsu's level) and raw arrays as NumPy `.npy` files.

use rocktrack_core::ndarray::ArrayView2;
use rocktrack_saliency::SaliencyDetection;
use rocktrack_viz::{Canvas, Colouring, Mark, Rgb, histogram_figure, map_figure};

/// A `.npy` (format 1.0) file of a little-endian `float32` array in C order: what
/// `numpy.load` reads back exactly.
pub(crate) fn npy_f32(a: ArrayView2<'_, f32>) -> Vec<u8> {
    let (h, w) = a.dim();
    let dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': ({h}, {w}), }}");
    // Magic (6) + version (2) + header length (2) + header, padded with spaces to a multiple
    // of 64 and ended by a newline.
    let unpadded = 10 + dict.len() + 1;
    let pad = unpadded.next_multiple_of(64) - unpadded;
    let header = format!("{dict}{}\n", " ".repeat(pad));
    let mut out = Vec::with_capacity(10 + header.len() + 4 * h * w);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    // Invariant: the header is well under 64 KiB (a short dict and < 64 bytes of padding).
    out.extend_from_slice(
        &u16::try_from(header.len())
            .unwrap_or(u16::MAX)
            .to_le_bytes(),
    );
    out.extend_from_slice(header.as_bytes());
    for v in a.iter() {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// The figure files of one saliency run on `frame_rgb`: `(file name, canvas)`.
pub(crate) fn saliency_figures(base: &Canvas, det: &SaliencyDetection) -> Vec<(String, Canvas)> {
    let (h, w) = (base.height(), base.width());
    let r = &det.result;
    let mut files: Vec<(String, Canvas)> = Vec::new();
    let mut heat = base.clone();
    heat.overlay_heat(r.saliency.view(), 0.55);
    heat.outline_mask(det.rois.mask.view(), Rgb(255, 255, 255));
    files.push(("saliency_overlay.png".into(), heat));
    files.push((
        "saliency_map.png".into(),
        map_figure(r.saliency.view(), h, w, Colouring::Heat, "saliency S"),
    ));
    let mut maps: Vec<(&str, ArrayView2<'_, f32>)> = vec![("intensity", r.intensity.view())];
    if let Some(c) = &r.colour {
        maps.push(("colour", c.view()));
    }
    maps.push(("orientation", r.orientation.view()));
    for (name, map) in maps {
        files.push((
            format!("conspicuity_{name}.png"),
            map_figure(map, h, w, Colouring::Grey, name),
        ));
    }
    files.push((
        "roi_mask.png".into(),
        Canvas::from_mask(det.rois.mask.view()),
    ));
    let mut rois = base.clone();
    rois.outline_mask(det.rois.mask.view(), Rgb(255, 230, 40));
    for (i, d) in det.rois.detections.iter().enumerate() {
        rois.draw_labelled_box(&d.bbox, &format!("{}", i + 1), Rgb(255, 60, 60));
    }
    files.push(("rois.png".into(), rois));
    let mut counts = [0u64; 256];
    for &v in &det.rois.u8_map {
        counts[usize::from(v)] += 1;
    }
    files.push((
        "histogram.png".into(),
        histogram_figure(
            &counts,
            &[Mark {
                level: usize::from(det.rois.level),
                label: format!("Otsu t* = {}", det.rois.level),
                colour: Rgb(220, 30, 30),
            }],
            "saliency map (frame size, 8-bit) and Otsu's level; ROIs are > t*",
        ),
    ));
    files
}

/// The raw maps at map resolution: `(file name, npy bytes)`.
pub(crate) fn saliency_arrays(det: &SaliencyDetection) -> Vec<(String, Vec<u8>)> {
    let r = &det.result;
    let mut out = vec![
        ("saliency.npy".to_string(), npy_f32(r.saliency.view())),
        (
            "conspicuity_intensity.npy".to_string(),
            npy_f32(r.intensity.view()),
        ),
    ];
    if let Some(c) = &r.colour {
        out.push(("conspicuity_colour.npy".into(), npy_f32(c.view())));
    }
    out.push((
        "conspicuity_orientation.npy".into(),
        npy_f32(r.orientation.view()),
    ));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn npy_header_is_aligned_and_data_little_endian() {
        let a = rocktrack_core::ndarray::Array2::from_shape_fn((2, 3), |(y, x)| (3 * y + x) as f32);
        let bytes = npy_f32(a.view());
        assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00");
        let hlen = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
        assert!(header.contains("'shape': (2, 3)") && header.ends_with('\n'));
        let data = &bytes[10 + hlen..];
        assert_eq!(data.len(), 24);
        assert_eq!(f32::from_le_bytes(data[20..24].try_into().unwrap()), 5.0);
    }
}
