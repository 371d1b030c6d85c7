//! `ukf-mht`: a B-Human style multi-hypothesis unscented Kalman filter.

use super::linalg::{M2, M3, VarBounds, add3, cholesky3, diag3, inverse2, make_pd3, quad2};
use super::lsq::{PoseSolver, SolverConfig, measure};
use super::{MotionNoise, gate_param};
use crate::sensor::{SensorModel, could_be};
use crate::{Belief, Estimate, Localizer, LocalizerStats, RobotSetup, RobotView};
use field::params::{Flag, Int, Real};
use field::{Landmark, ParamError, Percepts, Pose2, angle_diff};

/// One hypothesis: a UKF state with its validity weight.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Hyp {
    x: Pose2,
    p: M3,
    w: f64,
}

/// Multi-hypothesis UKF on (x, y, θ) in the manner of B-Human's self-locator.
///
/// * **Hypotheses**: `hypotheses` (12) unscented Kalman filters, each with a validity
///   weight; weights are normalised to sum 1 and floored at `weight_floor` (then
///   renormalised). The estimate is the hypothesis of largest weight (the first on a
///   tie); its confidence is that weight.
/// * **Start**: with `known_start` (default), hypothesis 0 sits at the announced start
///   (σ `start_sigma_xy_m`, `start_sigma_theta_deg`) with weight 1/2, and the others, with
///   1/2 shared, are spread deterministically over the carpet; without it all of them are
///   spread, with equal weights. Spread hypotheses sit at the centres of an nx × ny grid
///   of cells over the carpet (nx·ny ≥ their count, nx:ny near the carpet's aspect),
///   headings k·137.5° (the golden angle), σ_x, σ_y half a cell and σ_θ
///   `spread_sigma_theta_deg`.
/// * **Sigma points**: 2n + 1 = 7, from the Cholesky factor of P scaled by √(n + κ)
///   (κ = `ukf_kappa`), weights κ/(n + κ) and 1/(2(n + κ)). Headings are wrapped, and
///   means of angles (headings, bearings) are taken as the reference point's angle plus
///   the weighted mean of the wrapped differences to it.
/// * **Predict**: every sigma point is composed with the odometry step, then
///   P ← Σ wᵢ·dᵢdᵢᵀ + G·Σ_u·Gᵀ ([`MotionNoise`]).
/// * **Update**, per hypothesis and landmark percept: association with the candidate of
///   smallest (linearised) Mahalanobis², then the unscented update with
///   R = diag(σ_r², σ_b²)/q (quality q clamped to ≥ 0.05). The hypothesis' weight is
///   multiplied by the likelihood ℓ = o + (1 − o)·q·exp(−d²/2)·√(det R / det S) (o the
///   sensor model's outlier floor; the square root is the density relative to an exactly
///   known pose, so wide hypotheses gain less from a match). The state is corrected only
///   when d² ≤ `gate_chi2`. With `sensor_model = "range-only"` the bearing row is
///   dropped (zero innovation and spread, unit variance: the scalar range update, and
///   ℓ the 1-D density ratio). P is symmetrised and clamped (as in `ekf`) after every step.
/// * **On the carpet**: a predict or an update that takes a hypothesis' mean off the
///   carpet puts it back on the carpet's edge (x, y clamped; heading and P kept:
///   [`super::Carpet`]).
/// * **Merging**: two hypotheses within `merge_distance_m` and `merge_angle_deg` are
///   merged into the heavier one (weights added) and the freed slot is re-seeded at the
///   next spread pose (cycling) with the floor weight.
/// * **Resets**: each frame with ≥ `min_landmarks` distinct landmarks, the pose is
///   solved from that frame's percepts alone by the same least squares as `vision`
///   (started from the estimate). When that pose is at least `reset_distance_m` or
///   `reset_angle_deg` away from the estimate and no hypothesis is within the merge
///   distance of it, the lightest hypothesis (never the estimate, unless it is the only
///   one) is replaced by one at that pose, with the fit's covariance and
///   `inject_weight` × the estimate's weight.
///   Each replacement counts in [`LocalizerStats::resets`].
/// * **Penalties**: when the robot is told it is unpenalized (`RobotView::game_state`
///   turns from `Penalized` to `Playing`), the hypotheses are replaced: the first at the
///   penalty-return spot (`field::penalty_return_spots`) nearest the estimate, the second
///   (with two or more hypotheses) at the other touchline's spot, both with the start
///   covariance and equal weight; the rest at spread poses with the floor weight. Not
///   counted as resets.
/// * No randomness is used.
///
/// Parameters: `fieldsim params NAME` lists every key with its default, range, unit
/// and meaning, from the declarations read here.
#[derive(Debug, Clone)]
pub(crate) struct UkfMht {
    landmarks: Vec<Landmark>,
    sensor: SensorModel,
    noise: MotionNoise,
    bounds: VarBounds,
    gate: f64,
    /// The carpet every hypothesis' mean is kept on ([`super::Carpet`]).
    carpet: super::Carpet,
    kappa: f64,
    weight_floor: f64,
    reset_distance: f64,
    reset_angle: f64,
    inject_weight: f64,
    merge_distance: f64,
    merge_angle: f64,
    min_landmarks: usize,
    hyps: Vec<Hyp>,
    spread: Vec<Hyp>,
    next_spread: usize,
    best: usize,
    solver: PoseSolver,
    resets: u64,
    /// The start hypothesis' covariance (also the penalty-return spots').
    p0: M3,
    watch: robot::PenaltyWatch,
    spots: [Pose2; 2],
}

