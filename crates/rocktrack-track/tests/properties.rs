//! Invariants of every association mode on random detection streams.
//!
//! * Permuting the detections within each frame changes the ids only by a renaming. This holds
//!   only without exact ties (tie-breaking uses input indices), so the streams are filtered to
//!   pairwise-distinct costs, away from every gate boundary.
//! * One-to-one modes never give one id to two detections of a frame.
//! * Fresh ids are never reused: an id first seen in frame t exceeds every earlier id.
//! * Hungarian finds the lexicographic optimum (most matches, then least total distance), as
//!   checked by brute force, at pixel scales where a naive "large constant" would fail.

mod common;

use std::collections::HashMap;

use common::{det, ids};
use proptest::prelude::*;
use rocktrack_assign::greedy_assignment;
use rocktrack_contour::{DegenerateRule, ShapeMetric, shape_distance};
use rocktrack_core::{Detection, ShapeDescriptor};
use rocktrack_track::{
    CentroidAssignment, CentroidParams, CentroidTracker, Gate, ShapeAssignment, ShapeParams,
    ShapeTracker, Tracker,
};

/// One raw detection: `(x, y, area, s)`; `s ∈ [0, 1]` seeds the shape ([`shape_of`]).
type Raw = (f64, f64, f64, f64);

const GATE: f64 = 20.0;
const AREA_RATIO: f64 = 4.0;
const TAU: f64 = 0.15;
const MARGIN: f64 = 1e-7;

fn raw_stream() -> impl Strategy<Value = Vec<Vec<Raw>>> {
    prop::collection::vec(
        prop::collection::vec(
            (0.0..64.0f64, 0.0..64.0f64, 20.0..300.0f64, 0.0..1.0f64),
            0..7,
        ),
        2..8,
    )
}

/// A stream with a permutation of each frame.
fn permuted_stream() -> impl Strategy<Value = (Vec<Vec<Raw>>, Vec<Vec<usize>>)> {
    raw_stream().prop_flat_map(|frames| {
        let perms: Vec<_> = frames
            .iter()
            .map(|f| Just((0..f.len()).collect::<Vec<usize>>()).prop_shuffle())
            .collect();
        (Just(frames), perms)
    })
}

/// A Hu descriptor with seven independent pseudo-random components `h_k = 10^(1/g_k)`,
/// `g_k ∈ [−0.35, −0.3]`. (With a single component I1 is a 1-D distance, where distinct
/// matchings often have exactly equal totals; independent components make such structural
/// ties improbable, and [`free_of_ties`] rejects the rest.)
fn shape_of(s: f64) -> ShapeDescriptor {
    let mut hu = [0.0; 7];
    for (k, h) in hu.iter_mut().enumerate() {
        let u = ((s * 1000.0 + k as f64 * 0.618).sin() * 43758.5453)
            .fract()
            .abs();
        *h = 10f64.powf(1.0 / (-0.3 - 0.05 * u));
    }
    ShapeDescriptor { hu }
}

fn to_detections(frames: &[Vec<Raw>]) -> Vec<Vec<Detection>> {
    frames
        .iter()
        .map(|f| {
            f.iter()
                .map(|&(x, y, a, s)| {
                    let mut d = det(x, y, a);
                    d.shape = Some(shape_of(s));
                    d
                })
                .collect()
        })
        .collect()
}

fn shape_cost(a: &Raw, b: &Raw) -> f64 {
    shape_distance(
        &shape_of(a.3),
        &shape_of(b.3),
        ShapeMetric::I1,
        DegenerateRule::OpenCv4,
    )
    .value()
    .unwrap_or(f64::INFINITY)
}

fn distance(a: &Raw, b: &Raw) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// `true` when no two costs of the stream tie and none sits on a gate boundary: distances
/// and I1 costs pairwise at least `MARGIN` apart and from `GATE` / `TAU`, area ratios away from
/// `AREA_RATIO` and its inverse (all detections of the stream are compared, so this covers
/// t−1, t−2 and surviving tracks); and no swap of two matches between a frame and the three
/// before it leaves the total cost (nearly) unchanged, so the optimal matching is unique.
fn free_of_ties(frames: &[Vec<Raw>]) -> bool {
    let all: Vec<Raw> = frames.iter().flatten().copied().collect();
    let mut dists = Vec::new();
    let mut shape_costs = Vec::new();
    for (i, a) in all.iter().enumerate() {
        for b in &all[i + 1..] {
            let d = distance(a, b);
            let q = a.2 / b.2;
            let c = shape_cost(a, b);
            if (d - GATE).abs() < MARGIN
                || (q - AREA_RATIO).abs() < MARGIN
                || (q - 1.0 / AREA_RATIO).abs() < MARGIN
                || (c - TAU).abs() < MARGIN
            {
                return false;
            }
            dists.push(d);
            shape_costs.push(c);
        }
    }
    if !(distinct(&mut dists) && distinct(&mut shape_costs)) {
        return false;
    }
    for t in 1..frames.len() {
        let before: Vec<Raw> = frames[t.saturating_sub(3)..t]
            .iter()
            .flatten()
            .copied()
            .collect();
        let cur = &frames[t];
        for cost in [distance as fn(&Raw, &Raw) -> f64, shape_cost] {
            for (i, a) in before.iter().enumerate() {
                for a2 in &before[i + 1..] {
                    for (j, b) in cur.iter().enumerate() {
                        for b2 in &cur[j + 1..] {
                            let kept = cost(a, b) + cost(a2, b2);
                            let swapped = cost(a, b2) + cost(a2, b);
                            if (kept - swapped).abs() < MARGIN {
                                return false;
                            }
                        }
                    }
                }
            }
        }
    }
    true
}

