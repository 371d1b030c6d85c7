//! `augmented-mcl`: Augmented MCL (Thrun, Burgard & Fox, *Probabilistic Robotics*, table
//! 8.3) with KLD-adaptive sample counts (Fox 2003), as nav2's AMCL combines them.

use super::guide::{Guide, small_int};
use super::particles::{Cloud, CloudParams, EstimateMemo, Particle, Particles};
use super::particles::{KNOWN_START, START_SIGMA_DEG, START_SIGMA_M, floor_small};
use super::stream::uniform_of;
use crate::fastmath::vectorized;
use crate::{Belief, Estimate, Localizer, LocalizerStats, RobotSetup, RobotView};
use field::params::{Flag, Int, Real};
use field::{ParamError, Percepts, Pose2};
use std::f64::consts::PI;

/// Augmented MCL with KLD sampling.
///
/// Per frame with landmark percepts: weight by the shared sensor model; `w_avg` =
/// Σ ŵᵢ·p(z|xᵢ) with the weights before this frame (Thrun's mean likelihood; equal to it
/// right after resampling, when the weights are uniform); `w_slow += α_slow(w_avg −
/// w_slow)`, `w_fast += α_fast(w_avg − w_fast)` (both set to `w_avg` on their first
/// frame, as nav2). Then resample every such frame: each new particle is, with
/// probability `max(0, 1 − w_fast/w_slow)`, a pose drawn uniformly over the carpet
/// (an *injection*), otherwise a draw from the weighted set (multinomial by the
/// cumulative weights, since KLD sampling does not know the count in advance). Drawing
/// stops when the count reaches the KLD bound for the number k of occupied bins
/// (0.5 m × 0.5 m × 10°): `M = (k−1)/(2ε)·(1 − 2/(9(k−1)) + √(2/(9(k−1)))·z)³`, kept in
/// [`min_particles`, `max_particles`]. With `reset_averages` (nav2's behaviour), `w_slow`
/// and `w_fast` are reset to 0 after a frame with injections, so recovery injects in
/// single bursts; off by default (Thrun's algorithm), because after one burst both
/// averages restart equal and nothing more is injected until the likelihood falls again:
/// on the kidnap test that delays recovery past 10 s.
/// Frames without percepts only predict. Injected particles are counted as resets.
///
/// `z` is the upper 0.99 quantile of the standard normal, 2.326 (Fox's definition; nav2
/// plugs its `pf_z = 0.99` into the formula directly, which asks for fewer particles).
///
/// Parameters: `fieldsim params NAME` lists every key with its default, range, unit
/// and meaning, from the declarations read here.
pub(crate) struct AugmentedMcl {
    cloud: Cloud,
    min_n: usize,
    max_n: usize,
    alpha_slow: f64,
    alpha_fast: f64,
    kld_err: f64,
    kld_z: f64,
    grid: KldGrid,
    /// Epoch stamps of the KLD bins (a bin is occupied when it holds the current epoch).
    stamps: Vec<u32>,
    /// The resampling's cumulative weights between the sentinels of [`Guide::find`]
    /// (`max_particles + 4` entries).
    cum: Vec<f64>,
    /// The resampling's guide table.
    guide: Vec<u32>,
    /// The searched picks of a run of draws (`max_particles` of them; first the guide
    /// table's scratch).
    cand: Vec<u32>,
    /// The guide table's histogram.
    hist: Vec<u32>,
    /// The KLD bin of each particle of the set being resampled.
    pbin: Vec<u32>,
    /// The resampling's picks (`Particles::gather_picks`; `max_particles` of them, the
    /// first ones used) and injected poses.
    picks: Vec<u32>,
    injections: Vec<Particle>,
    epoch: u32,
    w_slow: f64,
    w_fast: f64,
    injected: u64,
    reset_averages: bool,
    /// The estimate of the current particles once computed ([`EstimateMemo`]).
    memo: EstimateMemo,
}

