//! Scenario loading: the conversion (defaults, units, event order) and one test per class
//! of bad input, each pinning that the error names the file, the line, the key, and what
//! would be allowed — the promise `docs/scenarios.md` makes to users.

use super::*;
use field::angle_diff;
use std::f64::consts::PI;

const PATH: &str = "scenarios/test-case.toml";

/// The smallest valid file; tests append to it.
const MINIMAL: &str = "duration_s = 10.0
[start]
x_m = 0.0
y_m = 0.5
[tour]
waypoints = [ { x_m = 1.0, y_m = 0.0 } ]
";

fn ok(text: &str) -> Scenario {
    load_str(text, Path::new(PATH)).unwrap_or_else(|e| panic!("{e}"))
}

fn err(text: &str) -> ScenarioError {
    match load_str(text, Path::new(PATH)) {
        Ok(_) => panic!("loaded but should not have:\n{text}"),
        Err(e) => e,
    }
}

/// Asserts the error's line, key, and that its rendered text has the path and `needles`.
#[track_caller]
fn expect(e: &ScenarioError, line: usize, key: &str, needles: &[&str]) {
    let text = e.to_string();
    assert_eq!(e.line, Some(line), "line of: {text}");
    assert_eq!(e.key.as_deref(), Some(key), "key of: {text}");
    assert!(
        text.starts_with(&format!("{PATH}:{line}: key `{key}`: ")),
        "{text}"
    );
    for n in needles {
        assert!(text.contains(n), "`{n}` missing from: {text}");
    }
}

/// The line (1-based) of the first line of `text` containing `needle`.
fn line_with(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.contains(needle))
        .expect("needle")
        + 1
}

#[test]
fn minimal_file_gets_the_documented_defaults() {
    let s = ok(MINIMAL);
    assert_eq!(s.name, "test-case");
    assert_eq!(s.world.field.name, DEFAULT_FIELD);
    assert_eq!(s.world.robot.name, "aibo-ers7");
    assert_eq!(s.world.camera.name, "aibo-ers7");
    assert_eq!(s.world.frame_rate_hz, s.world.camera.fps);
    assert_eq!(s.world.frames, (10.0 * s.world.camera.fps).round() as u64);
    assert_eq!(
        s.world.substeps,
        WorldConfig::default_substeps(s.world.frame_rate_hz)
    );
    assert_eq!(s.control, ControlMode::Scripted);
    assert!(s.world.render);
    assert!(s.tour.looping);
    assert_eq!(s.controller, ControllerConfig::default());
    assert_eq!(s.world.odometry, OdometryNoise::default());
    assert_eq!(s.oracle, OracleConfig::default());
    assert_eq!(s.world.lighting, Lighting::default());
    assert_eq!(s.world.sensor, SensorControls::default());
    assert_eq!(s.world.sensor_noise, render::SensorNoise::default());
    assert!(s.world.ball.is_none() && s.world.others.is_empty() && s.world.events.is_empty());
    assert!(matches!(s.head, HeadScan::Sweep { .. }));
    assert_eq!(s.file_sha256.len(), 64);
}

#[test]
fn robot_and_camera_follow_the_field_unless_given() {
    let spl = ok(&format!("field = \"spl-2020\"\n{MINIMAL}"));
    assert_eq!(spl.world.robot.name, "nao-v6");
    assert_eq!(spl.world.camera.name, "nao-v6");
    let spl08 = ok(&format!("field = \"spl-2008\"\n{MINIMAL}"));
    assert_eq!(spl08.world.robot.name, "nao-v3");
    let mixed = ok(&format!(
        "robot = \"nao-v6\"\ncamera = \"nao-v3\"\n{MINIMAL}"
    ));
    assert_eq!(mixed.world.robot.name, "nao-v6");
    assert_eq!(mixed.world.camera.name, "nao-v3");
}

