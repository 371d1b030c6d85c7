//! `sim`: the world. Only the harness sees this crate's [`GroundTruth`]; the robot side
//! receives an [`Observation`], made only of types from `field` and `camera`.
//!
//! One call to [`World::step`] advances one camera frame: `substeps` fixed physics ticks
//! (rapier2d with `enhanced-determinism`), the walking engine, odometry with its noise,
//! scripted events, and the rendering of the frame.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod config;
pub mod event;
pub mod odometry;
pub mod oracle;
pub mod placement;
pub mod world;

pub use config::{OtherRobot, OtherWaypoint, WorldConfig};
pub use event::{
    Event, Kick, KidnapRecord, KidnapTarget, OccluderMotion, TimedEvent, penalty_return,
    penalty_return_x,
};
pub use odometry::OdometryNoise;
pub use oracle::{Oracle, OracleConfig};
pub use world::{Command, GroundTruth, Observation, SimError, World};
