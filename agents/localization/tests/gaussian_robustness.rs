//! Why: the Gaussian filters must never produce NaN or an unusable covariance, whatever
//! the detector reports (random percepts, none, contradictory ones, a percept at range 0
//! when the robot stands on a landmark), and must be bit-identical per seed, because the
//! harness compares runs and aggregates seeds.

mod gaussian_driver;

use field::{FieldMap, ParamValue, Params, Percept, Percepts, Pose2, angle_diff};
use gaussian_driver::{HZ, is_spd, kidnapped_tour, params, run};
use localization::{RobotSetup, build};
use proptest::prelude::*;

const NAMES: [&str; 3] = ["vision", "ekf", "ukf-mht"];

fn percept(field: &FieldMap, id: usize, known: bool, range: f64, bearing: f64, q: f64) -> Percept {
    let lm = field.landmarks();
    let l = &lm[id % lm.len()];
    Percept {
        quality: q,
        ..Percept::of_landmark(l, range, bearing, known)
    }
}

/// Feeds `frames` to every Gaussian localizer; asserts finite poses, SPD covariances
/// and confidences in [0, 1] after every step.
fn check_sane(field: &FieldMap, p: &Params, start: Pose2, frames: &[(Pose2, Percepts)]) {
    let lm = field.landmarks();
    for name in NAMES {
        let ctx = RobotSetup {
            field,
            landmarks: &lm,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(start),
            seed: localization::RobotSeed::from_root(3),
            params: p,
        };
        let mut loc = build(name, &ctx).unwrap();
        for (k, (u, z)) in frames.iter().enumerate() {
            loc.predict(u);
            loc.update(z);
            let e = loc.estimate();
            assert!(e.pose.is_finite(), "{name} frame {k}: {e:?}");
            assert!(
                is_spd(&e.covariance),
                "{name} frame {k}: {:?}",
                e.covariance
            );
            assert!(
                (0.0..=1.0).contains(&e.confidence),
                "{name} frame {k}: {e:?}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn covariances_stay_symmetric_positive_definite_under_random_percepts(
        frames in prop::collection::vec(
            (
                (-0.05f64..0.05, -0.05f64..0.05, -0.1f64..0.1),
                prop::collection::vec(
                    (0usize..8, any::<bool>(), 0.0f64..8.0, -3.2f64..3.2, 0.0f64..1.0),
                    0..6,
                ),
            ),
            1..40,
        ),
        x in -3.0f64..3.0, y in -2.0f64..2.0, t in -3.2f64..3.2,
        spl in any::<bool>(),
    ) {
        let field = if spl { FieldMap::spl_2020() } else { FieldMap::four_legged_2007() };
        let frames: Vec<(Pose2, Percepts)> = frames
            .into_iter()
            .map(|((dx, dy, dt), ps)| {
                let items = ps
                    .into_iter()
                    .map(|(id, known, r, b, q)| percept(&field, id, known, r, b, q))
                    .collect();
                (Pose2::new(dx, dy, dt), Percepts { items, quality: None })
            })
            .collect();
        check_sane(&field, &Params::new(), Pose2::new(x, y, t), &frames);
        let uniform = params(&[("known_start", ParamValue::Bool(false))]);
        let lm = field.landmarks();
        let ctx = RobotSetup { field: &field, landmarks: &lm, camera: robot::example_camera(), frame_rate_hz: 30.0, start: Some(Pose2::IDENTITY), seed: localization::RobotSeed::from_root(1), params: &uniform };
        let mut loc = build("ukf-mht", &ctx).unwrap();
        for (u, z) in &frames {
            loc.predict(u);
            loc.update(z);
            prop_assert!(is_spd(&loc.estimate().covariance));
        }
    }
}

#[test]
fn no_percepts_at_all_keep_everything_finite() {
    let field = FieldMap::four_legged_2007();
    let frames: Vec<_> = (0..600)
        .map(|k| {
            (
                Pose2::new(0.01, 0.0, if k % 2 == 0 { 0.02 } else { -0.01 }),
                Percepts::default(),
            )
        })
        .collect();
    check_sane(&field, &Params::new(), Pose2::new(0.0, 0.0, 0.0), &frames);
}

#[test]
fn a_percept_at_range_zero_on_a_landmark_keeps_everything_finite() {
    let field = FieldMap::four_legged_2007();
    let lm = field.landmarks();
    // standing on the left beacon, looking at the opponent goal
    let beacon = lm.iter().position(|l| l.name == "beacon-left").unwrap();
    let on = Pose2::new(lm[beacon].position.x, lm[beacon].position.y, -0.6);
    let goal = lm.iter().position(|l| l.name == "goal-opp").unwrap();
    let (r, b) = on.range_bearing_to(lm[goal].position);
    let z = Percepts {
        items: vec![
            percept(&field, beacon, true, 0.0, 0.0, 1.0),
            percept(&field, goal, true, r, b, 1.0),
        ],
        quality: None,
    };
    let frames: Vec<_> = (0..60).map(|_| (Pose2::IDENTITY, z.clone())).collect();
    check_sane(&field, &Params::new(), on, &frames);
    // and a start that is exactly on the landmark with only that percept
    let alone = Percepts {
        items: vec![percept(&field, beacon, true, 0.0, 0.0, 1.0)],
        quality: None,
    };
    let frames: Vec<_> = (0..60).map(|_| (Pose2::IDENTITY, alone.clone())).collect();
    check_sane(&field, &Params::new(), on, &frames);
}

#[test]
fn all_contradictory_percepts_keep_everything_finite() {
    let field = FieldMap::spl_2008();
    // every landmark reported twice, at incompatible ranges and bearings, full quality
    let mut items = vec![];
    for id in 0..6 {
        items.push(percept(
            &field,
            id,
            true,
            0.3 + id as f64,
            2.5 - id as f64,
            1.0,
        ));
        items.push(percept(
            &field,
            id,
            id % 2 == 0,
            7.0 - id as f64,
            -1.0 + 0.4 * id as f64,
            1.0,
        ));
    }
    let z = Percepts {
        items,
        quality: None,
    };
    let frames: Vec<_> = (0..90)
        .map(|_| (Pose2::new(0.01, 0.0, 0.01), z.clone()))
        .collect();
    check_sane(&field, &Params::new(), Pose2::new(1.0, 0.5, 0.3), &frames);
}

#[test]
fn estimates_are_bit_identical_on_two_runs() {
    let field = FieldMap::spl_2008();
    let t = kidnapped_tour(&field, 30 * HZ, 15 * HZ);
    let uniform = params(&[("known_start", ParamValue::Bool(false))]);
    for name in NAMES {
        for p in [Params::new(), uniform.clone()] {
            if name != "ukf-mht" && !p.is_empty() {
                continue;
            }
            let a = run(name, &field, &p, t.truth[0], &t, false, 7);
            let b = run(name, &field, &p, t.truth[0], &t, false, 7);
            assert_eq!(a.estimates.len(), b.estimates.len());
            for (k, (x, y)) in a.estimates.iter().zip(&b.estimates).enumerate() {
                let bits = |e: &localization::Estimate| {
                    let mut v = vec![
                        e.pose.x.to_bits(),
                        e.pose.y.to_bits(),
                        e.pose.theta.to_bits(),
                        e.confidence.to_bits(),
                    ];
                    v.extend(e.covariance.iter().flatten().map(|c| c.to_bits()));
                    v
                };
                assert_eq!(bits(x), bits(y), "{name} frame {k}");
            }
            assert_eq!(a.stats, b.stats);
            // the run did something: the estimate moved
            assert!(
                angle_diff(
                    a.estimates[0].pose.theta,
                    a.estimates.last().unwrap().pose.theta
                ) != 0.0
            );
        }
    }
}

#[test]
fn parameters_are_read_and_checked() {
    let field = FieldMap::four_legged_2007();
    let lm = field.landmarks();
    for (name, key) in [
        ("vision", "lsq_iterations"),
        ("ekf", "gate_chi2"),
        ("ukf-mht", "hypotheses"),
    ] {
        let p = params(&[(key, ParamValue::Int(0))]);
        let ctx = RobotSetup {
            field: &field,
            landmarks: &lm,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(Pose2::IDENTITY),
            seed: localization::RobotSeed::from_root(1),
            params: &p,
        };
        let e = build(name, &ctx).err().expect("0 is out of range");
        assert!(e.to_string().contains(key), "{name}: {e}");
    }
    let p = params(&[
        ("hypotheses", ParamValue::Int(4)),
        ("ukf_kappa", ParamValue::Float(0.5)),
    ]);
    let ctx = RobotSetup {
        field: &field,
        landmarks: &lm,
        camera: robot::example_camera(),
        frame_rate_hz: 30.0,
        start: Some(Pose2::IDENTITY),
        seed: localization::RobotSeed::from_root(1),
        params: &p,
    };
    assert!(build("ukf-mht", &ctx).is_ok());
}
