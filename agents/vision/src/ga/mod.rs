//! The genetic-algorithm detectors (thesis §4.1.1–4.1.2, §6.2; methods §2.3–2.4):
//! `ga-panmictic`, `ga-panmictic-restarts`, `ga-cellular`, `ga-cellular-restarts`, and
//! `ga-ball` (panmictic with restarts, with a population for the ball too:
//! [`GaDetector::with_ball`]).
//!
//! One small GA per *plausible* object per frame: an object (a goal colour, a beacon) is
//! plausible when the cleaned segmentation holds at least `min_pixels` pixels of each of
//! its colour classes; other objects' populations are not evolved.
//!
//! # Individuals
//! Real-valued genes relative to the camera ([`Genes`]): **d**, the horizontal distance
//! from the camera to the object's reference point (a goal: the centre of its goal line
//! on the ground; a beacon: its axis on the ground); **α**, the azimuth of that point
//! from the camera's heading (counter-clockwise); **β**, the vertical angle of the point
//! below the optical axis (the point's depression below the horizontal is γ + β, γ the
//! camera tilt [`CameraModel::tilt_rad`], so an evolved β lets the object float above or
//! sink below the floor); **θ** for goals, the goal's facing direction relative to the
//! line of sight from the goal to the camera (0 = seen face-on, counter-clockwise
//! positive). With `derived_beta = true` β is not evolved but computed from d and the
//! tilt, `β = atan(z_camera / d) − γ` (the reference point on the floor).
//!
//! # Fitness
//! `min(|P∩F| / |P|, |P∩F| / |F|)` with P the image pixels of the projected 3-D model
//! (see [`model`]; clipped to the image) and F the cleaned pixels of the object's colour
//! classes (a beacon: its two band colours, each band counted against its own class).
//! Both counts come from per-class integral images built once per frame, so one
//! evaluation costs a few projections and a few O(1) rectangle look-ups. **White goals**
//! (spl-2020) share their class with every field line and the ball, so there F is only
//! the white that can be a goal seen from below its top ([`white_goal_mask`]): the white
//! above the horizon, and below it the white of column runs that cross the horizon (the
//! posts); lines and ball lie on the ground, wholly below the horizon. The seeding
//! statistics (count, centroid) are those of that mask too. With the camera at or above
//! the goal's top, or no horizon, F is all white.
//!
//! # Evolution
//! Population `population` (12), `generations` (24), roulette-wheel selection with
//! replacement, one-point crossover over the gene vector with probability `crossover`
//! (1.0), per-gene mutation with probability `mutation` (0.05) adding a normal deviate of
//! `mutation_scale` (0.1) × the gene's range, generational replacement without elitism
//! (the best individual ever evaluated is remembered for the output). Restart variants
//! re-initialise the population (filter-seeded / random, no clones) when the best has not
//! improved for `restart_share` (0.25) × `generations` generations. Then hill climbing
//! on the best: `hill_climb_steps` (8) rounds of ± `hill_climb_step` (0.02) × range on
//! each gene, first improvement taken, steps halved after a round without one.
//!
//! **Cellular** variants: each generation the population is ordered by d on a line (a
//! ring cut between the nearest and the farthest individual, which never mate: the
//! thesis allows crossover only between similar individuals); the child of cell i has
//! both parents drawn (roulette) from i's neighbourhood: i and its immediate neighbours
//! (one at either end), extended along the line while the neighbour's d is within
//! `cell_window` (0.25) × the population's current d spread (at most a quarter of the
//! population on each side) — the neighbourhood size is computed from the population each
//! generation.
//!
//! # Initial population
//! Each individual is drawn from one of three sources: cloned from this object's last
//! recognised population with CloneProb = max(0, MW − MW · NFWU / MNF) (`mw` 0.5, `mnf`
//! 10; NFWU = frames since the object was last recognised, minus one, so 0 when it was
//! recognised in the previous frame; no previous population: 0); seeded from the colour
//! filter with `seeded_share` (0.66) × (1 − CloneProb): d from the pixel count (`count ≈
//! area · fx · fy / d²`), α and β from the centroid's ray, each jittered (d by ±25 %, α, β
//! by ±0.05 rad, θ uniform); otherwise uniformly random in the gene ranges. Clones are
//! stored as robot-frame ground points, so the head's own motion between frames (known
//! from its joints) is compensated; the robot's walking (odometry) is not, as in the thesis.
//!
//! # Output
//! One [`Percept`] per object whose best fitness exceeds `threshold` (0.1) and whose
//! projection is not mostly covered by that of an object explaining more pixels
//! (`overlap`, see [`GaParams`]):
//! the landmark
//! when the colour tells which goal / beacon, range and bearing of the best individual's
//! reference point from the robot's centre, `orientation_rad` = θ for goals, `quality` =
//! the best fitness, and `population` = the final population, the hill-climbed best in
//! place of the worst at index 0. **Population entries are in the percept's frame**:
//! `d_m` is the ground range from the robot's centre and `alpha_rad` the bearing from the
//! robot's heading (like `range_m` / `bearing_rad`), `beta_rad` and `theta_rad` are the
//! genes (β derived when `derived_beta`).
//!
//! Randomness: one `ChaCha8Rng` per detector, on the robot seed's stream `"ga-<variant>"`.
//! Nothing allocates per frame once the buffers have the frame's size and the percepts'
//! populations are recycled (see [`GaDetector::recycle`]).

