//! Per-row statistics of a comparison: seed means, the position MAE's percentile-bootstrap
//! interval (fixed seed), kidnap recoveries, and `--versus` paired differences.

use super::batch::RunRecord;
use crate::metrics::{KidnapRecovery, quantile};
use crate::run::Summary;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

/// Seed of the bootstrap's random stream: fixed, so intervals are reproducible.
pub const BOOTSTRAP_SEED: u64 = 0x000b_0075_77a9;
/// Bootstrap resamples.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// A value with its 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    /// Mean over seeds.
    pub mean: f64,
    /// Lower bound of the 95 % percentile-bootstrap interval of the mean.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// Mean of `v` with a percentile-bootstrap 95 % interval (fixed seed).
pub fn bootstrap_mean(v: &[f64]) -> Interval {
    let n = v.len();
    let mean = if n == 0 {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / n as f64
    };
    if n < 2 {
        return Interval {
            mean,
            lo: mean,
            hi: mean,
        };
    }
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(BOOTSTRAP_SEED, "bootstrap"));
    let mut means = Vec::with_capacity(BOOTSTRAP_RESAMPLES);
    for _ in 0..BOOTSTRAP_RESAMPLES {
        let mut s = 0.0;
        for _ in 0..n {
            s += v[rng.random_range(0..n)];
        }
        means.push(s / n as f64);
    }
    Interval {
        mean,
        lo: quantile(&means, 0.025),
        hi: quantile(&means, 0.975),
    }
}

/// One row of the comparison: a scenario × detector × localizer across seeds.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Scenario.
    pub scenario: String,
    /// Detector.
    pub detector: String,
    /// Localizer.
    pub localizer: String,
    /// Seeds that completed.
    pub seeds: usize,
    /// Runs that failed.
    pub failed: usize,
    /// First failure's message.
    pub failure: Option<String>,
    /// Position MAE, metres, with its interval over seeds.
    pub pos_mae_m: Interval,
    /// Position RMSE, metres (mean over seeds).
    pub pos_rmse_m: f64,
    /// 95th percentile of the position error, metres (mean over seeds).
    pub pos_p95_m: f64,
    /// Heading MAE, degrees (mean over seeds).
    pub theta_mae_deg: f64,
    /// Share of frames with position error > 0.5 m (mean over seeds).
    pub lost_share: f64,
    /// Share of frames nearer the 180°-mirrored ground truth than the truth (mean over
    /// seeds); `None` on a field that is not point-symmetric, where no twin pose exists
    /// to confuse ([`Summary::symmetric_field`]).
    pub mirror_share: Option<f64>,
    /// Kidnaps across seeds that displaced the robot from its estimate
    /// ([`crate::metrics::displaced`]); the others are [`Row::kidnaps_not_displaced`].
    pub kidnaps: usize,
    /// Displaced kidnaps recovered from.
    pub recovered: usize,
    /// Median recovery time of the displaced kidnaps recovered from, seconds.
    pub recovery_median_s: Option<f64>,
    /// Returns from a penalty across seeds that displaced the robot from its estimate.
    pub penalty_returns: usize,
    /// Displaced penalty returns recovered from (the kidnap recovery's definition).
    pub returns_recovered: usize,
    /// Median recovery time after a displaced penalty return, seconds.
    pub return_median_s: Option<f64>,
    /// Kidnaps that put the robot where its localizer already believed it to be (a
    /// mirror kidnap of a filter settled on the twin pose): no test of recovery, so left
    /// out of [`Row::kidnaps`], [`Row::recovered`] and the recovery times.
    pub kidnaps_not_displaced: usize,
    /// Penalty returns that did not displace the robot from its estimate.
    pub returns_not_displaced: usize,
    /// Median frames per second over seeds.
    pub frames_per_s: f64,
    /// Paired differences against the `--versus` localizer (`None` without `--versus`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub versus: Option<Versus>,
}

/// The mean of paired differences `metric(X) − metric(L)` with its bootstrap interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Paired {
    /// Number of pairs (seeds, or kidnaps recovered from in both runs of a seed).
    pub pairs: usize,
    /// Mean difference with its 95 % percentile-bootstrap interval ([`bootstrap_mean`],
    /// fixed seed). Negative: X is better (lower) than L.
    pub diff: Interval,
}

/// A row's paired comparison against the reference localizer L of its scenario ×
/// detector: the same seeds paired (in scripted mode both saw the identical stream).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Versus {
    /// The reference localizer L.
    pub localizer: String,
    /// Δ position MAE, metres, per seed both completed.
    pub pos_mae_m: Option<Paired>,
    /// Δ position RMSE, metres, per seed both completed.
    pub pos_rmse_m: Option<Paired>,
    /// Δ recovery time, seconds, per kidnap (same seed, same index) both recovered from.
    pub recovery_s: Option<Paired>,
}

