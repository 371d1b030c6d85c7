//! The detectors the harness can select by name. `oracle` lives in the world (it needs
//! ground truth); the real detectors of the `vision` crate get only the rendered frame and
//! the robot's own camera model.

use crate::scenario::Scenario;
use field::{ParamError, Params, Percepts};
use sim::{Oracle, World};

/// Registered detectors: name and one line on what it is.
pub const DETECTORS: &[(&str, &str)] = &[
    (
        "oracle",
        "ground truth → percepts with noise, dropout, false positives, range, FOV and occlusion",
    ),
    (
        "scanlines",
        "colour look-up table, clean-up, vertical scan lines: goals, beacons (band order), ball",
    ),
];

/// Why a detector could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectorError {
    /// No detector of this name.
    #[error("unknown detector `{0}`; known: {known}", known = names().join(", "))]
    Unknown(String),
    /// The detector refused its parameters (`[detector.<name>]`).
    #[error("detector `{name}`: {source}")]
    Params {
        /// Detector name.
        name: String,
        /// What was wrong.
        source: ParamError,
    },
}

/// The error type the run loop names (kept for its `#[from]`): every build error.
pub type UnknownDetector = DetectorError;

/// Names of every detector.
pub fn names() -> Vec<&'static str> {
    DETECTORS.iter().map(|d| d.0).collect()
}

/// Checks a detector name.
pub fn check(name: &str) -> Result<(), UnknownDetector> {
    if DETECTORS.iter().any(|d| d.0 == name) {
        Ok(())
    } else {
        Err(DetectorError::Unknown(name.to_string()))
    }
}

/// A built detector.
pub enum Detector {
    /// The world's oracle.
    Oracle(Oracle),
    /// The vision crate's scan-line detector.
    Scanlines(vision::Scanlines),
}

impl Detector {
    /// Builds the detector `name` for a run of `scenario` with `seed`.
    pub fn build(name: &str, scenario: &Scenario, seed: u64) -> Result<Detector, UnknownDetector> {
        check(name)?;
        let empty = Params::new();
        let params = scenario.detector_params.get(name).unwrap_or(&empty);
        let err = |source| DetectorError::Params {
            name: name.to_string(),
            source,
        };
        match name {
            "scanlines" => {
                let d = vision::Scanlines::new(&scenario.world.field, params).map_err(err)?;
                params.finish("detector scanlines").map_err(err)?;
                Ok(Detector::Scanlines(d))
            }
            _ => Ok(Detector::Oracle(Oracle::new(scenario.oracle, seed))),
        }
    }

    /// Whether the detector needs rendered frames.
    pub fn needs_frames(&self) -> bool {
        match self {
            Detector::Oracle(_) => false,
            Detector::Scanlines(_) => true,
        }
    }

    /// Detects this frame's objects.
    pub fn detect(&mut self, world: &World, out: &mut Percepts) {
        match self {
            Detector::Oracle(o) => o.detect(world, out),
            Detector::Scanlines(d) => d.detect(world.image(), world.camera(), out),
        }
    }
}
