//! Why: pins that the Gaussian localizers (`vision`, `ekf`, `ukf-mht`) find and keep the
//! true pose when their inputs are exact: from the right start, from a start that is a
//! little off, from no start at all (`ukf-mht`'s global localization), on a colour field
//! with identified and with unidentified posts.

mod gaussian_driver;

use field::{FieldMap, ParamValue, Params, Pose2};
use gaussian_driver::{HZ, params, run, tour};

const DEG: f64 = std::f64::consts::PI / 180.0;

#[test]
fn vision_with_two_or_more_percepts_is_within_5cm_every_frame() {
    for field in [FieldMap::four_legged_2007(), FieldMap::spl_2008()] {
        for identify in [true, false] {
            let t = tour(&field, 40 * HZ);
            let r = run(
                "vision",
                &field,
                &Params::new(),
                t.truth[0],
                &t,
                identify,
                1,
            );
            let mut fixes = 0;
            for k in 1..t.truth.len() {
                if r.percepts[k] >= 2 {
                    fixes += 1;
                    assert!(
                        r.pos_err[k] < 0.05 && r.theta_err[k] < 1.0 * DEG,
                        "{} identify={identify} frame {k}: {:.3} m {:.2}°",
                        field.name,
                        r.pos_err[k],
                        r.theta_err[k] / DEG
                    );
                }
            }
            assert!(fixes > 100, "{}: only {fixes} fixes", field.name);
        }
    }
}

#[test]
fn vision_holds_its_estimate_without_percepts_and_ignores_odometry() {
    let field = FieldMap::four_legged_2007();
    let mut t = tour(&field, 5 * HZ);
    let r0 = run("vision", &field, &Params::new(), t.truth[0], &t, true, 1);
    // the same tour but odometry that claims to walk far: vision must not care
    for o in &mut t.odom {
        *o = Pose2::new(0.5, 0.2, 0.3);
    }
    let r1 = run("vision", &field, &Params::new(), t.truth[0], &t, true, 1);
    assert_eq!(r0.estimates, r1.estimates);
    for k in 1..t.truth.len() {
        if r0.percepts[k] == 0 {
            assert_eq!(r0.estimates[k].pose, r0.estimates[k - 1].pose, "frame {k}");
        }
    }
}

/// Issue 14 item 3: a frame with one landmark gives a pose (the thesis's Vision localizes
/// from every frame's visual information), on that landmark's ring: the percept's range
/// and bearing hold exactly at the estimate. With the default `one_landmark =
/// "arc-middle"` the pose depends on the frame alone (not on the start or the last
/// estimate); `nearest` also moves every such frame; with `hold` the estimate stands
/// still as before.
#[test]
fn vision_with_one_landmark_gives_a_pose_on_its_ring() {
    let field = FieldMap::four_legged_2007();
    let landmarks = field.landmarks();
    let t = tour(&field, 40 * HZ);
    let mut percepts = field::Percepts::default();
    let middle = Params::new();
    let nearest = params(&[("one_landmark", ParamValue::Str("nearest".into()))]);
    let hold = params(&[("one_landmark", ParamValue::Str("hold".into()))]);
    let r = run("vision", &field, &nearest, t.truth[0], &t, true, 1);
    let m0 = run("vision", &field, &middle, t.truth[0], &t, true, 1);
    let m1 = run(
        "vision",
        &field,
        &middle,
        Pose2::new(1.0, -1.0, 2.0),
        &t,
        true,
        1,
    );
    let h = run("vision", &field, &hold, t.truth[0], &t, true, 1);
    let (mut single, mut moved, mut moved_middle) = (0, 0, 0);
    for k in 1..t.truth.len() {
        gaussian_driver::exact_percepts(&t.truth[k], &landmarks, true, &mut percepts);
        if percepts.items.len() != 1 {
            continue;
        }
        single += 1;
        let p = &percepts.items[0];
        let l = landmarks.iter().find(|l| Some(l.id) == p.landmark).unwrap();
        for est in [&r.estimates[k], &m0.estimates[k]] {
            let (range, bearing) = est.pose.range_bearing_to(l.position);
            assert!(
                (range - p.range_m).abs() < 1e-9
                    && field::angle_diff(bearing, p.bearing_rad).abs() < 1e-9,
                "frame {k}: ({range}, {bearing}) vs ({}, {})",
                p.range_m,
                p.bearing_rad
            );
        }
        assert_eq!(m0.estimates[k].pose, m1.estimates[k].pose, "frame {k}");
        assert_eq!(h.estimates[k].pose, h.estimates[k - 1].pose, "frame {k}");
        moved += usize::from(r.estimates[k].pose != r.estimates[k - 1].pose);
        moved_middle += usize::from(m0.estimates[k].pose != m0.estimates[k - 1].pose);
    }
    assert!(single > 100, "only {single} one-landmark frames");
    assert!(moved * 10 >= single * 9, "moved on {moved} of {single}");
    assert!(
        moved_middle * 10 >= single * 9,
        "moved on {moved_middle} of {single}"
    );
}

