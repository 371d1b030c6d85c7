//! `fieldsim compare`: every scenario × detector × localizer × seed, in parallel across
//! runs (each run single-threaded and deterministic), aggregated serially in input order.

use crate::metrics::quantile;
use crate::output::{run_dir, write_atomic};
use crate::run::{RunError, RunOutput, RunRequest, Summary, run, run_config_hash};
use crate::scenario::{ControlMode, Scenario};
use field::Params;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// The main localizers: what `compare` (and `cargo run --release`) runs when no
/// `--localizer` is given. One per family, plus the thesis's methods.
pub const DEFAULT_LOCALIZERS: &[&str] = &[
    "odometry",
    "vision",
    "ekf",
    "ukf-mht",
    "markov",
    "mcl-restarts",
    "augmented-mcl",
];

/// Seed of the bootstrap's random stream: fixed, so intervals are reproducible.
pub const BOOTSTRAP_SEED: u64 = 0x000b_0075_77a9;
/// Bootstrap resamples.
pub const BOOTSTRAP_RESAMPLES: usize = 2000;

/// A batch to run.
pub struct Batch<'a> {
    /// Scenarios, in order.
    pub scenarios: &'a [Scenario],
    /// Detector names.
    pub detectors: &'a [String],
    /// Localizer names.
    pub localizers: &'a [String],
    /// Seeds.
    pub seeds: &'a [u64],
    /// Parallel workers.
    pub jobs: usize,
    /// Output directory (`None`: write nothing).
    pub out: Option<&'a Path>,
    /// Command-line parameters per component.
    pub overrides: &'a BTreeMap<String, Params>,
    /// Run only this shard's jobs (`None`: all).
    pub shard: Option<Shard>,
    /// Reuse the summaries in `out` that have the same configuration hash instead of
    /// running them again.
    pub resume: bool,
}

/// A deterministic share of a batch's jobs: job `k` (in the batch's fixed job order)
/// belongs to shard `k % count + 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 1-based shard index.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}`: expected i/n with 1 <= i <= n, e.g. 1/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// One run's outcome in a batch.
#[derive(Debug, Clone)]
pub struct RunRecord {
    /// Scenario name.
    pub scenario: String,
    /// Detector name.
    pub detector: String,
    /// Localizer name.
    pub localizer: String,
    /// Seed.
    pub seed: u64,
    /// The summary, or the error message.
    pub result: Result<Summary, String>,
    /// The summary was loaded from the output directory (same configuration hash), not
    /// run again.
    pub reused: bool,
}

/// A unit of parallel work: one world, feeding one or more localizers.
struct Job {
    scenario: usize,
    detector: usize,
    seed: u64,
    localizers: Vec<String>,
}