#[test]
fn degrees_in_the_file_are_radians_in_the_config() {
    let s = ok("duration_s = 10
[start]
x_m = -1.0
y_m = 0.0
theta_deg = 90
[tour]
waypoints = [ { x_m = 1.0, y_m = 0.0, theta_deg = -180 }, { x_m = 0.0, y_m = 1.0 } ]
[head]
pattern = \"fixed\"
yaw_deg = 30
pitch_deg = 10
[controller]
max_turn_deg_per_s = 90
[oracle]
bearing_sigma_deg = 2
[lighting]
gradient = 0.5
gradient_direction_deg = 270
");
    assert!((s.world.start.theta - PI / 2.0).abs() < 1e-12);
    assert!(
        (s.tour.waypoints[0].heading_rad.unwrap() - PI).abs() < 1e-12,
        "wrapped to π"
    );
    assert_eq!(s.tour.waypoints[1].heading_rad, None);
    let HeadScan::Fixed { yaw_rad, pitch_rad } = s.head else {
        panic!("fixed head expected");
    };
    assert!((yaw_rad - PI / 6.0).abs() < 1e-12 && (pitch_rad - PI / 18.0).abs() < 1e-12);
    assert!((s.controller.max_turn_rps - PI / 2.0).abs() < 1e-12);
    assert!((s.oracle.bearing_sigma_rad - 2f64.to_radians()).abs() < 1e-15);
    assert!((s.world.lighting.gradient_direction_rad + PI / 2.0).abs() < 1e-12);
}

#[test]
fn events_become_frames_sorted_stably_and_lighting_keeps_unset_keys() {
    let text = format!(
        "frame_rate_hz = 20.0
{MINIMAL}[lighting]
illuminance = 0.5
colour_temperature_k = 4000
[[events]]
at_s = 5.0
kind = \"lighting\"
illuminance = 2.0
ramp_s = 1.0
[[events]]
at_s = 2.0
kind = \"blur\"
px = 3
duration_s = 0.5
[[events]]
at_s = 2.01
kind = \"exposure\"
exposure_ms = 20
[[events]]
at_s = 1.0
kind = \"lighting\"
colour_temperature_k = 3000
"
    );
    let s = ok(&text);
    let frames: Vec<u64> = s.world.events.iter().map(|e| e.frame).collect();
    assert_eq!(frames, vec![20, 40, 40, 100]);
    let kinds: Vec<&str> = s.world.events.iter().map(|e| e.event.kind()).collect();
    assert_eq!(
        kinds,
        vec!["lighting", "blur", "exposure", "lighting"],
        "stable"
    );
    let Event::Lighting { target, .. } = s.world.events[0].event else {
        panic!()
    };
    assert_eq!(
        (target.illuminance, target.colour_temperature_k),
        (0.5, 3000.0)
    );
    let Event::Lighting { target, ramp_s } = s.world.events[3].event else {
        panic!()
    };
    assert_eq!(
        (target.illuminance, target.colour_temperature_k),
        (2.0, 3000.0)
    );
    assert_eq!(ramp_s, 1.0);
}

#[test]
fn every_event_kind_converts() {
    let s = ok(&format!(
        "{MINIMAL}
[[events]]
at_s = 1
kind = \"kidnap\"
to = {{ x_m = 1.0, y_m = -1.0, theta_deg = 90 }}
[[events]]
at_s = 2
kind = \"push\"
impulse_y_ns = -0.5
[[events]]
at_s = 3
kind = \"fall\"
duration_s = 2
heading_after_deg = 180
[[events]]
at_s = 4
kind = \"occluder\"
from_m = [0.5, 0.5]
to_m = [0.5, 0.8]
top_m = 0.6
material = \"clutter-red\"
duration_s = 1
[[events]]
at_s = 5
kind = \"fall\"
duration_s = 1
"
    ));
    let e: Vec<&Event> = s.world.events.iter().map(|t| &t.event).collect();
    assert!(
        matches!(e[0], Event::Kidnap { to: KidnapTarget::At(to) } if (to.theta - PI / 2.0).abs() < 1e-12)
    );
    assert!(
        matches!(e[1], Event::Push { impulse_ns } if impulse_ns.x == 0.0 && impulse_ns.y == -0.5)
    );
    assert!(
        matches!(e[2], Event::Fall { heading_after_rad: Some(h), .. } if (h - PI).abs() < 1e-12)
    );
    assert!(
        matches!(e[3], Event::Occluder { panel, .. } if panel.material == Material::ClutterRed && panel.bottom_m == 0.0)
    );
    assert!(matches!(
        e[4],
        Event::Fall {
            heading_after_rad: None,
            ..
        }
    ));
}

#[test]
fn others_get_names_specs_and_default_speed() {
    let s = ok(&format!(
        "{MINIMAL}
[[others]]
start = {{ x_m = 1.0, y_m = 1.0 }}
[[others]]
name = \"keeper\"
robot = \"nao-v6\"
start = {{ x_m = 2.3, y_m = 0.0, theta_deg = 180 }}
tour = [ {{ x_m = 2.3, y_m = 0.3 }} ]
speed_mps = 0.05
"
    ));
    let o = &s.world.others;
    assert_eq!(o[0].name, "other-1");
    assert_eq!(o[0].spec.name, "aibo-ers7");
    assert_eq!(o[0].speed_mps, DEFAULT_OTHER_SPEED_MPS);
    assert_eq!(o[1].name, "keeper");
    assert_eq!(o[1].spec.name, "nao-v6");
    assert_eq!(
        o[1].tour,
        vec![sim::OtherWaypoint::from(DVec2::new(2.3, 0.3))]
    );
    assert!(o[0].looping && o[1].looping);
    assert_eq!(o[0].start_delay_s, 0.0);
}

#[test]
fn moving_occluders_and_kicks_are_read() {
    let s = ok(&format!(
        "{MINIMAL}[ball]\nx_m = 0\ny_m = 0
[[events]]
at_s = 1
kind = \"occluder\"
from_m = [0.5, 0.0]
to_m = [0.5, 0.4]
top_m = 1
duration_s = 2
velocity_mps = [0.5, -0.25]
[[events]]
at_s = 2
kind = \"occluder\"
from_m = [0.5, 0.0]
to_m = [0.5, 0.4]
top_m = 1
duration_s = 2
path_m = [[1, 1], [2, 0]]
speed_mps = 0.3
[[events]]
at_s = 3
kind = \"kick\"
velocity_mps = [1.5, 0]
[[events]]
at_s = 4
kind = \"kick\"
impulse_y_ns = -0.1
"
    ));
    let e: Vec<&Event> = s.world.events.iter().map(|t| &t.event).collect();
    assert!(
        matches!(e[0], Event::Occluder { motion: sim::OccluderMotion::Velocity(v), .. } if *v == DVec2::new(0.5, -0.25))
    );
    assert!(
        matches!(e[1], Event::Occluder { motion: sim::OccluderMotion::Path { points, speed_mps }, .. }
        if points == &vec![DVec2::new(1.0, 1.0), DVec2::new(2.0, 0.0)] && *speed_mps == 0.3)
    );
    assert!(
        matches!(e[2], Event::Kick { kick: sim::Kick::Velocity(v) } if *v == DVec2::new(1.5, 0.0))
    );
    assert!(
        matches!(e[3], Event::Kick { kick: sim::Kick::Impulse(i) } if *i == DVec2::new(0.0, -0.1))
    );
}

#[test]
fn others_read_looping_start_delay_and_waypoint_headings() {
    let s = ok(&format!(
        "{MINIMAL}
[[others]]
start = {{ x_m = 1.0, y_m = 1.0 }}
tour = [ {{ x_m = 1.5, y_m = 1.0, theta_deg = 270 }}, {{ x_m = 1.0, y_m = 1.0 }} ]
looping = false
start_delay_s = 2.5
"
    ));
    let o = &s.world.others[0];
    assert!(!o.looping);
    assert_eq!(o.start_delay_s, 2.5);
    let h = o.tour[0].heading_rad.unwrap();
    assert!((h + PI / 2.0).abs() < 1e-12, "wrapped: {h}");
    assert_eq!(o.tour[1].heading_rad, None);
    let text = format!("{MINIMAL}[[others]]\nstart = {{ x_m = 1, y_m = 1 }}\nstart_delay_s = -1\n");
    expect(
        &err(&text),
        9,
        "others[0].start_delay_s",
        &["allowed 0 <= start_delay_s <= 86400"],
    );
}

#[test]
fn component_tables_become_params() {
    let s = ok(&format!(
        "{MINIMAL}[localizer.mcl]\nparticles = 500\nresample_ess = 0.2\nknown_start = true\n[detector.scanlines]\ncalibration = \"static\"\nstep = 8\n"
    ));
    let mcl: Vec<_> = s.localizer_params["mcl"].iter().collect();
    assert_eq!(mcl.len(), 3);
    assert_eq!(*mcl[0].1, ParamValue::Bool(true));
    assert_eq!(*mcl[1].1, ParamValue::Int(500));
    assert_eq!(*mcl[2].1, ParamValue::Float(0.2));
    let sl: Vec<_> = s.detector_params["scanlines"].iter().collect();
    assert_eq!(*sl[0].1, ParamValue::Str("static".into()));
    assert_eq!(*sl[1].1, ParamValue::Int(8));
    // checking them at load time reads copies: the runs' bags report no key as read
    assert!(s.localizer_params["mcl"].finish("mcl").is_err());
}

#[test]
fn component_parameters_are_checked_at_load_time_on_their_line() {
    // before, these were only refused when a run built the component: exit 1, no line
    let cases: [(&str, &str, &[&str]); 5] = [
        (
            "[localizer.mcl]\nparticles = 0\n",
            "localizer.mcl.particles",
            &["parameter `particles` = 0 is out of range: allowed 1 ..= 1000000"],
        ),
        (
            "[localizer.ekf]\nstart_sigma_xy_m = \"wide\"\n",
            "localizer.ekf.start_sigma_xy_m",
            &["= \"wide\": expected a number"],
        ),
        (
            "[localizer.odometry]\nsigma_x_per_mm = 0.2\n",
            "localizer.odometry.sigma_x_per_mm",
            &["unknown parameter `sigma_x_per_mm`", "sigma_x_per_m"],
        ),
        (
            "[detector.scanlines]\nstpe = 2\n",
            "detector.scanlines.stpe",
            &["unknown parameter `stpe`", "step"],
        ),
        (
            "[detector.oracle]\nnoise = 1\n",
            "detector.oracle.noise",
            &["unknown parameter `noise`", "known: none"],
        ),
    ];
    for (table, key, needles) in cases {
        let text = format!("{MINIMAL}{table}");
        let leaf = key.rsplit('.').next().unwrap();
        expect(
            &err(&text),
            line_with(&text, &format!("{leaf} =")),
            key,
            needles,
        );
    }
}

#[test]
fn a_table_for_an_unknown_component_is_refused_with_the_known_names() {
    // a typo (`[localizer.mlc]`) was silently ignored: its parameters never reached mcl
    let text = format!("{MINIMAL}[localizer.mlc]\nparticles = 500\n");
    let e = err(&text);
    expect(
        &e,
        line_with(&text, "[localizer.mlc]"),
        "localizer.mlc",
        &["unknown localizer `mlc`", "known localizers are", "mcl"],
    );
    let text = format!("{MINIMAL}[detector.colour]\n");
    let e = err(&text);
    expect(
        &e,
        line_with(&text, "[detector.colour]"),
        "detector.colour",
        &["unknown detector `colour`: known detectors are oracle, scanlines"],
    );
}

#[test]
fn param_values_must_be_scalars() {
    let text = format!("{MINIMAL}[localizer.mcl]\nparticles = [1, 2]\n");
    let e = err(&text);
    expect(
        &e,
        line_with(&text, "particles"),
        "localizer.mcl.particles",
        &[
            "array",
            "expected a boolean, an integer, a real or a string",
        ],
    );
}

#[test]
fn the_hash_is_of_the_bytes() {
    let a = ok(MINIMAL);
    let b = ok(&format!("{MINIMAL}# a comment changes the hash\n"));
    assert_ne!(a.file_sha256, b.file_sha256);
    assert!(
        a.file_sha256
            .chars()
            .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase())
    );
}

