//! Moving occluders (a velocity, or a path at a speed) are where their motion has taken
//! them at every capture, and the oracle (the world's one visibility model) is hidden by
//! them only while they stand in the line of sight; a `kick` sets or changes the ball's
//! velocity through the physics.

mod common;
use common::*;
use field::{Percepts, Pose2};
use glam::DVec2;
use render::Clutter;
use sim::world::BALL_MASS_KG;
use sim::{Command, Event, Kick, OccluderMotion, Oracle, TimedEvent, World};

fn panel(from: [f64; 2], to: [f64; 2]) -> Clutter {
    Clutter {
        from_m: from,
        to_m: to,
        bottom_m: 0.0,
        top_m: 1.5,
        material: field::Material::RobotDark,
    }
}

fn occluder(frame: u64, p: Clutter, motion: OccluderMotion) -> TimedEvent {
    TimedEvent {
        frame,
        event: Event::Occluder {
            panel: p,
            duration_s: 5.0,
            motion,
        },
    }
}

fn midpoint(c: &Clutter) -> DVec2 {
    (DVec2::from(c.from_m) + DVec2::from(c.to_m)) / 2.0
}

#[test]
fn a_panel_with_a_velocity_moves_with_it_and_keeps_its_shape() {
    let mut cfg = aibo();
    let v = DVec2::new(0.3, -0.2);
    cfg.events.push(occluder(
        2,
        panel([0.5, 0.0], [0.5, 0.4]),
        OccluderMotion::Velocity(v),
    ));
    let dt = cfg.dt_s();
    let substeps = u64::from(cfg.substeps);
    let mut world = World::new(cfg, 1).unwrap();
    for f in 0..40u64 {
        world.step(&Command::default());
        if f < 2 {
            assert!(world.occluders().is_empty());
            continue;
        }
        // fired at the start of frame 2 (tick 8); captured at the frame's end
        let elapsed = ((f + 1 - 2) * substeps) as f64 * dt;
        let o = &world.occluders()[0];
        let want = DVec2::new(0.5, 0.2) + v * elapsed;
        assert!(midpoint(o).distance(want) < 1e-12, "frame {f}: {o:?}");
        let base = DVec2::from(o.to_m) - DVec2::from(o.from_m);
        assert!(base.distance(DVec2::new(0.0, 0.4)) < 1e-12);
        assert_eq!(world.scene().occluders[0], *o);
    }
}

#[test]
fn a_panel_on_a_path_walks_through_its_points_and_stops_at_the_last() {
    let mut cfg = aibo();
    let points = vec![DVec2::new(1.0, 0.2), DVec2::new(1.0, 1.2)];
    cfg.events.push(occluder(
        0,
        panel([0.5, 0.0], [0.5, 0.4]),
        OccluderMotion::Path {
            points: points.clone(),
            speed_mps: 0.5,
        },
    ));
    let mut world = World::new(cfg, 1).unwrap();
    let mut seen = Vec::new();
    for _ in 0..120 {
        world.step(&Command::default());
        seen.push((world.t_s(), midpoint(&world.occluders()[0])));
    }
    for (t, m) in seen {
        // 0.5 m to the first point (1 s), then 1 m up (2 s), then it stands
        let want = if t <= 1.0 {
            DVec2::new(0.5 + 0.5 * t, 0.2)
        } else if t <= 3.0 {
            DVec2::new(1.0, 0.2 + 0.5 * (t - 1.0))
        } else {
            points[1]
        };
        assert!(m.distance(want) < 1e-9, "t = {t}: {m} vs {want}");
    }
}

/// Whether the oracle (exact, no dropout) reports the opponent goal at each frame.
fn goal_seen_per_frame(events: Vec<TimedEvent>, frames: usize) -> Vec<bool> {
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    cfg.events = events;
    let mut world = World::new(cfg, 4).unwrap();
    let goal = landmark_id(&world, "goal-opp");
    let mut oracle = Oracle::new(exact_oracle(), 4);
    let mut out = Percepts::default();
    (0..frames)
        .map(|_| {
            world.step(&Command::default());
            oracle.detect(&world, &mut out);
            out.items.iter().any(|p| p.landmark == Some(goal))
        })
        .collect()
}

#[test]
fn a_moving_panel_hides_the_goal_only_while_it_crosses_the_line_of_sight() {
    // a 2 m wide panel 1 m ahead, sliding left at 1 m/s: beside the sight line at first,
    // across it around t = 2 s, beside it again after t = 3.5 s
    let ev = occluder(
        0,
        panel([1.0, -3.2], [1.0, -1.2]),
        OccluderMotion::Velocity(DVec2::new(0.0, 1.0)),
    );
    let seen = goal_seen_per_frame(vec![ev], 140);
    assert!(seen[..20].iter().all(|&s| s), "in view at first");
    assert!(seen[55..75].iter().all(|&s| !s), "hidden while it crosses");
    assert!(seen[125..].iter().all(|&s| s), "in view again");
    // the same panel standing where it appeared never hides it
    let still = occluder(0, panel([1.0, -3.2], [1.0, -1.2]), OccluderMotion::Still);
    assert!(goal_seen_per_frame(vec![still], 140).iter().all(|&s| s));
}

fn with_ball(kick: Kick) -> Vec<DVec2> {
    let mut cfg = aibo();
    cfg.start = Pose2::new(-2.0, -1.5, 0.0);
    cfg.ball = Some(DVec2::new(0.0, 0.0));
    cfg.ball_rolling_decel_mps2 = 0.3;
    cfg.events.push(TimedEvent {
        frame: 3,
        event: Event::Kick { kick },
    });
    let mut world = World::new(cfg, 1).unwrap();
    run(&mut world, &Command::default(), 40)
        .into_iter()
        .map(|(_, t)| t.ball.unwrap())
        .collect()
}

#[test]
fn a_kick_sets_or_adds_to_the_ball_velocity_and_friction_slows_it() {
    let v = with_ball(Kick::Velocity(DVec2::new(1.0, 0.5)));
    assert!(
        v[..3].iter().all(|b| *b == DVec2::ZERO),
        "still before the kick"
    );
    // after 1 s of rolling at 0.3 m/s² deceleration: 1 s · |v| − 0.15 m along (2, 1)
    let speed = DVec2::new(1.0, 0.5).length();
    let after = v[32]; // frame 32's capture is 30 frames (1 s) after the kick's start
    let want = DVec2::new(1.0, 0.5).normalize() * (speed - 0.15);
    assert!(
        after.distance(want) < 0.02,
        "ball at {after}, expected about {want}"
    );
    // an impulse of 0.05 N·s on the 0.05 kg ball at rest is the same as 1 m/s
    let i = with_ball(Kick::Impulse(DVec2::new(BALL_MASS_KG, 0.0)));
    let v1 = with_ball(Kick::Velocity(DVec2::new(1.0, 0.0)));
    assert!(i[39].distance(v1[39]) < 1e-6, "{} vs {}", i[39], v1[39]);
    assert!(i[39].x > 0.9);
}

#[test]
fn a_kick_without_a_ball_is_an_invalid_world() {
    let mut cfg = aibo();
    cfg.events.push(TimedEvent {
        frame: 1,
        event: Event::Kick {
            kick: Kick::Velocity(DVec2::X),
        },
    });
    let e = World::new(cfg, 1).err().expect("refused").to_string();
    assert!(e.contains("needs a ball"), "{e}");
}
