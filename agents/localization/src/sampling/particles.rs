//! The particle set shared by the MCL variants: sampled motion model, weighting by the
//! shared sensor model, systematic resampling, initialisations, and the estimate (mean of
//! the heaviest cluster).

use super::Scan;
use crate::sensor::SensorModel;
use crate::{Estimate, RobotSetup};
use field::params::{Flag, Int, Real};
use field::{Landmark, ParamError, Percepts, Pose2, wrap_angle};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::cell::RefCell;
use std::f64::consts::{PI, TAU};

/// One particle with its heading's cosine and sine cached (computed once per motion step,
/// used by the next motion step and by every percept of the weighting).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Particle {
    pub x: f64,
    pub y: f64,
    pub th: f64,
    pub c: f64,
    pub s: f64,
}

impl Particle {
    pub fn new(x: f64, y: f64, th: f64) -> Particle {
        let th = wrap_angle(th);
        let (s, c) = libm::sincos(th);
        Particle { x, y, th, c, s }
    }
}

/// The family's defaults of the shared motion-noise keys ([`field::MotionNoise`]):
/// 10 % of the step on each axis and of each turn, 0.2 rad per metre walked, and 1 cm
/// and 1° added every frame (wider than the Gaussian family's: sampled filters need the
/// spread to keep their particles or cells diverse).
pub(crate) const MOTION_DEFAULTS: field::MotionNoise = field::MotionNoise {
    x_per_m: 0.1,
    y_per_m: 0.1,
    theta_per_rad: 0.1,
    theta_rad_per_m: 0.2,
    x_floor_m: 0.01,
    y_floor_m: 0.01,
    theta_floor_rad: 1.0f64.to_radians(),
};

/// Sampled odometry motion model: the step (in the previous robot frame) is perturbed by
/// zero-mean Gaussian noise of the world's motion-noise model
/// ([`field::MotionNoise::sigmas`]) with this family's defaults [`MOTION_DEFAULTS`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Motion(field::MotionNoise);

impl Motion {
    /// Reads the shared motion-noise keys.
    pub fn from_params(ctx: &RobotSetup<'_>) -> Result<Motion, ParamError> {
        field::MotionNoise::from_params(ctx.params, &MOTION_DEFAULTS).map(Motion)
    }

    /// (σ_x, σ_y, σ_θ) for one step.
    pub fn sigmas(&self, odo: &Pose2) -> [f64; 3] {
        self.0.sigmas(odo)
    }
}

/// Summary of one weighting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Weighing {
    /// Largest fit of a particle.
    pub best_fit: f64,
    /// Mean fit over the particles (each particle counted once).
    pub mean_fit: f64,
    /// Σ ŵᵢ·fitᵢ with the weights before this frame: the expected fit.
    pub expected_fit: f64,
    /// Σ ŵᵢ·p(z|xᵢ) with the weights before this frame: the expected likelihood.
    pub expected_lik: f64,
}

/// The common MCL parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CloudParams {
    pub n: usize,
    pub known_start: bool,
    pub start_sigma_m: f64,
    pub start_sigma_rad: f64,
}

impl CloudParams {
    /// Reads `particles` (default `n`), `known_start` (false), `start_sigma_xy_m` (0.1),
    /// `start_sigma_theta_deg` (5).
    pub fn from_params(ctx: &RobotSetup<'_>, n: i64, max: i64) -> Result<CloudParams, ParamError> {
        let p = ctx.params;
        Ok(CloudParams {
            n: p.int(Int::new("particles", n, 1..=max, "", "number of particles"))? as usize,
            known_start: p.flag(KNOWN_START)?,
            start_sigma_m: p.real(START_SIGMA_M)?,
            start_sigma_rad: p.real(START_SIGMA_DEG)?.to_radians(),
        })
    }
}

/// `known_start`, shared by the particle filters.
pub(crate) const KNOWN_START: Flag = Flag::new(
    "known_start",
    false,
    "start around the announced start pose instead of uniformly over the carpet (global)",
);

/// Position σ of the start spread.
pub(crate) const START_SIGMA_M: Real = Real::new(
    "start_sigma_xy_m",
    0.1,
    0.0..=10.0,
    "m",
    "σ of x and y of the start spread around the announced start pose (with known_start)",
);

/// Heading σ of the start spread.
pub(crate) const START_SIGMA_DEG: Real = Real::new(
    "start_sigma_theta_deg",
    5.0,
    0.0..=180.0,
    "deg",
    "σ of θ of the start spread (with known_start)",
);