#[test]
fn field_overrides_merge_over_the_preset() {
    let s = ok(&format!(
        "{MINIMAL}[field_overrides]\ncarpet_length_m = 6.4\ngoal = {{ depth_m = 0.4 }}\n[camera_overrides]\nwidth = 416\nheight = 320\n"
    ));
    let preset = FieldMap::four_legged_2007();
    assert_eq!(s.world.field.carpet_length_m, 6.4);
    assert_eq!(s.world.field.goal.depth_m, 0.4);
    assert_eq!(
        s.world.field.goal.post_centre_y_m, preset.goal.post_centre_y_m,
        "kept"
    );
    assert_eq!(s.world.field.beacons, preset.beacons);
    assert_eq!((s.world.camera.width, s.world.camera.height), (416, 320));
}

#[test]
fn clutter_written_among_field_overrides_goes_to_the_world_not_the_field_map() {
    let s = ok(&format!(
        "{MINIMAL}[field_overrides]\ncarpet_length_m = 6.4\nclutter = [ {{ from_m = [-3.4, -0.8], to_m = [-3.4, 0.8], bottom_m = 0.1, top_m = 0.6, material = \"clutter-orange\" }} ]\n"
    ));
    assert_eq!(s.world.clutter.len(), 1);
    assert_eq!(s.world.clutter[0].material, Material::ClutterOrange);
    assert_eq!(s.world.clutter[0].from_m, [-3.4, -0.8]);
    // the other overrides still apply, and the map is the preset's otherwise
    assert_eq!(s.world.field.carpet_length_m, 6.4);
    let mut preset = FieldMap::four_legged_2007();
    preset.carpet_length_m = 6.4;
    assert_eq!(s.world.field, preset);
    assert!(ok(MINIMAL).world.clutter.is_empty());
    // a bad clutter entry is still an input error naming its key and line
    let e = err(&format!(
        "{MINIMAL}[field_overrides]\nclutter = [ {{ from_m = [0, 0], to_m = [1, 0], bottom_m = 0, top_m = 1, material = \"plaid\" }} ]\n"
    ));
    assert_eq!(e.line, Some(8), "{e}");
    assert!(e.to_string().contains("field_overrides.clutter"), "{e}");
}

