//! Kidnap, fall and push change the true pose without the walking engine knowing: a
//! kidnap teleports, a fall stops the robot for its duration and turns it, a push slides
//! it; odometry reports none of it.

mod common;
use common::*;
use field::Pose2;
use glam::DVec2;
use sim::{Event, TimedEvent, World};

#[test]
fn kidnap_teleports_and_odometry_reports_nothing_of_it() {
    let mut cfg = aibo();
    let to = Pose2::new(1.5, 1.0, 2.0);
    cfg.events.push(TimedEvent {
        frame: 20,
        event: Event::Kidnap { to: to.into() },
    });
    let frame = 1.0 / cfg.frame_rate_hz;
    let max_step = cfg.robot.max_forward_mps * frame;
    let mut world = World::new(cfg, 2).unwrap();
    // at full speed (after 0.5 s of acceleration) by frame 20
    let steps = run(&mut world, &walk(0.3, 0.0, 0.0), 30);
    let (obs, gt) = &steps[20];
    assert_eq!(gt.events, vec!["kidnap"]);
    assert!(
        steps
            .iter()
            .enumerate()
            .all(|(i, s)| (i == 20) != s.1.events.is_empty())
    );
    // put down at `to`, then one frame of walking along the new heading
    assert!(gt.pose.distance(&to) <= max_step * 1.001, "{:?}", gt.pose);
    assert!(field::angle_diff(gt.pose.theta, to.theta).abs() < 1e-5);
    // odometry is the usual small forward step, nothing of the ~2.5 m jump
    assert!(obs.odometry.x <= max_step * 1.0001 && obs.odometry.y.abs() < 1e-9);
    assert_eq!(obs.odometry, steps[19].0.odometry);
    assert!(!gt.blocked);
}

#[test]
fn fall_stops_the_robot_for_its_duration_and_odometry_reports_nothing() {
    let mut cfg = aibo();
    cfg.events.push(TimedEvent {
        frame: 5,
        event: Event::Fall {
            duration_s: 1.0,
            heading_after_rad: Some(2.0),
        },
    });
    let mut world = World::new(cfg, 2).unwrap();
    let steps = run(&mut world, &walk(0.3, 0.0, 0.0), 60);
    let down_at = steps[4].1.pose.position();
    // 1 s = 30 frames: frames 5..=33 captured while down, 35.. walking again
    for (i, (o, t)) in steps.iter().enumerate().take(34).skip(5) {
        assert!(o.fallen && t.fallen, "frame {i} not fallen");
        assert_eq!(o.odometry, Pose2::IDENTITY, "frame {i}");
        assert!(
            (t.pose.position() - down_at).length() < 0.01,
            "frame {i} moved"
        );
    }
    assert!(!steps[35].0.fallen && !steps[4].0.fallen);
    let up = &steps[40].1.pose;
    assert!(field::angle_diff(up.theta, 2.0).abs() < 1e-5, "{up:?}");
    assert!(
        steps[40].0.odometry.x > 0.0,
        "does not walk after getting up"
    );
}

#[test]
fn fall_without_heading_turns_by_a_seeded_random_amount() {
    let heading_after = |seed| {
        let mut cfg = aibo();
        cfg.events.push(TimedEvent {
            frame: 1,
            event: Event::Fall {
                duration_s: 0.5,
                heading_after_rad: None,
            },
        });
        let mut world = World::new(cfg, seed).unwrap();
        run(&mut world, &walk(0.0, 0.0, 0.0), 30)
            .last()
            .unwrap()
            .1
            .pose
            .theta
    };
    assert_eq!(heading_after(1).to_bits(), heading_after(1).to_bits());
    assert_ne!(heading_after(1), heading_after(2));
}

#[test]
fn push_displaces_a_standing_robot_without_odometry() {
    let mut cfg = aibo();
    let mass = cfg.robot.mass_kg;
    cfg.events.push(TimedEvent {
        frame: 2,
        event: Event::Push {
            impulse_ns: DVec2::new(0.0, mass * 1.0),
        }, // 1 m/s sideways
    });
    let mut world = World::new(cfg, 2).unwrap();
    let start = world.truth().pose;
    let steps = run(&mut world, &walk(0.0, 0.0, 0.0), 40);
    let end = steps.last().unwrap().1.pose;
    // slide of v² / (2·PUSH_DECEL) = 0.25 m
    let slide = v_slide(1.0);
    assert!((end.y - start.y - slide).abs() < 0.02, "{end:?}");
    assert!((end.x - start.x).abs() < 1e-6);
    assert!(steps.iter().all(|s| s.0.odometry == Pose2::IDENTITY));
    assert_eq!(steps[2].1.events, vec!["push"]);
}

fn v_slide(v: f64) -> f64 {
    v * v / (2.0 * sim::world::PUSH_DECEL_MPS2)
}

#[test]
fn an_odometry_event_changes_the_noise_from_its_frame_on() {
    let mut cfg = aibo();
    let mut slippery = sim::OdometryNoise::none();
    slippery.bias_x = -0.2;
    cfg.events.push(TimedEvent {
        frame: 30,
        event: Event::Odometry { noise: slippery },
    });
    let mut world = World::new(cfg, 2).unwrap();
    let steps = run(&mut world, &walk(0.2, 0.0, 0.0), 40);
    // noiseless before: odometry is the believed step; 20 % short from frame 30 on
    let believed = 0.2 / 30.0;
    assert!((steps[29].0.odometry.x - believed).abs() < 1e-9);
    assert!(
        (steps[30].0.odometry.x - 0.8 * believed).abs() < 1e-9,
        "{:?}",
        steps[30].0
    );
    assert_eq!(steps[30].1.events, vec!["odometry"]);
    // the truth walks on as before
    let step = steps[30].1.pose.x - steps[29].1.pose.x;
    assert!((step - believed).abs() < 1e-4, "{step}");
}
