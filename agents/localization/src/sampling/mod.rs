//! The grid and sampling family: `markov`, `iqe-markov`, `markov-ga-grid`, the MCL
//! variants.
//!
//! Shared here: [`Scan`], one frame's landmark percepts prepared once per update for the
//! fast evaluation of the shared [`SensorModel`] at thousands of poses, and the *fit* of a
//! pose, the quantity the restart rules of this family compare with their thresholds.
//!
//! **Fit.** For one percept the sensor model's likelihood is
//! `floor + (1 − floor)·q·m` with `m` the best candidate's Gaussian match in `(0, 1]` and
//! `q` the percept's quality. The fit of a pose is the mean over the frame's percepts of
//! `q·m`, in `[0, 1]`: 0 when nothing seen matches, 1 when everything matches exactly,
//! independent of the outlier floor and of how many percepts the frame holds. The thesis's
//! particle weights (ch. 5.1.3: the share of SIFT keypoints a test frame shares with a
//! training frame) are such a similarity in `[0, 1]`, which is what makes its thresholds
//! (best weight < 0.05, radius `3 m · w̄` at most 3 m) meaningful; the product likelihood
//! cannot play that role here, because with the default outlier floor of 0.05 a single
//! percept never scores below 0.05.
//!
//! Frames without landmark percepts carry no evidence in this sensor model (every pose is
//! equally likely), so they change no weights, trigger no restarts and make no stability
//! decision (the thesis's SIFT similarity scores an empty frame low everywhere instead).

mod augmented;
mod grid;
mod guide;
mod mcl;
mod particles;
mod srl;
mod stream;

use crate::Registration;
use crate::sensor::{SensorModel, could_be};
use field::{Landmark, Percepts};

/// The resampling threshold of the particle filters.
pub(crate) const RESAMPLE_ESS: field::params::Real = field::params::Real::new(
    "resample_ess",
    0.5,
    0.0..=1.0,
    "",
    "resample when the effective sample size falls below this share of the particles",
);

/// This family's localizers, in registry order.
pub(crate) const REGISTRATIONS: &[Registration] = &[
    Registration::new(
        "markov",
        "Markov grid: 20 cm cells x 8 headings over the carpet, Gaussian motion kernels",
        |ctx| Ok(Box::new(grid::Markov::new(ctx, grid::Variant::Standard)?)),
    ),
    Registration::new(
        "iqe-markov",
        "Markov grid with the frame-quality blend of thesis eq. 5.3",
        |ctx| Ok(Box::new(grid::Markov::new(ctx, grid::Variant::Iqe)?)),
    ),
    Registration::new(
        "markov-ga-grid",
        "Markov grid whose sensor model is the GA population's occupation grid (Algorithm 2)",
        |ctx| Ok(Box::new(grid::Markov::new(ctx, grid::Variant::GaGrid)?)),
    ),
    Registration::new(
        "mcl",
        "Monte Carlo localization, low-variance resampling on low effective sample size",
        |ctx| Ok(Box::new(mcl::Mcl::new(ctx, mcl::Variant::Plain)?)),
    ),
    Registration::new(
        "mcl-reinit",
        "MCL re-initialised over the whole field when the best fit < 0.05 (thesis fig. 5.9)",
        |ctx| Ok(Box::new(mcl::Mcl::new(ctx, mcl::Variant::Reinit)?)),
    ),
    Registration::new(
        "mcl-restarts",
        "MCL with stability estimation and controlled restarts (thesis ch. 5.1.3)",
        |ctx| Ok(Box::new(mcl::Mcl::new(ctx, mcl::Variant::Restarts)?)),
    ),
    Registration::new(
        "augmented-mcl",
        "Augmented MCL as in nav2 AMCL: w_slow/w_fast random injection, KLD-adaptive count",
        |ctx| Ok(Box::new(augmented::AugmentedMcl::new(ctx)?)),
    ),
    Registration::new(
        "sensor-resetting",
        "Sensor-resetting localization (Lenser & Veloso): percept-drawn poses when fit is low",
        |ctx| Ok(Box::new(srl::SensorResetting::new(ctx)?)),
    ),
];

/// `exp(-x/2)` for `x` above this is below 4e-18: the match is treated as 0.
const GATE_SQ: f64 = 80.0;