/// Writes one run's directory (`summary.json` last: its presence means the run is
/// complete).
pub fn write_run(out: &Path, o: &RunOutput) -> std::io::Result<()> {
    let s = &o.summary;
    let dir = run_dir(out, &s.scenario, &s.detector, &s.localizer, s.seed);
    write_atomic(&dir.join("frames.csv"), o.frames_csv.as_bytes())?;
    write_atomic(&dir.join("detections.csv"), o.detections_csv.as_bytes())?;
    write_atomic(&dir.join("gt.tum"), o.gt_tum.as_bytes())?;
    write_atomic(&dir.join("est.tum"), o.est_tum.as_bytes())?;
    let json = serde_json::to_string_pretty(s).expect("summary serialises");
    // the summary last: its presence means the run is complete
    write_atomic(&dir.join("summary.json"), json.as_bytes())
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// A progress bar on stderr for batches of runs: runs done / total, localizer-frames per
/// second of wall time, time left. Drawn only when stderr is a terminal (indicatif hides
/// itself otherwise), so it never reaches a log, a pipe or an output file.
pub struct Progress {
    bar: indicatif::ProgressBar,
    frames: AtomicU64,
    start: Instant,
}

impl Progress {
    /// A bar for `total` runs; `0` lets each [`run_batch_with`] add its own runs.
    pub fn stderr(total: u64) -> Progress {
        Self::with_bar(indicatif::ProgressBar::new(total))
    }

    /// A bar that draws nothing (for library callers and tests).
    pub fn hidden() -> Progress {
        Self::with_bar(indicatif::ProgressBar::hidden())
    }

    fn with_bar(bar: indicatif::ProgressBar) -> Progress {
        if !bar.is_hidden() {
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:30} {pos}/{len} runs  {msg}  {elapsed} elapsed, {eta} left",
                )
                .expect("a valid template"),
            );
            bar.enable_steady_tick(Duration::from_millis(500));
        }
        Progress {
            bar,
            frames: AtomicU64::new(0),
            start: Instant::now(),
        }
    }

    /// Whether nothing is drawn (stderr is not a terminal).
    pub fn is_hidden(&self) -> bool {
        self.bar.is_hidden()
    }

    /// Runs done so far.
    pub fn done(&self) -> u64 {
        self.bar.position()
    }

    fn add_total(&self, runs: u64) {
        self.bar.inc_length(runs);
    }

    /// Counts finished runs and the localizer-frames they simulated.
    fn record(&self, records: &[RunRecord]) {
        let frames: u64 = records
            .iter()
            .filter(|r| !r.reused)
            .filter_map(|r| r.result.as_ref().ok().map(|s| s.frames))
            .sum();
        let all = self.frames.fetch_add(frames, Ordering::Relaxed) + frames;
        let wall = self.start.elapsed().as_secs_f64().max(1e-9);
        self.bar
            .set_message(format!("{:.0} frames/s", all as f64 / wall));
        self.bar.inc(records.len() as u64);
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Runs a batch; every run's record in deterministic order (scenario, detector,
/// localizer, seed), whatever the number of jobs.
pub fn run_batch(b: &Batch<'_>) -> Vec<RunRecord> {
    run_batch_with(b, &Progress::hidden(), true)
}

/// [`run_batch`], counting finished runs on `progress`; with `add_total`, the batch's
/// runs are first added to the bar's total (leave it false when the bar was made for the
/// total of several batches).
pub fn run_batch_with(b: &Batch<'_>, progress: &Progress, add_total: bool) -> Vec<RunRecord> {
    let mut jobs = Vec::new();
    for (si, sc) in b.scenarios.iter().enumerate() {
        for di in 0..b.detectors.len() {
            for &seed in b.seeds {
                match sc.control {
                    ControlMode::Scripted => jobs.push(Job {
                        scenario: si,
                        detector: di,
                        seed,
                        localizers: b.localizers.to_vec(),
                    }),
                    ControlMode::ClosedLoop => {
                        for l in b.localizers {
                            jobs.push(Job {
                                scenario: si,
                                detector: di,
                                seed,
                                localizers: vec![l.clone()],
                            });
                        }
                    }
                }
            }
        }
    }
    if let Some(sh) = b.shard {
        jobs = jobs
            .into_iter()
            .enumerate()
            .filter(|(k, _)| k % sh.count == sh.index - 1)
            .map(|(_, j)| j)
            .collect();
    }
    if add_total {
        progress.add_total(jobs.iter().map(|j| j.localizers.len() as u64).sum());
    }
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<(usize, Vec<RunRecord>)>> = Mutex::new(Vec::new());
    let workers = b.jobs.clamp(1, jobs.len().max(1));
    std::thread::scope(|scope| {
        for _ in 0..workers {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let records = run_job(b, job);
                    progress.record(&records);
                    done.lock()
                        .expect("no worker panics holding the lock")
                        .push((i, records));
                }
            });
        }
    });
    let mut done = done.into_inner().expect("workers finished");
    done.sort_by_key(|d| d.0);
    let mut records: Vec<RunRecord> = done.into_iter().flat_map(|d| d.1).collect();
    let order = |r: &RunRecord| {
        (
            b.scenarios.iter().position(|s| s.name == r.scenario),
            b.detectors.iter().position(|d| *d == r.detector),
            b.localizers.iter().position(|l| *l == r.localizer),
            r.seed,
        )
    };
    records.sort_by_key(order);
    records
}

/// The summary stored in `out` for this run, if it is complete and of the same
/// configuration.
fn stored_summary(
    out: &Path,
    sc: &Scenario,
    detector: &str,
    localizer: &str,
    seed: u64,
    overrides: &BTreeMap<String, Params>,
) -> Option<Summary> {
    let p = run_dir(out, &sc.name, detector, localizer, seed).join("summary.json");
    let s: Summary = serde_json::from_slice(&std::fs::read(p).ok()?).ok()?;
    (s.config_hash == run_config_hash(sc, detector, localizer, overrides, seed)).then_some(s)
}

