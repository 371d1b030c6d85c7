//! `fieldsim compare`: every scenario × detector × localizer × seed, in parallel across
//! runs (each run single-threaded and deterministic), aggregated serially in input order.

use crate::detections::{CLASSES, DetectionStats};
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

/// The detector `compare` (and `cargo run --release`) uses when no `--detector` is given:
/// the best real detector over the suite (docs/experiments.md, "Every registered localizer
/// on the whole suite"), run with [`DEFAULT_CALIBRATION`].
pub const DEFAULT_DETECTOR: &str = "scanlines";
/// The filter calibration of [`DEFAULT_DETECTOR`] when neither `--detector` nor
/// `--calibration` is given: automatic (identical to static filters under the nominal
/// light, and it keeps the colours when the light changes).
pub const DEFAULT_CALIBRATION: &str = "auto";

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
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        if let Some(run) = forced_failure(&sc.name, det, &to_run, job.seed) {
            panic!("{FAIL_RUN_ENV} forced run {run} to fail");
        }
        run(&req)
    }));
    records.extend(run_outcome(b, &to_run, outcome, &|l, r| {
        record(l, r, false)
    }));
    records
}

/// Test hook: an environment variable naming one run, `scenario/detector/localizer/seed`,
/// whose job then panics inside the batch (all localizers of that job fail with the
/// panic's message; in a closed-loop scenario a job is that one run). Lets the end-to-end
/// tests check that a failed run is reported while the rest of the batch completes.
pub const FAIL_RUN_ENV: &str = "FIELDSIM_FAIL_RUN";

fn forced_failure(
    scenario: &str,
    detector: &str,
    localizers: &[String],
    seed: u64,
) -> Option<String> {
    let want = std::env::var(FAIL_RUN_ENV).ok()?;
    localizers
        .iter()
        .map(|l| format!("{scenario}/{detector}/{l}/{seed}"))
        .find(|r| *r == want)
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

/// Recovery times keyed by (seed, kidnap index), only kidnaps recovered from.
fn recoveries(records: &[&RunRecord]) -> Vec<((u64, usize), f64)> {
    records
        .iter()
        .filter_map(|r| r.result.as_ref().ok().map(|s| (r.seed, s)))
        .flat_map(|(seed, s)| {
            s.kidnaps
                .iter()
                .enumerate()
                .filter_map(move |(k, kid)| kid.recovered_after_s.map(|t| ((seed, k), t)))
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
            versus: None,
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
    if let Some(reference) = rows
        .iter()
        .find_map(|r| r.versus.as_ref().map(|v| &v.localizer))
    {
        let _ = write!(
            s,
            "\nPaired differences against `{reference}` (X − {reference}, same seeds; negative: X is better), mean [95% CI] (pairs):\n\n\
             | scenario | detector | localizer | Δ pos MAE m | Δ RMSE m | Δ recovery s |\n\
             |---|---|---|---|---|---|\n"
        );
        let cell = |p: &Option<Paired>| match p {
            Some(p) => format!(
                "{:+.3} [{:+.3}, {:+.3}] ({})",
                p.diff.mean, p.diff.lo, p.diff.hi, p.pairs
            ),
            None => "–".to_string(),
        };
        for r in rows {
            let Some(v) = &r.versus else { continue };
            if r.localizer == v.localizer {
                continue;
            }
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} |",
                r.scenario,
                r.detector,
                r.localizer,
                cell(&v.pos_mae_m),
                cell(&v.pos_rmse_m),
                cell(&v.recovery_s)
            );
        }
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
///
/// With `--versus L` (any row has [`Row::versus`]), the paired columns [`VERSUS_COLUMNS`]
/// come between `recovery_median_s` and `frames_per_s`: `versus` (L), then per metric
/// the number of pairs, the mean difference and its interval (empty for L's own rows and
/// where nothing pairs).
pub fn csv(rows: &[Row]) -> String {
    let with_versus = rows.iter().any(|r| r.versus.is_some());
    let mut s = String::from(
        "scenario,detector,localizer,seeds,failed,pos_mae_m,pos_mae_lo_m,pos_mae_hi_m,pos_rmse_m,pos_p95_m,theta_mae_deg,lost_share,mirror_share,kidnaps,recovered,recovery_median_s,",
    );
    if with_versus {
        s.push_str(VERSUS_COLUMNS);
        s.push(',');
    }
    s.push_str("frames_per_s\n");
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},",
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
        );
        if with_versus {
            match &r.versus {
                Some(v) => {
                    s.push_str(&v.localizer);
                    for p in [&v.pos_mae_m, &v.pos_rmse_m, &v.recovery_s] {
                        match p {
                            Some(p) => {
                                let _ = write!(
                                    s,
                                    ",{},{:.6},{:.6},{:.6}",
                                    p.pairs, p.diff.mean, p.diff.lo, p.diff.hi
                                );
                            }
                            None => s.push_str(",0,,,"),
                        }
                    }
                }
                None => s.push_str(",0,,,,0,,,,0,,,"),
            }
            s.push(',');
        }
        let _ = writeln!(s, "{:.1}", r.frames_per_s);
    }
    s
}