// ---- bad input, one class per test ----

#[test]
fn syntax_error_has_its_line() {
    let text = "duration_s = 10\n[start]\nx_m = = 1\n";
    let e = err(text);
    assert_eq!(e.line, Some(3), "{e}");
    assert!(
        e.to_string()
            .starts_with(&format!("{PATH}:3: TOML syntax error")),
        "{e}"
    );
}

#[test]
fn unknown_top_level_key_lists_the_allowed_keys() {
    let text = format!("duration = 10\n{MINIMAL}");
    let e = err(&text);
    expect(
        &e,
        1,
        "duration",
        &[
            "unknown key `duration`",
            "allowed keys:",
            "duration_s",
            "frame_rate_hz",
            "events",
        ],
    );
}

#[test]
fn unknown_keys_are_found_at_every_level() {
    let text = MINIMAL.replace("y_m = 0.5", "y_m = 0.5\ntheta_rad = 1");
    expect(
        &err(&text),
        5,
        "start.theta_rad",
        &["allowed keys: x_m, y_m, theta_deg"],
    );

    let text = MINIMAL.replace(
        "{ x_m = 1.0, y_m = 0.0 }",
        "{ x_m = 1.0, y_m = 0.0 }, { x_m = 1, y = 2 }",
    );
    expect(
        &err(&text),
        6,
        "tour.waypoints[1].y",
        &["allowed keys: x_m, y_m, theta_deg"],
    );

    let text =
        format!("{MINIMAL}[[events]]\nat_s = 1\nkind = \"blur\"\npx = 2\nduration_s = 1\nto = 3\n");
    expect(
        &err(&text),
        12,
        "events[0].to",
        &[
            "in a `blur` event",
            "allowed keys: at_s, kind, px, duration_s",
        ],
    );

    let text = format!("{MINIMAL}[head]\npattern = \"fixed\"\nperiod_s = 4\n");
    expect(
        &err(&text),
        9,
        "head.period_s",
        &[
            "in a `fixed` head",
            "allowed keys: pattern, yaw_deg, pitch_deg",
        ],
    );

    let text = format!("{MINIMAL}[odometry]\nk_xx = 0.1\n");
    expect(
        &err(&text),
        8,
        "odometry.k_xx",
        &["allowed keys: preset, sigma_x_per_m,"],
    );

    let text = format!("{MINIMAL}[[others]]\nstart = {{ x_m = 1, y_m = 1 }}\nsped_mps = 0.2\n");
    expect(
        &err(&text),
        9,
        "others[0].sped_mps",
        &["allowed keys: name, robot, start, tour, speed_mps, looping, start_delay_s"],
    );
}

#[test]
fn wrong_type_names_the_expected_type() {
    let text = MINIMAL.replace("duration_s = 10.0", "duration_s = \"ten\"");
    expect(
        &err(&text),
        1,
        "duration_s",
        &["wrong type: string \"ten\", expected a number"],
    );
    let text = format!("render = 1\n{MINIMAL}");
    expect(
        &err(&text),
        1,
        "render",
        &["wrong type", "expected true or false"],
    );
    let text = format!("substeps = 2.5\n{MINIMAL}");
    expect(&err(&text), 1, "substeps", &["expected an integer"]);
}

#[test]
fn missing_required_key_is_named() {
    let text = MINIMAL.replace("y_m = 0.5\n", "");
    expect(&err(&text), 2, "start.y_m", &["missing required key `y_m`"]);
    let e = err("[start]\nx_m = 0\ny_m = 0\n[tour]\nwaypoints = [ { x_m = 1, y_m = 0 } ]\n");
    assert_eq!(e.key.as_deref(), Some("duration_s"), "{e}");
    assert!(
        e.to_string().contains("missing required key `duration_s`"),
        "{e}"
    );
}

#[test]
fn out_of_range_says_the_allowed_range() {
    let text = MINIMAL.replace("duration_s = 10.0", "duration_s = -5");
    expect(
        &err(&text),
        1,
        "duration_s",
        &["duration_s = -5 is out of range: allowed 0 < duration_s <= 86400"],
    );
    let text = format!("{MINIMAL}[controller]\nspeed_mps = 3\n");
    expect(
        &err(&text),
        8,
        "controller.speed_mps",
        &["allowed 0 < speed_mps <= 2"],
    );
    let text = format!("{MINIMAL}[sensor]\ngain = 0.1\n");
    expect(
        &err(&text),
        8,
        "sensor.gain",
        &["allowed 0.25 <= gain <= 16"],
    );
    let text = format!("substeps = 0\n{MINIMAL}");
    expect(
        &err(&text),
        1,
        "substeps",
        &["allowed 1 <= substeps <= 1000"],
    );
    let text = format!("{MINIMAL}[head]\nyaw_amplitude_deg = 100\n");
    expect(
        &err(&text),
        8,
        "head.yaw_amplitude_deg",
        &[
            "allowed 0 <= yaw_amplitude_deg <= 90",
            "aibo-ers7's head yaw range",
        ],
    );
}