mod evolve;
pub mod model;
pub mod sat;

use crate::colour::{ColourClass, ColourTables, Lut, N_CLASSES};
use crate::segment::{CLEANUP_K, Segmenter};
use camera::{CameraModel, ColourSpace, Frame};
use field::params::{Flag, Int, Real};
use field::preset::FieldMap;
use field::{GaIndividual, ParamError, Params, Percept, Percepts};
use glam::DVec2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use robot::RobotSeed;

pub use model::{GaObject, Shape};
pub use sat::Integral;

/// The four GA detectors.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GaVariant {
    /// Panmictic population, no restarts.
    Panmictic,
    /// Panmictic population with restarts.
    PanmicticRestarts,
    /// Cellular (ring ordered by d), no restarts.
    Cellular,
    /// Cellular with restarts.
    CellularRestarts,
}

impl GaVariant {
    /// Every variant, in registry order.
    pub const ALL: [GaVariant; 4] = [
        GaVariant::Panmictic,
        GaVariant::PanmicticRestarts,
        GaVariant::Cellular,
        GaVariant::CellularRestarts,
    ];

    /// The harness name (`ga-panmictic`, ...), also the random stream's label.
    pub fn name(self) -> &'static str {
        match self {
            GaVariant::Panmictic => "ga-panmictic",
            GaVariant::PanmicticRestarts => "ga-panmictic-restarts",
            GaVariant::Cellular => "ga-cellular",
            GaVariant::CellularRestarts => "ga-cellular-restarts",
        }
    }

    /// The variant of a harness name.
    pub fn from_name(name: &str) -> Option<GaVariant> {
        Self::ALL.into_iter().find(|v| v.name() == name)
    }

    /// Whether the population is cellular.
    pub fn cellular(self) -> bool {
        matches!(self, GaVariant::Cellular | GaVariant::CellularRestarts)
    }

    /// Whether the restart schedule is on.
    pub fn restarts(self) -> bool {
        matches!(
            self,
            GaVariant::PanmicticRestarts | GaVariant::CellularRestarts
        )
    }
}