/// Scratch for the estimate (`estimate(&self)` needs buffers).
#[derive(Debug, Clone)]
struct EstScratch {
    bins: Vec<f64>,
    /// Bin (x, y) of each particle.
    cell: Vec<[u16; 2]>,
}

/// The particles' positions and heading cosines and sines as columns (filled at each
/// weighting, so the sensor model's batch evaluation runs over contiguous arrays), and
/// its scratch.
#[derive(Debug, Clone, Default)]
struct Columns {
    x: Vec<f64>,
    y: Vec<f64>,
    c: Vec<f64>,
    s: Vec<f64>,
    sq: Vec<f64>,
    m: Vec<f64>,
}

/// A weighted particle set with its buffers, random stream and motion model.
#[derive(Debug, Clone)]
pub(crate) struct Cloud {
    pub p: Vec<Particle>,
    /// Normalised weights, same length as `p`.
    pub w: Vec<f64>,
    back: Vec<Particle>,
    pub lik: Vec<f64>,
    pub fit: Vec<f64>,
    pub cum: Vec<f64>,
    pub rng: ChaCha8Rng,
    pub motion: Motion,
    pub scan: Scan,
    pub landmarks: Vec<Landmark>,
    /// Carpet half extent, m.
    pub hx: f64,
    pub hy: f64,
    start: Pose2,
    params: CloudParams,
    est: RefCell<EstScratch>,
    cols: Columns,
    nbx: usize,
    nby: usize,
}

/// Turns below this (rad) rotate a particle's cached heading cosine and sine by
/// [`small_sincos`]: its Taylor series to x⁹ is within 1e-14 there.
const SMALL_TURN: f64 = 0.25;

/// `(sin x, cos x)` for `|x| < SMALL_TURN` by their Taylor series (to x⁹ and x¹⁰).
#[inline]
fn small_sincos(x: f64) -> (f64, f64) {
    let z = x * x;
    let s = x * (1.0 - z / 6.0 * (1.0 - z / 20.0 * (1.0 - z / 42.0 * (1.0 - z / 72.0))));
    let c =
        1.0 - z / 2.0 * (1.0 - z / 12.0 * (1.0 - z / 30.0 * (1.0 - z / 56.0 * (1.0 - z / 90.0))));
    (s, c)
}

/// Cluster bin size of the estimate, m.
const EST_BIN_M: f64 = 0.5;

impl Cloud {
    /// A cloud of `params.n` particles (room for `capacity`), initialised uniformly over the
    /// carpet or around the start pose (`known_start`).
    pub fn new(
        ctx: &RobotSetup<'_>,
        name: &str,
        params: CloudParams,
        capacity: usize,
    ) -> Result<Cloud, ParamError> {
        let motion = Motion::from_params(ctx)?;
        let model = SensorModel::from_params(ctx.params)?;
        let half = ctx.field.carpet_half_extent();
        let cap = capacity.max(params.n);
        let nbx = ((2.0 * half.x / EST_BIN_M).ceil() as usize).max(1);
        let nby = ((2.0 * half.y / EST_BIN_M).ceil() as usize).max(1);
        let mut cloud = Cloud {
            p: Vec::with_capacity(cap),
            w: Vec::with_capacity(cap),
            back: Vec::with_capacity(cap),
            lik: vec![0.0; cap],
            fit: vec![0.0; cap],
            cum: vec![0.0; cap],
            rng: ChaCha8Rng::from_seed(ctx.seed.stream(name)),
            motion,
            scan: Scan::new(model),
            landmarks: ctx.landmarks.to_vec(),
            hx: half.x,
            hy: half.y,
            start: ctx.start_or_centre(),
            params,
            est: RefCell::new(EstScratch {
                bins: vec![0.0; nbx * nby],
                cell: Vec::with_capacity(cap),
            }),
            cols: Columns {
                x: Vec::with_capacity(cap),
                y: Vec::with_capacity(cap),
                c: Vec::with_capacity(cap),
                s: Vec::with_capacity(cap),
                sq: Vec::with_capacity(cap),
                m: Vec::with_capacity(cap),
            },
            nbx,
            nby,
        };
        cloud.init_start();
        Ok(cloud)
    }

    /// The initial spread: uniform, or Gaussian around the start with `known_start`.
    pub fn init_start(&mut self) {
        if self.params.known_start {
            let s = self.start;
            let (sm, sr) = (self.params.start_sigma_m, self.params.start_sigma_rad);
            self.p.clear();
            for _ in 0..self.params.n {
                let x = s.x + sm * self.normal();
                let y = s.y + sm * self.normal();
                let th = s.theta + sr * self.normal();
                self.p.push(Particle::new(x, y, th));
            }
            self.uniform_weights();
        } else {
            self.init_uniform(self.params.n);
        }
    }

