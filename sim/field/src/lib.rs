//! `field`: what is known about the field, to world and robot alike.
//!
//! Field presets (`four-legged-2007`, `spl-2008`, `spl-2020`) as data, the landmark map
//! the localizers use, robot presets, the [`Pose2`] type with angle helpers, the
//! [`Percept`] type that every detector produces and every localizer consumes, and the
//! [`Params`] bag through which scenarios and the command line configure components, and
//! the one odometry motion-noise model ([`MotionNoise`]) of the world and the localizers.
//!
//! Units: metres, radians, seconds, unless a name says otherwise. Field frame: origin at
//! the centre spot, x towards the sky-blue (second) goal, y to the left, θ counter-clockwise.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod geometry;
pub mod material;
pub mod motion;
pub mod params;
pub mod penalty;
pub mod percept;
pub mod preset;
pub mod robot;

pub use geometry::{Pose2, angle_diff, wrap_angle};
pub use material::Material;
pub use motion::MotionNoise;
pub use params::{ParamError, ParamValue, Params};
pub use penalty::{penalty_return, penalty_return_spots, penalty_return_x};
pub use percept::{FrameQuality, GaIndividual, Kinds, ObjectKind, Percept, Percepts, QualityClass};
pub use preset::{
    Beacon, End, FieldError, FieldMap, Goal, GoalKind, Landmark, LandmarkId, LandmarkKind,
    LineSegment, Side,
};
pub use robot::{Footprint, RobotError, RobotSpec};
pub mod command;
pub mod seed;
pub use command::WalkCommand;
