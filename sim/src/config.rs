//! Everything a world is built from. The harness fills this from a scenario file.

use crate::event::TimedEvent;
use crate::odometry::OdometryNoise;
use camera::{CameraPreset, Lighting, SensorSettings};
use field::{Field, Pose2, RobotSpec};
use glam::DVec2;

/// Another robot on the field: an obstacle and occluder that walks its own tour.
#[derive(Debug, Clone, PartialEq)]
pub struct OtherRobot {
    /// Name used in logs.
    pub name: String,
    /// Robot model.
    pub spec: RobotSpec,
    /// Start pose.
    pub start: Pose2,
    /// Waypoints it walks (on ground truth) in a loop; empty = stands still.
    pub tour: Vec<DVec2>,
    /// Walking speed along its tour, m/s (capped by the preset).
    pub speed_mps: f64,
}

/// A complete world description.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldConfig {
    /// The field.
    pub field: Field,
    /// The robot under test.
    pub robot: RobotSpec,
    /// Its camera.
    pub camera: CameraPreset,
    /// Camera frames per second (the run loop's rate).
    pub frame_rate_hz: f64,
    /// Physics ticks per camera frame.
    pub substeps: u32,
    /// Number of camera frames to simulate.
    pub frames: u64,
    /// True start pose of the robot under test.
    pub start: Pose2,
    /// Odometry noise model.
    pub odometry: OdometryNoise,
    /// Other robots.
    pub others: Vec<OtherRobot>,
    /// Ball start position, if there is a ball.
    pub ball: Option<DVec2>,
    /// Rolling-friction deceleration of the ball, m/s².
    pub ball_rolling_decel_mps2: f64,
    /// Lighting at the start.
    pub lighting: Lighting,
    /// Camera sensor settings at the start.
    pub sensor: SensorSettings,
    /// Whether frames are rendered (off only for oracle-only sweeps).
    pub render: bool,
    /// Scripted events, sorted by frame.
    pub events: Vec<TimedEvent>,
}

impl WorldConfig {
    /// Physics tick length, seconds.
    pub fn dt_s(&self) -> f64 {
        1.0 / (self.frame_rate_hz * f64::from(self.substeps))
    }

    /// Default sub-steps for a frame rate: at least 4, and a physics rate of ≥ 120 Hz.
    pub fn default_substeps(frame_rate_hz: f64) -> u32 {
        ((120.0 / frame_rate_hz).ceil() as u32).max(4)
    }
}
