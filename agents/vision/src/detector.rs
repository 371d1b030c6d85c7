//! Detectors behind one trait, registered by name (shaped like `localization`'s
//! localizers): a new detector is one file plus one line in [`REGISTRATIONS`].
//!
//! A [`Detector`] is built from a [`RobotSetup`] (the field map, the robot's camera, its
//! own seed, its parameters) and each frame gets a [`RobotView`] (the frame, the robot's
//! camera model at the capture, the sensor controls the frame was captured with, ...):
//! what the robot has, nothing of the world. It writes the frame's [`Percepts`] and may
//! ask for new sensor controls (automatic calibration choosing an exposure), which the
//! run loop sends with the next command.
//!
//! Every detector here runs on the shared [`Frontend`] ([`OnFrontend`]): segmentation
//! with static or automatically calibrated filters (parameter `calibration`), image
//! quality, and the exposure request; the detector proper scans the segmentation.
//!
//! The simulated `oracle` sensor is not here: it reads ground truth, so it lives in the
//! world (`sim::oracle`) and the harness lists it beside these.

use crate::frontend::Frontend;
use crate::ga::{GaDetector, GaVariant};
use crate::scanlines::Scanlines;
use camera::SensorControls;
use field::{FieldMap, Kinds, ObjectKind, ParamError, Percepts};
use robot::{RobotSetup, RobotView};
use thiserror::Error;

/// The one interface every robot-side detector implements.
pub trait Detector: Send {
    /// Registered name.
    fn name(&self) -> &'static str;
    /// Whether the detector needs rendered frames (the run loop may skip the renderer
    /// otherwise).
    fn needs_frames(&self) -> bool;
    /// Detects this frame's objects into `out` (replacing its percepts). Returns the
    /// sensor controls the detector wants from the next frame on, if it wants a change.
    fn detect(&mut self, view: &RobotView<'_>, out: &mut Percepts) -> Option<SensorControls>;
    /// The kinds of object it reports on its field (the detection tables count visible
    /// objects only of these: a detector that reports whole goals is not scored on their
    /// posts). Every kind unless the detector says otherwise.
    fn reports(&self) -> Kinds {
        Kinds::ALL
    }
}

/// Errors building a detector.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DetectorError {
    /// No detector of that name.
    #[error("unknown detector `{name}`; known: {known}")]
    Unknown {
        /// What was asked for.
        name: String,
        /// The registered names.
        known: String,
    },
    /// A parameter was refused.
    #[error("detector `{detector}`: {source}")]
    Param {
        /// The detector.
        detector: String,
        /// Why.
        #[source]
        source: ParamError,
    },
}

/// One registered detector.
pub struct Registration {
    /// Name to select it by.
    pub name: &'static str,
    /// One line on what it is.
    pub description: &'static str,
    /// Whether it reads rendered frames (every detector on the [`Frontend`] does): a
    /// scenario with `render = false` refuses it before any run starts.
    pub needs_frames: bool,
    build: fn(&RobotSetup<'_>) -> Result<Box<dyn Detector>, ParamError>,
}

impl Registration {
    /// A registration of a detector that reads rendered frames.
    pub const fn new(
        name: &'static str,
        description: &'static str,
        build: fn(&RobotSetup<'_>) -> Result<Box<dyn Detector>, ParamError>,
    ) -> Registration {
        Registration {
            name,
            description,
            needs_frames: true,
            build,
        }
    }

    /// The same registration for a detector that reads no frames.
    pub const fn without_frames(self) -> Registration {
        Registration {
            needs_frames: false,
            ..self
        }
    }
}

/// What the genetic-algorithm goal detectors report: goals, and beacons where the field
/// has them (never posts; the ball only with `ga-ball`).
pub fn ga_reports(field: &FieldMap) -> Kinds {
    let k = Kinds::NONE.with(ObjectKind::Goal);
    if field.beacons.is_empty() {
        k
    } else {
        k.with(ObjectKind::Beacon)
    }
}

fn ga(setup: &RobotSetup<'_>, variant: GaVariant) -> Result<Box<dyn Detector>, ParamError> {
    let frontend = Frontend::new(setup.params)?;
    let detector = GaDetector::new(setup.field, variant, setup.params, setup.seed)?;
    Ok(Box::new(OnFrontend {
        name: variant.name(),
        frontend,
        reports: ga_reports(setup.field),
        detector,
    }))
}

/// Every robot-side detector, in a fixed order.
pub const REGISTRATIONS: &[Registration] = &[
    Registration::new(
        "scanlines",
        "colour look-up table, clean-up, vertical scan lines: goals, beacons (band order), ball",
        |setup| {
            let frontend = Frontend::new(setup.params)?;
            let detector = Scanlines::new(setup.field, setup.params)?;
            Ok(Box::new(OnFrontend {
                name: "scanlines",
                frontend,
                reports: detector.reports(),
                detector,
            }))
        },
    ),
    Registration::new(
        "ga-panmictic",
        "genetic algorithm per plausible goal/beacon (d, α, β, θ), panmictic, no restarts",
        |setup| ga(setup, GaVariant::Panmictic),
    ),
    Registration::new(
        "ga-panmictic-restarts",
        "genetic algorithm, panmictic, restart after 25 % non-improving generations",
        |setup| ga(setup, GaVariant::PanmicticRestarts),
    ),
    Registration::new(
        "ga-cellular",
        "genetic algorithm, cellular (line ordered by d, neighbours cross), no restarts",
        |setup| ga(setup, GaVariant::Cellular),
    ),
    Registration::new(
        "ga-cellular-restarts",
        "genetic algorithm, cellular, restart after 25 % non-improving generations",
        |setup| ga(setup, GaVariant::CellularRestarts),
    ),
    Registration::new(
        "ga-ball",
        "genetic algorithm per plausible goal/beacon and the ball (d, α, β), panmictic, restarts",
        |setup| {
            let frontend = Frontend::new(setup.params)?;
            let detector = GaDetector::new(
                setup.field,
                GaVariant::PanmicticRestarts,
                setup.params,
                setup.seed,
            )?
            .with_ball(setup.field, setup.seed);
            Ok(Box::new(OnFrontend {
                name: "ga-ball",
                frontend,
                reports: ga_reports(setup.field).with(ObjectKind::Ball),
                detector,
            }))
        },
    ),
];

/// Every detector, in registry order.
pub fn registry() -> impl Iterator<Item = &'static Registration> {
    REGISTRATIONS.iter()
}

/// Names of every detector, in registry order.
pub fn names() -> Vec<&'static str> {
    registry().map(|r| r.name).collect()
}

