//! The landmark measurement model in the form the Gaussian filters need (expected range
//! and bearing with their Jacobian), and the weighted nonlinear least-squares pose solver
//! that `vision` uses every frame and `ukf-mht` uses for its percept-derived poses.
//!
//! The solver minimises Σ qᵢ·[(rᵢ − r̂ᵢ)²/σ_r² + (bᵢ − b̂ᵢ)²/σ_b²] over (x, y, θ) with
//! Levenberg–Marquardt, where σ_r, σ_b come from the shared [`SensorModel`] and qᵢ is the
//! percept's quality. A percept whose landmark is unknown is associated, at every
//! iterate, with the candidate landmark (same kind and colour) of smallest normalised
//! residual, so the cost is a well-defined function of the pose. It starts from the
//! caller's hypothesis and from a small deterministic set of triangulation seeds (the two
//! intersections of the range circles of the two best percepts, for each pair of their
//! candidate landmarks, heading from the bearings), keeps the lowest cost (earlier
//! starts win ties, so the caller's hypothesis wins against an exactly mirrored
//! solution), and then drops the worst percept while its normalised residual² exceeds
//! the gate. It fails (returns `None`) when fewer than `min_landmarks` distinct landmarks
//! remain, the information matrix is singular (degenerate geometry, e.g. a range-0
//! percept next to a single other landmark), or the solution lies off the carpet.
//!
//! With the sensor model's `range-only` the bearings leave the cost, the association and
//! the gate: the position is the least-squares fit of the ranges alone (two or more
//! landmarks), and the heading, which ranges do not observe, is then taken from the
//! bearings at that position (their quality-weighted circular mean, variance
//! σ_b² / Σ q), the only heading one frame holds.

use super::linalg::{M2, M3, ZERO3, inverse_spd3, inverse2};
use crate::sensor::{SensorModel, could_be};
use field::{Landmark, Percepts, Pose2, angle_diff, wrap_angle};
use glam::DVec2;

/// Below this range (measured or expected), a bearing carries no information and its
/// Jacobian (∝ 1/r) is not used, metres.
pub(crate) const MIN_RANGE_M: f64 = 0.05;

/// Expected range and bearing of a landmark at `l` from `pose`, with their gradients
/// with respect to (x, y, θ). `bearing_ok` is false when the landmark is nearer than
/// [`MIN_RANGE_M`] (bearing undefined, its row zeroed); the range row is zero at range 0.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Meas {
    /// Expected range, m.
    pub r: f64,
    /// Expected bearing, rad.
    pub b: f64,
    /// ∂r/∂(x, y, θ).
    pub hr: [f64; 3],
    /// ∂b/∂(x, y, θ).
    pub hb: [f64; 3],
    /// Whether the bearing is usable.
    pub bearing_ok: bool,
}

impl Meas {
    /// The Jacobian rows and the innovation of a percept `(range_m, bearing_rad)` against
    /// this expectation: range and bearing, or with `range_only` the bearing row and its
    /// innovation zeroed (the scalar range update).
    #[inline]
    pub fn rows(
        &self,
        range_m: f64,
        bearing_rad: f64,
        range_only: bool,
    ) -> ([[f64; 3]; 2], [f64; 2]) {
        let h = [self.hr, if range_only { [0.0; 3] } else { self.hb }];
        let nu = [
            range_m - self.r,
            if range_only {
                0.0
            } else {
                angle_diff(bearing_rad, self.b)
            },
        ];
        (h, nu)
    }
}

/// The measurement model (see [`Meas`]).
#[inline]
pub(crate) fn measure(pose: &Pose2, l: DVec2) -> Meas {
    let dx = l.x - pose.x;
    let dy = l.y - pose.y;
    let r2 = dx * dx + dy * dy;
    let r = r2.sqrt();
    let hr = if r > 1e-9 {
        [-dx / r, -dy / r, 0.0]
    } else {
        [0.0; 3]
    };
    let bearing_ok = r >= MIN_RANGE_M;
    let (b, hb) = if bearing_ok {
        (
            wrap_angle(libm::atan2(dy, dx) - pose.theta),
            [dy / r2, -dx / r2, -1.0],
        )
    } else {
        (0.0, [0.0; 3])
    };
    Meas {
        r,
        b,
        hr,
        hb,
        bearing_ok,
    }
}