fn run_job(b: &Batch<'_>, job: &Job) -> Vec<RunRecord> {
    let sc = &b.scenarios[job.scenario];
    let det = &b.detectors[job.detector];
    let record = |localizer: &str, result, reused| RunRecord {
        scenario: sc.name.clone(),
        detector: det.clone(),
        localizer: localizer.to_string(),
        seed: job.seed,
        result,
        reused,
    };
    // resume: runs whose summary is stored for the same configuration are not redone
    let mut records = Vec::new();
    let mut to_run = Vec::new();
    for l in &job.localizers {
        match b
            .out
            .filter(|_| b.resume)
            .and_then(|out| stored_summary(out, sc, det, l, job.seed, b.overrides))
        {
            Some(s) => records.push(record(l, Ok(s), true)),
            None => to_run.push(l.clone()),
        }
    }
    if to_run.is_empty() {
        return records;
    }
    let req = RunRequest {
        scenario: sc,
        detector: det,
        localizers: &to_run,
        seed: job.seed,
        overrides: b.overrides,
    };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run(&req)));
    records.extend(run_outcome(b, &to_run, outcome, &|l, r| {
        record(l, r, false)
    }));
    records
}

type Outcome = std::thread::Result<Vec<(String, Result<RunOutput, RunError>)>>;

fn run_outcome(
    b: &Batch<'_>,
    localizers: &[String],
    outcome: Outcome,
    record: &dyn Fn(&str, Result<Summary, String>) -> RunRecord,
) -> Vec<RunRecord> {
    match outcome {
        Err(p) => {
            let msg = format!("panicked: {}", panic_message(p.as_ref()));
            localizers
                .iter()
                .map(|l| record(l, Err(msg.clone())))
                .collect()
        }
        Ok(results) => results
            .into_iter()
            .map(|(l, r): (String, Result<RunOutput, RunError>)| {
                let r = match r {
                    Err(e) => Err(e.to_string()),
                    Ok(o) => match b.out.map(|out| write_run(out, &o)) {
                        Some(Err(e)) => Err(format!("writing the run directory: {e}")),
                        _ => Ok(o.summary),
                    },
                };
                record(&l, r)
            })
            .collect(),
    }
}

/// Name of the batch manifest in a compare output directory.
pub const MANIFEST: &str = "batch.json";

/// One run as the manifest lists it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ManifestRun {
    /// Scenario name.
    pub scenario: String,
    /// Detector name.
    pub detector: String,
    /// Localizer name.
    pub localizer: String,
    /// Seed.
    pub seed: u64,
    /// The run's digest, when it completed.
    pub digest: Option<String>,
    /// The error message, when it failed.
    pub error: Option<String>,
}

/// `batch.json`: what one `compare` into a directory ran, in the batch's order: what
/// `merge` needs to put shards back together in the unsharded order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Scenario names, in batch order.
    pub scenarios: Vec<String>,
    /// Detectors, in batch order.
    pub detectors: Vec<String>,
    /// Localizers, in batch order.
    pub localizers: Vec<String>,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// The shard (`i/n`) this directory holds, if any.
    pub shard: Option<String>,
    /// The runs this directory holds (completed or failed), in record order.
    pub runs: Vec<ManifestRun>,
}

impl Manifest {
    /// The manifest of a finished batch.
    pub fn new(b: &Batch<'_>, records: &[RunRecord]) -> Manifest {
        Manifest {
            scenarios: b.scenarios.iter().map(|s| s.name.clone()).collect(),
            detectors: b.detectors.to_vec(),
            localizers: b.localizers.to_vec(),
            seeds: b.seeds.to_vec(),
            shard: b.shard.map(|s| s.to_string()),
            runs: manifest_runs(records),
        }
    }

    /// Writes it as `out/batch.json`.
    pub fn write(&self, out: &Path) -> std::io::Result<()> {
        let json = serde_json::to_string_pretty(self).expect("manifest serialises");
        write_atomic(&out.join(MANIFEST), json.as_bytes())
    }
}

fn manifest_runs(records: &[RunRecord]) -> Vec<ManifestRun> {
    records
        .iter()
        .map(|r| ManifestRun {
            scenario: r.scenario.clone(),
            detector: r.detector.clone(),
            localizer: r.localizer.clone(),
            seed: r.seed,
            digest: r.result.as_ref().ok().map(|s| s.digest.clone()),
            error: r.result.as_ref().err().cloned(),
        })
        .collect()
}

/// Why shard directories cannot be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// A file could not be read or parsed.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The shards are not of one batch, or disagree about a run.
    #[error("{0}")]
    Inconsistent(String),
}

