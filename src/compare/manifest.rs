//! `batch.json` (what one `compare` into a directory ran) and `fieldsim merge` (shard
//! directories put back together in the unsharded order).

use super::batch::{Batch, RunRecord};
use crate::output::{run_dir, write_atomic};
use crate::run::Summary;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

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
                rerun: None,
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
                            rerun: None,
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