/// One loaded percept.
#[derive(Debug, Clone, Copy)]
struct Obs {
    range: f64,
    bearing: f64,
    /// Range weight q/σ_r² and bearing weight q/σ_b² (0 when the bearing is unusable).
    wr: f64,
    wb: f64,
    /// Unweighted 1/σ² for the outlier gate.
    ir: f64,
    ib: f64,
    quality: f64,
    cand_start: usize,
    cand_len: usize,
    active: bool,
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SolverConfig {
    /// Levenberg–Marquardt iterations per start.
    pub iterations: usize,
    /// Fewest distinct landmarks for a fix.
    pub min_landmarks: usize,
    /// Normalised residual² above which a percept is dropped as an outlier.
    pub outlier_gate: f64,
    /// Most triangulation seeds tried besides the caller's start.
    pub max_seeds: usize,
}

/// A pose fix from one frame's percepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Fix {
    /// The pose.
    pub pose: Pose2,
    /// Its covariance: the inverse information matrix (JᵀWJ)⁻¹.
    pub cov: M3,
    /// Weighted cost at the solution.
    pub cost: f64,
    /// Distinct landmarks used.
    pub landmarks: usize,
    /// Scalar measurements used (ranges and bearings).
    pub measurements: usize,
}

/// Cost, normal equations and usage at one pose.
struct Eval {
    cost: f64,
    a: M3,
    g: [f64; 3],
    mask: u64,
    measurements: usize,
}

/// The least-squares pose solver (buffers preallocated, reused every frame).
#[derive(Debug, Clone)]
pub(crate) struct PoseSolver {
    cfg: SolverConfig,
    sensor: SensorModel,
    positions: Vec<DVec2>,
    ids: Vec<u16>,
    half: DVec2,
    obs: Vec<Obs>,
    cand: Vec<u16>,
}

impl PoseSolver {
    /// A solver for this map; `half_extent` is half the carpet (solutions farther out
    /// than half a metre beyond it are refused).
    pub fn new(
        landmarks: &[Landmark],
        half_extent: DVec2,
        sensor: SensorModel,
        cfg: SolverConfig,
    ) -> Self {
        PoseSolver {
            cfg,
            sensor,
            positions: landmarks.iter().map(|l| l.position).collect(),
            ids: landmarks.iter().map(|l| l.id.0).collect(),
            half: half_extent + DVec2::splat(0.5),
            obs: Vec::with_capacity(32),
            cand: Vec::with_capacity(32 * landmarks.len().max(1)),
        }
    }

    /// Loads this frame's landmark percepts (ignoring the ball, zero-quality and
    /// non-finite ones, and ones no landmark could explain).
    pub fn load(&mut self, percepts: &Percepts, landmarks: &[Landmark]) {
        self.obs.clear();
        self.cand.clear();
        for p in percepts.landmarks() {
            let q = p.quality;
            if !(q.is_finite() && q > 0.0 && p.range_m.is_finite() && p.bearing_rad.is_finite())
                || p.range_m < 0.0
            {
                continue;
            }
            let q = q.min(1.0);
            let start = self.cand.len();
            for (i, l) in landmarks.iter().enumerate() {
                if could_be(p, l) {
                    self.cand.push(i as u16);
                }
            }
            let len = self.cand.len() - start;
            if len == 0 {
                continue;
            }
            let sr = self.sensor.range_sigma(p.range_m);
            let sb = self.sensor.bearing_sigma_rad;
            let bearing_ok = p.range_m >= MIN_RANGE_M && !self.sensor.range_only;
            let ib = if bearing_ok { 1.0 / (sb * sb) } else { 0.0 };
            self.obs.push(Obs {
                range: p.range_m,
                bearing: wrap_angle(p.bearing_rad),
                wr: q / (sr * sr),
                wb: q * ib,
                ir: 1.0 / (sr * sr),
                ib,
                quality: q,
                cand_start: start,
                cand_len: len,
                active: true,
            });
        }
    }

    /// Number of loaded percepts.
    pub fn loaded(&self) -> usize {
        self.obs.len()
    }

    /// Best candidate of one observation at `pose`: (landmark index, weighted residual²,
    /// unweighted residual², measurement, residuals).
    #[inline]
    fn best(&self, o: &Obs, pose: &Pose2) -> (usize, f64, f64, Meas, [f64; 2]) {
        let mut best = (usize::MAX, f64::INFINITY, f64::INFINITY, None, [0.0; 2]);
        for &c in &self.cand[o.cand_start..o.cand_start + o.cand_len] {
            let m = measure(pose, self.positions[c as usize]);
            let er = o.range - m.r;
            let eb = if m.bearing_ok {
                angle_diff(o.bearing, m.b)
            } else {
                0.0
            };
            let u = er * er * o.ir + eb * eb * o.ib;
            if u < best.2 {
                let w = er * er * o.wr + eb * eb * o.wb;
                best = (c as usize, w, u, Some(m), [er, eb]);
            }
        }
        let m = best.3.unwrap_or(Meas {
            r: 0.0,
            b: 0.0,
            hr: [0.0; 3],
            hb: [0.0; 3],
            bearing_ok: false,
        });
        (best.0, best.1, best.2, m, best.4)
    }

