//! Kidnap targets resolved when the event fires: `mirror`, `random` and `by` land where
//! they say from whatever the true pose is then, and a target the robot may not stand on
//! is settled onto the nearest pose it may.

mod common;
use common::*;
use field::{Pose2, angle_diff};
use sim::placement::{self, Shape};
use sim::{Command, Event, KidnapTarget, TimedEvent, World, WorldConfig};
use std::f64::consts::PI;

/// `cfg` with one kidnap to `to` at frame `frame`, stepped `frames` frames under `cmd`;
/// returns the world and the truth of the frames before and at the kidnap.
fn kidnapped(
    mut cfg: WorldConfig,
    to: KidnapTarget,
    frame: u64,
    cmd: &Command,
) -> (World, Pose2, Pose2) {
    cfg.events.push(TimedEvent {
        frame,
        event: Event::Kidnap { to },
    });
    let mut world = World::new(cfg, 5).unwrap();
    let steps = run(&mut world, cmd, frame as usize + 1);
    let before = steps[frame as usize - 1].1.pose;
    let at = steps[frame as usize].1.pose;
    assert_eq!(steps[frame as usize].1.events, vec!["kidnap"]);
    (world, before, at)
}

fn close(a: &Pose2, b: &Pose2, tol_m: f64) -> bool {
    a.distance(b) <= tol_m && angle_diff(a.theta, b.theta).abs() <= 1e-4
}

#[test]
fn mirror_lands_on_the_twin_of_the_pose_at_the_event() {
    let stop = Command::default();
    let (world, before, at) = kidnapped(aibo(), KidnapTarget::Mirror, 10, &stop);
    let twin = Pose2::new(-before.x, -before.y, before.theta + PI);
    assert!(close(&at, &twin, 1e-5), "{at:?} vs {twin:?}");
    let k = world.kidnaps()[0];
    assert_eq!((k.frame, k.from), (10, before));
    assert_eq!(k.landed, k.wanted);
    // walking: the twin of wherever the walk took it, then one frame of walking
    let fwd = walk(0.2, 0.05, 0.4);
    let (world, before, at) = kidnapped(aibo(), KidnapTarget::Mirror, 25, &fwd);
    let k = world.kidnaps()[0];
    assert_eq!(k.from, before);
    assert!(close(
        &k.landed,
        &Pose2::new(-before.x, -before.y, before.theta + PI),
        1e-9
    ));
    assert!(at.distance(&k.landed) < 0.02, "{at:?} vs {k:?}");
}

#[test]
fn by_is_an_offset_in_the_robot_frame() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(-1.0, 0.5, PI / 2.0); // facing +y
    let by = Pose2::new(0.5, 0.25, -PI / 4.0);
    let (world, before, at) = kidnapped(cfg, KidnapTarget::By(by), 8, &Command::default());
    // half a metre forward (along +y), a quarter metre to its left (−x)
    let expect = Pose2::new(before.x - 0.25, before.y + 0.5, before.theta - PI / 4.0);
    assert!(close(&at, &expect, 1e-5), "{at:?} vs {expect:?}");
    assert_eq!(world.kidnaps()[0].landed, world.kidnaps()[0].wanted);
}

#[test]
fn random_targets_are_clear_spread_over_the_carpet_and_repeat_per_seed() {
    let mut xs = Vec::new();
    let mut headings = Vec::new();
    for seed in 0..40 {
        let mut cfg = nao_2008();
        cfg.events.push(TimedEvent {
            frame: 3,
            event: Event::Kidnap {
                to: KidnapTarget::Random,
            },
        });
        let field = cfg.field.clone();
        let spec = cfg.robot.clone();
        let mut world = World::new(cfg.clone(), seed).unwrap();
        run(&mut world, &Command::default(), 4);
        let k = world.kidnaps()[0];
        assert_eq!(k.landed, k.wanted, "a random draw is clear, never settled");
        let obstacles: Vec<Shape> = placement::obstacles(&field, |x| x.to_string())
            .into_iter()
            .map(|o| o.1)
            .collect();
        assert!(placement::clear(&field, &spec, &k.landed, &obstacles));
        xs.push(k.landed.x);
        headings.push(k.landed.theta);
        // same seed, same draw
        let mut again = World::new(cfg, seed).unwrap();
        run(&mut again, &Command::default(), 4);
        assert_eq!(again.kidnaps()[0].landed, k.landed);
    }
    let h = nao_2008().field.carpet_half_extent();
    // spread: both halves of the carpet, all four heading quadrants
    assert!(xs.iter().any(|x| *x < -h.x / 2.0) && xs.iter().any(|x| *x > h.x / 2.0));
    for q in 0..4 {
        let lo = -PI + f64::from(q) * PI / 2.0;
        assert!(
            headings.iter().any(|t| *t >= lo && *t < lo + PI / 2.0),
            "no heading in quadrant {q}: {headings:?}"
        );
    }
}

#[test]
fn a_target_over_the_edge_or_on_another_robot_is_settled_onto_the_nearest_clear_pose() {
    let mut cfg = aibo();
    let h = cfg.field.carpet_half_extent();
    // 1 m forward from 0.3 m inside the +x edge: the box's half length (0.15 m) must fit
    cfg.start = Pose2::new(h.x - 0.3, 1.0, 0.0);
    let by = Pose2::new(1.0, 0.0, 0.0);
    let (world, _, _) = kidnapped(cfg, KidnapTarget::By(by), 2, &Command::default());
    let k = world.kidnaps()[0];
    assert!(k.wanted.x > h.x, "{k:?}");
    assert!((k.landed.x - (h.x - 0.15)).abs() < 1e-6, "{k:?}");
    assert_eq!((k.landed.y, k.landed.theta), (k.wanted.y, k.wanted.theta));

    // an absolute target on another robot: the nearest clear pose beside it
    let mut cfg = aibo();
    let other = sim::OtherRobot {
        name: "blocker".into(),
        spec: cfg.robot.clone(),
        start: Pose2::new(1.0, 0.0, 0.0),
        tour: vec![],
        speed_mps: 0.0,
        looping: true,
        start_delay_s: 0.0,
    };
    cfg.others.push(other.clone());
    let to = KidnapTarget::At(Pose2::new(1.0, 0.0, 0.0));
    let (world, _, _) = kidnapped(cfg.clone(), to, 2, &Command::default());
    let k = world.kidnaps()[0];
    let blocked = [placement::footprint(&other.spec, &other.start)];
    assert!(placement::clear(
        &cfg.field, &cfg.robot, &k.landed, &blocked
    ));
    // the boxes side by side (0.18 m apart) is the nearest clear placement, ±1 ring
    let d = k.landed.distance(&k.wanted);
    assert!(d > 0.17 && d < 0.18 + 0.011, "{k:?}");
}
