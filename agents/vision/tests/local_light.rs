//! Calibration that follows local light (issue 13 item 3): under a window gradient the
//! carpet in view is lit differently from the landmarks, and one light per frame cannot
//! hold. On frames from the real renderer under the suite's window gradient (0.6 towards
//! +y, 6000 K), the per-cell light must find the beacon on the dark side that the
//! whole-frame calibration misses; under uniform light (several levels, several seeds)
//! the per-cell calibration must segment exactly as the whole-frame one.

use field::{ObjectKind, ParamValue, Params, Percepts, Pose2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use render::{FrameEffects, Lighting};
use vision::Frontend;

mod common;

fn params(local: bool) -> Params {
    let mut p = Params::new();
    p.set("calibration", ParamValue::Str("auto".into()));
    p.set("local_light", ParamValue::Bool(local));
    p
}

use common::AiboRig as Rig;

impl Rig {
    /// Runs `frames` frames from `pose` under `lighting` (the camera honouring exposure
    /// requests, as the world does) and returns the last frame's percepts and front end.
    fn run(
        &mut self,
        local: bool,
        lighting: Lighting,
        pose: Pose2,
        seed: u64,
        frames: usize,
    ) -> (Percepts, Frontend) {
        let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(seed, "local-light-test"));
        let mut fe = Frontend::new(&params(local)).unwrap();
        let out = self.settle(
            lighting,
            &FrameEffects::default(),
            pose,
            &mut rng,
            &mut fe,
            frames,
        );
        (out, fe)
    }
}

fn window() -> Lighting {
    Lighting {
        illuminance: 1.0,
        colour_temperature_k: 6000.0,
        gradient: 0.6,
        gradient_direction_rad: std::f64::consts::FRAC_PI_2,
    }
}

/// Poses from which the beacon on the dark side (0, −1.95) is in view, 1.2–2.2 m away.
const DARK_BEACON_POSES: [(f64, f64, f64); 6] = [
    (0.0, 0.0, -1.57),
    (-0.6, 0.0, -1.27),
    (0.6, 0.0, -1.87),
    (0.0, -0.5, -1.57),
    (-1.0, -0.5, -0.99),
    (0.9, -0.3, -2.09),
];

/// Share of (pose, seed) cases whose last frame reports the dark-side beacon within
/// 0.3 m of its true distance, and the count of goals reported (none is in view).
fn dark_beacon(local: bool) -> (f64, u32) {
    let mut rig = Rig::new();
    let lms = rig.field.landmarks();
    let (mut hit, mut total, mut goals) = (0, 0, 0);
    for seed in 1..=4 {
        for (x, y, t) in DARK_BEACON_POSES {
            let pose = Pose2::new(x, y, t);
            let (out, _) = rig.run(local, window(), pose, seed, 6);
            let found = out.items.iter().any(|p| {
                p.kind == ObjectKind::Beacon
                    && p.landmark.is_some_and(|id| {
                        let l = &lms[id.0 as usize];
                        let d = (l.position - glam::DVec2::new(x, y)).length();
                        l.name == "beacon-right" && (p.range_m - d).abs() < 0.3
                    })
            });
            hit += found as u32;
            goals += out
                .items
                .iter()
                .filter(|p| p.kind == ObjectKind::Goal)
                .count() as u32;
            total += 1;
        }
    }
    (f64::from(hit) / f64::from(total), goals)
}

#[test]
fn local_light_finds_the_beacon_on_the_dark_side_of_a_window_gradient() {
    let (whole, whole_goals) = dark_beacon(false);
    let (local, local_goals) = dark_beacon(true);
    eprintln!(
        "dark-side beacon within 0.3 m: whole frame {whole:.2} ({whole_goals} goals), local {local:.2} ({local_goals} goals)"
    );
    assert!(local >= 0.75, "local light: {local:.2} of 24 cases");
    assert!(
        whole <= 0.5,
        "whole-frame light unexpectedly good: {whole:.2}"
    );
    assert!(
        local_goals <= whole_goals,
        "local light reports more (false) goals: {local_goals} vs {whole_goals}"
    );
}

#[test]
fn under_uniform_light_every_cell_keeps_the_frames_filters() {
    let mut rig = Rig::new();
    for (seed, illuminance, kelvin) in [(1, 1.0, 6500.0), (2, 0.4, 3500.0), (3, 2.2, 8000.0)] {
        let lighting = Lighting {
            illuminance,
            colour_temperature_k: kelvin,
            ..Lighting::default()
        };
        for (x, y, t) in [(0.8, 0.0, 0.0), (0.0, 0.0, 1.57), (-1.0, 0.5, 3.0)] {
            let pose = Pose2::new(x, y, t);
            let (a, fa) = rig.run(false, lighting, pose, seed, 6);
            let (b, fb) = rig.run(true, lighting, pose, seed, 6);
            let l = fb.calibrator().unwrap().local().unwrap();
            assert_eq!(l.local_cells(), 0, "light {illuminance} pose {pose:?}");
            assert_eq!(fa.segmenter().raw(), fb.segmenter().raw());
            assert_eq!(a, b);
        }
    }
}
