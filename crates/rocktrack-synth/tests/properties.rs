//! Property: for any seed, tiny renders keep every ground-truth invariant.

use proptest::prelude::*;
use rocktrack_synth::{Preset, Scene};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn tiny_frames_have_tight_boxes_inside_the_frame(seed in any::<u64>(), frame in 0usize..3) {
        let params = Preset::Lab
            .params()
            .with_overrides("[image]\nwidth = 32\nheight = 24\nn_frames = 3\n[annotation]\nmin_visible_px = 4")
            .unwrap();
        let scene = Scene::generate(&params, seed).unwrap();
        let f = scene.render_frame(frame);
        prop_assert_eq!(f.image.dim(), (24, 32));
        for b in &f.gt.boxes {
            let id = b.id.0 as u32;
            let mut n = 0u64;
            for ((y, x), &v) in f.ids.indexed_iter() {
                if v == id {
                    n += 1;
                    // Every pixel of the id lies in its box.
                    prop_assert!((x as f64) >= b.bbox.x && (x as f64) < b.bbox.right());
                    prop_assert!((y as f64) >= b.bbox.y && (y as f64) < b.bbox.bottom());
                }
            }
            prop_assert!(n >= 4);
            prop_assert!(b.bbox.right() <= 32.0 && b.bbox.bottom() <= 24.0);
        }
        for v in &f.visibility {
            prop_assert!(v.visible_px <= v.unoccluded_px);
            prop_assert!((0.0..=1.0).contains(&v.visible_fraction));
            prop_assert!((0.0..=1.0).contains(&v.truncation));
        }
    }
}
