//! Scenario files (TOML): parsing, validation, and conversion into a world configuration
//! and the robot side's configuration. The format is documented key by key in
//! `docs/scenarios.md`; every error names the file, the line and the key.

mod check;
mod components;
mod doc;
mod raw;
#[cfg(test)]
mod tests;
mod vary;

use behavior::{ControllerConfig, HeadScan, Tour, Waypoint};
use camera::{CameraError, CameraPreset, SensorControls};
use check::{Hi, Lo, fmt_num, num, opt, opt_deg, overlap, placement};
pub(crate) use components::frames_refusal;
pub use components::{OverrideError, check_frames, check_overrides, component_params};
use doc::{Doc, Issue, join};
use field::{FieldError, FieldMap, Material, ParamValue, Params, Pose2, RobotSpec};
use glam::DVec2;
use raw::*;
use render::Clutter;
use render::{Lighting, SensorNoise};
use serde::Serialize;
use serde::de::{Deserialize, DeserializeOwned};
use sim::{Event, KidnapTarget, OdometryNoise, OracleConfig, OtherRobot, TimedEvent, WorldConfig};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml::Spanned;
use toml::de::{DeTable, DeValue, ValueDeserializer};
pub use vary::{
    DegRange, Drawn, DrawnEvent, DrawnKick, DrawnOccluder, DrawnOther, DrawnPoint, DrawnPose,
    MAX_DRAWS, Vary, VaryError,
};

/// How the robot's controller is fed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlMode {
    /// The controller walks the tour on the localizer's estimate.
    ClosedLoop,
    /// The controller walks the tour on ground truth: every localizer sees the same stream.
    Scripted,
}

impl ControlMode {
    /// Name as written in files.
    pub fn name(self) -> &'static str {
        match self {
            ControlMode::ClosedLoop => "closed-loop",
            ControlMode::Scripted => "scripted",
        }
    }
}

/// A loaded, validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name: the file stem (`kidnap-one`).
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// One line on what it tests.
    pub description: String,
    /// The world.
    pub world: WorldConfig,
    /// Control mode.
    pub control: ControlMode,
    /// The tour of the robot under test.
    pub tour: Tour,
    /// Controller settings.
    pub controller: ControllerConfig,
    /// Head motion.
    pub head: HeadScan,
    /// Oracle detector settings.
    pub oracle: OracleConfig,
    /// Parameters per localizer name (`[localizer.mcl]` tables).
    pub localizer_params: BTreeMap<String, Params>,
    /// Parameters per detector name (`[detector.scanlines]` tables).
    pub detector_params: BTreeMap<String, Params>,
    /// SHA-256 (hex) of the file's bytes: part of a run's configuration hash.
    pub file_sha256: String,
    /// The line of the file's `render` key, if it has one (for the refusal of a detector
    /// that needs frames in a scenario that renders none: [`check_frames`]).
    pub render_line: Option<usize>,
    /// `[vary]`: what varies per seed ([`Scenario::for_seed`] draws it).
    pub vary: Vary,
    /// The values drawn for one seed: `Some` in the scenario [`Scenario::for_seed`]
    /// returns when something varies, `None` in the written one.
    pub drawn: Option<Drawn>,
    /// What the localizers are told of the start pose (`[start] announced`).
    pub announced: Announced,
    /// Percept latency (`[sensor] latency_ms`), milliseconds: the percepts of a capture
    /// reach the localizers [`Scenario::latency_frames`] frames later.
    pub latency_ms: f64,
}

/// What the localizers are told of the start pose (`[start] announced`), as
/// [`robot::RobotSetup::start`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Announced {
    /// The true start pose (under `[vary]` the drawn one): `announced = true`, the default.
    Truth,
    /// Nothing (`announced = false`): each localizer starts from its own prior (global
    /// localization, or the centre spot for a tracker that needs one).
    Nothing,
    /// This pose, whatever the truth (`announced = { x_m, y_m, theta_deg }`): a wrong
    /// announcement, or a placement error when `[vary]` moves the true start.
    Pose(Pose2),
}

/// The largest `[sensor] latency_ms`.
pub const MAX_LATENCY_MS: f64 = 500.0;

impl Scenario {
    /// By how many frames the percepts of a capture are late: the percepts captured at
    /// `t` reach the localizers with the first frame at or after `t + latency_ms`, that
    /// is ⌈`latency_ms` · `frame_rate_hz` / 1000⌉ frames later (0: with their own frame),
    /// rounded up with a tolerance of 10⁻⁹ frame so that a latency of exactly k frame
    /// periods is k frames.
    pub fn latency_frames(&self) -> u64 {
        let f = self.latency_ms * self.world.frame_rate_hz / 1000.0;
        (f - 1e-9).ceil().max(0.0) as u64
    }

    /// The start pose announced to the localizers ([`robot::RobotSetup::start`]).
    pub fn announced_start(&self) -> Option<Pose2> {
        match self.announced {
            Announced::Truth => Some(self.world.start),
            Announced::Nothing => None,
            Announced::Pose(p) => Some(p),
        }
    }
}

/// A scenario that could not be loaded. Displays as `path:line: key `k`: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct ScenarioError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// Dotted key path (`events[2].to`), when known.
    pub key: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl ScenarioError {
    fn render(&self) -> String {
        let mut s = self.path.display().to_string();
        if let Some(l) = self.line {
            s.push_str(&format!(":{l}"));
        }
        s.push_str(": ");
        if let Some(k) = &self.key {
            s.push_str(&format!("key `{k}`: "));
        }
        s.push_str(&self.message);
        s
    }
}

/// The event kinds, as written in files.
pub const EVENT_KINDS: [&str; 11] = [
    "kidnap",
    "lighting",
    "push",
    "fall",
    "blur",
    "occluder",
    "exposure",
    "penalty",
    "odometry",
    "kick",
    "drop_frames",
];

/// The control modes, as written in files.
pub const CONTROL_MODES: [&str; 2] = ["scripted", "closed-loop"];

/// The head patterns, as written in files.
pub const HEAD_PATTERNS: [&str; 2] = ["sweep", "fixed"];

/// The field preset used when a file names none.
pub const DEFAULT_FIELD: &str = "four-legged-2007";

/// Ball deceleration when a file sets none, m/s².
pub const DEFAULT_BALL_ROLLING_DECEL_MPS2: f64 = 0.3;

/// Walking speed of another robot when its table sets none, m/s.
pub const DEFAULT_OTHER_SPEED_MPS: f64 = 0.15;

/// The robot preset that goes with a field preset (the league's robot of that year).
pub fn default_robot(field: &str) -> &'static str {
    match field {
        "spl-2008" => "nao-v3",
        "spl-2020" => "nao-v6",
        _ => "aibo-ers7",
    }
}

/// Loads and validates a scenario file: a regular file of at most
/// [`crate::input::MAX_INPUT_BYTES`] (1 MiB), UTF-8.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let fail = |line: Option<usize>, message: String| ScenarioError {
        path: path.to_path_buf(),
        line,
        key: None,
        message,
    };
    use crate::input::{MAX_INPUT_BYTES, ReadError, read_regular};
    let bytes = read_regular(path, MAX_INPUT_BYTES).map_err(|e| match e {
        ReadError::Directory => fail(
            None,
            "is a directory: expected a scenario file (`.toml`)".to_string(),
        ),
        ReadError::NotRegular(kind) => fail(
            None,
            format!("is {kind}, not a regular file: scenario files are regular files"),
        ),
        e => fail(None, e.to_string()),
    })?;
    let text = std::str::from_utf8(&bytes).map_err(|e| {
        let at = e.valid_up_to();
        let line = doc::line_of_bytes(&bytes, at);
        fail(
            Some(line),
            format!("the file is not valid UTF-8 (first invalid byte at offset {at}): scenario files are UTF-8 text"),
        )
    })?;
    load_str(text, path)
}

