//! `vision`: the pose from the current frame's landmark percepts alone.

use super::linalg::{M3, VarBounds, diag3, make_pd3};
use super::lsq::{MIN_RANGE_M, PoseSolver, SolverConfig};
use crate::sensor::{SensorModel, could_be};
use crate::{Estimate, Localizer, RobotSetup};
use field::params::{Choice, Real};
use field::{Landmark, ParamError, Percept, Percepts, Pose2, wrap_angle};
use glam::DVec2;

/// Samples along a single landmark's range ring (1° apart: 5 cm at 3 m).
const RING_SAMPLES: usize = 360;

/// `(sin φ, cos φ)` of the ring's sample angles `φ = 2π·k / RING_SAMPLES` (libm's, built
/// once: every frame's ring search reads them instead of evaluating both again per
/// sample and candidate).
fn ring_angles() -> &'static [(f64, f64); RING_SAMPLES] {
    static TABLE: std::sync::OnceLock<[(f64, f64); RING_SAMPLES]> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|k| {
            let phi = std::f64::consts::TAU * k as f64 / RING_SAMPLES as f64;
            (libm::sin(phi), libm::cos(phi))
        })
    })
}

/// How a frame whose percepts leave a ring of equally probable poses picks one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum OneLandmark {
    /// The most probable pose nearest the centroid of all of them (this frame alone).
    ArcMiddle,
    /// The most probable pose nearest the last estimate.
    Nearest,
    /// No fix (the estimate holds, as before issue 14).
    Hold,
}

/// The thesis's "Vision" row (methods §3.1; thesis ch. 6.3: "estimates the most probable
/// location of the robot by using only the visual information … without taking into
/// account the odometry"): every frame that sees a landmark gives a pose from that
/// frame's percepts, and [`Localizer::predict`] ignores the odometry.
///
/// * Two or more distinct landmarks: weighted nonlinear least squares on range and
///   bearing residuals (Levenberg–Marquardt, started from the previous estimate and from
///   circle-intersection triangulations of the two best percepts; see `gaussian::lsq`).
///   Unidentified percepts are associated with the nearest candidate under the current
///   iterate.
/// * One landmark (the common case on the AIBO, whose camera sees about 50°), or a
///   least-squares fit that fails: the frame's likelihood Π p(z | pose) (the shared
///   sensor model, uniform prior over the carpet) is maximised along the range ring of
///   the best percept, sampled every 1° for each landmark it could be, the heading
///   following from its bearing. The ring is where that percept's likelihood is
///   maximal, so the search is exact across the ring; along it one landmark's likelihood
///   is flat, and every pose whose likelihood is at least `ring_tie` of the maximum is
///   equally probable. `one_landmark` picks among them: `arc-middle` (default) the one
///   nearest their centroid, which is the posterior mean under the uniform prior, so
///   the pick minimises the expected squared error among the most probable poses and
///   uses the frame alone, as the thesis's Vision does; `nearest` the one nearest the
///   last estimate (the last pose, not odometry, breaks the tie: a tracker, no longer
///   one frame's information); `hold` none (the estimate holds, the rule before issue
///   14, bit for bit). Its covariance is the ring's:
///   the range σ across it, the spread of the most probable poses along it, and the
///   heading coupled to the position along it.
///
/// When a frame gives no fix (no landmark percept, or none that is usable) the last
/// estimate is held, with its covariance, and the confidence decays by `hold_decay` per
/// held frame. It starts at the announced start pose with the covariance below and
/// confidence 0 until its first fix.
///
/// Parameters: `fieldsim params NAME` lists every key with its default, range, unit
/// and meaning, from the declarations read here.
///
/// The confidence after a least-squares fix is exp(−cost / (2·max(1, m − 3))) with m the
/// number of scalar measurements used: 1 for an exact fit, smaller the worse the
/// percepts agree. After a ring fix it is the frame's likelihood at the pose times the
/// ratio of the range σ to the spread along the ring (a ring says little).
#[derive(Debug, Clone)]
pub(crate) struct Vision {
    landmarks: Vec<Landmark>,
    sensor: SensorModel,
    solver: PoseSolver,
    bounds: VarBounds,
    hold_decay: f64,
    one_landmark: OneLandmark,
    ring_tie: f64,
    half: DVec2,
    pose: Pose2,
    cov: M3,
    confidence: f64,
    /// Ring samples of this frame (pose, likelihood), reused.
    ring: Vec<(Pose2, f64)>,
}