/// Differences `x − l` of the values with equal keys, in `x`'s order (keys are unique
/// within each side); `None` when no key is in both.
pub fn paired<K: PartialEq>(x: &[(K, f64)], l: &[(K, f64)]) -> Option<Paired> {
    let d: Vec<f64> = x
        .iter()
        .filter_map(|(k, vx)| l.iter().find(|(kl, _)| kl == k).map(|(_, vl)| vx - vl))
        .collect();
    (!d.is_empty()).then(|| Paired {
        pairs: d.len(),
        diff: bootstrap_mean(&d),
    })
}

/// Per-seed values of one row's completed runs.
fn per_seed(records: &[&RunRecord], f: &dyn Fn(&Summary) -> f64) -> Vec<((u64, usize), f64)> {
    records
        .iter()
        .filter_map(|r| r.result.as_ref().ok().map(|s| ((r.seed, 0), f(s))))
        .collect()
}

/// Recovery times keyed by (seed, kidnap index), only displaced kidnaps recovered from.
fn recoveries(records: &[&RunRecord]) -> Vec<((u64, usize), f64)> {
    records
        .iter()
        .filter_map(|r| r.result.as_ref().ok().map(|s| (r.seed, s)))
        .flat_map(|(seed, s)| {
            s.kidnaps.iter().enumerate().filter_map(move |(k, kid)| {
                kid.recovered_after_s
                    .filter(|_| kid.displaced)
                    .map(|t| ((seed, k), t))
            })
        })
        .collect()
}

/// Fills every row's [`Row::versus`] with paired differences against localizer `reference`
/// of the same scenario × detector (`--versus L`). The reference's own rows, and rows whose
/// scenario × detector has no run of it, get a [`Versus`] without pairs.
pub fn add_versus(rows: &mut [Row], records: &[RunRecord], reference: &str) {
    for row in rows.iter_mut() {
        let of = |loc: &str| -> Vec<&RunRecord> {
            records
                .iter()
                .filter(|r| {
                    r.scenario == row.scenario && r.detector == row.detector && r.localizer == loc
                })
                .collect()
        };
        let (x, l) = (of(&row.localizer), of(reference));
        let own = row.localizer == reference;
        let pair = |f: &dyn Fn(&Summary) -> f64| {
            if own {
                None
            } else {
                paired(&per_seed(&x, f), &per_seed(&l, f))
            }
        };
        row.versus = Some(Versus {
            localizer: reference.to_string(),
            pos_mae_m: pair(&|s| s.stats.pos_mae_m),
            pos_rmse_m: pair(&|s| s.stats.pos_rmse_m),
            recovery_s: if own {
                None
            } else {
                paired(&recoveries(&x), &recoveries(&l))
            },
        });
    }
}

