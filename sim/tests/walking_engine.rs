//! The walking engine clamps requests to the preset's speed caps and reaches them only
//! through its acceleration limits; the body (in free space) follows it.

mod common;
use common::*;
use sim::World;

#[test]
fn speed_caps_are_respected_in_every_direction() {
    let cfg = aibo();
    let r = cfg.robot.clone();
    for (cmd, cap) in [
        (walk(10.0, 0.0, 0.0), (r.max_forward_mps, 0.0, 0.0)),
        (walk(-10.0, 0.0, 0.0), (-r.max_backward_mps, 0.0, 0.0)),
        (walk(0.0, 10.0, 0.0), (0.0, r.max_side_mps, 0.0)),
        (walk(0.0, -10.0, 0.0), (0.0, -r.max_side_mps, 0.0)),
        (walk(0.0, 0.0, 50.0), (0.0, 0.0, r.max_turn_rps)),
        (walk(0.0, 0.0, -50.0), (0.0, 0.0, -r.max_turn_rps)),
    ] {
        let mut world = World::new(cfg.clone(), 3).unwrap();
        let mut prev = world.truth().pose;
        for _ in 0..60 {
            let (_, t) = world.step(&cmd);
            let v = world.walk_velocity();
            assert!(v.vx_mps <= r.max_forward_mps && v.vx_mps >= -r.max_backward_mps);
            assert!(v.vy_mps.abs() <= r.max_side_mps && v.omega_rps.abs() <= r.max_turn_rps);
            let speed = prev.distance(&t.pose) * cfg.frame_rate_hz;
            assert!(speed <= r.max_forward_mps * 1.001, "true speed {speed}");
            prev = t.pose;
        }
        let v = world.walk_velocity();
        assert_eq!((v.vx_mps, v.vy_mps, v.omega_rps), cap, "cap not reached");
    }
}

#[test]
fn acceleration_limits_are_respected() {
    let cfg = aibo();
    let r = cfg.robot.clone();
    let frame = 1.0 / cfg.frame_rate_hz;
    let mut world = World::new(cfg.clone(), 3).unwrap();
    let mut prev = world.walk_velocity();
    let mut speeds = vec![];
    // forward, then a sudden reverse with a turn
    for cmd in [walk(0.3, 0.2, 1.0), walk(-0.2, -0.2, -1.0)] {
        for _ in 0..45 {
            world.step(&cmd);
            let v = world.walk_velocity();
            let dv = ((v.vx_mps - prev.vx_mps).powi(2) + (v.vy_mps - prev.vy_mps).powi(2)).sqrt();
            assert!(dv <= r.max_accel_mps2 * frame + 1e-12, "dv {dv}");
            let dw = (v.omega_rps - prev.omega_rps).abs();
            assert!(dw <= r.max_turn_accel_rps2 * frame + 1e-12, "dw {dw}");
            speeds.push(v.vx_mps);
            prev = v;
        }
    }
    // the limit is actually used: the first frame gains exactly accel · frame in |v|,
    // along the direction of the request
    let expected = r.max_accel_mps2 * frame * 0.3 / (0.3f64 * 0.3 + 0.2 * 0.2).sqrt();
    assert!(
        (speeds[0] - expected).abs() < 1e-9,
        "{} vs {expected}",
        speeds[0]
    );
}

#[test]
fn free_body_follows_the_walking_engine() {
    let mut world = World::new(aibo(), 3).unwrap();
    let start = world.truth().pose;
    let steps = run(&mut world, &walk(0.25, 0.05, 0.4), 60);
    let odo = integrate_odometry(&steps);
    let truth = start.between(&steps.last().unwrap().1.pose);
    assert!(
        (odo.x - truth.x).abs() < 1e-3 && (odo.y - truth.y).abs() < 1e-3,
        "{odo:?} {truth:?}"
    );
    assert!(field::angle_diff(odo.theta, truth.theta).abs() < 1e-3);
}