/// One percept's matches `m(i)` into the poses' likelihoods and fits: `lᵢ ← lᵢ·(floor +
/// qf·m)`, `fᵢ ← fᵢ + q·m`; `FIRST` (the frame's first percept) from `lᵢ = 1`, `fᵢ = 0`
/// (the same operations on those values, so the same bits as filling them first);
/// `LAST` (the frame's last percept): the fit then divided by the frame's percept count
/// `n_obs`, in the same pass (the divisions overlap the rest of it instead of running
/// alone).
#[inline(always)]
fn fold_match<const FIRST: bool, const LAST: bool>(
    lik: &mut [f64],
    fit: &mut [f64],
    (floor, qf, q): (f64, f64, f64),
    n_obs: f64,
    m: impl Fn(usize) -> f64,
) {
    let n = lik.len();
    let fit = &mut fit[..n];
    for i in 0..n {
        let m = m(i);
        let (l0, f0) = if FIRST { (1.0, 0.0) } else { (lik[i], fit[i]) };
        lik[i] = l0 * (floor + qf * m);
        let f = f0 + q * m;
        fit[i] = if LAST { f / n_obs } else { f };
    }
}

/// [`fold_match`] for percept `oi` of `k` (its `FIRST` and `LAST` from them).
#[inline(always)]
fn fold_match_at(
    (oi, k): (usize, usize),
    lik: &mut [f64],
    fit: &mut [f64],
    c: (f64, f64, f64),
    m: impl Fn(usize) -> f64,
) {
    let kf = k as f64;
    match (oi == 0, oi + 1 == k) {
        (true, true) => fold_match::<true, true>(lik, fit, c, kf, m),
        (true, false) => fold_match::<true, false>(lik, fit, c, kf, m),
        (false, true) => fold_match::<false, true>(lik, fit, c, kf, m),
        (false, false) => fold_match::<false, false>(lik, fit, c, kf, m),
    }
}

/// One landmark percept, prepared.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Obs {
    /// Measured range, m.
    pub range: f64,
    /// Measured bearing, rad.
    pub bearing: f64,
    /// cos / sin of the measured bearing.
    pub cb: f64,
    pub sb: f64,
    /// 1 / range σ for this range.
    pub inv_sr: f64,
    /// Quality clamped to [0, 1].
    pub q: f64,
    /// Candidate landmarks: `Scan::cand[first..end]`.
    pub first: usize,
    pub end: usize,
}

/// A frame's landmark percepts prepared for evaluation at many poses (buffers reused).
#[derive(Debug, Clone)]
pub(crate) struct Scan {
    pub model: SensorModel,
    pub obs: Vec<Obs>,
    /// Candidate landmark positions, and their index in the map.
    pub cand: Vec<([f64; 2], usize)>,
    inv_sb: f64,
    /// True when a bearing error beyond 90° is certainly gated (σ_b small enough).
    skip_back: bool,
    /// [`crate::fastmath::exp_table`].
    exp: &'static [f64],
}

impl Scan {
    pub fn new(model: SensorModel) -> Scan {
        let inv_sb = 1.0 / model.bearing_sigma_rad;
        Scan {
            model,
            obs: Vec::with_capacity(32),
            cand: Vec::with_capacity(128),
            inv_sb,
            skip_back: std::f64::consts::FRAC_PI_2 * std::f64::consts::FRAC_PI_2 * inv_sb * inv_sb
                > GATE_SQ,
            exp: crate::fastmath::exp_table(),
        }
    }

    /// Loads the landmark percepts of a frame; percepts with non-finite fields or no
    /// candidate landmark in the map are skipped (they cannot tell poses apart).
    pub fn load(&mut self, percepts: &Percepts, landmarks: &[Landmark]) {
        self.load_where(percepts, landmarks, |_| true);
    }

    /// [`Scan::load`] of the landmark percepts for which `keep` holds.
    pub fn load_where(
        &mut self,
        percepts: &Percepts,
        landmarks: &[Landmark],
        keep: impl Fn(&field::Percept) -> bool,
    ) {
        self.obs.clear();
        self.cand.clear();
        for p in percepts.landmarks().filter(|p| keep(p)) {
            if !(p.range_m.is_finite() && p.bearing_rad.is_finite() && p.quality.is_finite()) {
                continue;
            }
            let first = self.cand.len();
            for (i, l) in landmarks.iter().enumerate() {
                if could_be(p, l) {
                    self.cand.push(([l.position.x, l.position.y], i));
                }
            }
            if self.cand.len() == first {
                continue;
            }
            let (sb, cb) = libm::sincos(p.bearing_rad);
            self.obs.push(Obs {
                range: p.range_m,
                bearing: p.bearing_rad,
                cb,
                sb,
                inv_sr: 1.0 / self.model.range_sigma(p.range_m),
                q: p.quality.clamp(0.0, 1.0),
                first,
                end: self.cand.len(),
            });
        }
    }