const N: f64 = 3.0;

impl UkfMht {
    /// Builds it from the context (parameters in the type docs).
    pub fn new(ctx: &RobotSetup<'_>) -> Result<Self, ParamError> {
        let prm = ctx.params;
        let count = prm.int(Int::new(
            "hypotheses",
            12,
            1..=64,
            "",
            "number of UKF hypotheses",
        ))? as usize;
        let known_start = prm.flag(Flag::new(
            "known_start",
            true,
            "put one hypothesis at the announced start pose (else all are spread)",
        ))?;
        let sxy = prm.real(Real::new(
            "start_sigma_xy_m",
            0.3,
            1e-3..=20.0,
            "m",
            "σ of x and y of the start hypothesis",
        ))?;
        let st = prm
            .real(Real::new(
                "start_sigma_theta_deg",
                15.0,
                0.01..=360.0,
                "deg",
                "σ of θ of the start hypothesis",
            ))?
            .to_radians();
        let spread_st = prm
            .real(Real::new(
                "spread_sigma_theta_deg",
                45.0,
                0.01..=360.0,
                "deg",
                "σ of θ of the hypotheses spread over the carpet",
            ))?
            .to_radians();
        let sensor = SensorModel::from_params(prm)?;
        let cfg = SolverConfig {
            iterations: prm.int(super::LSQ_ITERATIONS.with_default(6))? as usize,
            max_seeds: prm.int(super::LSQ_SEEDS.with_default(8))? as usize,
            min_landmarks: prm.int(super::MIN_LANDMARKS)? as usize,
            outlier_gate: prm.real(super::OUTLIER_GATE)?,
        };
        let bounds = super::bounds();
        let n_spread = if known_start && count > 1 {
            count - 1
        } else if known_start {
            0
        } else {
            count
        };
        let spread = spread_poses(ctx, n_spread.max(1), spread_st, &bounds);
        let mut hyps = Vec::with_capacity(count);
        let p0 = make_pd3(&diag3(sxy * sxy, sxy * sxy, st * st), &bounds);
        if known_start {
            hyps.push(Hyp {
                x: ctx.start_or_centre(),
                p: p0,
                w: if count > 1 { 0.5 } else { 1.0 },
            });
        }
        let rest = count - hyps.len();
        for h in spread.iter().take(rest) {
            let w = if known_start { 0.5 } else { 1.0 } / rest as f64;
            hyps.push(Hyp { w, ..*h });
        }
        Ok(UkfMht {
            landmarks: ctx.landmarks.to_vec(),
            sensor,
            noise: MotionNoise::from_params(prm)?,
            bounds,
            gate: gate_param(prm)?,
            carpet: super::Carpet::of(ctx),
            kappa: prm.real(Real::new(
                "ukf_kappa",
                1.0,
                0.0..=10.0,
                "",
                "sigma-point spread κ",
            ))?,
            weight_floor: prm.real(Real::new(
                "weight_floor",
                1e-3,
                0.0..=0.05,
                "",
                "smallest normalised hypothesis weight",
            ))?,
            reset_distance: prm.real(Real::new(
                "reset_distance_m",
                1.5,
                0.0..=100.0,
                "m",
                "a percept-derived pose this far from the estimate replaces a hypothesis",
            ))?,
            reset_angle: prm.angle(
                Real::new(
                    "reset_angle_deg",
                    0.0,
                    0.0..=180.0,
                    "deg",
                    "... or this far in heading",
                )
                .with_default_rad(0.5),
            )?,
            inject_weight: prm.real(Real::new(
                "inject_weight",
                0.5,
                1e-6..=10.0,
                "",
                "weight of an injected hypothesis relative to the estimate's",
            ))?,
            merge_distance: prm.real(Real::new(
                "merge_distance_m",
                0.15,
                0.0..=10.0,
                "m",
                "hypotheses closer than this (and than merge_angle_deg) are merged",
            ))?,
            merge_angle: prm
                .real(Real::new(
                    "merge_angle_deg",
                    10.0,
                    0.0..=180.0,
                    "deg",
                    "... and closer than this in heading",
                ))?
                .to_radians(),
            min_landmarks: cfg.min_landmarks,
            hyps,
            spread,
            next_spread: 0,
            best: 0,
            solver: PoseSolver::new(ctx.landmarks, ctx.field.carpet_half_extent(), sensor, cfg),
            resets: 0,
            p0,
            watch: robot::PenaltyWatch::default(),
            spots: field::penalty_return_spots(ctx.field),
        })
    }