    /// A standard normal draw.
    #[inline]
    pub fn normal(&mut self) -> f64 {
        self.rng.sample(StandardNormal)
    }

    /// A pose drawn uniformly over the carpet with a uniform heading.
    pub fn random_pose(&mut self) -> Particle {
        let x = (self.rng.random::<f64>() * 2.0 - 1.0) * self.hx;
        let y = (self.rng.random::<f64>() * 2.0 - 1.0) * self.hy;
        let th = self.rng.random::<f64>() * TAU - PI;
        Particle::new(x, y, th)
    }

    /// `n` particles uniform over the carpet, equal weights.
    pub fn init_uniform(&mut self, n: usize) {
        self.p.clear();
        for _ in 0..n {
            let q = self.random_pose();
            self.p.push(q);
        }
        self.uniform_weights();
    }

    /// The particles uniform inside the disc of radius `r` around `(cx, cy)` (clamped to
    /// the carpet), uniform heading, equal weights; the count is unchanged.
    pub fn init_disc(&mut self, cx: f64, cy: f64, r: f64) {
        for i in 0..self.p.len() {
            let rho = r * self.rng.random::<f64>().sqrt();
            let a = self.rng.random::<f64>() * TAU;
            let x = (cx + rho * libm::cos(a)).clamp(-self.hx, self.hx);
            let y = (cy + rho * libm::sin(a)).clamp(-self.hy, self.hy);
            let th = self.rng.random::<f64>() * TAU - PI;
            self.p[i] = Particle::new(x, y, th);
        }
        self.uniform_weights();
    }

    /// Sets every weight to `1/N`.
    pub fn uniform_weights(&mut self) {
        let n = self.p.len();
        self.w.clear();
        self.w.resize(n, 1.0 / n.max(1) as f64);
    }

    /// Moves every particle by the odometry step with sampled noise.
    pub fn predict(&mut self, odo: &Pose2) {
        if !odo.is_finite() {
            return;
        }
        let [sx, sy, sth] = self.motion.sigmas(odo);
        for i in 0..self.p.len() {
            let nx = odo.x + sx * self.rng.sample::<f64, _>(StandardNormal);
            let ny = odo.y + sy * self.rng.sample::<f64, _>(StandardNormal);
            let nth = odo.theta + sth * self.rng.sample::<f64, _>(StandardNormal);
            let q = &mut self.p[i];
            q.x += q.c * nx - q.s * ny;
            q.y += q.s * nx + q.c * ny;
            let mut th = q.th + nth;
            if th > PI {
                th -= TAU;
            } else if th <= -PI {
                th += TAU;
            }
            if !(th > -PI && th <= PI) {
                th = wrap_angle(th);
            }
            q.th = th;
            if nth.abs() < SMALL_TURN {
                // rotate the cached (cos, sin) by the small turn instead of a sincos of
                // the new heading (same angle modulo 2π, within 1e-14)
                let (sn, cn) = small_sincos(nth);
                let (c, s) = (q.c, q.s);
                q.c = c * cn - s * sn;
                q.s = s * cn + c * sn;
            } else {
                let (s, c) = libm::sincos(th);
                q.s = s;
                q.c = c;
            }
        }
    }

    /// Weights the particles by the frame's percepts: `wᵢ ← wᵢ·p(z|xᵢ)`, normalised (all
    /// zero or non-finite → uniform). `None` (and nothing changed) without usable percepts.
    pub fn weigh(&mut self, percepts: &Percepts) -> Option<Weighing> {
        self.scan.load(percepts, &self.landmarks);
        if self.scan.is_empty() {
            return None;
        }
        let n = self.p.len();
        let cols = &mut self.cols;
        for c in [&mut cols.x, &mut cols.y, &mut cols.c, &mut cols.s] {
            c.clear();
        }
        for q in &self.p {
            cols.x.push(q.x);
            cols.y.push(q.y);
            cols.c.push(q.c);
            cols.s.push(q.s);
        }
        if self.lik.len() < n {
            self.lik.resize(n, 0.0);
            self.fit.resize(n, 0.0);
        }
        cols.sq.resize(n, 0.0);
        cols.m.resize(n, 0.0);
        self.scan.eval_batch(
            &cols.x,
            &cols.y,
            &cols.c,
            &cols.s,
            &mut self.lik,
            &mut self.fit,
            &mut cols.sq,
            &mut cols.m,
        );
        let (mut best_fit, mut sum_fit, mut exp_fit, mut total) = (0.0f64, 0.0, 0.0, 0.0);
        for i in 0..n {
            let (l, f) = (self.lik[i], self.fit[i]);
            best_fit = best_fit.max(f);
            sum_fit += f;
            exp_fit += self.w[i] * f;
            let w = self.w[i] * l;
            self.w[i] = w;
            total += w;
        }
        if total > 0.0 && total.is_finite() {
            let inv = 1.0 / total;
            for w in &mut self.w {
                *w *= inv;
            }
        } else {
            self.uniform_weights();
        }
        Some(Weighing {
            best_fit,
            mean_fit: sum_fit / n.max(1) as f64,
            expected_fit: exp_fit,
            expected_lik: if total.is_finite() { total } else { 0.0 },
        })
    }