/// Combines the run directories of shard directories (each written by `compare
/// --shard i/n --out DIR`) into the records of the whole batch, in the order the
/// unsharded batch has, with the batch's manifest (its `runs` are the merged records;
/// the run directories stay in the shard directories). Runs no shard holds count as
/// failed.
pub fn merge(dirs: &[PathBuf]) -> Result<(Manifest, Vec<RunRecord>), MergeError> {
    let mut first: Option<Manifest> = None;
    // (record, digest, shard dir) per run key
    let mut found: Vec<(RunRecord, Option<String>, PathBuf)> = Vec::new();
    for d in dirs {
        let mp = d.join(MANIFEST);
        let bytes = std::fs::read(&mp).map_err(|e| MergeError::File {
            path: mp.clone(),
            message: format!("cannot read ({e}); is this a `compare --out` directory?"),
        })?;
        let m: Manifest = serde_json::from_slice(&bytes).map_err(|e| MergeError::File {
            path: mp.clone(),
            message: e.to_string(),
        })?;
        if let Some(f) = &first
            && (&f.scenarios, &f.detectors, &f.localizers, &f.seeds)
                != (&m.scenarios, &m.detectors, &m.localizers, &m.seeds)
        {
            return Err(MergeError::Inconsistent(format!(
                "{} is of another batch than {} (scenarios, detectors, localizers or seeds differ)",
                d.display(),
                dirs[0].display()
            )));
        }
        for r in &m.runs {
            let result = match (&r.digest, &r.error) {
                (Some(digest), _) => {
                    let p = run_dir(d, &r.scenario, &r.detector, &r.localizer, r.seed)
                        .join("summary.json");
                    let bytes = std::fs::read(&p).map_err(|e| MergeError::File {
                        path: p.clone(),
                        message: format!("cannot read: {e}"),
                    })?;
                    let s: Summary =
                        serde_json::from_slice(&bytes).map_err(|e| MergeError::File {
                            path: p.clone(),
                            message: e.to_string(),
                        })?;
                    if s.digest != *digest {
                        return Err(MergeError::Inconsistent(format!(
                            "{}: digest {} differs from {}'s {}",
                            p.display(),
                            s.digest,
                            mp.display(),
                            digest
                        )));
                    }
                    Ok(s)
                }
                (None, Some(e)) => Err(e.clone()),
                (None, None) => Err("no result".to_string()),
            };
            let rec = RunRecord {
                scenario: r.scenario.clone(),
                detector: r.detector.clone(),
                localizer: r.localizer.clone(),
                seed: r.seed,
                result,
                reused: true,
            };
            let same = |o: &RunRecord| {
                (&o.scenario, &o.detector, &o.localizer, o.seed)
                    == (&rec.scenario, &rec.detector, &rec.localizer, rec.seed)
            };
            if let Some((prev, prev_digest, prev_dir)) = found.iter().find(|f| same(&f.0)) {
                if prev_digest.is_some() && r.digest.is_some() && *prev_digest != r.digest {
                    return Err(MergeError::Inconsistent(format!(
                        "run {} / {} / {} / seed {} is in {} and {} with different digests",
                        prev.scenario,
                        prev.detector,
                        prev.localizer,
                        prev.seed,
                        prev_dir.display(),
                        d.display()
                    )));
                }
                continue;
            }
            found.push((rec, r.digest.clone(), d.clone()));
        }
        first.get_or_insert(m);
    }
    let Some(mut m) = first else {
        return Err(MergeError::Inconsistent("no directories to merge".into()));
    };
    // a completed copy wins over a failed one
    let mut records: Vec<RunRecord> = Vec::new();
    for sc in &m.scenarios {
        for det in &m.detectors {
            for loc in &m.localizers {
                for &seed in &m.seeds {
                    let key = |o: &RunRecord| {
                        o.scenario == *sc
                            && o.detector == *det
                            && o.localizer == *loc
                            && o.seed == seed
                    };
                    let mut copies = found.iter().filter(|f| key(&f.0));
                    let best = copies
                        .clone()
                        .find(|f| f.0.result.is_ok())
                        .or_else(|| copies.next());
                    records.push(match best {
                        Some(f) => f.0.clone(),
                        None => RunRecord {
                            scenario: sc.clone(),
                            detector: det.clone(),
                            localizer: loc.clone(),
                            seed,
                            result: Err("missing: no shard directory holds this run".into()),
                            reused: false,
                        },
                    });
                }
            }
        }
    }
    m.shard = None;
    m.runs = manifest_runs(&records);
    Ok((m, records))
}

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
    /// seeds).
    pub mirror_share: f64,
    /// Kidnaps across seeds.
    pub kidnaps: usize,
    /// Kidnaps recovered from.
    pub recovered: usize,
    /// Median recovery time, seconds.
    pub recovery_median_s: Option<f64>,
    /// Median frames per second over seeds.
    pub frames_per_s: f64,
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
        let rec: Vec<f64> = ok
            .iter()
            .flat_map(|s| s.kidnaps.iter().filter_map(|k| k.recovered_after_s))
            .collect();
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
            mirror_share: mean(&|s| s.stats.mirror_share),
            kidnaps: ok.iter().map(|s| s.kidnaps.len()).sum(),
            recovered: rec.len(),
            recovery_median_s: (!rec.is_empty()).then(|| quantile(&rec, 0.5)),
            frames_per_s: if fps.is_empty() {
                0.0
            } else {
                quantile(&fps, 0.5)
            },
        });
        i = j;
    }
    rows
}