    /// Sigma points of (x, P) and their weights (mean weights = covariance weights).
    fn sigma(&self, x: &Pose2, p: &M3) -> ([Pose2; 7], f64, f64) {
        let l = cholesky3(p)
            .or_else(|| cholesky3(&make_pd3(p, &self.bounds)))
            .unwrap_or_else(|| {
                let d = make_pd3(p, &self.bounds);
                diag3(d[0][0].sqrt(), d[1][1].sqrt(), d[2][2].sqrt())
            });
        let scale = (N + self.kappa).sqrt();
        let mut pts = [*x; 7];
        for i in 0..3 {
            let c = [l[0][i] * scale, l[1][i] * scale, l[2][i] * scale];
            pts[1 + i] = Pose2::new(x.x + c[0], x.y + c[1], x.theta + c[2]);
            pts[4 + i] = Pose2::new(x.x - c[0], x.y - c[1], x.theta - c[2]);
        }
        let w0 = self.kappa / (N + self.kappa);
        let wi = 0.5 / (N + self.kappa);
        (pts, w0, wi)
    }

    /// Mean of sigma points (angle mean about the first point) and their covariance.
    fn moments(pts: &[Pose2; 7], w0: f64, wi: f64) -> (Pose2, M3) {
        let r = pts[0].theta;
        let (mut mx, mut my, mut mt) = (0.0, 0.0, 0.0);
        for (k, s) in pts.iter().enumerate() {
            let w = if k == 0 { w0 } else { wi };
            mx += w * s.x;
            my += w * s.y;
            mt += w * angle_diff(s.theta, r);
        }
        let mean = Pose2::new(mx, my, r + mt);
        let mut p = [[0.0; 3]; 3];
        for (k, s) in pts.iter().enumerate() {
            let w = if k == 0 { w0 } else { wi };
            let d = [s.x - mean.x, s.y - mean.y, angle_diff(s.theta, mean.theta)];
            for a in 0..3 {
                for b in 0..3 {
                    p[a][b] += w * d[a] * d[b];
                }
            }
        }
        (mean, p)
    }

