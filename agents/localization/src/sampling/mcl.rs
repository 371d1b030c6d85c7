//! `mcl`, `mcl-reinit` and `mcl-restarts`: Monte Carlo localization and the thesis's two
//! answers to wrong convergence (ch. 5.1.3).

use super::particles::{Cloud, CloudParams, EstimateMemo};
use crate::{Belief, Estimate, Localizer, LocalizerStats, RobotSetup, RobotView};
use field::params::{Int, Real};
use field::{ParamError, Percepts, Pose2};
use std::collections::VecDeque;

/// Which member of the family.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Variant {
    /// `mcl`.
    Plain,
    /// `mcl-reinit`.
    Reinit,
    /// `mcl-restarts`.
    Restarts,
}

/// Stability estimation and controlled restarts (thesis ch. 5.1.3, methods §3.6).
#[derive(Debug, Clone)]
struct Stability {
    n: usize,
    threshold_m: f64,
    min_best_fit: f64,
    radius_per_fit_m: f64,
    radius_max_m: f64,
    radius_min_m: f64,
    /// Estimates of the last `n` decided frames.
    hist: VecDeque<(f64, f64)>,
    /// Mean particle fit of the last `n` frames with percepts.
    fits: VecDeque<f64>,
    stable_run: usize,
    unstable_run: usize,
    reference: Option<(f64, f64)>,
}

/// Monte Carlo localization (`mcl`) and its restart variants (`mcl-reinit`,
/// `mcl-restarts`).
///
/// **Every step.** Predict: each particle moves by the odometry step perturbed by
/// Gaussian noise of the shared motion-noise model (the `sigma_*` keys of
/// [`field::MotionNoise`], with this family's defaults); a particle the step takes off
/// the carpet is put back on its edge (the robot cannot pass the walls). Update (frames
/// with landmark percepts only): `wᵢ ← wᵢ·p(z|xᵢ)` with the shared sensor model (product
/// over percepts), normalised (all-zero → uniform); low-variance (systematic) resampling
/// when the effective sample size `1/Σwᵢ²` falls below `resample_ess`·N. Estimate: the
/// weighted mean (circular for θ) of the heaviest 1.5 m cluster, confidence its weight.
///
/// **`mcl-reinit`.** After weighting, when the best particle *fit* (the mean over the
/// frame's percepts of quality × Gaussian match, in `[0, 1]`; see the family docs for why
/// not the product likelihood) is below `reinit_fit` (0.05, the thesis's threshold), the
/// whole population is re-drawn uniformly over the carpet: the fig. 5.9 behaviour, where
/// one bad frame throws a converged filter away. Each re-initialisation counts as a reset.
///
/// **`mcl-restarts`** (stability estimation and controlled restarts). On each frame with
/// percepts the estimate is appended to a window of the last `n` (12) estimates. Once
/// the window is full the frame is *stable* when max − min of x and of y over the window
/// are both below `stable_range_m` and the best fit is at least `reinit_fit`; otherwise
/// *unstable* (frames with a partly filled window, e.g. the n − 1 frames after a restart,
/// and frames without percepts decide nothing). Then:
/// * stable: the particles are kept and the reference ⟨x̄, ȳ⟩ = Σ wᵢ⟨xᵢ, yᵢ⟩ (normalised
///   weights, after this frame's weighting) is updated;
/// * *unstable* — unstable now after at least `n` consecutive stable frames: the
///   population is re-drawn uniformly inside the disc around the last stable reference
///   of radius r = `restart_radius_per_fit_m` · w̄ clamped to [`restart_radius_min_m`,
///   `restart_radius_max_m`] (3 m · w̄, at most 3 m), where w̄ is the mean over the last
///   n frames with percepts of the mean particle fit (every particle counted once, the
///   thesis's "average weight for all the population particles"); headings uniform;
/// * *highly unstable* — `n` consecutive unstable frames: the population is re-drawn
///   over the whole carpet (also when no stable reference exists yet);
/// * otherwise (unstable, but neither): nothing, the population gets `n` frames to settle.
///
/// Each restart clears the estimate window and counts as a reset. Resampling as `mcl`.
///
/// **Penalties** (all three, and `augmented-mcl`, `sensor-resetting`). When the robot is
/// told it is unpenalized (`RobotView::game_state` turns from `Penalized` to `Playing`:
/// a penalty with `announced = true`), the particles are re-seeded on the two spots the
/// rules allow (`field::penalty_return_spots`: the default return spot on the left and on
/// the right touchline, facing the field), half at each, spread like a known start
/// (`start_sigma_xy_m`, `start_sigma_theta_deg`); `mcl-restarts` also clears its
/// stability window and reference. This is an instruction, not the filter's own decision,
/// so it does not count as a reset. An unannounced penalty changes nothing: the return is
/// a kidnap to the filter.
///
/// Parameters: `fieldsim params NAME` lists every key with its default, range, unit
/// and meaning, from the declarations read here.
///
/// The thesis gives the variation threshold twice as 3 m (the empirical choice in ch.
/// 5.1.3 and the tuned value of ch. 7's submitted runs) and once as 2 m; 3 m is the
/// default. It does not say how the variation is measured: max − min over the window.
pub(crate) struct Mcl {
    name: &'static str,
    variant: Variant,
    cloud: Cloud,
    resample_ess: f64,
    reinit_fit: f64,
    stab: Option<Stability>,
    resets: u64,
    /// The estimate of the current particles once computed ([`EstimateMemo`]).
    memo: EstimateMemo,
}

