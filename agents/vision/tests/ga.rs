//! The genetic-algorithm detectors on frames from the real renderer: from known poses
//! every variant must measure a fully visible goal's distance within a stated tolerance;
//! the fitness must lie in [0, 1] and be higher at the true pose than at perturbed ones
//! (or the GA has nothing to climb); runs must be deterministic per seed; `derived_beta`
//! must produce the tilt-derived β; and the final population must reach the percept,
//! where the localization's occupation-grid sensor model reads it. On spl-2020, whose
//! goals are white like the field lines, no variant may find a goal in the lines alone,
//! and a white goal in view must be ranged within the stated tolerances (several noise
//! seeds).

mod common;

use camera::{CameraModel, Frame, HeadJoints};
use common::Shot;
use field::preset::FieldMap;
use field::{ObjectKind, ParamValue, Params, Percept, Percepts, Pose2};
use glam::DVec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vision::{GaDetector, GaVariant, Genes};

/// Stated tolerance on the distance to a fully visible goal (relative).
const GOAL_TOLERANCE: f64 = 0.15;

fn render(field: &FieldMap, robot: &str, pose: &Pose2, joints: HeadJoints) -> (Frame, CameraModel) {
    common::render(
        field,
        pose,
        &Shot {
            robot,
            joints,
            ..Shot::default()
        },
    )
}

/// Range of a field point from the robot's centre.
fn true_range(pose: &Pose2, p: DVec2) -> f64 {
    (p - DVec2::new(pose.x, pose.y)).length()
}

fn goals(p: &Percepts) -> Vec<&Percept> {
    p.items
        .iter()
        .filter(|x| x.kind == ObjectKind::Goal)
        .collect()
}

fn params(kv: &[(&str, &str)]) -> Params {
    let mut p = Params::new();
    for (k, v) in kv {
        p.set(*k, ParamValue::parse(v));
    }
    p
}

/// The cases: field, robot, pose, the goal in view.
fn cases() -> Vec<(FieldMap, &'static str, Pose2, &'static str)> {
    vec![
        (
            FieldMap::spl_2008(),
            "nao-v3",
            Pose2::new(0.5, 0.0, 0.0),
            "goal-opp",
        ),
        (
            FieldMap::spl_2008(),
            "nao-v3",
            Pose2::new(-0.6, 0.3, std::f64::consts::PI),
            "goal-own",
        ),
        (
            FieldMap::four_legged_2007(),
            "aibo-ers7",
            Pose2::new(0.8, 0.0, 0.0),
            "goal-opp",
        ),
    ]
}

#[test]
fn fully_visible_goal_distance_within_tolerance_for_every_variant() {
    for (field, robot, pose, name) in cases() {
        let lm = field
            .landmarks()
            .into_iter()
            .find(|l| l.name == name)
            .unwrap();
        let (frame, cam) = render(&field, robot, &pose, HeadJoints::default());
        let r = true_range(&pose, lm.position);
        for v in GaVariant::ALL {
            // a few frames, as in a run: the clone schedule carries the population on
            let mut d =
                GaDetector::new(&field, v, &Params::new(), robot::RobotSeed::from_root(3)).unwrap();
            let mut out = Percepts::default();
            for _ in 0..3 {
                d.detect(&frame, &cam, &mut out);
            }
            let g = goals(&out);
            assert_eq!(
                g.len(),
                1,
                "{} {name} from {pose:?}: {:?}",
                v.name(),
                out.items
            );
            assert_eq!(g[0].landmark, Some(lm.id), "{} {name}", v.name());
            let rel = (g[0].range_m - r).abs() / r;
            eprintln!(
                "{} {} {name}: {:.3} m vs {r:.3} m ({:.1} %), fitness {:.3}",
                field.name,
                v.name(),
                g[0].range_m,
                rel * 100.0,
                g[0].quality
            );
            assert!(
                rel < GOAL_TOLERANCE,
                "{} {name}: {} vs {r}",
                v.name(),
                g[0].range_m
            );
        }
    }
}

