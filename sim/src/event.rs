//! Scripted events on the timeline.

use crate::OdometryNoise;
use field::{Pose2, Side};
use glam::DVec2;
use render::Clutter;
use render::Lighting;

/// Something that happens to the world at a given frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The robot is picked up and put down at `to` (odometry reports nothing of it).
    Kidnap {
        /// Where it is put down, resolved against the true pose when the event fires.
        to: KidnapTarget,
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
    /// A panel appears in the scene for `duration_s` (a referee's legs, a hand), standing
    /// or moving ([`OccluderMotion`]).
    Occluder {
        /// The panel where it appears.
        panel: Clutter,
        /// Duration, seconds.
        duration_s: f64,
        /// How it moves while it is up.
        motion: OccluderMotion,
    },
    /// The ball is kicked: its velocity is set, or an impulse is added to it; rapier and
    /// the rolling friction take it from there.
    Kick {
        /// What the kick does to the ball.
        kick: Kick,
    },
    /// The robot's exposure is forced (e.g. a bad auto-exposure).
    Exposure {
        /// Exposure, milliseconds.
        exposure_ms: f64,
    },
    /// The odometry noise changes from this frame on (slip on a wet patch, a worn joint).
    Odometry {
        /// The new noise model.
        noise: OdometryNoise,
    },
    /// A removal penalty: the robot is taken off the field for `duration_s` (it sees no
    /// frames and walks no odometry meanwhile), then put down on a touchline facing the
    /// field ([`penalty_return`]).
    Penalty {
        /// Time off the field, seconds.
        duration_s: f64,
        /// The touchline it returns on; `None`: the one farther from the ball, or without
        /// a ball the one nearer to where it was removed.
        side: Option<Side>,
        /// Where along the touchline (field x), metres; `None`: [`penalty_return_x`].
        x_m: Option<f64>,
        /// Whether the robot is told (as the SPL GameController tells it) that it is
        /// penalized and, at the return, that it is unpenalized
        /// ([`crate::Observation::penalty_announced`]); it is never told where it is put.
        announced: bool,
    },
    /// Camera frames are lost on their way to the robot: this event's frame and the
    /// following ones, `round(duration_s · frame_rate)` frames in all (at least one).
    /// The world still captures them; the robot gets no image and no percepts of them
    /// ([`crate::Observation::dropped`]); odometry arrives as usual.
    DropFrames {
        /// How long frames are dropped, seconds.
        duration_s: f64,
    },
}

/// How an occluder panel moves while it is up. The panel keeps its shape (its base's
/// direction and length, its heights); what moves is the midpoint of its base.
#[derive(Debug, Clone, PartialEq)]
pub enum OccluderMotion {
    /// It stands where it appeared.
    Still,
    /// At a constant velocity (field frame, m/s) from where it appeared; it may leave the
    /// carpet (and then hides nothing the camera looks at).
    Velocity(DVec2),
    /// Along a polyline at a constant speed: from where it appeared to `points[0]`, then
    /// on through the other points; it stops at the last one.
    Path {
        /// The points its midpoint walks through, field frame, metres (at least one).
        points: Vec<DVec2>,
        /// Its speed along the path, m/s (> 0).
        speed_mps: f64,
    },
}

impl OccluderMotion {
    /// The displacement of the panel `elapsed_s` seconds after it appeared with its
    /// base's midpoint at `start`.
    pub fn offset(&self, start: DVec2, elapsed_s: f64) -> DVec2 {
        match self {
            OccluderMotion::Still => DVec2::ZERO,
            OccluderMotion::Velocity(v) => *v * elapsed_s,
            OccluderMotion::Path { points, speed_mps } => {
                let mut left = speed_mps * elapsed_s;
                let mut at = start;
                for &p in points {
                    let d = at.distance(p);
                    if left < d {
                        return at + (p - at) * (left / d) - start;
                    }
                    left -= d;
                    at = p;
                }
                at - start
            }
        }
    }
}

/// What a `kick` event does to the ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kick {
    /// Sets the ball's velocity (field frame, m/s; zero stops it).
    Velocity(DVec2),
    /// Adds an impulse (field frame, N·s): the velocity changes by impulse / ball mass
    /// ([`crate::world::BALL_MASS_KG`]).
    Impulse(DVec2),
}

/// Where a penalized robot returns (moved to `field::penalty`, which the robot side
/// knows too: the rules are no secret).
pub use field::penalty::{penalty_return, penalty_return_x};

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
            Event::Kick { .. } => "kick",
            Event::Exposure { .. } => "exposure",
            Event::Penalty { .. } => "penalty",
            Event::Odometry { .. } => "odometry",
            Event::DropFrames { .. } => "drop_frames",
        }
    }
}

/// Where a kidnap puts the robot down. Every target is resolved when the event fires,
/// from the true pose at that moment (in closed loop nobody knows it beforehand), and
/// then settled onto a pose the robot may stand on ([`crate::World`]'s module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KidnapTarget {
    /// This pose (field frame).
    At(Pose2),
    /// The current true pose mirrored through the centre spot: `(−x, −y, θ + π)`, the
    /// twin pose of a point-symmetric field.
    Mirror,
    /// Uniform on the carpet with a uniform heading, the footprint inside the carpet and
    /// clear of posts, goal walls, beacons and the other robots; drawn from the world's
    /// stream `"kidnap-random"`.
    Random,
    /// The current true pose composed with this offset, given in the robot frame
    /// (`x` forward, `y` to the left, `theta` counter-clockwise).
    By(Pose2),
}

impl KidnapTarget {
    /// The name of the target's form, as written in scenario files (`to = { … }` is
    /// `"pose"`).
    pub fn name(&self) -> &'static str {
        match self {
            KidnapTarget::At(_) => "pose",
            KidnapTarget::Mirror => "mirror",
            KidnapTarget::Random => "random",
            KidnapTarget::By(_) => "by",
        }
    }
}

impl From<Pose2> for KidnapTarget {
    fn from(p: Pose2) -> KidnapTarget {
        KidnapTarget::At(p)
    }
}

/// A kidnap as it happened ([`crate::World::kidnaps`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KidnapRecord {
    /// The frame it fired at.
    pub frame: u64,
    /// The target as written.
    pub target: KidnapTarget,
    /// The true pose when it fired.
    pub from: Pose2,
    /// The pose the target resolved to.
    pub wanted: Pose2,
    /// Where the robot was put down: `wanted` unless that pose was not one the robot may
    /// stand on (then the nearest one that is, at `wanted`'s heading).
    pub landed: Pose2,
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