    /// True when the frame holds no usable landmark percept.
    pub fn is_empty(&self) -> bool {
        self.obs.is_empty()
    }

    /// `(likelihood, fit)` at the pose `(x, y)` with heading cosine `c` and sine `s`: the
    /// likelihood is the product over percepts of [`SensorModel::likelihood`], the fit the
    /// mean of `q·m` (module docs). Matches below 4e-18 are treated as 0. The Gaussian and
    /// the bearing use [`crate::fastmath`] (within 5e-14 relative and 1e-10 rad of libm).
    /// (The reference form: the particle filters use [`Scan::eval_batch`], which the tests
    /// pin to this.)
    #[cfg_attr(not(test), allow(dead_code))]
    #[inline]
    pub fn eval(&self, x: f64, y: f64, c: f64, s: f64) -> (f64, f64) {
        let floor = self.model.outlier;
        let mut lik = 1.0;
        let mut fit = 0.0;
        for o in &self.obs {
            let mut best = 0.0f64;
            for &([lx, ly], _) in &self.cand[o.first..o.end] {
                let m = self.match_one(o, lx, ly, x, y, c, s);
                if m > best {
                    best = m;
                }
            }
            let qm = o.q * best;
            lik *= floor + (1.0 - floor) * qm;
            fit += qm;
        }
        if self.obs.is_empty() {
            (1.0, 0.0)
        } else {
            (lik, fit / self.obs.len() as f64)
        }
    }