    /// Effective sample size `1 / Σ wᵢ²`.
    pub fn ess(&self) -> f64 {
        let s: f64 = self.w.iter().map(|w| w * w).sum();
        if s > 0.0 { 1.0 / s } else { 0.0 }
    }

    /// Low-variance (systematic) resampling into the back buffer, swapped in; equal weights.
    pub fn resample(&mut self) {
        let n = self.p.len();
        if n == 0 {
            return;
        }
        let step = 1.0 / n as f64;
        let mut u = self.rng.random::<f64>() * step;
        let mut acc = self.w[0];
        let mut j = 0;
        self.back.clear();
        for _ in 0..n {
            while u > acc && j + 1 < n {
                j += 1;
                acc += self.w[j];
            }
            self.back.push(self.p[j]);
            u += step;
        }
        std::mem::swap(&mut self.p, &mut self.back);
        self.uniform_weights();
    }

    /// The back buffer (empty, with its capacity) for a resampler that fills it itself.
    pub fn take_back(&mut self) -> Vec<Particle> {
        let mut b = std::mem::take(&mut self.back);
        b.clear();
        b
    }

    /// Installs a resampled set produced in the buffer from [`Cloud::take_back`]; the old
    /// set becomes the back buffer; equal weights.
    pub fn swap_in(&mut self, set: Vec<Particle>) {
        self.back = std::mem::replace(&mut self.p, set);
        self.uniform_weights();
    }

    /// Resamples when the effective sample size falls below `share·N`; true when it did.
    pub fn resample_if(&mut self, share: f64) -> bool {
        if self.ess() < share * self.p.len() as f64 {
            self.resample();
            true
        } else {
            false
        }
    }

    /// Weighted mean position of the whole set (normalised weights).
    pub fn mean_xy(&self) -> (f64, f64) {
        let (mut x, mut y) = (0.0, 0.0);
        for (q, w) in self.p.iter().zip(&self.w) {
            x += w * q.x;
            y += w * q.y;
        }
        (x, y)
    }

    fn bin_of(&self, x: f64, y: f64) -> (usize, usize) {
        // truncation then clamping equals floor then clamping (values below 0 clamp to
        // 0 either way, NaN casts to 0 as it did), without a `floor` call
        let bx =
            (((x + self.hx) * (1.0 / EST_BIN_M)) as i64).clamp(0, self.nbx as i64 - 1) as usize;
        let by =
            (((y + self.hy) * (1.0 / EST_BIN_M)) as i64).clamp(0, self.nby as i64 - 1) as usize;
        (bx, by)
    }

