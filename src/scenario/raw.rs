//! The file format as serde sees it: every table refuses unknown keys, every optional key
//! is an `Option` (its default is applied, and documented, in `docs/scenarios.md` and in
//! the conversion). Tables whose keys depend on a tag (`[head]` by `pattern`, `[[events]]`
//! by `kind`) and the override tables are read separately from the span-preserving parse,
//! so that each variant's unknown-key error lists that variant's keys.

use field::Material;
use serde::Deserialize;
use serde::de::IgnoredAny;
use std::collections::BTreeMap;

fn yes() -> bool {
    true
}

/// The top level.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScenario {
    #[serde(default)]
    pub description: String,
    pub field: Option<String>,
    pub robot: Option<String>,
    pub camera: Option<String>,
    pub duration_s: f64,
    pub frame_rate_hz: Option<f64>,
    pub substeps: Option<i64>,
    pub control: Option<String>,
    #[serde(default = "yes")]
    pub render: bool,
    /// Read from the tree (merged over the preset).
    #[serde(default)]
    #[allow(dead_code)] // accepted here, read from the tree
    pub field_overrides: IgnoredAny,
    /// Read from the tree (merged over the preset).
    #[serde(default)]
    #[allow(dead_code)] // accepted here, read from the tree
    pub camera_overrides: IgnoredAny,
    pub start: RawStart,
    pub tour: RawTour,
    #[serde(default)]
    pub controller: RawController,
    /// Read from the tree (tagged by `pattern`).
    #[serde(default)]
    #[allow(dead_code)] // accepted here, read from the tree
    pub head: IgnoredAny,
    #[serde(default)]
    pub odometry: RawOdometry,
    #[serde(default)]
    pub lighting: RawLighting,
    #[serde(default)]
    pub sensor: RawSensor,
    pub ball: Option<RawBall>,
    #[serde(default)]
    pub oracle: RawOracle,
    #[serde(default)]
    pub others: Vec<RawOther>,
    #[serde(default)]
    pub vary: RawVary,
    /// Read from the tree (tagged by `kind`).
    #[serde(default)]
    #[allow(dead_code)] // accepted here, read from the tree
    pub events: IgnoredAny,
    #[serde(default)]
    pub localizer: BTreeMap<String, BTreeMap<String, toml::Value>>,
    #[serde(default)]
    pub detector: BTreeMap<String, BTreeMap<String, toml::Value>>,
}

/// A pose: position in metres, heading in degrees (default 0).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPose {
    pub x_m: f64,
    pub y_m: f64,
    #[serde(default)]
    pub theta_deg: f64,
}

/// `[start]`: the true start pose, and what the localizers are told of it.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawStart {
    pub x_m: f64,
    pub y_m: f64,
    #[serde(default)]
    pub theta_deg: f64,
    /// Read from the tree (`true`, `false` or a pose table).
    #[allow(dead_code)] // accepted here, read from the tree
    pub announced: Option<IgnoredAny>,
}

impl RawStart {
    /// The true start pose.
    pub fn pose(&self) -> RawPose {
        RawPose {
            x_m: self.x_m,
            y_m: self.y_m,
            theta_deg: self.theta_deg,
        }
    }
}

/// A waypoint of a tour (the robot under test's, another robot's): the heading is
/// optional.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWaypoint {
    pub x_m: f64,
    pub y_m: f64,
    pub theta_deg: Option<f64>,
}

/// `[tour]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTour {
    #[serde(default = "yes")]
    pub looping: bool,
    pub waypoints: Vec<RawWaypoint>,
}

/// `[controller]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawController {
    pub speed_mps: Option<f64>,
    pub turn_gain_per_s: Option<f64>,
    pub max_turn_deg_per_s: Option<f64>,
    pub reach_m: Option<f64>,
    pub heading_tol_deg: Option<f64>,
    pub turn_in_place_deg: Option<f64>,
}

