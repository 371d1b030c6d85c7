//! `fieldsim compare`: every scenario × detector × localizer × seed, in parallel across
//! runs (each run single-threaded and deterministic), aggregated serially in input order.
//!
//! The rooms, one job each: running a batch ([`batch`]), the progress bar ([`progress`]),
//! the manifest and merging shards ([`manifest`]), per-row statistics with bootstrap
//! intervals and paired differences ([`stats`]), the comparison tables and files
//! ([`tables`]), and the detection tables ([`detection_tables`]). Everything is
//! re-exported here, so `compare::X` names every item.

pub mod batch;
pub mod detection_tables;
pub mod manifest;
pub mod progress;
pub mod stats;
pub mod tables;

#[cfg(test)]
mod test_support;

pub use batch::*;
pub use detection_tables::*;
pub use manifest::*;
pub use progress::*;
pub use stats::*;
pub use tables::*;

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
