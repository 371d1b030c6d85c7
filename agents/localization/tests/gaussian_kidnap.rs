//! Why: pins the difference between the single-hypothesis `ekf` and the multi-hypothesis
//! `ukf-mht` after a kidnap (the robot carried ≥ 2.4 m and turned 180°, odometry saying
//! nothing): what is measured is recovery as the harness defines it — position error
//! < 0.3 m and heading error < 15° held for 2 s (60 frames) — starting within 10 s
//! (300 frames at 30 Hz) of the kidnap. `ukf-mht` must recover, and count its reset;
//! `ekf` must not (it gates every percept out and keeps dead-reckoning on the old pose).
//! Recovery may come from a percept-derived reset or from a spread hypothesis that the
//! percepts pull in; the reset mechanism itself is pinned separately.

mod gaussian_driver;

use field::{FieldMap, Params};
use gaussian_driver::{HZ, kidnapped_tour, run};

const DEG: f64 = std::f64::consts::PI / 180.0;
const KIDNAP: usize = 15 * HZ;
const WINDOW: usize = 10 * HZ;
const HOLD: usize = 2 * HZ;

#[test]
fn ukf_recovers_from_a_kidnap_within_10s_and_ekf_does_not() {
    for field in [FieldMap::four_legged_2007(), FieldMap::spl_2008()] {
        for identify in [true, false] {
            let t = kidnapped_tour(&field, KIDNAP + WINDOW + HOLD, KIDNAP);
            assert!(t.truth[KIDNAP].distance(&t.truth[KIDNAP - 1]) > 2.0);
            let ukf = run(
                "ukf-mht",
                &field,
                &Params::new(),
                t.truth[0],
                &t,
                identify,
                1,
            );
            let ekf = run("ekf", &field, &Params::new(), t.truth[0], &t, identify, 1);
            // both were tracking before the kidnap
            for r in [&ukf, &ekf] {
                assert!(r.pos_err[KIDNAP - 1] < 0.05, "{}", field.name);
            }
            let rec = ukf.recovered(KIDNAP, HOLD, 0.3, 15.0 * DEG);
            eprintln!(
                "{} identify={identify}: ukf-mht recovered {:?} frames after the kidnap, resets {}",
                field.name,
                rec.map(|r| r - KIDNAP),
                ukf.stats.resets
            );
            assert!(
                rec.is_some_and(|r| r - KIDNAP <= WINDOW),
                "ukf-mht on {}: {rec:?}",
                field.name
            );
            let ekf_rec = ekf.recovered(KIDNAP, HOLD, 0.3, 15.0 * DEG);
            assert_eq!(ekf_rec, None, "ekf on {} recovered", field.name);
            assert_eq!(ekf.stats.resets, 0);
        }
    }
}

#[test]
fn ukf_makes_no_resets_on_a_tour_without_kidnaps() {
    for field in [FieldMap::four_legged_2007(), FieldMap::spl_2008()] {
        let t = gaussian_driver::tour(&field, 40 * HZ);
        let r = run("ukf-mht", &field, &Params::new(), t.truth[0], &t, false, 1);
        assert_eq!(r.stats.resets, 0, "{}", field.name);
    }
}

#[test]
fn a_percept_pose_far_from_the_estimate_replaces_a_hypothesis_and_counts_a_reset() {
    use field::{ParamValue, Percepts, Pose2};
    use localization::{RobotSetup, build};
    let field = FieldMap::spl_2008();
    let lm = field.landmarks();
    // the robot actually stands 2.7 m from the announced start, facing the opponent goal
    let truth = Pose2::new(1.0, -0.5, 0.1);
    let mut z = Percepts::default();
    gaussian_driver::exact_percepts(&truth, &lm, true, &mut z);
    assert!(z.items.len() >= 2);
    // with one hypothesis only the reset can move it (default: a spread hypothesis may
    // be pulled in first, which makes the reset unnecessary; both must end right)
    for (n, resets_after_first) in [(1, Some(1)), (12, None)] {
        let params = gaussian_driver::params(&[("hypotheses", ParamValue::Int(n))]);
        let ctx = RobotSetup {
            field: &field,
            landmarks: &lm,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(Pose2::new(-1.5, 1.0, 0.0)),
            seed: localization::RobotSeed::from_root(1),
            params: &params,
        };
        let mut loc = build("ukf-mht", &ctx).unwrap();
        loc.predict(&Pose2::IDENTITY);
        loc.update(&z);
        let first = loc.stats().resets;
        if let Some(r) = resets_after_first {
            assert_eq!(first, r);
        }
        // one second of the same frame
        for _ in 0..30 {
            loc.predict(&Pose2::IDENTITY);
            loc.update(&z);
        }
        let e = loc.estimate();
        assert!(e.pose.distance(&truth) < 0.05, "{n} hypotheses: {e:?}");
        // once the estimate agrees with the percepts, no further resets
        assert_eq!(loc.stats().resets, first, "{n} hypotheses");
    }
}