    fn eval(&self, pose: &Pose2) -> Eval {
        let mut e = Eval {
            cost: 0.0,
            a: ZERO3,
            g: [0.0; 3],
            mask: 0,
            measurements: 0,
        };
        for o in self.obs.iter().filter(|o| o.active) {
            let (c, w, _, m, res) = self.best(o, pose);
            if c == usize::MAX {
                continue;
            }
            e.cost += w;
            e.mask |= 1u64 << (self.ids[c] & 63);
            let wb = if m.bearing_ok { o.wb } else { 0.0 };
            e.measurements += 1 + usize::from(m.bearing_ok && wb > 0.0);
            for i in 0..3 {
                e.g[i] += m.hr[i] * o.wr * res[0] + m.hb[i] * wb * res[1];
                for j in 0..3 {
                    e.a[i][j] += m.hr[i] * o.wr * m.hr[j] + m.hb[i] * wb * m.hb[j];
                }
            }
        }
        e
    }

    fn on_carpet(&self, p: &Pose2) -> bool {
        p.is_finite() && p.x.abs() <= self.half.x && p.y.abs() <= self.half.y
    }

    /// Levenberg–Marquardt from `start`; returns the final pose and its evaluation.
    fn refine(&self, start: Pose2) -> (Pose2, Eval) {
        let mut pose = start;
        let mut e = self.eval(&pose);
        let mut lambda = 1e-3;
        for _ in 0..self.cfg.iterations {
            let mut ad = e.a;
            for (i, row) in ad.iter_mut().enumerate() {
                row[i] += lambda * e.a[i][i] + 1e-9;
            }
            let Some(inv) = inverse_spd3(&ad) else { break };
            let mut d = [0.0; 3];
            for (i, di) in d.iter_mut().enumerate() {
                *di = inv[i][0] * e.g[0] + inv[i][1] * e.g[1] + inv[i][2] * e.g[2];
            }
            if !d.iter().all(|v| v.is_finite()) {
                break;
            }
            let cand = Pose2::new(pose.x + d[0], pose.y + d[1], pose.theta + d[2]);
            let ec = self.eval(&cand);
            if ec.cost < e.cost {
                pose = cand;
                e = ec;
                lambda = (lambda * 0.1).max(1e-9);
                if d[0].abs() + d[1].abs() < 1e-7 && d[2].abs() < 1e-7 {
                    break;
                }
            } else {
                lambda *= 10.0;
                if lambda > 1e8 {
                    break;
                }
            }
        }
        (pose, e)
    }

    /// Index of the active observation of highest quality, excluding `not`.
    fn best_obs(&self, not: Option<usize>) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (i, o) in self.obs.iter().enumerate() {
            if !o.active || Some(i) == not || o.range < MIN_RANGE_M {
                continue;
            }
            if let Some(n) = not {
                // a second observation that could only be the same landmark is no help
                let a = &self.cand[self.obs[n].cand_start..][..self.obs[n].cand_len];
                let b = &self.cand[o.cand_start..][..o.cand_len];
                if a.len() == 1 && a == b {
                    continue;
                }
            }
            if best.is_none_or(|b| o.quality > self.obs[b].quality) {
                best = Some(i);
            }
        }
        best
    }

    /// Solves for the pose from the loaded percepts (see the module docs).
    pub fn solve(&mut self, start: &Pose2) -> Option<Fix> {
        for o in &mut self.obs {
            o.active = true;
        }
        if self.obs.len() < self.cfg.min_landmarks {
            return None;
        }
        let mut best: Option<(Pose2, f64)> = None;
        let consider = |this: &Self, s: Pose2, best: &mut Option<(Pose2, f64)>| {
            let (p, e) = this.refine(s);
            if !this.on_carpet(&p) || !e.cost.is_finite() {
                return;
            }
            let better = match best {
                None => true,
                Some((_, c)) => e.cost < *c - 1e-9 * (1.0 + *c),
            };
            if better {
                *best = Some((p, e.cost));
            }
        };
        if start.is_finite() {
            consider(self, *start, &mut best);
        }
        if let Some(i) = self.best_obs(None)
            && let Some(j) = self.best_obs(Some(i))
        {
            let (oi, oj) = (self.obs[i], self.obs[j]);
            let mut seeds = 0;
            'pairs: for ci in oi.cand_start..oi.cand_start + oi.cand_len {
                for cj in oj.cand_start..oj.cand_start + oj.cand_len {
                    let (li, lj) = (
                        self.positions[self.cand[ci] as usize],
                        self.positions[self.cand[cj] as usize],
                    );
                    for s in triangulate(li, oi.range, oi.bearing, lj, oj.range, oj.bearing)
                        .into_iter()
                        .flatten()
                    {
                        if seeds >= self.cfg.max_seeds {
                            break 'pairs;
                        }
                        seeds += 1;
                        if self.on_carpet(&s) {
                            consider(self, s, &mut best);
                        }
                    }
                }
            }
        }
        let (mut pose, _) = best?;
        // outlier rejection: drop the worst percept while it exceeds the gate
        loop {
            let mut worst: Option<(usize, f64)> = None;
            for (i, o) in self.obs.iter().enumerate().filter(|(_, o)| o.active) {
                let (_, _, u, _, _) = self.best(o, &pose);
                if u > self.cfg.outlier_gate && worst.is_none_or(|(_, w)| u > w) {
                    worst = Some((i, u));
                }
            }
            let Some((i, _)) = worst else { break };
            self.obs[i].active = false;
            let e = self.eval(&pose);
            if (e.mask.count_ones() as usize) < self.cfg.min_landmarks {
                return None;
            }
            pose = self.refine(pose).0;
        }
        let e = self.eval(&pose);
        let landmarks = e.mask.count_ones() as usize;
        if self.sensor.range_only {
            if landmarks < self.cfg.min_landmarks || !self.on_carpet(&pose) {
                return None;
            }
            return self.range_only_fix(pose, &e, landmarks);
        }
        if landmarks < self.cfg.min_landmarks || e.measurements < 3 || !self.on_carpet(&pose) {
            return None;
        }
        // degenerate geometry: the information matrix must be well conditioned
        let tr = e.a[0][0] + e.a[1][1] + e.a[2][2];
        let cov = inverse_spd3(&e.a)?;
        let det = super::linalg::cholesky3(&e.a).map(|l| l[0][0] * l[1][1] * l[2][2])?;
        let d2 = det * det;
        if !d2.is_finite() || d2 <= 1e-12 * tr * tr * tr {
            return None;
        }
        Some(Fix {
            pose,
            cov,
            cost: e.cost,
            landmarks,
            measurements: e.measurements,
        })
    }
}