/// Parses and validates scenario text as if read from `path` (which names the scenario and
/// appears in errors; it is not read).
pub fn load_str(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
    let doc = Doc::parse(text, path)?;
    tables_not_arrays(&doc)?;
    pairs(&doc)?;
    let raw = RawScenario::deserialize(toml::de::Deserializer::from(doc.tree.clone()))
        .map_err(|e| doc.de_error(&e, "", ""))?;
    build(&doc, raw)
}

/// The top-level keys that are one table: written as `[[start]]` (an array of tables),
/// serde would read the struct from the array and blame its first element ("expected a
/// number").
const TABLE_KEYS: [&str; 13] = [
    "start",
    "tour",
    "controller",
    "head",
    "odometry",
    "lighting",
    "sensor",
    "ball",
    "oracle",
    "vary",
    "field_overrides",
    "camera_overrides",
    "localizer",
];

fn tables_not_arrays(doc: &Doc<'_>) -> Result<(), ScenarioError> {
    for k in TABLE_KEYS {
        if let Some(v) = doc.value(k)
            && let DeValue::Array(_) = v.get_ref()
        {
            return Err(doc.error(Issue::new(
                k,
                format!(
                    "wrong type: array, expected a table: write `[{k}]` (one table), not \
                     `[[{k}]]` or `{k} = [ ... ]`"
                ),
            )));
        }
    }
    Ok(())
}

/// The `[x, y]` pairs (and `[lo, hi]` ranges) a file writes, with exactly two elements:
/// serde reads a fixed-size array from a longer one and drops the rest (a 3-element
/// `from_m` was silently truncated while a 1-element `to_m` was refused).
fn pairs(doc: &Doc<'_>) -> Result<(), ScenarioError> {
    let mut keys: Vec<String> = ["start_theta_deg", "kidnap_theta_deg", "others_theta_deg"]
        .iter()
        .map(|k| format!("vary.{k}"))
        .collect();
    for list in ["events", "field_overrides.clutter"] {
        let count = match doc.value(list).map(|v| v.get_ref()) {
            Some(DeValue::Array(a)) => a.len(),
            _ => 0,
        };
        for i in 0..count {
            for end in ["from_m", "to_m"] {
                keys.push(format!("{list}[{i}].{end}"));
            }
        }
    }
    for key in keys {
        if let Some(v) = doc.value(&key)
            && let DeValue::Array(a) = v.get_ref()
            && a.len() != 2
        {
            let leaf = check::leaf(&key);
            let what = if leaf.ends_with("_deg") {
                "[lo, hi]"
            } else {
                "[x, y] (metres)"
            };
            return Err(doc.error(Issue::new(
                key.clone(),
                format!(
                    "`{leaf}` has {} element{}: allowed exactly two numbers {what}",
                    a.len(),
                    if a.len() == 1 { "" } else { "s" }
                ),
            )));
        }
    }
    Ok(())
}

