//! The messages of the process protocol (version [`VERSION`]), as serde types: what the
//! harness writes to a client's stdin ([`Hello`], [`LocalizerFrame`], [`DetectorFrame`],
//! [`End`]) and what it accepts on the client's stdout ([`Reply`]). One JSON object per
//! line; a detector frame's header line is followed by exactly `image.bytes` raw bytes.
//! `docs/protocol.md` describes every message with an example and
//! [`SCHEMA`] (`fieldsim protocol --schema`) is their JSON Schema; a test checks that
//! every message the harness writes, and every example in the document, validates.
//!
//! Everything here is what the robot has (crate `robot`: `RobotSetup` once,
//! `RobotView` per frame, the detector's percepts): no ground truth has a field.

use camera::{HeadJoints, Intrinsics, Mount, SensorControls};
use field::{FieldMap, FrameQuality, Landmark, ParamValue, Percept, Pose2};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The protocol version this harness speaks. A client answers [`Hello`] with the version
/// it speaks; any other version fails the run before the first frame.
pub const VERSION: u32 = 1;

/// The JSON Schema (draft 2020-12) of every message, both directions.
pub const SCHEMA: &str = include_str!("protocol.schema.json");

/// Which component a client serves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// A localizer: frames carry odometry and percepts, replies an estimate.
    Localizer,
    /// A detector: frames carry the image, replies percepts.
    Detector,
}

/// The robot's camera at rest: intrinsics and mounting (the head joints and body pitch of
/// each frame come with the frame).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraAtRest {
    /// Pinhole intrinsics.
    pub intrinsics: Intrinsics,
    /// Where the camera sits on the robot.
    pub mount: Mount,
}

/// The first message: what a robot knows when its component is built
/// (`robot::RobotSetup`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Hello {
    /// Always `"hello"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// The protocol version the harness speaks ([`VERSION`]).
    pub protocol: u32,
    /// Which component the client serves.
    pub role: Role,
    /// The component's name as selected (`exec:PATH`).
    pub name: String,
    /// The field map (no clutter, no other robots).
    pub field: FieldMap,
    /// The landmark map (`field.landmarks()`), what percepts' `landmark` ids index.
    pub landmarks: Vec<Landmark>,
    /// The robot's camera at rest.
    pub camera: CameraAtRest,
    /// Camera frames per second (one frame message per camera frame).
    pub frame_rate_hz: f64,
    /// The announced start pose, or `null` when the scenario does not announce one.
    pub start: Option<Pose2>,
    /// The robot-side seed for the client's own random streams (derived one-way from the
    /// robot's seed: it reveals no world stream).
    pub seed: u64,
    /// The component's parameters (`[localizer."exec:PATH"]` / `-p exec:PATH.KEY=VALUE`),
    /// without the harness's own keys (`timeout_s`, `startup_timeout_s`).
    pub params: BTreeMap<String, ParamValue>,
}

/// One camera frame for a localizer: `robot::RobotView`'s time, odometry and state, and
/// the detector's percepts.
#[derive(Debug, Clone, Serialize)]
pub struct LocalizerFrame<'a> {
    /// Always `"frame"`.
    #[serde(rename = "type")]
    pub kind: &'a str,
    /// Frame index (0-based).
    pub frame: u64,
    /// Time of capture, seconds.
    pub t_s: f64,
    /// Motion since the previous frame as the walking engine believes it, in the robot
    /// frame of the previous frame.
    pub odometry: Pose2,
    /// Whether the robot lies on the ground.
    pub fallen: bool,
    /// Measured head joints at the capture.
    pub head: HeadJoints,
    /// The detector's percepts, in its order.
    pub percepts: &'a [Percept],
    /// The frame's quality, when the detector evaluates it.
    pub quality: Option<&'a FrameQuality>,
    /// The capture the percepts come from (`robot::RobotView::percepts_from`): this
    /// frame's own, an earlier one under percept latency, or `null` when no percepts
    /// arrive with this frame (dropped, penalized, or still on their way).
    pub percepts_from: Option<CaptureMsg>,
    /// What the GameController tells the robot (`robot::RobotView::game_state`).
    pub game_state: GameStateMsg,
}

