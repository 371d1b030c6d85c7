//! Other robots' tours: `looping = false` stops at the last waypoint, a waypoint heading is
//! turned to on arrival before the robot walks on, and `start_delay_s` keeps it standing
//! at its start until then.

mod common;
use common::*;
use field::{Pose2, angle_diff};
use glam::DVec2;
use sim::world::{OTHER_HEADING_TOL_RAD, OTHER_REACH_M};
use sim::{GroundTruth, Observation, OtherRobot, OtherWaypoint, World, WorldConfig};

fn with_other(tour: Vec<OtherWaypoint>, looping: bool, start_delay_s: f64) -> WorldConfig {
    let mut cfg = aibo();
    cfg.start = Pose2::new(-2.5, -1.5, 0.0);
    cfg.others.push(OtherRobot {
        name: "walker".into(),
        spec: cfg.robot.clone(),
        start: Pose2::new(0.0, 0.0, 0.0),
        tour,
        speed_mps: 0.25,
        looping,
        start_delay_s,
    });
    cfg
}

fn at(x: f64, y: f64) -> OtherWaypoint {
    DVec2::new(x, y).into()
}

fn other(steps: &[(Observation, GroundTruth)], i: usize) -> Pose2 {
    steps[i].1.others[0]
}

#[test]
fn a_tour_that_does_not_loop_stops_at_its_last_waypoint() {
    let tour = vec![at(1.0, 0.0), at(1.0, 1.0)];
    let run_it = |looping: bool| {
        let mut world = World::new(with_other(tour.clone(), looping, 0.0), 1).unwrap();
        run(&mut world, &walk(0.0, 0.0, 0.0), 900)
    };
    let once = run_it(false);
    // it arrives at the last waypoint within 15 s and stays there
    let last = DVec2::new(1.0, 1.0);
    let arrived = (0..once.len())
        .find(|&i| other(&once, i).position().distance(last) < OTHER_REACH_M)
        .expect("it reaches the last waypoint");
    assert!(arrived < 450, "arrived at frame {arrived}");
    for i in arrived + 1..once.len() {
        let d = other(&once, i).position().distance(last);
        assert!(
            d < OTHER_REACH_M + 0.01,
            "frame {i}: {d} m from the last waypoint"
        );
    }
    // the looping one walks back to the first waypoint (the default, as before)
    let looping = run_it(true);
    let back = (arrived + 1..looping.len())
        .any(|i| other(&looping, i).position().distance(DVec2::new(1.0, 0.0)) < 0.1);
    assert!(back, "a looping tour returns to its first waypoint");
}

#[test]
fn a_waypoint_heading_is_turned_to_on_arrival() {
    let heading = 2.5; // rad, about 143°
    let tour = vec![OtherWaypoint {
        position: DVec2::new(0.8, 0.0),
        heading_rad: Some(heading),
    }];
    let mut world = World::new(with_other(tour.clone(), false, 0.0), 1).unwrap();
    let steps = run(&mut world, &walk(0.0, 0.0, 0.0), 300);
    let end = other(&steps, steps.len() - 1);
    assert!(end.position().distance(DVec2::new(0.8, 0.0)) < OTHER_REACH_M + 0.01);
    let err = angle_diff(end.theta, heading).abs();
    assert!(
        err <= OTHER_HEADING_TOL_RAD + 1e-3,
        "heading error {err} rad"
    );
    // without the heading it keeps the heading it walked in with (about 0)
    let mut plain = tour;
    plain[0].heading_rad = None;
    let mut world = World::new(with_other(plain, false, 0.0), 1).unwrap();
    let steps = run(&mut world, &walk(0.0, 0.0, 0.0), 300);
    let end = other(&steps, steps.len() - 1);
    assert!(end.theta.abs() < 0.2, "heading {}", end.theta);

    // in a loop it turns at every arrival, then walks on
    let tour = vec![
        OtherWaypoint {
            position: DVec2::new(1.0, 0.0),
            heading_rad: Some(std::f64::consts::PI),
        },
        at(0.0, 0.0),
    ];
    let mut world = World::new(with_other(tour, true, 0.0), 1).unwrap();
    let steps = run(&mut world, &walk(0.0, 0.0, 0.0), 900);
    let turned_there = steps.iter().any(|(_, t)| {
        let p = t.others[0];
        p.position().distance(DVec2::new(1.0, 0.0)) < OTHER_REACH_M
            && angle_diff(p.theta, std::f64::consts::PI).abs() <= OTHER_HEADING_TOL_RAD + 1e-3
    });
    assert!(
        turned_there,
        "it faced the waypoint's heading at the waypoint"
    );
    let back_home = steps
        .iter()
        .skip(300)
        .any(|(_, t)| t.others[0].position().length() < OTHER_REACH_M + 0.01);
    assert!(back_home, "it walked on to the next waypoint");
}

#[test]
fn a_start_delay_keeps_the_robot_standing_until_then() {
    let tour = vec![at(1.0, 0.0)];
    let mut world = World::new(with_other(tour.clone(), true, 2.0), 1).unwrap();
    let steps = run(&mut world, &walk(0.0, 0.0, 0.0), 90);
    // frames captured before t = 2 s: at its start, exactly
    for (o, t) in &steps {
        if o.t_s < 2.0 - 1e-9 {
            assert_eq!(t.others[0], Pose2::new(0.0, 0.0, 0.0), "t = {}", o.t_s);
        }
    }
    // then it walks: 1 s later it has gone about 0.25 m
    let (o, t) = steps.last().unwrap();
    let x = t.others[0].x;
    assert!(x > 0.15 && x < 0.3, "t = {}: x = {x}", o.t_s);
    // without the delay it is further on the same frame
    let mut world = World::new(with_other(tour, true, 0.0), 1).unwrap();
    let undelayed = run(&mut world, &walk(0.0, 0.0, 0.0), 90);
    assert!(undelayed.last().unwrap().1.others[0].x > x + 0.3);
}