#[test]
fn nan_and_infinity_are_refused() {
    let text = MINIMAL.replace("x_m = 0.0", "x_m = nan");
    expect(
        &err(&text),
        3,
        "start.x_m",
        &["x_m = NaN is not a finite number"],
    );
    let text = format!("{MINIMAL}[lighting]\nilluminance = inf\n");
    expect(
        &err(&text),
        8,
        "lighting.illuminance",
        &["not a finite number: allowed 0 < illuminance <= 20"],
    );
}

#[test]
fn pose_off_the_carpet_says_the_carpet_extent() {
    let text = MINIMAL.replace("x_m = 0.0", "x_m = 3.5");
    expect(
        &err(&text),
        3,
        "start.x_m",
        &[
            "off the carpet",
            "-3 <= x_m <= 3",
            "-2 <= y_m <= 2",
            "6 × 4 m",
        ],
    );
    let text = MINIMAL.replace("{ x_m = 1.0, y_m = 0.0 }", "{ x_m = 1.0, y_m = -2.2 }");
    expect(
        &err(&text),
        6,
        "tour.waypoints[0].y_m",
        &["waypoint 0 (1, -2.2) is off the carpet"],
    );
    let text = format!("field = \"spl-2020\"\n{MINIMAL}[ball]\nx_m = 5.3\ny_m = 0\n");
    expect(
        &err(&text),
        9,
        "ball.x_m",
        &["-5.2 <= x_m <= 5.2", "10.4 × 7.4 m"],
    );
}

#[test]
fn kidnap_onto_a_post_or_beacon_is_refused() {
    let text = format!(
        "{MINIMAL}[[events]]\nat_s = 1\nkind = \"kidnap\"\nto = {{ x_m = 0.0, y_m = 1.9 }}\n"
    );
    expect(
        &err(&text),
        10,
        "events[0].to",
        &[
            "the kidnap target (0, 1.9, 0°)",
            "beacon-left at (0, 1.95)",
            "aibo-ers7 footprint (0.3 × 0.18 m box)",
        ],
    );
    let text = format!(
        "field = \"spl-2008\"\n{MINIMAL}[[events]]\nat_s = 1\nkind = \"kidnap\"\nto = {{ x_m = 2.9, y_m = -0.7 }}\n"
    );
    expect(
        &err(&text),
        11,
        "events[0].to",
        &["goal post post-opp-right at (2.975, -0.7)"],
    );
    // a start pose inside a box goal's side wall, too
    let text = MINIMAL.replace("x_m = 0.0\ny_m = 0.5", "x_m = -2.8\ny_m = 0.4");
    expect(
        &err(&text),
        2,
        "start",
        &["the own goal's left post and side wall"],
    );
}

#[test]
fn other_robots_may_not_start_on_the_robot_under_test() {
    let text =
        format!("{MINIMAL}[[others]]\nname = \"twin\"\nstart = {{ x_m = 0.1, y_m = 0.5 }}\n");
    expect(
        &err(&text),
        9,
        "others[0].start",
        &["twin's start pose (0.1, 0.5) overlaps the robot under test"],
    );
}

#[test]
fn unknown_presets_list_the_known_ones() {
    let text = format!("field = \"four-legged-2008\"\n{MINIMAL}");
    expect(
        &err(&text),
        1,
        "field",
        &[
            "unknown field preset `four-legged-2008`",
            "four-legged-2007, spl-2008, spl-2020",
        ],
    );
    let text = format!("robot = \"ers-210\"\n{MINIMAL}");
    expect(&err(&text), 1, "robot", &["aibo-ers7, nao-v3, nao-v6"]);
    let text = format!("camera = \"webcam\"\n{MINIMAL}");
    expect(
        &err(&text),
        1,
        "camera",
        &[
            "unknown camera preset `webcam`",
            "aibo-ers7, nao-v3, nao-v6",
        ],
    );
    let text = format!("{MINIMAL}[[others]]\nrobot = \"r2d2\"\nstart = {{ x_m = 1, y_m = 1 }}\n");
    expect(
        &err(&text),
        8,
        "others[0].robot",
        &["unknown robot preset `r2d2`"],
    );
    let text = format!("control = \"open-loop\"\n{MINIMAL}");
    expect(
        &err(&text),
        1,
        "control",
        &["allowed scripted, closed-loop"],
    );
}

#[test]
fn unknown_event_kind_lists_the_kinds() {
    let text = format!("{MINIMAL}[[events]]\nat_s = 1\nkind = \"earthquake\"\n");
    expect(
        &err(&text),
        9,
        "events[0].kind",
        &[
            "unknown kind `earthquake`",
            "kidnap, lighting, push, fall, blur, occluder, exposure",
        ],
    );
    let text = format!("{MINIMAL}[[events]]\nat_s = 1\n");
    expect(
        &err(&text),
        7,
        "events[0].kind",
        &["missing required key `kind`", "kidnap, lighting"],
    );
}

#[test]
fn event_after_the_end_is_refused() {
    let text = format!("{MINIMAL}[[events]]\nat_s = 10\nkind = \"fall\"\nduration_s = 1\n");
    expect(
        &err(&text),
        8,
        "events[0].at_s",
        &["after the end of the run", "allowed 0 <= at_s < 10"],
    );
    let text = format!("{MINIMAL}[[events]]\nat_s = -1\nkind = \"fall\"\nduration_s = 1\n");
    expect(&err(&text), 8, "events[0].at_s", &["allowed 0 <= at_s"]);
}

