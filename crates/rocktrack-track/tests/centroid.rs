//! Nearest-centroid tracker on synthetic detection streams (spec §1.9, paper eq. 4).

mod common;

use common::{det, ids, pt, run};
use rocktrack_core::{Detection, Point, TrackId};
use rocktrack_track::{
    AreaMeasure, CentroidAssignment, CentroidParams, CentroidTracker, Gate, TrackError, TrackPoint,
    Tracker,
};

fn tracker(params: CentroidParams) -> CentroidTracker {
    CentroidTracker::new(params, 640).expect("valid parameters")
}

fn with(assignment: CentroidAssignment, gate: Gate) -> CentroidParams {
    CentroidParams {
        assignment,
        gate,
        ..CentroidParams::default()
    }
}

const ONE_TO_ONE: [CentroidAssignment; 3] = [
    CentroidAssignment::AuthorsPort,
    CentroidAssignment::Greedy,
    CentroidAssignment::Hungarian,
];

#[test]
fn constant_velocity_points_keep_their_ids() {
    // Five objects 60 px apart, each moving 3–7 px per frame (below the 32 px gate).
    let velocities = [
        (3.0, 0.0),
        (-4.0, 2.0),
        (5.0, 5.0),
        (0.0, -7.0),
        (-2.0, -2.0),
    ];
    let frames: Vec<Vec<Detection>> = (0..100)
        .map(|t| {
            let t = t as f64;
            velocities
                .iter()
                .enumerate()
                .map(|(k, (vx, vy))| pt(100.0 + 60.0 * k as f64 + vx * t, 400.0 + vy * t))
                .collect()
        })
        .collect();
    for mode in ONE_TO_ONE
        .into_iter()
        .chain([CentroidAssignment::PaperLiteral])
    {
        let mut tr = tracker(with(mode, Gate::DEFAULT));
        let out = run(&mut tr, &frames);
        for frame in &out {
            assert_eq!(frame, &[0, 1, 2, 3, 4], "{mode:?}");
        }
        assert_eq!(tr.n_issued(), 5, "{mode:?}");
    }
}

/// Two objects A (moving right) and B, 10 px apart; in the next frame the current detection
/// c0 is 6 px from A and 4 px from B, c1 is 17 px from A and 7 px from B.
///
/// Greedy takes the closest pair first (c0–B, 4 px) and is left with c1–A (17 px): the ids
/// swap (total 21 px) or, with a 10 px gate, c1 becomes a new track. Hungarian finds the
/// optimum c0–A + c1–B (13 px) in both cases.
fn crossing_frames() -> Vec<Vec<Detection>> {
    vec![
        vec![pt(100.0, 100.0), pt(110.0, 100.0)],
        vec![pt(106.0, 100.0), pt(117.0, 100.0)],
    ]
}

#[test]
fn crossing_objects_greedy_is_suboptimal_hungarian_is_optimal() {
    let frames = crossing_frames();
    let greedy = run(
        &mut tracker(with(CentroidAssignment::Greedy, Gate::None)),
        &frames,
    );
    let hungarian = run(
        &mut tracker(with(CentroidAssignment::Hungarian, Gate::None)),
        &frames,
    );
    assert_eq!(greedy, [vec![0, 1], vec![1, 0]], "greedy swaps the ids");
    assert_eq!(hungarian, [vec![0, 1], vec![0, 1]], "hungarian keeps them");

    // With a 10 px gate, greedy loses a match; Hungarian maximises the number of matches.
    let gate = Gate::Pixels(10.0);
    let greedy = run(
        &mut tracker(with(CentroidAssignment::Greedy, gate)),
        &frames,
    );
    let hungarian = run(
        &mut tracker(with(CentroidAssignment::Hungarian, gate)),
        &frames,
    );
    assert_eq!(greedy, [vec![0, 1], vec![1, 2]]);
    assert_eq!(hungarian, [vec![0, 1], vec![0, 1]]);
}

