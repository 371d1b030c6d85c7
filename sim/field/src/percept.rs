//! What detectors tell localizers: one [`Percept`] per detected object, plus the frame's
//! quality. Every detector (the world's `oracle`, the vision crate's detectors) produces
//! this type, and every localizer consumes it; it carries nothing from ground truth.

use crate::material::Material;
use crate::preset::{Landmark, LandmarkId, LandmarkKind};
use serde::{Deserialize, Serialize};

/// What kind of object a percept is of, as far as the detector can tell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ObjectKind {
    /// A whole goal (its centre).
    Goal,
    /// A single goal post.
    Post,
    /// A beacon.
    Beacon,
    /// The ball.
    Ball,
}

impl ObjectKind {
    /// The kind of percept a landmark of this kind produces.
    pub fn of_landmark(kind: &LandmarkKind) -> ObjectKind {
        match kind {
            LandmarkKind::Goal { .. } => ObjectKind::Goal,
            LandmarkKind::Post { .. } => ObjectKind::Post,
            LandmarkKind::Beacon { .. } => ObjectKind::Beacon,
        }
    }
}

impl ObjectKind {
    /// Every kind, in the detection tables' order.
    pub const ALL: [ObjectKind; 4] = [
        ObjectKind::Goal,
        ObjectKind::Post,
        ObjectKind::Beacon,
        ObjectKind::Ball,
    ];

    const fn bit(self) -> u8 {
        match self {
            ObjectKind::Goal => 1,
            ObjectKind::Post => 2,
            ObjectKind::Beacon => 4,
            ObjectKind::Ball => 8,
        }
    }
}

/// A set of object kinds: which kinds a detector reports (the detection tables count
/// visible objects only of those).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Kinds(u8);

impl Kinds {
    /// Every kind.
    pub const ALL: Kinds = Kinds(15);
    /// No kind.
    pub const NONE: Kinds = Kinds(0);

    /// This set and `k`.
    #[must_use]
    pub const fn with(self, k: ObjectKind) -> Kinds {
        Kinds(self.0 | k.bit())
    }

    /// This set without `k`.
    #[must_use]
    pub const fn without(self, k: ObjectKind) -> Kinds {
        Kinds(self.0 & !k.bit())
    }

    /// Whether `k` is in the set.
    pub const fn contains(self, k: ObjectKind) -> bool {
        self.0 & k.bit() != 0
    }
}

/// One individual of a genetic-algorithm detector's final population.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GaIndividual {
    /// Camera-to-object distance gene, metres.
    pub d_m: f64,
    /// Horizontal angle offset gene, radians.
    pub alpha_rad: f64,
    /// Vertical angle offset gene, radians.
    pub beta_rad: f64,
    /// Goal orientation gene, radians (0 for objects without orientation).
    pub theta_rad: f64,
    /// Fitness in `[0, 1]`.
    pub fitness: f64,
}

/// One detected object, relative to the robot (range and bearing from the robot's
/// centre on the ground, bearing counter-clockwise from the robot's heading).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Percept {
    /// What was seen.
    pub kind: ObjectKind,
    /// Its colour as the detector classified it.
    pub material: Material,
    /// The landmark, when the detector can tell which one it is; `None` when it cannot
    /// (a white post on the symmetric field): localizers then consider every landmark of
    /// this kind and colour.
    pub landmark: Option<LandmarkId>,
    /// Ground distance from the robot's centre, metres.
    pub range_m: f64,
    /// Bearing from the robot's heading, radians.
    pub bearing_rad: f64,
    /// Orientation of the object seen from the camera (goals), radians, if measured.
    pub orientation_rad: Option<f64>,
    /// Detector's confidence in `[0, 1]`.
    pub quality: f64,
    /// A GA detector's final population (empty for other detectors).
    pub population: Vec<GaIndividual>,
}

impl Percept {
    /// A full-quality percept of `landmark` at the given range and bearing, carrying its
    /// id when `identified` (else only its kind and colour), with no orientation and no GA
    /// population: what tests, benches and exact drivers feed the localizers.
    pub fn of_landmark(
        landmark: &Landmark,
        range_m: f64,
        bearing_rad: f64,
        identified: bool,
    ) -> Percept {
        Percept {
            kind: ObjectKind::of_landmark(&landmark.kind),
            material: landmark.material,
            landmark: identified.then_some(landmark.id),
            range_m,
            bearing_rad,
            orientation_rad: None,
            quality: 1.0,
            population: Vec::new(),
        }
    }
}

/// Image-quality class of a frame (thesis §4.2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum QualityClass {
    /// Trust odometry.
    Low,
    /// Standard update.
    Medium,
    /// Trust vision.
    High,
}

impl QualityClass {
    /// Name used in logs.
    pub fn name(self) -> &'static str {
        match self {
            QualityClass::Low => "low",
            QualityClass::Medium => "medium",
            QualityClass::High => "high",
        }
    }
}

/// Quality of a frame: its class and the numeric features it was derived from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameQuality {
    /// Low / medium / high.
    pub class: QualityClass,
    /// Features (segmentation statistics), in the detector's documented order.
    pub features: Vec<f32>,
}

/// Everything a detector reports for one frame.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Percepts {
    /// Detected objects, in the detector's deterministic order.
    pub items: Vec<Percept>,
    /// The frame's quality, when the detector evaluates it.
    pub quality: Option<FrameQuality>,
}

impl Percepts {
    /// Percepts of landmarks (everything but the ball).
    pub fn landmarks(&self) -> impl Iterator<Item = &Percept> {
        self.items.iter().filter(|p| p.kind != ObjectKind::Ball)
    }

    /// Empties the list, keeping its allocation.
    pub fn clear(&mut self) {
        self.items.clear();
        self.quality = None;
    }
}
