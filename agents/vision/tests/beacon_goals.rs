//! False goals at beacons (issue 13 item 3): a beacon's yellow or sky-blue band whose
//! other band does not pair with it in a scan column (blurred narrower than the scan
//! step by a turning head, or not classified in this light) must not be reported as a
//! goal; a 0.1 m band 2.8 m away looks like a 0.3 m goal 8.4 m away to the AIBO's
//! camera at 0.28 m. On frames from the real renderer (four-legged field, AIBO camera,
//! the front end run for a few frames so that automatic calibration settles), from
//! poses where a beacon is in view and no goal is, over seeds, lights and head motion:
//! no goal. And a goal seen together with a beacon that has a band of its colour is
//! still reported, at its distance.

use field::{ObjectKind, ParamValue, Params, Percepts, Pose2};
use glam::DVec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use render::{FrameEffects, Lighting};
use vision::Frontend;

mod common;

use common::AiboRig as Rig;

impl Rig {
    /// Runs `frames` frames from `pose` (the camera honouring exposure requests, as the
    /// world does) and returns the last frame's percepts.
    fn run(&mut self, calibration: &str, light: Light, pose: Pose2, seed: u64) -> Percepts {
        let lighting = Lighting {
            illuminance: light.illuminance,
            colour_temperature_k: light.kelvin,
            ..Lighting::default()
        };
        let effects = FrameEffects {
            head_yaw_rate_rps: light.head_yaw_rate_rps,
            ..FrameEffects::default()
        };
        let mut p = Params::new();
        p.set("calibration", ParamValue::Str(calibration.into()));
        let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(seed, "beacon-goals-test"));
        let mut fe = Frontend::new(&p).unwrap();
        self.settle(lighting, &effects, pose, &mut rng, &mut fe, 6)
    }

    /// Bearing of a field point from the camera at `pose`, and whether it is in view with
    /// `margin` radians to spare (positive: well inside; negative: well outside).
    fn in_view(&self, pose: Pose2, at: DVec2, margin: f64) -> bool {
        let d = at - DVec2::new(pose.x, pose.y);
        let b = field::angle_diff(libm::atan2(d.y, d.x), pose.theta);
        b.abs() < self.half_fov - margin
    }

    fn landmark(&self, name: &str) -> DVec2 {
        self.field
            .landmarks()
            .iter()
            .find(|l| l.name == name)
            .unwrap_or_else(|| panic!("no landmark {name}"))
            .position
    }

    /// A goal's outer corners (mouth and back, 0.1 m beyond the posts) as field points.
    fn goal_ends(&self, name: &str) -> [DVec2; 4] {
        let c = self.landmark(name);
        let half = self.field.goal.post_centre_y_m + 0.1;
        let back = c.x.signum() * self.field.goal.depth_m;
        [
            c + DVec2::new(0.0, half),
            c - DVec2::new(0.0, half),
            c + DVec2::new(back, half),
            c + DVec2::new(back, -half),
        ]
    }
}

#[derive(Debug, Clone, Copy)]
struct Light {
    illuminance: f64,
    kelvin: f64,
    head_yaw_rate_rps: f64,
}

/// Nominal, the lighting-down scenario's dim warm end, the lighting-up scenario's bright
/// end; each still and with a turning head (whose blur narrows the bands).
fn lights() -> Vec<Light> {
    let mut v = Vec::new();
    for (illuminance, kelvin) in [(1.0, 6500.0), (0.3, 3500.0), (0.4, 3200.0), (1.5, 5000.0)] {
        for head_yaw_rate_rps in [0.0, 2.0, 4.0] {
            v.push(Light {
                illuminance,
                kelvin,
                head_yaw_rate_rps,
            });
        }
    }
    v
}

/// Poses 1.5–3 m from a beacon, looking at it (and, in the second heading, with it off
/// centre), with neither goal in view (checked).
fn beacon_poses(rig: &Rig) -> Vec<Pose2> {
    let mut v = Vec::new();
    for (name, x, y, t) in [
        ("beacon-left", -1.3, 1.2, 0.524),
        ("beacon-left", -0.75, 0.65, 1.047),
        ("beacon-left", 0.0, 0.45, 1.571),
        ("beacon-left", 0.96, 0.8, 2.269),
        ("beacon-left", -1.29, 0.42, 0.873),
        ("beacon-left", 0.68, 0.07, 1.92),
        ("beacon-left", -0.86, -0.4, 1.222),
        ("beacon-left", 0.0, -1.05, 1.571),
        ("beacon-right", 1.3, -1.2, -2.618),
        ("beacon-right", 0.0, -0.45, -1.571),
        ("beacon-right", -0.68, -0.07, -1.222),
        ("beacon-right", 1.25, 0.22, -2.094),
        ("beacon-right", -1.93, 0.35, -0.873),
        ("beacon-right", 0.52, 1.0, -1.745),
    ] {
        let b = rig.landmark(name);
        for off in [0.0, 0.3] {
            // turned so that the beacon moves towards the nearer goal's side... or away
            let pose = Pose2::new(x, y, t + if x < 0.0 { off } else { -off });
            let goal_in_view = ["goal-own", "goal-opp"]
                .iter()
                .flat_map(|g| rig.goal_ends(g))
                .any(|e| rig.in_view(pose, e, -0.1));
            if off > 0.0 && goal_in_view {
                continue;
            }
            assert!(!goal_in_view, "{name}: a goal is in view from {pose:?}");
            assert!(
                rig.in_view(pose, b, 0.05),
                "{name} not in view from {pose:?}"
            );
            v.push(pose);
        }
    }
    assert!(v.len() >= 20, "{} poses", v.len());
    v
}

