//! `augmented-mcl`: Augmented MCL (Thrun, Burgard & Fox, *Probabilistic Robotics*, table
//! 8.3) with KLD-adaptive sample counts (Fox 2003), as nav2's AMCL combines them.

use super::particles::{Cloud, CloudParams, EstimateMemo, Particle};
use super::particles::{KNOWN_START, START_SIGMA_DEG, START_SIGMA_M};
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
    bin_m: f64,
    bin_rad: f64,
    nbx: usize,
    nby: usize,
    nbt: usize,
    /// Epoch stamps of the KLD bins (a bin is occupied when it holds the current epoch).
    stamps: Vec<u32>,
    /// The resampling's guide table.
    guide: Vec<u32>,
    /// The resampling's picks (`Particles::gather_picks`) and injected poses.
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
            bin_m,
            bin_rad,
            nbx,
            nby,
            nbt,
            stamps: vec![0; nbx * nby * nbt],
            guide: Vec::with_capacity(max_n),
            picks: Vec::with_capacity(max_n),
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

    /// The KLD bound for `k` occupied bins, clamped to [min, max].
    fn kld_limit(&self, k: usize) -> usize {
        if k <= 1 {
            return self.min_n;
        }
        let k1 = (k - 1) as f64;
        let b = 2.0 / (9.0 * k1);
        let x = 1.0 - b + b.sqrt() * self.kld_z;
        let m = (k1 / (2.0 * self.kld_err) * x * x * x).ceil();
        (m as usize).clamp(self.min_n, self.max_n)
    }

    fn bin(&self, x: f64, y: f64, th: f64) -> usize {
        // clamp to the grid, then floor: for v ≥ 0 the cast truncates, which is the floor,
        // and below 0 (or NaN) both give 0; clamping first to the last bin (an integer)
        // is the same as clamping the floor, and lets the cast be the cheap one to u32
        let c = |v: f64, n: usize| v.max(0.0).min((n - 1) as f64) as u32 as usize;
        let bx = c((x + self.cloud.hx) / self.bin_m, self.nbx);
        let by = c((y + self.cloud.hy) / self.bin_m, self.nby);
        let bt = c((th + PI) / self.bin_rad, self.nbt);
        (bt * self.nby + by) * self.nbx + bx
    }

    fn resample_kld(&mut self, p_inject: f64) -> u64 {
        let n = self.cloud.p.len();
        let mut acc = 0.0;
        for i in 0..n {
            acc += self.cloud.w[i];
            self.cloud.cum[i] = acc;
        }
        let guide = Guide::build(&self.cloud.cum[..n], acc, &mut self.guide);
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamps.fill(0);
            self.epoch = 1;
        }
        let mut k = 0;
        let mut limit = self.kld_limit(k);
        let mut injected = 0;
        // the picks: an index into the set, or n + i for the i-th injected pose; the new
        // set is gathered from them afterwards, column by column
        self.picks.clear();
        self.injections.clear();
        loop {
            let (x, y, th, pick) = if p_inject > 0.0 && self.cloud.rng.uniform() < p_inject {
                injected += 1;
                let q = self.cloud.random_pose();
                self.injections.push(q);
                (q.x, q.y, q.th, n + self.injections.len() - 1)
            } else {
                let u = self.cloud.rng.uniform() * acc;
                let j = guide.first_at_least(&self.guide, &self.cloud.cum[..n], u);
                let j = j.min(n - 1);
                let p = &self.cloud.p;
                (p.x[j], p.y[j], p.th[j], j)
            };
            let b = self.bin(x, y, th);
            if self.stamps[b] != self.epoch {
                self.stamps[b] = self.epoch;
                k += 1;
                limit = self.kld_limit(k);
            }
            self.picks.push(pick as u32);
            if self.picks.len() >= self.max_n || self.picks.len() >= limit {
                break;
            }
        }
        let mut out = self.cloud.take_back();
        out.gather_picks(&self.cloud.p, &self.picks, &self.injections);
        self.cloud.swap_in(out);
        injected
    }
}

/// A guide table over cumulative weights (Chen & Asau's index search): bucket `g` of the
/// `G` equal parts of `[0, total)` holds the first index whose cumulative weight reaches
/// the bucket's start, so finding the first `j` with `cum[j] ≥ u` is a short scan from
/// there instead of a binary search. The scan corrects for the rounding of the bucket
/// computation in both directions, so the answer is exactly `partition_point(c < u)`.
#[derive(Debug, Clone, Copy)]
struct Guide {
    /// Buckets per unit of `u`.
    scale: f64,
    /// The last bucket, as a float.
    last: f64,
}

impl Guide {
    /// Fills `table` (one bucket per weight) for `cum` (non-decreasing, last = `total`).
    fn build(cum: &[f64], total: f64, table: &mut Vec<u32>) -> Guide {
        let buckets = cum.len().max(1);
        let scale = if total > 0.0 && total.is_finite() {
            buckets as f64 / total
        } else {
            0.0
        };
        table.clear();
        let mut j = 0;
        for g in 0..buckets {
            let start = g as f64 / scale;
            while j < cum.len() && cum[j] < start {
                j += 1;
            }
            table.push(j as u32);
        }
        Guide {
            scale,
            last: (buckets - 1) as f64,
        }
    }

    /// The first `j` with `cum[j] ≥ u` (`cum.len()` when there is none).
    #[inline]
    fn first_at_least(&self, table: &[u32], cum: &[f64], u: f64) -> usize {
        // clamped to the last bucket (an integer) before the cast: the floor of the clamp
        // is the clamp of the floor (as in `AugmentedMcl::bin`)
        let g = (u * self.scale).max(0.0).min(self.last) as u32 as usize;
        let mut j = (table[g] as usize).min(cum.len());
        while j > 0 && cum[j - 1] >= u {
            j -= 1;
        }
        while j < cum.len() && cum[j] < u {
            j += 1;
        }
        j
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
    //! The guide-table search must pick exactly the particle a binary search picks.
    use super::*;

    #[test]
    fn guide_table_search_is_the_binary_search() {
        let mut s = super::super::stream::Stream::new([9; 32]);
        let mut table = Vec::new();
        for case in 0..200 {
            let n = 1 + s.range(0, 300);
            // weights with zeros, ties and a few heavy ones
            let w: Vec<f64> = (0..n)
                .map(|_| match s.range(0, 4) {
                    0 => 0.0,
                    1 => 1.0 / n as f64,
                    2 => s.uniform() * 50.0,
                    _ => s.uniform(),
                })
                .collect();
            let mut acc = 0.0;
            let cum: Vec<f64> = w
                .iter()
                .map(|x| {
                    acc += x;
                    acc
                })
                .collect();
            let g = Guide::build(&cum, acc, &mut table);
            for k in 0..500 {
                let u = match k {
                    0 => 0.0,
                    1 => acc,
                    2 => cum[s.range(0, n)],
                    _ => s.uniform() * acc,
                };
                let want = cum.partition_point(|&c| c < u);
                assert_eq!(
                    g.first_at_least(&table, &cum, u),
                    want,
                    "case {case}, u {u}"
                );
            }
        }
    }
}
