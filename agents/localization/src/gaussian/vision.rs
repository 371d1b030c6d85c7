//! `vision`: the pose from the current frame's landmark percepts alone.

use super::linalg::{M3, VarBounds, diag3, make_pd3};
use super::lsq::{PoseSolver, SolverConfig};
use crate::sensor::SensorModel;
use crate::{Estimate, Localizer, RobotSetup};
use field::params::Real;
use field::{Landmark, ParamError, Percepts, Pose2};

/// The thesis's "Vision" row (methods §3.1): each frame, the pose is solved from that
/// frame's landmark percepts alone by weighted nonlinear least squares on range and
/// bearing residuals (Levenberg–Marquardt, started from the previous estimate and from
/// circle-intersection triangulations of the two best percepts; see `gaussian::lsq`).
/// Unidentified percepts are associated with the nearest candidate under the current
/// iterate. There is no motion model: [`Localizer::predict`] ignores the odometry, so
/// between fixes the estimate stands still.
///
/// When a frame gives no fix (fewer than `min_landmarks` distinct landmarks, degenerate
/// geometry, contradictory percepts that the outlier gate cannot reconcile, or a solution
/// off the carpet) the last estimate is held, with its covariance, and the confidence
/// decays by `hold_decay` per held frame. It starts at the announced start pose with
/// the covariance below and confidence 0 until its first fix.
///
/// Parameters: `fieldsim params NAME` lists every key with its default, range, unit
/// and meaning, from the declarations read here.
///
/// The confidence after a fix is exp(−cost / (2·max(1, m − 3))) with m the number of
/// scalar measurements used: 1 for an exact fit, smaller the worse the percepts agree.
#[derive(Debug, Clone)]
pub(crate) struct Vision {
    landmarks: Vec<Landmark>,
    solver: PoseSolver,
    bounds: VarBounds,
    hold_decay: f64,
    pose: Pose2,
    cov: M3,
    confidence: f64,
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
        Ok(Vision {
            landmarks: ctx.landmarks.to_vec(),
            solver: PoseSolver::new(ctx.landmarks, ctx.field.carpet_half_extent(), sensor, cfg),
            bounds: super::bounds(),
            hold_decay,
            pose: ctx.start_or_centre(),
            cov: diag3(sxy * sxy, sxy * sxy, st * st),
            confidence: 0.0,
        })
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
        match self.solver.solve(&self.pose) {
            Some(fix) => {
                self.pose = fix.pose;
                self.cov = make_pd3(&fix.cov, &self.bounds);
                let dof = (fix.measurements as f64 - 3.0).max(1.0);
                self.confidence = libm::exp(-0.5 * fix.cost / dof).clamp(0.0, 1.0);
            }
            None => self.confidence *= self.hold_decay,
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