#[test]
fn fitness_is_in_unit_interval_and_highest_at_the_true_pose() {
    for (field, robot, pose, name) in cases() {
        let lm = field
            .landmarks()
            .into_iter()
            .find(|l| l.name == name)
            .unwrap();
        let (frame, cam) = render(&field, robot, &pose, HeadJoints::default());
        let mut d = GaDetector::new(
            &field,
            GaVariant::Cellular,
            &Params::new(),
            robot::RobotSeed::from_root(1),
        )
        .unwrap();
        let mut out = Percepts::default();
        d.detect(&frame, &cam, &mut out);
        let obj = d
            .objects()
            .iter()
            .position(|o| o.landmark == Some(lm.id))
            .unwrap();
        let target = pose.inverse_transform_point(lm.position);
        // the goal faces the robot head-on in every case
        let truth = Genes::for_target(&cam, target, 0.0);
        let f0 = d.fitness_of(&truth, obj, &cam);
        assert!(f0 > 0.5 && f0 <= 1.0, "{name}: fitness at the truth {f0}");
        let perturbed = [
            Genes {
                d_m: truth.d_m * 1.2,
                ..truth
            },
            Genes {
                d_m: truth.d_m * 0.8,
                ..truth
            },
            Genes {
                alpha_rad: truth.alpha_rad + 0.08,
                ..truth
            },
            Genes {
                beta_rad: truth.beta_rad - 0.06,
                ..truth
            },
            Genes {
                theta_rad: 0.6,
                ..truth
            },
        ];
        for g in perturbed {
            let f = d.fitness_of(&g, obj, &cam);
            assert!((0.0..=1.0).contains(&f), "{f}");
            assert!(f < f0, "{name}: {g:?} has {f} ≥ {f0} at the truth");
        }
        // far off: nothing in common
        let away = Genes {
            alpha_rad: truth.alpha_rad + 1.2,
            ..truth
        };
        assert_eq!(d.fitness_of(&away, obj, &cam), 0.0);
    }
}

#[test]
fn runs_are_deterministic_per_seed() {
    let field = FieldMap::spl_2008();
    let pose = Pose2::new(0.2, 0.2, 0.1);
    let frames: Vec<_> = [0.0, 0.2, 0.4]
        .iter()
        .map(|&yaw| {
            render(
                &field,
                "nao-v3",
                &pose,
                HeadJoints {
                    yaw_rad: yaw,
                    pitch_rad: 0.0,
                },
            )
        })
        .collect();
    for v in GaVariant::ALL {
        let run = |seed| {
            let mut d =
                GaDetector::new(&field, v, &Params::new(), robot::RobotSeed::from_root(seed))
                    .unwrap();
            let mut out = Percepts::default();
            let mut all = Vec::new();
            for (f, c) in &frames {
                d.detect(f, c, &mut out);
                all.push(out.clone());
            }
            all
        };
        let a = run(11);
        assert_eq!(a, run(11), "{}", v.name());
        assert_ne!(a, run(12), "{}: the seed must matter", v.name());
    }
}

#[test]
fn derived_beta_is_the_tilt_derived_value() {
    let field = FieldMap::spl_2008();
    let pose = Pose2::new(0.5, 0.1, 0.05);
    let joints = HeadJoints {
        yaw_rad: 0.1,
        pitch_rad: 0.15,
    };
    let (frame, cam) = render(&field, "nao-v3", &pose, joints);
    let p = params(&[("derived_beta", "true")]);
    let mut d = GaDetector::new(
        &field,
        GaVariant::Cellular,
        &p,
        robot::RobotSeed::from_root(5),
    )
    .unwrap();
    let mut out = Percepts::default();
    d.detect(&frame, &cam, &mut out);
    let g = goals(&out);
    assert_eq!(g.len(), 1, "{:?}", out.items);
    let c = cam.position_in_robot();
    for ind in &g[0].population {
        // the individual's ground point, from the camera
        let q = DVec2::new(libm::cos(ind.alpha_rad), libm::sin(ind.alpha_rad)) * ind.d_m;
        let d_cam = (q - c.truncate()).length();
        let expect = libm::atan2(c.z, d_cam) - cam.tilt_rad();
        assert!(
            (ind.beta_rad - expect).abs() < 1e-9,
            "β {} vs derived {expect}",
            ind.beta_rad
        );
        assert_eq!(vision::ga::derived_beta(&cam, d_cam), expect);
    }
    // with β evolved it is free: some individual leaves the floor
    let mut d = GaDetector::new(
        &field,
        GaVariant::Cellular,
        &Params::new(),
        robot::RobotSeed::from_root(5),
    )
    .unwrap();
    d.detect(&frame, &cam, &mut out);
    let g = goals(&out);
    assert!(g[0].population.iter().any(|ind| {
        let q = DVec2::new(libm::cos(ind.alpha_rad), libm::sin(ind.alpha_rad)) * ind.d_m;
        let d_cam = (q - c.truncate()).length();
        (ind.beta_rad - vision::ga::derived_beta(&cam, d_cam)).abs() > 1e-6
    }));
}

