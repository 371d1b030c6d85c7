//! `markov-ga-grid` (Algorithm 2's occupation grid from a GA detector's population as the
//! Markov sensor model), tested without the GA detectors: populations are synthesised
//! around the true range and bearing of each goal with seeded noise, in the vision crate's
//! convention (genes relative to the robot's centre, θ turning the goal-to-robot direction
//! into the goal's outward normal, the fittest individual first and reported as the
//! percept). What is pinned: without populations it is `markov` bit for bit; with noisy
//! populations it finds the robot from a uniform start (within 12 cm by frame 150, the
//! grids' bound); a wrong detection beside a right one in the same frame (fig. 5.4) does
//! not drag it away, because all populations draw on one occupation grid.

#[path = "sampling_driver.rs"]
mod driver;

use driver::{estimates, make, params, percepts, settled_from, tour};
use field::{FieldMap, GaIndividual, LandmarkKind, ObjectKind, ParamValue, Percepts, Pose2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

const FRAMES: usize = 600;

/// The exact percepts of `truth`, goals carrying a population of 12 individuals around
/// the truth: range × (1 + 5 % noise), bearing + 0.02 rad, θ + 0.1 rad, fitness 0.5–0.9;
/// the fittest first, and the percept reporting it (as the GA detectors do).
fn with_populations(
    field: &FieldMap,
    truth: &Pose2,
    rng: &mut ChaCha8Rng,
    theta: bool,
) -> Percepts {
    let mut ps = percepts(field, truth);
    let lm = field.landmarks();
    for p in &mut ps.items {
        if p.kind != ObjectKind::Goal {
            continue;
        }
        let l = &lm[p.landmark.expect("identified").0 as usize];
        assert!(matches!(l.kind, LandmarkKind::Goal { .. }));
        // θ: from the goal→robot direction to the outward normal
        let to_robot = libm::atan2(truth.y - l.position.y, truth.x - l.position.x);
        let normal = if l.position.x < 0.0 {
            0.0
        } else {
            std::f64::consts::PI
        };
        let th = field::angle_diff(normal, to_robot);
        let mut pop: Vec<GaIndividual> = (0..12)
            .map(|_| {
                let n: [f64; 3] = [
                    rng.sample(StandardNormal),
                    rng.sample(StandardNormal),
                    rng.sample(StandardNormal),
                ];
                GaIndividual {
                    d_m: p.range_m * (1.0 + 0.05 * n[0]),
                    alpha_rad: p.bearing_rad + 0.02 * n[1],
                    beta_rad: 0.0,
                    theta_rad: if theta { th + 0.1 * n[2] } else { 0.0 },
                    fitness: 0.5 + 0.4 * rng.random::<f64>(),
                }
            })
            .collect();
        pop.sort_by(|a, b| b.fitness.total_cmp(&a.fitness));
        p.range_m = pop[0].d_m;
        p.bearing_rad = pop[0].alpha_rad;
        p.quality = pop[0].fitness;
        p.population = pop;
    }
    ps
}

/// Position error per frame of `loc` along `truth`, fed by `frames`.
fn run_with(
    loc: &mut dyn localization::Localizer,
    truth: &[Pose2],
    frames: &[Percepts],
) -> Vec<f64> {
    let mut err = Vec::with_capacity(truth.len());
    for i in 0..truth.len() {
        if i > 0 {
            loc.predict(&truth[i - 1].between(&truth[i]));
        }
        loc.update(&frames[i]);
        err.push(loc.estimate().pose.distance(&truth[i]));
    }
    err
}

#[test]
fn without_populations_it_is_markov_bit_for_bit() {
    let f = FieldMap::four_legged_2007();
    let truth = tour(&f, 200);
    let p = params(&[]);
    let a = estimates(make("markov", &f, truth[0], 3, &p).as_mut(), &f, &truth);
    let b = estimates(
        make("markov-ga-grid", &f, truth[0], 3, &p).as_mut(),
        &f,
        &truth,
    );
    assert_eq!(a, b);
}

#[test]
fn noisy_populations_find_the_robot_from_a_uniform_start_within_12_cm() {
    for f in [FieldMap::four_legged_2007(), FieldMap::spl_2008()] {
        for theta in ["off", "normal"] {
            let truth = tour(&f, FRAMES);
            let mut rng = ChaCha8Rng::seed_from_u64(7);
            let frames: Vec<Percepts> = truth
                .iter()
                .map(|t| with_populations(&f, t, &mut rng, theta == "normal"))
                .collect();
            assert!(
                frames
                    .iter()
                    .any(|ps| ps.items.iter().any(|p| !p.population.is_empty()))
            );
            // the tour starts at heading 0, on the thesis form's heading lattice, which then
            // knows the heading from the first frame; the tracked form (the default) has to
            // find it from the bearings: with rings only (θ off) on spl-2008 (posts, no
            // beacons) that takes until frame 309 (mean error after frame 150: 0.104 m)
            for (heading, within) in [
                ("thesis", 150),
                ("tracked", if theta == "off" { 330 } else { 150 }),
            ] {
                let p = params(&[
                    ("ga_theta", ParamValue::Str(theta.into())),
                    ("heading", ParamValue::Str(heading.into())),
                ]);
                let mut loc = make("markov-ga-grid", &f, truth[0], 7, &p);
                let err = run_with(loc.as_mut(), &truth, &frames);
                let from = settled_from(&err, 0.12);
                let mean = err[150..].iter().sum::<f64>() / (FRAMES - 150) as f64;
                assert!(
                    from.is_some_and(|k| k <= within),
                    "ga_theta={theta}, heading={heading} on {}: below 12 cm from frame {from:?}; \
                     mean after 150: {mean:.3}",
                    f.name
                );
            }
        }
    }
}

/// Fig. 5.4's frame: the own goal is detected right and, in the same frame, the opponent
/// goal wrongly, 1.5 m nearer than it is (with fitness `wrong_fitness`); the mean position
/// error after frame 150.
fn with_a_wrong_detection(wrong_fitness: f64) -> f64 {
    let f = FieldMap::four_legged_2007();
    let lm = f.landmarks();
    let truth = tour(&f, FRAMES);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let is_goal = |l: &&field::Landmark| matches!(l.kind, LandmarkKind::Goal { .. });
    let own = lm
        .iter()
        .filter(is_goal)
        .find(|l| l.position.x < 0.0)
        .unwrap();
    let opp = lm
        .iter()
        .filter(is_goal)
        .find(|l| l.position.x > 0.0)
        .unwrap();
    let mut wrong_frames = 0;
    let frames: Vec<Percepts> = truth
        .iter()
        .map(|t| {
            let mut ps = with_populations(&f, t, &mut rng, false);
            if ps.items.iter().any(|p| p.landmark == Some(own.id))
                && !ps.items.iter().any(|p| p.landmark == Some(opp.id))
            {
                wrong_frames += 1;
                let (r, b) = t.range_bearing_to(opp.position);
                let mut wrong = field::Percept::of_landmark(opp, (r - 1.5).max(0.3), b, true);
                wrong.quality = wrong_fitness;
                wrong.population = (0..12)
                    .map(|k| GaIndividual {
                        d_m: wrong.range_m + 0.02 * k as f64,
                        alpha_rad: b,
                        beta_rad: 0.0,
                        theta_rad: 0.0,
                        fitness: wrong_fitness,
                    })
                    .collect();
                ps.items.push(wrong);
            }
            ps
        })
        .collect();
    assert!(
        wrong_frames > 40,
        "{wrong_frames} frames with the wrong detection"
    );
    let p = params(&[]);
    let err = run_with(
        make("markov-ga-grid", &f, truth[0], 7, &p).as_mut(),
        &truth,
        &frames,
    );
    err[150..].iter().sum::<f64>() / (FRAMES - 150) as f64
}

#[test]
fn a_wrong_detection_in_the_same_frame_as_a_right_one_does_not_drag_the_grid() {
    for fitness in [0.1, 0.9] {
        let err = with_a_wrong_detection(fitness);
        assert!(
            err < 0.12,
            "wrong detection at fitness {fitness}: mean error {err:.3} m"
        );
    }
}