/// Converts an [`Issue`] into an error with its line.
trait At<T> {
    fn at(self, doc: &Doc<'_>) -> Result<T, ScenarioError>;
}

impl<T> At<T> for Result<T, Issue> {
    fn at(self, doc: &Doc<'_>) -> Result<T, ScenarioError> {
        self.map_err(|i| doc.error(i))
    }
}

fn deg(key: &str, v: f64) -> Result<f64, Issue> {
    num(key, v, Lo::Any, Hi::Any).map(f64::to_radians)
}

fn pose(key: &str, p: &RawPose) -> Result<Pose2, Issue> {
    let x = num(&join(key, "x_m"), p.x_m, Lo::Any, Hi::Any)?;
    let y = num(&join(key, "y_m"), p.y_m, Lo::Any, Hi::Any)?;
    let t = deg(&join(key, "theta_deg"), p.theta_deg)?;
    Ok(Pose2::new(x, y, t))
}

fn point(key: &str, x: f64, y: f64) -> Result<DVec2, Issue> {
    Ok(DVec2::new(
        num(&join(key, "x_m"), x, Lo::Any, Hi::Any)?,
        num(&join(key, "y_m"), y, Lo::Any, Hi::Any)?,
    ))
}

fn unknown_name(kind: &str, name: &str, known: &[&str]) -> String {
    format!(
        "unknown {kind} `{name}`: known {kind}s are {}",
        known.join(", ")
    )
}

/// The whole conversion, in file order.
fn build(doc: &Doc<'_>, raw: RawScenario) -> Result<Scenario, ScenarioError> {
    // presets and their overrides
    let field_name = raw.field.as_deref().unwrap_or(DEFAULT_FIELD);
    let field = FieldMap::preset(field_name)
        .map_err(|_| {
            Issue::new(
                "field",
                unknown_name("field preset", field_name, &FieldMap::PRESETS),
            )
        })
        .at(doc)?;
    // `clutter` is written among the field overrides (the file format predates the split)
    // but belongs to the world, not to the map a robot gets
    let field: FieldMap = with_overrides(doc, "field_overrides", &field, &["clutter"])?;
    let clutter = build_clutter(doc)?;
    field
        .validate()
        .map_err(|e| match e {
            FieldError::Invalid {
                key,
                value,
                allowed,
                ..
            } => override_issue(doc, "field_overrides", key, value, &allowed),
            other => Issue::new("field", other.to_string()),
        })
        .at(doc)?;
    check::beacons(&field).at(doc)?;
    check::clutter(&clutter).at(doc)?;
    let robot_name = raw
        .robot
        .clone()
        .unwrap_or_else(|| default_robot(field_name).to_string());
    let robot = RobotSpec::preset(&robot_name)
        .map_err(|_| {
            Issue::new(
                "robot",
                unknown_name("robot preset", &robot_name, &RobotSpec::PRESETS),
            )
        })
        .at(doc)?;
    let camera_name = raw.camera.clone().unwrap_or_else(|| robot.camera.clone());
    let camera = CameraPreset::preset(&camera_name)
        .map_err(|_| {
            Issue::new(
                "camera",
                unknown_name("camera preset", &camera_name, &CameraPreset::PRESETS),
            )
        })
        .at(doc)?;
    let camera: CameraPreset = with_overrides(doc, "camera_overrides", &camera, &[])?;
    camera
        .validate()
        .map_err(|e| match e {
            CameraError::Invalid {
                key,
                value,
                allowed,
                ..
            } => override_issue(doc, "camera_overrides", key, value, allowed),
            other => Issue::new("camera", other.to_string()),
        })
        .at(doc)?;

    // timing
    let duration_s = num("duration_s", raw.duration_s, Lo::Gt(0.0), Hi::Le(86400.0)).at(doc)?;
    let frame_rate_hz = opt(
        "frame_rate_hz",
        raw.frame_rate_hz,
        camera.fps,
        Lo::Gt(0.0),
        Hi::Le(1000.0),
    )
    .at(doc)?;
    let frames = (duration_s * frame_rate_hz).round() as u64;
    if frames == 0 {
        // blame the rate when the file sets it (1e-300 Hz is the odd one out, not 30 s)
        let issue = if raw.frame_rate_hz.is_some() {
            Issue::new(
                "frame_rate_hz",
                format!(
                    "frame_rate_hz = {} gives no frame in duration_s = {} s: allowed \
                     frame_rate_hz >= {} (half a frame in the run), or a longer duration_s",
                    check::show(frame_rate_hz),
                    check::show(duration_s),
                    fmt_num(0.5 / duration_s)
                ),
            )
        } else {
            Issue::new(
                "duration_s",
                format!(
                    "duration_s = {} gives no frame at {} Hz: allowed duration_s >= {} \
                     (half a frame)",
                    check::show(duration_s),
                    check::show(frame_rate_hz),
                    fmt_num(0.5 / frame_rate_hz)
                ),
            )
        };
        return Err(doc.error(issue));
    }
    let substeps = match raw.substeps {
        None => WorldConfig::default_substeps(frame_rate_hz),
        Some(n) if (1..=1000).contains(&n) => n as u32,
        Some(n) => {
            return Err(doc.error(Issue::new(
                "substeps",
                format!("substeps = {n} is out of range: allowed 1 <= substeps <= 1000"),
            )));
        }
    };
    let control = match raw.control.as_deref() {
        None | Some("scripted") => ControlMode::Scripted,
        Some("closed-loop") => ControlMode::ClosedLoop,
        Some(other) => {
            return Err(doc.error(Issue::new(
                "control",
                format!(
                    "unknown control mode `{other}`: allowed {}",
                    CONTROL_MODES.join(", ")
                ),
            )));
        }
    };

    // the robot under test
    let start = pose("start", &raw.start.pose()).at(doc)?;
    placement(&field, &robot, "start", "the start pose", &start).at(doc)?;
    let announced = build_announced(doc, &field)?;
    let tour = build_tour(&field, &raw.tour).at(doc)?;
    let controller = build_controller(&raw.controller).at(doc)?;
    let head = build_head(doc, &robot)?;
    let odometry = build_odometry(&raw.odometry).at(doc)?;
    let lighting = build_lighting("lighting", &raw.lighting, &Lighting::default()).at(doc)?;
    let (sensor, sensor_noise, head_encoder_sigma_rad) = build_sensor(&raw.sensor).at(doc)?;
    let drop_rate = declared(
        "sensor",
        &sim::config::drop_rate_key(),
        raw.sensor.drop_rate,
        0.0,
    )
    .at(doc)?;
    let latency_ms = opt(
        "sensor.latency_ms",
        raw.sensor.latency_ms,
        0.0,
        Lo::Ge(0.0),
        Hi::Le(MAX_LATENCY_MS),
    )
    .at(doc)?;
    let (ball, ball_rolling_decel_mps2) = match &raw.ball {
        None => (None, DEFAULT_BALL_ROLLING_DECEL_MPS2),
        Some(b) => {
            let p = point("ball", b.x_m, b.y_m).at(doc)?;
            check::on_carpet(&field, "ball", "the ball", p).at(doc)?;
            let d = opt(
                "ball.rolling_decel_mps2",
                b.rolling_decel_mps2,
                DEFAULT_BALL_ROLLING_DECEL_MPS2,
                Lo::Ge(0.0),
                Hi::Le(10.0),
            )
            .at(doc)?;
            (Some(p), d)
        }
    };
    let oracle = build_oracle(&raw.oracle).at(doc)?;
    let vary = build_vary(&raw.vary).at(doc)?;
    let others = build_others(&field, &robot, &start, &raw.others).at(doc)?;
    let events = build_events(
        doc,
        &field,
        &robot,
        ball.is_some(),
        &lighting,
        &odometry,
        duration_s,
        frame_rate_hz,
    )?;
    let localizer_params =
        build_params("localizer", &raw.localizer, &localization::names()).at(doc)?;
    let detector_params =
        build_params("detector", &raw.detector, &crate::detector::names()).at(doc)?;

    let world = WorldConfig {
        field,
        clutter,
        robot,
        camera,
        frame_rate_hz,
        substeps,
        frames,
        start,
        odometry,
        others,
        ball,
        ball_rolling_decel_mps2,
        lighting,
        sensor,
        sensor_noise,
        head_encoder_sigma_rad,
        drop_rate,
        render: raw.render,
        events,
    };
    let scenario = Scenario {
        name: doc
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        path: doc.path.to_path_buf(),
        description: raw.description,
        world,
        control,
        tour,
        controller,
        head,
        oracle,
        localizer_params,
        detector_params,
        file_sha256: crate::sha256::hex(doc.text.as_bytes()),
        render_line: doc
            .value("render")
            .and_then(|_| doc.span_of("render"))
            .map(|s| doc::line_of(doc.text, s.start)),
        vary,
        drawn: None,
        announced,
        latency_ms,
    };
    // a region where nothing valid can be drawn is an input error, not a failed run
    if let Err(e) = scenario.for_seed(0, crate::boundary::world_root(0)) {
        let mut err = vary::as_scenario_error(&scenario, e);
        err.line = doc.span_of("vary").map(|s| doc::line_of(doc.text, s.start));
        return Err(err);
    }
    // every component table is handed to its component now, not when a run starts
    components::check_tables(doc, &scenario)?;
    Ok(scenario)
}

/// `[start] announced`: `true` (the default), `false`, or a pose table on the carpet.
fn build_announced(doc: &Doc<'_>, field: &FieldMap) -> Result<Announced, ScenarioError> {
    const KEY: &str = "start.announced";
    let Some(v) = doc.value(KEY) else {
        return Ok(Announced::Truth);
    };
    match v.get_ref() {
        DeValue::Boolean(true) => Ok(Announced::Truth),
        DeValue::Boolean(false) => Ok(Announced::Nothing),
        DeValue::Table(_) => {
            let raw = RawPose::deserialize(ValueDeserializer::from(v.clone()))
                .map_err(|e| doc.de_error(&e, KEY, "an announced pose"))?;
            let p = pose(KEY, &raw).at(doc)?;
            check::on_carpet(field, KEY, "the announced start pose", p.position()).at(doc)?;
            Ok(Announced::Pose(p))
        }
        other => Err(doc.error(Issue::new(
            KEY,
            format!(
                "wrong type: {}, expected true (the true start pose is announced), false \
                 (none is) or a pose table {{ x_m, y_m, theta_deg }} (this pose is)",
                other.type_str()
            ),
        ))),
    }
}

/// A preset's validation error, blamed on the override key when the file sets it, else on
/// the override table (the preset's own value clashes with an overridden one).
fn override_issue(doc: &Doc<'_>, table: &str, key: &str, value: f64, allowed: &str) -> Issue {
    let path = join(table, key);
    let path = if doc.value(&path).is_some() {
        path
    } else {
        table.to_string()
    };
    Issue::new(
        path,
        format!(
            "{key} = {} is out of range: allowed {allowed}",
            fmt_num(value)
        ),
    )
}

/// Merges `[table]` over the preset (tables merge key by key, other values replace) and
/// deserialises the result, refusing unknown keys; errors point into the file.
/// `[field_overrides] clutter`: the world's clutter panels (empty when absent).
fn build_clutter(doc: &Doc<'_>) -> Result<Vec<Clutter>, ScenarioError> {
    const KEY: &str = "field_overrides.clutter";
    match doc.value(KEY) {
        None => Ok(Vec::new()),
        Some(v) => Vec::<Clutter>::deserialize(ValueDeserializer::from(v.clone()))
            .map_err(|e| doc.de_error(&e, KEY, &format!("`{KEY}`"))),
    }
}

/// `preset` with the scenario's `[table]` merged over it; keys in `skip` are left out
/// (read elsewhere).
fn with_overrides<T: Serialize + DeserializeOwned + Clone>(
    doc: &Doc<'_>,
    table: &str,
    preset: &T,
    skip: &[&str],
) -> Result<T, ScenarioError> {
    let Some(over) = doc.value(table) else {
        return Ok(preset.clone());
    };
    let DeValue::Table(over_table) = over.get_ref() else {
        return Err(doc.error(Issue::new(
            table,
            format!("wrong type: `{table}` must be a table of preset keys and their values"),
        )));
    };
    if over_table.get("name").is_some() {
        return Err(doc.error(Issue::new(
            join(table, "name"),
            "the preset's name cannot be overridden: choose the preset with `field` / `camera`",
        )));
    }
    let preset_text = toml::to_string(preset).expect("presets serialise to TOML");
    let base = DeTable::parse(&preset_text).expect("serialised presets parse");
    let mut merged = base.into_inner();
    let mut over_table = over_table.clone();
    for k in skip {
        over_table.remove(*k);
    }
    merge(&mut merged, &over_table);
    let value = Spanned::new(over.span(), DeValue::Table(merged));
    T::deserialize(ValueDeserializer::from(value))
        .map_err(|e| doc.de_error(&e, table, &format!("`{table}`")))
}

fn merge<'i>(base: &mut DeTable<'i>, over: &DeTable<'i>) {
    for (k, v) in over.iter() {
        let key: &str = k.get_ref();
        if let (Some(b), DeValue::Table(ot)) = (base.get_mut(key), v.get_ref())
            && let DeValue::Table(bt) = b.get_mut()
        {
            merge(bt, ot);
            let inner = std::mem::replace(b.get_mut(), DeValue::Boolean(false));
            *b = Spanned::new(v.span(), inner);
            continue;
        }
        base.remove(key);
        base.insert(k.clone(), v.clone());
    }
}

