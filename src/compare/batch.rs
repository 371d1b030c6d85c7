//! Running a batch: the fixed job order (scripted scenarios: one world per scenario ×
//! detector × seed feeding every localizer; closed loop: one per localizer too), sharding,
//! resuming from stored summaries, workers over the jobs, a panicking run turned into a
//! failed record, and writing each run's directory.

use super::progress::Progress;
use crate::output::{run_dir, write_atomic};
use crate::run::{RunError, RunOutput, RunRequest, Summary, run_config_hash};
use crate::scenario::{ControlMode, Scenario};
use field::Params;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What a batch runs one job with: each localizer of the request's result (or error), in
/// request order. The shipped binary runs the simulator ([`Simulator`]); tests inject
/// their own, e.g. one that fails a chosen run, to check how failures are reported.
pub trait Runner: Sync {
    /// Runs one job (one world feeding `req.localizers`). A panic fails every localizer of
    /// the job with the panic's message; the rest of the batch goes on.
    fn run(&self, req: &RunRequest<'_>) -> Vec<(String, Result<RunOutput, RunError>)>;
}

/// The simulator: [`crate::run::run`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Simulator;

impl Runner for Simulator {
    fn run(&self, req: &RunRequest<'_>) -> Vec<(String, Result<RunOutput, RunError>)> {
        crate::run::run(req)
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
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| b.runner.run(&req)));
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