#[test]
fn hungarian_prefers_more_matches_over_lower_total() {
    // c0 is 1 px from A and 9 px from B; c1 is 9 px from A only (B is 19 px away, beyond
    // the gate). One match c0–A costs 1 px; two matches c0–B + c1–A cost 18 px. The rule is
    // "most matches first", so Hungarian takes the two; greedy takes c0–A and loses c1.
    let frames = vec![
        vec![pt(100.0, 100.0), pt(110.0, 100.0)],
        vec![pt(101.0, 100.0), pt(91.0, 100.0)],
    ];
    let gate = Gate::Pixels(10.0);
    let hungarian = run(
        &mut tracker(with(CentroidAssignment::Hungarian, gate)),
        &frames,
    );
    let greedy = run(
        &mut tracker(with(CentroidAssignment::Greedy, gate)),
        &frames,
    );
    assert_eq!(hungarian[1], [1, 0]);
    assert_eq!(greedy[1], [0, 2]);
}

#[test]
fn births_and_deaths() {
    let frames = vec![
        vec![pt(100.0, 100.0), pt(300.0, 100.0)],
        // B dies, C is born far away.
        vec![pt(103.0, 100.0), pt(500.0, 300.0)],
        // B reappears where it was: its track ended, so it is a new object.
        vec![pt(300.0, 100.0), pt(106.0, 100.0), pt(503.0, 300.0)],
        // An empty frame ends every track.
        vec![],
        vec![pt(106.0, 100.0)],
    ];
    for mode in ONE_TO_ONE {
        let out = run(&mut tracker(with(mode, Gate::DEFAULT)), &frames);
        assert_eq!(
            out,
            [vec![0, 1], vec![0, 2], vec![3, 0, 2], vec![], vec![4]],
            "{mode:?}"
        );
    }
}

/// Paper eq. 4 read literally has no exclusivity and no gate. Its known flaw: when an object
/// splits into two detections (or a new object appears next to a tracked one), both current
/// detections inherit the one previous id, and a detection anywhere in the frame inherits
/// some id.
#[test]
fn paper_literal_reproduces_its_flaw() {
    let mut tr = tracker(CentroidParams::paper_literal());
    assert_eq!(ids(&tr.update(vec![pt(100.0, 100.0)])), [0]);
    let out = tr.update(vec![pt(98.0, 100.0), pt(104.0, 100.0), pt(600.0, 470.0)]);
    assert_eq!(ids(&out), [0, 0, 0], "three detections inherit one id");
    // The duplicated id propagates: both copies are candidates for the next frame.
    let out = tr.update(vec![pt(99.0, 100.0), pt(601.0, 470.0)]);
    assert_eq!(ids(&out), [0, 0]);
    assert_eq!(tr.n_issued(), 1);
    // One-to-one modes give distinct ids for the same stream.
    for mode in ONE_TO_ONE {
        let mut tr = tracker(with(mode, Gate::None));
        tr.update(vec![pt(100.0, 100.0)]);
        let out = ids(&tr.update(vec![pt(98.0, 100.0), pt(104.0, 100.0), pt(600.0, 470.0)]));
        assert_eq!(out, [0, 1, 2], "{mode:?}");
    }
}

#[test]
fn distance_gates_reject_far_matches() {
    for mode in ONE_TO_ONE
        .into_iter()
        .chain([CentroidAssignment::PaperLiteral])
    {
        // Pixels: the radius is inclusive.
        let mut tr = tracker(with(mode, Gate::Pixels(10.0)));
        tr.update(vec![pt(100.0, 100.0), pt(300.0, 100.0)]);
        let out = tr.update(vec![pt(110.0, 100.0), pt(311.0, 100.0)]);
        assert_eq!(ids(&out), [0, 2], "{mode:?}");

        // Fraction of width: 0.05 × 200 px = 10 px.
        let mut tr = CentroidTracker::new(with(mode, Gate::FractionOfWidth(0.05)), 200).unwrap();
        assert_eq!(tr.gate_px(), 10.0);
        tr.update(vec![pt(100.0, 100.0), pt(300.0, 100.0)]);
        let out = tr.update(vec![pt(106.0, 108.0), pt(306.0, 108.1)]);
        assert_eq!(ids(&out), [0, 2], "{mode:?}");
    }
    // The default is 32 px at 640 px and scales with the width.
    let default = CentroidParams::default();
    assert_eq!(CentroidTracker::new(default, 640).unwrap().gate_px(), 32.0);
    assert_eq!(CentroidTracker::new(default, 1280).unwrap().gate_px(), 64.0);
    let mut tr = tracker(default);
    tr.update(vec![pt(100.0, 100.0)]);
    assert_eq!(ids(&tr.update(vec![pt(132.0, 100.0)])), [0]);
    assert_eq!(ids(&tr.update(vec![pt(164.5, 100.0)])), [1]);
}