#[test]
fn final_population_is_in_the_percept() {
    let field = FieldMap::four_legged_2007();
    let pose = Pose2::new(0.8, 0.0, 0.0);
    let (frame, cam) = render(&field, "aibo-ers7", &pose, HeadJoints::default());
    for n in [12, 7] {
        let p = params(&[("population", &n.to_string())]);
        let mut d = GaDetector::new(
            &field,
            GaVariant::Panmictic,
            &p,
            robot::RobotSeed::from_root(2),
        )
        .unwrap();
        let mut out = Percepts::default();
        d.detect(&frame, &cam, &mut out);
        let g = goals(&out);
        assert_eq!(g.len(), 1);
        let pop = &g[0].population;
        assert_eq!(pop.len(), n);
        assert!(pop.iter().all(|i| (0.0..=1.0).contains(&i.fitness)));
        // the detection is the population's first individual, in the percept's frame
        assert_eq!(pop[0].fitness, g[0].quality);
        assert!((pop[0].d_m - g[0].range_m).abs() < 1e-12);
        assert!((pop[0].alpha_rad - g[0].bearing_rad).abs() < 1e-12);
        assert_eq!(g[0].orientation_rad, Some(pop[0].theta_rad));
        assert!(pop.iter().all(|i| i.fitness <= pop[0].fitness));
    }
}

#[test]
fn nothing_is_reported_without_the_object_colours() {
    // facing the side line: no goal colour, no percept; the threshold also refuses
    let field = FieldMap::spl_2008();
    let pose = Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let (frame, cam) = render(&field, "nao-v3", &pose, HeadJoints::default());
    let mut d = GaDetector::new(
        &field,
        GaVariant::Cellular,
        &Params::new(),
        robot::RobotSeed::from_root(1),
    )
    .unwrap();
    let mut out = Percepts::default();
    d.detect(&frame, &cam, &mut out);
    assert!(goals(&out).is_empty(), "{:?}", out.items);
}

#[test]
fn parameters_are_range_checked() {
    let field = FieldMap::spl_2008();
    for (k, v) in [
        ("population", "1"),
        ("mutation", "1.5"),
        ("mw", "-0.1"),
        ("derived_beta", "3"),
    ] {
        assert!(
            GaDetector::new(
                &field,
                GaVariant::Cellular,
                &params(&[(k, v)]),
                robot::RobotSeed::from_root(1)
            )
            .is_err(),
            "{k}={v}"
        );
    }
}

#[test]
fn integral_image_counts_match_a_direct_count() {
    // random class buffers with the class in a sub-box: every rectangle (also ones
    // reaching outside the image) must count what a loop counts
    use rand::RngExt;
    let mut rng = ChaCha8Rng::from_seed([3; 32]);
    let mut sat = vision::ga::Integral::default();
    // rows of one chunk and a rest, and of several chunks (the AIBO's 208 columns)
    for (trial, (w, h)) in [(37usize, 23usize); 20]
        .into_iter()
        .chain([(208, 40); 10])
        .enumerate()
    {
        let mut buf = vec![0u8; w * h];
        let (bx, by) = (rng.random_range(0..w), rng.random_range(0..h));
        let (bw, bh) = if w > 100 { (70, 20) } else { (13, 9) };
        for y in by..h.min(by + bh) {
            for x in bx..w.min(bx + bw) {
                if rng.random::<f64>() < 0.4 {
                    buf[y * w + x] = 3;
                }
            }
        }
        if trial % 5 == 0 {
            buf.fill(0); // an empty class
        }
        sat.build(&buf, w, h, 3);
        let total = buf.iter().filter(|&&c| c == 3).count() as u32;
        assert_eq!(sat.total(), total);
        for _ in 0..200 {
            let x0 = rng.random_range(-5..w as i32 + 5);
            let x1 = rng.random_range(-5..w as i32 + 5);
            let y0 = rng.random_range(-5..h as i32 + 5);
            let y1 = rng.random_range(-5..h as i32 + 5);
            let mut n = 0;
            for y in y0.max(0)..y1.min(h as i32) {
                for x in x0.max(0)..x1.min(w as i32) {
                    n += (buf[y as usize * w + x as usize] == 3) as u32;
                }
            }
            assert_eq!(sat.rect(x0, y0, x1, y1), n, "[{x0},{x1})×[{y0},{y1})");
        }
    }
}