/// The `--versus` columns of `compare.csv`, in order.
pub const VERSUS_COLUMNS: &str = "versus,d_pos_mae_pairs,d_pos_mae_m,d_pos_mae_lo_m,d_pos_mae_hi_m,d_pos_rmse_pairs,d_pos_rmse_m,d_pos_rmse_lo_m,d_pos_rmse_hi_m,d_recovery_pairs,d_recovery_s,d_recovery_lo_s,d_recovery_hi_s";

/// Writes compare.md, compare.csv and compare.json into `out`.
pub fn write_comparison(out: &Path, rows: &[Row]) -> std::io::Result<Vec<PathBuf>> {
    write_comparison_with(out, rows, None)
}

/// [`write_comparison`], and with detection rows also `compare-detections.csv` and
/// `compare-detections.json`, and their table in `compare.md` after the localizers'.
pub fn write_comparison_with(
    out: &Path,
    rows: &[Row],
    detections: Option<&[DetectionRow]>,
) -> std::io::Result<Vec<PathBuf>> {
    let md = out.join("compare.md");
    let c = out.join("compare.csv");
    let j = out.join("compare.json");
    write_atomic(&md, full_markdown(rows, detections).as_bytes())?;
    write_atomic(&c, csv(rows).as_bytes())?;
    let json = serde_json::to_string_pretty(rows).expect("rows serialise");
    write_atomic(&j, json.as_bytes())?;
    let mut files = vec![md, c, j];
    if let Some(d) = detections {
        let dc = out.join("compare-detections.csv");
        let dj = out.join("compare-detections.json");
        write_atomic(&dc, detections_csv(d).as_bytes())?;
        let json = serde_json::to_string_pretty(d).expect("rows serialise");
        write_atomic(&dj, json.as_bytes())?;
        files.extend([dc, dj]);
    }
    Ok(files)
}

/// `compare.md`: the localizers' table, then (with detection rows) the detections table.
pub fn full_markdown(rows: &[Row], detections: Option<&[DetectionRow]>) -> String {
    let mut s = markdown(rows);
    if let Some(d) = detections {
        s.push('\n');
        s.push_str(&detections_markdown(d));
    }
    s
}

/// One row of the detections table: a scenario × detector × object class, pooled over
/// the batch's detection streams (in scripted mode one per seed, since all localizers of
/// a seed see the same detections; in closed-loop mode one per run).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DetectionRow {
    /// Scenario.
    pub scenario: String,
    /// Detector.
    pub detector: String,
    /// Object class: goal, post, beacon, ball.
    pub class: String,
    /// Detection streams pooled.
    pub streams: usize,
    /// Detections of the class.
    pub detections: u64,
    /// Detections matched to an object of which something was visible.
    pub hits: u64,
    /// Detections matched to nothing visible.
    pub false_positives: u64,
    /// Mean |estimated − true distance| over the hits, metres.
    pub dist_mae_m: Option<f64>,
    /// Share of the hits with distance error under 100, 75, 50 and 30 cm.
    pub under_share: [Option<f64>; 4],
    /// Hits with fitness above 0, 0.25, 0.5 and 0.75.
    pub fit_hits: [u64; 4],
    /// Distance MAE of those subsets, metres.
    pub fit_mae_m: [Option<f64>; 4],
    /// Object-frames with at least [`crate::detections::VISIBLE_MIN`] of the object
    /// visible.
    pub visible: u64,
    /// Of those, the ones detected.
    pub detected: u64,
    /// `detected / visible`.
    pub detection_rate: Option<f64>,
}

