//! One predict + update step of the Gaussian filters (`ukf-mht`, `ekf`) with three exact
//! landmark percepts on the four-legged-2007 field, the robot walking a small circle.
//! Target (issue 4): `ukf-mht` ≤ 100 µs median per step on one core.

use criterion::{Criterion, criterion_group, criterion_main};
use field::{FieldMap, Params, Percept, Percepts, Pose2};
use localization::{RobotSetup, build};
use std::hint::black_box;

fn percepts_at(truth: &Pose2, field: &FieldMap, out: &mut Percepts) {
    out.clear();
    // the opponent goal and its two posts, wherever the robot looks
    for l in field
        .landmarks()
        .iter()
        .filter(|l| l.position.x > 0.0)
        .take(3)
    {
        let (r, b) = truth.range_bearing_to(l.position);
        out.items.push(Percept::of_landmark(l, r, b, true));
    }
}

fn step(c: &mut Criterion) {
    let field = FieldMap::four_legged_2007();
    let landmarks = field.landmarks();
    let params = Params::new();
    let start = Pose2::new(0.5, 0.3, 0.2);
    let ctx = RobotSetup {
        field: &field,
        landmarks: &landmarks,
        camera: robot::example_camera(),
        frame_rate_hz: 30.0,
        start: Some(start),
        seed: localization::RobotSeed::from_root(1),
        params: &params,
    };
    let u = Pose2::new(0.01, 0.0, 0.01);
    // precompute one lap (628 steps of 0.01 rad) of percepts so the benchmark measures the filter only
    let mut truth = start;
    let mut frames = Vec::new();
    for _ in 0..628 {
        truth = truth.compose(&u);
        let mut p = Percepts::default();
        percepts_at(&truth, &field, &mut p);
        frames.push(p);
    }
    let mut g = c.benchmark_group("gaussian-step");
    for name in ["ukf-mht", "ekf"] {
        let mut loc = build(name, &ctx).expect("registered");
        let mut k = 0;
        g.bench_function(format!("{name}/3-percepts"), |b| {
            b.iter(|| {
                loc.predict(black_box(&u));
                loc.update(black_box(&frames[k]));
                k = (k + 1) % frames.len();
                loc.estimate()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
