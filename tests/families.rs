//! Scenario families end to end: `[vary]` draws per seed (a run of one seed repeats bit
//! for bit, other seeds walk other tours) and records its draws in `summary.json`.

use fieldsim::run::{RunRequest, run};
use fieldsim::scenario::{Scenario, load_str};
use std::collections::BTreeMap;
use std::path::Path;

const VARIED: &str = r#"duration_s = 4.0
render = false
[start]
x_m = -1.0
y_m = 0.0
[tour]
waypoints = [ { x_m = 1.0, y_m = 0.5 }, { x_m = 1.0, y_m = -0.5 } ]
[[events]]
at_s = 2.0
kind = "kidnap"
to = { x_m = 0.5, y_m = -1.0, theta_deg = 90.0 }
[vary]
start_radius_m = 0.3
start_theta_deg = [-180, 180]
waypoint_jitter_m = 0.2
event_jitter_s = 0.5
kidnap_radius_m = 0.3
kidnap_theta_deg = [-90, 90]
"#;

fn scenario(text: &str) -> Scenario {
    load_str(text, Path::new("scenarios/varied.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn one(s: &Scenario, seed: u64) -> fieldsim::run::RunOutput {
    let localizers = vec!["ekf".to_string()];
    let overrides = BTreeMap::new();
    let mut out = run(&RunRequest {
        scenario: s,
        detector: "oracle",
        localizers: &localizers,
        seed,
        overrides: &overrides,
    });
    out.remove(0).1.unwrap_or_else(|e| panic!("{e}"))
}

/// The ground-truth pose of frame 0: `frame,t_s,gt_x_m,gt_y_m,gt_theta_deg,...`.
fn first_truth(csv: &str) -> Vec<String> {
    csv.lines()
        .nth(1)
        .unwrap()
        .split(',')
        .skip(2)
        .take(3)
        .map(String::from)
        .collect()
}

#[test]
fn a_varied_scenario_repeats_bit_for_bit_per_seed_and_differs_between_seeds() {
    let s = scenario(VARIED);
    let a = one(&s, 3);
    let b = one(&s, 3);
    assert_eq!(a.frames_csv, b.frames_csv);
    assert_eq!(a.summary.digest, b.summary.digest);
    let c = one(&s, 4);
    assert_ne!(first_truth(&a.frames_csv), first_truth(&c.frames_csv));
    // the draws are in summary.json, and they are what the run did
    let d = a
        .summary
        .vary
        .as_ref()
        .expect("summary.json records the draws");
    let truth: Vec<f64> = first_truth(&a.frames_csv)
        .iter()
        .map(|v| v.parse().unwrap())
        .collect();
    // the robot stands still on frame 0 apart from its first acceleration
    assert!((truth[0] - d.start.x_m).abs() < 0.01, "{truth:?} vs {d:?}");
    assert!((truth[1] - d.start.y_m).abs() < 0.01);
    let json = serde_json::to_value(&a.summary).unwrap();
    assert!(json["vary"]["start"]["theta_deg"].is_number(), "{json}");
    assert_eq!(json["vary"]["kidnap_targets"].as_array().unwrap().len(), 1);
    // the kidnap fires on the drawn frame, and the robot lands on the drawn target
    let k = &d.events[0];
    assert_eq!(k.kind, "kidnap");
    let row: Vec<&str> = a
        .frames_csv
        .lines()
        .nth(1 + k.frame as usize)
        .unwrap()
        .split(',')
        .collect();
    assert_eq!(row[12], "kidnap", "{row:?}");
    let x: f64 = row[2].parse().unwrap();
    let y: f64 = row[3].parse().unwrap();
    let t = d.kidnap_targets[0];
    assert!(
        libm::hypot(x - t.x_m, y - t.y_m) < 0.02,
        "({x}, {y}) vs {t:?}"
    );
}

#[test]
fn a_scenario_without_vary_records_no_draws() {
    let s = scenario(VARIED.split("[vary]").next().unwrap());
    let a = one(&s, 3);
    assert!(a.summary.vary.is_none());
    let json = serde_json::to_value(&a.summary).unwrap();
    assert!(json.get("vary").is_none(), "no `vary` key: {json}");
}

/// A tour with one kidnap (`target` is the event's target line) at 2 s, in `control`.
fn kidnap_scenario(control: &str, target: &str) -> Scenario {
    scenario(&format!(
        r#"duration_s = 4.0
render = false
control = "{control}"
[start]
x_m = -1.0
y_m = 0.3
theta_deg = 20.0
[tour]
waypoints = [ {{ x_m = 1.0, y_m = 0.5 }}, {{ x_m = 1.0, y_m = -0.5 }} ]
[[events]]
at_s = 2.0
kind = "kidnap"
{target}
"#
    ))
}

/// The true poses of the frame before the kidnap and of the kidnap's frame (x, y in m,
/// heading in degrees), checking the event column.
fn around_kidnap(csv: &str) -> ([f64; 3], [f64; 3]) {
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let k = rows
        .iter()
        .position(|r| r[12] == "kidnap")
        .expect("a kidnap row");
    let pose = |r: &Vec<&str>| [2, 3, 4].map(|i| r[i].parse::<f64>().unwrap());
    (pose(&rows[k - 1]), pose(&rows[k]))
}

/// `a` and `b` within one frame of walking (the kidnap fires at the frame's start; the
/// robot then walks on for one frame): 2 cm, 6°.
fn lands_at(a: [f64; 3], b: [f64; 3]) {
    let d = libm::hypot(a[0] - b[0], a[1] - b[1]);
    let t = (a[2] - b[2] + 540.0).rem_euclid(360.0) - 180.0;
    assert!(d < 0.02 && t.abs() < 6.0, "{a:?} vs {b:?}");
}

#[test]
fn mirror_and_relative_kidnaps_land_where_specified_in_scripted_and_closed_loop_tours() {
    for control in ["scripted", "closed-loop"] {
        let (before, at) =
            around_kidnap(&one(&kidnap_scenario(control, r#"to = "mirror""#), 3).frames_csv);
        lands_at(at, [-before[0], -before[1], before[2] + 180.0]);

        let s = kidnap_scenario(control, "by = { x_m = 0.5, y_m = -0.25, theta_deg = 90 }");
        let (before, at) = around_kidnap(&one(&s, 3).frames_csv);
        let t = before[2].to_radians();
        let expect = [
            before[0] + 0.5 * libm::cos(t) + 0.25 * libm::sin(t),
            before[1] + 0.5 * libm::sin(t) - 0.25 * libm::cos(t),
            before[2] + 90.0,
        ];
        lands_at(at, expect);
    }
}

#[test]
fn random_kidnaps_land_on_the_carpet_differ_between_seeds_and_repeat_per_seed() {
    for control in ["scripted", "closed-loop"] {
        let s = kidnap_scenario(control, r#"to = "random""#);
        let a = one(&s, 3);
        let (_, at3) = around_kidnap(&a.frames_csv);
        let (_, at4) = around_kidnap(&one(&s, 4).frames_csv);
        assert_eq!(a.frames_csv, one(&s, 3).frames_csv);
        assert!(
            libm::hypot(at3[0] - at4[0], at3[1] - at4[1]) > 0.05,
            "{at3:?} {at4:?}"
        );
        // the AIBO's footprint inside the 6 × 4 m carpet
        for p in [at3, at4] {
            assert!(
                p[0].abs() < 3.0 - 0.09 + 0.02 && p[1].abs() < 2.0 - 0.09 + 0.02,
                "{p:?}"
            );
        }
    }
}

#[test]
fn vary_jitters_a_relative_kidnap_and_records_the_offset() {
    let s = scenario(
        r#"duration_s = 4.0
render = false
[start]
x_m = -1.0
y_m = 0.3
[tour]
waypoints = [ { x_m = 1.0, y_m = 0.5 } ]
[[events]]
at_s = 2.0
kind = "kidnap"
by = { x_m = 0.5 }
[vary]
kidnap_radius_m = 0.2
kidnap_theta_deg = [-30, 30]
"#,
    );
    let a = one(&s, 5);
    let d = a.summary.vary.as_ref().unwrap();
    assert!(d.kidnap_targets.is_empty());
    let o = d.kidnap_offsets[0];
    assert!(libm::hypot(o.x_m - 0.5, o.y_m) <= 0.2 + 1e-9, "{o:?}");
    assert!(
        o.theta_deg.abs() <= 30.0 + 1e-9 && o.theta_deg != 0.0,
        "{o:?}"
    );
    let (before, at) = around_kidnap(&a.frames_csv);
    let t = before[2].to_radians();
    lands_at(
        at,
        [
            before[0] + o.x_m * libm::cos(t) - o.y_m * libm::sin(t),
            before[1] + o.x_m * libm::sin(t) + o.y_m * libm::cos(t),
            before[2] + o.theta_deg,
        ],
    );
    let json = serde_json::to_value(&a.summary).unwrap();
    assert_eq!(json["vary"]["kidnap_offsets"].as_array().unwrap().len(), 1);
}

/// The estimate of frame 0: `est_x_m,est_y_m,est_theta_deg`.
fn first_estimate(csv: &str) -> [f64; 3] {
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    [5, 6, 7].map(|i| row[i].parse::<f64>().unwrap())
}

fn one_with(s: &Scenario, localizer: &str, seed: u64) -> fieldsim::run::RunOutput {
    let localizers = vec![localizer.to_string()];
    let overrides = BTreeMap::new();
    let mut out = run(&RunRequest {
        scenario: s,
        detector: "oracle",
        localizers: &localizers,
        seed,
        overrides: &overrides,
    });
    out.remove(0).1.unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_localizers_are_told_the_announced_start_not_the_truth() {
    let base =
        "duration_s = 1.0\nrender = false\n[tour]\nwaypoints = [ { x_m = 1.0, y_m = 0.5 } ]\n";
    let with = |start: &str| scenario(&format!("{base}[start]\n{start}\n"));
    // default: the truth; dead reckoning starts there
    let s = with("x_m = -1.0\ny_m = 0.3\ntheta_deg = 20");
    assert_eq!(s.announced_start(), Some(s.world.start));
    let e = first_estimate(&one_with(&s, "odometry", 1).frames_csv);
    assert!(
        libm::hypot(e[0] + 1.0, e[1] - 0.3) < 0.02 && (e[2] - 20.0).abs() < 1.0,
        "{e:?}"
    );
    // a wrong announcement: dead reckoning starts there, the truth is elsewhere
    let s = with(
        "x_m = -1.0\ny_m = 0.3\ntheta_deg = 20\nannounced = { x_m = 0.5, y_m = -1.0, theta_deg = -60 }",
    );
    let out = one_with(&s, "odometry", 1);
    let e = first_estimate(&out.frames_csv);
    assert!(
        libm::hypot(e[0] - 0.5, e[1] + 1.0) < 0.02 && (e[2] + 60.0).abs() < 1.0,
        "{e:?}"
    );
    let truth: Vec<f64> = first_truth(&out.frames_csv)
        .iter()
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        libm::hypot(truth[0] + 1.0, truth[1] - 0.3) < 0.02,
        "{truth:?}"
    );
    // none: a tracker that needs a prior starts at the centre spot facing +x
    let s = with("x_m = -1.0\ny_m = 0.3\ntheta_deg = 20\nannounced = false");
    assert_eq!(s.announced_start(), None);
    let e = first_estimate(&one_with(&s, "odometry", 1).frames_csv);
    assert!(libm::hypot(e[0], e[1]) < 0.02 && e[2].abs() < 1.0, "{e:?}");
    // under [vary] the default announces the drawn start, a written pose stays written
    let v = "[vary]\nstart_radius_m = 0.3\n";
    let s = scenario(&format!("{base}[start]\nx_m = -1.0\ny_m = 0.3\n{v}"));
    let d = s.for_seed(2, fieldsim::boundary::world_root(2)).unwrap();
    assert_eq!(d.announced_start(), Some(d.world.start));
    assert_ne!(d.world.start, s.world.start);
    let s = scenario(&format!(
        "{base}[start]\nx_m = -1.0\ny_m = 0.3\nannounced = {{ x_m = -1.0, y_m = 0.3 }}\n{v}"
    ));
    let d = s.for_seed(2, fieldsim::boundary::world_root(2)).unwrap();
    assert_eq!(d.announced_start(), Some(s.world.start));
}

#[test]
fn a_penalized_robot_gets_no_percepts_and_no_odometry_then_returns_on_the_touchline() {
    let s = scenario(
        r#"duration_s = 6.0
render = false
[start]
x_m = 0.5
y_m = -0.6
[tour]
waypoints = [ { x_m = 1.5, y_m = -0.5 }, { x_m = -1.0, y_m = 0.5 } ]
[[events]]
at_s = 1.0
kind = "penalty"
duration_s = 2.0
"#,
    );
    let out = one_with(&s, "odometry", 2);
    let rows: Vec<Vec<&str>> = out
        .frames_csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows[30][12], "penalty");
    let back = rows.iter().position(|r| r[12] == "penalty-return").unwrap();
    assert_eq!(back, 89, "2 s after frame 30's start: frame 89's capture");
    let est = |r: &Vec<&str>| [5, 6, 7].map(|i| r[i].parse::<f64>().unwrap());
    for r in &rows[30..back] {
        assert_eq!(r[11], "0", "no percepts off the field: {r:?}");
        // dead reckoning does not move: no odometry
        assert_eq!(est(r), est(&rows[30]), "{r:?}");
    }
    assert!(
        rows[29][11] != "0" || rows[back + 5][11] != "0",
        "the oracle sees on the field"
    );
    // the right touchline (it was removed at y < 0), halfway to the own goal line, facing +y
    let gt: Vec<f64> = [2, 3, 4].map(|i| rows[back][i].parse().unwrap()).to_vec();
    assert!(
        (gt[0] + 1.35).abs() < 1e-4 && (gt[1] + 1.7875).abs() < 1e-4,
        "{gt:?}"
    );
    assert!((gt[2] - 90.0).abs() < 1e-3, "{gt:?}");
}