/// GA parameters (scenario `[detector.ga-…]`, command line `-p ga-….KEY=VALUE`); the
/// defaults are the thesis's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaParams {
    /// `population`: individuals (12; 2 ..= 256).
    pub population: usize,
    /// `generations`: generations (24; 1 ..= 1000).
    pub generations: usize,
    /// `mutation`: per-gene mutation probability (0.05; 0 ..= 1).
    pub mutation: f64,
    /// `mutation_scale`: mutation deviate's σ as a share of the gene's range (0.1;
    /// 0.001 ..= 1).
    pub mutation_scale: f64,
    /// `crossover`: probability that a pair is crossed (1.0; 0 ..= 1).
    pub crossover: f64,
    /// `restart_share`: generations without improvement, as a share of `generations`,
    /// that trigger a restart in the `-restarts` variants (0.25; 0.01 ..= 1).
    pub restart_share: f64,
    /// `mw`: maximum clone probability (0.5; 0 ..= 1).
    pub mw: f64,
    /// `mnf`: frames after which nothing is cloned (10; 1 ..= 10000).
    pub mnf: u32,
    /// `seeded_share`: share of the non-cloned individuals seeded from the colour filter
    /// (0.66; 0 ..= 1; the rest are random).
    pub seeded_share: f64,
    /// `derived_beta`: compute β from d and the camera tilt instead of evolving it (false).
    pub derived_beta: bool,
    /// `hill_climb_steps`: hill-climbing rounds on the best (8; 0 ..= 100).
    pub hill_climb_steps: usize,
    /// `hill_climb_step`: first hill-climbing step as a share of the gene's range (0.02;
    /// 0.0001 ..= 0.5).
    pub hill_climb_step: f64,
    /// `cell_window`: cellular neighbourhood window as a share of the population's d
    /// spread (0.25; 0 ..= 1).
    pub cell_window: f64,
    /// `min_pixels`: pixels of each of an object's classes for it to be plausible (20;
    /// 1 ..= 1000000).
    pub min_pixels: u32,
    /// `threshold`: a percept is emitted when the best fitness exceeds this (0.1; 0 ..= 1).
    pub threshold: f64,
    /// `overlap`: a detection is dropped when at least this share of its projection's
    /// bounding box lies inside the box of a detection of another object that explains
    /// more of the frame's object-coloured pixels (larger |P ∩ F|; ties: higher fitness)
    /// (0.3; 0 ..= 1; 1 drops only fully covered ones). Not in the thesis (its GA ran on
    /// the SPL field, without beacons): beacon bands have the goal colours, so on the
    /// four-legged field a small far goal and the other beacon both fit a beacon, and a
    /// tiny goal on one band can even be fitter than the beacon on both.
    pub overlap: f64,
    /// `d_min_m`: smallest d (0.3 m; 0.05 ..= 5).
    pub d_min_m: f64,
    /// `d_max_m`: largest d (default: the carpet's diagonal; `d_min_m` ..= 50).
    pub d_max_m: f64,
    /// `alpha_margin_deg` (held in radians): α ranges over ± (half the horizontal field
    /// of view + this) (28.65° = 0.5 rad; 0 ..= 90°), so the reference point of a partly
    /// seen goal may lie off-image.
    pub alpha_margin_rad: f64,
    /// `beta_margin_deg` (held in radians): evolved β ranges over ± (half the vertical
    /// field of view + this) (17.19° = 0.3 rad; 0 ..= 90°).
    pub beta_margin_rad: f64,
    /// `strip_px`: largest slope error of one projection strip, pixels (2; 0.5 ..= 64;
    /// see [`model`]).
    pub strip_px: f64,
    /// `max_strips`: most strips per model panel (16; 1 ..= 256).
    pub max_strips: usize,
    /// `cleanup_k`: segmentation clean-up neighbour count for [`GaDetector::detect`] (2;
    /// 0 ..= 8, see [`crate::segment`]).
    pub cleanup_k: u8,
}