#[test]
fn area_gate_is_strict_and_optional() {
    // Ratio 4: the admissible interval for area_t / 100 is the open (0.25, 4).
    let cases = [
        (399.0, true),
        (400.0, false),
        (26.0, true),
        (25.0, false),
        (0.0, false),
    ];
    for (area, kept) in cases {
        let mut tr = tracker(CentroidParams::default());
        tr.update(vec![det(100.0, 100.0, 100.0)]);
        let id = ids(&tr.update(vec![det(101.0, 100.0, area)]))[0];
        assert_eq!(id == 0, kept, "area {area}");
    }
    let mut tr = tracker(CentroidParams {
        area_ratio: None,
        ..CentroidParams::default()
    });
    tr.update(vec![det(100.0, 100.0, 100.0)]);
    assert_eq!(ids(&tr.update(vec![det(101.0, 100.0, 5000.0)])), [0]);
    // A tighter ratio, comparing box areas instead of pixel areas.
    let mut tr = tracker(CentroidParams {
        area_ratio: Some(1.5),
        area_measure: AreaMeasure::Bbox,
        ..CentroidParams::default()
    });
    let mut big_box = det(100.0, 100.0, 100.0);
    big_box.bbox.width *= 2.0;
    tr.update(vec![det(100.0, 100.0, 100.0)]);
    assert_eq!(ids(&tr.update(vec![big_box])), [1]);
}

#[test]
fn t2_fallback_recovers_a_detection_missed_for_one_frame() {
    let frames = vec![
        vec![pt(100.0, 100.0), pt(300.0, 100.0)],
        vec![pt(302.0, 100.0)],
        vec![pt(103.0, 100.0), pt(304.0, 100.0)],
    ];
    for mode in ONE_TO_ONE
        .into_iter()
        .chain([CentroidAssignment::PaperLiteral])
    {
        let gated = CentroidParams {
            assignment: mode,
            ..CentroidParams::default()
        };
        let on = CentroidParams {
            fallback_t2: true,
            ..gated
        };
        assert_eq!(run(&mut tracker(gated), &frames)[2], [2, 1], "{mode:?}");
        assert_eq!(run(&mut tracker(on), &frames)[2], [0, 1], "{mode:?}");
    }
    // Two frames missed: t−2 is not enough.
    let on = CentroidParams {
        fallback_t2: true,
        ..CentroidParams::default()
    };
    let frames = vec![
        vec![pt(100.0, 100.0)],
        vec![],
        vec![],
        vec![pt(100.0, 100.0)],
    ];
    assert_eq!(run(&mut tracker(on), &frames)[3], [1]);
}

#[test]
fn t2_fallback_never_duplicates_an_id() {
    // Frame 2's second detection is unmatched after t−1 (the only t−1 detection went to the
    // first one); its t−2 candidate carries id 0, already used in frame 2, so it is new.
    let on = CentroidParams {
        fallback_t2: true,
        ..CentroidParams::default()
    };
    let frames = vec![
        vec![pt(100.0, 100.0)],
        vec![pt(100.0, 100.0)],
        vec![pt(100.0, 100.0), pt(105.0, 100.0)],
    ];
    assert_eq!(
        run(&mut tracker(on), &frames),
        [vec![0], vec![0], vec![0, 1]]
    );
}

#[test]
fn max_missed_tracks_survive_at_their_last_position() {
    let params = CentroidParams {
        max_missed: 2,
        ..CentroidParams::default()
    };
    // Missing for two frames: the track survives.
    let frames = vec![
        vec![pt(100.0, 100.0)],
        vec![],
        vec![],
        vec![pt(110.0, 100.0)],
    ];
    assert_eq!(run(&mut tracker(params), &frames)[3], [0]);
    // Missing for three frames: it has ended.
    let frames = vec![
        vec![pt(100.0, 100.0)],
        vec![],
        vec![],
        vec![],
        vec![pt(110.0, 100.0)],
    ];
    assert_eq!(run(&mut tracker(params), &frames)[4], [1]);
    // It waits at its last position (no motion model): the gate is measured from there.
    let frames = vec![vec![pt(100.0, 100.0)], vec![], vec![pt(133.0, 100.0)]];
    assert_eq!(run(&mut tracker(params), &frames)[2], [1]);
    // A surviving track competes with the others one-to-one.
    let frames = vec![
        vec![pt(100.0, 100.0), pt(200.0, 100.0)],
        vec![pt(200.0, 100.0)],
        vec![pt(201.0, 100.0), pt(101.0, 100.0)],
    ];
    let mut tr = tracker(params);
    assert_eq!(run(&mut tr, &frames)[2], [1, 0]);
    assert_eq!(tr.n_live(), 2);
    // The default (0) ends unmatched tracks at once.
    let mut tr = tracker(CentroidParams::default());
    tr.update(vec![pt(100.0, 100.0)]);
    tr.update(vec![]);
    assert_eq!(tr.n_live(), 0);
}

