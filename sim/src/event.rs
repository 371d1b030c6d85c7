//! Scripted events on the timeline.

use field::Pose2;
use glam::DVec2;
use render::Clutter;
use render::Lighting;

/// Something that happens to the world at a given frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The robot is picked up and put down at `to` (odometry reports nothing of it).
    Kidnap {
        /// Where it is put down.
        to: Pose2,
    },
    /// The light changes, linearly over `ramp_s` seconds, towards `target`.
    Lighting {
        /// Target lighting.
        target: Lighting,
        /// Ramp duration, seconds (0 = instantly).
        ramp_s: f64,
    },
    /// An impulse on the robot's body (a push by another player).
    Push {
        /// Impulse in the field frame, N·s.
        impulse_ns: DVec2,
    },
    /// The robot falls, lies for `duration_s`, and gets up facing `heading_after_rad`
    /// (field frame), or its old heading plus a random turn when `None`.
    Fall {
        /// Time on the ground, seconds.
        duration_s: f64,
        /// Heading after getting up.
        heading_after_rad: Option<f64>,
    },
    /// Extra motion blur for `duration_s`.
    Blur {
        /// Blur length, pixels.
        px: f64,
        /// Duration, seconds.
        duration_s: f64,
    },
    /// A panel appears in the scene for `duration_s` (a referee's legs, a hand).
    Occluder {
        /// The panel.
        panel: Clutter,
        /// Duration, seconds.
        duration_s: f64,
    },
    /// The robot's exposure is forced (e.g. a bad auto-exposure).
    Exposure {
        /// Exposure, milliseconds.
        exposure_ms: f64,
    },
}

impl Event {
    /// The kind's name, as written in scenario files and in `frames.csv`'s `event` column.
    pub fn kind(&self) -> &'static str {
        match self {
            Event::Kidnap { .. } => "kidnap",
            Event::Lighting { .. } => "lighting",
            Event::Push { .. } => "push",
            Event::Fall { .. } => "fall",
            Event::Blur { .. } => "blur",
            Event::Occluder { .. } => "occluder",
            Event::Exposure { .. } => "exposure",
        }
    }
}

/// An event and the camera frame at whose start it fires.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedEvent {
    /// Frame index (0-based).
    pub frame: u64,
    /// What happens.
    pub event: Event,
}

/// Direction of a push given as a point to push towards (helper for scenario files).
pub fn impulse_towards(from: DVec2, to: DVec2, magnitude_ns: f64) -> DVec2 {
    (to - from).normalize_or_zero() * magnitude_ns
}