/// `[head]` with `pattern = "fixed"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHeadFixed {
    #[allow(dead_code)] // the tag, read before
    pub pattern: String,
    pub yaw_deg: Option<f64>,
    pub pitch_deg: Option<f64>,
}

/// `[head]` with `pattern = "sweep"` (the default).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawHeadSweep {
    #[allow(dead_code)] // the tag, read before
    pub pattern: Option<String>,
    pub yaw_amplitude_deg: Option<f64>,
    pub period_s: Option<f64>,
    pub pitch_deg: Option<f64>,
}

/// `kind = "odometry"`: `[odometry]`'s keys, over the odometry in force before the event.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOdometryEvent {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub preset: Option<String>,
    pub sigma_x_per_m: Option<f64>,
    pub sigma_y_per_m: Option<f64>,
    pub sigma_theta_per_deg: Option<f64>,
    pub sigma_theta_deg_per_m: Option<f64>,
    pub sigma_x_floor_m: Option<f64>,
    pub sigma_y_floor_m: Option<f64>,
    pub sigma_theta_floor_deg: Option<f64>,
    pub bias_x: Option<f64>,
    pub bias_y: Option<f64>,
    pub bias_theta_deg_per_s: Option<f64>,
}

impl RawOdometryEvent {
    /// The `[odometry]` keys it sets.
    pub fn keys(&self) -> RawOdometry {
        RawOdometry {
            preset: self.preset.clone(),
            sigma_x_per_m: self.sigma_x_per_m,
            sigma_y_per_m: self.sigma_y_per_m,
            sigma_theta_per_deg: self.sigma_theta_per_deg,
            sigma_theta_deg_per_m: self.sigma_theta_deg_per_m,
            sigma_x_floor_m: self.sigma_x_floor_m,
            sigma_y_floor_m: self.sigma_y_floor_m,
            sigma_theta_floor_deg: self.sigma_theta_floor_deg,
            bias_x: self.bias_x,
            bias_y: self.bias_y,
            bias_theta_deg_per_s: self.bias_theta_deg_per_s,
        }
    }
}

/// `[odometry]`: every `OdometryNoise` field, angles in degrees, in the order of
/// `sim::odometry::keys()`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOdometry {
    pub preset: Option<String>,
    pub sigma_x_per_m: Option<f64>,
    pub sigma_y_per_m: Option<f64>,
    pub sigma_theta_per_deg: Option<f64>,
    pub sigma_theta_deg_per_m: Option<f64>,
    pub sigma_x_floor_m: Option<f64>,
    pub sigma_y_floor_m: Option<f64>,
    pub sigma_theta_floor_deg: Option<f64>,
    pub bias_x: Option<f64>,
    pub bias_y: Option<f64>,
    pub bias_theta_deg_per_s: Option<f64>,
}

impl RawOdometry {
    /// The numeric keys' values, in the order of `sim::odometry::keys()`.
    pub fn values(&self) -> [Option<f64>; 10] {
        [
            self.sigma_x_per_m,
            self.sigma_y_per_m,
            self.sigma_theta_per_deg,
            self.sigma_theta_deg_per_m,
            self.sigma_x_floor_m,
            self.sigma_y_floor_m,
            self.sigma_theta_floor_deg,
            self.bias_x,
            self.bias_y,
            self.bias_theta_deg_per_s,
        ]
    }
}

/// `[lighting]`, and the lighting keys of a `lighting` event.
#[derive(Debug, Default, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLighting {
    pub illuminance: Option<f64>,
    pub colour_temperature_k: Option<f64>,
    pub gradient: Option<f64>,
    pub gradient_direction_deg: Option<f64>,
}

/// `[sensor]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSensor {
    pub exposure_ms: Option<f64>,
    pub gain: Option<f64>,
    pub read_noise: Option<f64>,
    pub shot_noise: Option<f64>,
    pub head_encoder_sigma_deg: Option<f64>,
    pub drop_rate: Option<f64>,
    pub latency_ms: Option<f64>,
}

