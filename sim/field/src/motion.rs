//! The one odometry motion-noise model, seen by world and robot alike: the world draws
//! its odometry noise from it (`[odometry]` in a scenario), and every localizer's motion
//! model is the same formula with its own parameters (`[localizer.NAME]`).
//!
//! For one frame's step Δ = (dx, dy, dθ) in the robot frame of the frame's start, with
//! |t| = √(dx² + dy²) the distance walked, the noise has independent Gaussian components
//! along the robot's axes with
//!
//! ```text
//! σ_x = sigma_x_per_m·|dx| + sigma_x_floor_m
//! σ_y = sigma_y_per_m·|dy| + sigma_y_floor_m
//! σ_θ = sigma_theta_per_deg·|dθ| + sigma_theta_deg_per_m·|t| + sigma_theta_floor_deg
//! ```
//!
//! (σ_θ in the unit of dθ: `sigma_theta_per_deg` is degrees per degree, the same number
//! as radians per radian). The floors are per frame; the world adds them only while the
//! robot walks (a standing robot reports exactly nothing), a localizer on every step.
//!
//! How the keys map to nav2 AMCL's `alpha1`–`alpha5` is in `docs/scenarios.md`
//! (AMCL's alphas are variances per squared motion, σ² = α·δ², so α = coefficient²).

use crate::Pose2;
use crate::params::{ParamError, Params, Real};
use serde::{Deserialize, Serialize};

/// The noise model's coefficients in internal units (radians); see the module docs for
/// the formula and the keys.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MotionNoise {
    /// σ of the forward step per metre walked forward (`sigma_x_per_m`).
    pub x_per_m: f64,
    /// σ of the sideways step per metre walked sideways (`sigma_y_per_m`).
    pub y_per_m: f64,
    /// σ of the turn per radian turned (`sigma_theta_per_deg`, the same ratio).
    pub theta_per_rad: f64,
    /// σ of the turn per metre walked, rad/m (`sigma_theta_deg_per_m`).
    pub theta_rad_per_m: f64,
    /// σ of the forward step added per frame, m (`sigma_x_floor_m`).
    pub x_floor_m: f64,
    /// σ of the sideways step added per frame, m (`sigma_y_floor_m`).
    pub y_floor_m: f64,
    /// σ of the turn added per frame, rad (`sigma_theta_floor_deg`).
    pub theta_floor_rad: f64,
}

/// The keys, in the order of [`MotionNoise::keys`].
pub const KEY_NAMES: [&str; 7] = [
    "sigma_x_per_m",
    "sigma_y_per_m",
    "sigma_theta_per_deg",
    "sigma_theta_deg_per_m",
    "sigma_x_floor_m",
    "sigma_y_floor_m",
    "sigma_theta_floor_deg",
];

impl MotionNoise {
    /// A noiseless model.
    pub const NONE: MotionNoise = MotionNoise {
        x_per_m: 0.0,
        y_per_m: 0.0,
        theta_per_rad: 0.0,
        theta_rad_per_m: 0.0,
        x_floor_m: 0.0,
        y_floor_m: 0.0,
        theta_floor_rad: 0.0,
    };