#[test]
fn authors_port_does_not_rematch_the_loser() {
    // c0 and c1 both pick A; c0 is closer and keeps it. c1 is 17 px from B, admissible, but the
    // port does not re-match it to its second choice; greedy does.
    let frames = vec![
        vec![pt(100.0, 100.0), pt(120.0, 100.0)],
        vec![pt(101.0, 100.0), pt(103.0, 100.0)],
    ];
    let port = run(
        &mut tracker(with(CentroidAssignment::AuthorsPort, Gate::DEFAULT)),
        &frames,
    );
    let greedy = run(
        &mut tracker(with(CentroidAssignment::Greedy, Gate::DEFAULT)),
        &frames,
    );
    assert_eq!(port[1], [0, 2]);
    assert_eq!(greedy[1], [0, 1]);
    // Ties: the lower current index keeps the candidate.
    let frames = vec![
        vec![pt(100.0, 100.0)],
        vec![pt(102.0, 100.0), pt(98.0, 100.0)],
    ];
    let port = run(
        &mut tracker(with(CentroidAssignment::AuthorsPort, Gate::DEFAULT)),
        &frames,
    );
    assert_eq!(port[1], [0, 1]);
    // The preset wires up the port's choices.
    let p = CentroidParams::authors_port();
    assert_eq!(
        (p.assignment, p.point, p.area_measure, p.fallback_t2),
        (
            CentroidAssignment::AuthorsPort,
            TrackPoint::BboxCentre,
            AreaMeasure::Bbox,
            true
        )
    );
}

#[test]
fn greedy_ties_break_by_current_then_previous_index() {
    // Both current detections are 5 px from the single previous one: the lower index wins.
    let frames = vec![
        vec![pt(100.0, 100.0)],
        vec![pt(105.0, 100.0), pt(95.0, 100.0)],
    ];
    assert_eq!(
        run(&mut tracker(CentroidParams::default()), &frames)[1],
        [0, 1]
    );
    // One current detection equidistant from two previous ones: the lower previous index wins.
    let frames = vec![
        vec![pt(95.0, 100.0), pt(105.0, 100.0)],
        vec![pt(100.0, 100.0)],
    ];
    assert_eq!(
        run(&mut tracker(CentroidParams::default()), &frames)[1],
        [0]
    );
}

#[test]
fn bbox_centre_point_option() {
    // The centroid stays put, the box centre moves 40 px: only bbox-centre tracking sees it.
    let a = pt(100.0, 100.0);
    let mut b = pt(100.0, 100.0);
    b.bbox.x += 40.0;
    let frames = vec![vec![a], vec![b]];
    let centroid = run(&mut tracker(CentroidParams::default()), &frames);
    let bbox = run(
        &mut tracker(CentroidParams {
            point: TrackPoint::BboxCentre,
            ..CentroidParams::default()
        }),
        &frames,
    );
    assert_eq!((centroid[1][0], bbox[1][0]), (0, 1));
}

#[test]
fn ids_are_overwritten_order_is_kept_and_reset_keeps_counting() {
    let mut tr = tracker(CentroidParams::default());
    let mut d = pt(10.0, 10.0);
    d.track_id = Some(TrackId(99));
    let out = tr.update(vec![d, pt(300.0, 300.0)]);
    assert_eq!(out[0].centroid, Point::new(10.0, 10.0));
    assert_eq!(ids(&out), [0, 1]);
    tr.reset();
    assert_eq!(tr.n_live(), 0);
    assert_eq!(ids(&tr.update(vec![pt(10.0, 10.0)])), [2]);
}