impl GaParams {
    /// Reads the parameters for `field` (defaults and ranges in the field docs).
    pub fn from_params(p: &Params, field: &FieldMap) -> Result<GaParams, ParamError> {
        let diag = (field.carpet_length_m.powi(2) + field.carpet_width_m.powi(2)).sqrt();
        let d_min_m = p.real(Real::new(
            "d_min_m",
            0.3,
            0.05..=5.0,
            "m",
            "smallest distance gene d",
        ))?;
        Ok(GaParams {
            population: p.int(Int::new("population", 12, 2..=256, "", "individuals per object"))? as usize,
            generations: p.int(Int::new("generations", 24, 1..=1000, "", "generations per frame"))? as usize,
            mutation: p.real(Real::new("mutation", 0.05, 0.0..=1.0, "", "per-gene mutation probability"))?,
            mutation_scale: p.real(Real::new("mutation_scale", 0.1, 0.001..=1.0, "", "σ of a mutation as a share of the gene's range"))?,
            crossover: p.real(Real::new("crossover", 1.0, 0.0..=1.0, "", "probability that a pair is crossed"))?,
            restart_share: p.real(Real::new("restart_share", 0.25, 0.01..=1.0, "", "(-restarts) generations without improvement, as a share of generations, before a restart"))?,
            mw: p.real(Real::new("mw", 0.5, 0.0..=1.0, "", "maximum clone probability"))?,
            mnf: p.int(Int::new("mnf", 10, 1..=10_000, "frames", "frames after which nothing is cloned"))? as u32,
            seeded_share: p.real(Real::new("seeded_share", 0.66, 0.0..=1.0, "", "share of the non-cloned individuals seeded from the colour filter"))?,
            derived_beta: p.flag(Flag::new("derived_beta", false, "compute β from d and the camera tilt instead of evolving it"))?,
            hill_climb_steps: p.int(Int::new("hill_climb_steps", 8, 0..=100, "", "hill-climbing rounds on the best individual"))? as usize,
            hill_climb_step: p.real(Real::new("hill_climb_step", 0.02, 0.0001..=0.5, "", "first hill-climbing step as a share of the gene's range"))?,
            cell_window: p.real(Real::new("cell_window", 0.25, 0.0..=1.0, "", "(cellular) neighbourhood window as a share of the population's d spread"))?,
            min_pixels: p.int(Int::new("min_pixels", 20, 1..=1_000_000, "px", "pixels of each of an object's colours for it to be plausible"))? as u32,
            threshold: p.real(Real::new("threshold", 0.1, 0.0..=1.0, "", "a percept is emitted when the best fitness exceeds this"))?,
            overlap: p.real(Real::new("overlap", 0.3, 0.0..=1.0, "", "share of a detection's box inside a better one's that drops it"))?,
            d_min_m,
            d_max_m: p.real(
                Real::new("d_max_m", 50.0, 0.05..=50.0, "m", "largest distance gene d (default: the carpet's diagonal)")
                    .with_default(diag.max(d_min_m))
                    .at_least("d_min_m", d_min_m),
            )?,
            alpha_margin_rad: p.angle(
                Real::new("alpha_margin_deg", 0.0, 0.0..=90.0, "deg", "α ranges over ± (half the horizontal field of view + this)")
                    .with_default_rad(0.5),
            )?,
            beta_margin_rad: p.angle(
                Real::new("beta_margin_deg", 0.0, 0.0..=90.0, "deg", "evolved β ranges over ± (half the vertical field of view + this)")
                    .with_default_rad(0.3),
            )?,
            strip_px: p.real(Real::new("strip_px", 2.0, 0.5..=64.0, "px", "largest slope error of one projection strip"))?,
            max_strips: p.int(Int::new("max_strips", 16, 1..=256, "", "most strips per model panel"))? as usize,
            cleanup_k: p.int(CLEANUP_K)? as u8,
        })
    }
}

/// An individual's genes, relative to the camera (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Genes {
    /// Horizontal camera-to-reference-point distance, metres.
    pub d_m: f64,
    /// Azimuth from the camera's heading, radians.
    pub alpha_rad: f64,
    /// Angle below the optical axis, radians.
    pub beta_rad: f64,
    /// Goal orientation, radians (0 for beacons).
    pub theta_rad: f64,
}

