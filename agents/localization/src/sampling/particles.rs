//! The particle set shared by the MCL variants: sampled motion model, weighting by the
//! shared sensor model, systematic resampling, initialisations, and the estimate (mean of
//! the heaviest cluster).
//!
//! The particles are stored as columns ([`Particles`]: x, y, θ and θ's cosine and sine,
//! one `Vec<f64>` each), so every per-particle pass (motion, weighting, sums, the
//! estimate) is a loop over contiguous arrays that the compiler vectorises; the passes run
//! through [`crate::fastmath::vectorized`] (AVX-512 or AVX2 where the CPU has it, the same bits
//! everywhere) and sum in the fixed order of [`crate::fastmath::sum`]. The motion noise
//! for a whole step is drawn as one column of normals ([`Stream::fill_normal`]: the
//! Ziggurat method on the filter's ChaCha8 stream). Every buffer is allocated when the
//! cloud is built: a step allocates nothing (as long as the particle count stays within
//! the capacity).

use super::Scan;
use super::stream::Stream;
use crate::fastmath::{dot, not_below, reduce_many, sum, vectorized};
use crate::sensor::SensorModel;
use crate::{Belief, Estimate, RobotSetup};
use field::params::{Flag, Int, Real};
use field::{Landmark, ParamError, Percepts, Pose2, wrap_angle};
use std::cell::RefCell;
use std::f64::consts::{PI, TAU};

/// One particle with its heading's cosine and sine cached (computed once per motion step,
/// used by the next motion step and by every percept of the weighting): one row of
/// [`Particles`].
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

/// The particle set as columns (module docs), all of the same length.
#[derive(Debug, Clone, Default)]
pub(crate) struct Particles {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub th: Vec<f64>,
    pub c: Vec<f64>,
    pub s: Vec<f64>,
}

impl Particles {
    fn with_capacity(n: usize) -> Particles {
        Particles {
            x: Vec::with_capacity(n),
            y: Vec::with_capacity(n),
            th: Vec::with_capacity(n),
            c: Vec::with_capacity(n),
            s: Vec::with_capacity(n),
        }
    }

    /// Number of particles.
    #[inline]
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Removes every particle (capacity kept).
    pub fn clear(&mut self) {
        for col in [
            &mut self.x,
            &mut self.y,
            &mut self.th,
            &mut self.c,
            &mut self.s,
        ] {
            col.clear();
        }
    }

    /// Appends a particle.
    #[inline]
    pub fn push(&mut self, q: Particle) {
        self.x.push(q.x);
        self.y.push(q.y);
        self.th.push(q.th);
        self.c.push(q.c);
        self.s.push(q.s);
    }

    /// Replaces particle `i`.
    #[inline]
    pub fn set(&mut self, i: usize, q: Particle) {
        self.x[i] = q.x;
        self.y[i] = q.y;
        self.th[i] = q.th;
        self.c[i] = q.c;
        self.s[i] = q.s;
    }

    /// `self` becomes `src` picked at `idx` (`self[k] = src[idx[k]]`).
    fn gather(&mut self, src: &Particles, idx: &[u32]) {
        self.gather_picks(src, idx, &[]);
    }

    /// `self` becomes the picks `idx` of `src`, where a pick `j ≥ src.len()` is
    /// `extra[j − src.len()]` (a resampler's injected poses). One pass over the picks
    /// writes all five columns (resized to the picks' count in place: the old values are
    /// overwritten, not cleared first).
    pub fn gather_picks(&mut self, src: &Particles, idx: &[u32], extra: &[Particle]) {
        let (n, m) = (src.len(), idx.len());
        for col in [
            &mut self.x,
            &mut self.y,
            &mut self.th,
            &mut self.c,
            &mut self.s,
        ] {
            if col.len() > m {
                col.truncate(m);
            } else {
                col.resize(m, 0.0);
            }
        }
        let (sx, sy, st, sc, ss) = (
            &src.x[..n],
            &src.y[..n],
            &src.th[..n],
            &src.c[..n],
            &src.s[..n],
        );
        let (dx, dy, dt) = (&mut self.x[..m], &mut self.y[..m], &mut self.th[..m]);
        let (dc, ds) = (&mut self.c[..m], &mut self.s[..m]);
        for k in 0..m {
            let j = idx[k] as usize;
            let q = if j < n {
                Particle {
                    x: sx[j],
                    y: sy[j],
                    th: st[j],
                    c: sc[j],
                    s: ss[j],
                }
            } else {
                extra[j - n]
            };
            dx[k] = q.x;
            dy[k] = q.y;
            dt[k] = q.th;
            dc[k] = q.c;
            ds[k] = q.s;
        }
    }
}

