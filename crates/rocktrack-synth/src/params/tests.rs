use super::*;

#[test]
fn presets_parse_and_match_paper_sizes() {
    let sizes: Vec<_> = Preset::ALL
        .iter()
        .map(|p| {
            let q = p.params();
            (q.image.width, q.image.height, q.image.n_frames)
        })
        .collect();
    assert_eq!(
        sizes,
        vec![(640, 480, 230), (512, 512, 111), (512, 384, 54)]
    );
    assert_eq!(Preset::Lab.params().image.fps, 15.0);
    assert_eq!(Preset::Seeker.params().image.fps, 5.0);
    for p in Preset::ALL {
        let q = p.params();
        let back = SceneParams::from_toml_str(&q.to_toml_string(), "roundtrip").unwrap();
        assert_eq!(back, q);
    }
}

#[test]
fn unknown_keys_are_named() {
    let err = SceneParams::from_toml_str("[camera]\npich_deg = 3\n", "x.toml").unwrap_err();
    assert!(err.to_string().contains("pich_deg"), "{err}");
    let err = Preset::Pangu
        .params()
        .with_overrides("[camera]\nfoo = 1")
        .unwrap_err();
    assert_eq!(
        err,
        SynthError::UnknownKey {
            key: "camera.foo".into()
        }
    );
}

#[test]
fn invalid_values_are_rejected_with_key() {
    let err = Preset::Lab
        .params()
        .with_overrides("sensor.gamma = 9.0")
        .unwrap_err();
    assert!(
        matches!(
            err,
            SynthError::InvalidParam {
                key: "sensor.gamma",
                ..
            }
        ),
        "{err}"
    );
    let err = Preset::Lab
        .params()
        .with_overrides("image.width = \"wide\"")
        .unwrap_err();
    assert!(err.to_string().contains("width"), "{err}");
}

#[test]
fn placement_kind_can_be_switched() {
    let p = Preset::Pangu
        .params()
        .with_overrides(
            "[rocks.placement]\nkind = \"clustered\"\nrocks_per_cluster = 3.0\nradius_m = 0.5",
        )
        .unwrap();
    assert_eq!(
        p.rocks.placement,
        Placement::Clustered {
            rocks_per_cluster: 3.0,
            radius_m: 0.5
        }
    );
    assert_eq!(Preset::from_name("SEEKER").unwrap(), Preset::Seeker);
    assert!(Preset::from_name("mars").is_err());
}