    /// Updates hypothesis `k` with one percept; returns the likelihood factor.
    fn update_one(&mut self, k: usize, z: &field::Percept) -> f64 {
        let floor = self.sensor.outlier;
        let q = z.quality.clamp(0.05, 1.0);
        let sr = self.sensor.range_sigma(z.range_m);
        let sb = self.sensor.bearing_sigma_rad;
        // range-only: the bearing row is removed (zero innovation and spread, unit
        // variance): algebraically the scalar range update
        let ro = self.sensor.range_only;
        let r: M2 = [
            [sr * sr / q, 0.0],
            [0.0, if ro { 1.0 } else { sb * sb / q }],
        ];
        let h = self.hyps[k];
        // association by the linearised Mahalanobis²
        let mut best: Option<(f64, usize)> = None;
        for (i, l) in self.landmarks.iter().enumerate() {
            if !could_be(z, l) {
                continue;
            }
            let m = measure(&h.x, l.position);
            if !m.bearing_ok {
                continue;
            }
            let (hm, nu) = m.rows(z.range_m, z.bearing_rad, ro);
            let mut s = r;
            for (a, row) in s.iter_mut().enumerate() {
                for (b, v) in row.iter_mut().enumerate() {
                    for c in 0..3 {
                        for d in 0..3 {
                            *v += hm[a][c] * h.p[c][d] * hm[b][d];
                        }
                    }
                }
            }
            if let Some((si, _)) = inverse2(&s) {
                let d2 = quad2(&si, nu);
                if d2.is_finite() && best.is_none_or(|b| d2 < b.0) {
                    best = Some((d2, i));
                }
            }
        }
        let Some((_, li)) = best else { return floor };
        let lpos = self.landmarks[li].position;
        // unscented transform of the measurement
        let (pts, w0, wi) = self.sigma(&h.x, &h.p);
        let mut zs = [[0.0; 2]; 7];
        for (k2, s) in pts.iter().enumerate() {
            let m = measure(s, lpos);
            if !m.bearing_ok {
                return floor;
            }
            zs[k2] = [m.r, if ro { 0.0 } else { m.b }];
        }
        let rb = zs[0][1];
        let (mut zr, mut zb) = (0.0, 0.0);
        for (k2, zz) in zs.iter().enumerate() {
            let w = if k2 == 0 { w0 } else { wi };
            zr += w * zz[0];
            zb += w * angle_diff(zz[1], rb);
        }
        let zb = rb + zb;
        let mut s = r;
        let mut pxz = [[0.0; 2]; 3];
        for (k2, (zz, pt)) in zs.iter().zip(pts.iter()).enumerate() {
            let w = if k2 == 0 { w0 } else { wi };
            let dz = [zz[0] - zr, angle_diff(zz[1], zb)];
            let dx = [pt.x - h.x.x, pt.y - h.x.y, angle_diff(pt.theta, h.x.theta)];
            for a in 0..2 {
                for b in 0..2 {
                    s[a][b] += w * dz[a] * dz[b];
                }
            }
            for a in 0..3 {
                for b in 0..2 {
                    pxz[a][b] += w * dx[a] * dz[b];
                }
            }
        }
        let Some((si, det_s)) = inverse2(&s) else {
            return floor;
        };
        let nu = [
            z.range_m - zr,
            if ro {
                0.0
            } else {
                angle_diff(z.bearing_rad, zb)
            },
        ];
        let d2 = quad2(&si, nu);
        if !d2.is_finite() {
            return floor;
        }
        let det_r = r[0][0] * r[1][1];
        let rel = (det_r / det_s).clamp(0.0, 1.0).sqrt();
        let lik = floor + (1.0 - floor) * q * libm::exp(-0.5 * d2) * rel;
        if d2 <= self.gate {
            let mut kg = [[0.0; 2]; 3];
            for a in 0..3 {
                for b in 0..2 {
                    kg[a][b] = pxz[a][0] * si[0][b] + pxz[a][1] * si[1][b];
                }
            }
            let dx: [f64; 3] = std::array::from_fn(|a| kg[a][0] * nu[0] + kg[a][1] * nu[1]);
            if dx.iter().all(|v| v.is_finite()) {
                // P − K S Kᵀ
                let mut p = h.p;
                for a in 0..3 {
                    for b in 0..3 {
                        let mut ksk = 0.0;
                        for c in 0..2 {
                            for d in 0..2 {
                                ksk += kg[a][c] * s[c][d] * kg[b][d];
                            }
                        }
                        p[a][b] -= ksk;
                    }
                }
                let hk = &mut self.hyps[k];
                hk.x =
                    self.carpet
                        .keep(Pose2::new(h.x.x + dx[0], h.x.y + dx[1], h.x.theta + dx[2]));
                hk.p = make_pd3(&p, &self.bounds);
            }
        }
        lik
    }

