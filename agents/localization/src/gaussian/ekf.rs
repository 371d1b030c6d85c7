//! `ekf`: the landmark range/bearing extended Kalman filter (methods §3.7).

use super::linalg::{M2, M3, VarBounds, add3, diag3, inverse2, make_pd3, quad2, sandwich3};
use super::lsq::{MIN_RANGE_M, measure};
use super::{MotionNoise, gate_param};
use crate::sensor::{SensorModel, could_be};
use crate::{Belief, Estimate, Localizer, RobotSetup, RobotView};
use field::params::{Flag, Real};
use field::{Landmark, ParamError, Percepts, Pose2};
use std::collections::VecDeque;

/// An association candidate: Mahalanobis², innovation, measurement Jacobian, S⁻¹.
type Candidate = (f64, [f64; 2], [[f64; 3]; 2], M2);

/// Extended Kalman filter on (x, y, θ), started at the announced start pose.
///
/// * **Predict**: x ← x ∘ u (the odometry step composed in the robot frame);
///   P ← F·P·Fᵀ + G·Σ_u·Gᵀ with F = ∂(x ∘ u)/∂x and Σ_u the process noise of
///   the step ([`MotionNoise`]: proportional to the step, plus a
///   per-step floor).
/// * **Update**, sequentially per landmark percept: measurement (range, bearing) with
///   R = diag(σ_r², σ_b²)/q from the shared [`SensorModel`] and the percept's quality q
///   (clamped to ≥ 0.05; percepts of quality 0 are ignored). A percept whose landmark
///   is unknown takes the candidate (same kind and colour) of smallest Mahalanobis²
///   d² = νᵀS⁻¹ν, S = H·P·Hᵀ + R. Percepts with d² > `gate_chi2` are rejected
///   (χ² gate on 2 DOF). Accepted ones update with the Joseph form
///   P ← (I − KH)·P·(I − KH)ᵀ + K·R·Kᵀ; P is then symmetrised and clamped (variances
///   σ_xy ∈ [1 mm, 20 m], σ_θ ∈ [0.01°, 2π], correlations |ρ| ≤ 0.99) so it stays
///   symmetric positive-definite. Percepts nearer than 5 cm (measured or expected)
///   carry no usable bearing and are skipped.
/// * `sensor_model = "range-only"`: the bearing row is dropped (a zero row with zero
///   innovation and unit variance, algebraically the scalar range update), so the
///   heading is corrected only through its correlation with the position; the gate is
///   still `gate_chi2` (now on the 1-DOF d², so looser than its 2-DOF meaning).
/// * **On the carpet**: a predict or an update that takes the mean off the carpet puts it
///   back on the carpet's edge (x, y clamped; heading and P kept: [`super::Carpet`]).
/// * A single hypothesis: after a kidnap every percept fails the gate and the filter
///   keeps dead-reckoning; it does not recover by itself (methods §3.7).
/// * **Penalties**: when the robot is told it is unpenalized (`RobotView::game_state`
///   turns from `Penalized` to `Playing`), the state is reset to the penalty-return spot
///   (`field::penalty_return_spots`) nearest the estimate (where the robot was picked up:
///   the rules put it back on the nearer touchline when there is no ball to go by), with
///   the start covariance (`start_sigma_xy_m`, `start_sigma_theta_deg`). On the other
///   touchline it stays lost, as after a kidnap.
/// * **Percept latency** (`[sensor] latency_ms`: the percepts handed over at frame f were
///   captured at frame c < f, `RobotView::percepts_from`): with `compensate_latency`
///   (default true) the filter keeps a lagged copy of itself at the capture of the last
///   percepts it applied and the odometry steps since. Percepts of capture c advance the
///   lagged copy with the odometry up to c, update it there, and the current state is
///   that copy predicted again with the odometry of c + 1 … f: the percepts are applied
///   where they were taken, not at today's pose (exact for the EKF, whose predictions do
///   not depend on the percepts). Percepts of the current frame take the plain path, so
///   without latency the filter is bit for bit the one without compensation. At most 256
///   steps are kept (an older step is folded into the lagged copy). Percepts captured
///   before the last penalty reset (a penalty shorter than the latency: the capture was
///   taken on the field before the robot was picked up) are dropped: they were taken at a
///   pose the reset has discarded. With `compensate_latency = false` delayed percepts are
///   applied as if current.
/// * Confidence: a = running acceptance rate of percepts (updated as
///   a ← 0.9·a + 0.1·accepted/seen in frames with percepts, starting at 1) times
///   exp(−σ_pos / 0.5 m), σ_pos = √(P_xx + P_yy).
///
/// Parameters: `fieldsim params NAME` lists every key with its default, range, unit
/// and meaning, from the declarations read here.
#[derive(Debug, Clone)]
pub(crate) struct Ekf {
    landmarks: Vec<Landmark>,
    sensor: SensorModel,
    noise: MotionNoise,
    gate: f64,
    bounds: VarBounds,
    /// The carpet the mean is kept on ([`super::Carpet`]).
    carpet: super::Carpet,
    x: Pose2,
    p: M3,
    accept: f64,
    /// The start covariance (also the penalty-return reset's).
    p0: M3,
    watch: robot::PenaltyWatch,
    spots: [Pose2; 2],
    /// `compensate_latency`.
    compensate: bool,
    /// This frame's index and the capture its percepts come from (from `observe`).
    now: Option<u64>,
    from: Option<u64>,
    /// The state at the capture of the last percepts applied (`None` before any)…
    lag_frame: Option<u64>,
    lag_x: Pose2,
    lag_p: M3,
    /// …and the odometry steps of the frames after it, oldest first: the current state is
    /// the lagged one predicted through them.
    pending: VecDeque<(u64, Pose2)>,
    /// The frame of the last penalty-return reset: percepts captured before it are dropped.
    reset_at: Option<u64>,
}