/// Scratch for the estimate (`estimate(&self)` needs buffers).
#[derive(Debug, Clone, Default)]
struct EstScratch {
    /// The [`BIN_SUMS`] copies of the bins' weights, all zero between estimates
    /// ([`heaviest_bin`]).
    bins: Vec<f64>,
    /// Bin column and row of each particle (exact small integers), and its bin index.
    fx: Vec<f64>,
    fy: Vec<f64>,
    idx: Vec<u32>,
    /// Each particle's weight if it is in the cluster, else 0.
    mw: Vec<f64>,
    /// Each particle's offset from the cluster mean.
    dx: Vec<f64>,
    dy: Vec<f64>,
    dt: Vec<f64>,
}

impl EstScratch {
    /// Room for `n` particles (grows only past the capacity the cloud was built with).
    fn ensure(&mut self, n: usize) {
        if self.idx.len() < n {
            for col in [
                &mut self.fx,
                &mut self.fy,
                &mut self.mw,
                &mut self.dx,
                &mut self.dy,
                &mut self.dt,
            ] {
                col.resize(n, 0.0);
            }
            self.idx.resize(n, 0);
        }
    }
}

/// A weighted particle set with its buffers, random stream and motion model.
#[derive(Debug, Clone)]
pub(crate) struct Cloud {
    pub p: Particles,
    /// Normalised weights, same length as `p`.
    pub w: Vec<f64>,
    back: Particles,
    /// Resampling picks.
    idx: Vec<u32>,
    pub lik: Vec<f64>,
    pub fit: Vec<f64>,
    /// The step's motion noise, three columns of normals (x, y, θ).
    noise: Vec<f64>,
    /// Scratch of the weighting (`tmp` twice and `fs` six times the particle count).
    best: Vec<f64>,
    tmp: Vec<f64>,
    fs: Vec<f32>,
    pub rng: Stream,
    pub motion: Motion,
    pub scan: Scan,
    pub landmarks: Vec<Landmark>,
    /// Carpet half extent, m.
    pub hx: f64,
    pub hy: f64,
    start: Pose2,
    params: CloudParams,
    est: RefCell<EstScratch>,
    nbx: usize,
    nby: usize,
    /// Watches the game state for the end of a penalty the robot is told of.
    watch: robot::PenaltyWatch,
    /// Where the rules put a robot back from a penalty (`field::penalty_return_spots`).
    spots: [Pose2; 2],
}

/// Turns below this (rad) rotate a particle's cached heading cosine and sine by
/// [`small_sincos`]: its Taylor series to x⁹ is within 1e-14 there.
const SMALL_TURN: f64 = 0.25;

/// `(sin x, cos x)` for `|x| < SMALL_TURN` by their Taylor series (to x⁹ and x¹⁰, Horner
/// form with the coefficients 1/n!).
#[inline(always)]
fn small_sincos(x: f64) -> (f64, f64) {
    let z = x * x;
    let s = x
        * (1.0 - z * (1.0 / 6.0 - z * (1.0 / 120.0 - z * (1.0 / 5040.0 - z * (1.0 / 362_880.0)))));
    let c = 1.0
        - z * (0.5
            - z * (1.0 / 24.0
                - z * (1.0 / 720.0 - z * (1.0 / 40_320.0 - z * (1.0 / 3_628_800.0)))));
    (s, c)
}

/// A localizer's estimate, kept from the first [`crate::Localizer::estimate`] after a
/// change until the next change: the harness asks twice per frame in closed loop (once
/// to log it, once to walk on it), and `mcl-restarts` computes it inside its update
/// already. The owner clears it at the start of every `&mut self` method (`observe`,
/// `predict`, `update`), so a kept estimate is always the one of the current particles.
#[derive(Debug, Clone, Default)]
pub(crate) struct EstimateMemo(std::cell::Cell<Option<Estimate>>);

impl EstimateMemo {
    /// Forgets the kept estimate (the particles are about to change).
    #[inline]
    pub fn clear(&self) {
        self.0.set(None);
    }

    /// Keeps `e`, the estimate of the current particles.
    #[inline]
    pub fn keep(&self, e: Estimate) {
        self.0.set(Some(e));
    }

    /// The kept estimate, or `f()` (then kept).
    #[inline]
    pub fn get_or(&self, f: impl FnOnce() -> Estimate) -> Estimate {
        if let Some(e) = self.0.get() {
            return e;
        }
        let e = f();
        self.0.set(Some(e));
        e
    }
}

/// Cluster bin size of the estimate, m.
const EST_BIN_M: f64 = 0.5;

/// Partial sums per bin of the estimate's histogram.
const BIN_SUMS: usize = 4;
// heaviest_bin's four copies
const _: () = assert!(BIN_SUMS == 4);

