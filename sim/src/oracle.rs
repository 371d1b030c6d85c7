//! The `oracle` detector: ground truth → percepts with configurable noise, dropout,
//! false positives at confusable objects, range limit, field of view and occlusion (like
//! B-Human's oracled percepts). It lives in the world because it needs the truth; its
//! output is the same [`field::Percepts`] type a real detector produces.

use field::params::{Decl, Flag, Real};
use field::seed::stream_seed;
use field::{Landmark, LandmarkId, Material, ObjectKind, Percept, Percepts, wrap_angle};
use glam::DVec2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use render::visibility::{Target, VISIBLE_MIN, Visibility};
use serde::{Deserialize, Serialize};

/// A simulated sensor's registration: the name the harness selects it by and one line on
/// what it is, listed beside the robot-side detectors (`vision::registry()`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SensorRegistration {
    /// Name to select it by.
    pub name: &'static str,
    /// One line on what it is.
    pub description: &'static str,
    /// Whether it reads rendered frames (the oracle reads ground truth: no).
    pub needs_frames: bool,
}

/// The oracle's registration.
pub const REGISTRATION: SensorRegistration = SensorRegistration {
    name: "oracle",
    description: "ground truth → percepts with noise, dropout, false positives, range, FOV and occlusion",
    needs_frames: false,
};

/// Oracle detector parameters (defaults documented in `docs/scenarios.md`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OracleConfig {
    /// Range noise σ as a share of the true range.
    pub range_sigma_rel: f64,
    /// Range noise floor σ, metres.
    pub range_sigma_m: f64,
    /// Bearing noise σ, radians.
    pub bearing_sigma_rad: f64,
    /// Probability that a visible landmark is not reported.
    pub dropout: f64,
    /// Probability that a reported landmark is given the identity of a confusable one
    /// (the other goal, the other beacon, the mirrored post).
    pub false_positive: f64,
    /// Landmarks farther than this are not seen, metres.
    pub max_range_m: f64,
    /// Require the landmark to project inside the image (field of view).
    pub use_fov: bool,
    /// Hide objects the camera sees less than half of: behind other robots, occluder and
    /// clutter panels, or other landmarks.
    pub use_occlusion: bool,
    /// Report the ball too.
    pub report_ball: bool,
}

impl Default for OracleConfig {
    fn default() -> Self {
        OracleConfig {
            range_sigma_rel: 0.10,
            range_sigma_m: 0.05,
            bearing_sigma_rad: 0.035,
            dropout: 0.1,
            false_positive: 0.0,
            max_range_m: 8.0,
            use_fov: true,
            use_occlusion: true,
            report_ball: true,
        }
    }
}

/// Every key of a scenario's `[oracle]` table, with its default, range, unit and
/// meaning: the scenario loader reads the table through these declarations and
/// `fieldsim params oracle` prints them. Angles are declared in degrees.
pub fn keys() -> Vec<Decl> {
    let d = OracleConfig::default();
    let share = |key, default, doc| Decl::Real(Real::new(key, default, 0.0..=1.0, "", doc));
    vec![
        share(
            "range_sigma_rel",
            d.range_sigma_rel,
            "range σ as a share of the true range",
        ),
        Decl::Real(Real::new(
            "range_sigma_m",
            d.range_sigma_m,
            0.0..=2.0,
            "m",
            "range σ added to the proportional part",
        )),
        Decl::Real(
            Real::new("bearing_sigma_deg", 0.0, 0.0..=45.0, "deg", "bearing σ")
                .with_default_rad(d.bearing_sigma_rad),
        ),
        share(
            "dropout",
            d.dropout,
            "probability that a visible landmark is not reported",
        ),
        share(
            "false_positive",
            d.false_positive,
            "probability that a report gets a confusable landmark's identity",
        ),
        Decl::Real(
            Real::new(
                "max_range_m",
                d.max_range_m,
                0.0..=100.0,
                "m",
                "farther objects are not seen",
            )
            .above_min(),
        ),
        Decl::Flag(Flag::new(
            "use_fov",
            d.use_fov,
            "require the object inside the image",
        )),
        Decl::Flag(Flag::new(
            "use_occlusion",
            d.use_occlusion,
            "hide objects mostly hidden behind robots, panels or other landmarks",
        )),
        Decl::Flag(Flag::new(
            "report_ball",
            d.report_ball,
            "report the ball too",
        )),
    ]
}