impl Mcl {
    /// Builds the variant from the context (parameters in the struct docs).
    pub fn new(ctx: &RobotSetup<'_>, variant: Variant) -> Result<Mcl, ParamError> {
        let name = match variant {
            Variant::Plain => "mcl",
            Variant::Reinit => "mcl-reinit",
            Variant::Restarts => "mcl-restarts",
        };
        let p = ctx.params;
        let cp = CloudParams::from_params(ctx, 1000, 1_000_000)?;
        let cloud = Cloud::new(ctx, name, cp, cp.n)?;
        let resample_ess = p.real(super::RESAMPLE_ESS)?;
        let reinit_fit = if variant == Variant::Plain {
            0.0
        } else {
            p.real(Real::new(
                "reinit_fit",
                0.05,
                0.0..=1.0,
                "",
                "best particle fit below which the population is re-drawn (also the stability fit)",
            ))?
        };
        let stab = if variant == Variant::Restarts {
            let n = p.int(Int::new(
                "stable_window",
                12,
                2..=10_000,
                "frames",
                "n, the window of estimates that decides stability",
            ))? as usize;
            let radius_min_m = p.real(Real::new(
                "restart_radius_min_m",
                0.2,
                0.0..=100.0,
                "m",
                "floor of the restart radius r (not in the thesis: r = 0 would be a point)",
            ))?;
            Some(Stability {
                n,
                threshold_m: p.real(Real::new(
                    "stable_range_m",
                    3.0,
                    0.0..=100.0,
                    "m",
                    "max − min of x and of y over the window below which a frame is stable",
                ))?,
                min_best_fit: reinit_fit,
                radius_per_fit_m: p.real(Real::new(
                    "restart_radius_per_fit_m",
                    3.0,
                    0.0..=100.0,
                    "m",
                    "restart radius r per unit of mean fit w̄",
                ))?,
                radius_max_m: p.real(
                    Real::new(
                        "restart_radius_max_m",
                        3.0,
                        0.0..=100.0,
                        "m",
                        "cap of the restart radius r",
                    )
                    .at_least("restart_radius_min_m", radius_min_m),
                )?,
                radius_min_m,
                hist: VecDeque::with_capacity(n + 1),
                fits: VecDeque::with_capacity(n + 1),
                stable_run: 0,
                unstable_run: 0,
                reference: None,
            })
        } else {
            None
        };
        Ok(Mcl {
            name,
            variant,
            cloud,
            resample_ess,
            reinit_fit,
            stab,
            resets: 0,
            memo: EstimateMemo::default(),
        })
    }

    /// The stability decision of one frame with percepts; returns the estimate it was
    /// made on (of the particles after this frame's weighting).
    fn restarts_step(&mut self, best_fit: f64, mean_fit: f64) -> Option<Estimate> {
        let st = self.stab.as_mut()?;
        let est = self.cloud.estimate();
        let e = est.pose;
        st.hist.push_back((e.x, e.y));
        if st.hist.len() > st.n {
            st.hist.pop_front();
        }
        st.fits.push_back(mean_fit);
        if st.fits.len() > st.n {
            st.fits.pop_front();
        }
        if st.hist.len() < st.n {
            return Some(est); // undecided
        }
        let range = |f: fn(&(f64, f64)) -> f64| {
            let (lo, hi) = st
                .hist
                .iter()
                .map(f)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            hi - lo
        };
        let stable = range(|p| p.0) < st.threshold_m
            && range(|p| p.1) < st.threshold_m
            && best_fit >= st.min_best_fit;
        if stable {
            st.stable_run += 1;
            st.unstable_run = 0;
            st.reference = Some(self.cloud.mean_xy());
            return Some(est);
        }
        if st.stable_run >= st.n
            && let Some((cx, cy)) = st.reference
        {
            let wbar = st.fits.iter().sum::<f64>() / st.fits.len().max(1) as f64;
            let r = (st.radius_per_fit_m * wbar).clamp(st.radius_min_m, st.radius_max_m);
            self.cloud.init_disc(cx, cy, r);
            st.stable_run = 0;
            st.unstable_run = 1;
            st.hist.clear();
            self.resets += 1;
            return Some(est);
        }
        st.stable_run = 0;
        st.unstable_run += 1;
        if st.unstable_run >= st.n {
            let n = self.cloud.p.len();
            self.cloud.init_uniform(n);
            st.unstable_run = 0;
            st.hist.clear();
            self.resets += 1;
        }
        Some(est)
    }
}

impl Localizer for Mcl {
    fn name(&self) -> &'static str {
        self.name
    }

    fn observe(&mut self, view: &RobotView<'_>) {
        self.memo.clear();
        if self.cloud.observe_game(view)
            && let Some(st) = self.stab.as_mut()
        {
            st.hist.clear();
            st.fits.clear();
            st.stable_run = 0;
            st.unstable_run = 0;
            st.reference = None;
        }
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
        match self.variant {
            Variant::Plain => {}
            Variant::Reinit => {
                if wg.best_fit < self.reinit_fit {
                    let n = self.cloud.p.len();
                    self.cloud.init_uniform(n);
                    self.resets += 1;
                    return;
                }
            }
            Variant::Restarts => {
                let before = self.resets;
                let est = self.restarts_step(wg.best_fit, wg.mean_fit);
                if self.resets != before {
                    return;
                }
                // the stability decision's estimate stays the estimate unless the
                // particles are resampled now
                if !self.cloud.resample_if(self.resample_ess)
                    && let Some(e) = est
                {
                    self.memo.keep(e);
                }
                return;
            }
        }
        self.cloud.resample_if(self.resample_ess);
    }

    fn estimate(&self) -> Estimate {
        self.memo.get_or(|| self.cloud.estimate())
    }

    fn belief(&self) -> Belief {
        self.cloud.belief()
    }

    fn stats(&self) -> LocalizerStats {
        LocalizerStats {
            resets: self.resets,
        }
    }
}
