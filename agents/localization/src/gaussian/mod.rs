//! The Gaussian family: `vision` (least-squares triangulation), `ekf`, `ukf-mht`.
//!
//! Shared here: the odometry process-noise model of the two filters and the bounds every
//! covariance is clamped into.

mod ekf;
mod linalg;
mod lsq;
mod ukf;
mod vision;

use crate::Registration;
use field::params::{Int, Real};
use field::{ParamError, Params, Pose2};
use linalg::{M3, VarBounds, diag3, sandwich3};

/// This family's localizers, in registry order.
pub(crate) const REGISTRATIONS: &[Registration] = &[
    Registration::new(
        "vision",
        "pose from the current frame's landmark percepts alone by least squares (no odometry)",
        |ctx| Ok(Box::new(vision::Vision::new(ctx)?)),
    ),
    Registration::new(
        "ekf",
        "landmark range/bearing EKF with chi-square gating, from the start pose (single hypothesis)",
        |ctx| Ok(Box::new(ekf::Ekf::new(ctx)?)),
    ),
    Registration::new(
        "ukf-mht",
        "B-Human style multi-hypothesis UKF: 12 weighted hypotheses, percept-derived resets",
        |ctx| Ok(Box::new(ukf::UkfMht::new(ctx)?)),
    ),
];

/// The carpet a filter's state is kept on. The robot knows it stands on the carpet, whose
/// walls it cannot pass: a mean that a step or an update takes off it is put back on its
/// edge (x and y clamped to the carpet's half extents, heading and covariance kept). This
/// is the estimate projection of D. Simon's survey of state-constrained Kalman filtering
/// (IET Control Theory & Applications, 2010) with the identity as its weight, and what
/// B-Human-style self-locators do when they clip or prune a hypothesis off the carpet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Carpet {
    hx: f64,
    hy: f64,
}

impl Carpet {
    /// The carpet of the robot's field.
    pub fn of(ctx: &crate::RobotSetup<'_>) -> Carpet {
        let h = ctx.field.carpet_half_extent();
        Carpet { hx: h.x, hy: h.y }
    }

    /// `x` with its position clamped onto the carpet (a NaN stays NaN).
    pub fn keep(&self, x: Pose2) -> Pose2 {
        Pose2 {
            x: x.x.clamp(-self.hx, self.hx),
            y: x.y.clamp(-self.hy, self.hy),
            ..x
        }
    }
}

/// The bounds every covariance of this family is clamped into: σ of x and y in
/// [1 mm, 20 m], σ of θ in [0.01°, 2π].
pub(crate) fn bounds() -> VarBounds {
    VarBounds {
        min_xy: 1e-6,
        max_xy: 400.0,
        min_theta: 0.01f64.to_radians() * 0.01f64.to_radians(),
        max_theta: std::f64::consts::TAU * std::f64::consts::TAU,
    }
}

/// The family's defaults of the shared motion-noise keys ([`field::MotionNoise`]):
/// 10 % of the step on each axis and of each turn, 0.05 rad per metre walked, and
/// 2 mm and 0.1° added every step, which keep a filter that stands still from growing
/// overconfident.
pub(crate) const MOTION_DEFAULTS: field::MotionNoise = field::MotionNoise {
    x_per_m: 0.1,
    y_per_m: 0.1,
    theta_per_rad: 0.1,
    theta_rad_per_m: 0.05,
    x_floor_m: 0.002,
    y_floor_m: 0.002,
    theta_floor_rad: 0.1f64.to_radians(),
};

/// Odometry process noise of the two filters: the world's motion-noise model
/// ([`field::MotionNoise::sigmas`]: σ_x ∝ |dx|, σ_y ∝ |dy|, σ_θ from the turn and the
/// distance, plus the floors) with this family's defaults [`MOTION_DEFAULTS`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MotionNoise(field::MotionNoise);

impl MotionNoise {
    /// Reads the shared motion-noise keys.
    pub fn from_params(p: &Params) -> Result<Self, ParamError> {
        field::MotionNoise::from_params(p, &MOTION_DEFAULTS).map(MotionNoise)
    }

    /// Process noise of one step in the field frame for a robot heading `theta`:
    /// G·Σ_u·Gᵀ with G the rotation of the step into the field.
    pub fn field_noise(&self, theta: f64, step: &Pose2) -> M3 {
        let [sx, sy, st] = self.0.sigmas(step);
        let (s, c) = (libm::sin(theta), libm::cos(theta));
        let g = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        sandwich3(&g, &diag3(sx * sx, sy * sy, st * st))
    }
}

/// Least-squares iterations per start (`vision`'s default; `ukf-mht` uses 6).
pub(crate) const LSQ_ITERATIONS: Int = Int::new(
    "lsq_iterations",
    8,
    1..=100,
    "",
    "least-squares (Levenberg–Marquardt) iterations per start",
);

/// Triangulation seeds per frame (`vision`'s default; `ukf-mht` uses 8).
pub(crate) const LSQ_SEEDS: Int = Int::new(
    "lsq_seeds",
    24,
    0..=256,
    "",
    "most triangulation seeds tried per frame (2 per landmark pair)",
);

/// Distinct landmarks needed for a percept-derived pose.
pub(crate) const MIN_LANDMARKS: Int = Int::new(
    "min_landmarks",
    2,
    2..=16,
    "",
    "fewest distinct landmarks for a pose from one frame's percepts",
);

/// The least-squares outlier gate.
pub(crate) const OUTLIER_GATE: Real = Real::new(
    "outlier_gate",
    9.21,
    0.1..=1e6,
    "",
    "normalised residual² (χ², 2 DOF) above which a percept is dropped from a fix",
);

/// Reads the measurement gate `gate_chi2` (Mahalanobis² on 2 DOF; default 9.21 = 99 %).
pub(crate) fn gate_param(p: &Params) -> Result<f64, ParamError> {
    p.real(Real::new(
        "gate_chi2",
        9.21,
        0.01..=1e9,
        "",
        "Mahalanobis² gate of a correction (χ², 2 DOF; 9.21 = 99 %)",
    ))
}
