//! The `fieldsim` harness: scenario loading, the run loop, logs, metrics, comparison and
//! the CLI's work. It is the one place that sees both the world's ground truth (`sim`) and
//! the robot's estimate (`localization`), and the only place that computes errors.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod boundary;
pub mod check;
pub mod cli;
pub mod compare;
pub mod detections;
pub mod detector;
pub mod external;
pub mod input;
pub mod metrics;
pub mod output;
pub mod params_doc;
pub mod record;
pub mod report;
pub mod run;
pub mod scenario;
pub mod sha256;
pub mod snapshot;
pub mod suite;
