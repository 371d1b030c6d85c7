//! Running a batch: the fixed job order (scripted scenarios: one world per scenario ×
//! detector × seed feeding every localizer; closed loop: one per localizer too), sharding,
//! resuming from stored summaries, workers over the jobs, a panicking run turned into a
//! failed record, and writing each run's directory.

use super::progress::Progress;
use crate::output::{run_dir, write_atomic};
use crate::run::{
    Deferred, PendingCommit, RunError, RunOutput, RunRequest, Summary, panic_message,
    run_config_hash,
};
use crate::scenario::{ControlMode, Scenario};
use field::Params;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// What a batch runs one job with: each localizer of the request's summary (or error),
/// in request order, its run directory under `out` written (when `out` is given). The
/// shipped binary runs the simulator ([`Simulator`]); tests inject their own, e.g. one
/// that fails a chosen run, to check how failures are reported.
pub trait Runner: Sync {
    /// Runs one job (one world feeding `req.localizers`), writing each run's directory
    /// under `out`. A panic fails every localizer of the job with the panic's message; the
    /// rest of the batch goes on.
    fn run(
        &self,
        req: &RunRequest<'_>,
        out: Option<&Path>,
    ) -> Vec<(String, Result<Summary, RunError>)>;

    /// [`Runner::run`] that may leave each written run's last step, its
    /// [`PendingCommit`] (syncing the logs, renaming them into place, `summary.json`), to
    /// the batch, which applies it on a thread of its own. By default the runs are
    /// committed by [`Runner::run`] itself (no pending commit).
    fn run_deferred(&self, req: &RunRequest<'_>, out: Option<&Path>) -> Vec<(String, Deferred)> {
        self.run(req, out)
            .into_iter()
            .map(|(name, r)| (name, r.map(|s| (s, None))))
            .collect()
    }
}

/// The simulator: [`crate::run::run_into`] (the logs streamed to disk as the run goes).
#[derive(Debug, Clone, Copy, Default)]
pub struct Simulator;

impl Runner for Simulator {
    fn run(
        &self,
        req: &RunRequest<'_>,
        out: Option<&Path>,
    ) -> Vec<(String, Result<Summary, RunError>)> {
        crate::run::run_into(req, out)
    }

    fn run_deferred(&self, req: &RunRequest<'_>, out: Option<&Path>) -> Vec<(String, Deferred)> {
        crate::run::run_into_deferred(req, out)
    }
}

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
    /// What runs each job ([`Simulator`] but in tests).
    pub runner: &'a dyn Runner,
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
    /// Why a stored run of the same configuration was run again instead of reused (a
    /// file of it missing, `frames.csv` not of the recorded digest); `None` otherwise.
    pub rerun: Option<String>,
}

/// The most seeds of one batch (`--seeds N`, a baseline case's or digest set's `seeds`).
pub const MAX_SEEDS: u64 = 100_000;
/// The most parallel workers (`--jobs N`).
pub const MAX_JOBS: usize = 1024;
/// The most runs of one batch (after `--shard`): every run's record is kept until the
/// batch is aggregated (measured: about 6 kB of peak memory per run with the tables and
/// files, so at most about 600 MB), so this bounds a batch's memory. A larger batch is
/// split with `--shard I/N` and put together with `fieldsim merge`.
pub const MAX_RUNS: u64 = 100_000;