impl Cloud {
    /// The particles with their normalised weights, in cloud order (for recordings:
    /// [`crate::Localizer::belief`]).
    pub fn belief(&self) -> Belief {
        let p = &self.p;
        let samples = (0..p.len())
            .map(|i| (Pose2::new(p.x[i], p.y[i], p.th[i]), self.w[i]))
            .collect();
        Belief {
            samples,
            hypotheses: Vec::new(),
        }
    }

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
            p: Particles::with_capacity(cap),
            w: Vec::with_capacity(cap),
            back: Particles::with_capacity(cap),
            idx: Vec::with_capacity(cap),
            lik: vec![0.0; cap],
            fit: vec![0.0; cap],
            noise: vec![0.0; 3 * cap],
            best: vec![0.0; cap],
            tmp: vec![0.0; 2 * cap],
            fs: vec![0.0; 6 * cap],
            rng: Stream::new(ctx.seed.stream(name)),
            motion,
            scan: Scan::new(model),
            landmarks: ctx.landmarks.to_vec(),
            hx: half.x,
            hy: half.y,
            start: ctx.start_or_centre(),
            params,
            est: RefCell::new({
                let mut sc = EstScratch {
                    bins: vec![0.0; BIN_SUMS * nbx * nby],
                    ..EstScratch::default()
                };
                sc.ensure(cap);
                sc
            }),
            nbx,
            nby,
            watch: robot::PenaltyWatch::default(),
            spots: field::penalty_return_spots(ctx.field),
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

    /// The particles around `spots`, the same share at each (in turn), each spread like a
    /// known start (`start_sigma_xy_m`, `start_sigma_theta_deg`) and kept on the carpet;
    /// equal weights, the count unchanged.
    pub fn init_spots(&mut self, spots: &[Pose2]) {
        let (sm, sr) = (self.params.start_sigma_m, self.params.start_sigma_rad);
        for i in 0..self.p.len() {
            let s = spots[i % spots.len()];
            let x = (s.x + sm * self.normal()).clamp(-self.hx, self.hx);
            let y = (s.y + sm * self.normal()).clamp(-self.hy, self.hy);
            let th = s.theta + sr * self.normal();
            self.p.set(i, Particle::new(x, y, th));
        }
        self.uniform_weights();
    }

    /// Takes in a frame's view: on the frame the robot is told it is unpenalized
    /// ([`robot::PenaltyWatch`]) the particles are re-seeded on both touchlines' return
    /// spots ([`Cloud::init_spots`]); true then.
    pub fn observe_game(&mut self, view: &crate::RobotView<'_>) -> bool {
        if !self.watch.unpenalized(view) {
            return false;
        }
        let spots = self.spots;
        self.init_spots(&spots);
        true
    }

    /// A standard normal draw.
    #[inline]
    pub fn normal(&mut self) -> f64 {
        self.rng.normal()
    }

    /// A pose drawn uniformly over the carpet with a uniform heading.
    pub fn random_pose(&mut self) -> Particle {
        let a = self.rng.uniform();
        let b = self.rng.uniform();
        let c = self.rng.uniform();
        Cloud::pose_of_uniforms(self.hx, self.hy, a, b, c)
    }