/// The oracle detector with its own random stream (`stream_seed(seed, "oracle")`).
///
/// For every landmark of the map (in map order), then the ball (if `report_ball`):
/// * visible when its range from the robot's centre is at most `max_range_m`; with
///   `use_fov`, when its point at half its height (the ball: its centre) projects inside
///   the image of the robot's camera at the capture; with `use_occlusion`, when at least
///   [`VISIBLE_MIN`] of it (of its part in the image, with `use_fov`) is unoccluded as
///   the camera sees it, by the world's visibility model ([`render::visibility`], the one
///   the detection scoring uses): other robots by their footprint up to their height,
///   scripted occluder and clutter panels, and goals and beacons in front of other
///   landmarks (the parts of one goal never hide each other);
/// * a visible object is dropped with probability `dropout`;
/// * with probability `false_positive` a landmark is reported as its confusable twin: the
///   landmark at the position mirrored through the centre spot (the other goal, the
///   diagonally opposite post, the other beacon), with that twin's colour, at the true
///   object's range and bearing;
/// * range and bearing get Gaussian noise, σ_range = `range_sigma_rel`·range +
///   `range_sigma_m` (the range is then clamped at 0) and σ_bearing = `bearing_sigma_rad`;
/// * `landmark` is `None` when another landmark of the same kind has the same colour (a
///   colour detector cannot tell them apart: all goals and posts on `spl-2020`, the two
///   posts of one goal on every field); the ball never has a landmark id;
/// * `quality` = 1 − σ_range / measured range, clamped into `[0, 1]`.
///
/// Every candidate consumes the same four random numbers per frame whether it is visible
/// or not, so the stream does not depend on what the robot happens to see.
pub struct Oracle {
    /// Parameters.
    pub config: OracleConfig,
    rng: ChaCha8Rng,
    /// The world's visibility model with its buffers.
    visibility: Visibility,
    /// Whether `visibility` holds the current frame's scene.
    scene_set: bool,
}

/// The landmark seen instead of `i` by a false positive: the same kind, mirrored through
/// the centre spot (falls back to `i` itself when the map has no such twin).
fn confusable(landmarks: &[Landmark], i: usize) -> usize {
    let me = &landmarks[i];
    let kind = ObjectKind::of_landmark(&me.kind);
    landmarks
        .iter()
        .enumerate()
        .filter(|(j, l)| *j != i && ObjectKind::of_landmark(&l.kind) == kind)
        .min_by(|a, b| {
            let da = (a.1.position + me.position).length();
            let db = (b.1.position + me.position).length();
            da.total_cmp(&db)
        })
        .map_or(i, |(j, _)| j)
}

/// True when another landmark of the same kind has the same colour.
fn ambiguous(landmarks: &[Landmark], i: usize) -> bool {
    let me = &landmarks[i];
    let kind = ObjectKind::of_landmark(&me.kind);
    landmarks.iter().enumerate().any(|(j, l)| {
        j != i && ObjectKind::of_landmark(&l.kind) == kind && l.material == me.material
    })
}

impl Oracle {
    /// An oracle for run `seed`.
    pub fn new(config: OracleConfig, seed: u64) -> Oracle {
        Oracle {
            config,
            rng: ChaCha8Rng::from_seed(stream_seed(seed, "oracle")),
            visibility: Visibility::new(),
            scene_set: false,
        }
    }