impl AugmentedMcl {
    /// Builds it (parameters in the struct docs).
    pub fn new(ctx: &RobotSetup<'_>) -> Result<AugmentedMcl, ParamError> {
        let p = ctx.params;
        let min_n = p.int(Int::new(
            "min_particles",
            500,
            1..=1_000_000,
            "",
            "lower bound of the sample count (nav2's default)",
        ))? as usize;
        let max_n = p.int(
            Int::new(
                "max_particles",
                2000,
                1..=1_000_000,
                "",
                "upper bound and initial sample count (nav2's default)",
            )
            .at_least("min_particles", min_n as i64),
        )? as usize;
        let cp = CloudParams {
            n: max_n,
            known_start: p.flag(KNOWN_START)?,
            start_sigma_m: p.real(START_SIGMA_M)?,
            start_sigma_rad: p.real(START_SIGMA_DEG)?.to_radians(),
        };
        let cloud = Cloud::new(ctx, "augmented-mcl", cp, max_n)?;
        let bin_m = p.real(Real::new(
            "kld_bin_m",
            0.5,
            0.01..=10.0,
            "m",
            "KLD bin size in x and y",
        ))?;
        let bin_rad = p
            .real(Real::new(
                "kld_bin_deg",
                10.0,
                0.1..=360.0,
                "deg",
                "KLD bin size in θ",
            ))?
            .to_radians();
        let nbx = ((2.0 * cloud.hx / bin_m).ceil() as usize).max(1);
        let nby = ((2.0 * cloud.hy / bin_m).ceil() as usize).max(1);
        let nbt = ((2.0 * PI / bin_rad).ceil() as usize).max(1);
        let bins = nbx.saturating_mul(nby).saturating_mul(nbt);
        if bins > u32::MAX as usize {
            // bin indices are 32-bit (`KldGrid::bin`); so many bins (16 GB of stamps)
            // could not be allocated anyway
            return Err(ParamError::OutOfRange {
                key: "kld_bin_m".to_string(),
                value: format!("{bin_m} (with kld_bin_deg {})", bin_rad.to_degrees()),
                min: "sizes giving at most 2^32 bins on this carpet".to_string(),
                max: "10".to_string(),
            });
        }
        let grid = KldGrid {
            hx: cloud.hx,
            hy: cloud.hy,
            bin_m,
            bin_rad,
            top: [(nbx - 1) as f64, (nby - 1) as f64, (nbt - 1) as f64],
            nx: nbx as f64,
            ny: nby as f64,
        };
        Ok(AugmentedMcl {
            cloud,
            min_n,
            max_n,
            alpha_slow: p.real(Real::new(
                "alpha_slow",
                0.001,
                0.0..=1.0,
                "",
                "rate of the long-term likelihood average",
            ))?,
            alpha_fast: p.real(Real::new(
                "alpha_fast",
                0.1,
                0.0..=1.0,
                "",
                "rate of the short-term likelihood average",
            ))?,
            kld_err: p.real(Real::new(
                "kld_err",
                0.05,
                1e-4..=1.0,
                "",
                "ε, the KLD error bound",
            ))?,
            kld_z: p.real(Real::new(
                "kld_z",
                2.326,
                0.0..=10.0,
                "",
                "z, the upper standard-normal quantile (2.326 = 0.99)",
            ))?,
            grid,
            stamps: vec![0; bins],
            cum: vec![0.0; max_n + 4],
            guide: Vec::with_capacity(max_n),
            pbin: Vec::with_capacity(max_n),
            cand: vec![0; max_n],
            hist: Vec::with_capacity(max_n + 1),
            picks: vec![0; max_n],
            injections: Vec::with_capacity(max_n),
            epoch: 0,
            w_slow: 0.0,
            w_fast: 0.0,
            injected: 0,
            reset_averages: p.flag(Flag::new(
                "reset_averages",
                false,
                "nav2's reset of w_slow and w_fast after a frame with injections",
            ))?,
            memo: EstimateMemo::default(),
        })
    }

