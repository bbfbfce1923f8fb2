use super::*;
use rocktrack_core::Plane;

#[test]
fn streamed_and_stored_quantisation_agree() {
    use rocktrack_pyramid::AcrossScaleInterpolation as I;
    let maps = [
        Plane::from_shape_fn((6, 8), |(y, x)| ((x * 13 + y * 7) % 11) as f32 + 0.25),
        Plane::from_shape_fn((1, 9), |(_, x)| (x as f32 * 0.7).sin() * 3.0),
        Plane::from_shape_fn((7, 1), |(y, _)| 1.0e6 + y as f32 * 0.125),
        Plane::from_shape_fn((30, 40), |(y, x)| ((x * x + 3 * y) % 17) as f32 * 0.01),
    ];
    for s in &maps {
        for upsample in [I::Bilinear, I::BilinearSampleGrid, I::Nearest] {
            for dim in [(50, 70), (1, 1), (3, 129), (480, 640)] {
                let params = RoiParams {
                    upsample,
                    ..RoiParams::default()
                };
                let mut scratch = RoiScratch::default();
                let (streamed, hist) = quantize_streamed(s.view(), dim, &params, &mut scratch);
                let up = rocktrack_pyramid::resample(s.view(), dim, params.upsample);
                let stored = u8_from_plane_minmax_f32(up.view());
                assert_eq!(streamed, stored, "{:?} -> {dim:?} {upsample:?}", s.dim());
                assert_eq!(hist, Histogram::from_u8(stored.view()));
            }
        }
    }
}