impl Genes {
    /// The genes of a reference point at robot-frame ground position `target` (on the
    /// floor) with goal orientation `theta_rad`, for `camera`.
    pub fn for_target(camera: &CameraModel, target: DVec2, theta_rad: f64) -> Genes {
        let c = camera.position_in_robot();
        let fwd = camera.rotation_in_robot().x_axis;
        let psi = libm::atan2(fwd.y, fwd.x);
        let rel = target - c.truncate();
        let d = rel.length();
        Genes {
            d_m: d,
            alpha_rad: field::angle_diff(libm::atan2(rel.y, rel.x), psi),
            beta_rad: derived_beta(camera, d),
            theta_rad,
        }
    }

    /// The reference point's ground position in the robot frame.
    pub fn ground_point(&self, camera: &CameraModel) -> DVec2 {
        model::Placement::of(self, camera).reference.truncate()
    }
}

/// β of a reference point on the floor at horizontal distance `d_m`:
/// `atan(z_camera / d) − γ`.
pub fn derived_beta(camera: &CameraModel, d_m: f64) -> f64 {
    libm::atan2(camera.position_in_robot().z, d_m.max(1e-6)) - camera.tilt_rad()
}

/// What is kept per object between frames.
#[derive(Debug, Clone, Default)]
struct ObjectState {
    /// Last recognised population: robot-frame ground point, depression (γ + β), θ.
    last: Vec<[f64; 4]>,
    /// Frame index of the last recognition.
    last_seen: Option<u64>,
}

/// One object's detection before the overlap check.
#[derive(Debug, Clone)]
struct Candidate {
    object: usize,
    percept: Percept,
    bbox: [i32; 4],
    /// |P ∩ F| of the best individual: how many of the frame's object-coloured pixels it
    /// explains.
    hits: u64,
}

/// A genetic-algorithm detector (one of the [`GaVariant`]s).
#[derive(Debug, Clone)]
pub struct GaDetector {
    variant: GaVariant,
    params: GaParams,
    objects: Vec<GaObject>,
    states: Vec<ObjectState>,
    lut_ycbcr: Lut,
    lut_yuv: Lut,
    seg: Segmenter,
    sats: [Integral; N_CLASSES],
    used: [bool; N_CLASSES],
    stats: [crate::segment::ClassStats; N_CLASSES],
    rng: ChaCha8Rng,
    work: evolve::Work,
    pool: Vec<Vec<GaIndividual>>,
    candidates: Vec<Candidate>,
    frame: u64,
    /// The goal material is white (spl-2020): F of the goals is [`white_goal_mask`]'s.
    white_goals: bool,
    /// Goal height, metres (the white-goal mask is used while the camera is lower).
    goal_height_m: f64,
    /// Reused class buffer of the white-goal mask.
    mask: Vec<u8>,
}

impl GaDetector {
    /// Builds the detector for `field` with the committed default colour tables.
    pub fn new(
        field: &FieldMap,
        variant: GaVariant,
        params: &Params,
        seed: RobotSeed,
    ) -> Result<GaDetector, ParamError> {
        Self::with_tables(field, variant, params, seed, &ColourTables::defaults())
    }

    /// Builds the detector with explicit colour tables (used by [`detect`](Self::detect)).
    pub fn with_tables(
        field: &FieldMap,
        variant: GaVariant,
        params: &Params,
        seed: RobotSeed,
        tables: &ColourTables,
    ) -> Result<GaDetector, ParamError> {
        let params = GaParams::from_params(params, field)?;
        let objects = GaObject::of_field(field);
        let white_goals = objects_white_goals(&objects);
        let mut used = [false; N_CLASSES];
        for o in &objects {
            used[o.class as usize] = true;
            used[o.lower_class as usize] = true;
        }
        used[ColourClass::None as usize] = false;
        Ok(GaDetector {
            variant,
            params,
            states: vec![ObjectState::default(); objects.len()],
            objects,
            lut_ycbcr: Lut::build(&tables.ycbcr),
            lut_yuv: Lut::build(&tables.yuv),
            seg: Segmenter::new(0, 0, params.cleanup_k),
            sats: Default::default(),
            used,
            stats: Default::default(),
            rng: ChaCha8Rng::from_seed(seed.stream(variant.name())),
            work: evolve::Work::new(params.population),
            pool: Vec::new(),
            candidates: Vec::with_capacity(8),
            frame: 0,
            white_goals,
            goal_height_m: field.goal.height_m,
            mask: Vec::new(),
        })
    }