    /// The declarations of the seven keys (ranges, units, meanings), with `defaults` as
    /// the defaults: one table for the world's `[odometry]` and every localizer.
    pub fn keys(defaults: &MotionNoise) -> [Real; 7] {
        let d = defaults;
        [
            Real::new(
                KEY_NAMES[0],
                d.x_per_m,
                0.0..=10.0,
                "m/m",
                "motion noise: σ of the forward step per metre walked forward",
            ),
            Real::new(
                KEY_NAMES[1],
                d.y_per_m,
                0.0..=10.0,
                "m/m",
                "motion noise: σ of the sideways step per metre walked sideways",
            ),
            Real::new(
                KEY_NAMES[2],
                d.theta_per_rad,
                0.0..=10.0,
                "deg/deg",
                "motion noise: σ of the turn per degree turned",
            ),
            Real::new(
                KEY_NAMES[3],
                0.0,
                0.0..=600.0,
                "deg/m",
                "motion noise: σ of the turn per metre walked",
            )
            .with_default_rad(d.theta_rad_per_m),
            Real::new(
                KEY_NAMES[4],
                d.x_floor_m,
                0.0..=1.0,
                "m",
                "motion noise: σ added to the forward step every frame",
            ),
            Real::new(
                KEY_NAMES[5],
                d.y_floor_m,
                0.0..=1.0,
                "m",
                "motion noise: σ added to the sideways step every frame",
            ),
            Real::new(
                KEY_NAMES[6],
                0.0,
                0.0..=90.0,
                "deg",
                "motion noise: σ added to the turn every frame",
            )
            .with_default_rad(d.theta_floor_rad),
        ]
    }

    /// Reads the seven keys from `p`, with `defaults` for the unset ones.
    pub fn from_params(p: &Params, defaults: &MotionNoise) -> Result<MotionNoise, ParamError> {
        let [x, y, t, tm, xf, yf, tf] = Self::keys(defaults);
        Ok(MotionNoise {
            x_per_m: p.real(x)?,
            y_per_m: p.real(y)?,
            theta_per_rad: p.real(t)?,
            theta_rad_per_m: p.angle(tm)?,
            x_floor_m: p.real(xf)?,
            y_floor_m: p.real(yf)?,
            theta_floor_rad: p.angle(tf)?,
        })
    }

    /// (σ_x, σ_y, σ_θ) of the noise on one step (module docs), metres and radians.
    #[inline]
    pub fn sigmas(&self, step: &Pose2) -> [f64; 3] {
        let dist = (step.x * step.x + step.y * step.y).sqrt();
        [
            self.x_per_m * step.x.abs() + self.x_floor_m,
            self.y_per_m * step.y.abs() + self.y_floor_m,
            self.theta_per_rad * step.theta.abs()
                + self.theta_rad_per_m * dist
                + self.theta_floor_rad,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamValue;

    #[test]
    fn sigmas_follow_the_formula_per_axis() {
        let m = MotionNoise {
            x_per_m: 0.1,
            y_per_m: 0.2,
            theta_per_rad: 0.05,
            theta_rad_per_m: 0.3,
            x_floor_m: 0.001,
            y_floor_m: 0.002,
            theta_floor_rad: 0.003,
        };
        let [sx, sy, st] = m.sigmas(&Pose2::new(0.3, -0.4, -0.2));
        assert!((sx - (0.03 + 0.001)).abs() < 1e-15);
        assert!((sy - (0.08 + 0.002)).abs() < 1e-15);
        assert!((st - (0.01 + 0.15 + 0.003)).abs() < 1e-15);
        assert_eq!(
            MotionNoise::NONE.sigmas(&Pose2::new(1.0, 1.0, 1.0)),
            [0.0; 3]
        );
    }

    #[test]
    fn unset_keys_give_the_defaults_exactly_and_angles_are_read_in_degrees() {
        let d = MotionNoise {
            theta_rad_per_m: 0.05,
            theta_floor_rad: 0.1f64.to_radians(),
            ..MotionNoise::NONE
        };
        assert_eq!(MotionNoise::from_params(&Params::new(), &d).unwrap(), d);
        let mut p = Params::new();
        p.set("sigma_theta_deg_per_m", ParamValue::Float(90.0));
        p.set("sigma_y_per_m", ParamValue::Float(0.5));
        let m = MotionNoise::from_params(&p, &d).unwrap();
        assert_eq!(m.theta_rad_per_m, 90f64.to_radians());
        assert_eq!(m.y_per_m, 0.5);
        p.finish("test").unwrap();
        p.set("sigma_x_floor_m", ParamValue::Float(2.0));
        assert!(MotionNoise::from_params(&p, &d).is_err());
    }
}