#[test]
fn beacons_are_told_apart_by_their_band_order() {
    let field = FieldMap::four_legged_2007();
    let lms = field.landmarks();
    for (theta, name) in [
        (std::f64::consts::FRAC_PI_2, "beacon-left"),
        (-std::f64::consts::FRAC_PI_2, "beacon-right"),
    ] {
        let pose = Pose2::new(0.3, 0.0, theta);
        let lm = lms.iter().find(|l| l.name == name).unwrap();
        let (frame, cam) = render(&field, "aibo-ers7", &pose, HeadJoints::default());
        let mut d = GaDetector::new(
            &field,
            GaVariant::Cellular,
            &Params::new(),
            robot::RobotSeed::from_root(4),
        )
        .unwrap();
        let mut out = Percepts::default();
        for _ in 0..3 {
            d.detect(&frame, &cam, &mut out);
        }
        let b: Vec<_> = out
            .items
            .iter()
            .filter(|p| p.kind == ObjectKind::Beacon)
            .collect();
        assert_eq!(b.len(), 1, "{name}: {:?}", out.items);
        assert_eq!(b[0].landmark, Some(lm.id), "{name}");
        assert_eq!(b[0].orientation_rad, None);
        let r = true_range(&pose, lm.position);
        eprintln!(
            "{name}: {:.3} m vs {r:.3} m, fitness {:.3}",
            b[0].range_m, b[0].quality
        );
        assert!((b[0].range_m - r).abs() / r < GOAL_TOLERANCE, "{name}");
    }
}

/// Stated tolerances on the distance to a fully visible white goal over several noise
/// seeds and every variant (relative): the mean, and each detection (one GA run of 12 ×
/// 24 settles on a partial fit now and then; over 36 runs the largest error was 16 %
/// with the wrapping cellular ring, 20.5 % (ga-cellular-restarts, goal-own, seed 2) since
/// the ring was cut in issue 14).
const WHITE_GOAL_TOLERANCE: (f64, f64) = (0.10, 0.25);

/// A NAO V6 frame of spl-2020 at the suite's 320 × 240, noise seed `seed`.
fn render_spl_2020(field: &FieldMap, pose: &Pose2, seed: u64) -> (Frame, CameraModel) {
    common::render(
        field,
        pose,
        &Shot {
            robot: "nao-v6",
            size: Some((320, 240)),
            seed,
            ..Shot::default()
        },
    )
}

#[test]
fn white_goals_are_not_found_in_field_lines() {
    // spl-2020: the goals are white like every line; looking across the centre circle,
    // along the halfway line and at a penalty area from the side, no goal in view
    let field = FieldMap::spl_2020();
    for pose in [
        Pose2::new(0.0, -1.8, std::f64::consts::FRAC_PI_2),
        Pose2::new(-1.0, 1.5, -std::f64::consts::FRAC_PI_2),
        Pose2::new(0.0, -2.8, std::f64::consts::FRAC_PI_2),
        Pose2::new(2.5, 2.5, -std::f64::consts::FRAC_PI_2),
    ] {
        for seed in [1, 2, 3] {
            let (frame, cam) = render_spl_2020(&field, &pose, seed);
            for v in GaVariant::ALL {
                let mut d =
                    GaDetector::new(&field, v, &Params::new(), robot::RobotSeed::from_root(seed))
                        .unwrap();
                let mut out = Percepts::default();
                for _ in 0..3 {
                    d.detect(&frame, &cam, &mut out);
                }
                assert!(
                    goals(&out).is_empty(),
                    "{} from {pose:?}, seed {seed}: {:?}",
                    v.name(),
                    out.items
                );
            }
        }
    }
}

#[test]
fn white_goal_above_field_lines_is_found_within_tolerance() {
    let field = FieldMap::spl_2020();
    let lms = field.landmarks();
    let mut rels = Vec::new();
    for (pose, name) in [
        (Pose2::new(1.5, 0.0, 0.0), "goal-opp"),
        (Pose2::new(2.0, 0.2, 0.05), "goal-opp"),
        (Pose2::new(-1.8, -0.3, std::f64::consts::PI), "goal-own"),
    ] {
        let lm = lms.iter().find(|l| l.name == name).unwrap();
        let r = true_range(&pose, lm.position);
        for seed in [1, 2, 3] {
            let (frame, cam) = render_spl_2020(&field, &pose, seed);
            for v in GaVariant::ALL {
                let mut d =
                    GaDetector::new(&field, v, &Params::new(), robot::RobotSeed::from_root(seed))
                        .unwrap();
                let mut out = Percepts::default();
                for _ in 0..3 {
                    d.detect(&frame, &cam, &mut out);
                }
                let g = goals(&out);
                assert_eq!(
                    g.len(),
                    1,
                    "{} {name} from {pose:?}: {:?}",
                    v.name(),
                    out.items
                );
                assert_eq!(g[0].landmark, None, "the two white goals look alike");
                let rel = (g[0].range_m - r).abs() / r;
                eprintln!(
                    "spl-2020 {} {name} seed {seed}: {:.3} m vs {r:.3} m ({:.1} %), fitness {:.3}",
                    v.name(),
                    g[0].range_m,
                    rel * 100.0,
                    g[0].quality
                );
                assert!(
                    rel < WHITE_GOAL_TOLERANCE.1,
                    "{} {name}: {} vs {r}",
                    v.name(),
                    g[0].range_m
                );
                rels.push(rel);
            }
        }
    }
    let mean = rels.iter().sum::<f64>() / rels.len() as f64;
    eprintln!(
        "mean relative error {:.1} % over {}",
        mean * 100.0,
        rels.len()
    );
    assert!(mean < WHITE_GOAL_TOLERANCE.0, "mean relative error {mean}");
}