    /// Whether the object `target` (its point `p` at height `z_m`) is visible from the
    /// robot (range, field of view, occlusion), per the configuration. Occlusion is the
    /// world's one visibility model ([`render::visibility`]), which the detection scoring
    /// uses too: the solids as drawn (robots by their footprint, scripted occluders and
    /// clutter panels, goals and beacons in front of other landmarks).
    fn visible(&mut self, world: &crate::World, target: Target, p: DVec2, z_m: f64) -> bool {
        let pose = world.truth().pose;
        let range = (p - pose.position()).length();
        if range > self.config.max_range_m {
            return false;
        }
        if self.config.use_fov {
            let cam = world.camera();
            match cam.project_world(&pose, p.extend(z_m)) {
                Some(px) if cam.intrinsics().contains(px) => {}
                _ => return false,
            }
        }
        if self.config.use_occlusion {
            if !self.scene_set {
                self.visibility.begin(&world.scene(), world.camera(), &pose);
                self.scene_set = true;
            }
            let open = if self.config.use_fov {
                self.visibility.measure(target).unoccluded_in_image()
            } else {
                self.visibility.unoccluded(target)
            };
            if open < VISIBLE_MIN {
                return false;
            }
        }
        true
    }

    /// One percept (or none) for an object at `p`; draws exactly four random numbers.
    #[allow(clippy::too_many_arguments)]
    fn candidate(
        &mut self,
        world: &crate::World,
        target: Target,
        p: DVec2,
        z_m: f64,
        kind: ObjectKind,
        material: Material,
        landmark: Option<LandmarkId>,
        out: &mut Percepts,
    ) {
        let c = self.config;
        let u_drop: f64 = self.rng.random();
        let n_range: f64 = self.rng.sample(StandardNormal);
        let n_bearing: f64 = self.rng.sample(StandardNormal);
        if !self.visible(world, target, p, z_m) || u_drop < c.dropout {
            return;
        }
        let (range, bearing) = world.truth().pose.range_bearing_to(p);
        let sigma = c.range_sigma_rel * range + c.range_sigma_m;
        let range_m = (range + sigma * n_range).max(0.0);
        let quality = if range_m > 0.0 {
            (1.0 - sigma / range_m).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.items.push(Percept {
            kind,
            material,
            landmark,
            range_m,
            bearing_rad: wrap_angle(bearing + c.bearing_sigma_rad * n_bearing),
            orientation_rad: None,
            quality,
            population: Vec::new(),
        });
    }

    /// Percepts of what the robot under test can see in the world's current state
    /// (ranges and bearings from the robot's centre, as a real detector reports them);
    /// none while it is off the field for a penalty.
    /// Clears `out` first; allocates nothing when its capacity suffices.
    pub fn detect(&mut self, world: &crate::World, out: &mut field::Percepts) {
        out.clear();
        self.scene_set = false;
        if world.truth().penalized {
            // off the field: it sees nothing (the oracle is a camera too)
            return;
        }
        let landmarks = world.landmarks();
        for (i, l) in landmarks.iter().enumerate() {
            let u_fp: f64 = self.rng.random();
            let shown = if u_fp < self.config.false_positive {
                confusable(landmarks, i)
            } else {
                i
            };
            let s = &landmarks[shown];
            let id = (!ambiguous(landmarks, shown)).then_some(s.id);
            self.candidate(
                world,
                Target::Landmark(i),
                l.position,
                l.height_m / 2.0,
                ObjectKind::of_landmark(&s.kind),
                s.material,
                id,
                out,
            );
        }
        if self.config.report_ball {
            let _: f64 = self.rng.random(); // keep four draws per candidate
            if let Some(b) = world.ball() {
                let material = world.config().field.ball_material;
                self.candidate(
                    world,
                    Target::Ball,
                    b,
                    world.ball_radius_m(),
                    ObjectKind::Ball,
                    material,
                    None,
                    out,
                );
            }
        }
    }
}
