//! `odometry`: dead reckoning from the announced start pose.

use crate::{Estimate, Localizer, RobotSetup, RobotView};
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
/// every step by the world's motion-noise model ([`field::MotionNoise::sigmas`], the
/// step's σ along the robot's axes turned into the field frame) with this localizer's
/// defaults, a documented guess (the robot does not know the world's values). When the
/// robot is told it is unpenalized (`RobotView::game_state`), it restarts from the
/// penalty-return spot (`field::penalty_return_spots`) nearest its estimate, with zero
/// covariance, as from an announced start.
#[derive(Debug, Clone)]
pub struct DeadReckoning {
    watch: robot::PenaltyWatch,
    spots: [Pose2; 2],
    pose: Pose2,
    /// Position covariance in the field frame: xx, xy, yy.
    cov_xy: [f64; 3],
    var_theta: f64,
    noise: MotionNoise,
}

impl DeadReckoning {
    /// Reads the motion-noise keys (defaults: 10 % of each step and turn, no floors).
    pub fn new(ctx: &RobotSetup<'_>) -> Result<Self, ParamError> {
        Ok(DeadReckoning {
            watch: robot::PenaltyWatch::default(),
            spots: field::penalty_return_spots(ctx.field),
            pose: ctx.start_or_centre(),
            cov_xy: [0.0; 3],
            var_theta: 0.0,
            noise: MotionNoise::from_params(ctx.params, &MOTION_DEFAULTS)?,
        })
    }
}

impl Localizer for DeadReckoning {
    fn name(&self) -> &'static str {
        "odometry"
    }

    fn observe(&mut self, view: &RobotView<'_>) {
        if self.watch.unpenalized(view) {
            self.pose = crate::nearest_spot(&self.spots, &self.pose);
            self.cov_xy = [0.0; 3];
            self.var_theta = 0.0;
        }
    }

    fn predict(&mut self, odometry: &Pose2) {
        // the step is in the robot frame at its start: turn its σ by that heading
        let (s, c) = libm::sincos(self.pose.theta);
        let [sx, sy, st] = self.noise.sigmas(odometry);
        let (vx, vy) = (sx * sx, sy * sy);
        self.cov_xy[0] += c * c * vx + s * s * vy;
        self.cov_xy[1] += c * s * (vx - vy);
        self.cov_xy[2] += s * s * vx + c * c * vy;
        self.var_theta += st * st;
        self.pose = self.pose.compose(odometry);
    }

    fn update(&mut self, _percepts: &Percepts) {}

    fn estimate(&self) -> Estimate {
        Estimate {
            pose: self.pose,
            covariance: [
                [self.cov_xy[0], self.cov_xy[1], 0.0],
                [self.cov_xy[1], self.cov_xy[2], 0.0],
                [0.0, 0.0, self.var_theta],
            ],
            confidence: 1.0 / (1.0 + ((self.cov_xy[0] + self.cov_xy[2]) / 2.0).sqrt()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use field::{FieldMap, Params};

    #[test]
    fn integrates_steps_in_the_robot_frame() {
        let f = FieldMap::spl_2008();
        let lm = f.landmarks();
        let params = Params::new();
        let ctx = robot::RobotSetup {
            field: &f,
            landmarks: &lm,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(Pose2::new(1.0, 0.0, std::f64::consts::FRAC_PI_2)),
            seed: robot::RobotSeed::from_root(0),
            params: &params,
        };
        let mut d = DeadReckoning::new(&ctx).unwrap();
        d.predict(&Pose2::new(1.0, 0.0, 0.0));
        let e = d.estimate();
        assert!((e.pose.x - 1.0).abs() < 1e-12 && (e.pose.y - 1.0).abs() < 1e-12);
        assert!(e.covariance[0][0] > 0.0);
    }

    #[test]
    fn walking_forward_grows_the_covariance_along_the_heading() {
        let f = FieldMap::spl_2008();
        let lm = f.landmarks();
        let params = Params::new();
        let ctx = RobotSetup::example(
            &f,
            &lm,
            Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            &params,
        );
        let mut d = DeadReckoning::new(&ctx).unwrap();
        for _ in 0..10 {
            d.predict(&Pose2::new(0.1, 0.0, 0.0));
        }
        let c = d.estimate().covariance;
        // facing +y: 10 steps of σ = 0.1 · 0.1 m along y, nothing sideways (no floors)
        assert!((c[1][1] - 10.0 * 1e-4).abs() < 1e-12, "{c:?}");
        assert!(c[0][0].abs() < 1e-12 && c[0][1].abs() < 1e-12, "{c:?}");
    }
}
