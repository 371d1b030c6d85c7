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

/// The own goal's position and its outer corners (mouth and back, 0.1 m beyond the posts).
fn own_goal(rig: &Rig) -> (glam::DVec2, [glam::DVec2; 4]) {
    let c = rig
        .field
        .landmarks()
        .iter()
        .find(|l| l.name == "goal-own")
        .expect("the four-legged field has an own goal")
        .position;
    let half = rig.field.goal.post_centre_y_m + 0.1;
    let back = c.x.signum() * rig.field.goal.depth_m;
    let d = glam::DVec2::new;
    (
        c,
        [
            c + d(0.0, half),
            c - d(0.0, half),
            c + d(back, half),
            c + d(back, -half),
        ],
    )
}

/// The lighting-window-gradient scenario's leg along the dark side, towards the own goal,
/// as the run walks it: the filters are calibrated first in the darker light before the
/// cloud (gradient 0.6), looking along the goal line at the far corner (no goal in view);
/// then, after the cloud (gradient 0.3), the robot turns on the spot towards the own goal
/// and walks towards it along y = `y` at 0.25 m/s, its heading swinging by `sweep` rad
/// either side of the goal's direction (a 1.5 s period; 0: looking straight on). Counts
/// the frames with the whole own goal in view and with the goal cut by the image border
/// (some of its outer corners in view, some not), and of each those whose percepts report
/// it within 25 % of its distance.
fn dark_side_walk(rig: &mut Rig, calibration: &str, y: f64, seed: u64, sweep: f64) -> Walk {
    let mut p = Params::new();
    p.set("calibration", ParamValue::Str(calibration.into()));
    let mut fe = Frontend::new(&p).unwrap();
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(seed, "dark-side-walk"));
    let before = Lighting {
        gradient: 0.6,
        ..window()
    };
    let after = Lighting {
        gradient: 0.3,
        ..window()
    };
    let mut det = vision::Scanlines::new(&rig.field, &Params::new()).unwrap();
    let mut out = Percepts::default();
    let mut sensor = camera::SensorControls::default();
    let mut pending = None;
    let (goal, ends) = own_goal(rig);
    let lms = rig.field.landmarks();
    let mut walk = Walk::default();
    let mut frame = |rig: &mut Rig, lighting: Lighting, pose: Pose2, score: bool| {
        let scene = render::Scene {
            lighting,
            ..render::Scene::of_field(&rig.field)
        };
        rig.renderer.render(
            &scene,
            &rig.cam,
            &pose,
            &sensor,
            &FrameEffects::default(),
            &mut rng,
            &mut rig.frame,
        );
        let cam = rig.cam;
        let req = fe.run(&rig.frame, &sensor, &mut out, |seg, out| {
            det.detect_segmented(seg, &cam, out)
        });
        if let Some(p) = pending.take() {
            sensor = p;
        }
        pending = req.or(pending);
        let at = glam::DVec2::new(pose.x, pose.y);
        let corners_in_view = ends
            .iter()
            .filter(|&&e| {
                let d = e - at;
                field::angle_diff(libm::atan2(d.y, d.x), pose.theta).abs() < rig.half_fov
            })
            .count();
        if score && corners_in_view > 0 {
            let dist = (goal - at).length();
            let hit = out.items.iter().any(|p| {
                p.kind == ObjectKind::Goal
                    && p.landmark
                        .is_some_and(|id| lms[id.0 as usize].name == "goal-own")
                    && (p.range_m - dist).abs() < 0.25 * dist
            }) as u32;
            let (seen, hits) = if corners_in_view == ends.len() {
                (&mut walk.whole, &mut walk.whole_hit)
            } else {
                (&mut walk.cut, &mut walk.cut_hit)
            };
            *seen += 1;
            *hits += hit;
        }
    };
    let x0 = 1.45;
    for _ in 0..15 {
        frame(rig, before, Pose2::new(x0, y, -1.9), false);
    }
    let heading = -3.06;
    for i in 0..=20 {
        let t = -1.9 + (heading + 1.9) * f64::from(i) / 20.0;
        frame(rig, after, Pose2::new(x0, y, t), true);
    }
    for i in 1..=150 {
        let x = x0 - 0.25 / 30.0 * f64::from(i);
        let swing = sweep * libm::sin(std::f64::consts::TAU * f64::from(i) / 45.0);
        frame(rig, after, Pose2::new(x, y, heading + swing), true);
    }
    walk
}

