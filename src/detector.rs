//! The detectors the harness can select by name. `oracle` lives in the world (it needs
//! ground truth); the real detectors of the `vision` crate plug in here as they land.

use crate::scenario::Scenario;
use field::Percepts;
use sim::{Oracle, World};

/// Registered detectors: name and one line on what it is.
pub const DETECTORS: &[(&str, &str)] = &[(
    "oracle",
    "ground truth → percepts with noise, dropout, false positives, range, FOV and occlusion",
)];

/// Error for an unknown detector name.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown detector `{0}`; known: {known}", known = names().join(", "))]
pub struct UnknownDetector(pub String);

/// Names of every detector.
pub fn names() -> Vec<&'static str> {
    DETECTORS.iter().map(|d| d.0).collect()
}

/// Checks a detector name.
pub fn check(name: &str) -> Result<(), UnknownDetector> {
    if DETECTORS.iter().any(|d| d.0 == name) {
        Ok(())
    } else {
        Err(UnknownDetector(name.to_string()))
    }
}

/// A built detector.
pub enum Detector {
    /// The world's oracle.
    Oracle(Oracle),
}

impl Detector {
    /// Builds the detector `name` for a run of `scenario` with `seed`.
    pub fn build(name: &str, scenario: &Scenario, seed: u64) -> Result<Detector, UnknownDetector> {
        check(name)?;
        Ok(Detector::Oracle(Oracle::new(scenario.oracle, seed)))
    }

    /// Whether the detector needs rendered frames.
    pub fn needs_frames(&self) -> bool {
        match self {
            Detector::Oracle(_) => false,
        }
    }

    /// Detects this frame's objects.
    pub fn detect(&mut self, world: &World, out: &mut Percepts) {
        match self {
            Detector::Oracle(o) => o.detect(world, out),
        }
    }
}
