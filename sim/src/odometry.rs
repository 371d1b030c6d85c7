//! Odometry: the motion the walking engine believes it made, with seeded noise.
//!
//! Per frame, with the commanded step Δ = (dx, dy, dθ) in the robot frame, the reported
//! step is
//!
//! ```text
//! dx' = dx·(1 + bias_x) + N(0, (k_x·|dx| + floor_x)²)   (likewise y)
//! dθ' = dθ + bias_theta_rps·dt + N(0, (k_θ·|dθ| + k_θx·|(dx,dy)| + floor_θ)²)
//! ```
//!
//! The gross cases are not noise: when the robot is blocked its legs keep walking and the
//! odometry reports the commanded step; when it has fallen or is carried (kidnap) it
//! reports nothing.

use serde::{Deserialize, Serialize};

/// Odometry noise model (see the module docs). All defaults are documented in
/// `docs/scenarios.md`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OdometryNoise {
    /// Proportional noise on forward motion (σ per metre walked), dimensionless.
    pub k_x: f64,
    /// Proportional noise on sideways motion, dimensionless.
    pub k_y: f64,
    /// Proportional noise on rotation (σ per radian turned), dimensionless.
    pub k_theta: f64,
    /// Rotation noise per metre walked, rad/m.
    pub k_theta_per_m: f64,
    /// Additive floor on x per frame while walking, metres.
    pub floor_x_m: f64,
    /// Additive floor on y per frame while walking, metres.
    pub floor_y_m: f64,
    /// Additive floor on θ per frame while walking, radians.
    pub floor_theta_rad: f64,
    /// Systematic scale error on forward motion (slip: −0.05 = 5 % less than believed).
    pub bias_x: f64,
    /// Systematic scale error on sideways motion.
    pub bias_y: f64,
    /// Systematic rotation drift while walking, rad/s.
    pub bias_theta_rps: f64,
}

impl Default for OdometryNoise {
    fn default() -> Self {
        OdometryNoise {
            k_x: 0.05,
            k_y: 0.08,
            k_theta: 0.05,
            k_theta_per_m: 0.05,
            floor_x_m: 0.0002,
            floor_y_m: 0.0002,
            floor_theta_rad: 0.0005,
            bias_x: 0.0,
            bias_y: 0.0,
            bias_theta_rps: 0.0,
        }
    }
}

impl OdometryNoise {
    /// A noiseless model.
    pub fn none() -> Self {
        OdometryNoise {
            k_x: 0.0,
            k_y: 0.0,
            k_theta: 0.0,
            k_theta_per_m: 0.0,
            floor_x_m: 0.0,
            floor_y_m: 0.0,
            floor_theta_rad: 0.0,
            bias_x: 0.0,
            bias_y: 0.0,
            bias_theta_rps: 0.0,
        }
    }
}