#[test]
fn a_beacon_alone_gives_no_goal() {
    let mut rig = Rig::new();
    let poses = beacon_poses(&rig);
    let (mut goals, mut beacons, mut cases) = (0, 0, 0);
    let mut first = None;
    for calibration in ["static", "auto"] {
        for light in lights() {
            for seed in 1..=3 {
                for &pose in &poses {
                    let out = rig.run(calibration, light, pose, seed);
                    let g = out
                        .items
                        .iter()
                        .filter(|p| p.kind == ObjectKind::Goal)
                        .count();
                    if g > 0 && first.is_none() {
                        first = Some((calibration, light, seed, pose, out.items.clone()));
                    }
                    goals += g;
                    beacons += out.items.iter().any(|p| p.kind == ObjectKind::Beacon) as usize;
                    cases += 1;
                }
            }
        }
    }
    eprintln!("{cases} frames with a beacon in view: {beacons} report it, {goals} goals");
    // the frames do show beacons (not a vacuous test): in every light but the dim ones
    // with static filters
    assert!(
        beacons * 2 >= cases,
        "beacons found in {beacons} of {cases}"
    );
    assert_eq!(
        goals, 0,
        "goals where only a beacon is in view; first: {first:?}"
    );
}

#[test]
fn a_goal_seen_beside_a_beacon_of_its_colour_is_still_reported() {
    let mut rig = Rig::new();
    // both beacons have a yellow and a sky-blue band (in opposite order); from near
    // one end of a side line, the near beacon and the far goal are both in view
    let mut cases = Vec::new();
    for (goal, beacon, x, y, t) in [
        ("goal-own", "beacon-left", 2.0, 1.5, -2.986),
        ("goal-own", "beacon-left", 2.5, 0.5, 3.019),
        ("goal-own", "beacon-left", 2.5, 1.0, -3.135),
        ("goal-own", "beacon-left", 1.75, 1.75, -2.896),
        ("goal-own", "beacon-right", 2.0, -1.5, 2.986),
        ("goal-own", "beacon-right", 2.5, -0.5, -3.019),
        ("goal-opp", "beacon-left", -2.25, 1.0, -0.007),
        ("goal-opp", "beacon-left", -2.5, 0.0, 0.248),
        ("goal-opp", "beacon-right", -2.0, -1.25, 0.082),
        ("goal-opp", "beacon-right", -2.5, -1.0, 0.007),
    ] {
        let pose = Pose2::new(x, y, t);
        let both = rig
            .goal_ends(goal)
            .iter()
            .all(|&e| rig.in_view(pose, e, 0.0))
            && rig.in_view(pose, rig.landmark(beacon), 0.05);
        assert!(both, "{goal} and {beacon} not both in view from {pose:?}");
        cases.push((goal, beacon, pose));
    }
    assert!(cases.len() >= 8, "only {} poses see both", cases.len());
    let (mut reported, mut ranged, mut other, mut beacons, mut total) = (0, 0, 0, 0, 0);
    for calibration in ["static", "auto"] {
        // static filters only in the light they were made for
        for light in lights()
            .into_iter()
            .filter(|l| l.illuminance == 1.0 || calibration == "auto")
        {
            for seed in 1..=2 {
                for &(goal, beacon, pose) in &cases {
                    let out = rig.run(calibration, light, pose, seed);
                    let lms = &rig.field.landmarks();
                    let true_d =
                        |name: &str| (rig.landmark(name) - DVec2::new(pose.x, pose.y)).length();
                    let of = |kind: ObjectKind, name: &'static str| {
                        out.items.iter().filter(move |p| {
                            p.kind == kind
                                && p.landmark.is_some_and(|id| lms[id.0 as usize].name == name)
                        })
                    };
                    let d = true_d(goal);
                    reported += of(ObjectKind::Goal, goal).next().is_some() as u32;
                    ranged +=
                        of(ObjectKind::Goal, goal).any(|p| (p.range_m - d).abs() < 0.25 * d) as u32;
                    let other_goal = if goal == "goal-own" {
                        "goal-opp"
                    } else {
                        "goal-own"
                    };
                    other += of(ObjectKind::Goal, other_goal).count() as u32;
                    let db = true_d(beacon);
                    beacons += of(ObjectKind::Beacon, beacon)
                        .any(|p| (p.range_m - db).abs() < 0.15 * db)
                        as u32;
                    total += 1;
                }
            }
        }
    }
    eprintln!(
        "{total} frames with a goal (4.8-5.3 m) and a beacon (1.5-3.4 m) in view: the goal \
         reported in {reported}, within 25 % in {ranged}; the other goal (not in view) in \
         {other}; the beacon within 15 % in {beacons}"
    );
    let share = |n: u32| f64::from(n) / f64::from(total);
    assert!(
        share(reported) >= 0.97,
        "goal reported in {reported} of {total}"
    );
    assert!(
        share(ranged) >= 0.85,
        "goal within 25 % in {ranged} of {total}"
    );
    assert_eq!(other, 0, "the goal not in view reported {other} times");
    // the beacon is found too (not every light and blur lets static filters see it)
    assert!(
        share(beacons) >= 0.6,
        "beacon within 15 % in {beacons} of {total}"
    );
}
