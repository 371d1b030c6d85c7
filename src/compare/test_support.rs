//! Summaries and records for the compare rooms' unit tests.

use super::batch::RunRecord;
use crate::metrics::{ErrorStats, KidnapRecovery};
use crate::run::Summary;

pub(crate) fn summary(mae: f64, rmse: f64, recovered: &[Option<f64>]) -> Summary {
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
                displaced: true,
            })
            .collect(),
        penalty_returns: Vec::new(),
        vary: None,
        symmetric_field: true,
        detections: Default::default(),
        dropped_frames: 0,
        latency_frames: 0,
        resets: 0,
        false_resets: None,
        frames_per_s: 100.0,
        real_time_factor: 1.0,
        digest: String::new(),
        config_hash: String::new(),
        fieldsim_version: String::new(),
    }
}

pub(crate) fn record(localizer: &str, seed: u64, result: Result<Summary, String>) -> RunRecord {
    RunRecord {
        scenario: "s".into(),
        detector: "oracle".into(),
        localizer: localizer.into(),
        seed,
        result,
        reused: false,
        rerun: None,
    }
}
