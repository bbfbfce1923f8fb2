//! Hu-shape tracker on synthetic detection streams (spec §2.8, paper §3.2 eq. 10).
//!
//! `shaped(x, y, g)` builds a descriptor whose only Hu moment above 1e-5 is `h1 = 10^(1/g)`, so
//! the I1 distance between two of them is exactly `|g_a − g_b|` up to rounding.

mod common;

use common::{ids, pt, run, shaped};
use rocktrack_contour::{DegenerateRule, ShapeDistance, ShapeMetric, shape_distance};
use rocktrack_core::{Detection, ShapeDescriptor};
use rocktrack_track::{Gate, ShapeAssignment, ShapeParams, ShapeTracker, TrackError, Tracker};

fn tracker(params: ShapeParams) -> ShapeTracker {
    ShapeTracker::new(params, 640).expect("valid parameters")
}

fn with(assignment: ShapeAssignment) -> ShapeParams {
    ShapeParams {
        assignment,
        ..ShapeParams::default()
    }
}

const MODES: [ShapeAssignment; 2] = [ShapeAssignment::Greedy, ShapeAssignment::Hungarian];

#[test]
fn the_helper_builds_the_intended_distance() {
    let (a, b) = (shaped(0.0, 0.0, -0.5), shaped(0.0, 0.0, -0.44));
    let d = shape_distance(
        &a.shape.unwrap(),
        &b.shape.unwrap(),
        ShapeMetric::I1,
        DegenerateRule::OpenCv4,
    );
    assert!(matches!(d, ShapeDistance::Value(v) if (v - 0.06).abs() < 1e-12));
}

#[test]
fn similar_shapes_keep_ids_anywhere_in_the_frame() {
    // Hu moments are position-invariant and there is no spatial gate by default: a shape that
    // jumps across the frame keeps its id.
    let frames = vec![
        vec![shaped(10.0, 10.0, -0.3), shaped(100.0, 10.0, -0.6)],
        vec![shaped(500.0, 400.0, -0.61), shaped(20.0, 10.0, -0.31)],
        vec![shaped(20.0, 300.0, -0.305), shaped(600.0, 10.0, -0.62)],
    ];
    for mode in MODES {
        let mut tr = tracker(with(mode));
        assert_eq!(run(&mut tr, &frames), [vec![0, 1], vec![1, 0], vec![0, 1]]);
        assert_eq!(tr.n_issued(), 2);
    }
}

#[test]
fn threshold_accepts_below_and_rejects_above() {
    for mode in MODES {
        let mut tr = tracker(ShapeParams {
            max_cost: 0.05,
            ..with(mode)
        });
        tr.update(vec![shaped(0.0, 0.0, -0.5), shaped(0.0, 0.0, -0.8)]);
        // −0.5 → −0.4500001 costs just under 0.05; −0.8 → −0.7 costs 0.1.
        let out = tr.update(vec![shaped(0.0, 0.0, -0.4500001), shaped(0.0, 0.0, -0.7)]);
        assert_eq!(ids(&out), [0, 2], "{mode:?}");
    }
    // The threshold is inclusive: with τ = 0 an identical shape (cost exactly 0) still matches.
    let exact = ShapeParams {
        max_cost: 0.0,
        ..ShapeParams::default()
    };
    let frames = vec![vec![shaped(0.0, 0.0, -0.5)], vec![shaped(3.0, 0.0, -0.5)]];
    assert_eq!(run(&mut tracker(exact), &frames)[1], [0]);
    // The default threshold is the authors' 0.1.
    assert_eq!(ShapeParams::default().max_cost, 0.1);
}

#[test]
fn greedy_is_suboptimal_hungarian_is_optimal() {
    // Costs (I1): c0–A 0.06, c0–B 0.04, c1–A 0.17 (> τ), c1–B 0.07. Greedy takes c0–B first
    // and c1 is left without an admissible partner; Hungarian matches both (total 0.13).
    let frames = vec![
        vec![shaped(0.0, 0.0, -0.5), shaped(50.0, 0.0, -0.4)],
        vec![shaped(0.0, 0.0, -0.44), shaped(50.0, 0.0, -0.33)],
    ];
    let greedy = run(&mut tracker(with(ShapeAssignment::Greedy)), &frames);
    let hungarian = run(&mut tracker(with(ShapeAssignment::Hungarian)), &frames);
    assert_eq!(greedy[1], [1, 2]);
    assert_eq!(hungarian[1], [0, 1]);
}

#[test]
fn degenerate_comparisons_are_inadmissible() {
    let zero = |x: f64| {
        let mut d = pt(x, 0.0);
        d.shape = Some(ShapeDescriptor { hu: [0.0; 7] });
        d
    };
    // OpenCV-4 rule: one all-zero shape against a real one is Incomparable, never matched.
    let frames = vec![
        vec![zero(0.0)],
        vec![shaped(0.0, 0.0, -0.5)],
        vec![zero(0.0)],
    ];
    assert_eq!(
        run(&mut tracker(ShapeParams::default()), &frames),
        [vec![0], vec![1], vec![2]]
    );
    // Two all-zero shapes are at distance 0: a "perfect match" under OpenCV 4, and exactly what
    // the authors' `0 < I1` test rejects (it was written for OpenCV 2.4, where every degenerate
    // comparison is 0).
    let frames = vec![vec![zero(0.0)], vec![zero(0.0)]];
    assert_eq!(run(&mut tracker(ShapeParams::default()), &frames)[1], [0]);
    let authors = ShapeParams {
        degenerate: DegenerateRule::OpenCv2,
        reject_zero: true,
        ..ShapeParams::default()
    };
    assert_eq!(run(&mut tracker(authors), &frames)[1], [1]);
    // OpenCV 2 without the zero test: the all-zero shape matches a real one (distance 0).
    let opencv2 = ShapeParams {
        degenerate: DegenerateRule::OpenCv2,
        ..ShapeParams::default()
    };
    let frames = vec![vec![zero(0.0)], vec![shaped(0.0, 0.0, -0.5)]];
    assert_eq!(run(&mut tracker(opencv2), &frames)[1], [0]);
}