/// A batch that is too large or has no workers: what is wrong and what is allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BatchError {
    /// `--jobs` out of range.
    #[error("--jobs {0}: allowed 1 ..= {MAX_JOBS} parallel runs")]
    Jobs(usize),
    /// Too many seeds.
    #[error("{0} seeds: allowed 1 ..= {MAX_SEEDS} seeds in one batch")]
    Seeds(u64),
    /// Too many runs in all (a `check` of many cases or digest sets).
    #[error("{0} runs: allowed at most {MAX_RUNS} in one check")]
    Total(u64),
    /// Too many runs.
    #[error(
        "{scenarios} scenarios × {detectors} detectors × {localizers} localizers × {seeds} seeds{shard} = {runs} runs: allowed at most {MAX_RUNS} in one batch; split it with --shard I/N (N >= {min_shards}) and combine the shards with fieldsim merge"
    )]
    Runs {
        /// Scenarios.
        scenarios: usize,
        /// Detectors.
        detectors: usize,
        /// Localizers.
        localizers: usize,
        /// Seeds.
        seeds: usize,
        /// ` in shard i/n`, or empty.
        shard: String,
        /// Runs of the batch (of its shard).
        runs: u64,
        /// The fewest shards that would do.
        min_shards: u64,
    },
}

/// Checks a seed count against [`MAX_SEEDS`] (and that there is one).
pub fn check_seed_count(n: u64) -> Result<(), BatchError> {
    if (1..=MAX_SEEDS).contains(&n) {
        Ok(())
    } else {
        Err(BatchError::Seeds(n))
    }
}

/// Checks the runs of a whole check (all its batches) against [`MAX_RUNS`].
pub fn check_run_count(runs: u64) -> Result<(), BatchError> {
    if runs <= MAX_RUNS {
        Ok(())
    } else {
        Err(BatchError::Total(runs))
    }
}

/// Checks `--jobs` against `1 ..= MAX_JOBS`.
pub fn check_jobs(jobs: usize) -> Result<(), BatchError> {
    if (1..=MAX_JOBS).contains(&jobs) {
        Ok(())
    } else {
        Err(BatchError::Jobs(jobs))
    }
}

impl Batch<'_> {
    /// Checks the batch's size before anything runs: workers, seeds, and the runs of its
    /// shard against [`MAX_RUNS`].
    pub fn validate(&self) -> Result<(), BatchError> {
        check_jobs(self.jobs)?;
        check_seed_count(self.seeds.len() as u64)?;
        let runs = self.job_list().runs();
        if runs > MAX_RUNS {
            let whole = JobList::new(self, None).runs();
            return Err(BatchError::Runs {
                scenarios: self.scenarios.len(),
                detectors: self.detectors.len(),
                localizers: self.localizers.len(),
                seeds: self.seeds.len(),
                shard: self
                    .shard
                    .map(|s| format!(" in shard {s}"))
                    .unwrap_or_default(),
                runs,
                min_shards: whole.div_ceil(MAX_RUNS),
            });
        }
        Ok(())
    }

    /// The runs this batch (its shard) does.
    pub fn runs(&self) -> u64 {
        self.job_list().runs()
    }

    fn job_list(&self) -> JobList<'_> {
        JobList::new(self, self.shard)
    }
}

/// A unit of parallel work: one world, feeding one or more localizers.
struct Job<'a> {
    scenario: usize,
    detector: usize,
    seed: u64,
    localizers: &'a [String],
}

/// The batch's jobs in their fixed order, computed from an index rather than listed, so
/// a batch takes memory for the jobs in progress only, whatever its size: per scenario,
/// detector-major, then seed, then (closed loop: one job per localizer) localizer. With a
/// shard, only the jobs whose global index is `index − 1` modulo `count`.
struct JobList<'a> {
    batch: &'a Batch<'a>,
    /// Global index of each scenario's first job, and the total at the end.
    starts: Vec<u64>,
    shard: Option<Shard>,
}