    /// The pose [`Cloud::random_pose`] makes of its three uniforms `a`, `b`, `c` (in
    /// `[0, 1)`, drawn in that order) on a carpet of half extents `hx`, `hy`.
    #[inline]
    pub fn pose_of_uniforms(hx: f64, hy: f64, a: f64, b: f64, c: f64) -> Particle {
        let x = (a * 2.0 - 1.0) * hx;
        let y = (b * 2.0 - 1.0) * hy;
        let th = c * TAU - PI;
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
            let rho = r * self.rng.uniform().sqrt();
            let a = self.rng.uniform() * TAU;
            let x = (cx + rho * libm::cos(a)).clamp(-self.hx, self.hx);
            let y = (cy + rho * libm::sin(a)).clamp(-self.hy, self.hy);
            let th = self.rng.uniform() * TAU - PI;
            self.p.set(i, Particle::new(x, y, th));
        }
        self.uniform_weights();
    }

    /// Sets every weight to `1/N`.
    pub fn uniform_weights(&mut self) {
        let n = self.p.len();
        self.w.clear();
        self.w.resize(n, 1.0 / n.max(1) as f64);
    }

    /// Moves every particle by the odometry step with sampled noise: the step's normals
    /// are drawn as three columns (x for every particle, then y, then θ). A particle
    /// that the step takes off the carpet is put back on its edge (x and y clamped to the
    /// carpet's half extents): the robot knows it stands on the carpet, whose walls it
    /// cannot pass (the map prior p(x | m) of the motion model, applied as B-Human's and
    /// GT07's sample sets are clipped to the carpet).
    pub fn predict(&mut self, odo: &Pose2) {
        if !odo.is_finite() {
            return;
        }
        let n = self.p.len();
        let [sx, sy, sth] = self.motion.sigmas(odo);
        if self.noise.len() < 3 * n {
            self.noise.resize(3 * n, 0.0);
        }
        let noise = &mut self.noise[..3 * n];
        self.rng.fill_normal(noise);
        let (gx, rest) = noise.split_at(n);
        let (gy, gt) = rest.split_at(n);
        let p = &mut self.p;
        let slow = vectorized(
            #[inline(always)]
            || move_columns(p, odo, [sx, sy, sth], gx, gy, gt),
        );
        if slow {
            // turns of SMALL_TURN or more: a sincos of the new heading; a heading more
            // than one turn out of (−π, π]: wrapped
            for (i, &g) in gt.iter().enumerate() {
                let nth = odo.theta + sth * g;
                let mut th = p.th[i];
                if !(th > -PI && th <= PI) {
                    th = wrap_angle(th);
                    p.th[i] = th;
                }
                if not_below(nth.abs(), SMALL_TURN) {
                    let (s, c) = libm::sincos(th);
                    p.s[i] = s;
                    p.c[i] = c;
                }
            }
        }
        let (hx, hy) = (self.hx, self.hy);
        vectorized(
            #[inline(always)]
            || clamp_columns(p, hx, hy),
        );
    }

    /// Weights the particles by the frame's percepts: `wᵢ ← wᵢ·p(z|xᵢ)`, normalised (all
    /// zero or non-finite → uniform). `None` (and nothing changed) without usable percepts.
    pub fn weigh(&mut self, percepts: &Percepts) -> Option<Weighing> {
        self.scan.load(percepts, &self.landmarks);
        if self.scan.is_empty() {
            return None;
        }
        let n = self.p.len();
        for col in [&mut self.lik, &mut self.fit, &mut self.best] {
            if col.len() < n {
                col.resize(n, 0.0);
            }
        }
        if self.tmp.len() < 2 * n {
            self.tmp.resize(2 * n, 0.0);
        }
        if self.fs.len() < 6 * n {
            self.fs.resize(6 * n, 0.0);
        }
        let p = &self.p;
        self.scan.eval_batch(
            &p.x,
            &p.y,
            &p.c,
            &p.s,
            &mut self.lik,
            &mut self.fit,
            &mut self.best,
            &mut self.tmp,
            &mut self.fs,
        );
        let (lik, fit, w) = (&self.lik[..n], &self.fit[..n], &mut self.w[..n]);
        let (best_fit, sum_fit, exp_fit, total) = vectorized(
            #[inline(always)]
            || {
                let best_fit = crate::fastmath::max(fit);
                // sum(fit) and dot(w, fit) in one pass (the same bits)
                let [sum_fit, exp_fit] = reduce_many(
                    [fit, &*w],
                    #[inline(always)]
                    |[f, w]| [f, w * f],
                    #[inline(always)]
                    |q, [f, w]| [q.add(f, q.zero()), q.mul(w, f)],
                );
                for (w, &l) in w.iter_mut().zip(lik) {
                    *w *= l;
                }
                let total = sum(w);
                if total > 0.0 && total.is_finite() {
                    let inv = 1.0 / total;
                    for w in w.iter_mut() {
                        *w *= inv;
                    }
                }
                (best_fit, sum_fit, exp_fit, total)
            },
        );
        if !(total > 0.0 && total.is_finite()) {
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
        let w = &self.w;
        let s = vectorized(
            #[inline(always)]
            || dot(w, w),
        );
        if s > 0.0 { 1.0 / s } else { 0.0 }
    }

    /// Low-variance (systematic) resampling into the back buffer, swapped in; equal weights.
    pub fn resample(&mut self) {
        let n = self.p.len();
        if n == 0 {
            return;
        }
        let step = 1.0 / n as f64;
        let mut u = self.rng.uniform() * step;
        let mut acc = self.w[0];
        let mut j = 0;
        self.idx.clear();
        for _ in 0..n {
            while u > acc && j + 1 < n {
                j += 1;
                acc += self.w[j];
            }
            self.idx.push(j as u32);
            u += step;
        }
        self.back.gather(&self.p, &self.idx);
        std::mem::swap(&mut self.p, &mut self.back);
        self.uniform_weights();
    }

    /// The back buffer (holding some former set, with its capacity) for a resampler that
    /// fills it itself ([`Particles::gather_picks`] overwrites it).
    pub fn take_back(&mut self) -> Particles {
        std::mem::take(&mut self.back)
    }

    /// Installs a resampled set produced in the buffer from [`Cloud::take_back`]; the old
    /// set becomes the back buffer; equal weights.
    pub fn swap_in(&mut self, set: Particles) {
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
        let (p, w) = (&self.p, &self.w);
        vectorized(
            #[inline(always)]
            || (dot(w, &p.x), dot(w, &p.y)),
        )
    }

    /// The estimate: the weighted mean (circular mean for θ) of the particles in the
    /// heaviest 1.5 m × 1.5 m cluster (the 0.5 m bin holding the most weight and its eight
    /// neighbours), so a multimodal set reports its strongest mode rather than the point
    /// between modes. Covariance: the weighted covariance of that cluster; confidence: the
    /// share of the weight it holds.
    pub fn estimate(&self) -> Estimate {
        let mut guard = self.est.borrow_mut();
        let sc = &mut *guard;
        let n = self.p.len();
        sc.ensure(n);
        let p = &self.p;
        let w = &self.w[..n];
        let (hx, hy, nbx, nby) = (self.hx, self.hy, self.nbx, self.nby);
        {
            let (fx, fy, idx) = (&mut sc.fx[..n], &mut sc.fy[..n], &mut sc.idx[..n]);
            bin_columns(p, [hx, hy], [nbx, nby], fx, fy, idx);
        }
        let nb = nbx * nby;
        let best = heaviest_bin(&mut sc.bins[..BIN_SUMS * nb], &sc.idx[..n], w);
        let (cbx, cby) = ((best % nbx) as f64, (best / nbx) as f64);
        let (fx, fy) = (&sc.fx[..n], &sc.fy[..n]);
        let mw = &mut sc.mw[..n];
        let [m, x, y, cs, sn] = vectorized(
            #[inline(always)]
            || {
                for (((m, &wi), &bx), &by) in mw.iter_mut().zip(w).zip(fx).zip(fy) {
                    let inside = ((bx - cbx).abs() <= 1.0) & ((by - cby).abs() <= 1.0);
                    *m = if inside { wi } else { 0.0 };
                }
                // sum(mw) and dot(mw, ·) of x, y, cos, sin in one pass (the same bits)
                reduce_many(
                    [&*mw, &p.x, &p.y, &p.c, &p.s],
                    #[inline(always)]
                    |[m, x, y, c, s]| [m, m * x, m * y, m * c, m * s],
                    #[inline(always)]
                    |q, [m, x, y, c, s]| {
                        [
                            q.add(m, q.zero()),
                            q.mul(m, x),
                            q.mul(m, y),
                            q.mul(m, c),
                            q.mul(m, s),
                        ]
                    },
                )
            },
        );
        if m.is_nan() || m <= 0.0 {
            return Estimate {
                pose: Pose2::IDENTITY,
                covariance: [[1e3, 0.0, 0.0], [0.0, 1e3, 0.0], [0.0, 0.0, 1e3]],
                confidence: 0.0,
            };
        }
        let (x, y) = (x / m, y / m);
        let th = libm::atan2(sn, cs);
        let mw = &sc.mw[..n];
        let (dx, dy, dt) = (&mut sc.dx[..n], &mut sc.dy[..n], &mut sc.dt[..n]);
        let c6 = vectorized(
            #[inline(always)]
            || {
                let (px, py, pt) = (&p.x[..n], &p.y[..n], &p.th[..n]);
                for i in 0..n {
                    dx[i] = px[i] - x;
                    dy[i] = py[i] - y;
                    dt[i] = angle_diff_small(pt[i], th);
                }
                // the six dot3(mw, ·, ·) of the offsets in one pass (the same bits)
                reduce_many(
                    [mw, &*dx, &*dy, &*dt],
                    #[inline(always)]
                    |[m, a, b, c]| {
                        let (ma, mb, mc) = (m * a, m * b, m * c);
                        [ma * a, ma * b, ma * c, mb * b, mb * c, mc * c]
                    },
                    #[inline(always)]
                    |q, [m, a, b, c]| {
                        let (ma, mb, mc) = (q.mul(m, a), q.mul(m, b), q.mul(m, c));
                        [
                            q.mul(ma, a),
                            q.mul(ma, b),
                            q.mul(ma, c),
                            q.mul(mb, b),
                            q.mul(mb, c),
                            q.mul(mc, c),
                        ]
                    },
                )
            },
        );
        let [xx, xy, xt, yy, yt, tt] = c6.map(|v| v / m);
        Estimate {
            pose: Pose2::new(x, y, th),
            covariance: [[xx, xy, xt], [xy, yy, yt], [xt, yt, tt]],
            confidence: m.clamp(0.0, 1.0),
        }
    }
}

