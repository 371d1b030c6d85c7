//! Contacts are resolved by rapier while the legs keep walking: a robot that walks into a
//! goal post or a standing robot is stopped or deflected, and its odometry nevertheless
//! reports the commanded motion (the blocked case of the odometry model).

mod common;
use common::*;
use field::Pose2;
use sim::{OtherRobot, World};

#[test]
fn robot_walking_into_a_post_stays_put_while_odometry_advances() {
    let mut cfg = nao_2008();
    // opp-left post at (2.975, 0.7), Ø 0.1; NAO body Ø 0.3: contact at x = 2.775
    cfg.start = Pose2::new(2.5, 0.7, 0.0);
    let mut world = World::new(cfg, 1).unwrap();
    let steps = run(&mut world, &walk(0.25, 0.0, 0.0), 120);
    let end = steps.last().unwrap().1.pose;
    assert!(end.x < 2.78, "walked through the post: {end:?}");
    assert!(end.x > 2.70, "never reached the post: {end:?}");
    assert!((end.y - 0.7).abs() < 0.02, "{end:?}");
    let odo = integrate_odometry(&steps);
    // 4 s at 0.25 m/s less the acceleration phase (0.25 / 0.5 s · 0.25 / 2 = 0.0625 m)
    assert!((odo.x - (4.0 * 0.25 - 0.0625)).abs() < 0.01, "{odo:?}");
    assert!(
        steps[60..].iter().all(|s| s.1.blocked),
        "blocked flag not set"
    );
    assert!(
        steps[..10].iter().all(|s| !s.1.blocked),
        "blocked before contact"
    );
}

#[test]
fn robot_hitting_a_post_off_centre_is_deflected_sideways() {
    let mut cfg = nao_2008();
    cfg.start = Pose2::new(2.5, 0.62, 0.0); // 8 cm right of the post's centre line
    let mut world = World::new(cfg, 1).unwrap();
    let steps = run(&mut world, &walk(0.25, 0.0, 0.0), 90);
    let end = steps.last().unwrap().1.pose;
    assert!(end.y < 0.62 - 0.03, "not deflected: {end:?}");
}

#[test]
fn robot_walking_into_a_standing_robot_is_slowed_down() {
    let mut cfg = nao_2008();
    cfg.start = Pose2::new(0.0, 0.0, 0.0);
    cfg.others.push(OtherRobot {
        name: "wall".into(),
        spec: cfg.robot.clone(),
        start: Pose2::new(0.5, 0.0, 0.0),
        tour: vec![],
        speed_mps: 0.0,
        looping: true,
        start_delay_s: 0.0,
    });
    let mut world = World::new(cfg, 1).unwrap();
    let steps = run(&mut world, &walk(0.25, 0.0, 0.0), 120);
    let end = &steps.last().unwrap().1;
    let odo = integrate_odometry(&steps);
    // bodies touch at x = 0.2; beyond that the walker shoves an equal mass whose
    // velocity is reset every tick (its feet), so it advances at about half speed
    assert!(
        end.pose.x < 0.2 + 0.6 * (odo.x - 0.2),
        "{:?} odo {odo:?}",
        end.pose
    );
    assert!(
        end.others[0].x > 0.5,
        "the standing robot was not pushed at all"
    );
}

#[test]
fn nothing_leaves_the_carpet() {
    let mut cfg = aibo();
    cfg.start = Pose2::new(2.0, 1.0, 0.5);
    let mut world = World::new(cfg.clone(), 1).unwrap();
    let steps = run(&mut world, &walk(0.3, 0.0, 0.0), 300);
    let h = cfg.field.carpet_half_extent();
    for (_, t) in &steps {
        assert!(t.pose.x.abs() < h.x && t.pose.y.abs() < h.y, "{:?}", t.pose);
    }
}