/// Frame counts of [`dark_side_walk`].
#[derive(Debug, Default, Clone, Copy)]
struct Walk {
    /// Frames with the whole own goal in view.
    whole: u32,
    /// Of those, frames reporting it within 25 % of its distance.
    whole_hit: u32,
    /// Frames with the own goal cut by the image border.
    cut: u32,
    /// Of those, frames reporting it within 25 % of its distance.
    cut_hit: u32,
}

#[test]
fn the_own_goal_on_the_dark_side_of_a_window_gradient_is_no_worse_than_with_static_filters() {
    let mut rig = Rig::new();
    let (mut seen, mut hit_static, mut hit_auto) = (0, 0, 0);
    for seed in 1..=3 {
        for y in [-0.8, -0.9] {
            let st = dark_side_walk(&mut rig, "static", y, seed, 0.0);
            let au = dark_side_walk(&mut rig, "auto", y, seed, 0.0);
            let (s, h, a) = (st.whole, st.whole_hit, au.whole_hit);
            assert_eq!(s, au.whole, "the same frames");
            eprintln!("seed {seed} y {y}: own goal in view {s}, reported static {h}, auto {a}");
            seen += s;
            hit_static += h;
            hit_auto += a;
        }
    }
    let (rs, ra) = (
        f64::from(hit_static) / f64::from(seen),
        f64::from(hit_auto) / f64::from(seen),
    );
    eprintln!("own goal within 25 %: static {rs:.3}, auto (local light) {ra:.3} of {seen} frames");
    assert!(seen >= 600, "the own goal in view in only {seen} frames");
    assert!(rs >= 0.9, "static filters: {rs:.3} (the test's premise)");
    assert!(
        ra >= rs - 0.02,
        "local-light auto {ra:.3} vs static {rs:.3}"
    );
}

/// The same leg with the heading swinging ±0.5 rad, so that the own goal slides out of
/// the image over either border and back: a goal cut by the border is often lit
/// differently from the frame by less than `local_levels` (the carpet beneath it, near
/// the goal, a few levels brighter), while the frame's filters, kept at the darker
/// entry because the frame's light has not drifted `drift_levels` from it, end below the
/// goal's yellow. Auto must report the cut goal no less often than static filters do.
#[test]
fn the_own_goal_cut_by_the_image_border_on_the_dark_side_is_no_worse_than_with_static_filters() {
    let mut rig = Rig::new();
    let (mut seen, mut hit_static, mut hit_auto) = (0, 0, 0);
    for seed in 1..=3 {
        for y in [-0.8, -0.9] {
            let st = dark_side_walk(&mut rig, "static", y, seed, 0.5);
            let au = dark_side_walk(&mut rig, "auto", y, seed, 0.5);
            assert_eq!(st.cut, au.cut, "the same frames");
            eprintln!(
                "seed {seed} y {y}: own goal cut by the border {}, reported static {}, auto {} (whole in view {}: static {}, auto {})",
                st.cut, st.cut_hit, au.cut_hit, st.whole, st.whole_hit, au.whole_hit
            );
            seen += st.cut;
            hit_static += st.cut_hit;
            hit_auto += au.cut_hit;
        }
    }
    let (rs, ra) = (
        f64::from(hit_static) / f64::from(seen),
        f64::from(hit_auto) / f64::from(seen),
    );
    eprintln!(
        "own goal cut by the border, within 25 %: static {rs:.3}, auto (local light) {ra:.3} of {seen} frames"
    );
    assert!(
        seen >= 200,
        "the own goal cut by the border in only {seen} frames"
    );
    assert!(rs >= 0.5, "static filters: {rs:.3} (the test's premise)");
    assert!(
        ra >= rs - 0.02,
        "local-light auto {ra:.3} vs static {rs:.3}"
    );
}