/// 1.5·2⁵²: adding it rounds a float below 2⁵¹ to an integer held in the low mantissa
/// bits.
pub(crate) const ROUND: f64 = 6_755_399_441_055_744.0;

/// `floor(v)` for `0 ≤ v < 2⁵¹`, exact, without a float-to-integer conversion.
#[inline(always)]
pub(crate) fn floor_small(v: f64) -> f64 {
    let r = (v + ROUND) - ROUND;
    if r > v { r - 1.0 } else { r }
}

/// Each particle's estimate bin: its column and row as floats (floor of the position in
/// bins, clamped to the grid; NaN lands in 0) and its index `row·nbx + column`. Where the
/// CPU has AVX2 (and SSE4.1's rounding) the floor is one rounding instruction
/// ([`f64::floor`] inside [`vectorized`]), else [`floor_small`]: the same value on the
/// clamped range.
#[inline]
fn bin_columns(
    p: &Particles,
    bounds: [f64; 2],
    bins: [usize; 2],
    fx: &mut [f64],
    fy: &mut [f64],
    idx: &mut [u32],
) {
    #[cfg(target_arch = "x86_64")]
    if crate::fastmath::widest_level() >= crate::fastmath::Level::V3
        && pulp::x86::V3::try_new().is_some()
    {
        return vectorized(
            #[inline(always)]
            || bin_columns_with(p, bounds, bins, fx, fy, idx, f64::floor),
        );
    }
    bin_columns_with(p, bounds, bins, fx, fy, idx, floor_small)
}