    /// The estimate: the weighted mean (circular mean for θ) of the particles in the
    /// heaviest 1.5 m × 1.5 m cluster (the 0.5 m bin holding the most weight and its eight
    /// neighbours), so a multimodal set reports its strongest mode rather than the point
    /// between modes. Covariance: the weighted covariance of that cluster; confidence: the
    /// share of the weight it holds.
    pub fn estimate(&self) -> Estimate {
        let mut guard = self.est.borrow_mut();
        let sc = &mut *guard;
        sc.bins.fill(0.0);
        sc.cell.clear();
        for (q, w) in self.p.iter().zip(&self.w) {
            let (bx, by) = self.bin_of(q.x, q.y);
            sc.bins[by * self.nbx + bx] += w;
            sc.cell.push([bx as u16, by as u16]);
        }
        let mut best = 0;
        for (i, &m) in sc.bins.iter().enumerate() {
            if m > sc.bins[best] {
                best = i;
            }
        }
        let (cbx, cby) = ((best % self.nbx) as i32, (best / self.nbx) as i32);
        let inside = |c: [u16; 2]| (c[0] as i32 - cbx).abs() <= 1 && (c[1] as i32 - cby).abs() <= 1;
        let (mut m, mut x, mut y, mut cs, mut sn) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for ((q, &w), &c) in self.p.iter().zip(&self.w).zip(&sc.cell) {
            if inside(c) {
                m += w;
                x += w * q.x;
                y += w * q.y;
                cs += w * q.c;
                sn += w * q.s;
            }
        }
        if m.is_nan() || m <= 0.0 {
            return Estimate {
                pose: Pose2::IDENTITY,
                covariance: [[1e3, 0.0, 0.0], [0.0, 1e3, 0.0], [0.0, 0.0, 1e3]],
                confidence: 0.0,
            };
        }
        let (x, y) = (x / m, y / m);
        let th = libm::atan2(sn, cs);
        let mut cov = [[0.0; 3]; 3];
        for ((q, &w), &c) in self.p.iter().zip(&self.w).zip(&sc.cell) {
            if inside(c) {
                let d = [q.x - x, q.y - y, angle_diff_small(q.th, th)];
                for (a, row) in cov.iter_mut().enumerate() {
                    for (b, v) in row.iter_mut().enumerate() {
                        *v += w * d[a] * d[b];
                    }
                }
            }
        }
        for row in &mut cov {
            for v in row {
                *v /= m;
            }
        }
        Estimate {
            pose: Pose2::new(x, y, th),
            covariance: cov,
            confidence: m.clamp(0.0, 1.0),
        }
    }
}

/// `angle_diff` for two angles already in `(−π, π]` (one conditional wrap, no `fmod`).
#[inline]
fn angle_diff_small(a: f64, b: f64) -> f64 {
    let d = a - b;
    if d > PI {
        d - TAU
    } else if d <= -PI {
        d + TAU
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    //! Particle weights must stay finite and normalised whatever the percepts say: none,
    //! contradictory ones, absurd ranges, zero quality.
    use super::*;
    use field::{FieldMap, Material, ObjectKind, Params, Percept};
    use proptest::prelude::*;

    fn percept(id: Option<u16>, kind: ObjectKind, m: Material, r: f64, b: f64, q: f64) -> Percept {
        Percept {
            kind,
            material: m,
            landmark: id.map(field::LandmarkId),
            range_m: r,
            bearing_rad: b,
            orientation_rad: None,
            quality: q,
            population: vec![],
        }
    }

    proptest! {
        #[test]
        fn weights_stay_finite_and_normalised_under_any_percepts(
            items in proptest::collection::vec(
                (proptest::option::of(0u16..10), 0u8..3, -1.0f64..20.0, -10.0f64..10.0, 0.0f64..1.0),
                0..6),
            steps in proptest::collection::vec((-0.5f64..0.5, -0.5f64..0.5, -1.0f64..1.0), 1..4),
        ) {
            let f = FieldMap::four_legged_2007();
            let lm = f.landmarks();
            let params = Params::new();
            let ctx = robot::RobotSetup { field: &f, landmarks: &lm, camera: robot::example_camera(), frame_rate_hz: 30.0, start: Some(Pose2::IDENTITY), seed: robot::RobotSeed::from_root(3), params: &params };
            let cp = CloudParams { n: 200, known_start: false, start_sigma_m: 0.1, start_sigma_rad: 0.1 };
            let mut c = Cloud::new(&ctx, "test", cp, 200).unwrap();
            let mats = [Material::Yellow, Material::SkyBlue, Material::White];
            let kinds = [ObjectKind::Goal, ObjectKind::Post, ObjectKind::Beacon];
            let mut ps = Percepts::default();
            for (id, k, r, b, q) in items {
                ps.items.push(percept(id, kinds[k as usize], mats[k as usize], r, b, q));
            }
            for (dx, dy, dt) in steps {
                c.predict(&Pose2::new(dx, dy, dt));
                c.weigh(&ps);
                let s: f64 = c.w.iter().sum();
                prop_assert!(c.w.iter().all(|w| w.is_finite() && *w >= 0.0));
                prop_assert!((s - 1.0).abs() < 1e-9, "sum {}", s);
                c.resample_if(0.5);
                let s: f64 = c.w.iter().sum();
                prop_assert!((s - 1.0).abs() < 1e-9);
                prop_assert!(c.estimate().pose.is_finite());
            }
        }
    }
}
