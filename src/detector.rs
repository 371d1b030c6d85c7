//! The detectors the harness can select by name. `oracle` lives in the world (it needs
//! ground truth); the real detectors of the `vision` crate get only the rendered frame,
//! the robot's own camera model and its own sensor settings.
//!
//! Every real detector reads the parameter `calibration` (`static`, the default, or
//! `auto`; the command line's `--calibration` sets it for every detector of a batch).
//! A detector may ask for new camera sensor settings (automatic calibration choosing an
//! exposure): [`Detector::detect`] returns them and the run loop sends them with the next
//! command, so the world applies them from the frame after next.

use crate::scenario::Scenario;
use camera::SensorControls;
use field::{ParamError, Params, Percepts};
use sim::{Oracle, World};
use std::collections::BTreeMap;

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
    (
        "ga-panmictic",
        "genetic algorithm per plausible goal/beacon (d, α, β, θ), panmictic, no restarts",
    ),
    (
        "ga-panmictic-restarts",
        "genetic algorithm, panmictic, restart after 25 % non-improving generations",
    ),
    (
        "ga-cellular",
        "genetic algorithm, cellular (ring ordered by d, neighbours cross), no restarts",
    ),
    (
        "ga-cellular-restarts",
        "genetic algorithm, cellular, restart after 25 % non-improving generations",
    ),
];

/// Filter calibration modes of the real detectors (parameter `calibration`).
pub const CALIBRATIONS: &[&str] = &["static", "auto"];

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

/// The parameters detector `name` gets in a run of `scenario`: the scenario's
/// `[detector.NAME]` table, then the command line's `NAME.KEY=VALUE`.
pub fn params_for(name: &str, scenario: &Scenario, overrides: &BTreeMap<String, Params>) -> Params {
    let base = scenario
        .detector_params
        .get(name)
        .cloned()
        .unwrap_or_default();
    match overrides.get(name) {
        Some(o) => base.merged(o),
        None => base,
    }
}

/// A built detector.
// one per run: the oracle's size does not matter, the vision detectors are boxed
#[allow(clippy::large_enum_variant)]
pub enum Detector {
    /// The world's oracle.
    Oracle(Oracle),
    /// The vision crate's scan-line detector on its front end.
    Scanlines(Box<OnFrontend<vision::Scanlines>>),
    /// One of the vision crate's genetic-algorithm detectors (`ga-*`) on its front end.
    Ga(Box<OnFrontend<vision::GaDetector>>),
}

/// A vision-crate detector with the [`vision::Frontend`] it runs on: the front end
/// segments the frame with static or automatically calibrated filters (parameter
/// `calibration`), computes the frame's image quality (`Percepts.quality`) and may request
/// an exposure; the detector scans the front end's segmentation.
pub struct OnFrontend<D> {
    /// Segmentation, calibration, image quality.
    pub frontend: vision::Frontend,
    /// The detector proper.
    pub detector: D,
}

impl Detector {
    /// Builds the detector `name` for a run of `scenario` with `seed`, with the
    /// parameters of [`params_for`].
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
        let err = |source| DetectorError::Params {
            name: name.to_string(),
            source,
        };
        let component = format!("detector {name}");
        match name {
            "scanlines" => {
                let frontend = vision::Frontend::new(params).map_err(err)?;
                let d = vision::Scanlines::new(&scenario.world.field, params).map_err(err)?;
                params.finish(&component).map_err(err)?;
                Ok(Detector::Scanlines(Box::new(OnFrontend {
                    frontend,
                    detector: d,
                })))
            }
            ga if vision::GaVariant::from_name(ga).is_some() => {
                let variant = vision::GaVariant::from_name(ga).expect("checked by the guard");
                let frontend = vision::Frontend::new(params).map_err(err)?;
                let d = vision::GaDetector::new(&scenario.world.field, variant, params, seed)
                    .map_err(err)?;
                params.finish(&component).map_err(err)?;
                Ok(Detector::Ga(Box::new(OnFrontend {
                    frontend,
                    detector: d,
                })))
            }
            _ => {
                params.finish(&component).map_err(err)?;
                Ok(Detector::Oracle(Oracle::new(scenario.oracle, seed)))
            }
        }
    }

    /// Whether the detector needs rendered frames.
    pub fn needs_frames(&self) -> bool {
        match self {
            Detector::Oracle(_) => false,
            Detector::Scanlines(_) => true,
            Detector::Ga(_) => true,
        }
    }

    /// Detects this frame's objects into `out`. Returns the sensor settings the detector
    /// wants from now on, if it wants a change (the run loop sends them with the next
    /// command). Real detectors see only `world.image()`, `world.camera()` and
    /// `world.sensor()` — what the robot itself has.
    pub fn detect(&mut self, world: &World, out: &mut Percepts) -> Option<SensorControls> {
        match self {
            Detector::Oracle(o) => {
                o.detect(world, out);
                None
            }
            Detector::Scanlines(d) => {
                let OnFrontend { frontend, detector } = &mut **d;
                let camera = world.camera();
                frontend.run(world.image(), &world.sensor(), out, |seg, out| {
                    detector.detect_segmented(seg, camera, out)
                })
            }
            Detector::Ga(d) => {
                let OnFrontend { frontend, detector } = &mut **d;
                let camera = world.camera();
                frontend.run(world.image(), &world.sensor(), out, |seg, out| {
                    detector.recycle(out);
                    detector.detect_segmented(seg, camera, out)
                })
            }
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
