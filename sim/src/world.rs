//! The world and its step.

use crate::config::WorldConfig;
use camera::{CameraModel, Frame, HeadJoints, SensorSettings};
use field::{Pose2, WalkCommand};
use glam::DVec2;
use thiserror::Error;

/// Errors building or running a world.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The configuration is impossible.
    #[error("invalid world: {0}")]
    Invalid(String),
}

/// What the robot side sends each frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Walk request.
    pub walk: WalkCommand,
    /// Head joint targets (clamped to the preset's ranges; the head moves at a finite speed).
    pub head: HeadJoints,
    /// New sensor settings, applied from the next frame on.
    pub sensor: Option<SensorSettings>,
}

/// What the robot receives for one frame: nothing here comes from ground truth except
/// through its sensors.
#[derive(Debug, Clone, Copy)]
pub struct Observation {
    /// Frame index (0-based).
    pub frame_index: u64,
    /// Physics tick at the frame's capture.
    pub tick: u64,
    /// Time of capture, seconds (derived from `tick`).
    pub t_s: f64,
    /// Odometry: the motion since the previous frame as the walking engine believes it,
    /// in the robot frame of the previous frame.
    pub odometry: Pose2,
    /// The robot's own camera model at the capture, with measured head joints.
    pub camera: CameraModel,
    /// Sensor settings the frame was captured with.
    pub sensor: SensorSettings,
    /// The robot knows when it lies on the ground (its IMU tells it).
    pub fallen: bool,
}

/// What only the harness sees.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// Frame index.
    pub frame_index: u64,
    /// Physics tick.
    pub tick: u64,
    /// True pose of the robot under test.
    pub pose: Pose2,
    /// True ball position.
    pub ball: Option<DVec2>,
    /// True poses of the other robots.
    pub others: Vec<Pose2>,
    /// Names of the events that fired at this frame (`kidnap`, `lighting`, ...).
    pub events: Vec<&'static str>,
    /// Whether the robot is blocked by a contact this frame.
    pub blocked: bool,
    /// Whether the robot lies on the ground.
    pub fallen: bool,
}

/// The simulated world.
pub struct World {
    config: WorldConfig,
}

impl World {
    /// Builds a world; the run seed derives every random stream.
    pub fn new(config: WorldConfig, seed: u64) -> Result<World, SimError> {
        let _ = seed;
        Ok(World { config })
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// The camera image of the last step (black when rendering is off). Kept inside the
    /// world so that stepping allocates nothing.
    pub fn image(&self) -> &Frame {
        todo!("image")
    }

    /// Advances one camera frame under `command` and returns what the robot observes and
    /// the ground truth at the capture.
    pub fn step(&mut self, command: &Command) -> (Observation, GroundTruth) {
        let _ = command;
        todo!("world step")
    }
}
