//! The grids' heading (issue 11 item 4): `markov` must not depend on the robot's heading
//! being a multiple of 45° (its 8 heading bins). With `heading = "tracked"` (the default)
//! each state estimates its own heading within its bin from the bearings it sees; the
//! thesis's form (`heading = "thesis"`: one heading residual shared by all states, moved
//! by odometry only) stays selectable and behaves as before, including its failure: what
//! it sees can never correct a heading error inside a bin.
//!
//! The driver is `sampling_driver`'s tour with noisy percepts: range × (1 + 5 %·n),
//! bearing + 1.7°·n, n standard normal from a seeded stream (the seed of each case), so
//! the seeds differ; odometry is exact except at a kidnap, where it says nothing.

#[path = "sampling_driver.rs"]
mod driver;

use driver::{make, params, settled_from, tour, tour_from};
use field::{FieldMap, ParamValue, Params, Percepts, Pose2};
use localization::Localizer;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const FRAMES: usize = 900;
const KIDNAP: usize = 300;

/// `driver::percepts` with seeded noise.
fn noisy(field: &FieldMap, truth: &Pose2, rng: &mut ChaCha8Rng) -> Percepts {
    let mut ps = driver::percepts(field, truth);
    for p in &mut ps.items {
        let nr: f64 = StandardNormal.sample(rng);
        let nb: f64 = StandardNormal.sample(rng);
        p.range_m *= 1.0 + 0.05 * nr;
        p.bearing_rad += 0.03 * nb;
    }
    ps
}

/// Position (m) and heading (rad) errors per frame along `truth`; the odometry of frame
/// `kidnap` says nothing.
fn run(
    loc: &mut dyn Localizer,
    field: &FieldMap,
    truth: &[Pose2],
    kidnap: Option<usize>,
    seed: u64,
) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut ep, mut et) = (Vec::new(), Vec::new());
    for i in 0..truth.len() {
        if i > 0 {
            let odo = if kidnap == Some(i) {
                Pose2::IDENTITY
            } else {
                truth[i - 1].between(&truth[i])
            };
            loc.predict(&odo);
        }
        loc.update(&noisy(field, &truth[i], &mut rng));
        let e = loc.estimate().pose;
        ep.push(e.distance(&truth[i]));
        et.push(field::angle_diff(e.theta, truth[i].theta).abs());
    }
    (ep, et)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn heading(h: &str) -> Params {
    params(&[("heading", ParamValue::Str(h.into()))])
}

/// The tour, kidnapped at frame `KIDNAP` back to its start with the heading turned by
/// `dtheta` from the heading before the kidnap (the robot then turns on the spot and
/// walks the tour again).
fn kidnapped_tour(f: &FieldMap, dtheta: f64) -> Vec<Pose2> {
    let lap = tour(f, FRAMES);
    let before = lap[KIDNAP - 1].theta;
    let again = tour_from(f, FRAMES - KIDNAP, before + dtheta);
    lap[..KIDNAP].iter().chain(&again).copied().collect()
}

/// First frame from which position error < 0.3 m and heading error < 15° hold to the end.
fn recovered_from(ep: &[f64], et: &[f64]) -> Option<usize> {
    let ok: Vec<f64> = ep
        .iter()
        .zip(et)
        .map(|(&p, &t)| {
            if p < 0.3 && t < 15f64.to_radians() {
                0.0
            } else {
                1.0
            }
        })
        .collect();
    settled_from(&ok, 0.5)
}

#[test]
fn grids_track_a_tour_started_at_20_degrees() {
    for f in [FieldMap::four_legged_2007(), FieldMap::spl_2008()] {
        let truth = tour_from(&f, FRAMES, 20f64.to_radians());
        for name in ["markov", "iqe-markov", "markov-ga-grid"] {
            for seed in 1..=3 {
                let mut loc = make(name, &f, truth[0], seed, &params(&[]));
                let (ep, et) = run(loc.as_mut(), &f, &truth, None, seed);
                let (p, t) = (mean(&ep[150..]), mean(&et[150..]).to_degrees());
                assert!(
                    p < 0.12 && t < 4.0,
                    "{name} on {}, seed {seed}, start 20°: mean error {p:.3} m, {t:.2}° after 5 s",
                    f.name
                );
            }
        }
    }
}

