//! Every documented value of a scenario key runs (issue 12.4: `bias_theta_deg_per_s` was
//! documented as ±90 but the world refused 57.3 °/s and up at run time, exit 1 without a
//! line). For each table of `docs/scenarios.md` whose rows give a numeric range in the
//! "allowed" column (`a <= x <= b`, `a < x <= b`) — `[controller]`, `[odometry]`,
//! `[lighting]`, `[sensor]`, `[ball]`, `[oracle]` — and for the documented ranges of
//! `[start]` and of every event kind, a scenario with that one key at its smallest and at
//! its largest allowed value loads and runs for half a second (oracle detector, dead
//! reckoning) without a failure. The ranges are read from the docs, so a documented
//! range the loader or the world does not honour fails here.

use fieldsim::run::{RunRequest, run};
use fieldsim::scenario::load_str;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const BASE: &str = "description = \"extreme\"\nfield = \"four-legged-2007\"\nduration_s = 0.5\n\
                    [start]\nx_m = -1.0\ny_m = 0.0\n\
                    [tour]\nwaypoints = [ { x_m = 1.0, y_m = 0.0 } ]\n";

/// Loads `text` and runs it briefly; the error names what failed.
fn runs(text: &str) -> Result<(), String> {
    let sc = load_str(text, Path::new("extreme.toml")).map_err(|e| format!("load: {e}"))?;
    let localizers = vec!["odometry".to_string()];
    let overrides = BTreeMap::new();
    let req = RunRequest {
        scenario: &sc,
        detector: "oracle",
        localizers: &localizers,
        seed: 1,
        overrides: &overrides,
    };
    for (name, r) in run(&req) {
        let out = r.map_err(|e| format!("run {name}: {e}"))?;
        if !out.summary.stats.pos_mae_m.is_finite() {
            return Err(format!("run {name}: position error is not finite"));
        }
    }
    Ok(())
}

/// The smallest value a range allows: `a` for `a <= x`, just above it for `a < x`.
fn lowest(a: f64, strict: bool) -> f64 {
    if strict {
        if a == 0.0 { 1e-6 } else { a + a.abs() * 1e-9 }
    } else {
        a
    }
}

/// `(key, lo, strict, hi)` from an "allowed" cell of the form `A <= x <= B` / `A < x <= B`
/// (`−` read as `-`), or `None`.
fn range(cell: &str) -> Option<(f64, bool, f64)> {
    let c = cell.replace('−', "-");
    let (lo, rest, strict) = if let Some((lo, rest)) = c.split_once(" <= x <= ") {
        (lo, rest, false)
    } else if let Some((lo, rest)) = c.split_once(" < x <= ") {
        (lo, rest, true)
    } else {
        return None;
    };
    let hi = rest.split_whitespace().next()?;
    Some((lo.trim().parse().ok()?, strict, hi.parse().ok()?))
}

/// The rows `(key, lo, strict, hi)` of the first table under the heading that starts
/// with `heading`, whose "allowed" column is a numeric range.
fn documented(doc: &str, heading: &str) -> Vec<(String, f64, bool, f64)> {
    let start = doc
        .find(heading)
        .unwrap_or_else(|| panic!("docs/scenarios.md has no heading {heading}"));
    let mut lines = doc[start..].lines().skip(1);
    let header = lines
        .by_ref()
        .find(|l| l.starts_with("| key |"))
        .expect("a table under the heading");
    let cols: Vec<&str> = header.split('|').map(str::trim).collect();
    let allowed = cols
        .iter()
        .position(|c| *c == "allowed")
        .expect("an allowed column");
    let mut out = Vec::new();
    for l in lines.skip(1).take_while(|l| l.starts_with('|')) {
        let cells: Vec<&str> = l.split('|').map(str::trim).collect();
        let key = cells[1].trim_matches('`');
        if let Some((lo, strict, hi)) = cells.get(allowed).and_then(|c| range(c)) {
            for k in key.split("`, `") {
                out.push((k.to_string(), lo, strict, hi));
            }
        }
    }
    out
}

fn docs() -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/scenarios.md");
    std::fs::read_to_string(path).unwrap()
}

#[test]
fn every_documented_table_range_runs_at_both_ends() {
    let doc = docs();
    let mut failures = Vec::new();
    let mut tried = 0;
    for (heading, table) in [
        ("## `[controller]`", "controller"),
        ("## `[odometry]`", "odometry"),
        ("## `[lighting]`", "lighting"),
        ("## `[sensor]`", "sensor"),
        ("## `[ball]`", "ball"),
        ("## `[oracle]`", "oracle"),
        ("## `[vary]`", "vary"),
    ] {
        let rows = documented(&doc, heading);
        assert!(!rows.is_empty(), "{heading}: no numeric ranges found");
        for (key, lo, strict, hi) in rows {
            for v in [lowest(lo, strict), hi] {
                let extra = if table == "ball" {
                    "x_m = 0.5\ny_m = 0.5\n"
                } else {
                    ""
                };
                let text = format!("{BASE}[{table}]\n{extra}{key} = {v:?}\n");
                tried += 1;
                if let Err(e) = runs(&text) {
                    failures.push(format!("[{table}] {key} = {v}: {e}"));
                }
            }
        }
    }
    assert!(tried >= 40, "only {tried} documented extremes found");
    assert!(
        failures.is_empty(),
        "documented values that fail:\n{}",
        failures.join("\n")
    );
}

