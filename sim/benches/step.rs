//! Cost of one `World::step` (one camera frame: the physics sub-steps, walking engine,
//! odometry, events, and optionally the render), on the four-legged field with the AIBO,
//! another robot walking its tour and a ball; and one oracle detection.

use criterion::{Criterion, criterion_group, criterion_main};
use field::{Percepts, Pose2, WalkCommand};
use glam::DVec2;
use sim::{Command, OdometryNoise, Oracle, OracleConfig, OtherRobot, World, WorldConfig};
use std::hint::black_box;

fn config(render: bool) -> WorldConfig {
    let mut cfg = WorldConfig::example("four-legged-2007").unwrap();
    cfg.render = render;
    cfg.frames = u64::MAX;
    cfg.odometry = OdometryNoise::default();
    cfg.ball = Some(DVec2::new(0.5, 0.3));
    cfg.others.push(OtherRobot {
        name: "walker".into(),
        spec: cfg.robot.clone(),
        start: Pose2::new(1.0, 1.0, 0.0),
        tour: vec![DVec2::new(-1.5, 1.0), DVec2::new(1.5, -1.0)]
            .into_iter()
            .map(Into::into)
            .collect(),
        speed_mps: 0.25,
        looping: true,
        start_delay_s: 0.0,
    });
    cfg
}

fn command() -> Command {
    Command {
        walk: WalkCommand {
            vx_mps: 0.2,
            vy_mps: 0.0,
            omega_rps: 0.25,
        },
        ..Command::default()
    }
}

fn bench(c: &mut Criterion) {
    for (name, render) in [
        ("world_step_render_off", false),
        ("world_step_render_on", true),
    ] {
        let mut world = World::new(config(render), 1).unwrap();
        let cmd = command();
        c.bench_function(name, |b| b.iter(|| black_box(world.step(black_box(&cmd)))));
    }
    let mut world = World::new(config(false), 1).unwrap();
    for _ in 0..10 {
        world.step(&command());
    }
    let mut oracle = Oracle::new(OracleConfig::default(), 1);
    let mut out = Percepts::default();
    c.bench_function("oracle_detect", |b| {
        b.iter(|| {
            oracle.detect(black_box(&world), &mut out);
            black_box(out.items.len())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
