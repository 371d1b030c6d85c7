//! `Localizer::belief`, what recordings draw: the particle filters expose their particles,
//! the grids every state, the Gaussian filters their hypotheses, each with weights that
//! sum to 1; a sampled belief is the live state (odometry moves it), a Gaussian filter's
//! estimate is its heaviest hypothesis; localizers without one expose nothing.
//! Twenty frames of exact percepts of a known pose, from the announced start.

mod gaussian_driver;

use field::{FieldMap, Params, Percepts, Pose2};
use localization::{RobotSetup, build};

#[test]
fn every_localizer_exposes_the_belief_behind_its_estimate() {
    let field = FieldMap::four_legged_2007();
    let lm = field.landmarks();
    // a heading on one of the grids' 45° bins (their heading model is issue 11 item 4)
    let truth = Pose2::new(-1.0, 0.5, 0.0);
    let mut z = Percepts::default();
    gaussian_driver::exact_percepts(&truth, &lm, true, &mut z);
    assert!(z.items.len() >= 2);
    let params = Params::new();
    // name, samples, hypotheses
    for (name, samples, hyps) in [
        ("odometry", 0, 0),
        ("vision", 0, 0),
        ("ekf", 0, 1),
        ("ukf-mht", 0, 12),
        ("mcl", 1000, 0),
        ("mcl-reinit", 1000, 0),
        ("mcl-restarts", 1000, 0),
        ("augmented-mcl", 500, 0),
        ("sensor-resetting", 1000, 0),
        ("markov", 30 * 20 * 8, 0),
        ("iqe-markov", 30 * 20 * 8, 0),
    ] {
        let ctx = RobotSetup {
            field: &field,
            landmarks: &lm,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(truth),
            seed: localization::RobotSeed::from_root(1),
            params: &params,
        };
        let mut loc = build(name, &ctx).unwrap();
        for _ in 0..20 {
            loc.predict(&Pose2::IDENTITY);
            loc.update(&z);
        }
        let b = loc.belief();
        assert_eq!(b.samples.len(), samples, "{name}: samples");
        assert_eq!(b.hypotheses.len(), hyps, "{name}: hypotheses");
        if samples + hyps == 0 {
            continue;
        }
        let mass: f64 = b.samples.iter().map(|s| s.1).sum::<f64>()
            + b.hypotheses.iter().map(|h| h.2).sum::<f64>();
        assert!((mass - 1.0).abs() < 1e-9, "{name}: weights sum to {mass}");
        let est = loc.estimate().pose;
        if samples > 0 {
            // the samples are the live state: 0.4 m of odometry straight ahead moves
            // the weighted mean by 0.4 m along the samples' headings
            let mean = |b: &localization::Belief| {
                b.samples.iter().fold([0.0; 4], |m, (p, w)| {
                    [
                        m[0] + w * p.x,
                        m[1] + w * p.y,
                        m[2] + w * libm::cos(p.theta),
                        m[3] + w * libm::sin(p.theta),
                    ]
                })
            };
            let before = mean(&b);
            loc.predict(&Pose2::new(0.4, 0.0, 0.0));
            let after = mean(&loc.belief());
            let moved = [after[0] - before[0], after[1] - before[1]];
            let want = [0.4 * before[2], 0.4 * before[3]];
            assert!(
                (moved[0] - want[0]).abs() < 0.08 && (moved[1] - want[1]).abs() < 0.08,
                "{name}: mean moved by {moved:?}, want {want:?}"
            );
        } else {
            // the estimate is the heaviest hypothesis' mean, at the truth
            let best = b
                .hypotheses
                .iter()
                .fold(&b.hypotheses[0], |a, h| if h.2 > a.2 { h } else { a });
            assert_eq!(best.0, est, "{name}");
            assert!(est.distance(&truth) < 0.1, "{name}: {est:?}");
        }
        for (mean, cov, _) in &b.hypotheses {
            assert!(
                mean.is_finite() && cov[0][0] > 0.0 && cov[1][1] > 0.0,
                "{name}"
            );
        }
    }
}
