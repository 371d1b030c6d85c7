//! Robot presets: body footprint, speed caps, camera height and head joint ranges.
//!
//! The world uses them for physics and the walking engine; the robot side uses them for
//! its controller and its own camera calibration.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors from robot preset lookup.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RobotError {
    /// No preset of that name.
    #[error("unknown robot preset `{0}`; known: aibo-ers7, nao-v3, nao-v6")]
    UnknownPreset(String),
}

/// Body shape for physics and rendering.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "shape")]
pub enum Footprint {
    /// An axis-aligned box in the robot frame (length along x, width along y), metres.
    Box {
        /// Along x.
        length_m: f64,
        /// Along y.
        width_m: f64,
    },
    /// A circle, metres.
    Circle {
        /// Diameter.
        diameter_m: f64,
    },
}

impl Footprint {
    /// Radius of the smallest circle that contains the footprint.
    pub fn bounding_radius_m(&self) -> f64 {
        match *self {
            Footprint::Box { length_m, width_m } => {
                (length_m * length_m + width_m * width_m).sqrt() / 2.0
            }
            Footprint::Circle { diameter_m } => diameter_m / 2.0,
        }
    }
}

/// A robot model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// Preset name.
    pub name: String,
    /// Body footprint.
    pub footprint: Footprint,
    /// Height of the body for rendering as an occluder, metres.
    pub body_height_m: f64,
    /// Mass, kilograms.
    pub mass_kg: f64,
    /// Camera height above the ground with the head level, metres.
    pub camera_height_m: f64,
    /// Forward offset of the camera from the head's yaw axis, metres.
    pub camera_forward_m: f64,
    /// Height of the camera above the head's pitch axis, metres.
    pub camera_above_pitch_axis_m: f64,
    /// Fixed downward tilt of the camera in the head, radians (positive = down).
    pub camera_tilt_rad: f64,
    /// Top forward walking speed, m/s.
    pub max_forward_mps: f64,
    /// Top backward walking speed, m/s.
    pub max_backward_mps: f64,
    /// Top sideways speed, m/s.
    pub max_side_mps: f64,
    /// Top turn rate, rad/s.
    pub max_turn_rps: f64,
    /// Linear acceleration limit of the walking engine, m/s².
    pub max_accel_mps2: f64,
    /// Angular acceleration limit, rad/s².
    pub max_turn_accel_rps2: f64,
    /// Head yaw range, radians.
    pub head_yaw_range_rad: [f64; 2],
    /// Head pitch range, radians (positive = down).
    pub head_pitch_range_rad: [f64; 2],
    /// Name of the default camera preset.
    pub camera: String,
}

impl RobotSpec {
    /// Names of the presets.
    pub const PRESETS: [&'static str; 3] = ["aibo-ers7", "nao-v3", "nao-v6"];

    /// Looks a preset up by name.
    pub fn preset(name: &str) -> Result<RobotSpec, RobotError> {
        match name {
            "aibo-ers7" => Ok(Self::aibo_ers7()),
            "nao-v3" => Ok(Self::nao("nao-v3", "nao-v3", 0.25)),
            "nao-v6" => Ok(Self::nao("nao-v6", "nao-v6", 0.30)),
            other => Err(RobotError::UnknownPreset(other.to_string())),
        }
    }

    /// Sony AIBO ERS-7. *Approximate*: footprint, camera height, speeds and head ranges.
    pub fn aibo_ers7() -> RobotSpec {
        RobotSpec {
            name: "aibo-ers7".into(),
            footprint: Footprint::Box {
                length_m: 0.30,
                width_m: 0.18,
            },
            body_height_m: 0.30,
            mass_kg: 1.6,
            camera_height_m: 0.28,
            camera_forward_m: 0.08,
            camera_above_pitch_axis_m: 0.03,
            camera_tilt_rad: 0.0,
            max_forward_mps: 0.30,
            max_backward_mps: 0.20,
            max_side_mps: 0.20,
            max_turn_rps: 1.0,
            max_accel_mps2: 0.6,
            max_turn_accel_rps2: 3.0,
            head_yaw_range_rad: [-90f64.to_radians(), 90f64.to_radians()],
            head_pitch_range_rad: [-45f64.to_radians(), 80f64.to_radians()],
            camera: "aibo-ers7".into(),
        }
    }

    /// Aldebaran NAO (V3 or V6): circle Ø 0.3 m, top camera at 0.48 m while walking
    /// (mounted x 58.71 mm, z 63.64 mm in the head, pitched down 1.2°).
    fn nao(name: &str, camera: &str, top_speed: f64) -> RobotSpec {
        RobotSpec {
            name: name.into(),
            footprint: Footprint::Circle { diameter_m: 0.30 },
            body_height_m: 0.57,
            mass_kg: 5.2,
            camera_height_m: 0.48,
            camera_forward_m: 0.05871,
            camera_above_pitch_axis_m: 0.06364,
            camera_tilt_rad: 1.2f64.to_radians(),
            max_forward_mps: top_speed,
            max_backward_mps: 0.15,
            max_side_mps: 0.15,
            max_turn_rps: std::f64::consts::FRAC_PI_4,
            max_accel_mps2: 0.5,
            max_turn_accel_rps2: 2.0,
            head_yaw_range_rad: [-119.5f64.to_radians(), 119.5f64.to_radians()],
            head_pitch_range_rad: [-38.5f64.to_radians(), 29.5f64.to_radians()],
            camera: camera.into(),
        }
    }
}