    /// One percept's match `m` against one candidate at one pose: [`Scan::eval`]'s inner
    /// step (0 when gated).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn match_one(&self, o: &Obs, lx: f64, ly: f64, x: f64, y: f64, c: f64, s: f64) -> f64 {
        let dx = lx - x;
        let dy = ly - y;
        let fx = c * dx + s * dy;
        let fy = c * dy - s * dx;
        let r = (fx * fx + fy * fy).sqrt();
        let er = (o.range - r) * o.inv_sr;
        let e2 = er * er;
        if e2 > GATE_SQ {
            return 0.0;
        }
        if self.model.range_only {
            return crate::fastmath::exp_neg_half(self.exp, e2);
        }
        // the landmark's direction rotated by minus the measured bearing
        let u = o.cb * fx + o.sb * fy;
        let v = o.cb * fy - o.sb * fx;
        if u <= 0.0 && self.skip_back {
            return 0.0;
        }
        let eb = crate::fastmath::atan2(v, u) * self.inv_sb;
        crate::fastmath::exp_neg_half(self.exp, e2 + eb * eb)
    }

    /// [`Scan::eval`] at `n` poses given as columns (`xs`, `ys`, heading cosines `cs` and
    /// sines `ss`), into `lik[..n]` and `fit[..n]`; `best` and `tmp` are scratch of length
    /// ≥ n and ≥ 2n, `fs` of length ≥ 6n.
    ///
    /// The same model, organised for speed: for each percept and candidate landmark
    /// branch-free passes over all poses compute the match in single precision (the
    /// offsets to the landmark taken in double first), with the bearing error from the
    /// half-angle form `2·atan(v / (r + u))` (one division; [`crate::fastmath`]'s
    /// single-precision polynomial on `|t| ≤ tan(π/8)`) and its table-free Gaussian
    /// ([`crate::fastmath::exp_neg_half_f32`]); the match is within about 1e-5 relative of
    /// the double-precision [`Scan::eval`] (a squared normalised error near the gate of 80
    /// carries about 5e-5 absolute), far below what the sensor model's σ resolve. Poses
    /// whose bearing error exceeds 45° (or points backwards) are flagged and take the
    /// scalar double-precision path ([`Scan::match_one`]) afterwards. A percept's
    /// match is the best over its candidates. The passes run compiled for AVX-512 or AVX2
    /// where the CPU has it ([`crate::fastmath::vectorized`]): the same operations in the same
    /// order, so the same bits.
    #[allow(clippy::too_many_arguments)]
    pub fn eval_batch(
        &self,
        xs: &[f64],
        ys: &[f64],
        cs: &[f64],
        ss: &[f64],
        lik: &mut [f64],
        fit: &mut [f64],
        best: &mut [f64],
        tmp: &mut [f64],
        fs: &mut [f32],
    ) {
        crate::fastmath::vectorized(
            #[inline(always)]
            || self.eval_batch_impl(xs, ys, cs, ss, lik, fit, best, tmp, fs),
        )
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn eval_batch_impl(
        &self,
        xs: &[f64],
        ys: &[f64],
        cs: &[f64],
        ss: &[f64],
        lik: &mut [f64],
        fit: &mut [f64],
        best: &mut [f64],
        tmp: &mut [f64],
        fs: &mut [f32],
    ) {
        let n = xs.len();
        let (lik, fit) = (&mut lik[..n], &mut fit[..n]);
        let best = &mut best[..n];
        let (tmp, better) = tmp[..2 * n].split_at_mut(n);
        // the headings' cosines and sines in single precision, once for every percept
        let (cf, rest) = fs.split_at_mut(n);
        let (sf, work) = rest.split_at_mut(n);
        for ((c32, s32), (&c, &s)) in cf.iter_mut().zip(sf.iter_mut()).zip(cs.iter().zip(ss)) {
            *c32 = c as f32;
            *s32 = s as f32;
        }
        let (cf, sf) = (&*cf, &*sf);
        if self.obs.is_empty() {
            lik.fill(1.0);
            fit.fill(0.0);
            return;
        }
        let floor = self.model.outlier;
        let n_obs = self.obs.len();
        for (oi, o) in self.obs.iter().enumerate() {
            let qf = (1.0 - floor) * o.q;
            let cands = &self.cand[o.first..o.end];
            if let [([lx, ly], _)] = *cands
                && !self.model.range_only
            {
                // one candidate: where no pose needs the scalar path, its matches go
                // straight from the single-precision column into the likelihood and fit
                let slow = self.match_passes(o, lx, ly, xs, ys, [cf, sf], work);
                let m32 = &work[n..2 * n];
                if !slow {
                    let m = |i: usize| m32[i] as f64;
                    fold_match_at((oi, n_obs), lik, fit, (floor, qf, o.q), m);
                    continue;
                }
                self.finish_column(o, lx, ly, xs, ys, cs, ss, m32, best);
            } else if let [([lx, ly], _)] = *cands {
                self.match_column(o, lx, ly, xs, ys, cs, ss, [cf, sf], best, work);
            } else {
                best.fill(0.0);
                for &([lx, ly], _) in cands {
                    self.match_column(o, lx, ly, xs, ys, cs, ss, [cf, sf], tmp, work);
                    // the better into the free scratch, then back: a select stored where
                    // one of its values was loaded from (`b = if m > b { m } else { b }`)
                    // is compiled to masked stores (`vmaskmovpd`), slow on some processors
                    let out = &mut *better;
                    for ((o, &b), &m) in out.iter_mut().zip(best.iter()).zip(tmp.iter()) {
                        *o = if m > b { m } else { b };
                    }
                    best.copy_from_slice(out);
                }
            }
            let best = &*best;
            fold_match_at((oi, n_obs), lik, fit, (floor, qf, o.q), |i| best[i]);
        }
    }

    /// The matches of percept `o` against the candidate at `(lx, ly)` at every pose, into
    /// `out[..n]` (module docs of [`Scan::eval_batch`]; `cf`, `sf` the headings' cosines
    /// and sines in single precision, `work` scratch of length ≥ 4n): the vector passes,
    /// then the scalar path for the flagged poses.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn match_column(
        &self,
        o: &Obs,
        lx: f64,
        ly: f64,
        xs: &[f64],
        ys: &[f64],
        cs: &[f64],
        ss: &[f64],
        [cf, sf]: [&[f32]; 2],
        out: &mut [f64],
        work: &mut [f32],
    ) {
        let n = out.len();
        let (xs, ys, cs, ss) = (&xs[..n], &ys[..n], &cs[..n], &ss[..n]);
        if self.model.range_only {
            // the range alone: no bearing error, no scalar path
            for i in 0..n {
                let (c, s) = (cs[i], ss[i]);
                let dx = lx - xs[i];
                let dy = ly - ys[i];
                let fx = c * dx + s * dy;
                let fy = c * dy - s * dx;
                let r = (fx * fx + fy * fy).sqrt();
                let er = (o.range - r) * o.inv_sr;
                let e2 = er * er;
                let g = crate::fastmath::exp_neg_half_bits(e2.min(79.0));
                out[i] = if e2 < GATE_SQ { g } else { 0.0 };
            }
            return;
        }
        self.match_passes(o, lx, ly, xs, ys, [cf, sf], work);
        self.finish_column(o, lx, ly, xs, ys, cs, ss, &work[n..2 * n], out);
    }

    /// The vector passes of [`Scan::match_column`] (not range-only): the matches of
    /// percept `o` against the candidate at `(lx, ly)` in single precision into
    /// `work[n..2n]` (NaN where the scalar path decides); true when some pose needs it.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn match_passes(
        &self,
        o: &Obs,
        lx: f64,
        ly: f64,
        xs: &[f64],
        ys: &[f64],
        [cf, sf]: [&[f32]; 2],
        work: &mut [f32],
    ) -> bool {
        let n = xs.len();
        let (xs, ys) = (&xs[..n], &ys[..n]);
        // single precision from here on (eight lanes per AVX2 vector instead of four):
        // the offsets to the landmark are taken in double precision first, so positions
        // of a few metres keep their micrometres; the match's relative error stays below
        // about 1e-5 (eval_batch's docs)
        let one = |v: f64| v as f32;
        let (range, inv_sr, cb, sb) = (one(o.range), one(o.inv_sr), one(o.cb), one(o.sb));
        let inv_sb2 = one(self.inv_sb * self.inv_sb);
        let gate = GATE_SQ as f32;
        let (tf, rest) = work.split_at_mut(n);
        let (qf, rest) = rest.split_at_mut(n);
        let (dxf, rest) = rest.split_at_mut(n);
        let dyf = &mut rest[..n];
        let (cf, sf) = (&cf[..n], &sf[..n]);
        for i in 0..n {
            dxf[i] = (lx - xs[i]) as f32;
            dyf[i] = (ly - ys[i]) as f32;
        }
        let mut slow = false;
        // three passes (and `qf`, `tf` between them), each with short dependency chains
        // and few enough live values for the vector registers, so that the processor
        // overlaps many iterations: in one pass the chain through the square root, the
        // division and both polynomials was the bound. First the geometry: the range
        // error and the half-angle tangent of the bearing error; ∞ where the match is 0
        // (gated by the range, or a NaN range error), NaN where the scalar path decides
        // (u ≤ 0, |t| > tan(π/8) or a NaN input)
        for i in 0..n {
            let (c, s, dx, dy) = (cf[i], sf[i], dxf[i], dyf[i]);
            let fx = c * dx + s * dy;
            let fy = c * dy - s * dx;
            let r = (fx * fx + fy * fy).sqrt();
            let er = (range - r) * inv_sr;
            let e2 = er * er;
            let u = cb * fx + sb * fy;
            let v = cb * fy - sb * fx;
            let t = v / (r + u);
            let gated = e2 > gate;
            let fast = u > 0.0 && t.abs() <= crate::fastmath::TAN_PI_8_F32;
            let e2f = if e2 <= gate { e2 } else { f32::INFINITY };
            tf[i] = t;
            qf[i] = if fast | gated { e2f } else { f32::NAN };
            slow |= !gated & !fast;
        }
        // the bearing error and the squared normalised error (∞ from 80 on, as the
        // table form)
        for (q, &t) in qf.iter_mut().zip(tf.iter()) {
            let e2 = *q;
            let eb = 2.0 * crate::fastmath::atan_small_f32(t);
            let q2 = e2 + eb * eb * inv_sb2;
            *q = if q2 < gate {
                q2
            } else if e2.is_nan() {
                f32::NAN
            } else {
                f32::INFINITY
            };
        }
        // its Gaussian (in double precision where it is used)
        for q in qf.iter_mut() {
            let g = crate::fastmath::exp_neg_half_f32(q.min(79.0));
            *q = if *q < gate {
                g
            } else if q.is_nan() {
                f32::NAN
            } else {
                0.0
            };
        }
        slow
    }

    /// The end of [`Scan::match_column`]: the single-precision matches `m32` (from
    /// [`Scan::match_passes`]) into `out` in double precision, and the scalar path where
    /// they are NaN.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn finish_column(
        &self,
        o: &Obs,
        lx: f64,
        ly: f64,
        xs: &[f64],
        ys: &[f64],
        cs: &[f64],
        ss: &[f64],
        m32: &[f32],
        out: &mut [f64],
    ) {
        let n = out.len();
        let (xs, ys, cs, ss, m32) = (&xs[..n], &ys[..n], &cs[..n], &ss[..n], &m32[..n]);
        let mut slow = false;
        for (m, &q) in out.iter_mut().zip(m32) {
            *m = q as f64;
            slow |= q.is_nan();
        }
        if slow {
            for i in 0..n {
                if out[i].is_nan() {
                    out[i] = self.match_one(o, lx, ly, xs[i], ys[i], cs[i], ss[i]);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! The fast evaluation must be the shared sensor model, not a look-alike.
    use super::*;
    use field::{FieldMap, Percept, Pose2};

    #[test]
    fn scan_likelihood_is_the_product_of_the_shared_sensor_model() {
        let f = FieldMap::spl_2020();
        let lm = f.landmarks();
        let truth = Pose2::new(1.0, 0.5, 0.3);
        let mut ps = Percepts::default();
        for (i, l) in lm.iter().enumerate().take(4) {
            let (r, b) = truth.range_bearing_to(l.position);
            ps.items.push(Percept {
                quality: 0.8,
                ..Percept::of_landmark(l, r * 1.1, b + 0.05, i % 2 == 0)
            });
        }
        let m = SensorModel::default();
        let mut scan = Scan::new(m);
        scan.load(&ps, &lm);
        for pose in [truth, Pose2::new(-2.0, 1.0, 2.0), Pose2::new(0.9, 0.4, 0.2)] {
            let want: f64 = ps
                .items
                .iter()
                .map(|p| m.likelihood(&pose, p, &lm))
                .product();
            let (got, fit) =
                scan.eval(pose.x, pose.y, libm::cos(pose.theta), libm::sin(pose.theta));
            // the fast exp and atan2 are within 5e-14 relative and 1e-10 rad of libm's
            assert!(
                (got - want).abs() <= 1e-9 * want.max(1e-300),
                "{got} vs {want}"
            );
            assert!((0.0..=1.0).contains(&fit));
        }
    }

    /// [`Scan::eval_batch`] as it was before its passes were folded together: every
    /// percept's matches into a column (the best over its candidates), then the
    /// likelihood and fit from a filled 1 and 0, then the fits divided by the count.
    fn eval_batch_separate(
        scan: &Scan,
        xs: &[f64],
        ys: &[f64],
        cs: &[f64],
        ss: &[f64],
    ) -> (Vec<f64>, Vec<f64>) {
        let n = xs.len();
        let (mut lik, mut fit) = (vec![1.0; n], vec![0.0; n]);
        let cf: Vec<f32> = cs.iter().map(|&c| c as f32).collect();
        let sf: Vec<f32> = ss.iter().map(|&s| s as f32).collect();
        let (mut best, mut tmp, mut work) = (vec![0.0; n], vec![0.0; n], vec![0.0f32; 4 * n]);
        let floor = scan.model.outlier;
        for o in &scan.obs {
            let qf = (1.0 - floor) * o.q;
            best.fill(0.0);
            for &([lx, ly], _) in &scan.cand[o.first..o.end] {
                scan.match_column(o, lx, ly, xs, ys, cs, ss, [&cf, &sf], &mut tmp, &mut work);
                for (b, &m) in best.iter_mut().zip(&tmp) {
                    *b = if m > *b { m } else { *b };
                }
            }
            if o.end - o.first == 1 {
                // one candidate: its column as it is (no max with 0, which drops NaN)
                best.copy_from_slice(&tmp);
            }
            for ((l, f), &m) in lik.iter_mut().zip(fit.iter_mut()).zip(&best) {
                *l *= floor + qf * m;
                *f += o.q * m;
            }
        }
        let k = scan.obs.len() as f64;
        if !scan.obs.is_empty() {
            for f in fit.iter_mut() {
                *f /= k;
            }
        }
        (lik, fit)
    }

    #[test]
    fn folded_batch_evaluation_is_the_separate_passes_bit_for_bit() {
        let f = FieldMap::four_legged_2007();
        let lm = f.landmarks();
        let truth = Pose2::new(-0.7, 0.9, -2.2);
        // poses near the truth (no scalar path), and everywhere (the scalar path too)
        for (spread, frames) in [(0.05, 0..5), (3.0, 5..10)] {
            for k in frames {
                let mut ps = Percepts::default();
                for (i, l) in lm.iter().enumerate().filter(|(i, _)| (i + k) % 3 != 0) {
                    let (r, b) = truth.range_bearing_to(l.position);
                    ps.items.push(Percept {
                        quality: 0.5 + 0.1 * (i % 4) as f64,
                        // some identified (one candidate), some ambiguous (several)
                        ..Percept::of_landmark(l, r * 1.02, b + 0.01, (i + k) % 2 == 0)
                    });
                }
                ps.items.truncate(1 + k % 4);
                let mut scan = Scan::new(SensorModel::default());
                scan.load(&ps, &lm);
                let n = 203;
                let poses: Vec<Pose2> = (0..n)
                    .map(|j| {
                        let a = (j * 7 + k) as f64 * 0.61;
                        let c = if spread < 1.0 { 0.1 } else { 3.0 };
                        Pose2::new(
                            truth.x + spread * libm::sin(a),
                            truth.y + spread * libm::cos(1.7 * a),
                            truth.theta + c * libm::sin(0.3 * a),
                        )
                    })
                    .collect();
                let xs: Vec<f64> = poses.iter().map(|p| p.x).collect();
                let ys: Vec<f64> = poses.iter().map(|p| p.y).collect();
                let cs: Vec<f64> = poses.iter().map(|p| libm::cos(p.theta)).collect();
                let ss: Vec<f64> = poses.iter().map(|p| libm::sin(p.theta)).collect();
                let (want_l, want_f) =
                    crate::fastmath::vectorized(|| eval_batch_separate(&scan, &xs, &ys, &cs, &ss));
                let (mut lik, mut fit) = (vec![0.5; n], vec![0.5; n]);
                let (mut b, mut t, mut fs) = (vec![0.0; n], vec![0.0; 2 * n], vec![0.0f32; 6 * n]);
                scan.eval_batch(
                    &xs, &ys, &cs, &ss, &mut lik, &mut fit, &mut b, &mut t, &mut fs,
                );
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&lik), bits(&want_l), "frame {k}: likelihoods");
                assert_eq!(bits(&fit), bits(&want_f), "frame {k}: fits");
            }
        }
    }

    #[test]
    fn batch_evaluation_is_the_scalar_evaluation() {
        let f = FieldMap::four_legged_2007();
        let lm = f.landmarks();
        let truth = Pose2::new(0.4, -0.6, 2.5);
        let mut ps = Percepts::default();
        for (i, l) in lm.iter().enumerate() {
            let (r, b) = truth.range_bearing_to(l.position);
            ps.items.push(Percept {
                quality: 0.9,
                ..Percept::of_landmark(l, r * 1.05, b - 0.03, i % 3 != 0)
            });
        }
        let mut scan = Scan::new(SensorModel::default());
        scan.load(&ps, &lm);
        // poses around the truth and everywhere: fast path, scalar path and gate
        let poses: Vec<Pose2> = (0..400)
            .map(|k| {
                let a = k as f64 * 0.37;
                Pose2::new(
                    truth.x + 2.5 * libm::sin(a),
                    truth.y + 1.8 * libm::cos(1.3 * a),
                    a,
                )
            })
            .collect();
        let xs: Vec<f64> = poses.iter().map(|p| p.x).collect();
        let ys: Vec<f64> = poses.iter().map(|p| p.y).collect();
        let cs: Vec<f64> = poses.iter().map(|p| libm::cos(p.theta)).collect();
        let ss: Vec<f64> = poses.iter().map(|p| libm::sin(p.theta)).collect();
        let (mut lik, mut fit) = (vec![0.0; 400], vec![0.0; 400]);
        let (mut sq, mut mm, mut fs) = (vec![0.0; 400], vec![0.0; 800], vec![0.0f32; 2400]);
        scan.eval_batch(
            &xs, &ys, &cs, &ss, &mut lik, &mut fit, &mut sq, &mut mm, &mut fs,
        );
        for i in 0..400 {
            let (l, ft) = scan.eval(xs[i], ys[i], cs[i], ss[i]);
            // the batch form runs in single precision (a match within about 1e-5
            // relative, eval_batch's docs), the reference in double
            assert!((lik[i] - l).abs() <= 1e-4 * l, "{i}: {} vs {l}", lik[i]);
            assert!((fit[i] - ft).abs() <= 1e-4, "{i}: {} vs {ft}", fit[i]);
        }
    }
}
