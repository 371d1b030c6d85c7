//! Odometry: the motion the walking engine believes it made, with seeded noise.
//!
//! Per frame, with the commanded step Δ = (dx, dy, dθ) in the robot frame, the reported
//! step is
//!
//! ```text
//! dx' = dx·(1 + bias_x) + N(0, σ_x²)   (likewise y)
//! dθ' = dθ + bias_theta·dt + N(0, σ_θ²)
//! ```
//!
//! with (σ_x, σ_y, σ_θ) from the one motion-noise model [`field::MotionNoise`] (the
//! localizers' motion models are the same formula). The gross cases are not noise: when
//! the robot is blocked its legs keep walking and the odometry reports the commanded
//! step; when it has fallen or is carried (kidnap) it reports nothing.
//!
//! [`keys`] declares every `[odometry]` key of a scenario with its range: the scenario
//! loader checks a file against it and [`WorldConfig::validate`](crate::WorldConfig::validate)
//! checks a configuration against it, so a value the loader accepts always runs.

use field::MotionNoise;
use field::params::Real;
use serde::{Deserialize, Serialize};

/// Odometry noise model (see the module docs). The defaults are documented in
/// `docs/scenarios.md`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OdometryNoise {
    /// The random part.
    pub noise: MotionNoise,
    /// Systematic scale error on forward motion (slip: −0.05 = 5 % less than believed).
    pub bias_x: f64,
    /// Systematic scale error on sideways motion.
    pub bias_y: f64,
    /// Systematic rotation drift while walking, rad/s.
    pub bias_theta_rps: f64,
}

/// The world's default random part: 5 % forward, 8 % sideways, 5 % of each turn,
/// 0.05 rad per metre walked, floors of 0.2 mm and 0.0005 rad per frame.
pub const DEFAULT_NOISE: MotionNoise = MotionNoise {
    x_per_m: 0.05,
    y_per_m: 0.08,
    theta_per_rad: 0.05,
    theta_rad_per_m: 0.05,
    x_floor_m: 0.0002,
    y_floor_m: 0.0002,
    theta_floor_rad: 0.0005,
};

/// `bias_x`.
pub const BIAS_X: Real = Real::new(
    "bias_x",
    0.0,
    -0.5..=0.5,
    "",
    "systematic scale error forward (−0.05 = 5 % less than believed)",
);

/// `bias_y`.
pub const BIAS_Y: Real = Real::new(
    "bias_y",
    0.0,
    -0.5..=0.5,
    "",
    "systematic scale error sideways",
);

/// `bias_theta_deg_per_s`.
pub const BIAS_THETA_DEG_PER_S: Real = Real::new(
    "bias_theta_deg_per_s",
    0.0,
    -90.0..=90.0,
    "deg/s",
    "systematic rotation drift while walking",
);

/// Every numeric `[odometry]` key with the default preset's defaults: the motion-noise
/// keys of [`MotionNoise::keys`], then the biases.
pub fn keys() -> [Real; 10] {
    let [a, b, c, d, e, f, g] = MotionNoise::keys(&DEFAULT_NOISE);
    [a, b, c, d, e, f, g, BIAS_X, BIAS_Y, BIAS_THETA_DEG_PER_S]
}

impl Default for OdometryNoise {
    fn default() -> Self {
        OdometryNoise {
            noise: DEFAULT_NOISE,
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
            noise: MotionNoise::NONE,
            bias_x: 0.0,
            bias_y: 0.0,
            bias_theta_rps: 0.0,
        }
    }

    /// Every value with its key, in internal units (radians), in the order of [`keys`].
    pub fn values(&self) -> [f64; 10] {
        let n = &self.noise;
        [
            n.x_per_m,
            n.y_per_m,
            n.theta_per_rad,
            n.theta_rad_per_m,
            n.x_floor_m,
            n.y_floor_m,
            n.theta_floor_rad,
            self.bias_x,
            self.bias_y,
            self.bias_theta_rps,
        ]
    }
}

/// Whether `v` (internal units) is within `d`'s declared range, converted to radians
/// the same way as a value when the unit is an angle (so an extreme written in the file
/// passes exactly).
pub fn in_range(d: &Real, v: f64) -> bool {
    let (lo, hi) = if d.is_angle() {
        (d.min.to_radians(), d.max.to_radians())
    } else {
        (d.min, d.max)
    };
    v.is_finite() && v >= lo && v <= hi
}