    fn resample_kld(&mut self, p_inject: f64) -> u64 {
        let n = self.cloud.p.len();
        if self.cum.len() < n + 4 {
            self.cum.resize(n + 4, 0.0);
        }
        // the cumulative weights between the search's sentinels (`Guide::find`)
        let cum = &mut self.cum[..n + 4];
        cum[0] = f64::NEG_INFINITY;
        let mut acc = 0.0;
        for (c, &w) in cum[1..].iter_mut().zip(&self.cloud.w[..n]) {
            acc += w;
            *c = acc;
        }
        cum[n + 1..].fill(f64::INFINITY);
        let cum = &*cum;
        let guide = Guide::build(
            &cum[1..n + 1],
            acc,
            &mut self.guide,
            &mut self.cand,
            &mut self.hist,
        );
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamps.fill(0);
            self.epoch = 1;
        }
        // every particle's bin at once (a pick's bin is its particle's), in one vector pass
        let grid = self.grid;
        self.pbin.resize(n, 0);
        {
            let (p, pbin) = (&self.cloud.p, &mut self.pbin[..n]);
            vectorized(
                #[inline(always)]
                || grid.bins(p, pbin),
            );
        }
        if self.picks.len() < self.max_n {
            self.picks.resize(self.max_n, 0);
        }
        let bound = KldBound {
            min_n: self.min_n,
            max_n: self.max_n,
            err: self.kld_err,
            z: self.kld_z,
        };
        let mut kld = KldCount {
            stamps: &mut self.stamps,
            epoch: self.epoch,
            occupied: 0,
            limit: bound.limit(0),
            bound,
            picks: &mut self.picks,
            taken: 0,
        };
        let mut injected = 0;
        // the picks: an index into the set, or n + i for the i-th injected pose; the new
        // set is gathered from them afterwards, column by column
        self.injections.clear();
        let injections = &mut self.injections;
        let (hx, hy) = (self.cloud.hx, self.cloud.hy);
        let (table, pbin) = (&self.guide[..], &self.pbin[..n]);
        let cand = &mut self.cand[..];
        let search = |u: f64, g: usize| guide.find(table, cum, u, g).min(n - 1);
        // each pick draws, in stream order: with p_inject > 0 a uniform for the injection
        // test, then either an injected pose (three uniforms) or the uniform of a draw
        // from the set. Runs of picks take their uniforms straight from the words in the
        // stream's buffer (`Stream::pending`: the values `Stream::uniform` draws) and mark
        // what they used; a pick that might need more words than are left draws through
        // the stream itself, which refills its buffer.
        loop {
            let words = self.cloud.rng.pending();
            let mut used = 0;
            let mut stop = false;
            if p_inject > 0.0 {
                while !stop && used + 8 <= words.len() {
                    let w = &words[used..used + 8];
                    let u = |i: usize| uniform_of(w[2 * i], w[2 * i + 1]);
                    if u(0) < p_inject {
                        injected += 1;
                        let q = Cloud::pose_of_uniforms(hx, hy, u(1), u(2), u(3));
                        injections.push(q);
                        stop = kld.take(n + injections.len() - 1, grid.bin(q.x, q.y, q.th));
                        used += 8;
                    } else {
                        let u = u(1) * acc;
                        let j = search(u, guide.bucket(u));
                        stop = kld.take(j, pbin[j]);
                        used += 4;
                    }
                }
            } else {
                // the common case, one uniform per pick: first the searches of as many
                // picks as the bound asks for at least (independent of each other), then
                // the count over them, which may stop earlier (should the bound fall)
                let run = (words.len() / 2)
                    .min(kld.limit.saturating_sub(kld.taken).max(1))
                    .min(cand.len());
                let (words, cand) = (&words[..2 * run], &mut cand[..run]);
                for (c, w) in cand.iter_mut().zip(words.chunks_exact(2)) {
                    *c = search(uniform_of(w[0], w[1]) * acc, guide.bucket_of_word(w[1])) as u32;
                }
                for &j in &*cand {
                    used += 2;
                    if kld.take(j as usize, pbin[j as usize]) {
                        stop = true;
                        break;
                    }
                }
            }
            self.cloud.rng.consume(used);
            if stop {
                break;
            }
            let rng = &mut self.cloud.rng;
            let done = if p_inject > 0.0 && rng.uniform() < p_inject {
                injected += 1;
                let (a, b, c) = (rng.uniform(), rng.uniform(), rng.uniform());
                let q = Cloud::pose_of_uniforms(hx, hy, a, b, c);
                injections.push(q);
                kld.take(n + injections.len() - 1, grid.bin(q.x, q.y, q.th))
            } else {
                let u = rng.uniform() * acc;
                let j = search(u, guide.bucket(u));
                kld.take(j, pbin[j])
            };
            if done {
                break;
            }
        }
        let taken = kld.taken;
        let mut out = self.cloud.take_back();
        out.gather_picks(&self.cloud.p, &self.picks[..taken], &self.injections);
        self.cloud.swap_in(out);
        injected
    }
}