fn build_tour(field: &FieldMap, t: &RawTour) -> Result<Tour, Issue> {
    if t.waypoints.is_empty() {
        return Err(Issue::new(
            "tour.waypoints",
            "the tour is empty: allowed at least one waypoint, e.g. \
             waypoints = [ { x_m = 1.0, y_m = 0.5 } ]",
        ));
    }
    let mut waypoints = Vec::with_capacity(t.waypoints.len());
    for (i, w) in t.waypoints.iter().enumerate() {
        let key = format!("tour.waypoints[{i}]");
        let p = point(&key, w.x_m, w.y_m)?;
        check::on_carpet(field, &key, &format!("waypoint {i}"), p)?;
        let heading_rad = match w.theta_deg {
            None => None,
            Some(t) => Some(field::wrap_angle(deg(&join(&key, "theta_deg"), t)?)),
        };
        waypoints.push(Waypoint {
            position: p,
            heading_rad,
        });
    }
    Ok(Tour {
        waypoints,
        looping: t.looping,
    })
}

fn build_controller(c: &RawController) -> Result<ControllerConfig, Issue> {
    let d = ControllerConfig::default();
    let k = |name: &str| join("controller", name);
    Ok(ControllerConfig {
        speed_mps: opt(
            &k("speed_mps"),
            c.speed_mps,
            d.speed_mps,
            Lo::Gt(0.0),
            Hi::Le(2.0),
        )?,
        turn_gain: opt(
            &k("turn_gain_per_s"),
            c.turn_gain_per_s,
            d.turn_gain,
            Lo::Gt(0.0),
            Hi::Le(50.0),
        )?,
        max_turn_rps: opt_deg(
            &k("max_turn_deg_per_s"),
            c.max_turn_deg_per_s,
            d.max_turn_rps,
            Lo::Gt(0.0),
            Hi::Le(720.0),
        )?,
        reach_m: opt(
            &k("reach_m"),
            c.reach_m,
            d.reach_m,
            Lo::Gt(0.0),
            Hi::Le(1.0),
        )?,
        heading_tol_rad: opt_deg(
            &k("heading_tol_deg"),
            c.heading_tol_deg,
            d.heading_tol_rad,
            Lo::Gt(0.0),
            Hi::Le(180.0),
        )?,
        turn_in_place_rad: opt_deg(
            &k("turn_in_place_deg"),
            c.turn_in_place_deg,
            d.turn_in_place_rad,
            Lo::Gt(0.0),
            Hi::Le(180.0),
        )?,
    })
}

/// Default sweep: ±60° over 4 s, head level.
pub const DEFAULT_HEAD_YAW_AMPLITUDE_DEG: f64 = 60.0;
/// Default sweep period, seconds.
pub const DEFAULT_HEAD_PERIOD_S: f64 = 4.0;

fn build_head(doc: &Doc<'_>, robot: &RobotSpec) -> Result<HeadScan, ScenarioError> {
    // ranges in whole-ish degrees: the presets' `90f64.to_radians()` back in degrees is
    // 90.00000000000001, and `yaw_amplitude_deg = 90` must pass
    let to_deg = |r: f64| (r.to_degrees() * 1e9).round() / 1e9;
    let [ylo, yhi] = robot.head_yaw_range_rad.map(to_deg);
    let [plo, phi] = robot.head_pitch_range_rad.map(to_deg);
    let pitch = |v: Option<f64>| {
        let key = "head.pitch_deg";
        let p = opt(key, v, 0.0, Lo::Ge(plo), Hi::Le(phi)).map_err(|mut i| {
            i.message.push_str(&format!(
                " ({}'s head pitch range, positive = down)",
                robot.name
            ));
            i
        })?;
        Ok::<f64, Issue>(p.to_radians())
    };
    let Some(value) = doc.value("head") else {
        return Ok(HeadScan::Sweep {
            yaw_amplitude_rad: DEFAULT_HEAD_YAW_AMPLITUDE_DEG.to_radians(),
            period_s: DEFAULT_HEAD_PERIOD_S,
            pitch_rad: 0.0,
        });
    };
    let pattern = tag(doc, "head", value, "pattern", &HEAD_PATTERNS, false)?;
    let de = ValueDeserializer::from(value.clone());
    match pattern.as_deref().unwrap_or("sweep") {
        "fixed" => {
            let h = RawHeadFixed::deserialize(de)
                .map_err(|e| doc.de_error(&e, "head", "a `fixed` head"))?;
            let yaw = opt("head.yaw_deg", h.yaw_deg, 0.0, Lo::Ge(ylo), Hi::Le(yhi))
                .map_err(|mut i| {
                    i.message
                        .push_str(&format!(" ({}'s head yaw range)", robot.name));
                    i
                })
                .at(doc)?;
            Ok(HeadScan::Fixed {
                yaw_rad: yaw.to_radians(),
                pitch_rad: pitch(h.pitch_deg).at(doc)?,
            })
        }
        _ => {
            let h = RawHeadSweep::deserialize(de)
                .map_err(|e| doc.de_error(&e, "head", "a `sweep` head"))?;
            let max_amp = (-ylo).min(yhi);
            let amp = opt(
                "head.yaw_amplitude_deg",
                h.yaw_amplitude_deg,
                DEFAULT_HEAD_YAW_AMPLITUDE_DEG,
                Lo::Ge(0.0),
                Hi::Le(max_amp),
            )
            .map_err(|mut i| {
                i.message
                    .push_str(&format!(" ({}'s head yaw range)", robot.name));
                i
            })
            .at(doc)?;
            Ok(HeadScan::Sweep {
                yaw_amplitude_rad: amp.to_radians(),
                period_s: opt(
                    "head.period_s",
                    h.period_s,
                    DEFAULT_HEAD_PERIOD_S,
                    Lo::Gt(0.0),
                    Hi::Le(600.0),
                )
                .at(doc)?,
                pitch_rad: pitch(h.pitch_deg).at(doc)?,
            })
        }
    }
}

/// Reads a tag (`pattern`, `kind`) from a table in the tree: `Ok(None)` when absent and
/// optional; errors name the allowed values.
fn tag(
    doc: &Doc<'_>,
    key: &str,
    value: &Spanned<DeValue<'_>>,
    tag_key: &str,
    allowed: &[&str],
    required: bool,
) -> Result<Option<String>, ScenarioError> {
    let DeValue::Table(t) = value.get_ref() else {
        return Err(doc.error(Issue::new(
            key,
            format!("wrong type: `{key}` must be a table"),
        )));
    };
    let tk = join(key, tag_key);
    match t.get(tag_key).map(|v| v.get_ref()) {
        None if required => Err(doc.error(Issue::new(
            tk,
            format!(
                "missing required key `{tag_key}`: allowed {}",
                allowed.join(", ")
            ),
        ))),
        None => Ok(None),
        Some(DeValue::String(s)) if allowed.contains(&s.as_ref()) => Ok(Some(s.to_string())),
        Some(DeValue::String(s)) => Err(doc.error(Issue::new(
            tk,
            format!("unknown {tag_key} `{s}`: allowed {}", allowed.join(", ")),
        ))),
        Some(other) => Err(doc.error(Issue::new(
            tk,
            format!(
                "wrong type: {}, expected a string: one of {}",
                other.type_str(),
                allowed.join(", ")
            ),
        ))),
    }
}

fn build_odometry(o: &RawOdometry) -> Result<OdometryNoise, Issue> {
    odometry_over("odometry", o, &OdometryNoise::default())
}

