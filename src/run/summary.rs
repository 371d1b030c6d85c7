//! The end of a job: each localizer's result in request order, a finished slot's
//! [`Summary`] (error statistics, kidnap recoveries, the shared detection statistics,
//! resets, speed, digest) beside its logs; when streaming to disk, its files renamed into
//! place and `summary.json` written last.

use super::components::Components;
use super::stream::Stream;
use super::{RunError, RunOutput, RunRequest, Summary};

/// Every requested localizer's result, in request order.
pub(super) fn finish(
    req: &RunRequest<'_>,
    c: Components,
    stream: &Stream,
) -> Vec<(String, Result<RunOutput, RunError>)> {
    let sc = req.scenario;
    let sim_s = stream.t_s;
    let frames = stream.frames;
    let symmetric_field = crate::metrics::point_symmetric(&c.landmarks);
    let mut slots = c.slots.into_iter();
    c.results
        .into_iter()
        .map(|(name, r)| {
            if let Some(r) = r {
                return (name, r);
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
            let logs = match slot.logs.commit() {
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
            if let Some(dir) = &dir
                && let Err(e) = write_summary(dir, &summary)
            {
                return (name, Err(e));
            }
            (
                name,
                Ok(RunOutput {
                    frames_csv: logs.frames_csv,
                    gt_tum: logs.gt_tum,
                    est_tum: logs.est_tum,
                    detections_csv: logs.detections_csv,
                    summary,
                }),
            )
        })
        .collect()
}

/// The end of a run directory whose logs are in place: a failed earlier attempt's
/// `error.txt` removed, then `summary.json` (its presence means the run is complete).
fn write_summary(dir: &std::path::Path, summary: &Summary) -> Result<(), RunError> {
    let error = dir.join("error.txt");
    match std::fs::remove_file(&error) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(RunError::output(&error, e));
        }
        _ => {}
    }
    let json = serde_json::to_string_pretty(summary).expect("summary serialises");
    let path = dir.join("summary.json");
    crate::output::write_atomic(&path, json.as_bytes()).map_err(|e| RunError::output(&path, e))
}