impl Vision {
    /// Builds it from the context (parameters in the type docs).
    pub fn new(ctx: &RobotSetup<'_>) -> Result<Self, ParamError> {
        let p = ctx.params;
        let sensor = SensorModel::from_params(p)?;
        let cfg = SolverConfig {
            iterations: p.int(super::LSQ_ITERATIONS)? as usize,
            max_seeds: p.int(super::LSQ_SEEDS)? as usize,
            min_landmarks: p.int(super::MIN_LANDMARKS)? as usize,
            outlier_gate: p.real(super::OUTLIER_GATE)?,
        };
        let hold_decay = p.real(Real::new(
            "hold_decay",
            0.9,
            0.0..=1.0,
            "",
            "confidence factor for each frame without a fix",
        ))?;
        let one_landmark = match p.choice(Choice::new(
            "one_landmark",
            &["arc-middle", "nearest", "hold"],
            "a frame that leaves a ring of equally probable poses: the one nearest their \
             centroid (the frame alone), the one nearest the last estimate, or no fix",
        ))? {
            "nearest" => OneLandmark::Nearest,
            "hold" => OneLandmark::Hold,
            _ => OneLandmark::ArcMiddle,
        };
        let ring_tie = p.real(Real::new(
            "ring_tie",
            0.9,
            0.0..=1.0,
            "",
            "share of the frame's maximum likelihood at which poses on the ring count as \
             equally probable",
        ))?;
        let sxy = p.real(Real::new(
            "start_sigma_xy_m",
            0.5,
            1e-3..=20.0,
            "m",
            "σ of x and y reported at the announced start pose before the first fix",
        ))?;
        let st = p
            .real(Real::new(
                "start_sigma_theta_deg",
                30.0,
                0.01..=360.0,
                "deg",
                "σ of θ reported before the first fix",
            ))?
            .to_radians();
        let half = ctx.field.carpet_half_extent();
        Ok(Vision {
            landmarks: ctx.landmarks.to_vec(),
            sensor,
            solver: PoseSolver::new(ctx.landmarks, half, sensor, cfg),
            bounds: super::bounds(),
            hold_decay,
            one_landmark,
            ring_tie,
            half,
            pose: ctx.start_or_centre(),
            cov: diag3(sxy * sxy, sxy * sxy, st * st),
            confidence: 0.0,
            ring: Vec::with_capacity(4 * RING_SAMPLES),
        })
    }

    /// True for a percept the ring search can use (as the least-squares loader does).
    fn usable(p: &Percept) -> bool {
        p.quality.is_finite()
            && p.quality > 0.0
            && p.range_m.is_finite()
            && p.bearing_rad.is_finite()
            && p.range_m >= MIN_RANGE_M
    }