fn distinct(v: &mut [f64]) -> bool {
    v.sort_by(f64::total_cmp);
    v.windows(2).all(|w| w[1] - w[0] >= MARGIN)
}

/// A named tracker factory, and whether the tracker is one-to-one.
type Configuration = (String, Box<dyn Fn() -> Box<dyn Tracker>>, bool);

/// Every tracker configuration under test.
fn configurations() -> Vec<Configuration> {
    let mut out: Vec<Configuration> = Vec::new();
    for assignment in [
        CentroidAssignment::PaperLiteral,
        CentroidAssignment::AuthorsPort,
        CentroidAssignment::Greedy,
        CentroidAssignment::Hungarian,
    ] {
        for fallback_t2 in [false, true] {
            for max_missed in [0, 2] {
                let params = CentroidParams {
                    assignment,
                    gate: Gate::Pixels(GATE),
                    area_ratio: Some(AREA_RATIO),
                    fallback_t2,
                    max_missed,
                    ..CentroidParams::default()
                };
                out.push((
                    format!("{params:?}"),
                    Box::new(move || Box::new(CentroidTracker::new(params, 64).unwrap())),
                    assignment != CentroidAssignment::PaperLiteral,
                ));
            }
        }
    }
    for assignment in [ShapeAssignment::Greedy, ShapeAssignment::Hungarian] {
        for max_missed in [0, 2] {
            let params = ShapeParams {
                assignment,
                max_cost: TAU,
                max_missed,
                ..ShapeParams::default()
            };
            out.push((
                format!("{params:?}"),
                Box::new(move || Box::new(ShapeTracker::new(params, 64).unwrap())),
                true,
            ));
        }
    }
    out
}

fn run(tracker: &mut dyn Tracker, frames: &[Vec<Detection>]) -> Vec<Vec<u64>> {
    frames
        .iter()
        .map(|f| {
            let out = tracker.update(f.clone());
            // Same detections, same order.
            assert_eq!(out.len(), f.len());
            for (o, i) in out.iter().zip(f) {
                assert_eq!((o.centroid, o.area), (i.centroid, i.area));
            }
            ids(&out)
        })
        .collect()
}