/// `[ball]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBall {
    pub x_m: f64,
    pub y_m: f64,
    pub rolling_decel_mps2: Option<f64>,
}

/// `[oracle]`: every `OracleConfig` field, angles in degrees.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOracle {
    pub range_sigma_rel: Option<f64>,
    pub range_sigma_m: Option<f64>,
    pub bearing_sigma_deg: Option<f64>,
    pub dropout: Option<f64>,
    pub false_positive: Option<f64>,
    pub max_range_m: Option<f64>,
    pub use_fov: Option<bool>,
    pub use_occlusion: Option<bool>,
    pub report_ball: Option<bool>,
}

/// `[[others]]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOther {
    pub name: Option<String>,
    pub robot: Option<String>,
    pub start: RawPose,
    #[serde(default)]
    pub tour: Vec<RawWaypoint>,
    pub speed_mps: Option<f64>,
    #[serde(default = "yes")]
    pub looping: bool,
    pub start_delay_s: Option<f64>,
}

/// `[vary]`: per-seed variation (`super::vary`).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawVary {
    pub start_radius_m: Option<f64>,
    pub start_theta_deg: Option<[f64; 2]>,
    pub waypoint_jitter_m: Option<f64>,
    pub event_jitter_s: Option<f64>,
    pub kidnap_radius_m: Option<f64>,
    pub kidnap_theta_deg: Option<[f64; 2]>,
    pub others_radius_m: Option<f64>,
    pub others_theta_deg: Option<[f64; 2]>,
    pub others_waypoint_jitter_m: Option<f64>,
    pub occluder_radius_m: Option<f64>,
    pub occluder_velocity_mps: Option<f64>,
    pub kick_velocity_mps: Option<f64>,
}

/// `kind = "kidnap"`: `to` (a pose table, `"mirror"` or `"random"`) or `by`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawKidnap {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    /// Read from the tree (a table or a name).
    #[allow(dead_code)] // accepted here, read from the tree
    pub to: Option<IgnoredAny>,
    pub by: Option<RawOffset>,
}

/// A kidnap's `by`: an offset in the robot frame, every key 0 by default.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOffset {
    pub x_m: Option<f64>,
    pub y_m: Option<f64>,
    pub theta_deg: Option<f64>,
}

/// `kind = "lighting"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLightingEvent {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub illuminance: Option<f64>,
    pub colour_temperature_k: Option<f64>,
    pub gradient: Option<f64>,
    pub gradient_direction_deg: Option<f64>,
    pub ramp_s: Option<f64>,
}

/// `kind = "push"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPush {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub impulse_x_ns: Option<f64>,
    pub impulse_y_ns: Option<f64>,
}

/// `kind = "fall"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFall {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub duration_s: f64,
    pub heading_after_deg: Option<f64>,
}

/// `kind = "blur"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBlur {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub px: f64,
    pub duration_s: f64,
}

/// `kind = "occluder"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawOccluder {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub from_m: [f64; 2],
    pub to_m: [f64; 2],
    pub bottom_m: Option<f64>,
    pub top_m: f64,
    pub material: Option<Material>,
    pub duration_s: f64,
    pub velocity_mps: Option<[f64; 2]>,
    pub path_m: Option<Vec<[f64; 2]>>,
    pub speed_mps: Option<f64>,
}

/// `kind = "kick"`: `velocity_mps` or an impulse.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawKick {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub velocity_mps: Option<[f64; 2]>,
    pub impulse_x_ns: Option<f64>,
    pub impulse_y_ns: Option<f64>,
}

/// `kind = "exposure"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawExposure {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub exposure_ms: f64,
}

/// `kind = "drop_frames"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDropFrames {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub duration_s: f64,
}

/// `kind = "penalty"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPenalty {
    pub at_s: f64,
    #[allow(dead_code)] // the tag
    pub kind: String,
    pub duration_s: f64,
    pub side: Option<String>,
    pub x_m: Option<f64>,
    #[serde(default)]
    pub announced: bool,
}
