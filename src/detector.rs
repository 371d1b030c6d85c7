//! The detectors the harness can select by name, and how a run feeds them.
//!
//! Two kinds, in one table ([`detectors`]): the simulated sensor `oracle`, which lives in
//! the world because it reads ground truth (`sim::oracle`), and the robot-side detectors
//! of `vision::registry()` (`scanlines`, `ga-*`), which are built from a
//! `robot::RobotSetup` and each frame get only a `robot::RobotView` (the frame, the
//! robot's own camera model, its sensor controls): [`Detector`] composes the two.
//!
//! Every real detector reads the parameter `calibration` (`static`, the default, or
//! `auto`; the command line's `--calibration` sets it for every detector of a batch).
//! A detector may ask for new sensor controls (automatic calibration choosing an
//! exposure): [`Detector::detect`] returns them and the run loop sends them with the next
//! command, so the world applies them from the frame after next.

use crate::scenario::Scenario;
use camera::SensorControls;
use field::{Kinds, ObjectKind, ParamError, Params, Percepts};
use robot::RobotView;
use sim::{Oracle, World};
use std::collections::BTreeMap;

/// Every detector: name and one line on what it is (the simulated sensor first, then the
/// robot-side registry in its order).
pub fn detectors() -> impl Iterator<Item = (&'static str, &'static str)> {
    let oracle = sim::oracle::REGISTRATION;
    std::iter::once((oracle.name, oracle.description))
        .chain(vision::registry().map(|r| (r.name, r.description)))
}

/// Whether detector `name` reads rendered frames, from its registration (`None` for an
/// unknown name): the simulated sensor does not, every `vision` detector does.
pub fn needs_frames(name: &str) -> Option<bool> {
    let oracle = sim::oracle::REGISTRATION;
    if name == oracle.name {
        return Some(oracle.needs_frames);
    }
    vision::registry()
        .find(|r| r.name == name)
        .map(|r| r.needs_frames)
}

/// Filter calibration modes of the real detectors (parameter `calibration`).
pub const CALIBRATIONS: &[&str] = vision::frontend::CALIBRATION_MODES;

/// Why a detector could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DetectorError {
    /// No detector of this name.
    #[error("unknown detector `{0}`; known: {known}", known = names().join(", "))]
    Unknown(String),
    /// An external detector (`exec:PATH`) could not be used or started.
    #[error("{0}")]
    External(String),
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
    detectors().map(|d| d.0).collect()
}

/// Checks a detector name (an `exec:PATH` name: that PATH is an executable file).
pub fn check(name: &str) -> Result<(), UnknownDetector> {
    if crate::external::is_exec(name) {
        crate::external::check(name).map_err(DetectorError::External)
    } else if detectors().any(|d| d.0 == name) {
        Ok(())
    } else {
        Err(DetectorError::Unknown(name.to_string()))
    }
}

/// The parameters detector `name` gets in a run of `scenario`: the scenario's
/// `[detector.NAME]` table, then the command line's `NAME.KEY=VALUE`.
pub fn params_for(name: &str, scenario: &Scenario, overrides: &BTreeMap<String, Params>) -> Params {
    crate::scenario::component_params(&scenario.detector_params, name, overrides)
}

/// A built detector: the world's simulated sensor, or a robot-side detector.
pub enum Detector {
    /// The world's oracle: reads ground truth from the world.
    Simulated(Box<Oracle>),
    /// A robot-side detector (`vision`): sees only the robot's view.
    Robot(Box<dyn vision::Detector>),
    /// A robot-side detector served by another process (`exec:PATH`): sees only the
    /// robot's view, like [`Detector::Robot`], and may fail ([`Detector::failure`]).
    External(Box<crate::external::ExecDetector>),
}

impl Detector {
    /// Builds the detector `name` for a run of `scenario` with run seed `seed`, with the
    /// parameters of [`params_for`]. The oracle's stream comes from the world root, a
    /// robot-side detector's from the robot seed ([`crate::boundary`]).
    pub fn build(
        name: &str,
        scenario: &Scenario,
        seed: u64,
        overrides: &BTreeMap<String, Params>,
    ) -> Result<Detector, UnknownDetector> {
        Self::build_with(name, scenario, seed, &params_for(name, scenario, overrides))
    }