    /// Normalises the weights (uniform if they all vanished), applies the floor and picks
    /// the best.
    fn normalise(&mut self) {
        let sum: f64 = self.hyps.iter().map(|h| h.w).sum();
        let n = self.hyps.len() as f64;
        for h in &mut self.hyps {
            h.w = if sum.is_finite() && sum > 0.0 {
                (h.w / sum).max(self.weight_floor)
            } else {
                1.0 / n
            };
        }
        let sum: f64 = self.hyps.iter().map(|h| h.w).sum();
        for h in &mut self.hyps {
            h.w /= sum;
        }
        self.best = self.argmax();
    }

    fn argmax(&self) -> usize {
        let mut best = 0;
        for (i, h) in self.hyps.iter().enumerate() {
            if h.w > self.hyps[best].w {
                best = i;
            }
        }
        best
    }

    fn close(&self, a: &Pose2, b: &Pose2) -> bool {
        a.distance(b) < self.merge_distance && angle_diff(a.theta, b.theta).abs() < self.merge_angle
    }

    fn merge(&mut self) {
        let n = self.hyps.len();
        for i in 0..n {
            for j in (i + 1)..n {
                if !self.close(&self.hyps[i].x, &self.hyps[j].x) {
                    continue;
                }
                let (keep, drop) = if self.hyps[j].w > self.hyps[i].w {
                    (j, i)
                } else {
                    (i, j)
                };
                self.hyps[keep].w += self.hyps[drop].w;
                let s = self.spread[self.next_spread % self.spread.len()];
                self.next_spread = (self.next_spread + 1) % self.spread.len();
                self.hyps[drop] = Hyp {
                    w: self.weight_floor,
                    ..s
                };
            }
        }
    }
}

/// The deterministic spread of hypotheses over the carpet (see the type docs).
fn spread_poses(ctx: &RobotSetup<'_>, n: usize, sigma_theta: f64, b: &VarBounds) -> Vec<Hyp> {
    let (len, wid) = (ctx.field.carpet_length_m, ctx.field.carpet_width_m);
    let mut nx = ((n as f64 * len / wid).sqrt().ceil() as usize).max(1);
    let ny = n.div_ceil(nx).max(1);
    while (nx - 1) * ny >= n && nx > 1 {
        nx -= 1;
    }
    let (cx, cy) = (len / nx as f64, wid / ny as f64);
    let mut out = Vec::with_capacity(n);
    'grid: for iy in 0..ny {
        for ix in 0..nx {
            if out.len() == n {
                break 'grid;
            }
            let k = out.len() as f64;
            let x = -len / 2.0 + cx * (ix as f64 + 0.5);
            let y = -wid / 2.0 + cy * (iy as f64 + 0.5);
            let p = diag3(cx * cx / 4.0, cy * cy / 4.0, sigma_theta * sigma_theta);
            out.push(Hyp {
                x: Pose2::new(x, y, k * 137.5f64.to_radians()),
                p: make_pd3(&p, b),
                w: 0.0,
            });
        }
    }
    out
}