fn ratio(a: f64, b: u64) -> Option<f64> {
    (b > 0).then(|| a / b as f64)
}

/// Pools the records' detection statistics per scenario × detector × class, in record
/// order. Scripted runs of one scenario, detector and seed share one detection stream:
/// only the first completed one counts. Classes with neither detections nor visible
/// objects are left out.
pub fn detection_rows(records: &[RunRecord]) -> Vec<DetectionRow> {
    let mut groups: Vec<(&str, &str, usize, DetectionStats, Vec<u64>)> = Vec::new();
    for r in records {
        let Ok(s) = &r.result else { continue };
        let g = match groups
            .iter_mut()
            .position(|g| g.0 == r.scenario && g.1 == r.detector)
        {
            Some(i) => &mut groups[i],
            None => {
                groups.push((
                    &r.scenario,
                    &r.detector,
                    0,
                    DetectionStats::default(),
                    Vec::new(),
                ));
                groups.last_mut().expect("just pushed")
            }
        };
        if s.control == "scripted" {
            if g.4.contains(&r.seed) {
                continue;
            }
            g.4.push(r.seed);
        }
        g.2 += 1;
        g.3.add(&s.detections);
    }
    let mut rows = Vec::new();
    for (scenario, detector, streams, stats, _) in groups {
        for class in CLASSES {
            let c = stats.class(class).expect("a known class");
            if c.detections == 0 && c.visible == 0 {
                continue;
            }
            rows.push(DetectionRow {
                scenario: scenario.to_string(),
                detector: detector.to_string(),
                class: class.to_string(),
                streams,
                detections: c.detections,
                hits: c.hits,
                false_positives: c.false_positives,
                dist_mae_m: ratio(c.abs_err_sum_m, c.hits),
                under_share: c.under.map(|u| ratio(u as f64, c.hits)),
                fit_hits: c.fit_hits,
                fit_mae_m: [0, 1, 2, 3].map(|k| ratio(c.fit_abs_err_sum_m[k], c.fit_hits[k])),
                visible: c.visible,
                detected: c.detected,
                detection_rate: ratio(c.detected as f64, c.visible),
            });
        }
    }
    rows
}

/// The detections table in Markdown.
pub fn detections_markdown(rows: &[DetectionRow]) -> String {
    let mut s = String::from(
        "Detections per detector (distance errors of the hits; detection rate against ground-truth visibility ≥ 50 %):\n\n\
         | scenario | detector | class | detections | dist MAE m | < 100 / 75 / 50 / 30 cm % | MAE m at fitness > 0 / .25 / .5 / .75 | detected / visible | false pos. |\n\
         |---|---|---|---:|---:|---|---|---:|---:|\n",
    );
    let m = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{v:.3}"));
    let pct = |v: Option<f64>| v.map_or("–".to_string(), |v| format!("{:.0}", 100.0 * v));
    for r in rows {
        let rate = r.detection_rate.map_or("–".to_string(), |v| {
            format!("{:.0} % ({}/{})", 100.0 * v, r.detected, r.visible)
        });
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.scenario,
            r.detector,
            r.class,
            r.detections,
            m(r.dist_mae_m),
            r.under_share.map(pct).join(" / "),
            r.fit_mae_m.map(m).join(" / "),
            rate,
            r.false_positives
        );
    }
    s
}