#[test]
fn empty_tour_is_refused() {
    let text = MINIMAL.replace("[ { x_m = 1.0, y_m = 0.0 } ]", "[]");
    expect(
        &err(&text),
        6,
        "tour.waypoints",
        &["the tour is empty", "at least one waypoint"],
    );
}

#[test]
fn override_errors_point_at_the_override() {
    let text = format!("{MINIMAL}[field_overrides]\ncarpet_lenght_m = 7\n");
    expect(
        &err(&text),
        8,
        "field_overrides.carpet_lenght_m",
        &["unknown key", "carpet_length_m"],
    );
    let text = format!("{MINIMAL}[field_overrides]\nline_width_m = -0.02\n");
    expect(
        &err(&text),
        8,
        "field_overrides.line_width_m",
        &["line_width_m = -0.02 is out of range: allowed a finite length in (0, 100) m"],
    );
    let text = format!("{MINIMAL}[field_overrides]\ngoal = {{ depth_m = \"deep\" }}\n");
    expect(
        &err(&text),
        8,
        "field_overrides.goal.depth_m",
        &["wrong type"],
    );
    // a clash with the preset's own value is blamed on the table
    let text = format!("{MINIMAL}[field_overrides]\ncarpet_length_m = 5.0\n");
    expect(
        &err(&text),
        7,
        "field_overrides",
        &["field_length_m = 5.4", "at most carpet_length_m"],
    );
    let text = format!("{MINIMAL}[camera_overrides]\nhfov_deg = 200\n");
    expect(
        &err(&text),
        8,
        "camera_overrides.hfov_deg",
        &["1 < hfov_deg < 170"],
    );
    let text = format!("{MINIMAL}[camera_overrides]\ncolour_space = \"rgb\"\n");
    expect(
        &err(&text),
        8,
        "camera_overrides.colour_space",
        &["unknown value `rgb`", "ycbcr, yuv"],
    );
}

fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("fieldsim-scenario-{}-{name}", std::process::id()))
}

#[test]
fn file_that_is_not_utf8_is_refused_with_its_line() {
    let path = temp_path("latin1.toml");
    let mut bytes = MINIMAL.as_bytes().to_vec();
    bytes.extend_from_slice(b"description = \"caf\xe9\"\n");
    std::fs::write(&path, &bytes).unwrap();
    let e = load(&path).unwrap_err();
    std::fs::remove_file(&path).ok();
    assert_eq!(e.line, Some(7), "{e}");
    assert!(e.to_string().contains("not valid UTF-8"), "{e}");
    assert!(
        e.to_string().starts_with(&path.display().to_string()),
        "{e}"
    );
}

#[test]
fn directory_and_missing_file_are_refused() {
    let dir = temp_path("dir");
    std::fs::create_dir_all(&dir).unwrap();
    let e = load(&dir).unwrap_err();
    std::fs::remove_dir(&dir).ok();
    assert!(e.to_string().contains("is a directory"), "{e}");
    let missing = temp_path("missing.toml");
    let e = load(&missing).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("{}: no such file", missing.display())
    );
}

#[test]
fn a_file_on_disk_loads_like_its_text() {
    let path = temp_path("ok.toml");
    std::fs::write(&path, MINIMAL).unwrap();
    let from_file = load(&path);
    std::fs::remove_file(&path).ok();
    let from_file = from_file.unwrap();
    let from_text = load_str(MINIMAL, &path).unwrap();
    assert_eq!(from_file.world, from_text.world);
    assert_eq!(from_file.file_sha256, from_text.file_sha256);
}

#[test]
fn command_line_parameters_are_checked_over_each_scenario_before_any_run() {
    let sc = ok(&format!("{MINIMAL}[localizer.mcl]\nparticles = 500\n"));
    let p = |s: &str| {
        let mut out: BTreeMap<String, Params> = BTreeMap::new();
        for a in s.split_whitespace() {
            let (lhs, v) = a.split_once('=').unwrap();
            let (name, key) = lhs.split_once('.').unwrap();
            out.entry(name.into())
                .or_default()
                .set(key, ParamValue::parse(v));
        }
        out
    };
    let scenarios = std::slice::from_ref(&sc);
    check_overrides(
        scenarios,
        &p("mcl.particles=200 scanlines.step=8 odometry.sigma_x_per_m=0.2"),
    )
    .unwrap();
    let e = check_overrides(scenarios, &p("mcl.particles=0")).unwrap_err();
    assert_eq!(e.key.as_deref(), Some("particles"));
    assert_eq!(
        e.to_string(),
        format!(
            "-p mcl.particles=0: parameter `particles` = 0 is out of range: allowed 1 ..= \
             1000000 (with {PATH})"
        )
    );
    // merged over the file's table: the file's key is still read, the typo is not
    let e = check_overrides(scenarios, &p("mcl.partcles=10")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("-p mcl.partcles=10: unknown parameter `partcles`"),
        "{e}"
    );
    let e = check_overrides(scenarios, &p("scanlines.calibration=dynamic")).unwrap_err();
    assert!(
        e.to_string().contains("expected one of static, auto"),
        "{e}"
    );
    let e = check_overrides(scenarios, &p("mlc.particles=10")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("-p mlc.*: no component is called `mlc`: localizers are odometry"),
        "{e}"
    );
}