/// The count of one KLD resampling: the occupied bins (those stamped with the epoch),
/// the bound for them, and the picks so far.
struct KldCount<'a> {
    stamps: &'a mut [u32],
    epoch: u32,
    occupied: usize,
    limit: usize,
    bound: KldBound,
    picks: &'a mut [u32],
    taken: usize,
}

impl KldCount<'_> {
    /// Takes pick `pick` (in bin `b`); true when the count has reached the bound (which
    /// is at most `max_particles`, the length of `picks`).
    #[inline(always)]
    fn take(&mut self, pick: usize, b: u32) -> bool {
        let b = b as usize;
        if self.stamps[b] != self.epoch {
            self.stamps[b] = self.epoch;
            self.occupied += 1;
            self.limit = self.bound.limit(self.occupied);
        }
        self.picks[self.taken] = pick as u32;
        self.taken += 1;
        self.taken >= self.bound.max_n || self.taken >= self.limit
    }
}

/// The KLD bound of a filter (its parameters).
#[derive(Debug, Clone, Copy)]
struct KldBound {
    min_n: usize,
    max_n: usize,
    err: f64,
    z: f64,
}

impl KldBound {
    /// The KLD bound for `k` occupied bins, clamped to [min, max].
    #[inline]
    fn limit(&self, k: usize) -> usize {
        if k <= 1 {
            return self.min_n;
        }
        let k1 = (k - 1) as f64;
        let b = 2.0 / (9.0 * k1);
        let x = 1.0 - b + b.sqrt() * self.z;
        let m = (k1 / (2.0 * self.err) * x * x * x).ceil();
        (m as usize).clamp(self.min_n, self.max_n)
    }
}

/// The KLD bins over the carpet: `bin_m` × `bin_m` × `bin_rad`, column-major in x, then
/// y, then θ.
#[derive(Debug, Clone, Copy)]
struct KldGrid {
    hx: f64,
    hy: f64,
    bin_m: f64,
    bin_rad: f64,
    /// The last bin in x, y and θ.
    top: [f64; 3],
    /// Bins in x and y.
    nx: f64,
    ny: f64,
}

impl KldGrid {
    /// The bin of a pose: each coordinate's bin is the floor of its position in bins,
    /// clamped to the grid (below 0 or NaN: 0), and the index
    /// `(bt·nby + by)·nbx + bx`. All in `f64` without a float-to-integer conversion (so a
    /// loop of it vectorises): the clamp comes first (clamping to the last bin, an
    /// integer, and then flooring is flooring and then clamping), [`floor_small`] floors,
    /// and the index is an exact small integer (below 2³², checked when the grid is
    /// built) read by [`small_int`].
    #[inline(always)]
    fn bin(&self, x: f64, y: f64, th: f64) -> u32 {
        let c = |v: f64, top: f64| floor_small(v.max(0.0).min(top));
        let bx = c((x + self.hx) / self.bin_m, self.top[0]);
        let by = c((y + self.hy) / self.bin_m, self.top[1]);
        let bt = c((th + PI) / self.bin_rad, self.top[2]);
        small_int((bt * self.ny + by) * self.nx + bx)
    }

    /// [`KldGrid::bin`] of every particle of `p` into `out` (as long as `p`).
    #[inline(always)]
    fn bins(&self, p: &Particles, out: &mut [u32]) {
        let n = out.len();
        let (xs, ys, ths) = (&p.x[..n], &p.y[..n], &p.th[..n]);
        for i in 0..n {
            out[i] = self.bin(xs[i], ys[i], ths[i]);
        }
    }
}