/// `[odometry]`'s keys read at `table` (`odometry`, `events[3]`) over `base`: a `preset`
/// replaces `base`, then every key set replaces its value.
fn odometry_over(
    table: &str,
    o: &RawOdometry,
    base: &OdometryNoise,
) -> Result<OdometryNoise, Issue> {
    let d = match o.preset.as_deref() {
        None => *base,
        Some("default") => OdometryNoise::default(),
        Some("none") => OdometryNoise::none(),
        Some(other) => {
            return Err(Issue::new(
                join(table, "preset"),
                format!("unknown odometry preset `{other}`: allowed default, none"),
            ));
        }
    };
    // one declaration per key (`sim::odometry::keys`), which the world checks too
    let mut v = d.values();
    for ((decl, raw), out) in sim::odometry::keys().iter().zip(o.values()).zip(&mut v) {
        let key = join(table, decl.key);
        let (lo, hi) = (Lo::Ge(decl.min), Hi::Le(decl.max));
        *out = if decl.is_angle() {
            opt_deg(&key, raw, *out, lo, hi)?
        } else {
            opt(&key, raw, *out, lo, hi)?
        };
    }
    let [x, y, t, tm, xf, yf, tf, bias_x, bias_y, bias_theta_rps] = v;
    Ok(OdometryNoise {
        noise: field::MotionNoise {
            x_per_m: x,
            y_per_m: y,
            theta_per_rad: t,
            theta_rad_per_m: tm,
            x_floor_m: xf,
            y_floor_m: yf,
            theta_floor_rad: tf,
        },
        bias_x,
        bias_y,
        bias_theta_rps,
    })
}

/// A value checked against its declaration (`sim::config::lighting_keys` and the like:
/// the world's table), or the default when unset.
fn declared(
    table: &str,
    d: &field::params::Real,
    v: Option<f64>,
    default: f64,
) -> Result<f64, Issue> {
    let lo = if d.min_exclusive {
        Lo::Gt(d.min)
    } else {
        Lo::Ge(d.min)
    };
    opt(&join(table, d.key), v, default, lo, Hi::Le(d.max))
}

/// Lighting keys over `base` (`[lighting]` over the default; an event's over the lighting
/// before it).
fn build_lighting(table: &str, l: &RawLighting, base: &Lighting) -> Result<Lighting, Issue> {
    let k = |name: &str| join(table, name);
    let [il, ct, gr] = sim::config::lighting_keys();
    Ok(Lighting {
        illuminance: declared(table, &il, l.illuminance, base.illuminance)?,
        colour_temperature_k: declared(
            table,
            &ct,
            l.colour_temperature_k,
            base.colour_temperature_k,
        )?,
        gradient: declared(table, &gr, l.gradient, base.gradient)?,
        gradient_direction_rad: match l.gradient_direction_deg {
            None => base.gradient_direction_rad,
            Some(v) => field::wrap_angle(deg(&k("gradient_direction_deg"), v)?),
        },
    })
}

/// `[sensor]`: the start controls the robot may change later (exposure, gain) and the
/// world's noise (read, shot), which only the scenario sets.
fn build_sensor(s: &RawSensor) -> Result<(SensorControls, SensorNoise, f64), Issue> {
    let d = SensorControls::default();
    let n = SensorNoise::default();
    let [ex, ga, rn, sn] = sim::config::sensor_keys();
    let controls = SensorControls {
        exposure_ms: declared("sensor", &ex, s.exposure_ms, d.exposure_ms)?,
        gain: declared("sensor", &ga, s.gain, d.gain)?,
    };
    let noise = SensorNoise {
        read_noise: declared("sensor", &rn, s.read_noise, n.read_noise)?,
        shot_noise: declared("sensor", &sn, s.shot_noise, n.shot_noise)?,
    };
    let enc = sim::config::head_encoder_key();
    let encoder_deg = declared("sensor", &enc, s.head_encoder_sigma_deg, enc.default)?;
    Ok((controls, noise, encoder_deg.to_radians()))
}

fn build_oracle(o: &RawOracle) -> Result<OracleConfig, Issue> {
    let d = OracleConfig::default();
    // one declaration per key (`sim::oracle::keys`), as `fieldsim params oracle` shows
    let keys = sim::oracle::keys();
    let real = |name: &str, v: Option<f64>, default: f64| -> Result<f64, Issue> {
        let Some(field::params::Decl::Real(decl)) = keys.iter().find(|k| k.key() == name) else {
            unreachable!("`{name}` is declared in sim::oracle::keys")
        };
        let lo = if decl.min_exclusive {
            Lo::Gt(decl.min)
        } else {
            Lo::Ge(decl.min)
        };
        let key = join("oracle", name);
        if decl.is_angle() {
            opt_deg(&key, v, default, lo, Hi::Le(decl.max))
        } else {
            opt(&key, v, default, lo, Hi::Le(decl.max))
        }
    };
    Ok(OracleConfig {
        range_sigma_rel: real("range_sigma_rel", o.range_sigma_rel, d.range_sigma_rel)?,
        range_sigma_m: real("range_sigma_m", o.range_sigma_m, d.range_sigma_m)?,
        bearing_sigma_rad: real(
            "bearing_sigma_deg",
            o.bearing_sigma_deg,
            d.bearing_sigma_rad,
        )?,
        dropout: real("dropout", o.dropout, d.dropout)?,
        false_positive: real("false_positive", o.false_positive, d.false_positive)?,
        max_range_m: real("max_range_m", o.max_range_m, d.max_range_m)?,
        use_fov: o.use_fov.unwrap_or(d.use_fov),
        use_occlusion: o.use_occlusion.unwrap_or(d.use_occlusion),
        report_ball: o.report_ball.unwrap_or(d.report_ball),
    })
}

fn build_others(
    field: &FieldMap,
    robot: &RobotSpec,
    start: &Pose2,
    raw: &[RawOther],
) -> Result<Vec<OtherRobot>, Issue> {
    let mut out: Vec<OtherRobot> = Vec::with_capacity(raw.len());
    let own = check::footprint(robot, start);
    for (i, o) in raw.iter().enumerate() {
        let key = format!("others[{i}]");
        let name = o.name.clone().unwrap_or_else(|| format!("other-{}", i + 1));
        if let Some(j) = out.iter().position(|p| p.name == name) {
            return Err(Issue::new(
                join(&key, "name"),
                format!("name `{name}` is already used by others[{j}]: names must be unique"),
            ));
        }
        let spec_name = o.robot.clone().unwrap_or_else(|| robot.name.clone());
        let spec = RobotSpec::preset(&spec_name).map_err(|_| {
            Issue::new(
                join(&key, "robot"),
                unknown_name("robot preset", &spec_name, &RobotSpec::PRESETS),
            )
        })?;
        let skey = join(&key, "start");
        let p = pose(&skey, &o.start)?;
        placement(field, &spec, &skey, &format!("{name}'s start pose"), &p)?;
        let shape = check::footprint(&spec, &p);
        if overlap(&shape, &own) {
            return Err(Issue::new(
                skey,
                format!(
                    "{name}'s start pose ({}, {}) overlaps the robot under test at ({}, {}): \
                     allowed start poses keep the footprints apart",
                    fmt_num(p.x),
                    fmt_num(p.y),
                    fmt_num(start.x),
                    fmt_num(start.y)
                ),
            ));
        }
        for (j, q) in out.iter().enumerate() {
            if overlap(&shape, &check::footprint(&q.spec, &q.start)) {
                return Err(Issue::new(
                    skey,
                    format!(
                        "{name}'s start pose overlaps others[{j}] (`{}`): allowed start \
                         poses keep the footprints apart",
                        q.name
                    ),
                ));
            }
        }
        let mut tour = Vec::with_capacity(o.tour.len());
        for (j, w) in o.tour.iter().enumerate() {
            let wkey = format!("{key}.tour[{j}]");
            let q = point(&wkey, w.x_m, w.y_m)?;
            check::on_carpet(field, &wkey, &format!("{name}'s waypoint {j}"), q)?;
            let heading_rad = match w.theta_deg {
                None => None,
                Some(h) => Some(field::wrap_angle(deg(&join(&wkey, "theta_deg"), h)?)),
            };
            tour.push(sim::OtherWaypoint {
                position: q,
                heading_rad,
            });
        }
        let speed_mps = opt(
            &join(&key, "speed_mps"),
            o.speed_mps,
            DEFAULT_OTHER_SPEED_MPS,
            Lo::Gt(0.0),
            Hi::Le(2.0),
        )?;
        let start_delay_s = opt(
            &join(&key, "start_delay_s"),
            o.start_delay_s,
            0.0,
            Lo::Ge(0.0),
            Hi::Le(86400.0),
        )?;
        out.push(OtherRobot {
            name,
            spec,
            start: p,
            tour,
            speed_mps,
            looping: o.looping,
            start_delay_s,
        });
    }
    Ok(out)
}