#[test]
fn render_false_refuses_a_detector_that_needs_frames_naming_the_key_and_the_detector() {
    let sc = ok(&format!("render = false\n{MINIMAL}"));
    let scenarios = std::slice::from_ref(&sc);
    let e = check_frames(scenarios, &["oracle".into(), "scanlines".into()]).unwrap_err();
    expect(
        &e,
        1,
        "render",
        &[
            "render = false, but detector `scanlines` needs rendered frames",
            "allowed render = false only with detectors that read no frames (oracle)",
        ],
    );
    let e = check_frames(scenarios, &["ga-cellular".into()]).unwrap_err();
    assert!(e.to_string().contains("detector `ga-cellular`"), "{e}");
    // the oracle reads no frames; a scenario that renders takes every detector
    assert!(check_frames(scenarios, &["oracle".into()]).is_ok());
    let rendering = ok(MINIMAL);
    assert!(check_frames(std::slice::from_ref(&rendering), &["scanlines".into()]).is_ok());
    // the run loop refuses it too (a library caller that skipped the check)
    let overrides = BTreeMap::new();
    let results = crate::run::run(&crate::run::RunRequest {
        scenario: &sc,
        detector: "scanlines",
        localizers: &["odometry".to_string()],
        seed: 1,
        overrides: &overrides,
    });
    let msg = results[0].1.as_ref().unwrap_err().to_string();
    assert!(
        msg.contains("key `render`") && msg.contains("`scanlines`"),
        "{msg}"
    );
}

#[test]
fn the_detector_registry_knows_which_detectors_need_frames() {
    assert_eq!(crate::detector::needs_frames("oracle"), Some(false));
    for d in vision::names() {
        assert_eq!(crate::detector::needs_frames(d), Some(true), "{d}");
    }
    assert_eq!(crate::detector::needs_frames("eyes"), None);
}

/// A file with every `[vary]` key, another robot and a kidnap.
const VARIED: &str = "duration_s = 20.0
[start]
x_m = -1.0
y_m = 0.0
theta_deg = 0.0
[tour]
waypoints = [ { x_m = 1.0, y_m = 0.5 }, { x_m = 1.0, y_m = -0.5, theta_deg = 90 } ]
[[others]]
start = { x_m = 1.5, y_m = 1.0, theta_deg = 180.0 }
tour = [ { x_m = 1.5, y_m = 1.2 }, { x_m = 1.5, y_m = 0.8 } ]
[[events]]
at_s = 5.0
kind = \"kidnap\"
to = { x_m = 0.5, y_m = -1.0, theta_deg = 90.0 }
[[events]]
at_s = 10.0
kind = \"push\"
impulse_x_ns = 1.0
[vary]
start_radius_m = 0.4
start_theta_deg = [-180, 180]
waypoint_jitter_m = 0.2
event_jitter_s = 1.5
kidnap_radius_m = 0.3
kidnap_theta_deg = [-45, 45]
others_radius_m = 0.2
others_theta_deg = [-10, 10]
others_waypoint_jitter_m = 0.1
";

#[test]
fn vary_draws_differ_by_seed_repeat_for_a_seed_and_stay_in_their_regions() {
    let s = ok(VARIED);
    assert!(s.drawn.is_none(), "the written scenario records no draws");
    let a = s.for_seed(1, 1).unwrap();
    let b = s.for_seed(1, 1).unwrap();
    let c = s.for_seed(2, 2).unwrap();
    assert_eq!(a.world, b.world, "same seed, same world");
    assert_eq!(a.tour, b.tour);
    assert_eq!(a.drawn, b.drawn);
    assert_ne!(a.world.start, c.world.start, "other seed, other start");
    let mut headings = Vec::new();
    for seed in 0..200 {
        let v = s.for_seed(seed, seed).unwrap();
        let d = v.drawn.as_ref().unwrap();
        let w = &v.world;
        assert!(w.start.position().distance(DVec2::new(-1.0, 0.0)) <= 0.4 + 1e-12);
        assert_eq!(d.start, DrawnPose::from(&w.start));
        headings.push(w.start.theta);
        for (wp, written) in v.tour.waypoints.iter().zip(&s.tour.waypoints) {
            assert!(wp.position.distance(written.position) <= 0.2 + 1e-12);
            assert_eq!(wp.heading_rad, written.heading_rad, "headings are kept");
        }
        // events keep their kinds, move by at most the jitter, stay sorted
        assert_eq!(w.events.len(), 2);
        for e in &w.events {
            let written = s
                .world
                .events
                .iter()
                .find(|x| x.event.kind() == e.event.kind())
                .unwrap();
            assert!(e.frame.abs_diff(written.frame) <= 45, "{} frames", e.frame);
        }
        assert!(w.events.windows(2).all(|p| p[0].frame <= p[1].frame));
        let Some(Event::Kidnap {
            to: KidnapTarget::At(to),
        }) = w
            .events
            .iter()
            .map(|e| &e.event)
            .find(|e| e.kind() == "kidnap")
        else {
            panic!("kidnap kept")
        };
        assert!(to.position().distance(DVec2::new(0.5, -1.0)) <= 0.3 + 1e-12);
        assert!(angle_diff(to.theta, PI / 2.0).abs() <= 45f64.to_radians() + 1e-12);
        assert_eq!(d.kidnap_targets, vec![DrawnPose::from(to)]);
        let o = &w.others[0];
        assert!(o.start.position().distance(DVec2::new(1.5, 1.0)) <= 0.2 + 1e-12);
        assert!(angle_diff(o.start.theta, PI).abs() <= 10f64.to_radians() + 1e-12);
        assert_eq!(o.tour.len(), 2);
        // every drawn pose obeys the written rules
        check::placement(&w.field, &w.robot, "start", "start", &w.start).unwrap();
        check::placement(&w.field, &w.robot, "to", "to", to).unwrap();
    }
    // the heading offsets cover the range, not a few values
    let near_45 = headings
        .iter()
        .filter(|t| {
            let d = t.to_degrees().rem_euclid(45.0);
            d.min(45.0 - d) < 2.0
        })
        .count();
    assert!(
        near_45 < 40,
        "{near_45} of 200 within 2° of a multiple of 45°"
    );
}