impl Localizer for AugmentedMcl {
    fn name(&self) -> &'static str {
        "augmented-mcl"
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
        let w_avg = wg.expected_lik;
        if self.w_slow == 0.0 {
            self.w_slow = w_avg;
        } else {
            self.w_slow += self.alpha_slow * (w_avg - self.w_slow);
        }
        if self.w_fast == 0.0 {
            self.w_fast = w_avg;
        } else {
            self.w_fast += self.alpha_fast * (w_avg - self.w_fast);
        }
        let p_inject = if self.w_slow > 0.0 {
            (1.0 - self.w_fast / self.w_slow).max(0.0)
        } else {
            0.0
        };
        let injected = self.resample_kld(p_inject);
        if injected > 0 && self.reset_averages {
            self.w_slow = 0.0;
            self.w_fast = 0.0;
        }
        self.injected += injected;
    }

    fn estimate(&self) -> Estimate {
        self.memo.get_or(|| self.cloud.estimate())
    }

    fn belief(&self) -> Belief {
        self.cloud.belief()
    }

    fn stats(&self) -> LocalizerStats {
        LocalizerStats {
            resets: self.injected,
        }
    }
}

#[cfg(test)]
mod tests {
    //! The resampling (runs of draws from the stream's buffer, bins computed per particle)
    //! must be the plain one-draw-at-a-time algorithm bit for bit.
    use super::*;
    use field::{FieldMap, ParamValue, Params, Percept};

    /// The KLD resampling as first written: one pick at a time through the stream, a
    /// binary search, each pick's bin from its pose with integer casts.
    fn resample_reference(a: &mut AugmentedMcl, p_inject: f64) -> u64 {
        let c = &mut a.cloud;
        let n = c.p.len();
        let mut acc = 0.0;
        let cum: Vec<f64> = c.w[..n]
            .iter()
            .map(|w| {
                acc += w;
                acc
            })
            .collect();
        let g = a.grid;
        let bin = |x: f64, y: f64, th: f64| {
            let c = |v: f64, top: f64| v.max(0.0).min(top) as u32 as usize;
            let bx = c((x + g.hx) / g.bin_m, g.top[0]);
            let by = c((y + g.hy) / g.bin_m, g.top[1]);
            let bt = c((th + PI) / g.bin_rad, g.top[2]);
            (bt * g.ny as usize + by) * g.nx as usize + bx
        };
        let bound = KldBound {
            min_n: a.min_n,
            max_n: a.max_n,
            err: a.kld_err,
            z: a.kld_z,
        };
        let mut seen = std::collections::BTreeSet::new();
        let (mut picks, mut extra) = (Vec::new(), Vec::new());
        let mut injected = 0;
        loop {
            let (q, pick) = if p_inject > 0.0 && c.rng.uniform() < p_inject {
                injected += 1;
                let q = c.random_pose();
                extra.push(q);
                (q, n + extra.len() - 1)
            } else {
                let u = c.rng.uniform() * acc;
                let j = cum.partition_point(|&v| v < u).min(n - 1);
                let q = Particle {
                    x: c.p.x[j],
                    y: c.p.y[j],
                    th: c.p.th[j],
                    c: c.p.c[j],
                    s: c.p.s[j],
                };
                (q, j)
            };
            seen.insert(bin(q.x, q.y, q.th));
            picks.push(pick as u32);
            if picks.len() >= bound.limit(seen.len()) {
                break;
            }
        }
        let mut out = c.take_back();
        out.gather_picks(&c.p, &picks, &extra);
        c.swap_in(out);
        injected
    }