/// Builds a detector by name from `setup` (whose `params` are the detector's); fails on
/// an unknown name or a refused or unread parameter.
pub fn build(name: &str, setup: &RobotSetup<'_>) -> Result<Box<dyn Detector>, DetectorError> {
    let reg = registry()
        .find(|r| r.name == name)
        .ok_or_else(|| DetectorError::Unknown {
            name: name.to_string(),
            known: names().join(", "),
        })?;
    let param = |source| DetectorError::Param {
        detector: name.to_string(),
        source,
    };
    let d = (reg.build)(setup).map_err(param)?;
    setup
        .params
        .finish(&format!("detector {name}"))
        .map_err(param)?;
    Ok(d)
}

/// A back end that scans the front end's segmentation.
pub trait Segmented: Send {
    /// Detects into `out` (replacing its percepts) from the segmentation of the frame
    /// seen through `camera`.
    fn detect_segmented(
        &mut self,
        seg: &crate::segment::Segmenter,
        camera: &camera::CameraModel,
        out: &mut Percepts,
    );
}

impl Segmented for Scanlines {
    fn detect_segmented(
        &mut self,
        seg: &crate::segment::Segmenter,
        camera: &camera::CameraModel,
        out: &mut Percepts,
    ) {
        Scanlines::detect_segmented(self, seg, camera, out);
    }
}

impl Segmented for GaDetector {
    fn detect_segmented(
        &mut self,
        seg: &crate::segment::Segmenter,
        camera: &camera::CameraModel,
        out: &mut Percepts,
    ) {
        // reuse last frame's population vectors
        self.recycle(out);
        GaDetector::detect_segmented(self, seg, camera, out);
    }
}

/// A detector with the [`Frontend`] it runs on: the front end segments the frame with
/// static or automatically calibrated filters (parameter `calibration`), computes the
/// frame's image quality (`Percepts.quality`) and may request an exposure; the detector
/// scans the front end's segmentation.
pub struct OnFrontend<D> {
    /// Registered name.
    pub name: &'static str,
    /// Segmentation, calibration, image quality.
    pub frontend: Frontend,
    /// The kinds of object the detector reports on its field ([`Detector::reports`]).
    pub reports: Kinds,
    /// The detector proper.
    pub detector: D,
}

impl<D: Segmented> Detector for OnFrontend<D> {
    fn name(&self) -> &'static str {
        self.name
    }

    fn needs_frames(&self) -> bool {
        true
    }

    fn reports(&self) -> Kinds {
        self.reports
    }

    fn detect(&mut self, view: &RobotView<'_>, out: &mut Percepts) -> Option<SensorControls> {
        let Some(frame) = view.frame else {
            // not rendered: nothing seen
            out.clear();
            return None;
        };
        let OnFrontend {
            frontend, detector, ..
        } = self;
        frontend.run(frame, &view.sensor, out, |seg, out| {
            detector.detect_segmented(seg, view.camera, out)
        })
    }
}