/// The most odometry steps kept for delayed percepts (500 ms of latency is 15 frames at
/// 30 Hz).
const MAX_PENDING: usize = 256;

impl Ekf {
    /// Builds it from the context (parameters in the type docs).
    pub fn new(ctx: &RobotSetup<'_>) -> Result<Self, ParamError> {
        let prm = ctx.params;
        let sxy = prm.real(Real::new(
            "start_sigma_xy_m",
            0.3,
            1e-3..=20.0,
            "m",
            "σ of x and y of the initial belief around the announced start pose",
        ))?;
        let st = prm
            .real(Real::new(
                "start_sigma_theta_deg",
                15.0,
                0.01..=360.0,
                "deg",
                "σ of θ of the initial belief around the announced start pose",
            ))?
            .to_radians();
        let compensate = prm.flag(Flag::new(
            "compensate_latency",
            true,
            "apply delayed percepts (percept latency) at the pose of their capture, by \
             updating a lagged copy of the filter and predicting again to the current frame; \
             false: apply them as if taken now",
        ))?;
        let bounds = super::bounds();
        let p0 = make_pd3(&diag3(sxy * sxy, sxy * sxy, st * st), &bounds);
        let x0 = ctx.start_or_centre();
        Ok(Ekf {
            landmarks: ctx.landmarks.to_vec(),
            sensor: SensorModel::from_params(prm)?,
            noise: MotionNoise::from_params(prm)?,
            gate: gate_param(prm)?,
            bounds,
            carpet: super::Carpet::of(ctx),
            x: x0,
            p: p0,
            accept: 1.0,
            p0,
            watch: robot::PenaltyWatch::default(),
            spots: field::penalty_return_spots(ctx.field),
            compensate,
            now: None,
            from: None,
            lag_frame: None,
            lag_x: x0,
            lag_p: p0,
            pending: VecDeque::new(),
            reset_at: None,
        })
    }

