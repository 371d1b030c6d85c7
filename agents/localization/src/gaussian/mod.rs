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

/// Odometry process noise, as σ of the step expressed in the robot frame:
/// σ_x = σ_y = `odom_sigma_per_m`·|t| + `process_sigma_m` and
/// σ_θ = `odom_sigma_theta_per_rad`·|Δθ| + `odom_sigma_theta_per_m`·|t| +
/// `process_sigma_theta_deg`, where |t| is the step's translation. The constant terms
/// keep a filter that stands still from growing overconfident.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MotionNoise {
    per_m: f64,
    theta_per_rad: f64,
    theta_per_m: f64,
    floor_m: f64,
    floor_theta: f64,
}

impl MotionNoise {
    /// Reads the keys in the type docs (defaults 0.1, 0.1, 0.05 rad/m, 0.002 m, 0.1°).
    pub fn from_params(p: &Params) -> Result<Self, ParamError> {
        Ok(MotionNoise {
            per_m: p.real(Real::new(
                "odom_sigma_per_m",
                0.1,
                0.0..=10.0,
                "m/m",
                "process noise: translation σ per metre of step",
            ))?,
            theta_per_rad: p.real(Real::new(
                "odom_sigma_theta_per_rad",
                0.1,
                0.0..=10.0,
                "rad/rad",
                "process noise: heading σ per radian turned",
            ))?,
            theta_per_m: p.real(Real::new(
                "odom_sigma_theta_per_m",
                0.05,
                0.0..=10.0,
                "rad/m",
                "process noise: heading σ per metre walked",
            ))?,
            floor_m: p.real(Real::new(
                "process_sigma_m",
                0.002,
                0.0..=1.0,
                "m",
                "process noise: translation σ added every step",
            ))?,
            floor_theta: p
                .real(Real::new(
                    "process_sigma_theta_deg",
                    0.1,
                    0.0..=90.0,
                    "deg",
                    "process noise: heading σ added every step",
                ))?
                .to_radians(),
        })
    }

    /// Process noise of one step in the field frame for a robot heading `theta`:
    /// G·Σ_u·Gᵀ with G the rotation of the step into the field.
    pub fn field_noise(&self, theta: f64, step: &Pose2) -> M3 {
        let t = (step.x * step.x + step.y * step.y).sqrt();
        let sxy = self.per_m * t + self.floor_m;
        let st = self.theta_per_rad * step.theta.abs() + self.theta_per_m * t + self.floor_theta;
        let (s, c) = (libm::sin(theta), libm::cos(theta));
        let g = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]];
        sandwich3(&g, &diag3(sxy * sxy, sxy * sxy, st * st))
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