#[test]
fn invalid_parameters_are_errors() {
    let bad_gate = |gate| {
        CentroidTracker::new(
            CentroidParams {
                gate,
                ..CentroidParams::default()
            },
            640,
        )
        .unwrap_err()
    };
    assert!(matches!(
        bad_gate(Gate::Pixels(-1.0)),
        TrackError::InvalidParameter { name: "gate", value, .. } if value == -1.0
    ));
    assert!(matches!(
        bad_gate(Gate::Pixels(f64::NAN)),
        TrackError::InvalidParameter { .. }
    ));
    assert!(matches!(
        bad_gate(Gate::FractionOfWidth(-0.1)),
        TrackError::InvalidParameter { .. }
    ));
    let err = CentroidTracker::new(CentroidParams::default(), 0).unwrap_err();
    assert_eq!(err, TrackError::ZeroFrameWidth { fraction: 0.05 });
    assert!(CentroidTracker::new(CentroidParams::paper_literal(), 0).is_ok());
    for r in [1.0, 0.5, f64::NAN] {
        let err = CentroidTracker::new(
            CentroidParams {
                area_ratio: Some(r),
                ..CentroidParams::default()
            },
            640,
        )
        .unwrap_err();
        assert!(matches!(
            err,
            TrackError::InvalidParameter {
                name: "area_ratio",
                ..
            }
        ));
        assert!(err.to_string().starts_with("invalid area_ratio"));
    }
}

#[test]
fn params_from_toml() {
    let p: CentroidParams = toml::from_str("").unwrap();
    assert_eq!(p, CentroidParams::default());
    let p: CentroidParams = toml::from_str(
        r#"
        assignment = "hungarian"
        gate = { kind = "pixels", value = 20.0 }
        area_ratio = 3.0
        area_measure = "bbox"
        fallback_t2 = true
        point = "bbox_centre"
        max_missed = 2
        "#,
    )
    .unwrap();
    assert_eq!(
        p,
        CentroidParams {
            assignment: CentroidAssignment::Hungarian,
            gate: Gate::Pixels(20.0),
            area_ratio: Some(3.0),
            area_measure: AreaMeasure::Bbox,
            fallback_t2: true,
            point: TrackPoint::BboxCentre,
            max_missed: 2,
        }
    );
    let p: CentroidParams =
        toml::from_str("assignment = \"paper_literal\"\ngate = { kind = \"none\" }\n").unwrap();
    assert_eq!(
        (p.assignment, p.gate),
        (CentroidAssignment::PaperLiteral, Gate::None)
    );
    let p: CentroidParams =
        toml::from_str("gate = { kind = \"fraction_of_width\", value = 0.1 }").unwrap();
    assert_eq!(p.gate, Gate::FractionOfWidth(0.1));
    assert!(toml::from_str::<CentroidParams>("gate_px = 3.0").is_err());
    assert!(toml::from_str::<CentroidParams>("assignment = \"optimal\"").is_err());
    // Round trip.
    let text = toml::to_string(&CentroidParams::authors_port()).unwrap();
    assert_eq!(
        toml::from_str::<CentroidParams>(&text).unwrap(),
        CentroidParams::authors_port()
    );
}

#[test]
fn state_stays_bounded_over_long_sequences() {
    // 20,000 frames of 0–5 detections at pseudo-random positions: tracks are born and die
    // constantly, yet the remembered state never exceeds the last frames' detections.
    let mut seed = 7u64;
    let mut rand = move || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
        (seed >> 33) as f64 / (1u64 << 31) as f64
    };
    for max_missed in [0usize, 3] {
        let mut tr = tracker(CentroidParams {
            max_missed,
            fallback_t2: true,
            ..CentroidParams::default()
        });
        for _ in 0..20_000 {
            let n = (rand() * 6.0) as usize;
            let frame: Vec<Detection> =
                (0..n).map(|_| pt(rand() * 640.0, rand() * 480.0)).collect();
            let out = tr.update(frame);
            assert!(tr.n_live() <= 5 * (max_missed + 1));
            if max_missed == 0 {
                assert_eq!(tr.n_live(), out.len());
            }
        }
        assert!(tr.n_issued() > 10_000, "most detections start new tracks");
    }
}