    /// The ring fix (see the type docs): `None` when no percept is usable, no ring
    /// sample lies on the carpet, or `one_landmark` is `hold`.
    fn ring_fix(&mut self, percepts: &Percepts) -> Option<(Pose2, M3, f64)> {
        if self.one_landmark == OneLandmark::Hold {
            return None;
        }
        // the anchor: the usable percept of highest quality (the first among equals)
        let mut anchor: Option<&Percept> = None;
        for p in percepts.landmarks().filter(|p| Self::usable(p)) {
            if !self.landmarks.iter().any(|l| could_be(p, l)) {
                continue;
            }
            if anchor.is_none_or(|a| p.quality > a.quality) {
                anchor = Some(p);
            }
        }
        let anchor = anchor?;
        let (r, b) = (anchor.range_m, wrap_angle(anchor.bearing_rad));
        self.ring.clear();
        let mut max = 0.0f64;
        let angles = ring_angles();
        for l in self.landmarks.iter().filter(|l| could_be(anchor, l)) {
            for (k, &(s, c)) in angles.iter().enumerate() {
                let phi = std::f64::consts::TAU * k as f64 / RING_SAMPLES as f64;
                let (x, y) = (l.position.x + r * c, l.position.y + r * s);
                if x.abs() > self.half.x || y.abs() > self.half.y {
                    continue;
                }
                let pose = Pose2::new(x, y, wrap_angle(phi + std::f64::consts::PI - b));
                let lik: f64 = percepts
                    .landmarks()
                    .filter(|p| Self::usable(p))
                    .map(|p| self.sensor.likelihood(&pose, p, &self.landmarks))
                    .product();
                max = max.max(lik);
                self.ring.push((pose, lik));
            }
        }
        if self.ring.is_empty() || max <= 0.0 {
            return None;
        }
        let cut = self.ring_tie * max;
        let tied = || self.ring.iter().filter(move |(_, w)| *w >= cut);
        let n = tied().count() as f64;
        let centroid = tied().fold(DVec2::ZERO, |a, (p, _)| a + DVec2::new(p.x, p.y)) / n;
        let target = match self.one_landmark {
            OneLandmark::ArcMiddle => centroid,
            _ => DVec2::new(self.pose.x, self.pose.y),
        };
        let mut best: Option<(Pose2, f64, f64)> = None;
        for (p, w) in tied() {
            let d = DVec2::new(p.x, p.y).distance_squared(target);
            if best.is_none_or(|(_, bd, _)| d < bd) {
                best = Some((*p, d, *w));
            }
        }
        let (pose, _, lik) = best?;
        // the ring's covariance: range σ across it, the spread of the ties along it
        let pos = DVec2::new(pose.x, pose.y);
        let spread2 = tied()
            .map(|(p, _)| DVec2::new(p.x, p.y).distance_squared(pos))
            .sum::<f64>()
            / n;
        let q = anchor.quality.min(1.0);
        let sr = self.sensor.range_sigma(r) / q.sqrt();
        let st2 = spread2.max(sr * sr);
        let dir = DVec2::new(libm::cos(pose.theta + b), libm::sin(pose.theta + b));
        let (u, t) = (-dir, DVec2::new(dir.y, -dir.x));
        let sb = self.sensor.bearing_sigma_rad / q.sqrt();
        // moving s along t turns the direction to the landmark by s/r, the heading with it
        let rot = 1.0 / r;
        let mut cov = [[0.0; 3]; 3];
        let (uv, tv) = ([u.x, u.y], [t.x, t.y]);
        for i in 0..2 {
            for j in 0..2 {
                cov[i][j] = sr * sr * uv[i] * uv[j] + st2 * tv[i] * tv[j];
            }
            cov[i][2] = st2 * rot * tv[i];
            cov[2][i] = cov[i][2];
        }
        cov[2][2] = sb * sb + st2 * rot * rot;
        let confidence = (lik * (sr / st2.sqrt())).clamp(0.0, 1.0);
        Some((pose, cov, confidence))
    }
}

impl Localizer for Vision {
    fn name(&self) -> &'static str {
        "vision"
    }

    /// Does nothing: vision alone uses no odometry.
    fn predict(&mut self, _odometry: &Pose2) {}

    fn update(&mut self, percepts: &Percepts) {
        self.solver.load(percepts, &self.landmarks);
        if let Some(fix) = self.solver.solve(&self.pose) {
            self.pose = fix.pose;
            self.cov = make_pd3(&fix.cov, &self.bounds);
            let dof = (fix.measurements as f64 - 3.0).max(1.0);
            self.confidence = libm::exp(-0.5 * fix.cost / dof).clamp(0.0, 1.0);
        } else if let Some((pose, cov, confidence)) = self.ring_fix(percepts) {
            self.pose = pose;
            self.cov = make_pd3(&cov, &self.bounds);
            self.confidence = confidence;
        } else {
            self.confidence *= self.hold_decay;
        }
    }

    fn estimate(&self) -> Estimate {
        Estimate {
            pose: self.pose,
            covariance: self.cov,
            confidence: self.confidence,
        }
    }
}