#[test]
fn markov_recovers_from_kidnaps_at_arbitrary_headings() {
    for f in [FieldMap::four_legged_2007(), FieldMap::spl_2008()] {
        for deg in [20.0f64, 65.0, 110.0] {
            let truth = kidnapped_tour(&f, deg.to_radians());
            for seed in 1..=3 {
                let mut loc = make("markov", &f, truth[0], seed, &params(&[]));
                let (ep, et) = run(loc.as_mut(), &f, &truth, Some(KIDNAP), seed);
                assert!(ep[KIDNAP + 1] > 0.3, "the kidnap must be felt");
                let from = recovered_from(&ep, &et);
                assert!(
                    from.is_some_and(|k| k > KIDNAP && k <= KIDNAP + 300),
                    "markov on {}, heading change {deg}°, seed {seed}: within 0.3 m and 15° \
                     from frame {from:?} (kidnap at {KIDNAP})",
                    f.name
                );
                let after = mean(&ep[KIDNAP + 300..]);
                assert!(
                    after < 0.15,
                    "{deg}°, seed {seed}: {after:.3} m after recovery"
                );
            }
        }
    }
}

/// The thesis form is selectable and is what it was: on the heading lattice it tracks the
/// tour as before, and its estimates are bit for bit those of the code before the tracked
/// form existed (a digest of the estimates of `markov` at commit dcbbfa8); 20° off the
/// lattice it fails as the thesis's grid does, where the tracked form does not.
#[test]
fn thesis_heading_form_is_selectable_and_unchanged() {
    let f = FieldMap::four_legged_2007();
    let truth = tour(&f, 600);
    let mut loc = make("markov", &f, truth[0], 1, &heading("thesis"));
    let est = driver::estimates(loc.as_mut(), &f, &truth);
    // FNV-1a over the estimates' bits
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for e in est.iter().flatten() {
        for b in e.to_le_bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    }
    assert_eq!(
        h, THESIS_DIGEST,
        "the thesis form's estimates changed: {h:#018x}"
    );
    let (ep, _) = run(
        make("markov", &f, truth[0], 1, &heading("thesis")).as_mut(),
        &f,
        &truth,
        None,
        1,
    );
    assert!(
        mean(&ep[150..]) < 0.12,
        "thesis on the lattice: {:.3}",
        mean(&ep[150..])
    );
    let off = tour_from(&f, FRAMES, 20f64.to_radians());
    for seed in 1..=3 {
        let thesis = run(
            make("markov", &f, off[0], seed, &heading("thesis")).as_mut(),
            &f,
            &off,
            None,
            seed,
        );
        let tracked = run(
            make("markov", &f, off[0], seed, &heading("tracked")).as_mut(),
            &f,
            &off,
            None,
            seed,
        );
        let (a, b) = (mean(&thesis.0[150..]), mean(&tracked.0[150..]));
        let (at, bt) = (mean(&thesis.1[150..]), mean(&tracked.1[150..]));
        assert!(
            at.to_degrees() > 10.0 && a > 2.0 * b,
            "seed {seed}, start 20°: thesis {a:.3} m {:.1}°, tracked {b:.3} m {:.1}°",
            at.to_degrees(),
            bt.to_degrees()
        );
    }
}

/// [`thesis_heading_form_is_selectable_and_unchanged`]'s digest.
const THESIS_DIGEST: u64 = 0x7937_1e86_29de_d934;

/// Unknown heading forms are refused with the allowed ones.
#[test]
fn unknown_heading_form_is_refused() {
    let f = FieldMap::four_legged_2007();
    let lm = f.landmarks();
    let p = heading("fine");
    let ctx = localization::RobotSetup {
        field: &f,
        landmarks: &lm,
        camera: robot::example_camera(),
        frame_rate_hz: 30.0,
        start: Some(Pose2::IDENTITY),
        seed: localization::RobotSeed::from_root(1),
        params: &p,
    };
    let err = localization::build("markov", &ctx).err().expect("refused");
    let msg = err.to_string();
    assert!(
        msg.contains("heading") && msg.contains("tracked") && msg.contains("thesis"),
        "{msg}"
    );
}
