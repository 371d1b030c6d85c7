//! Runs `STEPS` steady-state steps (predict + update with three exact percepts +
//! estimate) of one localizer, for instruction counting under
//! `valgrind --tool=callgrind` (deterministic, unlike wall time on a shared machine).
//! The setting is the one of `benches/sampling.rs`.
//!
//! `cargo build --release -p localization --example profile_step`, then
//! `valgrind --tool=callgrind target/release/examples/profile_step markov 200`.

use field::{FieldMap, ParamValue, Params, Percept, Percepts, Pose2};
use localization::{RobotSetup, build};
use std::hint::black_box;

fn percepts_at(pose: &Pose2, field: &FieldMap) -> Percepts {
    let mut ps = Percepts::default();
    for l in field.landmarks() {
        let (r, b) = pose.range_bearing_to(l.position);
        if ps.items.len() < 3 && b.abs() < 1.2 {
            ps.items.push(Percept::of_landmark(&l, r, b, true));
        }
    }
    ps
}

fn main() {
    let mut args = std::env::args().skip(1);
    let name = args.next().unwrap_or_else(|| "markov".to_string());
    let steps: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(200);
    let f = FieldMap::four_legged_2007();
    let lm = f.landmarks();
    let mut params = Params::new();
    if !name.contains("markov") {
        params.set("known_start", ParamValue::Bool(true));
    }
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
    let mut loc = build(&name, &ctx).expect("registered localizer");
    let step = Pose2::new(0.01, 0.0, 0.002);
    let mut truth = start;
    // wall time per phase (rough, for orientation only: the machine is shared)
    let mut t = [std::time::Duration::ZERO; 3];
    for i in 0..60 + steps {
        let next = truth.compose(&step);
        let next = if next.x.abs() > 1.5 { start } else { next };
        let odo = truth.between(&next);
        truth = next;
        let ps = percepts_at(&truth, &f);
        let t0 = std::time::Instant::now();
        loc.predict(&odo);
        let t1 = std::time::Instant::now();
        loc.update(&ps);
        let t2 = std::time::Instant::now();
        black_box(loc.estimate());
        let t3 = std::time::Instant::now();
        if i >= 60 {
            t[0] += t1 - t0;
            t[1] += t2 - t1;
            t[2] += t3 - t2;
        }
    }
    let e = loc.estimate().pose;
    let per = |d: std::time::Duration| d.as_secs_f64() * 1e6 / steps.max(1) as f64;
    println!(
        "{name}: {steps} steps, final estimate {:.4} {:.4} {:.4}; µs per step: predict {:.1}, update {:.1}, estimate {:.1}",
        e.x,
        e.y,
        e.theta,
        per(t[0]),
        per(t[1]),
        per(t[2])
    );
}