    /// Adds the ball ([`GaObject::ball`], thesis §6.2.1, Tables 6.1 and 6.4) to the
    /// objects, last, and moves the random stream to `"ga-ball"` (the `ga-ball`
    /// detector: panmictic with restarts, as in the thesis's experiment 1). The ball is
    /// plausible with `min_pixels` orange pixels; it takes no part in the overlap check
    /// (its colour is no other object's).
    pub fn with_ball(mut self, field: &FieldMap, seed: RobotSeed) -> GaDetector {
        let ball = GaObject::ball(field);
        self.used[ball.class as usize] = true;
        self.objects.push(ball);
        self.states.push(ObjectState::default());
        self.rng = ChaCha8Rng::from_seed(seed.stream("ga-ball"));
        self
    }

    /// The variant.
    pub fn variant(&self) -> GaVariant {
        self.variant
    }

    /// The parameters in use.
    pub fn params(&self) -> &GaParams {
        &self.params
    }

    /// The objects this detector keeps populations for, in percept order.
    pub fn objects(&self) -> &[GaObject] {
        &self.objects
    }

    /// The segmentation of the last [`detect`](Self::detect).
    pub fn segmenter(&self) -> &Segmenter {
        &self.seg
    }

    /// Segments `frame` with the detector's own segmenter and the committed colour
    /// tables, and replaces `out` with this frame's percepts (its populations recycled).
    pub fn detect(&mut self, frame: &Frame, camera: &CameraModel, out: &mut Percepts) {
        self.recycle(out);
        let lut = match frame.colour_space {
            ColourSpace::YCbCr => &self.lut_ycbcr,
            ColourSpace::Yuv => &self.lut_yuv,
        };
        let mut seg = std::mem::replace(&mut self.seg, Segmenter::new(0, 0, 0));
        seg.segment(frame, lut);
        self.detect_segmented(&seg, camera, out);
        self.seg = seg;
    }

    /// Clears `out`, keeping its percepts' population vectors for this detector's next
    /// percepts (call it instead of `out.clear()` to avoid per-frame allocation).
    pub fn recycle(&mut self, out: &mut Percepts) {
        for p in out.items.drain(..) {
            if p.population.capacity() > 0 {
                let mut v = p.population;
                v.clear();
                self.pool.push(v);
            }
        }
        out.clear();
    }