/// [`bin_columns`] with `floor` the floor of a value in `[0, 2⁵¹)`.
#[inline(always)]
fn bin_columns_with(
    p: &Particles,
    [hx, hy]: [f64; 2],
    [nbx, nby]: [usize; 2],
    fx: &mut [f64],
    fy: &mut [f64],
    idx: &mut [u32],
    floor: impl Fn(f64) -> f64,
) {
    let n = fx.len();
    let (xs, ys, fy, idx) = (&p.x[..n], &p.y[..n], &mut fy[..n], &mut idx[..n]);
    let (mx, my, w) = ((nbx - 1) as f64, (nby - 1) as f64, nbx as f64);
    for i in 0..n {
        let bx = floor(((xs[i] + hx) * (1.0 / EST_BIN_M)).max(0.0).min(mx));
        let by = floor(((ys[i] + hy) * (1.0 / EST_BIN_M)).max(0.0).min(my));
        fx[i] = bx;
        fy[i] = by;
        // an exact small integer: its value is the low bits of the sum with ROUND
        idx[i] = ((by * w + bx) + ROUND).to_bits() as u32;
    }
}

/// The index of the estimate's heaviest bin (the first of the heaviest; 0 when the first
/// bin's weight is NaN): the weight per bin summed in [`BIN_SUMS`] interleaved partial sums
/// (particle `i` into copy `i mod BIN_SUMS`, each copy in particle order; a converged cloud
/// sits in a few bins, and one running sum per bin would be one long chain of dependent
/// adds through memory), the copies added in order, `((c₀ + c₁) + c₂) + c₃`. `bins` holds
/// the copies (`BIN_SUMS` × the bin count), all zero on entry, and is left all zero (the
/// copies are cleared as they are read, instead of a fill before every estimate).
#[inline]
fn heaviest_bin(bins: &mut [f64], idx: &[u32], w: &[f64]) -> usize {
    let nb = bins.len() / BIN_SUMS;
    let n = idx.len().min(w.len());
    let (idx, w) = (&idx[..n], &w[..n]);
    let (c0, rest) = bins.split_at_mut(nb);
    let (c1, rest) = rest.split_at_mut(nb);
    let (c2, c3) = rest.split_at_mut(nb);
    let c3 = &mut c3[..nb];
    let whole = n - n % BIN_SUMS;
    for (ks, ws) in idx[..whole]
        .chunks_exact(BIN_SUMS)
        .zip(w[..whole].chunks_exact(BIN_SUMS))
    {
        c0[ks[0] as usize] += ws[0];
        c1[ks[1] as usize] += ws[1];
        c2[ks[2] as usize] += ws[2];
        c3[ks[3] as usize] += ws[3];
    }
    for (c, (&k, &wi)) in idx[whole..].iter().zip(&w[whole..]).enumerate() {
        [&mut *c0, &mut *c1, &mut *c2, &mut *c3][c][k as usize] += wi;
    }
    // the copies into the first, the others cleared
    for (((a, b), c), d) in c0.iter_mut().zip(c1.iter_mut()).zip(c2.iter_mut()).zip(c3) {
        *a = ((*a + *b) + *c) + *d;
        (*b, *c, *d) = (0.0, 0.0, 0.0);
    }
    let mut best = 0;
    let mut heaviest = c0.first().copied().unwrap_or(0.0);
    for (i, m) in c0.iter_mut().enumerate() {
        if *m > heaviest {
            (best, heaviest) = (i, *m);
        }
        *m = 0.0;
    }
    best
}

