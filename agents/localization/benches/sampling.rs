//! Speed of the sampling and grid family (targets of issue 15: MCL step with 1000
//! particles ≤ 25 µs, Markov grid step on the 6 × 4 m carpet ≤ 150 µs, medians).
//! A step is one predict, one update with three exact landmark percepts and one estimate,
//! on a filter that has already converged on the tour (the steady state a run spends its
//! time in). `examples/profile_step.rs` runs the same setting phase by phase, and
//! `scripts/mcl_numpy_peer.py` runs it in numpy.

use criterion::{Criterion, criterion_group, criterion_main};
use field::{FieldMap, Params, Percept, Percepts, Pose2};
use localization::{RobotSetup, build};
use std::hint::black_box;

fn percepts_at(pose: &Pose2, landmarks: &[field::Landmark]) -> Percepts {
    let mut ps = Percepts::default();
    for l in landmarks {
        let (r, b) = pose.range_bearing_to(l.position);
        if ps.items.len() < 3 && b.abs() < 1.2 {
            ps.items.push(Percept::of_landmark(l, r, b, true));
        }
    }
    ps
}

fn bench_step(c: &mut Criterion, name: &str, known_start: bool) {
    let f = FieldMap::four_legged_2007();
    let lm = f.landmarks();
    let mut params = Params::new();
    if known_start {
        params.set("known_start", field::ParamValue::Bool(true));
    }
    // facing the own (yellow) goal with both beacons in view: three percepts
    let start = Pose2::new(0.5, 0.0, std::f64::consts::PI);
    let ctx = RobotSetup {
        field: &f,
        landmarks: &lm,
        camera: robot::example_camera(),
        frame_rate_hz: 30.0,
        start: Some(start),
        seed: localization::RobotSeed::from_root(1),
        params: &params,
    };
    let mut loc = build(name, &ctx).unwrap();
    let step = Pose2::new(0.01, 0.0, 0.002);
    let mut truth = start;
    let frame = |loc: &mut Box<dyn localization::Localizer>, truth: &mut Pose2| {
        let next = truth.compose(&step);
        let next = if next.x.abs() > 1.5 { start } else { next };
        let odo = truth.between(&next);
        *truth = next;
        let ps = percepts_at(truth, &lm);
        loc.predict(&odo);
        loc.update(&ps);
        black_box(loc.estimate());
    };
    for _ in 0..60 {
        frame(&mut loc, &mut truth);
    }
    assert_eq!(percepts_at(&truth, &lm).items.len(), 3);
    c.bench_function(
        &format!("{name} step (predict + update, 3 percepts)"),
        |b| b.iter(|| frame(&mut loc, &mut truth)),
    );
}

fn benches(c: &mut Criterion) {
    bench_step(c, "mcl", true);
    bench_step(c, "markov", false);
    bench_step(c, "augmented-mcl", true);
    bench_step(c, "sensor-resetting", true);
    bench_step(c, "mcl-reinit", true);
    bench_step(c, "mcl-restarts", true);
}

criterion_group!(sampling, benches);
criterion_main!(sampling);