/// `[vary]`'s keys, checked against their ranges (documented in docs/scenarios.md).
fn build_vary(r: &RawVary) -> Result<Vary, Issue> {
    let k = |name: &str| join("vary", name);
    let len = |name: &str, v: Option<f64>, hi: f64| opt(&k(name), v, 0.0, Lo::Ge(0.0), Hi::Le(hi));
    let range = |name: &str, v: Option<[f64; 2]>| -> Result<DegRange, Issue> {
        let Some([lo, hi]) = v else {
            return Ok([0.0, 0.0]);
        };
        for (i, x) in [lo, hi].into_iter().enumerate() {
            num(
                &format!("vary.{name}[{i}]"),
                x,
                Lo::Ge(-180.0),
                Hi::Le(180.0),
            )?;
        }
        if lo > hi {
            return Err(Issue::new(
                k(name),
                format!(
                    "{name} = [{}, {}] is empty: allowed [lo, hi] with -180 <= lo <= hi <= 180 \
                     (degrees added to the written heading)",
                    fmt_num(lo),
                    fmt_num(hi)
                ),
            ));
        }
        Ok([lo, hi])
    };
    Ok(Vary {
        start_radius_m: len("start_radius_m", r.start_radius_m, 2.0)?,
        start_theta_deg: range("start_theta_deg", r.start_theta_deg)?,
        waypoint_jitter_m: len("waypoint_jitter_m", r.waypoint_jitter_m, 2.0)?,
        event_jitter_s: len("event_jitter_s", r.event_jitter_s, 60.0)?,
        kidnap_radius_m: len("kidnap_radius_m", r.kidnap_radius_m, 2.0)?,
        kidnap_theta_deg: range("kidnap_theta_deg", r.kidnap_theta_deg)?,
        others_radius_m: len("others_radius_m", r.others_radius_m, 2.0)?,
        others_theta_deg: range("others_theta_deg", r.others_theta_deg)?,
        others_waypoint_jitter_m: len("others_waypoint_jitter_m", r.others_waypoint_jitter_m, 2.0)?,
        occluder_radius_m: len("occluder_radius_m", r.occluder_radius_m, 2.0)?,
        occluder_velocity_mps: len("occluder_velocity_mps", r.occluder_velocity_mps, 10.0)?,
        kick_velocity_mps: len("kick_velocity_mps", r.kick_velocity_mps, 10.0)?,
    })
}

/// An event before the lighting (odometry) keys are resolved against the lighting
/// (odometry) before it.
enum Pending {
    Ready(Event),
    Lighting {
        key: String,
        keys: RawLighting,
        ramp_s: f64,
    },
    Odometry {
        key: String,
        keys: RawOdometry,
    },
}

/// The impulse of a `push` or `kick` event at `key`: `impulse_x_ns` and `impulse_y_ns`
/// (N·s, each within ±`limit`, absent = 0), refused with `zero` when both are 0.
fn impulse_ns(
    doc: &Doc<'_>,
    key: &str,
    [x, y]: [Option<f64>; 2],
    limit: f64,
    zero: &str,
) -> Result<DVec2, ScenarioError> {
    let range =
        |n: &str, v: Option<f64>| opt(&join(key, n), v, 0.0, Lo::Ge(-limit), Hi::Le(limit)).at(doc);
    let impulse = DVec2::new(range("impulse_x_ns", x)?, range("impulse_y_ns", y)?);
    if impulse == DVec2::ZERO {
        return Err(doc.error(Issue::new(key, zero)));
    }
    Ok(impulse)
}