    /// Builds the detector `name` for a run of `scenario` with `seed` and exactly
    /// `params` (which then hold the declarations it read: `fieldsim params`).
    pub fn build_with(
        name: &str,
        scenario: &Scenario,
        seed: u64,
        params: &Params,
    ) -> Result<Detector, UnknownDetector> {
        check(name)?;
        if name == sim::oracle::REGISTRATION.name {
            params
                .finish(&format!("detector {name}"))
                .map_err(|source| DetectorError::Params {
                    name: name.to_string(),
                    source,
                })?;
            let root = crate::boundary::world_root(seed);
            return Ok(Detector::Simulated(Box::new(Oracle::new(
                scenario.oracle,
                root,
            ))));
        }
        let landmarks = scenario.world.field.landmarks();
        let setup = crate::boundary::setup(
            scenario,
            &landmarks,
            crate::boundary::robot_seed(seed),
            params,
        );
        if crate::external::is_exec(name) {
            return crate::external::ExecDetector::start(name, &setup)
                .map(|d| Detector::External(Box::new(d)))
                .map_err(DetectorError::External);
        }
        match vision::build(name, &setup) {
            Ok(d) => Ok(Detector::Robot(d)),
            Err(vision::DetectorError::Param { source, .. }) => Err(DetectorError::Params {
                name: name.to_string(),
                source,
            }),
            Err(vision::DetectorError::Unknown { name, .. }) => Err(DetectorError::Unknown(name)),
        }
    }

    /// The kinds of object the detector reports on its field (the detection tables count
    /// visible objects only of these): the oracle every kind (but the ball without
    /// `report_ball`), a robot-side detector what it declares, an external one every kind.
    pub fn reports(&self) -> Kinds {
        match self {
            Detector::Simulated(o) if !o.config.report_ball => Kinds::ALL.without(ObjectKind::Ball),
            Detector::Simulated(_) => Kinds::ALL,
            Detector::Robot(d) => d.reports(),
            Detector::External(d) => vision::Detector::reports(d.as_ref()),
        }
    }

    /// Whether the detector needs rendered frames.
    pub fn needs_frames(&self) -> bool {
        match self {
            Detector::Simulated(_) => false,
            Detector::Robot(d) => d.needs_frames(),
            Detector::External(_) => true,
        }
    }

    /// Why the detector stopped working, if it did (an external detector's process
    /// crashed, hung or replied with garbage): the run loop fails every run it feeds.
    pub fn failure(&self) -> Option<&str> {
        match self {
            Detector::External(d) => d.failure(),
            _ => None,
        }
    }

    /// Detects this frame's objects into `out`. Returns the sensor controls the detector
    /// wants from now on, if it wants a change (the run loop sends them with the next
    /// command). The simulated sensor reads `world`; a robot-side detector sees only
    /// `view`, what the robot itself has ([`crate::boundary::view`]).
    pub fn detect(
        &mut self,
        world: &World,
        view: &RobotView<'_>,
        out: &mut Percepts,
    ) -> Option<SensorControls> {
        match self {
            Detector::Simulated(o) => {
                o.detect(world, out);
                None
            }
            Detector::Robot(d) => d.detect(view, out),
            Detector::External(d) => vision::Detector::detect(d.as_mut(), view, out),
        }
    }
}

/// Whether every number in `p` is finite (range, bearing, quality, orientation, GA
/// population, frame-quality features): the run loop's guard against a detector's NaN.
pub fn percepts_finite(p: &Percepts) -> bool {
    p.items.iter().all(|x| {
        x.range_m.is_finite()
            && x.bearing_rad.is_finite()
            && x.quality.is_finite()
            && x.orientation_rad.is_none_or(f64::is_finite)
            && x.population.iter().all(|g| {
                g.d_m.is_finite()
                    && g.alpha_rad.is_finite()
                    && g.beta_rad.is_finite()
                    && g.theta_rad.is_finite()
                    && g.fitness.is_finite()
            })
    }) && p
        .quality
        .as_ref()
        .is_none_or(|q| q.features.iter().all(|f| f.is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use field::{FrameQuality, GaIndividual, Percept, QualityClass, preset::FieldMap};

    #[test]
    fn percepts_finite_catches_a_nan_anywhere() {
        let field = FieldMap::preset("four-legged-2007").unwrap();
        let lm = &field.landmarks()[0];
        let good = Percepts {
            items: vec![Percept::of_landmark(lm, 2.0, 0.1, true)],
            quality: Some(FrameQuality {
                class: QualityClass::High,
                features: vec![1.0, 2.0],
            }),
        };
        assert!(percepts_finite(&good));
        let mut bad = good.clone();
        bad.items[0].range_m = f64::NAN;
        assert!(!percepts_finite(&bad));
        let mut bad = good.clone();
        bad.items[0].population.push(GaIndividual {
            d_m: 1.0,
            alpha_rad: 0.0,
            beta_rad: 0.0,
            theta_rad: f64::INFINITY,
            fitness: 0.5,
        });
        assert!(!percepts_finite(&bad));
        let mut bad = good;
        bad.quality.as_mut().unwrap().features[1] = f32::NAN;
        assert!(!percepts_finite(&bad));
    }
}
