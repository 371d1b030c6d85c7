//! `sensor-resetting`: Sensor Resetting Localization (Lenser & Veloso, 2000).

use super::particles::{Cloud, CloudParams, EstimateMemo, Particle};
use super::{Obs, Scan};
use crate::{Belief, Estimate, Localizer, LocalizerStats, RobotSetup, RobotView};
use field::params::Real;
use field::{ParamError, Percepts, Pose2};
use std::f64::consts::{PI, TAU};

/// MCL that replaces part of its particles by poses drawn from the current percepts when
/// the percepts fit the particles badly.
///
/// Per frame with landmark percepts: weight as `mcl`; the *expected fit* is Σ ŵᵢ·fitᵢ
/// (weights before this frame; fit = mean over percepts of quality × Gaussian match, in
/// `[0, 1]`). When it is below `reset_fit`, the set is resampled (systematic) and then each
/// particle is independently replaced, with probability `1 − expected_fit/reset_fit`
/// (Lenser & Veloso's share `1 − p̄/threshold`), by a pose drawn from the percepts;
/// otherwise resampling as `mcl` (effective sample size below `resample_ess`·N).
///
/// A pose drawn from the percepts: with two or more percepts having candidates at
/// distinct positions, two of them are picked at random with a random candidate landmark
/// each, the two ranges are perturbed by their σ, and the robot is put at the
/// intersection of the two range circles on the side where the bearing difference
/// matches; otherwise (or when the circles do not meet) one percept and candidate are
/// picked and the robot is put on the circle of the (perturbed) measured range around it
/// at a uniform angle. The heading then makes the measured bearing (perturbed by its σ)
/// point at the landmark. Draws off the carpet are retried up to 4 times; when all five
/// fall off it, the particle is kept as resampled (a robot is never off the carpet, and
/// the percepts then offer no pose on it for this draw: on the symmetric spl-2020 field,
/// where a post has four candidate posts, a wrong pair of candidates puts the circles'
/// intersection behind a goal, where the same ranges and bearings are seen). Every
/// replaced particle counts as a reset (an injection).
///
/// With `sensor_model = "range-only"` the draw uses no bearing, as the likelihood it
/// resets against: the side of the two circles' intersection is picked at random, and
/// the heading is uniform (the percepts' ranges say nothing of it; the motion sorts the
/// headings out over the following frames).
///
/// Parameters: `fieldsim params NAME` lists every key with its default, range, unit
/// and meaning, from the declarations read here.
pub(crate) struct SensorResetting {
    cloud: Cloud,
    reset_fit: f64,
    resample_ess: f64,
    replaced: u64,
    /// The estimate of the current particles once computed ([`EstimateMemo`]).
    memo: EstimateMemo,
}

impl SensorResetting {
    /// Builds it (parameters in the struct docs).
    pub fn new(ctx: &RobotSetup<'_>) -> Result<SensorResetting, ParamError> {
        let p = ctx.params;
        let cp = CloudParams::from_params(ctx, 1000, 1_000_000)?;
        Ok(SensorResetting {
            cloud: Cloud::new(ctx, "sensor-resetting", cp, cp.n)?,
            reset_fit: p.real(Real::new(
                "reset_fit",
                0.1,
                0.0..=1.0,
                "",
                "expected fit below which the sensor reset replaces particles",
            ))?,
            resample_ess: p.real(super::RESAMPLE_ESS)?,
            replaced: 0,
            memo: EstimateMemo::default(),
        })
    }
}

/// A pose on the carpet drawn from the percepts in `scan` (struct docs of
/// [`SensorResetting`]), or `None` when five draws in a row fall off it.
fn draw_from_percepts(cloud: &mut Cloud) -> Option<Particle> {
    for _ in 0..5 {
        let q = draw_once(cloud);
        if q.x.abs() <= cloud.hx && q.y.abs() <= cloud.hy {
            return Some(q);
        }
    }
    None
}

fn pick_candidate(cloud: &mut Cloud, o: &Obs) -> [f64; 2] {
    let k = cloud.rng.range(o.first, o.end);
    cloud.scan.cand[k].0
}

fn perturbed_range(cloud: &mut Cloud, o: &Obs) -> f64 {
    let s = cloud.scan.model.range_sigma(o.range);
    (o.range + s * cloud.normal()).max(0.0)
}

