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