/// The motion pass of [`Cloud::predict`] over the columns: every particle moves by the
/// step plus its noise (`g*` the normals, `sig` the σ), its heading wrapped once and its
/// cached cosine and sine rotated by the turn. True when some particle needs the scalar
/// fix-up (a turn of [`SMALL_TURN`] or more, or a heading still out of (−π, π]).
#[inline(always)]
fn move_columns(
    p: &mut Particles,
    odo: &Pose2,
    sig: [f64; 3],
    gx: &[f64],
    gy: &[f64],
    gt: &[f64],
) -> bool {
    let n = p.len();
    let [sx, sy, sth] = sig;
    let (gx, gy, gt) = (&gx[..n], &gy[..n], &gt[..n]);
    let (xs, ys) = (&mut p.x[..n], &mut p.y[..n]);
    let (ths, cs, ss) = (&mut p.th[..n], &mut p.c[..n], &mut p.s[..n]);
    let mut slow = false;
    for i in 0..n {
        let nx = odo.x + sx * gx[i];
        let ny = odo.y + sy * gy[i];
        let nth = odo.theta + sth * gt[i];
        let (c, s) = (cs[i], ss[i]);
        xs[i] += c * nx - s * ny;
        ys[i] += s * nx + c * ny;
        let th = ths[i] + nth;
        let th = if th > PI {
            th - TAU
        } else if th <= -PI {
            th + TAU
        } else {
            th
        };
        ths[i] = th;
        // rotate the cached (cos, sin) by the small turn instead of a sincos of the new
        // heading (same angle modulo 2π, within 1e-14)
        let (sn, cn) = small_sincos(nth);
        cs[i] = c * cn - s * sn;
        ss[i] = s * cn + c * sn;
        slow |= not_below(nth.abs(), SMALL_TURN) | !(th > -PI && th <= PI);
    }
    slow
}

/// Puts every particle back on the carpet of half extents `hx`, `hy` (x and y clamped;
/// a NaN stays NaN). The end of [`Cloud::predict`].
#[inline(always)]
fn clamp_columns(p: &mut Particles, hx: f64, hy: f64) {
    let n = p.len();
    for x in &mut p.x[..n] {
        *x = x.clamp(-hx, hx);
    }
    for y in &mut p.y[..n] {
        *y = y.clamp(-hy, hy);
    }
}