    /// Runs the GAs over an already segmented frame (cleaned classes and statistics of
    /// `seg`), appending this frame's percepts to `out`. Counts as one frame for the
    /// clone schedule.
    pub fn detect_segmented(&mut self, seg: &Segmenter, camera: &CameraModel, out: &mut Percepts) {
        self.frame += 1;
        self.load(seg);
        if seg.width() == 0 || seg.height() == 0 {
            return;
        }
        self.mask_white_goals(seg, camera);
        for i in 0..self.objects.len() {
            let obj = &self.objects[i];
            let (cls, n) = obj.classes();
            if cls[..n]
                .iter()
                .any(|c| self.stats[*c as usize].count < self.params.min_pixels)
            {
                continue;
            }
            let state = &self.states[i];
            let nfwu = state
                .last_seen
                .map(|f| self.frame.saturating_sub(f + 1))
                .unwrap_or(u64::MAX);
            let clone_prob = if state.last.is_empty() || nfwu == u64::MAX {
                0.0
            } else {
                (self.params.mw - self.params.mw * nfwu as f64 / self.params.mnf as f64).max(0.0)
            };
            let ctx = evolve::Context {
                obj,
                camera,
                sats: &self.sats,
                stats: &self.stats,
                params: &self.params,
                variant: self.variant,
                clone_prob,
                clones: &state.last,
            };
            let best = self.work.run(&ctx, &mut self.rng);
            if best.fit <= self.params.threshold {
                continue;
            }
            let mut pop = self
                .pool
                .pop()
                .unwrap_or_else(|| Vec::with_capacity(self.params.population));
            self.work.final_population(&ctx, &best, &mut pop);
            let counts = self.work.counts(&ctx, &best);
            let p = evolve::genes_of(&ctx, &best).ground_point(camera);
            self.candidates.push(Candidate {
                object: i,
                bbox: counts.bbox,
                hits: counts.hits,
                percept: Percept {
                    kind: obj.kind,
                    material: obj.material,
                    landmark: obj.landmark,
                    range_m: p.length(),
                    bearing_rad: libm::atan2(p.y, p.x),
                    orientation_rad: obj.has_theta().then_some(best.g[3]),
                    quality: best.fit,
                    population: pop,
                },
            });
        }
        // overlap check against every candidate explaining more pixels (ties: the fitter
        // one), then percepts in object order
        let n = self.candidates.len();
        for k in 0..n {
            let c = &self.candidates[k];
            let ball = |i: usize| self.objects[i].kind == field::ObjectKind::Ball;
            let covered = !ball(c.object)
                && self.candidates.iter().any(|o| {
                    let stronger = o.hits > c.hits
                        || (o.hits == c.hits && o.percept.quality > c.percept.quality);
                    !ball(o.object)
                        && o.object != c.object
                        && stronger
                        && covered_share(&c.bbox, &o.bbox) >= self.params.overlap
                });
            if covered {
                let v = std::mem::take(&mut self.candidates[k].percept.population);
                self.pool.push(v);
                self.candidates[k].percept.quality = -1.0;
            }
        }
        for c in self.candidates.drain(..) {
            if c.percept.quality < 0.0 {
                continue;
            }
            let state = &mut self.states[c.object];
            state.last_seen = Some(self.frame);
            state.last.clear();
            for g in &c.percept.population {
                let q = DVec2::new(libm::cos(g.alpha_rad), libm::sin(g.alpha_rad)) * g.d_m;
                state
                    .last
                    .push([q.x, q.y, camera.tilt_rad() + g.beta_rad, g.theta_rad]);
            }
            out.items.push(c.percept);
        }
    }

    /// Builds the integral images of the object classes with at least `min_pixels`
    /// pixels in `seg` (the others are emptied: no object using them is plausible; done by
    /// [`detect_segmented`](Self::detect_segmented); call it before
    /// [`fitness_of`](Self::fitness_of) on a segmentation of your own).
    pub fn load(&mut self, seg: &Segmenter) {
        let (w, h) = (seg.width(), seg.height());
        let stats = seg.all_stats();
        for (c, sat) in self.sats.iter_mut().enumerate() {
            if self.used[c] && stats[c].count >= self.params.min_pixels {
                sat.build(seg.cleaned(), w, h, c as u8);
            } else {
                sat.clear();
            }
        }
        self.stats = *seg.all_stats();
    }

    /// On a field with white goals, replaces the white class's integral image and
    /// statistics (F of the goals) by those of [`white_goal_mask`], while the camera is
    /// lower than the goals (then they cross the horizon); the segmentation must have
    /// been [`load`](Self::load)ed. Done by [`detect_segmented`](Self::detect_segmented).
    pub fn mask_white_goals(&mut self, seg: &Segmenter, camera: &CameraModel) {
        let c = ColourClass::White as usize;
        if !self.white_goals
            || camera.position_in_robot().z >= self.goal_height_m
            || self.stats[c].count < self.params.min_pixels
        {
            return;
        }
        let Some(hz) = camera.horizon() else { return };
        let (w, h) = (seg.width(), seg.height());
        self.stats[c] = white_goal_mask(seg, &hz, &mut self.mask);
        if self.stats[c].count >= self.params.min_pixels {
            self.sats[c].build(&self.mask, w, h, c as u8);
        } else {
            self.sats[c].clear();
        }
    }