/// Frames after which the filters from the right start must be within 5 cm and 3°.
const SETTLE: usize = 30;

#[test]
fn ekf_and_ukf_from_the_right_start_stay_within_5cm() {
    for field in [FieldMap::four_legged_2007(), FieldMap::spl_2008()] {
        for name in ["ekf", "ukf-mht"] {
            for identify in [true, false] {
                let t = tour(&field, 40 * HZ);
                let r = run(name, &field, &Params::new(), t.truth[0], &t, identify, 1);
                for k in SETTLE..t.truth.len() {
                    assert!(
                        r.pos_err[k] < 0.05 && r.theta_err[k] < 3.0 * DEG,
                        "{name} on {} identify={identify} frame {k}: {:.3} m {:.2}°",
                        field.name,
                        r.pos_err[k],
                        r.theta_err[k] / DEG
                    );
                }
            }
        }
    }
}

/// From a start 25 cm and 8° off (inside the prior), the filters must be within 5 cm and
/// 3° from this frame on (10 s at 30 Hz).
const CONVERGE_OFF_START: usize = 10 * HZ;

#[test]
fn ekf_and_ukf_from_a_slightly_wrong_start_converge_within_5cm() {
    for field in [FieldMap::four_legged_2007(), FieldMap::spl_2008()] {
        for name in ["ekf", "ukf-mht"] {
            let t = tour(&field, 40 * HZ);
            let s = t.truth[0];
            let start = Pose2::new(s.x + 0.2, s.y - 0.15, s.theta + 8.0 * DEG);
            let r = run(name, &field, &Params::new(), start, &t, true, 1);
            assert!(r.pos_err[0] > 0.2, "the start is off");
            let from = r.settled_from(0..t.truth.len(), 0.05, 3.0 * DEG);
            assert!(
                from.is_some_and(|f| f <= CONVERGE_OFF_START),
                "{name} on {}: settled from {from:?}",
                field.name
            );
        }
    }
}

/// `ukf-mht` without a start: within 5 cm and 3° from this frame on (5 s at 30 Hz).
const CONVERGE_UNIFORM: usize = 5 * HZ;

#[test]
fn ukf_from_a_uniform_start_converges_on_a_tour() {
    let uniform = params(&[("known_start", ParamValue::Bool(false))]);
    for field in [FieldMap::four_legged_2007(), FieldMap::spl_2008()] {
        for identify in [true, false] {
            let t = tour(&field, 40 * HZ);
            // the announced start is far off and must be ignored
            let r = run(
                "ukf-mht",
                &field,
                &uniform,
                Pose2::new(-2.0, 1.5, 2.0),
                &t,
                identify,
                1,
            );
            let from = r.settled_from(0..t.truth.len(), 0.05, 3.0 * DEG);
            eprintln!(
                "ukf-mht uniform on {} identify={identify}: settled from frame {from:?}",
                field.name
            );
            assert!(
                from.is_some_and(|f| f <= CONVERGE_UNIFORM),
                "{}: settled from {from:?}",
                field.name
            );
        }
    }
}