/// `angle_diff` for two angles already in `(−π, π]` (one conditional wrap, no `fmod`).
#[inline(always)]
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

    /// Every column, weight and estimate of a cloud after `steps` frames, as bits.
    fn run_bits(level: crate::fastmath::Level, n: usize) -> Vec<u64> {
        crate::fastmath::WIDEST.with(|w| w.set(level));
        let f = FieldMap::four_legged_2007();
        let lm = f.landmarks();
        let params = Params::new();
        let start = Pose2::new(0.5, 0.2, 2.0);
        let ctx = robot::RobotSetup {
            field: &f,
            landmarks: &lm,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(start),
            seed: robot::RobotSeed::from_root(11),
            params: &params,
        };
        let cp = CloudParams {
            n,
            known_start: false,
            start_sigma_m: 0.1,
            start_sigma_rad: 0.1,
        };
        let mut c = Cloud::new(&ctx, "bits", cp, n).unwrap();
        let mut truth = start;
        let mut bits = Vec::new();
        for k in 0..40 {
            // walking, turning on the spot now and then (turns past SMALL_TURN take the
            // sincos fix-up)
            let odo = if k % 9 == 4 {
                Pose2::new(0.0, 0.0, 0.6)
            } else {
                Pose2::new(0.02, 0.005, 0.01)
            };
            truth = truth.compose(&odo);
            c.predict(&odo);
            // every landmark, known and ambiguous, some seen behind (scalar path) or far off
            let mut ps = Percepts::default();
            for (i, l) in lm.iter().enumerate() {
                let (r, b) = truth.range_bearing_to(l.position);
                let b = if i == 2 { b + 2.5 } else { b + 0.03 };
                ps.items.push(Percept {
                    quality: 0.9,
                    ..Percept::of_landmark(l, r * 1.04, b, i % 2 == 0)
                });
            }
            c.weigh(&ps);
            c.resample_if(0.5);
            let e = c.estimate();
            bits.extend(e.covariance.iter().flatten().map(|v| v.to_bits()));
            bits.extend([e.pose.x, e.pose.y, e.pose.theta].map(f64::to_bits));
        }
        for col in [&c.p.x, &c.p.y, &c.p.th, &c.p.c, &c.p.s, &c.w] {
            bits.extend(col.iter().map(|v| v.to_bits()));
        }
        crate::fastmath::WIDEST.with(|w| w.set(crate::fastmath::Level::V4));
        bits
    }

    /// The estimate's bins and heaviest bin as they were computed before [`heaviest_bin`]
    /// and the rounding floor: [`floor_small`] in one pass, the copies filled with 0 first,
    /// added into the first, then the first of the heaviest.
    fn bins_before(
        p: &Particles,
        w: &[f64],
        [hx, hy]: [f64; 2],
        [nbx, nby]: [usize; 2],
    ) -> (Vec<u64>, Vec<u64>, Vec<u32>, usize) {
        let n = p.len();
        let (mx, my, wd) = ((nbx - 1) as f64, (nby - 1) as f64, nbx as f64);
        let (mut fx, mut fy, mut idx) = (vec![], vec![], vec![]);
        for i in 0..n {
            let bx = floor_small(((p.x[i] + hx) * (1.0 / EST_BIN_M)).max(0.0).min(mx));
            let by = floor_small(((p.y[i] + hy) * (1.0 / EST_BIN_M)).max(0.0).min(my));
            fx.push(bx.to_bits());
            fy.push(by.to_bits());
            idx.push(((by * wd + bx) + ROUND).to_bits() as u32);
        }
        let nb = nbx * nby;
        let mut bins = vec![0.0; BIN_SUMS * nb];
        for i in 0..n {
            bins[(i % BIN_SUMS) * nb + idx[i] as usize] += w[i];
        }
        let (head, copies) = bins.split_at_mut(nb);
        for c in 0..BIN_SUMS - 1 {
            for (b, &v) in head.iter_mut().zip(&copies[c * nb..(c + 1) * nb]) {
                *b += v;
            }
        }
        let mut best = 0;
        for (i, &m) in head.iter().enumerate() {
            if m > head[best] {
                best = i;
            }
        }
        (fx, fy, idx, best)
    }

    #[test]
    fn estimate_bins_are_the_former_ones_on_every_instruction_set() {
        let (hx, hy, nbx, nby) = (3.1, 2.05, 13, 9);
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut bins = vec![0.0; BIN_SUMS * nbx * nby];
        for level in crate::fastmath::levels() {
            crate::fastmath::WIDEST.with(|w| w.set(level));
            for case in 0..60 {
                let n = [0, 1, 3, 4, 5, 7, 8, 203, 1000][case % 9];
                let mut p = Particles::default();
                let mut w = vec![];
                for i in 0..n {
                    let r = next();
                    // converged clouds, clouds everywhere, off the carpet, on bin edges
                    let (px, py) = match (case / 9) % 4 {
                        0 => (
                            0.3 + (r % 1000) as f64 * 1e-4,
                            -0.2 + (r >> 20) as f64 * 1e-22,
                        ),
                        1 => (
                            (r % 7000) as f64 * 1e-3 - 3.5,
                            ((r >> 16) % 5000) as f64 * 1e-3 - 2.5,
                        ),
                        2 => ((r % 9) as f64 * 0.5 - hx, ((r >> 8) % 7) as f64 * 0.5 - hy),
                        _ => (-hx - 1.0 + (r % 3) as f64 * 4.0, f64::from_bits(r) % 9.0),
                    };
                    let px = if case % 13 == 5 && i == 2 {
                        f64::NAN
                    } else {
                        px
                    };
                    p.push(Particle::new(px, py, 0.0));
                    // equal weights (ties between bins), random ones, a NaN now and then
                    w.push(match case % 3 {
                        0 => 1.0 / n as f64,
                        1 => (next() % 1000) as f64 * 1e-3,
                        _ if i == 0 && case % 2 == 0 => f64::NAN,
                        _ => (next() % 5) as f64,
                    });
                }
                let (fx0, fy0, idx0, best0) = bins_before(&p, &w, [hx, hy], [nbx, nby]);
                let (mut fx, mut fy, mut idx) = (vec![0.0; n], vec![0.0; n], vec![0; n]);
                bin_columns(&p, [hx, hy], [nbx, nby], &mut fx, &mut fy, &mut idx);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&fx), fx0, "{level:?}, case {case}: columns");
                assert_eq!(bits(&fy), fy0, "{level:?}, case {case}: rows");
                assert_eq!(idx, idx0, "{level:?}, case {case}: indices");
                let best = heaviest_bin(&mut bins, &idx, &w);
                assert_eq!(best, best0, "{level:?}, case {case}: heaviest bin");
                assert!(bins.iter().all(|&b| b.to_bits() == 0), "bins left cleared");
            }
        }
        crate::fastmath::WIDEST.with(|w| w.set(crate::fastmath::Level::V4));
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        // 203 particles: the vector loops' remainders are exercised too
        let want = run_bits(crate::fastmath::Level::Portable, 203);
        for level in crate::fastmath::levels() {
            assert!(
                run_bits(level, 203) == want,
                "{level:?} differs from the portable code"
            );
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