/// Which camera capture percepts come from: its frame index and capture time
/// (`robot::Capture`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CaptureMsg {
    /// Frame index (0-based).
    pub frame: u64,
    /// Time of capture, seconds.
    pub t_s: f64,
}

/// The robot's game state as the GameController announces it (`robot::GameState`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GameStateMsg {
    /// On the field (or penalized without being told).
    Playing,
    /// Told it is penalized: it is off the field. The first frame `playing` again is the
    /// one on which it has been put down on a touchline return spot (which one it is not
    /// told).
    Penalized,
}

/// The image of a detector frame: its size, colour space and the byte count of the raw
/// bytes following the header line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImageHeader<'a> {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `"ycbcr"` (BT.601 studio range) or `"yuv"` (full range).
    pub colour_space: &'a str,
    /// `width × height × 3`: row-major, channels interleaved (Y, Cb/U, Cr/V).
    pub bytes: usize,
}

/// One camera frame for a detector: the header line; the raw image bytes follow it.
#[derive(Debug, Clone, Serialize)]
pub struct DetectorFrame<'a> {
    /// Always `"frame"`.
    #[serde(rename = "type")]
    pub kind: &'a str,
    /// Frame index (0-based).
    pub frame: u64,
    /// Time of capture, seconds.
    pub t_s: f64,
    /// Measured head joints at the capture.
    pub head: HeadJoints,
    /// Body pitch at the capture, radians (non-zero while the robot lies on the ground).
    pub body_pitch_rad: f64,
    /// The sensor controls the frame was captured with.
    pub sensor: SensorControls,
    /// Whether the robot lies on the ground.
    pub fallen: bool,
    /// The image that follows.
    pub image: ImageHeader<'a>,
}

/// The last message: the run is over; the client should exit (status 0).
#[derive(Debug, Clone, Serialize)]
pub struct End<'a> {
    /// Always `"end"`.
    #[serde(rename = "type")]
    pub kind: &'a str,
    /// Frames sent.
    pub frames: u64,
}

/// One weighted sample of a belief: `[x, y, theta, weight]`.
pub type Particle = [f64; 4];

/// One Gaussian hypothesis of a belief.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hypothesis {
    /// Mean pose.
    pub pose: Pose2,
    /// Covariance of (x, y, θ), row-major.
    #[serde(default)]
    pub covariance: Option<[[f64; 3]; 3]>,
    /// Weight.
    pub weight: f64,
}

/// A localizer's reply to a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimateReply {
    /// The frame answered (must equal the frame's index).
    pub frame: u64,
    /// The estimated pose.
    pub pose: Pose2,
    /// Covariance of (x, y, θ), row-major (default: zero).
    #[serde(default)]
    pub covariance: Option<[[f64; 3]; 3]>,
    /// Confidence in `[0, 1]` (default 1).
    #[serde(default)]
    pub confidence: Option<f64>,
    /// Resets, restarts or injections so far (default 0).
    #[serde(default)]
    pub resets: Option<u64>,
    /// The belief as weighted samples `[x, y, theta, weight]` (recordings draw them).
    #[serde(default)]
    pub particles: Option<Vec<Particle>>,
    /// The belief as Gaussian hypotheses (recordings draw them).
    #[serde(default)]
    pub hypotheses: Option<Vec<Hypothesis>>,
}

/// A detector's reply to a frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PerceptsReply {
    /// The frame answered (must equal the frame's index).
    pub frame: u64,
    /// The detected objects, in the detector's order.
    pub percepts: Vec<Percept>,
    /// The frame's quality, if the detector evaluates it.
    #[serde(default)]
    pub quality: Option<FrameQuality>,
    /// New sensor controls from the next frame on, if the detector wants a change.
    #[serde(default)]
    pub sensor: Option<SensorControls>,
}

/// Everything a client may write, one JSON object per line.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Reply {
    /// The answer to [`Hello`]: the protocol version the client speaks.
    Ready {
        /// Must equal [`VERSION`].
        protocol: u32,
    },
    /// A localizer's answer to a frame.
    Estimate(EstimateReply),
    /// A detector's answer to a frame.
    Percepts(PerceptsReply),
    /// The client gives up: the run fails with this message.
    Error {
        /// Why.
        message: String,
    },
}