/// The GA ball detector (`ga-ball`, thesis §6.2.1): a ball in view at 0.6–1.5 m in
/// front of the NAO (2008 field) and the AIBO is ranged by the best individual within
/// 15 % with β derived and 35 % with β evolved (a floating ball of another size fits
/// too: 22.6 % at 0.6 m on the NAO, the rest under 6 %), at the right bearing, reported as
/// an orange ball without a landmark; a frame without the ball reports none.
#[test]
fn ga_ball_ranges_a_ball_in_view_and_reports_none_without_one() {
    for (field, robot) in [
        (FieldMap::spl_2008(), "nao-v3"),
        (FieldMap::four_legged_2007(), "aibo-ers7"),
    ] {
        let pose = Pose2::new(0.5, 0.1, 0.0);
        let r_ball = field.ball_diameter_m / 2.0;
        for (dist, bearing) in [(0.6, 0.1), (1.0, -0.15), (1.5, 0.0)] {
            let at = DVec2::new(pose.x, pose.y)
                + DVec2::new(libm::cos(bearing), libm::sin(bearing)) * dist;
            let joints = HeadJoints {
                yaw_rad: 0.0,
                pitch_rad: 0.35,
            };
            let (frame, cam) = common::render(
                &field,
                &pose,
                &Shot {
                    robot,
                    joints,
                    ball: Some(at.extend(r_ball)),
                    ..Shot::default()
                },
            );
            for derived in ["false", "true"] {
                let mut d = GaDetector::new(
                    &field,
                    GaVariant::PanmicticRestarts,
                    &params(&[("derived_beta", derived)]),
                    robot::RobotSeed::from_root(3),
                )
                .unwrap()
                .with_ball(&field, robot::RobotSeed::from_root(3));
                let mut out = Percepts::default();
                for _ in 0..3 {
                    d.detect(&frame, &cam, &mut out);
                }
                let balls: Vec<&Percept> = out
                    .items
                    .iter()
                    .filter(|p| p.kind == ObjectKind::Ball)
                    .collect();
                assert_eq!(balls.len(), 1, "{robot} {dist} m: {:?}", out.items);
                let b = balls[0];
                assert_eq!(b.landmark, None);
                assert_eq!(b.material, field::Material::Orange);
                assert!(b.orientation_rad.is_none());
                let truth = true_range(&pose, at);
                let rel = (b.range_m - truth).abs() / truth;
                eprintln!(
                    "{robot} ball {dist} m derived_beta={derived}: {:.3} m ({:.1} %), bearing {:.3} vs {bearing}, fitness {:.3}",
                    b.range_m,
                    100.0 * rel,
                    b.bearing_rad,
                    b.quality
                );
                let tol = if derived == "true" { 0.15 } else { 0.35 };
                assert!(rel < tol, "{robot} {dist} m: {} vs {truth}", b.range_m);
                assert!((b.bearing_rad - bearing).abs() < 0.05);
            }
        }
        // no ball in the frame: no ball percept
        let (frame, cam) = common::render(
            &field,
            &pose,
            &Shot {
                robot,
                ..Shot::default()
            },
        );
        let mut d = GaDetector::new(
            &field,
            GaVariant::PanmicticRestarts,
            &Params::new(),
            robot::RobotSeed::from_root(3),
        )
        .unwrap()
        .with_ball(&field, robot::RobotSeed::from_root(3));
        let mut out = Percepts::default();
        d.detect(&frame, &cam, &mut out);
        assert!(out.items.iter().all(|p| p.kind != ObjectKind::Ball));
    }
}
