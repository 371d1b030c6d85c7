//! The end of a job: each localizer's result in request order, a finished slot's
//! [`Summary`] (error statistics, kidnap recoveries, the shared detection statistics,
//! resets, speed, digest) beside its logs.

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
            let resets = slot.localizer.stats().resets;
            let summary = Summary {
                scenario: sc.name.clone(),
                localizer: slot.name.clone(),
                detector: req.detector.to_string(),
                seed: req.seed,
                control: sc.control.name().to_string(),
                frames,
                stats: slot.errors.stats(),
                kidnaps: slot.errors.kidnap_recoveries(&stream.kidnap_frames),
                vary: sc.drawn.clone(),
                detections: stream.detection_log.stats,
                resets,
                false_resets: stream.kidnap_frames.is_empty().then_some(resets),
                frames_per_s: frames as f64 / wall,
                real_time_factor: sim_s / wall,
                digest: crate::sha256::hex(slot.frames_csv.as_bytes()),
                config_hash: slot.config_hash,
                fieldsim_version: env!("CARGO_PKG_VERSION").to_string(),
            };
            (
                name,
                Ok(RunOutput {
                    frames_csv: slot.frames_csv,
                    gt_tum: slot.gt_tum,
                    est_tum: slot.est_tum,
                    detections_csv: stream.detections_csv.clone(),
                    summary,
                }),
            )
        })
        .collect()
}
