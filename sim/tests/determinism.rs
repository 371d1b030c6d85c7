//! Same configuration and seed ⇒ bit-identical truth and odometry; another seed changes
//! the noise; time is derived from the integer tick and never drifts.

mod common;
use common::*;
use field::Pose2;
use glam::DVec2;
use sim::{Event, OdometryNoise, OtherRobot, TimedEvent, World, WorldConfig};

fn busy() -> WorldConfig {
    let mut cfg = aibo();
    cfg.odometry = OdometryNoise::default();
    cfg.ball = Some(DVec2::new(0.5, 0.1));
    cfg.others.push(OtherRobot {
        name: "walker".into(),
        spec: cfg.robot.clone(),
        start: Pose2::new(1.0, 1.0, 0.0),
        tour: vec![
            DVec2::new(-1.0, 0.5),
            DVec2::new(1.0, -0.5),
            DVec2::new(0.2, 0.0),
        ]
        .into_iter()
        .map(Into::into)
        .collect(),
        speed_mps: 0.25,
        looping: true,
        start_delay_s: 0.0,
    });
    cfg.events = vec![
        TimedEvent {
            frame: 40,
            event: Event::Push {
                impulse_ns: DVec2::new(0.5, 0.3),
            },
        },
        TimedEvent {
            frame: 90,
            event: Event::Fall {
                duration_s: 0.7,
                heading_after_rad: None,
            },
        },
        TimedEvent {
            frame: 150,
            event: Event::Kidnap {
                to: Pose2::new(-1.5, -1.0, 1.0).into(),
            },
        },
    ];
    cfg
}

fn bits(p: &Pose2) -> [u64; 3] {
    [p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()]
}

/// Everything observable of a run, as bit patterns.
fn trace(seed: u64) -> Vec<Vec<u64>> {
    let mut world = World::new(busy(), seed).unwrap();
    let cmd = walk(0.25, 0.02, 0.3);
    (0..240)
        .map(|_| {
            let (o, t) = world.step(&cmd);
            let mut v: Vec<u64> = vec![o.tick, o.t_s.to_bits(), u64::from(t.blocked)];
            v.extend(bits(&o.odometry));
            v.extend(bits(&t.pose));
            for p in &t.others {
                v.extend(bits(p));
            }
            let b = t.ball.unwrap();
            v.extend([b.x.to_bits(), b.y.to_bits()]);
            v
        })
        .collect()
}

#[test]
fn same_seed_gives_bit_identical_runs() {
    assert_eq!(trace(7), trace(7));
}

#[test]
fn different_seed_gives_different_odometry() {
    let (a, b) = (trace(7), trace(8));
    let odo = |t: &Vec<Vec<u64>>| t.iter().map(|f| f[3..6].to_vec()).collect::<Vec<_>>();
    assert_ne!(odo(&a), odo(&b));
}

#[test]
fn tick_and_time_do_not_drift() {
    let cfg = aibo();
    let dt = cfg.dt_s();
    let substeps = u64::from(cfg.substeps);
    let mut world = World::new(cfg, 1).unwrap();
    for f in 0..3000u64 {
        let (o, t) = world.step(&walk(0.0, 0.0, 0.0));
        assert_eq!(o.frame_index, f);
        assert_eq!(o.tick, (f + 1) * substeps);
        assert_eq!(t.tick, o.tick);
        assert_eq!(o.t_s.to_bits(), (o.tick as f64 * dt).to_bits());
        assert_eq!(world.t_s().to_bits(), o.t_s.to_bits());
    }
    // 3000 frames at 30 Hz: exactly 100 s up to the rounding of one product
    assert!((world.t_s() - 100.0).abs() < 1e-12);
}

#[test]
fn finished_after_the_configured_frames() {
    let mut cfg = aibo();
    cfg.frames = 3;
    let mut world = World::new(cfg, 1).unwrap();
    for _ in 0..3 {
        assert!(!world.finished());
        world.step(&walk(0.0, 0.0, 0.0));
    }
    assert!(world.finished());
    assert_eq!(world.frame_index(), 3);
}
