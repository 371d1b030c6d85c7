//! `robot`: the robot boundary, as types. Everything robot code (detectors, localizers)
//! receives crosses it through this crate:
//!
//! * [`RobotSetup`], once, when a component is built: the field map a team would know,
//!   the robot's camera model at rest, the frame rate, the announced start pose (if
//!   any), the robot's own [`RobotSeed`] and the component's parameters;
//! * [`RobotView`], every frame: the frame (if rendered), the robot's own camera model
//!   and measured head joints at the capture, the sensor controls the frame was captured
//!   with, odometry, whether it lies on the ground, the capture its percepts come from,
//!   what the GameController tells it (penalized or playing), time, and the field map.
//!
//! Nothing here can name the world: this crate depends on `field` and `camera` only, and
//! `tests/boundary.rs` fails if any crate under `agents/` reaches `sim`, `render` or the
//! harness. Ground truth, the clutter beyond the carpet, the other robots and the world's
//! random streams have no way in.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use camera::{CameraModel, CameraPreset, Frame, HeadJoints, SensorControls};
use field::{FieldMap, Landmark, Params, Pose2, RobotSpec};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

/// The robot's own seed: an opaque root from which robot code derives its named random
/// streams. The harness derives it from the run seed one-way (so no world stream can be
/// recomputed from it); robot code cannot read the value, only derive streams.
#[derive(Clone, Copy, PartialEq, Eq)]
pub struct RobotSeed(u64);

impl RobotSeed {
    /// A robot seed with root `root` (the harness derives the root; tests pick one).
    pub const fn from_root(root: u64) -> RobotSeed {
        RobotSeed(root)
    }

    /// The 32-byte ChaCha seed of the stream `purpose` (`field::seed::stream_seed` over
    /// this root).
    pub fn stream(&self, purpose: &str) -> [u8; 32] {
        field::seed::stream_seed(self.0, purpose)
    }

    /// A ChaCha8 generator on the stream `purpose`.
    pub fn rng(&self, purpose: &str) -> ChaCha8Rng {
        ChaCha8Rng::from_seed(self.stream(purpose))
    }
}

impl std::fmt::Debug for RobotSeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RobotSeed(..)")
    }
}

/// What a robot component may know when it is built.
#[derive(Debug, Clone)]
pub struct RobotSetup<'a> {
    /// The field map (no clutter, no other robots).
    pub field: &'a FieldMap,
    /// The field's landmark map (`field.landmarks()`).
    pub landmarks: &'a [Landmark],
    /// The robot's camera model at rest (head joints zero, body upright): intrinsics and
    /// mounting.
    pub camera: CameraModel,
    /// Camera frames per second (one [`RobotView`] per frame).
    pub frame_rate_hz: f64,
    /// The start pose the scenario announces (the robot is placed there by hand), or
    /// `None` when it is not announced. A localizer doing global localization ignores it.
    pub start: Option<Pose2>,
    /// The robot's own seed.
    pub seed: RobotSeed,
    /// The component's parameters (the scenario's table, then the command line's).
    pub params: &'a Params,
}

impl<'a> RobotSetup<'a> {
    /// The announced start pose, or the centre spot facing the opponent goal when none is
    /// announced (where a tracker that needs a prior starts; it must then relocalize).
    pub fn start_or_centre(&self) -> Pose2 {
        self.start.unwrap_or(Pose2::IDENTITY)
    }

    /// A setup for tests and examples: `field` and its landmarks, `params`, the camera of
    /// [`example_camera`], 30 frames/s, start announced at `start`, seed root 0.
    pub fn example(
        field: &'a FieldMap,
        landmarks: &'a [Landmark],
        start: Pose2,
        params: &'a Params,
    ) -> RobotSetup<'a> {
        RobotSetup {
            field,
            landmarks,
            camera: example_camera(),
            frame_rate_hz: 30.0,
            start: Some(start),
            seed: RobotSeed::from_root(0),
            params,
        }
    }
}

/// The AIBO ERS-7's camera model at rest (for tests and examples).
pub fn example_camera() -> CameraModel {
    let robot = RobotSpec::preset("aibo-ers7").expect("the aibo-ers7 preset exists");
    let preset = CameraPreset::preset(&robot.camera).expect("its camera preset exists");
    CameraModel::for_robot(&preset, &robot)
}