#[test]
fn the_documented_start_and_event_ranges_run_at_both_ends() {
    // [start]: the footprint inside the carpet (±3 × ±2 m on four-legged-2007; the AIBO's
    // box reaches 0.15 m along its axis, 0.09 m across) at any heading; events: the
    // ranges of the events table of docs/scenarios.md
    let start = |x: f64, y: f64, t: f64| {
        BASE.replace(
            "[start]\nx_m = -1.0\ny_m = 0.0\n",
            &format!("[start]\nx_m = {x:?}\ny_m = {y:?}\ntheta_deg = {t:?}\n"),
        )
    };
    let mut cases: Vec<(String, String)> = vec![
        (
            "start at the carpet's corner".into(),
            start(-2.85, -1.91, 0.0),
        ),
        (
            "start at the carpet's other corner".into(),
            start(2.91, 1.85, 90.0),
        ),
        ("start heading -1e9 deg".into(), start(-1.0, 0.0, -1e9)),
        ("start heading 1e9 deg".into(), start(-1.0, 0.0, 1e9)),
    ];
    let event = |body: &str| format!("{BASE}[[events]]\n{body}\n");
    for (what, body) in [
        (
            "kidnap to a corner",
            "at_s = 0.0\nkind = \"kidnap\"\nto = { x_m = 2.85, y_m = -1.91, theta_deg = 180.0 }",
        ),
        (
            "lighting ramp 0 s",
            "at_s = 0.1\nkind = \"lighting\"\nilluminance = 20.0\nramp_s = 0.0",
        ),
        (
            "lighting ramp 3600 s",
            "at_s = 0.1\nkind = \"lighting\"\nilluminance = 0.000001\nramp_s = 3600.0",
        ),
        (
            "push -20 N s",
            "at_s = 0.1\nkind = \"push\"\nimpulse_x_ns = -20.0\nimpulse_y_ns = -20.0",
        ),
        (
            "push 20 N s",
            "at_s = 0.1\nkind = \"push\"\nimpulse_x_ns = 20.0\nimpulse_y_ns = 20.0",
        ),
        (
            "fall 3600 s",
            "at_s = 0.1\nkind = \"fall\"\nduration_s = 3600.0\nheading_after_deg = -1e9",
        ),
        (
            "fall 1 µs",
            "at_s = 0.1\nkind = \"fall\"\nduration_s = 0.000001",
        ),
        (
            "blur 0 px",
            "at_s = 0.1\nkind = \"blur\"\npx = 0.0\nduration_s = 3600.0",
        ),
        (
            "blur 100 px",
            "at_s = 0.1\nkind = \"blur\"\npx = 100.0\nduration_s = 0.000001",
        ),
        (
            "occluder far",
            "at_s = 0.1\nkind = \"occluder\"\nfrom_m = [-100.0, -100.0]\nto_m = [100.0, 100.0]\nbottom_m = 0.0\ntop_m = 10.0\nduration_s = 3600.0",
        ),
        (
            "occluder thin",
            "at_s = 0.1\nkind = \"occluder\"\nfrom_m = [0.5, 0.0]\nto_m = [0.5, 0.1]\nbottom_m = 9.99\ntop_m = 10.0\nduration_s = 0.000001",
        ),
        (
            "occluder moving at the fastest velocity",
            "at_s = 0.1\nkind = \"occluder\"\nfrom_m = [0.5, 0.0]\nto_m = [0.5, 0.1]\ntop_m = 10.0\nduration_s = 3600.0\nvelocity_mps = [-10.0, 10.0]",
        ),
        (
            "occluder on a far path at the slowest and fastest speeds",
            "at_s = 0.1\nkind = \"occluder\"\nfrom_m = [0.5, 0.0]\nto_m = [0.5, 0.1]\ntop_m = 1.0\nduration_s = 3600.0\npath_m = [[-100.0, 100.0], [100.0, -100.0]]\nspeed_mps = 10.0\n\n[[events]]\nat_s = 0.2\nkind = \"occluder\"\nfrom_m = [0.5, 0.0]\nto_m = [0.5, 0.1]\ntop_m = 1.0\nduration_s = 1.0\npath_m = [[0.5, 0.5]]\nspeed_mps = 0.000001",
        ),
        (
            "kick at the largest velocities and impulses",
            "at_s = 0.1\nkind = \"kick\"\nvelocity_mps = [10.0, -10.0]\n\n[[events]]\nat_s = 0.2\nkind = \"kick\"\nimpulse_x_ns = -0.5\nimpulse_y_ns = 0.5\n\n[[events]]\nat_s = 0.3\nkind = \"kick\"\nvelocity_mps = [0.0, 0.0]\n\n[ball]\nx_m = 0.0\ny_m = 0.0",
        ),
        (
            "other robot with the longest start delay, not looping, a waypoint heading",
            "at_s = 0.1\nkind = \"blur\"\npx = 1.0\nduration_s = 0.1\n\n[[others]]\nstart = { x_m = 1.0, y_m = 1.0 }\ntour = [ { x_m = 1.2, y_m = 1.0, theta_deg = -1e9 } ]\nlooping = false\nstart_delay_s = 86400.0\n\n[[others]]\nstart = { x_m = 1.0, y_m = -1.0 }\ntour = [ { x_m = 1.02, y_m = -1.0, theta_deg = 1e9 } ]\nlooping = false\nstart_delay_s = 0.0",
        ),
        (
            "exposure 0.1 ms",
            "at_s = 0.1\nkind = \"exposure\"\nexposure_ms = 0.1",
        ),
        (
            "exposure 100 ms",
            "at_s = 0.4\nkind = \"exposure\"\nexposure_ms = 100.0",
        ),
        (
            "kidnap to the mirror pose",
            "at_s = 0.1\nkind = \"kidnap\"\nto = \"mirror\"",
        ),
        (
            "kidnap to a random pose",
            "at_s = 0.1\nkind = \"kidnap\"\nto = \"random\"",
        ),
        (
            "kidnap by the carpet's length, backwards, turned -180 deg",
            "at_s = 0.1\nkind = \"kidnap\"\nby = { x_m = -6.0, y_m = -6.0, theta_deg = -180.0 }",
        ),
        (
            "kidnap by the carpet's length, forwards, turned 180 deg",
            "at_s = 0.1\nkind = \"kidnap\"\nby = { x_m = 6.0, y_m = 6.0, theta_deg = 180.0 }",
        ),
        (
            "penalty 1 µs at the own goal line, left",
            "at_s = 0.1\nkind = \"penalty\"\nduration_s = 0.000001\nx_m = -2.7\nside = \"left\"",
        ),
        (
            "penalty 3600 s at the opponent goal line, right",
            "at_s = 0.1\nkind = \"penalty\"\nduration_s = 3600.0\nx_m = 2.7\nside = \"right\"",
        ),
        (
            "drop_frames of one frame (just over half a frame period)",
            "at_s = 0.1\nkind = \"drop_frames\"\nduration_s = 0.017",
        ),
        (
            "drop_frames for 3600 s",
            "at_s = 0.0\nkind = \"drop_frames\"\nduration_s = 3600.0",
        ),
        (
            "odometry change to every lowest value",
            "at_s = 0.1\nkind = \"odometry\"\npreset = \"none\"\nbias_x = -0.5\nbias_y = -0.5\nbias_theta_deg_per_s = -90.0",
        ),
        (
            "odometry change to every highest value",
            "at_s = 0.1\nkind = \"odometry\"\nsigma_x_per_m = 10.0\nsigma_y_per_m = 10.0\nsigma_theta_per_deg = 10.0\nsigma_theta_deg_per_m = 600.0\nsigma_x_floor_m = 1.0\nsigma_y_floor_m = 1.0\nsigma_theta_floor_deg = 90.0\nbias_x = 0.5\nbias_y = 0.5\nbias_theta_deg_per_s = 90.0",
        ),
    ] {
        cases.push((what.to_string(), event(body)));
    }
    let failures: Vec<String> = cases
        .iter()
        .filter_map(|(what, text)| runs(text).err().map(|e| format!("{what}: {e}")))
        .collect();
    assert!(
        failures.is_empty(),
        "documented values that fail:\n{}",
        failures.join("\n")
    );
}

#[test]
fn the_range_reader_reads_the_docs_forms() {
    assert_eq!(range("0 <= x <= 10"), Some((0.0, false, 10.0)));
    assert_eq!(
        range("0 < x <= 2 (capped by the preset)"),
        Some((0.0, true, 2.0))
    );
    assert_eq!(range("−0.9 <= x <= 0.9"), Some((-0.9, false, 0.9)));
    assert_eq!(range("any finite (wrapped)"), None);
    // a range the loader refuses is caught: illuminance 0 is outside 0 < x
    assert!(runs(&format!("{BASE}[lighting]\nilluminance = 0.0\n")).is_err());
}