    /// One odometry step of the predict: x ∘ u and F·P·Fᵀ + G·Σ_u·Gᵀ (a non-finite step
    /// is skipped).
    fn propagate(&self, x: &mut Pose2, p: &mut M3, u: &Pose2) {
        if !u.is_finite() {
            return;
        }
        let (s, c) = (libm::sin(x.theta), libm::cos(x.theta));
        let f = [
            [1.0, 0.0, -s * u.x - c * u.y],
            [0.0, 1.0, c * u.x - s * u.y],
            [0.0, 0.0, 1.0],
        ];
        let q = self.noise.field_noise(x.theta, u);
        *x = self.carpet.keep(x.compose(u));
        *p = make_pd3(&add3(&sandwich3(&f, p), &q), &self.bounds);
    }

    /// The lagged copy is the current state (after an update of the current frame, a
    /// reset).
    fn catch_up(&mut self, frame: Option<u64>) {
        self.lag_frame = frame;
        self.lag_x = self.x;
        self.lag_p = self.p;
        self.pending.clear();
    }

    /// Applies percepts captured at frame `c`, before the current one: the lagged copy
    /// advanced to `c`, updated there, then predicted again to now.
    fn update_delayed(&mut self, c: u64, percepts: &Percepts) {
        let (mut x, mut p) = (self.lag_x, self.lag_p);
        while let Some(&(k, u)) = self.pending.front() {
            if k > c {
                break;
            }
            self.propagate(&mut x, &mut p, &u);
            self.pending.pop_front();
        }
        (self.x, self.p) = (x, p);
        self.correct(percepts);
        self.lag_frame = Some(c);
        (self.lag_x, self.lag_p) = (self.x, self.p);
        let (mut x, mut p) = (self.x, self.p);
        for (_, u) in &self.pending {
            self.propagate(&mut x, &mut p, u);
        }
        (self.x, self.p) = (x, p);
    }
}

impl Localizer for Ekf {
    fn name(&self) -> &'static str {
        "ekf"
    }

    fn observe(&mut self, view: &RobotView<'_>) {
        self.now = Some(view.frame_index);
        self.from = view.percepts_from.map(|c| c.frame_index);
        if self.watch.unpenalized(view) {
            self.x = crate::nearest_spot(&self.spots, &self.x);
            self.p = self.p0;
            // percepts captured before the robot was put down are of no use after it
            self.catch_up(view.frame_index.checked_sub(1));
            self.reset_at = Some(view.frame_index);
        }
    }

    fn predict(&mut self, u: &Pose2) {
        let (mut x, mut p) = (self.x, self.p);
        self.propagate(&mut x, &mut p, u);
        (self.x, self.p) = (x, p);
        if let (true, Some(f)) = (self.compensate, self.now) {
            self.pending.push_back((f, *u));
            if self.pending.len() > MAX_PENDING {
                let (k, u) = self.pending.pop_front().expect("not empty");
                let (mut x, mut p) = (self.lag_x, self.lag_p);
                self.propagate(&mut x, &mut p, &u);
                (self.lag_frame, self.lag_x, self.lag_p) = (Some(k), x, p);
            }
        }
    }

    fn update(&mut self, percepts: &Percepts) {
        let (now, from) = (self.now.take(), self.from.take());
        if !self.compensate || now.is_none() {
            self.correct(percepts);
            return;
        }
        match from {
            // nothing arrived: the lagged copy waits for the percepts still on their way
            None => {}
            // captured on the field before the robot was picked up (a penalty shorter than
            // the latency): taken at a pose the reset discarded
            Some(c) if self.reset_at.is_some_and(|r| c < r) => {}
            Some(c) if Some(c) == now => {
                self.correct(percepts);
                self.catch_up(now);
            }
            Some(c) if self.lag_frame.is_none_or(|l| c > l) => self.update_delayed(c, percepts),
            // older than the lagged copy and not before a reset: only when the latency
            // exceeds MAX_PENDING frames (500 ms at more than 512 Hz, within the scenario
            // ranges), applied as if current
            Some(_) => self.correct(percepts),
        }
    }

    /// The one Gaussian, with weight 1.
    fn belief(&self) -> Belief {
        Belief {
            samples: Vec::new(),
            hypotheses: vec![(self.x, self.p, 1.0)],
        }
    }

    fn estimate(&self) -> Estimate {
        let sp = (self.p[0][0] + self.p[1][1]).sqrt();
        Estimate {
            pose: self.x,
            covariance: self.p,
            confidence: (self.accept * libm::exp(-sp / 0.5)).clamp(0.0, 1.0),
        }
    }
}