/// Brute force: the best `(number of matches, −total cost)` over all one-to-one matchings of
/// admissible pairs; `cost[i][j] = None` is inadmissible.
fn best_matching(cost: &[Vec<Option<f64>>]) -> (usize, f64) {
    fn go(
        i: usize,
        cost: &[Vec<Option<f64>>],
        used: &mut Vec<bool>,
        n: usize,
        c: f64,
        best: &mut (usize, f64),
    ) {
        if i == cost.len() {
            if n > best.0 || (n == best.0 && c < best.1) {
                *best = (n, c);
            }
            return;
        }
        go(i + 1, cost, used, n, c, best);
        for j in 0..used.len() {
            if let Some(x) = cost[i][j]
                && !used[j]
            {
                used[j] = true;
                go(i + 1, cost, used, n + 1, c + x, best);
                used[j] = false;
            }
        }
    }
    let n_cols = cost.first().map_or(0, Vec::len);
    let mut best = (0, 0.0);
    go(0, cost, &mut vec![false; n_cols], 0, 0.0, &mut best);
    best
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn permuting_detections_only_renames_ids((frames, perms) in permuted_stream()) {
        prop_assume!(free_of_ties(&frames));
        let dets = to_detections(&frames);
        let permuted: Vec<Vec<Detection>> = dets
            .iter()
            .zip(&perms)
            .map(|(f, p)| p.iter().map(|&k| f[k].clone()).collect())
            .collect();
        for (name, make, _) in configurations() {
            let a = run(make().as_mut(), &dets);
            let b = run(make().as_mut(), &permuted);
            let mut forward = HashMap::new();
            let mut backward = HashMap::new();
            for (t, p) in perms.iter().enumerate() {
                for (pos, &k) in p.iter().enumerate() {
                    let (ia, ib) = (a[t][k], b[t][pos]);
                    prop_assert_eq!(*forward.entry(ia).or_insert(ib), ib, "{} frame {}", name, t);
                    prop_assert_eq!(*backward.entry(ib).or_insert(ia), ia, "{} frame {}", name, t);
                }
            }
        }
    }

    #[test]
    fn ids_are_unique_per_frame_and_never_reused(frames in raw_stream()) {
        // No tie filter: these invariants hold whatever the tie-breaking.
        let dets = to_detections(&frames);
        for (name, make, one_to_one) in configurations() {
            let out = run(make().as_mut(), &dets);
            let mut max_seen: Option<u64> = None;
            let mut seen = std::collections::BTreeSet::new();
            for (t, frame) in out.iter().enumerate() {
                if one_to_one {
                    let mut sorted = frame.clone();
                    sorted.sort_unstable();
                    sorted.dedup();
                    prop_assert_eq!(sorted.len(), frame.len(), "{} frame {}", name, t);
                }
                let mut fresh: Vec<u64> = frame.iter().copied().filter(|i| !seen.contains(i)).collect();
                fresh.sort_unstable();
                fresh.dedup();
                for &id in &fresh {
                    prop_assert!(max_seen.is_none_or(|m| id > m), "{} reused or out-of-order id {}", name, id);
                    max_seen = Some(id);
                }
                // Fresh ids are consecutive from the counter.
                if let (Some(&first), Some(&last)) = (fresh.first(), fresh.last()) {
                    prop_assert_eq!(last - first + 1, fresh.len() as u64);
                    prop_assert_eq!(first, seen.len() as u64);
                }
                seen.extend(fresh);
            }
        }
    }

    #[test]
    fn hungarian_is_the_lexicographic_optimum_and_greedy_matches_the_reference(
        prev in prop::collection::vec((0.0..64.0f64, 0.0..64.0f64), 0..6),
        cur in prop::collection::vec((0.0..64.0f64, 0.0..64.0f64), 0..6),
        scale_exp in prop::sample::select(vec![-9i32, 0, 6]),
    ) {
        let scale = 10f64.powi(scale_exp);
        let gate = GATE * scale;
        let mk = |&(x, y): &(f64, f64)| det(x * scale, y * scale, 100.0);
        let prev_d: Vec<Detection> = prev.iter().map(mk).collect();
        let cur_d: Vec<Detection> = cur.iter().map(mk).collect();
        let cost: Vec<Vec<Option<f64>>> = cur_d
            .iter()
            .map(|c| {
                prev_d
                    .iter()
                    .map(|p| {
                        // The tracker's formula (√(dx² + dy²)), so gate decisions agree to the bit.
                        let (dx, dy) = (c.centroid.x - p.centroid.x, c.centroid.y - p.centroid.y);
                        Some((dx * dx + dy * dy).sqrt()).filter(|&d| d <= gate)
                    })
                    .collect()
            })
            .collect();
        let (best_n, best_cost) = best_matching(&cost);
        let params = |assignment| CentroidParams {
            assignment,
            gate: Gate::Pixels(gate),
            area_ratio: None,
            ..CentroidParams::default()
        };
        let matched = |assignment| {
            let mut tr = CentroidTracker::new(params(assignment), 64).unwrap();
            tr.update(prev_d.clone());
            let out = ids(&tr.update(cur_d.clone()));
            let n_prev = prev_d.len() as u64;
            out.iter()
                .enumerate()
                .filter(|&(_, &id)| id < n_prev)
                .map(|(i, &id)| (i, id as usize))
                .collect::<Vec<_>>()
        };
        let hungarian = matched(CentroidAssignment::Hungarian);
        let total: f64 = hungarian.iter().map(|&(i, j)| cost[i][j].unwrap()).sum();
        prop_assert_eq!(hungarian.len(), best_n);
        prop_assert!((total - best_cost).abs() <= 1e-9 * scale * (1.0 + best_n as f64),
            "total {} vs optimum {}", total, best_cost);

        // Greedy equals rocktrack-assign's reference greedy on the same matrix.
        let matrix = ndarray::Array2::from_shape_fn((cur.len(), prev.len()), |(i, j)| {
            cost[i][j].unwrap_or(f64::INFINITY)
        });
        let reference = greedy_assignment(matrix.view(), gate);
        prop_assert_eq!(matched(CentroidAssignment::Greedy), reference);
    }
}