/// `compare-detections.csv`: one row per scenario × detector × class; empty cells where a
/// ratio has no denominator. Every column is determined by the inputs (no timing).
pub fn detections_csv(rows: &[DetectionRow]) -> String {
    let mut s = String::from(
        "scenario,detector,class,streams,detections,hits,false_positives,dist_mae_m,under_100cm,under_75cm,under_50cm,under_30cm,fit_above_0_hits,fit_above_0_mae_m,fit_above_025_hits,fit_above_025_mae_m,fit_above_05_hits,fit_above_05_mae_m,fit_above_075_hits,fit_above_075_mae_m,visible,detected,detection_rate\n",
    );
    let f = |v: Option<f64>| v.map(|v| format!("{v:.6}")).unwrap_or_default();
    for r in rows {
        let _ = write!(
            s,
            "{},{},{},{},{},{},{},{}",
            r.scenario,
            r.detector,
            r.class,
            r.streams,
            r.detections,
            r.hits,
            r.false_positives,
            f(r.dist_mae_m)
        );
        for u in r.under_share {
            let _ = write!(s, ",{}", f(u));
        }
        for k in 0..4 {
            let _ = write!(s, ",{},{}", r.fit_hits[k], f(r.fit_mae_m[k]));
        }
        let _ = writeln!(s, ",{},{},{}", r.visible, r.detected, f(r.detection_rate));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{ErrorStats, KidnapRecovery};

    fn summary(mae: f64, rmse: f64, recovered: &[Option<f64>]) -> Summary {
        Summary {
            scenario: "s".into(),
            localizer: "x".into(),
            detector: "oracle".into(),
            seed: 1,
            control: "scripted".into(),
            frames: 10,
            stats: ErrorStats {
                pos_mae_m: mae,
                pos_std_m: 0.0,
                pos_rmse_m: rmse,
                pos_p95_m: 0.0,
                theta_mae_deg: 0.0,
                theta_std_deg: 0.0,
                lost_share: 0.0,
                mirror_share: 0.0,
            },
            kidnaps: recovered
                .iter()
                .map(|r| KidnapRecovery {
                    at_s: 1.0,
                    recovered_after_s: *r,
                })
                .collect(),
            detections: Default::default(),
            resets: 0,
            false_resets: None,
            frames_per_s: 100.0,
            real_time_factor: 1.0,
            digest: String::new(),
            config_hash: String::new(),
            fieldsim_version: String::new(),
        }
    }

    fn record(localizer: &str, seed: u64, result: Result<Summary, String>) -> RunRecord {
        RunRecord {
            scenario: "s".into(),
            detector: "oracle".into(),
            localizer: localizer.into(),
            seed,
            result,
            reused: false,
        }
    }

    #[test]
    fn detection_rows_pool_one_stream_per_scripted_seed() {
        let mut st = DetectionStats::default();
        st.goal.detections = 3;
        st.goal.hits = 2;
        st.goal.false_positives = 1;
        st.goal.abs_err_sum_m = 0.6;
        st.goal.under = [2, 2, 1, 0];
        st.goal.fit_hits = [2, 1, 1, 0];
        st.goal.fit_abs_err_sum_m = [0.6, 0.1, 0.1, 0.0];
        st.goal.visible = 4;
        st.goal.detected = 2;
        let with = |loc: &str, seed: u64, control: &str| {
            let mut s = summary(0.1, 0.1, &[]);
            s.detections = st;
            s.control = control.into();
            record(loc, seed, Ok(s))
        };
        // scripted: two localizers of seed 1 share one stream, seed 2 is another
        let records = vec![
            with("x", 1, "scripted"),
            with("x", 2, "scripted"),
            with("y", 1, "scripted"),
            with("y", 2, "scripted"),
            record("z", 3, Err("failed".into())),
        ];
        let rows = detection_rows(&records);
        assert_eq!(
            rows.len(),
            1,
            "only the goal class has detections: {rows:?}"
        );
        let r = &rows[0];
        assert_eq!((r.class.as_str(), r.streams), ("goal", 2));
        assert_eq!((r.detections, r.hits, r.false_positives), (6, 4, 2));
        assert!((r.dist_mae_m.unwrap() - 0.3).abs() < 1e-12);
        assert_eq!(r.under_share, [Some(1.0), Some(1.0), Some(0.5), Some(0.0)]);
        assert_eq!(r.fit_hits, [4, 2, 2, 0]);
        assert!((r.fit_mae_m[1].unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(r.fit_mae_m[3], None);
        assert_eq!(r.detection_rate, Some(0.5));
        // closed-loop: every run is its own stream
        let rows = detection_rows(&[with("x", 1, "closed-loop"), with("y", 1, "closed-loop")]);
        assert_eq!((rows[0].streams, rows[0].visible), (2, 8));
        let text = detections_csv(&rows);
        assert!(
            text.lines().nth(1).unwrap().starts_with(
                "s,oracle,goal,2,6,4,2,0.300000,1.000000,1.000000,0.500000,0.000000,4,0.300000,2,0.100000,2,0.100000,0,,8,4,0.500000"
            ),
            "{text}"
        );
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
}