impl Localizer for UkfMht {
    fn name(&self) -> &'static str {
        "ukf-mht"
    }

    fn observe(&mut self, view: &RobotView<'_>) {
        if !self.watch.unpenalized(view) {
            return;
        }
        let near = crate::nearest_spot(&self.spots, &self.hyps[self.best].x);
        let far = if near == self.spots[0] {
            self.spots[1]
        } else {
            self.spots[0]
        };
        for (i, h) in self.hyps.iter_mut().enumerate() {
            *h = match i {
                0 | 1 => Hyp {
                    x: if i == 0 { near } else { far },
                    p: self.p0,
                    w: 0.5,
                },
                _ => {
                    let s = self.spread[self.next_spread % self.spread.len()];
                    self.next_spread = (self.next_spread + 1) % self.spread.len();
                    Hyp {
                        w: self.weight_floor,
                        ..s
                    }
                }
            };
        }
        self.normalise();
    }

    fn predict(&mut self, u: &Pose2) {
        if !u.is_finite() {
            return;
        }
        for k in 0..self.hyps.len() {
            let h = self.hyps[k];
            let (mut pts, w0, wi) = self.sigma(&h.x, &h.p);
            for s in &mut pts {
                *s = s.compose(u);
            }
            let (mean, p) = Self::moments(&pts, w0, wi);
            let q = self.noise.field_noise(mean.theta, u);
            let hk = &mut self.hyps[k];
            hk.x = self.carpet.keep(mean);
            hk.p = make_pd3(&add3(&p, &q), &self.bounds);
        }
    }

    fn update(&mut self, percepts: &Percepts) {
        for z in percepts.landmarks() {
            let q = z.quality;
            if !(q.is_finite() && q > 0.0 && z.range_m.is_finite() && z.bearing_rad.is_finite())
                || z.range_m < super::lsq::MIN_RANGE_M
            {
                continue;
            }
            for k in 0..self.hyps.len() {
                let l = self.update_one(k, z);
                self.hyps[k].w *= l;
            }
            // keep the weights in range between percepts
            let m = self.hyps.iter().map(|h| h.w).fold(0.0, f64::max);
            if m > 0.0 && m.is_finite() {
                for h in &mut self.hyps {
                    h.w /= m;
                }
            }
        }
        self.normalise();
        self.merge();
        self.normalise();
        // percept-derived reset
        self.solver.load(percepts, &self.landmarks);
        if self.solver.loaded() < self.min_landmarks {
            return;
        }
        let est = self.hyps[self.best];
        let Some(fix) = self.solver.solve(&est.x) else {
            return;
        };
        let incompatible = fix.pose.distance(&est.x) >= self.reset_distance
            || angle_diff(fix.pose.theta, est.x.theta).abs() >= self.reset_angle;
        if !incompatible || self.hyps.iter().any(|h| self.close(&h.x, &fix.pose)) {
            return;
        }
        let mut worst: Option<usize> = None;
        let single = self.hyps.len() == 1;
        for (i, h) in self.hyps.iter().enumerate() {
            if (i != self.best || single) && worst.is_none_or(|w| h.w < self.hyps[w].w) {
                worst = Some(i);
            }
        }
        let Some(worst) = worst else { return };
        self.hyps[worst] = Hyp {
            x: fix.pose,
            p: make_pd3(&fix.cov, &self.bounds),
            w: self.inject_weight * est.w,
        };
        self.resets += 1;
        self.normalise();
    }

    fn estimate(&self) -> Estimate {
        let h = &self.hyps[self.best];
        Estimate {
            pose: h.x,
            covariance: h.p,
            confidence: h.w.clamp(0.0, 1.0),
        }
    }

    /// Every hypothesis (mean, covariance, normalised weight), in slot order.
    fn belief(&self) -> Belief {
        Belief {
            samples: Vec::new(),
            hypotheses: self.hyps.iter().map(|h| (h.x, h.p, h.w)).collect(),
        }
    }

    fn stats(&self) -> LocalizerStats {
        LocalizerStats {
            resets: self.resets,
        }
    }
}
