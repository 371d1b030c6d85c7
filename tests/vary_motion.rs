//! `[vary]` for moving occluders and kicks (issue 11 item 3): `occluder_radius_m`,
//! `occluder_velocity_mps` and `kick_velocity_mps` jitter each occluder's place, path,
//! velocity or path speed and each kick's velocity or impulse per seed, from streams of
//! their own, recorded in `summary.json`; unset, nothing changes.

use fieldsim::run::{RunRequest, run};
use fieldsim::scenario::{Scenario, load_str};
use glam::DVec2;
use sim::{Event, Kick, OccluderMotion};
use std::collections::BTreeMap;
use std::path::Path;

const BASE: &str = r#"field = "four-legged-2007"
duration_s = 6.0
render = false
[start]
x_m = -1.5
y_m = 0.0
[tour]
waypoints = [ { x_m = 1.0, y_m = 0.5 } ]
[ball]
x_m = 0.0
y_m = 0.0
[[events]]
at_s = 1.0
kind = "occluder"
from_m = [0.4, 0.2]
to_m = [0.4, 0.5]
top_m = 0.8
duration_s = 3.0
velocity_mps = [0.2, -0.1]
[[events]]
at_s = 1.5
kind = "occluder"
from_m = [0.0, -1.6]
to_m = [0.3, -1.6]
top_m = 1.2
duration_s = 4.0
path_m = [[0.15, 0.0], [1.0, 1.5]]
speed_mps = 0.5
[[events]]
at_s = 2.0
kind = "kick"
velocity_mps = [1.5, -0.5]
[[events]]
at_s = 3.0
kind = "kick"
impulse_x_ns = 0.05
"#;

fn scenario(vary: &str) -> Scenario {
    load_str(
        &format!("{BASE}[vary]\n{vary}"),
        Path::new("vary-motion.toml"),
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

/// (occluder places, velocity, path and speed, kick vectors) of a seed's scenario.
type Motion = (
    Vec<[[f64; 2]; 2]>,
    Vec<DVec2>,
    Vec<Vec<DVec2>>,
    Vec<f64>,
    Vec<DVec2>,
);

fn motion(s: &Scenario) -> Motion {
    let mut m: Motion = Default::default();
    for e in &s.world.events {
        match &e.event {
            Event::Occluder { panel, motion, .. } => {
                m.0.push([panel.from_m, panel.to_m]);
                match motion {
                    OccluderMotion::Velocity(v) => m.1.push(*v),
                    OccluderMotion::Path { points, speed_mps } => {
                        m.2.push(points.clone());
                        m.3.push(*speed_mps);
                    }
                    OccluderMotion::Still => {}
                }
            }
            Event::Kick {
                kick: Kick::Velocity(v) | Kick::Impulse(v),
            } => m.4.push(*v),
            _ => {}
        }
    }
    m
}

fn root(seed: u64) -> u64 {
    fieldsim::boundary::world_root(seed)
}

#[test]
fn the_jitter_keys_vary_occluders_and_kicks_per_seed_within_their_radii() {
    let sc =
        scenario("occluder_radius_m = 0.3\noccluder_velocity_mps = 0.2\nkick_velocity_mps = 0.5\n");
    let written = motion(&scenario("start_radius_m = 0.0\n"));
    let mut seen = Vec::new();
    for seed in 1..=8 {
        let d = sc.for_seed(seed, root(seed)).unwrap();
        let m = motion(&d);
        assert_eq!(
            m,
            motion(&sc.for_seed(seed, root(seed)).unwrap()),
            "same seed"
        );
        // each panel moved as one, within 0.3 m
        for (p, w) in m.0.iter().zip(&written.0) {
            let da = DVec2::from(p[0]) - DVec2::from(w[0]);
            let db = DVec2::from(p[1]) - DVec2::from(w[1]);
            assert!((da - db).length() < 1e-12 && da.length() <= 0.3 + 1e-12);
        }
        assert!((m.1[0] - written.1[0]).length() <= 0.2 + 1e-12);
        for (p, w) in m.2[0].iter().zip(&written.2[0]) {
            assert!((*p - *w).length() <= 0.3 + 1e-12);
        }
        assert!((m.3[0] - written.3[0]).abs() <= 0.2 + 1e-12 && m.3[0] > 0.0);
        assert!((m.4[0] - written.4[0]).length() <= 0.5 + 1e-12);
        // the impulse by up to 0.5 m/s × the ball's 0.05 kg
        assert!((m.4[1] - written.4[1]).length() <= 0.025 + 1e-12);
        // recorded as drawn
        let v = d.drawn.as_ref().unwrap();
        assert_eq!(v.occluders.len(), 2);
        assert_eq!(v.occluders[0].velocity_mps.unwrap().x_m, m.1[0].x);
        assert_eq!(v.occluders[1].speed_mps, Some(m.3[0]));
        assert_eq!(v.kicks[1].kind, "impulse");
        assert_eq!(v.kicks[0].value.y_m, m.4[0].y);
        seen.push(m);
    }
    for i in 0..seen.len() {
        for j in 0..i {
            assert_ne!(seen[i], seen[j], "seeds {} and {} draw alike", i + 1, j + 1);
        }
    }
}

#[test]
fn without_the_keys_occluders_and_kicks_are_the_written_ones() {
    let sc = scenario("start_radius_m = 0.2\nevent_jitter_s = 0.3\n");
    let written = motion(&sc);
    for seed in 1..=4 {
        assert_eq!(motion(&sc.for_seed(seed, root(seed)).unwrap()), written);
    }
}

#[test]
fn a_run_records_the_drawn_occluders_and_kicks_and_repeats_per_seed() {
    let sc =
        scenario("occluder_radius_m = 0.3\noccluder_velocity_mps = 0.2\nkick_velocity_mps = 0.5\n");
    let localizers = vec!["odometry".to_string()];
    let overrides = BTreeMap::new();
    let go = |seed| {
        let req = RunRequest {
            scenario: &sc,
            detector: "oracle",
            localizers: &localizers,
            seed,
            overrides: &overrides,
        };
        run(&req).pop().unwrap().1.unwrap().summary
    };
    let (a, b, c) = (go(1), go(1), go(2));
    assert_eq!(a.digest, b.digest);
    let json = serde_json::to_string(&a).unwrap();
    assert!(
        json.contains("\"occluders\"") && json.contains("\"kicks\""),
        "{json}"
    );
    assert_ne!(a.vary, c.vary);
}