impl Ekf {
    /// The sequential landmark updates of the current state (type docs).
    fn correct(&mut self, percepts: &Percepts) {
        let (mut seen, mut accepted) = (0u32, 0u32);
        for z in percepts.landmarks() {
            let q = z.quality;
            if !(q.is_finite() && q > 0.0 && z.range_m.is_finite() && z.bearing_rad.is_finite())
                || z.range_m < MIN_RANGE_M
            {
                continue;
            }
            let q = q.clamp(0.05, 1.0);
            let sr = self.sensor.range_sigma(z.range_m);
            let sb = self.sensor.bearing_sigma_rad;
            // range-only: the bearing row is removed (zero row, zero innovation, unit
            // variance), which is algebraically the scalar range update
            let ro = self.sensor.range_only;
            let r: M2 = [
                [sr * sr / q, 0.0],
                [0.0, if ro { 1.0 } else { sb * sb / q }],
            ];
            // association: the candidate of smallest Mahalanobis²
            let mut best: Option<Candidate> = None;
            for l in self.landmarks.iter().filter(|l| could_be(z, l)) {
                let m = measure(&self.x, l.position);
                if !m.bearing_ok {
                    continue;
                }
                let (h, nu) = m.rows(z.range_m, z.bearing_rad, ro);
                let mut sm = r;
                for (i, row) in sm.iter_mut().enumerate() {
                    for (j, v) in row.iter_mut().enumerate() {
                        for a in 0..3 {
                            for b in 0..3 {
                                *v += h[i][a] * self.p[a][b] * h[j][b];
                            }
                        }
                    }
                }
                let Some((si, _)) = inverse2(&sm) else {
                    continue;
                };
                let d2 = quad2(&si, nu);
                if d2.is_finite() && best.is_none_or(|b| d2 < b.0) {
                    best = Some((d2, nu, h, si));
                }
            }
            let Some((d2, nu, h, si)) = best else {
                continue;
            };
            seen += 1;
            if d2 > self.gate {
                continue;
            }
            // K = P Hᵀ S⁻¹ (3×2)
            let mut pht = [[0.0; 2]; 3];
            for (a, row) in pht.iter_mut().enumerate() {
                for (i, v) in row.iter_mut().enumerate() {
                    *v = (0..3).map(|b| self.p[a][b] * h[i][b]).sum();
                }
            }
            let mut k = [[0.0; 2]; 3];
            for a in 0..3 {
                for i in 0..2 {
                    k[a][i] = pht[a][0] * si[0][i] + pht[a][1] * si[1][i];
                }
            }
            let dx: [f64; 3] = std::array::from_fn(|a| k[a][0] * nu[0] + k[a][1] * nu[1]);
            if !dx.iter().all(|v| v.is_finite()) {
                continue;
            }
            // Joseph form
            let mut ikh = diag3(1.0, 1.0, 1.0);
            for (a, row) in ikh.iter_mut().enumerate() {
                for (b, v) in row.iter_mut().enumerate() {
                    *v -= k[a][0] * h[0][b] + k[a][1] * h[1][b];
                }
            }
            let mut krk = [[0.0; 3]; 3];
            for (a, row) in krk.iter_mut().enumerate() {
                for (b, v) in row.iter_mut().enumerate() {
                    *v = k[a][0] * r[0][0] * k[b][0] + k[a][1] * r[1][1] * k[b][1];
                }
            }
            self.x = self.carpet.keep(Pose2::new(
                self.x.x + dx[0],
                self.x.y + dx[1],
                self.x.theta + dx[2],
            ));
            self.p = make_pd3(&add3(&sandwich3(&ikh, &self.p), &krk), &self.bounds);
            accepted += 1;
        }
        if seen > 0 {
            self.accept = 0.9 * self.accept + 0.1 * f64::from(accepted) / f64::from(seen);
        }
    }
}