#[allow(clippy::too_many_arguments)] // the scenario's parts the events are checked against
fn build_events(
    doc: &Doc<'_>,
    field: &FieldMap,
    robot: &RobotSpec,
    has_ball: bool,
    start_lighting: &Lighting,
    start_odometry: &OdometryNoise,
    duration_s: f64,
    frame_rate_hz: f64,
) -> Result<Vec<TimedEvent>, ScenarioError> {
    // as `build` counts them
    let frames = (duration_s * frame_rate_hz).round() as u64;
    let Some(list) = doc.value("events") else {
        return Ok(Vec::new());
    };
    let DeValue::Array(items) = list.get_ref() else {
        return Err(doc.error(Issue::new(
            "events",
            "wrong type: `events` must be an array of tables (`[[events]]` sections)",
        )));
    };
    let mut pending: Vec<(u64, Pending)> = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let key = format!("events[{i}]");
        let kind = tag(doc, &key, item, "kind", &EVENT_KINDS, true)?.unwrap_or_default();
        let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) {
            "an"
        } else {
            "a"
        };
        let what = format!("{article} `{kind}` event");
        let de = || ValueDeserializer::from(item.clone());
        let fail = |e: toml::de::Error| doc.de_error(&e, &key, &what);
        let k = |name: &str| join(&key, name);
        let (at_s, ev) = match kind.as_str() {
            "kidnap" => {
                let r = RawKidnap::deserialize(de()).map_err(fail)?;
                let to = kidnap_target(doc, field, robot, &key, r.by.as_ref())?;
                (r.at_s, Pending::Ready(Event::Kidnap { to }))
            }
            "lighting" => {
                let r = RawLightingEvent::deserialize(de()).map_err(fail)?;
                let keys = RawLighting {
                    illuminance: r.illuminance,
                    colour_temperature_k: r.colour_temperature_k,
                    gradient: r.gradient,
                    gradient_direction_deg: r.gradient_direction_deg,
                };
                if keys.illuminance.is_none()
                    && keys.colour_temperature_k.is_none()
                    && keys.gradient.is_none()
                    && keys.gradient_direction_deg.is_none()
                {
                    return Err(doc.error(Issue::new(
                        key,
                        "a `lighting` event changes nothing: set at least one of illuminance, \
                         colour_temperature_k, gradient, gradient_direction_deg",
                    )));
                }
                // checked now for the message; resolved after sorting
                build_lighting(&key, &keys, start_lighting).at(doc)?;
                let ramp_s =
                    opt(&k("ramp_s"), r.ramp_s, 0.0, Lo::Ge(0.0), Hi::Le(3600.0)).at(doc)?;
                (
                    r.at_s,
                    Pending::Lighting {
                        key: key.clone(),
                        keys,
                        ramp_s,
                    },
                )
            }
            "push" => {
                let r = RawPush::deserialize(de()).map_err(fail)?;
                let impulse = impulse_ns(
                    doc,
                    &key,
                    [r.impulse_x_ns, r.impulse_y_ns],
                    20.0,
                    "a `push` event without impulse: set impulse_x_ns and/or impulse_y_ns \
                     (allowed -20 <= each <= 20, not both 0)",
                )?;
                (
                    r.at_s,
                    Pending::Ready(Event::Push {
                        impulse_ns: impulse,
                    }),
                )
            }
            "fall" => {
                let r = RawFall::deserialize(de()).map_err(fail)?;
                let duration_s =
                    num(&k("duration_s"), r.duration_s, Lo::Gt(0.0), Hi::Le(3600.0)).at(doc)?;
                let heading_after_rad = match r.heading_after_deg {
                    None => None,
                    Some(h) => Some(field::wrap_angle(deg(&k("heading_after_deg"), h).at(doc)?)),
                };
                (
                    r.at_s,
                    Pending::Ready(Event::Fall {
                        duration_s,
                        heading_after_rad,
                    }),
                )
            }
            "blur" => {
                let r = RawBlur::deserialize(de()).map_err(fail)?;
                let px = num(&k("px"), r.px, Lo::Ge(0.0), Hi::Le(100.0)).at(doc)?;
                let duration_s =
                    num(&k("duration_s"), r.duration_s, Lo::Gt(0.0), Hi::Le(3600.0)).at(doc)?;
                (r.at_s, Pending::Ready(Event::Blur { px, duration_s }))
            }
            "occluder" => {
                let r = RawOccluder::deserialize(de()).map_err(fail)?;
                let coord = |n: &str, c: [f64; 2]| pair_within(doc, &key, n, c, 100.0);
                let from_m = coord("from_m", r.from_m)?;
                let to_m = coord("to_m", r.to_m)?;
                let bottom_m =
                    opt(&k("bottom_m"), r.bottom_m, 0.0, Lo::Ge(0.0), Hi::Le(10.0)).at(doc)?;
                let top_m = num(&k("top_m"), r.top_m, Lo::Gt(bottom_m), Hi::Le(10.0)).at(doc)?;
                let duration_s =
                    num(&k("duration_s"), r.duration_s, Lo::Gt(0.0), Hi::Le(3600.0)).at(doc)?;
                let motion = occluder_motion(doc, &key, &r, &coord)?;
                (
                    r.at_s,
                    Pending::Ready(Event::Occluder {
                        panel: Clutter {
                            from_m,
                            to_m,
                            bottom_m,
                            top_m,
                            material: r.material.unwrap_or(Material::RobotDark),
                        },
                        duration_s,
                        motion,
                    }),
                )
            }
            "kick" => {
                let r = RawKick::deserialize(de()).map_err(fail)?;
                if !has_ball {
                    return Err(doc.error(Issue::new(
                        k("kind"),
                        "a `kick` event needs a ball, and this scenario has none: add a \
                         [ball] table (x_m, y_m) or remove the event",
                    )));
                }
                let impulse = r.impulse_x_ns.is_some() || r.impulse_y_ns.is_some();
                let kick = match (r.velocity_mps, impulse) {
                    (Some(_), true) => {
                        return Err(doc.error(Issue::new(
                            k("velocity_mps"),
                            "a `kick` has velocity_mps or impulse_x_ns/impulse_y_ns, not both \
                             (velocity_mps sets the ball's velocity, an impulse adds to it)",
                        )));
                    }
                    (None, false) => {
                        return Err(doc.error(Issue::new(
                            key,
                            "a `kick` event without a kick: set velocity_mps = [vx, vy] (m/s, \
                             each -10 <= v <= 10) or impulse_x_ns/impulse_y_ns (N·s, each \
                             -0.5 <= x <= 0.5, not both 0)",
                        )));
                    }
                    (Some(v), false) => sim::Kick::Velocity(DVec2::from(pair_within(
                        doc,
                        &key,
                        "velocity_mps",
                        v,
                        10.0,
                    )?)),
                    (None, true) => sim::Kick::Impulse(impulse_ns(
                        doc,
                        &key,
                        [r.impulse_x_ns, r.impulse_y_ns],
                        0.5,
                        "a `kick` with a zero impulse: allowed -0.5 <= impulse_x_ns, \
                         impulse_y_ns <= 0.5, not both 0 (velocity_mps = [0, 0] stops the ball)",
                    )?),
                };
                (r.at_s, Pending::Ready(Event::Kick { kick }))
            }
            "odometry" => {
                let r = RawOdometryEvent::deserialize(de()).map_err(fail)?;
                let keys = r.keys();
                if keys.preset.is_none() && keys.values().iter().all(Option::is_none) {
                    return Err(doc.error(Issue::new(
                        key,
                        "an `odometry` event changes nothing: set `preset` and/or at least one \
                         of the [odometry] keys (sigma_x_per_m, ..., bias_theta_deg_per_s)",
                    )));
                }
                // checked now for the message; resolved after sorting
                odometry_over(&key, &keys, start_odometry).at(doc)?;
                (
                    r.at_s,
                    Pending::Odometry {
                        key: key.clone(),
                        keys,
                    },
                )
            }
            "drop_frames" => {
                let r = RawDropFrames::deserialize(de()).map_err(fail)?;
                let duration_s =
                    num(&k("duration_s"), r.duration_s, Lo::Gt(0.0), Hi::Le(3600.0)).at(doc)?;
                if (duration_s * frame_rate_hz).round() < 1.0 {
                    return Err(doc.error(Issue::new(
                        k("duration_s"),
                        format!(
                            "duration_s = {} drops no frame at {} Hz: allowed duration_s >= {} \
                             (half a frame; the event drops round(duration_s · frame_rate_hz) \
                             frames) and <= 3600",
                            check::show(duration_s),
                            check::show(frame_rate_hz),
                            fmt_num(0.5 / frame_rate_hz)
                        ),
                    )));
                }
                (r.at_s, Pending::Ready(Event::DropFrames { duration_s }))
            }
            "penalty" => {
                let r = RawPenalty::deserialize(de()).map_err(fail)?;
                let duration_s =
                    num(&k("duration_s"), r.duration_s, Lo::Gt(0.0), Hi::Le(3600.0)).at(doc)?;
                let side = match r.side.as_deref() {
                    None => None,
                    Some("left") => Some(field::Side::Left),
                    Some("right") => Some(field::Side::Right),
                    Some(other) => {
                        return Err(doc.error(Issue::new(
                            k("side"),
                            format!(
                                "unknown side `{other}`: allowed left (+y), right (−y), or no \
                                 `side` for the touchline farther from the ball (without a \
                                 ball: nearer to where the robot was removed)"
                            ),
                        )));
                    }
                };
                let half = field.field_length_m / 2.0;
                let x_m = match r.x_m {
                    None => None,
                    Some(x) => Some(num(&k("x_m"), x, Lo::Ge(-half), Hi::Le(half)).at(doc)?),
                };
                (
                    r.at_s,
                    Pending::Ready(Event::Penalty {
                        duration_s,
                        side,
                        x_m,
                        announced: r.announced,
                    }),
                )
            }
            _ => {
                // "exposure": `tag` refused every other kind
                let r = RawExposure::deserialize(de()).map_err(fail)?;
                let ex = sim::config::sensor_keys()[0];
                let exposure_ms = num(
                    &k("exposure_ms"),
                    r.exposure_ms,
                    Lo::Ge(ex.min),
                    Hi::Le(ex.max),
                )
                .at(doc)?;
                (r.at_s, Pending::Ready(Event::Exposure { exposure_ms }))
            }
        };
        let at_key = k("at_s");
        let at_s = num(&at_key, at_s, Lo::Ge(0.0), Hi::Any).at(doc)?;
        let frame = (at_s * frame_rate_hz).round() as u64;
        if at_s >= duration_s || frame >= frames {
            return Err(doc.error(Issue::new(
                at_key,
                format!(
                    "at_s = {at_s} is after the end of the run: allowed 0 <= at_s < {} \
                     (duration_s; the event must fire on one of frames 0..={} at \
                     {} Hz, and at_s = {at_s} is frame {frame})",
                    fmt_num(duration_s),
                    frames - 1,
                    fmt_num(frame_rate_hz)
                ),
            )));
        }
        pending.push((frame, ev));
    }
    // stable: events on the same frame keep their file order
    pending.sort_by_key(|p| p.0);
    let mut lighting = *start_lighting;
    let mut odometry = *start_odometry;
    let mut out = Vec::with_capacity(pending.len());
    for (frame, ev) in pending {
        let event = match ev {
            Pending::Ready(e) => e,
            Pending::Lighting { key, keys, ramp_s } => {
                let target = build_lighting(&key, &keys, &lighting).at(doc)?;
                lighting = target;
                Event::Lighting { target, ramp_s }
            }
            Pending::Odometry { key, keys } => {
                odometry = odometry_over(&key, &keys, &odometry).at(doc)?;
                Event::Odometry { noise: odometry }
            }
        };
        out.push(TimedEvent { frame, event });
    }
    Ok(out)
}