    /// The fitness of `genes` for object `object` (index into
    /// [`objects`](Self::objects)) in the last loaded segmentation, seen by `camera`. β is
    /// taken from the genes as given (also with `derived_beta`); 0 for an object that is
    /// not plausible in that segmentation. For tests and analysis:
    /// it uses a projection buffer of its own (allocates).
    pub fn fitness_of(&self, genes: &Genes, object: usize, camera: &CameraModel) -> f64 {
        let raster = evolve::raster(&self.params);
        let place = model::Placement::of(genes, camera);
        model::Projector::default()
            .count(&self.objects[object], &place, camera, &self.sats, &raster)
            .fitness()
    }
}

/// Whether some goal object is white (its pixels share a class with the field lines).
fn objects_white_goals(objects: &[GaObject]) -> bool {
    objects
        .iter()
        .any(|o| o.kind == field::ObjectKind::Goal && o.class == ColourClass::White)
}

/// The white pixels that can belong to a goal seen from below its top, into `mask` (a
/// class buffer of the segmentation's size: white's id where kept, 0 elsewhere), and
/// their statistics: every white pixel above the horizon `hz` (the crossbar, the upper
/// posts), and below it only the white of a column's run (white runs separated by
/// unclassified pixels only, joined) that crosses the horizon: a post. Field lines and
/// the ball lie on the ground, wholly below the horizon, and are left out.
pub fn white_goal_mask(
    seg: &Segmenter,
    hz: &camera::Horizon,
    mask: &mut Vec<u8>,
) -> crate::segment::ClassStats {
    let (w, h) = (seg.width(), seg.height());
    let white = ColourClass::White as u8;
    let cl = seg.cleaned();
    mask.clear();
    mask.resize(w * h, 0);
    let (mut n, mut sx, mut sy, mut sxx, mut syy) = (0u64, 0u64, 0u64, 0u64, 0u64);
    for u in 0..w {
        let v_hz = hz.v_at(u as f64 + 0.5, w as f64);
        // rows above the horizon: v + 0.5 < v_hz
        let above = if v_hz <= 0.5 {
            0
        } else {
            ((libm::ceil(v_hz - 0.5)) as usize).min(h)
        };
        let mut keep = |v: usize| {
            mask[v * w + u] = white;
            n += 1;
            sx += u as u64;
            sy += v as u64;
            sxx += (u * u) as u64;
            syy += (v * v) as u64;
        };
        for v in 0..above {
            if cl[v * w + u] == white {
                keep(v);
            }
        }
        // the run through the horizon, if white: down from the last row above it
        let mut v = above;
        let start_white = above > 0 && {
            // the nearest classified pixel above the horizon is white
            (0..above)
                .rev()
                .map(|y| cl[y * w + u])
                .find(|&c| c != 0)
                .is_some_and(|c| c == white)
        };
        if !start_white {
            continue;
        }
        while v < h {
            match cl[v * w + u] {
                c if c == white => keep(v),
                0 => {}
                _ => break,
            }
            v += 1;
        }
    }
    let mut st = crate::segment::ClassStats {
        count: n as u32,
        ..Default::default()
    };
    if n > 0 {
        let k = n as f64;
        let (mx, my) = (sx as f64 / k, sy as f64 / k);
        st.mean_x = mx + 0.5;
        st.mean_y = my + 0.5;
        st.sigma_x = (sxx as f64 / k - mx * mx).max(0.0).sqrt();
        st.sigma_y = (syy as f64 / k - my * my).max(0.0).sqrt();
    }
    st
}

/// Share of box `a`'s area inside box `b` (`[x0, y0, x1, y1)`; 0 for an empty `a`).
fn covered_share(a: &[i32; 4], b: &[i32; 4]) -> f64 {
    let area =
        |x0: i32, y0: i32, x1: i32, y1: i32| (x1 - x0).max(0) as f64 * (y1 - y0).max(0) as f64;
    let own = area(a[0], a[1], a[2], a[3]);
    if own <= 0.0 {
        return 0.0;
    }
    area(
        a[0].max(b[0]),
        a[1].max(b[1]),
        a[2].min(b[2]),
        a[3].min(b[3]),
    ) / own
}