/// Aggregates records into rows, in record order.
pub fn aggregate(records: &[RunRecord]) -> Vec<Row> {
    let mut rows: Vec<Row> = Vec::new();
    let mut i = 0;
    while i < records.len() {
        let r0 = &records[i];
        let mut j = i;
        while j < records.len()
            && records[j].scenario == r0.scenario
            && records[j].detector == r0.detector
            && records[j].localizer == r0.localizer
        {
            j += 1;
        }
        let group = &records[i..j];
        let ok: Vec<_> = group
            .iter()
            .filter_map(|r| r.result.as_ref().ok())
            .collect();
        let failure = group.iter().find_map(|r| r.result.as_ref().err().cloned());
        let mean = |f: &dyn Fn(&Summary) -> f64| {
            if ok.is_empty() {
                f64::NAN
            } else {
                ok.iter().map(|s| f(s)).sum::<f64>() / ok.len() as f64
            }
        };
        // only events that displaced the robot test a recovery
        let scored = |f: &dyn Fn(&Summary) -> &[KidnapRecovery]| -> (usize, usize, Vec<f64>) {
            let events = || ok.iter().flat_map(|s| f(s).iter());
            let displaced = events().filter(|k| k.displaced).count();
            let times = events()
                .filter(|k| k.displaced)
                .filter_map(|k| k.recovered_after_s)
                .collect();
            (displaced, events().count() - displaced, times)
        };
        let (kidnaps, kidnaps_not_displaced, rec) = scored(&|s| &s.kidnaps);
        let (returns, returns_not_displaced, ret) = scored(&|s| &s.penalty_returns);
        let fps: Vec<f64> = ok.iter().map(|s| s.frames_per_s).collect();
        rows.push(Row {
            scenario: r0.scenario.clone(),
            detector: r0.detector.clone(),
            localizer: r0.localizer.clone(),
            seeds: ok.len(),
            failed: group.len() - ok.len(),
            failure,
            pos_mae_m: bootstrap_mean(&ok.iter().map(|s| s.stats.pos_mae_m).collect::<Vec<_>>()),
            pos_rmse_m: mean(&|s| s.stats.pos_rmse_m),
            pos_p95_m: mean(&|s| s.stats.pos_p95_m),
            theta_mae_deg: mean(&|s| s.stats.theta_mae_deg),
            lost_share: mean(&|s| s.stats.lost_share),
            mirror_share: ok
                .iter()
                .all(|s| s.symmetric_field)
                .then(|| mean(&|s| s.stats.mirror_share)),
            kidnaps,
            recovered: rec.len(),
            recovery_median_s: (!rec.is_empty()).then(|| quantile(&rec, 0.5)),
            penalty_returns: returns,
            returns_recovered: ret.len(),
            return_median_s: (!ret.is_empty()).then(|| quantile(&ret, 0.5)),
            kidnaps_not_displaced,
            returns_not_displaced,
            frames_per_s: if fps.is_empty() {
                0.0
            } else {
                quantile(&fps, 0.5)
            },
            versus: None,
        });
        i = j;
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::super::tables::{csv, markdown};
    use super::super::test_support::{record, summary};
    use super::*;

    #[test]
    fn kidnaps_onto_the_estimate_are_counted_apart_from_the_recoveries() {
        // seed 1: a displaced kidnap recovered after 2 s and one onto the estimate
        // "recovered" at once; seed 2: a displaced kidnap never recovered from
        let mut a = summary(0.1, 0.2, &[Some(2.0), Some(0.033)]);
        a.kidnaps[1].displaced = false;
        let b = summary(0.1, 0.2, &[None]);
        let mut c = summary(0.1, 0.2, &[Some(1.0)]);
        c.kidnaps[0].displaced = false;
        let recs = [
            record("x", 1, Ok(a.clone())),
            record("x", 2, Ok(b)),
            record("y", 1, Ok(a)),
            record("y", 2, Ok(c)),
        ];
        let rows = aggregate(&recs);
        let x = &rows[0];
        assert_eq!((x.kidnaps, x.recovered, x.kidnaps_not_displaced), (2, 1, 1));
        assert_eq!(x.recovery_median_s, Some(2.0));
        let y = &rows[1];
        assert_eq!((y.kidnaps, y.recovered, y.kidnaps_not_displaced), (1, 1, 2));
        let md = markdown(&rows);
        assert!(md.contains("| 1/2 (+1 on its estimate) | 2.000 |"), "{md}");
        // with every kidnap onto the estimate the row still says there were kidnaps
        let mut only = summary(0.1, 0.2, &[Some(0.033)]);
        only.kidnaps[0].displaced = false;
        let md = markdown(&aggregate(&[record("z", 1, Ok(only))]));
        assert!(md.contains("| 0/0 (+1 on its estimate) | – |"), "{md}");
        let csv = csv(&rows);
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let at = |c: &str| header.iter().position(|h| *h == c).unwrap();
        let x_row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(x_row[at("kidnaps")], "2");
        assert_eq!(x_row[at("kidnaps_not_displaced")], "1");
        // the paired recovery times pair displaced kidnaps only: seed 1's first kidnap (its
        // second, onto the estimate, is in neither side)
        let mut rows = rows;
        add_versus(&mut rows, &recs, "y");
        let d = rows[0].versus.as_ref().unwrap().recovery_s.unwrap();
        assert_eq!(d.pairs, 1);
        assert!(d.diff.mean.abs() < 1e-12, "{d:?}");
    }

    #[test]
    fn paired_differences_use_only_the_keys_both_sides_have() {
        // seeds 1 and 3 pair: 0.5 − 0.3 = 0.2 and 0.2 − 0.4 = −0.2; seeds 2 and 4 do not
        let x = [(1u64, 0.5), (2, 0.7), (3, 0.2)];
        let l = [(1u64, 0.3), (3, 0.4), (4, 9.0)];
        let p = paired(&x, &l).unwrap();
        assert_eq!(p.pairs, 2);
        assert!(p.diff.mean.abs() < 1e-12, "{p:?}");
        // two differences ±0.2: resampled means are −0.2, 0 or +0.2, each extreme with
        // probability 1/4, so the 2.5 % and 97.5 % quantiles are the extremes
        assert!((p.diff.lo + 0.2).abs() < 1e-12 && (p.diff.hi - 0.2).abs() < 1e-12);
        // a constant difference has a zero-width interval at it
        let p = paired(
            &[(1u64, 1.0), (2, 2.0), (3, 3.5)],
            &[(3u64, 3.4), (1, 0.9), (2, 1.9)],
        )
        .unwrap();
        assert_eq!(p.pairs, 3);
        for v in [p.diff.mean, p.diff.lo, p.diff.hi] {
            assert!((v - 0.1).abs() < 1e-12, "{p:?}");
        }
        assert!(paired(&[(1u64, 1.0)], &[(2u64, 1.0)]).is_none());
    }

    #[test]
    fn versus_pairs_seeds_and_recoveries_and_skips_failed_runs() {
        let records = vec![
            record("l", 1, Ok(summary(0.30, 0.40, &[Some(2.0), None]))),
            record("l", 2, Ok(summary(0.50, 0.60, &[Some(1.0), Some(3.0)]))),
            record("l", 3, Ok(summary(0.10, 0.20, &[Some(1.0), Some(1.0)]))),
            record("x", 1, Ok(summary(0.20, 0.25, &[Some(1.0), Some(4.0)]))),
            record("x", 2, Ok(summary(0.30, 0.30, &[None, Some(2.0)]))),
            record("x", 3, Err("NaN".into())),
        ];
        let mut rows = aggregate(&records);
        add_versus(&mut rows, &records, "l");
        let own = rows[0].versus.as_ref().unwrap();
        assert_eq!(own.localizer, "l");
        assert!(own.pos_mae_m.is_none() && own.recovery_s.is_none());
        let v = rows[1].versus.as_ref().unwrap();
        // seeds 1 and 2 pair (seed 3 failed for x): MAE −0.1 and −0.2, RMSE −0.15, −0.3
        let mae = v.pos_mae_m.unwrap();
        assert_eq!(mae.pairs, 2);
        assert!((mae.diff.mean + 0.15).abs() < 1e-12);
        assert!((mae.diff.lo + 0.2).abs() < 1e-12 && (mae.diff.hi + 0.1).abs() < 1e-12);
        let rmse = v.pos_rmse_m.unwrap();
        assert!((rmse.diff.mean + 0.225).abs() < 1e-12);
        // kidnaps both recovered from: seed 1 #0 (1 − 2) and seed 2 #1 (2 − 3)
        let rec = v.recovery_s.unwrap();
        assert_eq!(rec.pairs, 2);
        assert!((rec.diff.mean + 1.0).abs() < 1e-12);
        let text = csv(&rows);
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        assert_eq!(header.last(), Some(&"frames_per_s"), "timing stays last");
        let x_row: Vec<&str> = text.lines().nth(2).unwrap().split(',').collect();
        assert_eq!(x_row.len(), header.len());
        let col = |name: &str| x_row[header.iter().position(|h| *h == name).unwrap()];
        assert_eq!(col("versus"), "l");
        assert_eq!(col("d_pos_mae_pairs"), "2");
        assert_eq!(col("d_pos_mae_m"), "-0.150000");
        assert_eq!(col("d_recovery_s"), "-1.000000");
        assert!(markdown(&rows).contains("| s | oracle | x | -0.150 [-0.200, -0.100] (2)"));
        // without --versus the columns are the plain ones
        assert!(!csv(&aggregate(&records)).contains("versus"));
    }

    #[test]
    fn bootstrap_interval_brackets_the_mean_and_is_reproducible() {
        let v = [0.2, 0.25, 0.3, 0.5, 0.22];
        let a = bootstrap_mean(&v);
        let b = bootstrap_mean(&v);
        assert_eq!(a, b);
        assert!(a.lo <= a.mean && a.mean <= a.hi);
        assert!(a.lo >= 0.2 && a.hi <= 0.5);
        assert!(a.hi - a.lo > 0.01);
    }

    #[test]
    fn mirror_share_is_shown_on_symmetric_fields_only_and_times_to_the_millisecond() {
        let mut sym = summary(0.1, 0.2, &[Some(1.0 / 30.0)]);
        sym.stats.mirror_share = 0.25;
        let mut asym = sym.clone();
        asym.symmetric_field = false;
        let rows = aggregate(&[record("x", 1, Ok(sym.clone()))]);
        assert_eq!(rows[0].mirror_share, Some(0.25));
        let md = markdown(&rows);
        assert!(md.contains("| 25.0 | 1/1 | 0.033 |"), "{md}");
        let rows = aggregate(&[record("x", 1, Ok(sym)), record("x", 2, Ok(asym))]);
        assert_eq!(rows[0].mirror_share, None);
        let md = markdown(&rows);
        assert!(md.contains("| – | 2/2 | 0.033 |"), "{md}");
        let csv = csv(&rows);
        let row = csv.lines().nth(1).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let at = header.iter().position(|c| *c == "mirror_share").unwrap();
        assert_eq!(row.split(',').nth(at), Some(""), "{csv}");
    }
}
