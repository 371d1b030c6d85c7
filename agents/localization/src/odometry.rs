//! `odometry`: dead reckoning from the announced start pose.

use crate::{Context, Estimate, Localizer};
use field::{MotionNoise, ParamError, Percepts, Pose2};

/// This localizer's defaults of the shared motion-noise keys ([`field::MotionNoise`]):
/// 10 % of the step on each axis and of each turn, nothing else.
pub(crate) const MOTION_DEFAULTS: MotionNoise = MotionNoise {
    x_per_m: 0.1,
    y_per_m: 0.1,
    theta_per_rad: 0.1,
    ..MotionNoise::NONE
};

/// Integrates odometry from the start pose and ignores vision. Its covariance grows with
/// the steps by the shared motion-noise keys (a documented guess, not a model of the
/// world's noise, which the robot does not know): σ_x = `sigma_x_per_m`·|t| +
/// `sigma_x_floor_m` (likewise y; |t| the step's length), σ_θ as the world's.
#[derive(Debug, Clone)]
pub struct DeadReckoning {
    pose: Pose2,
    var_x: f64,
    var_y: f64,
    var_theta: f64,
    noise: MotionNoise,
}

impl DeadReckoning {
    /// Reads the motion-noise keys (defaults: 10 % of each step and turn, no floors).
    pub fn new(ctx: &Context<'_>) -> Result<Self, ParamError> {
        Ok(DeadReckoning {
            pose: ctx.start,
            var_x: 0.0,
            var_y: 0.0,
            var_theta: 0.0,
            noise: MotionNoise::from_params(ctx.params, &MOTION_DEFAULTS)?,
        })
    }
}

impl Localizer for DeadReckoning {
    fn name(&self) -> &'static str {
        "odometry"
    }

    fn predict(&mut self, odometry: &Pose2) {
        self.pose = self.pose.compose(odometry);
        let n = &self.noise;
        let step = (odometry.x * odometry.x + odometry.y * odometry.y).sqrt();
        self.var_x += (n.x_per_m * step + n.x_floor_m).powi(2);
        self.var_y += (n.y_per_m * step + n.y_floor_m).powi(2);
        self.var_theta +=
            (n.theta_per_rad * odometry.theta.abs() + n.theta_rad_per_m * step + n.theta_floor_rad)
                .powi(2);
    }

    fn update(&mut self, _percepts: &Percepts) {}

    fn estimate(&self) -> Estimate {
        Estimate {
            pose: self.pose,
            covariance: [
                [self.var_x, 0.0, 0.0],
                [0.0, self.var_y, 0.0],
                [0.0, 0.0, self.var_theta],
            ],
            confidence: 1.0 / (1.0 + self.var_x.max(self.var_y).sqrt()),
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