impl<'a> JobList<'a> {
    fn new(batch: &'a Batch<'a>, shard: Option<Shard>) -> JobList<'a> {
        let mut starts = Vec::with_capacity(batch.scenarios.len() + 1);
        let mut k = 0u64;
        for sc in batch.scenarios {
            starts.push(k);
            k += (batch.detectors.len() * batch.seeds.len() * Self::per_world(batch, sc)) as u64;
        }
        starts.push(k);
        JobList {
            batch,
            starts,
            shard,
        }
    }

    /// Jobs per scenario, detector and seed: one world for all localizers (scripted), or
    /// one per localizer (closed loop).
    fn per_world(b: &Batch<'_>, sc: &Scenario) -> usize {
        match sc.control {
            ControlMode::Scripted => 1,
            ControlMode::ClosedLoop => b.localizers.len(),
        }
    }

    /// Jobs of the whole batch (all shards).
    fn all(&self) -> u64 {
        *self.starts.last().expect("one entry at least")
    }

    /// Jobs of this shard.
    fn len(&self) -> u64 {
        match self.shard {
            None => self.all(),
            Some(sh) => {
                let first = (sh.index - 1) as u64;
                let step = sh.count as u64;
                if self.all() > first {
                    (self.all() - first).div_ceil(step)
                } else {
                    0
                }
            }
        }
    }

    /// The `i`-th job of this shard.
    fn get(&self, i: u64) -> Option<Job<'a>> {
        if i >= self.len() {
            return None;
        }
        let k = match self.shard {
            None => i,
            Some(sh) => (sh.index - 1) as u64 + i * sh.count as u64,
        };
        let si = self.starts.partition_point(|&s| s <= k) - 1;
        let sc = &self.batch.scenarios[si];
        let m = Self::per_world(self.batch, sc) as u64;
        let local = k - self.starts[si];
        let (world, li) = (local / m, (local % m) as usize);
        let seeds = self.batch.seeds.len() as u64;
        let (di, seed_i) = ((world / seeds) as usize, (world % seeds) as usize);
        let localizers = match sc.control {
            ControlMode::Scripted => self.batch.localizers,
            ControlMode::ClosedLoop => std::slice::from_ref(&self.batch.localizers[li]),
        };
        Some(Job {
            scenario: si,
            detector: di,
            seed: self.batch.seeds[seed_i],
            localizers,
        })
    }

    /// Runs of this shard: one per localizer of each of its jobs.
    fn runs(&self) -> u64 {
        (0..self.len())
            .filter_map(|i| self.get(i))
            .map(|j| j.localizers.len() as u64)
            .sum()
    }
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
    // a failed earlier attempt's message no longer applies
    match std::fs::remove_file(dir.join("error.txt")) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(e),
        _ => {}
    }
    // the summary last: its presence means the run is complete
    write_atomic(&dir.join("summary.json"), json.as_bytes())
}

/// Runs a batch; every run's record in deterministic order (scenario, detector,
/// localizer, seed), whatever the number of jobs.
pub fn run_batch(b: &Batch<'_>) -> Vec<RunRecord> {
    run_batch_with(b, &Progress::hidden(), true)
}

