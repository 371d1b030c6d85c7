//! `localization`: every localizer behind the [`Localizer`] trait, registered by name.
//!
//! A localizer predicts with odometry (the motion the walking engine believes it made),
//! updates with the frame's [`Percepts`] (which carry the frame's quality), and reports an
//! [`Estimate`]. It is built from a [`RobotSetup`] (crate `robot`) holding only what a
//! robot may know: the field map, its camera, the scenario's announced start pose, its
//! parameters and the robot's own seed. Per frame it gets the odometry of the
//! [`robot::RobotView`] and the detector's percepts. This crate does not depend on `sim`,
//! so ground truth cannot reach it.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod fastmath;
mod gaussian;
mod odometry;
mod sampling;
pub mod sensor;

pub use fastmath::{Level as VectorLevel, cap_level as cap_vector_level};
pub use odometry::DeadReckoning;

use field::{ParamError, Percepts, Pose2};
pub use robot::{RobotSeed, RobotSetup, RobotView};

/// The penalty-return spot nearest `pose` (position distance; ties: the first), for the
/// single-hypothesis localizers' reset when told they are unpenalized.
pub(crate) fn nearest_spot(spots: &[Pose2; 2], pose: &Pose2) -> Pose2 {
    if spots[1].distance(pose) < spots[0].distance(pose) {
        spots[1]
    } else {
        spots[0]
    }
}
use serde::Serialize;
use thiserror::Error;

/// A pose estimate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// Estimated pose.
    pub pose: Pose2,
    /// Covariance of (x, y, θ), row-major; for sample-based filters the sample covariance.
    pub covariance: [[f64; 3]; 3],
    /// Confidence in `[0, 1]` (the localizer's own notion; 0 = lost).
    pub confidence: f64,
}

/// Counters a localizer exposes to the harness.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct LocalizerStats {
    /// Re-initialisations, restarts or injections performed so far.
    pub resets: u64,
}

/// The one interface every localizer implements.
pub trait Localizer: Send {
    /// Registered name.
    fn name(&self) -> &'static str;
    /// Motion update with the odometry step (robot frame of the previous frame).
    fn predict(&mut self, odometry: &Pose2);
    /// Measurement update with this frame's percepts and quality.
    fn update(&mut self, percepts: &Percepts);
    /// Current estimate.
    fn estimate(&self) -> Estimate;
    /// Counters (resets, injections).
    fn stats(&self) -> LocalizerStats {
        LocalizerStats::default()
    }
    /// What the robot has of this frame (time, frame index, camera, whether it lies on
    /// the ground), called before [`Localizer::predict`]. Built-in localizers need only
    /// the odometry they get through `predict` (default: nothing); a localizer served by
    /// another process forwards the rest.
    fn observe(&mut self, _view: &RobotView<'_>) {}
    /// Why this localizer stopped working, if it did: a localizer served by another
    /// process whose process crashed, hung or replied with garbage. The run loop asks
    /// after every frame and fails only this localizer's run, with this message. Built-in
    /// localizers never fail this way (default `None`).
    fn failure(&self) -> Option<String> {
        None
    }
    /// The belief behind the estimate, for recordings (particles, hypotheses), when the
    /// localizer exposes it (default: none).
    fn belief(&self) -> Belief {
        Belief::default()
    }
}

/// A localizer's belief, as far as it exposes it (for recordings: drawn as points and
/// ellipses, never read by the harness's metrics).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Belief {
    /// Weighted samples `(pose, weight)`: particles, or grid cells at their centres.
    pub samples: Vec<(Pose2, f64)>,
    /// Gaussian hypotheses `(mean, covariance of x, y, θ, weight)`.
    pub hypotheses: Vec<(Pose2, [[f64; 3]; 3], f64)>,
}

/// Errors building a localizer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LocalizationError {
    /// No localizer of that name.
    #[error("unknown localizer `{name}`; known: {known}")]
    Unknown {
        /// What was asked for.
        name: String,
        /// The registered names.
        known: String,
    },
    /// A parameter was refused.
    #[error("localizer `{localizer}`: {source}")]
    Param {
        /// The localizer.
        localizer: String,
        /// Why.
        #[source]
        source: ParamError,
    },
}

/// One registered localizer.
pub struct Registration {
    /// Name to select it by.
    pub name: &'static str,
    /// One line on what it is.
    pub description: &'static str,
    build: fn(&RobotSetup<'_>) -> Result<Box<dyn Localizer>, ParamError>,
}

impl Registration {
    /// A registration (for the family modules' tables).
    pub const fn new(
        name: &'static str,
        description: &'static str,
        build: fn(&RobotSetup<'_>) -> Result<Box<dyn Localizer>, ParamError>,
    ) -> Registration {
        Registration {
            name,
            description,
            build,
        }
    }
}

const BASE: &[Registration] = &[Registration::new(
    "odometry",
    "dead reckoning from the scenario's start pose (no vision)",
    |ctx| Ok(Box::new(DeadReckoning::new(ctx)?)),
)];

/// Every localizer, in a fixed order: the base, the Gaussian family (vision, EKF, UKF),
/// the sampling and grid family (Markov, MCL variants).
pub fn registry() -> impl Iterator<Item = &'static Registration> {
    BASE.iter()
        .chain(gaussian::REGISTRATIONS)
        .chain(sampling::REGISTRATIONS)
}

/// Names of every localizer, in registry order.
pub fn names() -> Vec<&'static str> {
    registry().map(|r| r.name).collect()
}

/// Builds a localizer by name; fails on an unknown name or a refused parameter.
pub fn build(name: &str, ctx: &RobotSetup<'_>) -> Result<Box<dyn Localizer>, LocalizationError> {
    let reg = registry()
        .find(|r| r.name == name)
        .ok_or_else(|| LocalizationError::Unknown {
            name: name.to_string(),
            known: names().join(", "),
        })?;
    let param = |source| LocalizationError::Param {
        localizer: name.to_string(),
        source,
    };
    let loc = (reg.build)(ctx).map_err(param)?;
    ctx.params.finish(name).map_err(param)?;
    Ok(loc)
}