#[test]
fn identical_shapes_are_a_perfect_match_by_default() {
    let frames = vec![vec![shaped(0.0, 0.0, -0.5)], vec![shaped(9.0, 9.0, -0.5)]];
    assert_eq!(run(&mut tracker(ShapeParams::default()), &frames)[1], [0]);
    let strict = ShapeParams {
        reject_zero: true,
        ..ShapeParams::default()
    };
    assert_eq!(run(&mut tracker(strict), &frames)[1], [1]);
}

#[test]
fn detections_without_a_shape_are_never_matched() {
    let frames = vec![
        vec![pt(0.0, 0.0), shaped(10.0, 0.0, -0.5)],
        vec![pt(0.0, 0.0), shaped(10.0, 0.0, -0.5)],
    ];
    assert_eq!(
        run(&mut tracker(ShapeParams::default()), &frames),
        [vec![0, 1], vec![2, 1]]
    );
}

#[test]
fn optional_spatial_gate() {
    let frames = vec![vec![shaped(0.0, 0.0, -0.5)], vec![shaped(40.0, 0.0, -0.5)]];
    let gated = ShapeParams {
        gate: Gate::FractionOfWidth(0.05),
        ..ShapeParams::default()
    };
    assert_eq!(run(&mut tracker(gated), &frames)[1], [1]);
    let wide = ShapeParams {
        gate: Gate::Pixels(40.0),
        ..ShapeParams::default()
    };
    assert_eq!(run(&mut tracker(wide), &frames)[1], [0]);
}

#[test]
fn metrics_are_selectable() {
    // I2 of the helper shapes is |log10 h1_a − log10 h1_b| = |1/g_a − 1/g_b|: for g −0.5 and
    // −0.44 that is 0.2727 (> 0.1), while I1 is 0.06.
    let frames = vec![vec![shaped(0.0, 0.0, -0.5)], vec![shaped(0.0, 0.0, -0.44)]];
    assert_eq!(run(&mut tracker(ShapeParams::default()), &frames)[1], [0]);
    let i2 = ShapeParams {
        metric: ShapeMetric::I2,
        ..ShapeParams::default()
    };
    assert_eq!(run(&mut tracker(i2), &frames)[1], [1]);
    let i2_wide = ShapeParams {
        max_cost: 0.3,
        ..i2
    };
    assert_eq!(run(&mut tracker(i2_wide), &frames)[1], [0]);
}

#[test]
fn births_deaths_and_missed_frames() {
    let frames: Vec<Vec<Detection>> = vec![
        vec![shaped(0.0, 0.0, -0.5), shaped(0.0, 0.0, -0.8)],
        vec![shaped(0.0, 0.0, -0.8)],
        vec![
            shaped(0.0, 0.0, -0.5),
            shaped(0.0, 0.0, -0.8),
            shaped(0.0, 0.0, -0.2),
        ],
    ];
    let out = run(&mut tracker(ShapeParams::default()), &frames);
    assert_eq!(out, [vec![0, 1], vec![1], vec![2, 1, 3]]);
    let survive = ShapeParams {
        max_missed: 1,
        ..ShapeParams::default()
    };
    let out = run(&mut tracker(survive), &frames);
    assert_eq!(out, [vec![0, 1], vec![1], vec![0, 1, 2]]);
}

#[test]
fn invalid_parameters_and_toml() {
    for bad in [-0.1, f64::NAN] {
        let err = ShapeTracker::new(
            ShapeParams {
                max_cost: bad,
                ..ShapeParams::default()
            },
            640,
        )
        .unwrap_err();
        assert!(matches!(
            err,
            TrackError::InvalidParameter {
                name: "max_cost",
                ..
            }
        ));
    }
    let p: ShapeParams = toml::from_str(
        r#"
        metric = "i3"
        degenerate = "opencv2"
        max_cost = 0.2
        reject_zero = true
        assignment = "hungarian"
        gate = { kind = "pixels", value = 50.0 }
        max_missed = 1
        "#,
    )
    .unwrap();
    assert_eq!(
        p,
        ShapeParams {
            metric: ShapeMetric::I3,
            degenerate: DegenerateRule::OpenCv2,
            max_cost: 0.2,
            reject_zero: true,
            assignment: ShapeAssignment::Hungarian,
            gate: Gate::Pixels(50.0),
            max_missed: 1,
            max_detections: ShapeParams::DEFAULT_MAX_DETECTIONS,
        }
    );
    assert_eq!(
        toml::from_str::<ShapeParams>("").unwrap(),
        ShapeParams::default()
    );
    assert!(toml::from_str::<ShapeParams>("threshold = 0.1").is_err());
}
