//! `odometry`: dead reckoning from the announced start pose.

use crate::{Context, Estimate, Localizer};
use field::params::Real;
use field::{ParamError, Percepts, Pose2};

/// Integrates odometry from the start pose and ignores vision. Its covariance grows with
/// the distance walked at the rate given by `sigma_per_m` (a documented guess, not a
/// model of the world's noise, which the robot does not know).
#[derive(Debug, Clone)]
pub struct DeadReckoning {
    pose: Pose2,
    var_xy: f64,
    var_theta: f64,
    sigma_per_m: f64,
    sigma_theta_per_rad: f64,
}

impl DeadReckoning {
    /// Parameters: `sigma_per_m` (default 0.1, position σ² grows by (σ·step)²),
    /// `sigma_theta_per_rad` (default 0.1).
    pub fn new(ctx: &Context<'_>) -> Result<Self, ParamError> {
        Ok(DeadReckoning {
            pose: ctx.start,
            var_xy: 0.0,
            var_theta: 0.0,
            sigma_per_m: ctx.params.real(Real::new(
                "sigma_per_m",
                0.1,
                0.0..=10.0,
                "m/m",
                "reported position σ per metre walked",
            ))?,
            sigma_theta_per_rad: ctx.params.real(Real::new(
                "sigma_theta_per_rad",
                0.1,
                0.0..=10.0,
                "rad/rad",
                "reported heading σ per radian turned",
            ))?,
        })
    }
}

impl Localizer for DeadReckoning {
    fn name(&self) -> &'static str {
        "odometry"
    }

    fn predict(&mut self, odometry: &Pose2) {
        self.pose = self.pose.compose(odometry);
        let step = (odometry.x * odometry.x + odometry.y * odometry.y).sqrt();
        self.var_xy += (self.sigma_per_m * step).powi(2);
        self.var_theta += (self.sigma_theta_per_rad * odometry.theta.abs()).powi(2);
    }

    fn update(&mut self, _percepts: &Percepts) {}

    fn estimate(&self) -> Estimate {
        Estimate {
            pose: self.pose,
            covariance: [
                [self.var_xy, 0.0, 0.0],
                [0.0, self.var_xy, 0.0],
                [0.0, 0.0, self.var_theta],
            ],
            confidence: 1.0 / (1.0 + self.var_xy.sqrt()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use field::{Field, Params};

    #[test]
    fn integrates_steps_in_the_robot_frame() {
        let f = Field::spl_2008();
        let lm = f.landmarks();
        let params = Params::new();
        let ctx = Context {
            field: &f,
            landmarks: &lm,
            start: Pose2::new(1.0, 0.0, std::f64::consts::FRAC_PI_2),
            seed: 0,
            params: &params,
        };
        let mut d = DeadReckoning::new(&ctx).unwrap();
        d.predict(&Pose2::new(1.0, 0.0, 0.0));
        let e = d.estimate();
        assert!((e.pose.x - 1.0).abs() < 1e-12 && (e.pose.y - 1.0).abs() < 1e-12);
        assert!(e.covariance[0][0] > 0.0);
    }
}
