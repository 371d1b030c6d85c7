//! The end of a job: each localizer's result in request order, a finished slot's
//! [`Summary`] (error statistics, kidnap recoveries, the shared detection statistics,
//! resets, speed, digest) beside its logs; when streaming to disk, its files written out
//! and left to a [`PendingCommit`]: renamed into place, then `summary.json` written last.

use super::components::Components;
use super::logs::Pending;
use super::stream::Stream;
use super::{RunError, RunOutput, RunRequest, Summary};
use std::path::PathBuf;

/// A finished run whose logs are written out under temporary names but not yet in place.
/// [`PendingCommit::apply`] syncs and renames them (`frames.csv`, `detections.csv`,
/// `gt.tum`, `est.tum`), removes a failed earlier attempt's `error.txt` and writes
/// `summary.json` last (its presence means the run is complete). Dropped without being
/// applied, it leaves no file of the run under a final name.
pub struct PendingCommit {
    files: Pending,
    dir: PathBuf,
    summary_json: String,
}

impl PendingCommit {
    /// Puts the run's files into place and writes its `summary.json`; an error names the
    /// file that could not be written.
    pub fn apply(self) -> Result<(), RunError> {
        self.files.commit()?;
        write_summary(&self.dir, &self.summary_json)
    }
}

/// One localizer's result: its output, with the commit still to apply when its logs go
/// to a run directory.
pub(super) type Finished = Result<(RunOutput, Option<PendingCommit>), RunError>;

/// Every requested localizer's result, in request order.
pub(super) fn finish(
    req: &RunRequest<'_>,
    c: Components,
    stream: &Stream,
) -> Vec<(String, Finished)> {
    let sc = req.scenario;
    let sim_s = stream.t_s;
    let frames = stream.frames;
    let symmetric_field = crate::metrics::point_symmetric(&c.landmarks);
    let mut slots = c.slots.into_iter();
    c.results
        .into_iter()
        .map(|(name, r)| {
            if let Some(r) = r {
                return (name, r.map(|o| (o, None)));
            }
            let slot = slots.next().expect("one slot per built localizer");
            if let Some(e) = slot.failed {
                return (name, Err(e));
            }
            let wall = (stream.shared_time + slot.own_time).as_secs_f64().max(1e-9);
            let localizer = &slot.localizer;
            let resets = match super::guarded(
                &slot.name,
                || "while reporting its statistics".to_string(),
                || localizer.stats().resets,
            ) {
                Ok(r) => r,
                Err(e) => return (name, Err(e)),
            };
            let slot_name = slot.name;
            let config_hash = slot.config_hash;
            let dir = slot.logs.dir.clone();
            let mut errors = slot.errors;
            let penalty_returns = errors.finish_returns();
            let stats = errors
                .finish()
                .map_err(|e| RunError::output(&dir.clone().unwrap_or_default(), e));
            let (stats, kidnaps) = match stats {
                Ok(s) => s,
                Err(e) => return (name, Err(e)),
            };
            let (logs, files) = match slot.logs.close() {
                Ok(l) => l,
                Err(e) => return (name, Err(e)),
            };
            let summary = Summary {
                scenario: sc.name.clone(),
                localizer: slot_name,
                detector: req.detector.to_string(),
                seed: req.seed,
                control: sc.control.name().to_string(),
                frames,
                stats,
                symmetric_field,
                kidnaps,
                penalty_returns,
                vary: sc.drawn.clone(),
                detections: stream.detection_log.stats,
                dropped_frames: stream.dropped_frames,
                latency_frames: sc.latency_frames(),
                resets,
                false_resets: (stream.kidnap_frames.is_empty() && !stream.returned)
                    .then_some(resets),
                frames_per_s: frames as f64 / wall,
                real_time_factor: sim_s / wall,
                digest: logs.digest,
                config_hash,
                fieldsim_version: env!("CARGO_PKG_VERSION").to_string(),
            };
            let pending = dir.map(|dir| PendingCommit {
                files,
                dir,
                summary_json: serde_json::to_string_pretty(&summary).expect("summary serialises"),
            });
            (
                name,
                Ok((
                    RunOutput {
                        frames_csv: logs.frames_csv,
                        gt_tum: logs.gt_tum,
                        est_tum: logs.est_tum,
                        detections_csv: logs.detections_csv,
                        summary,
                    },
                    pending,
                )),
            )
        })
        .collect()
}

/// The end of a run directory whose logs are in place: a failed earlier attempt's
/// `error.txt` removed, then `summary.json` (its presence means the run is complete).
fn write_summary(dir: &std::path::Path, json: &str) -> Result<(), RunError> {
    let error = dir.join("error.txt");
    match std::fs::remove_file(&error) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(RunError::output(&error, e));
        }
        _ => {}
    }
    let path = dir.join("summary.json");
    crate::output::write_atomic(&path, json.as_bytes()).map_err(|e| RunError::output(&path, e))
}