/// [`run_batch`], counting finished runs on `progress`; with `add_total`, the batch's
/// runs are first added to the bar's total (leave it false when the bar was made for the
/// total of several batches).
///
/// The jobs are computed from their index as workers take them (memory for the jobs in
/// progress, not for the whole batch); call [`Batch::validate`] first to bound the batch.
///
/// The workers simulate; one more thread commits the runs they finish (syncs the logs,
/// renames them into place, writes `summary.json` or `error.txt`: [`PendingCommit`]), so
/// that no worker waits for the disk. A job's runs count as done once committed, and the
/// batch returns when every run is.
pub fn run_batch_with(b: &Batch<'_>, progress: &Progress, add_total: bool) -> Vec<RunRecord> {
    let jobs = b.job_list();
    if add_total {
        progress.add_total(jobs.runs());
    }
    let next = AtomicU64::new(0);
    let done: Mutex<Vec<(u64, Vec<RunRecord>)>> = Mutex::new(Vec::new());
    let workers = b
        .jobs
        .clamp(1, jobs.len().clamp(1, MAX_JOBS as u64) as usize);
    std::thread::scope(|scope| {
        // a few finished jobs may wait for the committer; more and the workers wait
        let (tx, rx) = std::sync::mpsc::sync_channel::<(u64, FinishedJob)>(2 * workers);
        let done = &done;
        scope.spawn(move || {
            for (i, job) in rx {
                let records = job.commit(b.out);
                progress.record(&records);
                done.lock()
                    .expect("no thread panics holding the lock")
                    .push((i, records));
            }
        });
        for _ in 0..workers {
            let tx = tx.clone();
            let (next, jobs) = (&next, &jobs);
            scope.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let finished = run_job(b, &job);
                    tx.send((i, finished))
                        .expect("the committer runs until every worker is done");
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

/// The files of a run directory besides `summary.json` (which is written last).
pub const RUN_FILES: [&str; 4] = ["frames.csv", "detections.csv", "gt.tum", "est.tum"];

/// What resuming finds of one run in the output directory.
#[derive(Debug)]
enum Stored {
    /// Of the same configuration, every file there and `frames.csv` of the recorded
    /// digest: reused.
    Whole(Box<Summary>),
    /// No summary of this configuration: run.
    Absent,
    /// A summary of this configuration, but the run is damaged: run again, for this reason.
    Damaged(String),
}

/// What is stored in `out` for this run: reused only when its summary is of the same
/// configuration, every file of the run exists and `frames.csv` has the summary's digest.
fn stored_run(
    out: &Path,
    sc: &Scenario,
    detector: &str,
    localizer: &str,
    seed: u64,
    overrides: &BTreeMap<String, Params>,
) -> Stored {
    let dir = run_dir(out, &sc.name, detector, localizer, seed);
    let Ok(bytes) = std::fs::read(dir.join("summary.json")) else {
        return Stored::Absent;
    };
    let Ok(s) = serde_json::from_slice::<Summary>(&bytes) else {
        return Stored::Damaged("its summary.json is not a summary".into());
    };
    if s.config_hash != run_config_hash(sc, detector, localizer, overrides, seed) {
        return Stored::Absent;
    }
    for f in RUN_FILES {
        if !dir.join(f).is_file() {
            return Stored::Damaged(format!("its {f} is missing"));
        }
    }
    let digest = std::fs::File::open(dir.join("frames.csv")).and_then(crate::sha256::hex_of_reader);
    match digest {
        Ok(d) if d == s.digest => Stored::Whole(Box::new(s)),
        Ok(d) => Stored::Damaged(format!(
            "its frames.csv has digest {}…, not the {}… its summary.json records",
            &d[..12],
            s.digest.get(..12).unwrap_or(&s.digest)
        )),
        Err(e) => Stored::Damaged(format!("its frames.csv cannot be read: {e}")),
    }
}

/// A job's runs: their records, and the commits still to apply to some of them.
struct FinishedJob {
    records: Vec<RunRecord>,
    /// The records that were run (not reused) start here.
    first_new: usize,
    /// Record index and the commit that completes that run.
    pending: Vec<(usize, PendingCommit)>,
}

impl FinishedJob {
    /// Applies the commits (a commit that fails fails its run), then writes each failed
    /// run's `error.txt`; the records.
    fn commit(mut self, out: Option<&Path>) -> Vec<RunRecord> {
        for (k, p) in self.pending {
            if let Err(e) = p.apply() {
                self.records[k].result = Err(e.to_string());
            }
        }
        if let Some(out) = out {
            for r in &self.records[self.first_new..] {
                if let Err(msg) = &r.result {
                    // best effort: the record carries the message either way
                    let _ = write_error(out, r, msg);
                }
            }
        }
        self.records
    }
}

fn run_job(b: &Batch<'_>, job: &Job<'_>) -> FinishedJob {
    let sc = &b.scenarios[job.scenario];
    let det = &b.detectors[job.detector];
    let record = |localizer: &str, result, reused| RunRecord {
        scenario: sc.name.clone(),
        detector: det.clone(),
        localizer: localizer.to_string(),
        seed: job.seed,
        result,
        reused,
        rerun: None,
    };
    // resume: whole runs stored for the same configuration are not redone
    let mut records = Vec::new();
    let mut to_run = Vec::new();
    let mut damaged: BTreeMap<String, String> = BTreeMap::new();
    for l in job.localizers {
        let stored = match b.out.filter(|_| b.resume) {
            Some(out) => stored_run(out, sc, det, l, job.seed, b.overrides),
            None => Stored::Absent,
        };
        match stored {
            Stored::Whole(s) => records.push(record(l, Ok(*s), true)),
            Stored::Absent => to_run.push(l.clone()),
            Stored::Damaged(why) => {
                damaged.insert(l.clone(), why);
                to_run.push(l.clone());
            }
        }
    }
    if to_run.is_empty() {
        let first_new = records.len();
        return FinishedJob {
            records,
            first_new,
            pending: Vec::new(),
        };
    }
    let req = RunRequest {
        scenario: sc,
        detector: det,
        localizers: &to_run,
        seed: job.seed,
        overrides: b.overrides,
    };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        b.runner.run_deferred(&req, b.out)
    }));
    let first_new = records.len();
    let mut pending = Vec::new();
    for (l, r) in run_outcome(&to_run, outcome) {
        let r = r.map(|(summary, p)| {
            if let Some(p) = p {
                pending.push((records.len(), p));
            }
            summary
        });
        records.push(RunRecord {
            rerun: damaged.get(&l).cloned(),
            ..record(&l, r, false)
        });
    }
    FinishedJob {
        records,
        first_new,
        pending,
    }
}

/// Writes a failed run's message to `error.txt` in its run directory (with an external
/// client's last stderr lines: [`crate::external`]); a later successful run removes it.
pub fn write_error(out: &Path, r: &RunRecord, msg: &str) -> std::io::Result<()> {
    let dir = run_dir(out, &r.scenario, &r.detector, &r.localizer, r.seed);
    write_atomic(&dir.join("error.txt"), format!("{msg}\n").as_bytes())
}

type Outcome = std::thread::Result<Vec<(String, Deferred)>>;

/// A run's result with its commit still to apply, the error as text.
type Ran = Result<(Summary, Option<PendingCommit>), String>;

/// Each localizer's result (a panic fails every one with its message), errors as text.
fn run_outcome(localizers: &[String], outcome: Outcome) -> Vec<(String, Ran)> {
    match outcome {
        Err(p) => {
            let msg = format!("panicked: {}", panic_message(p.as_ref()));
            localizers
                .iter()
                .map(|l| (l.clone(), Err(msg.clone())))
                .collect()
        }
        Ok(results) => results
            .into_iter()
            .map(|(l, r)| (l, r.map_err(|e| e.to_string())))
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn scenario(name: &str, control: &str) -> Scenario {
        let text = format!(
            "duration_s = 1.0\ncontrol = \"{control}\"\n[start]\nx_m = 0.0\ny_m = 0.5\n[tour]\nwaypoints = [ {{ x_m = 1.0, y_m = 0.0 }} ]\n"
        );
        crate::scenario::load_str(&text, Path::new(&format!("{name}.toml")))
            .unwrap_or_else(|e| panic!("{e}"))
    }

    struct Never;
    impl Runner for Never {
        fn run(
            &self,
            _: &RunRequest<'_>,
            _: Option<&Path>,
        ) -> Vec<(String, Result<Summary, RunError>)> {
            unreachable!("nothing runs in these tests")
        }
    }

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    /// The job list as it was built before it was computed from an index: every job, in
    /// order, then the shard's share.
    fn listed(b: &Batch<'_>) -> Vec<(usize, usize, u64, Vec<String>)> {
        let mut jobs = Vec::new();
        for (si, sc) in b.scenarios.iter().enumerate() {
            for di in 0..b.detectors.len() {
                for &seed in b.seeds {
                    match sc.control {
                        ControlMode::Scripted => jobs.push((si, di, seed, b.localizers.to_vec())),
                        ControlMode::ClosedLoop => {
                            for l in b.localizers {
                                jobs.push((si, di, seed, vec![l.clone()]));
                            }
                        }
                    }
                }
            }
        }
        match b.shard {
            None => jobs,
            Some(sh) => jobs
                .into_iter()
                .enumerate()
                .filter(|(k, _)| k % sh.count == sh.index - 1)
                .map(|(_, j)| j)
                .collect(),
        }
    }

    #[test]
    fn jobs_computed_from_their_index_are_the_listed_jobs_in_the_same_order_for_every_shard() {
        let scenarios = vec![
            scenario("a", "scripted"),
            scenario("b", "closed-loop"),
            scenario("c", "scripted"),
            scenario("d", "closed-loop"),
        ];
        let detectors = strings(&["oracle", "scanlines"]);
        let localizers = strings(&["odometry", "ekf", "mcl"]);
        let seeds = vec![1, 2, 5];
        let overrides = BTreeMap::new();
        let mut shards = vec![None];
        for count in 1..=7 {
            for index in 1..=count {
                shards.push(Some(Shard { index, count }));
            }
        }
        // 2 × 3 × (1 + 3 + 1 + 3) = 48 jobs: shards of up to 7 include empty tails
        for shard in shards {
            let b = Batch {
                scenarios: &scenarios,
                detectors: &detectors,
                localizers: &localizers,
                seeds: &seeds,
                jobs: 2,
                out: None,
                overrides: &overrides,
                shard,
                resume: false,
                runner: &Never,
            };
            let computed: Vec<_> = {
                let list = b.job_list();
                (0..list.len())
                    .map(|i| {
                        let j = list.get(i).unwrap();
                        (j.scenario, j.detector, j.seed, j.localizers.to_vec())
                    })
                    .collect()
            };
            let want = listed(&b);
            assert_eq!(computed, want, "shard {shard:?}");
            assert!(b.job_list().get(want.len() as u64).is_none());
            let runs: u64 = want.iter().map(|j| j.3.len() as u64).sum();
            assert_eq!(b.runs(), runs, "shard {shard:?}");
            assert_eq!(b.validate(), Ok(()));
        }
    }

    #[test]
    fn runs_committed_off_the_workers_are_those_of_a_synchronous_run_and_a_failed_commit_fails_its_run()
     {
        let dir =
            std::env::temp_dir().join(format!("fieldsim-batch-commit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let scenarios = vec![scenario("a", "scripted"), scenario("b", "closed-loop")];
        let detectors = strings(&["oracle"]);
        let localizers = strings(&["odometry", "ekf"]);
        let seeds = vec![1, 2];
        let overrides = BTreeMap::new();
        // a directory where one run's summary.json goes: its commit, the last step, fails
        let blocked = run_dir(&dir, "a", "oracle", "ekf", 2);
        std::fs::create_dir_all(blocked.join("summary.json")).unwrap();
        let b = Batch {
            scenarios: &scenarios,
            detectors: &detectors,
            localizers: &localizers,
            seeds: &seeds,
            jobs: 2,
            out: Some(&dir),
            overrides: &overrides,
            shard: None,
            resume: false,
            runner: &Simulator,
        };
        let records = run_batch(&b);
        assert_eq!(records.len(), 8);
        for r in &records {
            let run = run_dir(&dir, &r.scenario, &r.detector, &r.localizer, r.seed);
            if run == blocked {
                let e = r.result.as_ref().unwrap_err();
                assert!(e.contains("summary.json"), "{e}");
                let written = std::fs::read_to_string(run.join("error.txt")).unwrap();
                assert!(written.contains("summary.json"), "{written}");
                continue;
            }
            let s = r.result.as_ref().unwrap_or_else(|e| panic!("{e}"));
            // what a synchronous run of the same request writes and reports
            let sc = scenarios.iter().find(|x| x.name == r.scenario).unwrap();
            let req = RunRequest {
                scenario: sc,
                detector: "oracle",
                localizers: std::slice::from_ref(&r.localizer),
                seed: r.seed,
                overrides: &overrides,
            };
            let direct = crate::run::run(&req).remove(0).1.unwrap();
            assert_eq!(s.digest, direct.summary.digest);
            assert_eq!(
                std::fs::read_to_string(run.join("frames.csv")).unwrap(),
                direct.frames_csv
            );
            assert_eq!(
                std::fs::read_to_string(run.join("est.tum")).unwrap(),
                direct.est_tum
            );
            let stored: Summary =
                serde_json::from_slice(&std::fs::read(run.join("summary.json")).unwrap()).unwrap();
            assert_eq!(stored.digest, s.digest);
            // nothing left under a temporary name
            for e in std::fs::read_dir(&run).unwrap() {
                let name = e.unwrap().file_name().to_string_lossy().into_owned();
                assert!(!name.starts_with('.'), "{name} left in {}", run.display());
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_batch_of_more_runs_than_allowed_is_refused_naming_the_shards_that_would_do() {
        let scenarios = vec![scenario("a", "scripted"), scenario("b", "closed-loop")];
        let detectors = strings(&["oracle"]);
        let localizers = strings(&["odometry", "ekf", "mcl", "markov", "vision"]);
        let seeds: Vec<u64> = (1..=10_000).collect();
        let overrides = BTreeMap::new();
        let mut b = Batch {
            scenarios: &scenarios,
            detectors: &detectors,
            localizers: &localizers,
            seeds: &seeds,
            jobs: 2,
            out: None,
            overrides: &overrides,
            shard: None,
            resume: false,
            runner: &Never,
        };
        // 2 scenarios × 5 localizers × 10 000 seeds = 100 000 runs: the most allowed
        assert_eq!(b.runs(), 100_000);
        assert_eq!(b.validate(), Ok(()));
        let more = strings(&["odometry", "ekf", "mcl", "markov", "vision", "ukf-mht"]);
        b.localizers = &more;
        let e = b.validate().unwrap_err();
        assert_eq!(
            e.to_string(),
            "2 scenarios × 1 detectors × 6 localizers × 10000 seeds = 120000 runs: allowed at most 100000 in one batch; split it with --shard I/N (N >= 2) and combine the shards with fieldsim merge"
        );
        b.shard = Some(Shard { index: 1, count: 2 });
        assert_eq!(b.validate(), Ok(()));
        b.jobs = 0;
        assert_eq!(b.validate(), Err(BatchError::Jobs(0)));
        b.jobs = MAX_JOBS + 1;
        assert_eq!(b.validate(), Err(BatchError::Jobs(MAX_JOBS + 1)));
    }

    #[test]
    fn seed_and_job_counts_are_bounded_with_what_is_allowed() {
        assert_eq!(check_seed_count(1), Ok(()));
        assert_eq!(check_seed_count(MAX_SEEDS), Ok(()));
        for n in [0, MAX_SEEDS + 1, 1_000_000_000, u64::MAX] {
            let e = check_seed_count(n).unwrap_err();
            assert!(e.to_string().contains("allowed 1 ..= 100000 seeds"), "{e}");
        }
        assert_eq!(check_jobs(1), Ok(()));
        assert_eq!(check_jobs(MAX_JOBS), Ok(()));
        assert_eq!(
            check_jobs(0).unwrap_err().to_string(),
            "--jobs 0: allowed 1 ..= 1024 parallel runs"
        );
        assert_eq!(check_run_count(MAX_RUNS), Ok(()));
        assert!(check_run_count(MAX_RUNS + 1).is_err());
    }
}