/// The comparison as a Markdown table.
pub fn markdown(rows: &[Row]) -> String {
    let mut s = String::from(
        "| scenario | detector | localizer | seeds | pos MAE m [95% CI] | RMSE m | p95 m | θ MAE ° | lost % | mirror % | kidnaps recovered | median recovery s | frames/s | failed |\n\
         |---|---|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n",
    );
    for r in rows {
        let kid = if r.kidnaps == 0 {
            "–".to_string()
        } else {
            format!("{}/{}", r.recovered, r.kidnaps)
        };
        let med = r
            .recovery_median_s
            .map(|m| format!("{m:.1}"))
            .unwrap_or_else(|| "–".into());
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.3} [{:.3}, {:.3}] | {:.3} | {:.3} | {:.1} | {:.1} | {:.1} | {} | {} | {:.0} | {} |",
            r.scenario,
            r.detector,
            r.localizer,
            r.seeds,
            r.pos_mae_m.mean,
            r.pos_mae_m.lo,
            r.pos_mae_m.hi,
            r.pos_rmse_m,
            r.pos_p95_m,
            r.theta_mae_deg,
            100.0 * r.lost_share,
            100.0 * r.mirror_share,
            kid,
            med,
            r.frames_per_s,
            r.failed
        );
    }
    let failures: Vec<_> = rows
        .iter()
        .filter_map(|r| r.failure.as_ref().map(|f| (r, f)))
        .collect();
    if !failures.is_empty() {
        s.push_str("\nFailed runs:\n");
        for (r, f) in failures {
            let _ = writeln!(
                s,
                "- {} / {} / {}: {}",
                r.scenario, r.detector, r.localizer, f
            );
        }
    }
    s
}

/// The comparison as CSV. `frames_per_s` is the only timing column and stays last: every
/// other column is determined by the inputs, so two batches of the same configuration
/// (any `--jobs`, resumed, sharded and merged) agree on everything but that column.
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "scenario,detector,localizer,seeds,failed,pos_mae_m,pos_mae_lo_m,pos_mae_hi_m,pos_rmse_m,pos_p95_m,theta_mae_deg,lost_share,mirror_share,kidnaps,recovered,recovery_median_s,frames_per_s\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{:.1}",
            r.scenario,
            r.detector,
            r.localizer,
            r.seeds,
            r.failed,
            r.pos_mae_m.mean,
            r.pos_mae_m.lo,
            r.pos_mae_m.hi,
            r.pos_rmse_m,
            r.pos_p95_m,
            r.theta_mae_deg,
            r.lost_share,
            r.mirror_share,
            r.kidnaps,
            r.recovered,
            r.recovery_median_s
                .map(|m| format!("{m:.3}"))
                .unwrap_or_default(),
            r.frames_per_s
        );
    }
    s
}

/// Writes compare.md, compare.csv and compare.json into `out`.
pub fn write_comparison(out: &Path, rows: &[Row]) -> std::io::Result<Vec<PathBuf>> {
    let md = out.join("compare.md");
    let c = out.join("compare.csv");
    let j = out.join("compare.json");
    write_atomic(&md, markdown(rows).as_bytes())?;
    write_atomic(&c, csv(rows).as_bytes())?;
    let json = serde_json::to_string_pretty(rows).expect("rows serialise");
    write_atomic(&j, json.as_bytes())?;
    Ok(vec![md, c, j])
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
