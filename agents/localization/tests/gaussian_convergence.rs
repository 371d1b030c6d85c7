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
        if r0.percepts[k] < 2 {
            assert_eq!(r0.estimates[k].pose, r0.estimates[k - 1].pose, "frame {k}");
        }
    }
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