    #[test]
    fn resampling_is_the_one_draw_at_a_time_algorithm() {
        let f = FieldMap::four_legged_2007();
        let lm = f.landmarks();
        let start = Pose2::new(0.5, 0.0, PI);
        for (min_n, max_n) in [(500, 2000), (37, 301), (1, 64)] {
            let mut params = Params::new();
            params.set("known_start", ParamValue::Bool(true));
            params.set("min_particles", ParamValue::Int(min_n));
            params.set("max_particles", ParamValue::Int(max_n));
            let ctx = RobotSetup {
                field: &f,
                landmarks: &lm,
                camera: robot::example_camera(),
                frame_rate_hz: 30.0,
                start: Some(start),
                seed: robot::RobotSeed::from_root(5),
                params: &params,
            };
            let (mut a, mut b) = (
                AugmentedMcl::new(&ctx).unwrap(),
                AugmentedMcl::new(&ctx).unwrap(),
            );
            let mut truth = start;
            for k in 0..120 {
                let odo = Pose2::new(0.02, 0.0, 0.01);
                truth = truth.compose(&odo);
                let mut ps = Percepts::default();
                for l in &lm {
                    let (r, br) = truth.range_bearing_to(l.position);
                    if br.abs() < 1.2 {
                        ps.items
                            .push(Percept::of_landmark(l, r * 1.03, br + 0.02, true));
                    }
                }
                a.cloud.predict(&odo);
                b.cloud.predict(&odo);
                if a.cloud.weigh(&ps).is_none() {
                    continue;
                }
                b.cloud.weigh(&ps);
                // no injections, rare ones, many (every path of the runs, and the words
                // left at the end of the buffer)
                let p_inject = [0.0, 0.0, 0.02, 0.4, 1.0][k % 5];
                let (ia, ib) = (
                    a.resample_kld(p_inject),
                    resample_reference(&mut b, p_inject),
                );
                assert_eq!(ia, ib, "{min_n}..{max_n}, frame {k}: injections");
                for (ca, cb) in [
                    (&a.cloud.p.x, &b.cloud.p.x),
                    (&a.cloud.p.y, &b.cloud.p.y),
                    (&a.cloud.p.th, &b.cloud.p.th),
                    (&a.cloud.p.c, &b.cloud.p.c),
                    (&a.cloud.p.s, &b.cloud.p.s),
                ] {
                    assert_eq!(ca.len(), cb.len(), "{min_n}..{max_n}, frame {k}: count");
                    assert!(
                        ca.iter().zip(cb).all(|(x, y)| x.to_bits() == y.to_bits()),
                        "{min_n}..{max_n}, frame {k}: particles"
                    );
                }
                assert_eq!(
                    a.cloud.rng.uniform().to_bits(),
                    b.cloud.rng.uniform().to_bits(),
                    "{min_n}..{max_n}, frame {k}: the stream's position"
                );
            }
        }
    }

    #[test]
    fn a_pose_s_bin_is_the_integer_cast_formula() {
        let f = FieldMap::four_legged_2007();
        let lm = f.landmarks();
        let params = Params::new();
        let ctx = RobotSetup {
            field: &f,
            landmarks: &lm,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: None,
            seed: robot::RobotSeed::from_root(5),
            params: &params,
        };
        let g = AugmentedMcl::new(&ctx).unwrap().grid;
        let want = |x: f64, y: f64, th: f64| {
            let c = |v: f64, top: f64| v.max(0.0).min(top) as u32 as usize;
            let bx = c((x + g.hx) / g.bin_m, g.top[0]);
            let by = c((y + g.hy) / g.bin_m, g.top[1]);
            let bt = c((th + PI) / g.bin_rad, g.top[2]);
            (bt * g.ny as usize + by) * g.nx as usize + bx
        };
        let mut s = super::super::stream::Stream::new([4; 32]);
        let specials = [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -g.hx,
            g.hx,
            -PI,
            PI,
            0.5,
            -0.5,
            1e300,
            -1e300,
        ];
        for k in 0..20_000 {
            let mut v = || match s.range(0, 3) {
                0 => specials[s.range(0, specials.len())],
                // bin edges and their neighbours
                1 => (s.range(0, 40) as f64 * 0.5 - g.hx) + [0.0, 1e-16, -1e-16][s.range(0, 3)],
                _ => (s.uniform() * 2.0 - 1.0) * 4.0,
            };
            let (x, y, th) = (v(), v(), v());
            assert_eq!(
                g.bin(x, y, th) as usize,
                want(x, y, th),
                "case {k}: {x} {y} {th}"
            );
        }
    }
}