#[test]
fn vary_streams_are_their_own_a_new_group_does_not_move_the_others() {
    // the start's draws do not depend on whether events or waypoints vary too
    let only_start = "duration_s = 20.0
[start]
x_m = -1.0
y_m = 0.0
[tour]
waypoints = [ { x_m = 1.0, y_m = 0.5 } ]
[vary]
start_radius_m = 0.4
start_theta_deg = [-180, 180]
";
    let more = only_start.replace(
        "[vary]\n",
        "[vary]\nwaypoint_jitter_m = 0.2\nevent_jitter_s = 1.0\n",
    );
    for seed in 0..20 {
        assert_eq!(
            ok(only_start).for_seed(seed, seed).unwrap().world.start,
            ok(&more).for_seed(seed, seed).unwrap().world.start
        );
    }
}

#[test]
fn a_scenario_without_vary_runs_as_written_for_every_seed() {
    let s = ok(MINIMAL);
    let v = s.for_seed(7, 7).unwrap();
    assert!(v.drawn.is_none());
    assert_eq!(v.world, s.world);
}

#[test]
fn vary_regions_without_valid_draws_are_refused_at_load() {
    // a start in the corner turned by up to 180°: fine; a start 0.1 m from the edge with
    // a 2 m radius: some draws are off the carpet and drawn again (not refused)
    let near_edge = MINIMAL.to_string() + "[vary]\nstart_radius_m = 2.0\n";
    ok(&near_edge);
    // an event at 9.9 s of a 10 s run, jittered by ±0.01 s: about half the draws are
    // after the end and drawn again
    let late = MINIMAL.to_string()
        + "[[events]]\nat_s = 9.9\nkind = \"blur\"\npx = 1.0\nduration_s = 0.1\n[vary]\nevent_jitter_s = 0.05\n";
    ok(&late);
    // refused: ranges out of bounds, an empty heading range
    let text = MINIMAL.to_string() + "[vary]\nstart_radius_m = -0.1\n";
    let e = err(&text);
    expect(
        &e,
        line_with(&text, "start_radius_m"),
        "vary.start_radius_m",
        &["allowed 0 <= start_radius_m <= 2"],
    );
    let text = MINIMAL.to_string() + "[vary]\nstart_theta_deg = [30, -30]\n";
    let e = err(&text);
    expect(
        &e,
        line_with(&text, "start_theta_deg"),
        "vary.start_theta_deg",
        &["is empty", "-180 <= lo <= hi <= 180"],
    );
}

#[test]
fn a_start_whose_footprint_hangs_over_the_carpet_edge_is_refused_with_the_allowed_region() {
    // four-legged-2007: carpet ±3 × ±2 m; the AIBO's 0.30 × 0.18 m box facing +x reaches
    // 0.15 m along x and 0.09 m along y
    let text = MINIMAL.replace("x_m = 0.0\ny_m = 0.5", "x_m = 2.9\ny_m = 1.5");
    let e = err(&text);
    expect(
        &e,
        line_with(&text, "x_m = 2.9"),
        "start.x_m",
        &[
            "over the carpet edge",
            "allowed -2.85 <= x_m <= 2.85 and -1.91 <= y_m <= 1.91 at this heading",
        ],
    );
    // turned by 90° it fits (0.09 m along x)
    ok(&text.replace("y_m = 1.5", "y_m = 1.5\ntheta_deg = 90"));
}

#[test]
fn odometry_events_keep_unset_keys_from_the_odometry_before_them() {
    let s = ok(&format!(
        "{MINIMAL}[odometry]\npreset = \"none\"\nbias_x = -0.1\n\
         [[events]]\nat_s = 6\nkind = \"odometry\"\nbias_theta_deg_per_s = 3\n\
         [[events]]\nat_s = 2\nkind = \"odometry\"\nsigma_x_per_m = 0.2\n\
         [[events]]\nat_s = 8\nkind = \"odometry\"\npreset = \"default\"\n"
    ));
    let noise: Vec<OdometryNoise> = s
        .world
        .events
        .iter()
        .map(|e| match e.event {
            Event::Odometry { noise } => noise,
            _ => panic!("{e:?}"),
        })
        .collect();
    // in firing order: 2 s, 6 s, 8 s
    assert_eq!(noise[0].noise.x_per_m, 0.2);
    assert_eq!(noise[0].bias_x, -0.1, "kept from [odometry]");
    assert_eq!(noise[1].noise.x_per_m, 0.2, "kept from the event before");
    assert!((noise[1].bias_theta_rps - 3f64.to_radians()).abs() < 1e-15);
    assert_eq!(
        noise[2],
        OdometryNoise::default(),
        "a preset replaces everything"
    );
}

#[test]
fn penalty_and_odometry_events_convert() {
    let s = ok(&format!(
        "{MINIMAL}[[events]]\nat_s = 1\nkind = \"penalty\"\nduration_s = 5\nside = \"right\"\nx_m = -1.0\n\
         [[events]]\nat_s = 2\nkind = \"penalty\"\nduration_s = 2.5\nannounced = true\n"
    ));
    assert!(matches!(
        s.world.events[0].event,
        Event::Penalty { duration_s, side: Some(field::Side::Right), x_m: Some(x), announced: false } if duration_s == 5.0 && x == -1.0
    ));
    assert!(matches!(
        s.world.events[1].event,
        Event::Penalty {
            side: None,
            x_m: None,
            announced: true,
            ..
        }
    ));
}