/// What the robot has for one camera frame.
#[derive(Debug, Clone, Copy)]
pub struct RobotView<'a> {
    /// Frame index (0-based).
    pub frame_index: u64,
    /// Time of capture, seconds.
    pub t_s: f64,
    /// The captured frame; `None` when the run does not render (e.g. a batch whose
    /// detector needs no frames).
    pub frame: Option<&'a Frame>,
    /// The robot's own camera model at the capture, with the measured head joints.
    pub camera: &'a CameraModel,
    /// The measured head joints at the capture.
    pub head: HeadJoints,
    /// The sensor controls the frame was captured with.
    pub sensor: SensorControls,
    /// Odometry: the motion since the previous frame as the walking engine believes it,
    /// in the robot frame of the previous frame.
    pub odometry: Pose2,
    /// Whether the robot lies on the ground (its IMU tells it).
    pub fallen: bool,
    /// The capture whose percepts the localizers are handed with this view: this frame's
    /// own when percepts arrive at once, an earlier capture under percept latency
    /// (`[sensor] latency_ms`: the percepts of the capture at `t` arrive with the first
    /// frame at or after `t` + latency), `None` when no percepts arrive with this frame
    /// (the frame was dropped, the robot is penalized, or the next percepts are still on
    /// their way). A detector is handed the view of the frame it detects in: `Some` of
    /// this frame, or `None` when it gets no frame. Odometry is never delayed.
    pub percepts_from: Option<Capture>,
    /// What the GameController tells the robot about its own state: [`GameState::Penalized`]
    /// while it is off the field for a penalty it is told of (`announced = true` on the
    /// scenario's `penalty` event), [`GameState::Playing`] otherwise. The frame on which
    /// it turns from `Penalized` back to `Playing` is the one on which the robot has been
    /// put down again: on one of the touchline spots the rules allow
    /// (`field::penalty_return_spots`), which one it is not told.
    pub game_state: GameState,
    /// The field map.
    pub field: &'a FieldMap,
}

/// The robot's game state as the GameController announces it (only the part a localizer
/// uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum GameState {
    /// On the field (or penalized without being told).
    #[default]
    Playing,
    /// Told it is penalized: it is off the field.
    Penalized,
}

/// Watches [`RobotView::game_state`] for the moment a penalty it was told of ends: the
/// robot has just been put down on a touchline spot.
#[derive(Debug, Clone, Copy, Default)]
pub struct PenaltyWatch {
    penalized: bool,
}

impl PenaltyWatch {
    /// Takes in a frame's view; true on the first frame `Playing` again after
    /// `Penalized`.
    pub fn unpenalized(&mut self, view: &RobotView<'_>) -> bool {
        let now = view.game_state == GameState::Penalized;
        let back = self.penalized && !now;
        self.penalized = now;
        back
    }
}

/// Which camera capture something comes from: its frame index and capture time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capture {
    /// Frame index (0-based).
    pub frame_index: u64,
    /// Time of capture, seconds.
    pub t_s: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_by_purpose_and_root_and_the_debug_text_hides_the_root() {
        let a = RobotSeed::from_root(1);
        assert_ne!(a.stream("mcl"), a.stream("ga-cellular"));
        assert_ne!(a.stream("mcl"), RobotSeed::from_root(2).stream("mcl"));
        assert_eq!(a.stream("mcl"), field::seed::stream_seed(1, "mcl"));
        assert_eq!(format!("{a:?}"), "RobotSeed(..)");
    }

    #[test]
    fn start_or_centre_uses_the_announced_start() {
        let f = FieldMap::four_legged_2007();
        let lm = f.landmarks();
        let p = Params::new();
        let mut s = RobotSetup::example(&f, &lm, Pose2::new(1.0, 2.0, 0.5), &p);
        assert_eq!(s.start_or_centre(), Pose2::new(1.0, 2.0, 0.5));
        s.start = None;
        assert_eq!(s.start_or_centre(), Pose2::IDENTITY);
    }
}