fn draw_once(cloud: &mut Cloud) -> Particle {
    let scan: &Scan = &cloud.scan;
    let n = scan.obs.len();
    let sb = scan.model.bearing_sigma_rad;
    let i = cloud.rng.range(0, n);
    let oi = cloud.scan.obs[i];
    let li = pick_candidate(cloud, &oi);
    let ri = perturbed_range(cloud, &oi);
    if n >= 2 {
        let mut j = cloud.rng.range(0, n - 1);
        if j >= i {
            j += 1;
        }
        let oj = cloud.scan.obs[j];
        let lj = pick_candidate(cloud, &oj);
        let rj = perturbed_range(cloud, &oj);
        let (dx, dy) = (lj[0] - li[0], lj[1] - li[1]);
        let d = (dx * dx + dy * dy).sqrt();
        if d > 1e-6 && ri + rj >= d && (ri - rj).abs() <= d {
            // circle intersection
            let a = (ri * ri - rj * rj + d * d) / (2.0 * d);
            let h = (ri * ri - a * a).max(0.0).sqrt();
            let (ux, uy) = (dx / d, dy / d);
            let (mx, my) = (li[0] + a * ux, li[1] + a * uy);
            if cloud.scan.model.range_only {
                let sgn = if cloud.rng.uniform() < 0.5 { 1.0 } else { -1.0 };
                let (px, py) = (mx - sgn * h * uy, my + sgn * h * ux);
                let th = cloud.rng.uniform() * TAU - PI;
                return Particle::new(px, py, th);
            }
            let want = field::angle_diff(oi.bearing, oj.bearing);
            let mut best = (f64::INFINITY, 0.0, 0.0);
            for sgn in [1.0, -1.0] {
                let (px, py) = (mx - sgn * h * uy, my + sgn * h * ux);
                let ai = libm::atan2(li[1] - py, li[0] - px);
                let aj = libm::atan2(lj[1] - py, lj[0] - px);
                let err = field::angle_diff(field::angle_diff(ai, aj), want).abs();
                if err < best.0 {
                    best = (err, px, py);
                }
            }
            let (_, px, py) = best;
            let ai = libm::atan2(li[1] - py, li[0] - px);
            let th = ai - oi.bearing + sb * cloud.normal();
            return Particle::new(px, py, th);
        }
    }
    let phi = cloud.rng.uniform() * TAU - PI;
    let (px, py) = (li[0] + ri * libm::cos(phi), li[1] + ri * libm::sin(phi));
    if cloud.scan.model.range_only {
        let th = cloud.rng.uniform() * TAU - PI;
        return Particle::new(px, py, th);
    }
    // the landmark is seen in the direction phi + π from the robot
    let th = phi + PI - oi.bearing + sb * cloud.normal();
    Particle::new(px, py, th)
}

impl Localizer for SensorResetting {
    fn name(&self) -> &'static str {
        "sensor-resetting"
    }

    /// Re-seeds on the penalty-return spots when told it is unpenalized (as `mcl`).
    fn observe(&mut self, view: &RobotView<'_>) {
        self.memo.clear();
        self.cloud.observe_game(view);
    }

    fn predict(&mut self, odometry: &Pose2) {
        self.memo.clear();
        self.cloud.predict(odometry);
    }

    fn update(&mut self, percepts: &Percepts) {
        self.memo.clear();
        let Some(wg) = self.cloud.weigh(percepts) else {
            return;
        };
        if self.reset_fit > 0.0 && wg.expected_fit < self.reset_fit {
            let share = (1.0 - wg.expected_fit / self.reset_fit).clamp(0.0, 1.0);
            self.cloud.resample();
            for i in 0..self.cloud.p.len() {
                if self.cloud.rng.uniform() < share
                    && let Some(q) = draw_from_percepts(&mut self.cloud)
                {
                    self.cloud.p.set(i, q);
                    self.replaced += 1;
                }
            }
        } else {
            self.cloud.resample_if(self.resample_ess);
        }
    }

    fn estimate(&self) -> Estimate {
        self.memo.get_or(|| self.cloud.estimate())
    }

    fn belief(&self) -> Belief {
        self.cloud.belief()
    }

    fn stats(&self) -> LocalizerStats {
        LocalizerStats {
            resets: self.replaced,
        }
    }
}