impl PoseSolver {
    /// The range-only fix at the least-squares position `pose` (module docs): the
    /// position block of the ranges' information, the heading from the bearings.
    fn range_only_fix(&self, pose: Pose2, e: &Eval, landmarks: usize) -> Option<Fix> {
        let a: M2 = [[e.a[0][0], e.a[0][1]], [e.a[1][0], e.a[1][1]]];
        let tr = a[0][0] + a[1][1];
        let (inv, det) = inverse2(&a)?;
        if !det.is_finite() || det <= 1e-6 * tr * tr {
            return None;
        }
        let (mut sx, mut sy, mut wq) = (0.0, 0.0, 0.0);
        for o in self.obs.iter().filter(|o| o.active) {
            let (c, _, _, m, _) = self.best(o, &pose);
            if c == usize::MAX || m.r < MIN_RANGE_M {
                continue;
            }
            // the heading at which this landmark appears at the measured bearing
            let th = m.b + pose.theta - o.bearing;
            sx += o.quality * libm::cos(th);
            sy += o.quality * libm::sin(th);
            wq += o.quality;
        }
        if wq <= 0.0 {
            return None;
        }
        let sb = self.sensor.bearing_sigma_rad;
        let mut cov = ZERO3;
        for i in 0..2 {
            for j in 0..2 {
                cov[i][j] = inv[i][j];
            }
        }
        cov[2][2] = sb * sb / wq;
        Some(Fix {
            pose: Pose2::new(pose.x, pose.y, libm::atan2(sy, sx)),
            cov,
            cost: e.cost,
            landmarks,
            measurements: e.measurements,
        })
    }
}

/// The (up to two) poses at ranges `ri`, `rj` from `li`, `lj` with the heading that best
/// matches both bearings. Circles that do not meet give the point on the line between
/// the centres (one pose); coincident centres give none.
fn triangulate(li: DVec2, ri: f64, bi: f64, lj: DVec2, rj: f64, bj: f64) -> [Option<Pose2>; 2] {
    let d = lj - li;
    let dist = d.length();
    if dist.is_nan() || dist <= 1e-6 {
        return [None, None];
    }
    let u = d / dist;
    let a = (ri * ri - rj * rj + dist * dist) / (2.0 * dist);
    let h2 = ri * ri - a * a;
    let h = if h2 > 0.0 { h2.sqrt() } else { 0.0 };
    let perp = DVec2::new(-u.y, u.x);
    let base = li + u * a;
    let pose_at = |p: DVec2| {
        let ti = libm::atan2(li.y - p.y, li.x - p.x) - bi;
        let tj = libm::atan2(lj.y - p.y, lj.x - p.x) - bj;
        Pose2::new(p.x, p.y, ti + 0.5 * angle_diff(tj, ti))
    };
    let first = Some(pose_at(base + perp * h));
    let second = (h > 0.0).then(|| pose_at(base - perp * h));
    [first, second]
}
