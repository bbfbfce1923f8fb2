//! Tracker throughput: 1,000 frames × 50 detections per frame, for every association mode.
//!
//! Objects move at constant velocity (wrapping around a 640 × 480 frame) with a little
//! deterministic jitter; 1 % of them per frame vanish and are replaced elsewhere (a death and a
//! birth). Every detection carries a Hu descriptor that drifts slowly, so the shape tracker has
//! mostly-matching shapes. One iteration = a fresh tracker run over the whole sequence.

use std::hint::black_box;

use criterion::{BatchSize, Criterion, criterion_group, criterion_main};
use rocktrack_core::{BBox, Detection, Point, ShapeDescriptor};
use rocktrack_track::{
    CentroidAssignment, CentroidParams, CentroidTracker, ShapeAssignment, ShapeParams,
    ShapeTracker, Tracker,
};

const N_FRAMES: usize = 1_000;
const N_OBJECTS: usize = 50;
const WIDTH: f64 = 640.0;
const HEIGHT: f64 = 480.0;

/// A small deterministic generator (64-bit LCG, top 53 bits), so the bench needs no RNG crate.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

struct Object {
    x: f64,
    y: f64,
    vx: f64,
    vy: f64,
    area: f64,
    g: [f64; 4],
}

fn spawn(rng: &mut Lcg) -> Object {
    Object {
        x: rng.range(0.0, WIDTH),
        y: rng.range(0.0, HEIGHT),
        vx: rng.range(-4.0, 4.0),
        vy: rng.range(-4.0, 4.0),
        area: rng.range(80.0, 800.0),
        g: [
            rng.range(-0.9, -0.2),
            rng.range(-0.9, -0.2),
            rng.range(-0.9, -0.2),
            rng.range(-0.9, -0.2),
        ],
    }
}

fn sequence() -> Vec<Vec<Detection>> {
    let mut rng = Lcg(0x5eed);
    let mut objects: Vec<Object> = (0..N_OBJECTS).map(|_| spawn(&mut rng)).collect();
    (0..N_FRAMES)
        .map(|_| {
            objects
                .iter_mut()
                .map(|o| {
                    if rng.next() < 0.01 {
                        *o = spawn(&mut rng);
                    }
                    o.x = (o.x + o.vx + rng.range(-0.5, 0.5)).rem_euclid(WIDTH);
                    o.y = (o.y + o.vy + rng.range(-0.5, 0.5)).rem_euclid(HEIGHT);
                    for g in &mut o.g {
                        *g = (*g + rng.range(-0.001, 0.001)).clamp(-0.95, -0.15);
                    }
                    let side = o.area.sqrt();
                    let bbox = BBox {
                        x: o.x - side / 2.0,
                        y: o.y - side / 2.0,
                        width: side,
                        height: side,
                    };
                    let mut hu = [0.0; 7];
                    for (h, g) in hu.iter_mut().zip(o.g) {
                        *h = 10f64.powf(1.0 / g);
                    }
                    let mut d = Detection::new(bbox, Point::new(o.x, o.y), o.area);
                    d.shape = Some(ShapeDescriptor { hu });
                    d
                })
                .collect()
        })
        .collect()
}

fn run(tracker: &mut dyn Tracker, frames: Vec<Vec<Detection>>) -> u64 {
    let mut checksum = 0u64;
    for frame in frames {
        let out = tracker.update(frame);
        checksum = checksum.wrapping_add(out.iter().filter_map(|d| d.track_id).map(|t| t.0).sum());
    }
    checksum
}

fn bench(c: &mut Criterion) {
    let frames = sequence();
    let mut group = c.benchmark_group("track_1000x50");
    group.sample_size(10);
    for (name, assignment) in [
        ("centroid_paper_literal", CentroidAssignment::PaperLiteral),
        ("centroid_authors_port", CentroidAssignment::AuthorsPort),
        ("centroid_greedy", CentroidAssignment::Greedy),
        ("centroid_hungarian", CentroidAssignment::Hungarian),
    ] {
        let params = CentroidParams {
            assignment,
            ..CentroidParams::default()
        };
        group.bench_function(name, |b| {
            b.iter_batched(
                || frames.clone(),
                |frames| {
                    let mut tr = CentroidTracker::new(params, 640).expect("valid parameters");
                    black_box(run(&mut tr, frames))
                },
                BatchSize::LargeInput,
            )
        });
    }
    for (name, assignment) in [
        ("shape_greedy", ShapeAssignment::Greedy),
        ("shape_hungarian", ShapeAssignment::Hungarian),
    ] {
        let params = ShapeParams {
            assignment,
            ..ShapeParams::default()
        };
        group.bench_function(name, |b| {
            b.iter_batched(
                || frames.clone(),
                |frames| {
                    let mut tr = ShapeTracker::new(params, 640).expect("valid parameters");
                    black_box(run(&mut tr, frames))
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