/// `v`, the pair `key.name = [a, b]`, when each of its two numbers is within ±`limit`.
fn pair_within(
    doc: &Doc<'_>,
    key: &str,
    name: &str,
    v: [f64; 2],
    limit: f64,
) -> Result<[f64; 2], ScenarioError> {
    for (j, c) in v.iter().enumerate() {
        num(
            &format!("{key}.{name}[{j}]"),
            *c,
            Lo::Ge(-limit),
            Hi::Le(limit),
        )
        .at(doc)?;
    }
    Ok(v)
}

/// A checker of one `[x, y]` coordinate pair by its key (each within ±100 m).
type Coord<'a> = dyn Fn(&str, [f64; 2]) -> Result<[f64; 2], ScenarioError> + 'a;

/// An occluder's motion: `velocity_mps = [vx, vy]` (each within ±10 m/s), or `path_m`
/// (at least one point, each coordinate within ±100 m) with `speed_mps` (0 < x <= 10);
/// neither: it stands.
fn occluder_motion(
    doc: &Doc<'_>,
    key: &str,
    r: &RawOccluder,
    coord: &Coord<'_>,
) -> Result<sim::OccluderMotion, ScenarioError> {
    let k = |name: &str| join(key, name);
    match (&r.velocity_mps, &r.path_m, r.speed_mps) {
        (Some(_), Some(_), _) => Err(doc.error(Issue::new(
            k("path_m"),
            "an `occluder` moves with velocity_mps or along path_m, not both",
        ))),
        (Some(_), None, Some(_)) => Err(doc.error(Issue::new(
            k("speed_mps"),
            "speed_mps is the speed along path_m: an `occluder` with velocity_mps has none \
             (its speed is the velocity's length)",
        ))),
        (None, None, Some(_)) => Err(doc.error(Issue::new(
            k("speed_mps"),
            "speed_mps without path_m: allowed only with path_m = [[x, y], ...] (the points \
             the panel's midpoint walks through)",
        ))),
        (None, None, None) => Ok(sim::OccluderMotion::Still),
        (Some(v), None, None) => Ok(sim::OccluderMotion::Velocity(DVec2::from(pair_within(
            doc,
            key,
            "velocity_mps",
            *v,
            10.0,
        )?))),
        (None, Some(path), speed) => {
            if path.is_empty() {
                return Err(doc.error(Issue::new(
                    k("path_m"),
                    "path_m = [] has no point: allowed at least one [x, y] (m, each within \
                     ±100)",
                )));
            }
            let mut points = Vec::with_capacity(path.len());
            for (j, p) in path.iter().enumerate() {
                points.push(DVec2::from(coord(&format!("path_m[{j}]"), *p)?));
            }
            let Some(speed) = speed else {
                return Err(doc.error(Issue::new(
                    key,
                    "an `occluder` with path_m needs speed_mps (m/s along the path, \
                     0 < speed_mps <= 10)",
                )));
            };
            let speed_mps = num(&k("speed_mps"), speed, Lo::Gt(0.0), Hi::Le(10.0)).at(doc)?;
            Ok(sim::OccluderMotion::Path { points, speed_mps })
        }
    }
}

/// The kidnap targets named in files (`to = "mirror"`).
pub const KIDNAP_TARGETS: [&str; 2] = ["mirror", "random"];

/// A kidnap event's target: `to = { x_m, y_m, theta_deg }` (checked like a start pose),
/// `to = "mirror"`, `to = "random"`, or `by = { x_m, y_m, theta_deg }` (an offset in the
/// robot frame, each component within the carpet's length, resp. ±180°; not all 0).
fn kidnap_target(
    doc: &Doc<'_>,
    field: &FieldMap,
    robot: &RobotSpec,
    key: &str,
    by: Option<&RawOffset>,
) -> Result<KidnapTarget, ScenarioError> {
    let to_key = join(key, "to");
    let forms = "to = { x_m, y_m, theta_deg } (a pose), to = \"mirror\", to = \"random\" \
                 or by = { x_m, y_m, theta_deg } (an offset in the robot frame)";
    match (doc.value(&to_key), by) {
        (Some(_), Some(_)) => Err(doc.error(Issue::new(
            join(key, "by"),
            format!("a `kidnap` event has one target, not both `to` and `by`: allowed {forms}"),
        ))),
        (None, None) => Err(doc.error(Issue::new(
            key,
            format!("a `kidnap` event without a target: allowed {forms}"),
        ))),
        (Some(v), None) => match v.get_ref() {
            DeValue::String(name) => match name.as_ref() {
                "mirror" => Ok(KidnapTarget::Mirror),
                "random" => Ok(KidnapTarget::Random),
                other => Err(doc.error(Issue::new(
                    to_key,
                    format!("unknown kidnap target `{other}`: allowed {forms}",),
                ))),
            },
            DeValue::Table(_) => {
                let p = RawPose::deserialize(ValueDeserializer::from(v.clone()))
                    .map_err(|e| doc.de_error(&e, &to_key, "a kidnap target"))?;
                let to = pose(&to_key, &p).at(doc)?;
                placement(field, robot, &to_key, "the kidnap target", &to).at(doc)?;
                Ok(KidnapTarget::At(to))
            }
            other => Err(doc.error(Issue::new(
                to_key,
                format!("wrong type: {}, expected {forms}", other.type_str()),
            ))),
        },
        (None, Some(b)) => {
            let by_key = join(key, "by");
            let k = |n: &str| join(&by_key, n);
            let l = field.carpet_length_m;
            let x = opt(&k("x_m"), b.x_m, 0.0, Lo::Ge(-l), Hi::Le(l)).at(doc)?;
            let y = opt(&k("y_m"), b.y_m, 0.0, Lo::Ge(-l), Hi::Le(l)).at(doc)?;
            let t = opt(
                &k("theta_deg"),
                b.theta_deg,
                0.0,
                Lo::Ge(-180.0),
                Hi::Le(180.0),
            )
            .at(doc)?;
            if x == 0.0 && y == 0.0 && t == 0.0 {
                return Err(doc.error(Issue::new(
                    by_key,
                    "a `kidnap` event by nothing: set at least one of x_m, y_m, theta_deg \
                     (the offset in the robot frame: x_m forward, y_m to the left, theta_deg \
                     counter-clockwise)",
                )));
            }
            Ok(KidnapTarget::By(Pose2::new(x, y, t.to_radians())))
        }
    }
}

/// Parameter tables by component name; a name that is no registered component (a typo
/// would otherwise be ignored silently) is refused with the known names.
fn build_params(
    table: &str,
    raw: &BTreeMap<String, BTreeMap<String, toml::Value>>,
    known: &[&str],
) -> Result<BTreeMap<String, Params>, Issue> {
    let mut out = BTreeMap::new();
    for (name, values) in raw {
        // `exec:PATH` tables are the external component's (its program is checked when
        // a run selects it)
        if !known.contains(&name.as_str())
            && !crate::external::is_exec(name)
            && !crate::external::is_linked(name)
        {
            return Err(Issue::new(
                format!("{table}.{name}"),
                unknown_name(table, name, known),
            ));
        }
        let mut p = Params::new();
        for (k, v) in values {
            let key = format!("{table}.{name}.{k}");
            let value = match v {
                toml::Value::Boolean(b) => ParamValue::Bool(*b),
                toml::Value::Integer(i) => ParamValue::Int(*i),
                // NaN and infinities too: the component refuses them with its range
                // (`Params::f64` takes finite values only), checked below
                toml::Value::Float(f) => ParamValue::Float(*f),
                toml::Value::String(s) => ParamValue::Str(s.clone()),
                other => {
                    return Err(Issue::new(
                        key,
                        format!(
                            "wrong type: {}, expected a boolean, an integer, a real or a string",
                            other.type_str()
                        ),
                    ));
                }
            };
            p.set(k.clone(), value);
        }
        out.insert(name.clone(), p);
    }
    Ok(out)
}
