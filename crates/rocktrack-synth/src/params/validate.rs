//! The range rules of every scene parameter ([`SceneParams::validate`]), kept apart from
//! the types and defaults in `params.rs` because they are long: one rule per key, in the
//! order of the TOML tables.

use super::*;

impl SceneParams {
    /// Checks every range rule.
    ///
    /// # Errors
    /// [`SynthError::InvalidParam`] naming the first offending key.
    pub fn validate(&self) -> Result<(), SynthError> {
        let f = |key: &'static str, v: f64, ok: bool, reason: &'static str| {
            if ok && v.is_finite() {
                Ok(())
            } else {
                Err(SynthError::InvalidParam {
                    key,
                    value: v.to_string(),
                    reason,
                })
            }
        };
        let i = self;
        f(
            "image.width",
            i.image.width as f64,
            (16..=8192).contains(&i.image.width),
            "must be in 16..=8192",
        )?;
        f(
            "image.height",
            i.image.height as f64,
            (16..=8192).contains(&i.image.height),
            "must be in 16..=8192",
        )?;
        f(
            "image.n_frames",
            i.image.n_frames as f64,
            (1..=100_000).contains(&i.image.n_frames),
            "must be in 1..=100000",
        )?;
        f(
            "image.fps",
            i.image.fps,
            i.image.fps > 0.0,
            "must be positive",
        )?;
        let c = &i.camera;
        f(
            "camera.hfov_deg",
            c.hfov_deg,
            c.hfov_deg > 5.0 && c.hfov_deg < 150.0,
            "must be in (5, 150)",
        )?;
        f(
            "camera.height_m",
            c.height_m,
            c.height_m > 0.0 && c.height_m <= 100.0,
            "must be in (0, 100]",
        )?;
        f(
            "camera.pitch_deg",
            c.pitch_deg,
            c.pitch_deg > -30.0 && c.pitch_deg < 89.0,
            "must be in (-30, 89)",
        )?;
        f(
            "camera.far_m",
            c.far_m,
            c.far_m > c.height_m && c.far_m <= 1000.0,
            "must exceed camera.height_m and be at most 1000",
        )?;
        let t = &i.trajectory;
        f(
            "trajectory.speed_mps",
            t.speed_mps,
            (0.0..=10.0).contains(&t.speed_mps),
            "must be in [0, 10]",
        )?;
        f(
            "trajectory.yaw_rate_dps",
            t.yaw_rate_dps,
            t.yaw_rate_dps.abs() < 90.0,
            "must be in (-90, 90)",
        )?;
        f(
            "trajectory.yaw_wobble_deg",
            t.yaw_wobble_deg,
            t.yaw_wobble_deg.abs() < 90.0,
            "must be in (-90, 90)",
        )?;
        f(
            "trajectory.yaw_wobble_period_s",
            t.yaw_wobble_period_s,
            t.yaw_wobble_period_s > 0.0,
            "must be positive",
        )?;
        f(
            "trajectory.pitch_jitter_deg",
            t.pitch_jitter_deg,
            (0.0..10.0).contains(&t.pitch_jitter_deg),
            "must be in [0, 10)",
        )?;
        f(
            "trajectory.roll_jitter_deg",
            t.roll_jitter_deg,
            (0.0..10.0).contains(&t.roll_jitter_deg),
            "must be in [0, 10)",
        )?;
        f(
            "trajectory.jitter_period_s",
            t.jitter_period_s,
            t.jitter_period_s > 0.0,
            "must be positive",
        )?;
        f(
            "trajectory.clearance_m",
            t.clearance_m,
            t.clearance_m >= 0.0,
            "must be non-negative",
        )?;
        let g = &i.terrain;
        f(
            "terrain.cell_m",
            g.cell_m,
            g.cell_m >= 1e-3 && g.cell_m <= 1.0,
            "must be in [0.001, 1]",
        )?;
        f(
            "terrain.relief_m",
            g.relief_m,
            g.relief_m >= 0.0 && g.relief_m < c.height_m,
            "must be in [0, camera.height_m)",
        )?;
        f(
            "terrain.relief_scale_m",
            g.relief_scale_m,
            g.relief_scale_m > g.cell_m,
            "must exceed terrain.cell_m",
        )?;
        f(
            "terrain.roughness",
            g.roughness,
            g.roughness > 0.0 && g.roughness < 1.0,
            "must be in (0, 1)",
        )?;
        f(
            "terrain.crater_density_per_m2",
            g.crater_density_per_m2,
            (0.0..=10.0).contains(&g.crater_density_per_m2),
            "must be in [0, 10]",
        )?;
        f(
            "terrain.crater_diameter_min_m",
            g.crater_diameter_min_m,
            g.crater_diameter_min_m > 0.0,
            "must be positive",
        )?;
        f(
            "terrain.crater_diameter_max_m",
            g.crater_diameter_max_m,
            g.crater_diameter_max_m >= g.crater_diameter_min_m,
            "must be at least terrain.crater_diameter_min_m",
        )?;
        f(
            "terrain.crater_depth_ratio",
            g.crater_depth_ratio,
            (0.0..=0.5).contains(&g.crater_depth_ratio),
            "must be in [0, 0.5]",
        )?;
        f(
            "terrain.crater_rim_ratio",
            g.crater_rim_ratio,
            (0.0..=0.3).contains(&g.crater_rim_ratio),
            "must be in [0, 0.3]",
        )?;
        for (k, v) in g.albedo_rgb.iter().enumerate() {
            f(
                [
                    "terrain.albedo_rgb[0]",
                    "terrain.albedo_rgb[1]",
                    "terrain.albedo_rgb[2]",
                ][k],
                *v,
                (0.0..=1.0).contains(v),
                "must be in [0, 1]",
            )?;
        }
        f(
            "terrain.albedo_contrast",
            g.albedo_contrast,
            (0.0..1.0).contains(&g.albedo_contrast),
            "must be in [0, 1)",
        )?;
        f(
            "terrain.albedo_scale_m",
            g.albedo_scale_m,
            g.albedo_scale_m > 0.0,
            "must be positive",
        )?;
        f(
            "terrain.grain_contrast",
            g.grain_contrast,
            (0.0..1.0).contains(&g.grain_contrast),
            "must be in [0, 1)",
        )?;
        f(
            "terrain.grain_scale_m",
            g.grain_scale_m,
            g.grain_scale_m > 0.0,
            "must be positive",
        )?;
        f(
            "terrain.pebble_density_per_m2",
            g.pebble_density_per_m2,
            (0.0..=5000.0).contains(&g.pebble_density_per_m2),
            "must be in [0, 5000]",
        )?;
        f(
            "terrain.pebble_diameter_min_m",
            g.pebble_diameter_min_m,
            g.pebble_diameter_min_m > 0.0,
            "must be positive",
        )?;
        f(
            "terrain.pebble_diameter_max_m",
            g.pebble_diameter_max_m,
            g.pebble_diameter_max_m >= g.pebble_diameter_min_m,
            "must be at least terrain.pebble_diameter_min_m",
        )?;
        let r = &i.rocks;
        f(
            "rocks.density_per_m2",
            r.density_per_m2,
            (0.0..=1000.0).contains(&r.density_per_m2),
            "must be in [0, 1000]",
        )?;
        f(
            "rocks.target_per_frame",
            r.target_per_frame,
            (0.0..=1000.0).contains(&r.target_per_frame),
            "must be in [0, 1000]",
        )?;
        f(
            "rocks.diameter_min_m",
            r.diameter_min_m,
            r.diameter_min_m > 0.0,
            "must be positive",
        )?;
        f(
            "rocks.diameter_max_m",
            r.diameter_max_m,
            r.diameter_max_m >= r.diameter_min_m
                && r.diameter_max_m < 2.0 * c.height_m.max(0.5) * 4.0,
            "must be at least rocks.diameter_min_m",
        )?;
        f(
            "rocks.size_decay",
            r.size_decay,
            r.size_decay >= 0.0,
            "must be non-negative",
        )?;
        f(
            "rocks.size_scale",
            r.size_scale,
            r.size_scale > 0.0,
            "must be positive",
        )?;
        f(
            "rocks.height_ratio[0]",
            r.height_ratio[0],
            r.height_ratio[0] > 0.05 && r.height_ratio[0] <= r.height_ratio[1],
            "must be in (0.05, rocks.height_ratio[1]]",
        )?;
        f(
            "rocks.height_ratio[1]",
            r.height_ratio[1],
            r.height_ratio[1] <= 1.5,
            "must be at most 1.5",
        )?;
        f(
            "rocks.embed_fraction[0]",
            r.embed_fraction[0],
            r.embed_fraction[0] >= 0.0 && r.embed_fraction[0] <= r.embed_fraction[1],
            "must be in [0, rocks.embed_fraction[1]]",
        )?;
        f(
            "rocks.embed_fraction[1]",
            r.embed_fraction[1],
            r.embed_fraction[1] < 0.9,
            "must be below 0.9",
        )?;
        f(
            "rocks.n_facets",
            r.n_facets as f64,
            r.n_facets <= 32,
            "must be at most 32",
        )?;
        for (k, v) in r.albedo_rgb.iter().enumerate() {
            f(
                [
                    "rocks.albedo_rgb[0]",
                    "rocks.albedo_rgb[1]",
                    "rocks.albedo_rgb[2]",
                ][k],
                *v,
                (0.0..=1.0).contains(v),
                "must be in [0, 1]",
            )?;
        }
        f(
            "rocks.albedo_spread",
            r.albedo_spread,
            (0.0..1.0).contains(&r.albedo_spread),
            "must be in [0, 1)",
        )?;
        f(
            "rocks.texture_contrast",
            r.texture_contrast,
            (0.0..1.0).contains(&r.texture_contrast),
            "must be in [0, 1)",
        )?;
        if let Placement::Clustered {
            rocks_per_cluster,
            radius_m,
        } = r.placement
        {
            f(
                "rocks.placement.rocks_per_cluster",
                rocks_per_cluster,
                (1.0..=1000.0).contains(&rocks_per_cluster),
                "must be in [1, 1000]",
            )?;
            f(
                "rocks.placement.radius_m",
                radius_m,
                radius_m > 0.0,
                "must be positive",
            )?;
        }
        let l = &i.lighting;
        f(
            "lighting.sun_elevation_deg",
            l.sun_elevation_deg,
            l.sun_elevation_deg >= 3.0 && l.sun_elevation_deg <= 90.0,
            "must be in [3, 90]",
        )?;
        f(
            "lighting.sun_azimuth_deg",
            l.sun_azimuth_deg,
            l.sun_azimuth_deg.abs() <= 360.0,
            "must be in [-360, 360]",
        )?;
        f(
            "lighting.sun_irradiance",
            l.sun_irradiance,
            l.sun_irradiance >= 0.0,
            "must be non-negative",
        )?;
        f(
            "lighting.ambient",
            l.ambient,
            l.ambient >= 0.0,
            "must be non-negative",
        )?;
        for v in l.sky_zenith_rgb.iter().chain(l.sky_horizon_rgb.iter()) {
            f(
                "lighting.sky_*_rgb",
                *v,
                (0.0..=1.0).contains(v),
                "must be in [0, 1]",
            )?;
        }
        f(
            "lighting.haze_distance_m",
            l.haze_distance_m,
            l.haze_distance_m >= 0.0,
            "must be non-negative",
        )?;
        f(
            "lighting.contact_occlusion",
            l.contact_occlusion,
            (0.0..=1.0).contains(&l.contact_occlusion),
            "must be in [0, 1]",
        )?;
        f(
            "lighting.lunar_lambert_l",
            l.lunar_lambert_l,
            (0.0..=1.0).contains(&l.lunar_lambert_l),
            "must be in [0, 1]",
        )?;
        let s = &i.sensor;
        f(
            "sensor.exposure",
            s.exposure,
            s.exposure > 0.0,
            "must be positive",
        )?;
        f(
            "sensor.gamma",
            s.gamma,
            s.gamma >= 0.5 && s.gamma <= 4.0,
            "must be in [0.5, 4]",
        )?;
        f(
            "sensor.full_well_e",
            s.full_well_e,
            s.full_well_e >= 10.0,
            "must be at least 10",
        )?;
        f(
            "sensor.read_noise_e",
            s.read_noise_e,
            s.read_noise_e >= 0.0,
            "must be non-negative",
        )?;
        f(
            "sensor.vignetting",
            s.vignetting,
            (0.0..1.0).contains(&s.vignetting),
            "must be in [0, 1)",
        )?;
        f(
            "sensor.blur_sigma_px",
            s.blur_sigma_px,
            (0.0..=3.0).contains(&s.blur_sigma_px),
            "must be in [0, 3]",
        )?;
        let a = &i.annotation;
        f(
            "annotation.min_visible_fraction",
            a.min_visible_fraction,
            (0.0..=1.0).contains(&a.min_visible_fraction),
            "must be in [0, 1]",
        )?;
        f(
            "annotation.max_truncation",
            a.max_truncation,
            (0.0..=1.0).contains(&a.max_truncation),
            "must be in [0, 1]",
        )?;
        Ok(())
    }
}
