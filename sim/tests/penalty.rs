//! A removal penalty: off the field for its duration (no frames, no odometry, no
//! collisions), then back on a touchline facing the field.

mod common;
use common::*;
use field::{Pose2, Side, angle_diff};
use glam::DVec2;
use sim::{Event, TimedEvent, World, penalty_return, penalty_return_x};
use std::f64::consts::FRAC_PI_2;

#[test]
fn a_penalized_robot_is_off_the_field_for_its_duration_then_on_the_touchline_facing_in() {
    let mut cfg = nao_2008();
    cfg.render = true;
    cfg.start = Pose2::new(1.0, 0.8, 0.3);
    cfg.events.push(TimedEvent {
        frame: 10,
        event: Event::Penalty {
            duration_s: 1.0,
            side: None,
            x_m: None,
            announced: false,
        },
    });
    let field = cfg.field.clone();
    let mut world = World::new(cfg, 4).unwrap();
    let steps = run(&mut world, &walk(0.2, 0.0, 0.2), 60);
    // off the field from the start of frame 10 (tick 40) for 1 s (120 ticks): frames
    // 10..=38 are captured off the field, frame 39's capture (tick 160) is the return
    for (i, (obs, gt)) in steps.iter().enumerate() {
        let off = (10..39).contains(&i);
        assert_eq!((obs.penalized, gt.penalized), (off, off), "frame {i}");
        if off {
            assert_eq!(obs.odometry, Pose2::IDENTITY, "frame {i}: no odometry");
            // the pose stays where it was picked up
            assert_eq!(gt.pose, steps[10].1.pose, "frame {i}");
        }
    }
    assert_eq!(steps[10].1.events, vec!["penalty"]);
    assert_eq!(steps[39].1.events, vec!["penalty-return"]);
    // no ball: the touchline nearer to where it was removed (y > 0: left), facing −y,
    // halfway between the centre line and the own goal line
    let expect = penalty_return(&field, Side::Left, penalty_return_x(&field));
    assert_eq!(expect.y, 2.0 - 0.025);
    assert!((expect.x + 1.5).abs() < 1e-12);
    let back = steps[39].1.pose;
    assert!(back.distance(&expect) < 1e-5, "{back:?} vs {expect:?}");
    assert!(angle_diff(back.theta, -FRAC_PI_2).abs() < 1e-5);
    assert_eq!(steps[39].0.odometry, Pose2::IDENTITY);
    assert!(steps[40].0.odometry.x > 0.0, "walks again");
}

#[test]
fn the_return_side_is_the_one_farther_from_the_ball_unless_given() {
    for (ball_y, side, expect_y_sign) in [
        (1.0, None, -1.0),
        (-1.0, None, 1.0),
        (1.0, Some(Side::Left), 1.0),
    ] {
        let mut cfg = aibo();
        cfg.ball = Some(DVec2::new(0.5, ball_y));
        cfg.events.push(TimedEvent {
            frame: 2,
            event: Event::Penalty {
                duration_s: 0.2,
                side,
                x_m: Some(-0.5),
                announced: false,
            },
        });
        let mut world = World::new(cfg, 1).unwrap();
        let steps = run(&mut world, &Default::default(), 12);
        let p = steps[11].1.pose;
        assert!(p.y * expect_y_sign > 1.7, "{p:?}");
        assert!((p.x + 0.5).abs() < 1e-5);
        assert!(angle_diff(p.theta, -expect_y_sign * FRAC_PI_2).abs() < 1e-5);
    }
}

#[test]
fn nothing_collides_with_a_robot_off_the_field() {
    // another robot walks through the spot where the robot was picked up
    let mut cfg = aibo();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    cfg.others.push(sim::OtherRobot {
        name: "walker".into(),
        spec: cfg.robot.clone(),
        start: Pose2::new(-1.0, 0.0, 0.0),
        tour: vec![DVec2::new(1.0, 0.0)]
            .into_iter()
            .map(Into::into)
            .collect(),
        speed_mps: 0.3,
        looping: true,
        start_delay_s: 0.0,
    });
    cfg.events.push(TimedEvent {
        frame: 1,
        event: Event::Penalty {
            duration_s: 9.0,
            side: None,
            x_m: None,
            announced: false,
        },
    });
    let mut world = World::new(cfg, 1).unwrap();
    let steps = run(&mut world, &Default::default(), 240);
    let walker = steps[239].1.others[0];
    assert!(walker.x > 0.9, "the walker passed: {walker:?}");
    assert_eq!(steps[239].1.pose, steps[1].1.pose);
}

#[test]
fn an_announced_penalty_is_told_while_off_the_field_and_an_unannounced_one_never() {
    for announced in [false, true] {
        let mut cfg = nao_2008();
        cfg.events.push(TimedEvent {
            frame: 10,
            event: Event::Penalty {
                duration_s: 1.0,
                side: None,
                x_m: None,
                announced,
            },
        });
        let mut world = World::new(cfg, 4).unwrap();
        let steps = run(&mut world, &walk(0.2, 0.0, 0.0), 60);
        for (i, (obs, _)) in steps.iter().enumerate() {
            let told = announced && (10..39).contains(&i);
            assert_eq!(
                obs.penalty_announced, told,
                "announced {announced}, frame {i}"
            );
        }
        // the return frame itself: no longer penalized, and the robot is told so
        assert!(!steps[39].0.penalized && !steps[39].0.penalty_announced);
    }
}
