//! `vision`: the robot-side detection pipeline (thesis ch. 3–4, methods §2).
//!
//! * [`colour`]: colour classes as threshold boxes per channel in the camera's colour
//!   space, the committed default tables (`data/colour-tables.toml`, derived by
//!   `cargo run --release --example derive_colour_tables`), and the classifier compiled
//!   from them ([`Lut`]: per-channel class masks, vectorised box tests).
//! * [`segment`]: classification of a whole frame through the look-up table into a reused
//!   class buffer, the region clean-up that removes isolated pixels, and per-class
//!   statistics (count, removed count, centroid, σx, σy).
//! * [`scanlines`]: the scan-line detector for goals, posts, beacons and the ball.
//! * [`frontend`]: what every real detector runs on: segmentation with static or
//!   automatically calibrated filters ([`calibration`]) and the frame's image quality
//!   ([`quality`], a C4.5 tree committed in `data/quality-tree.json`).
//! * [`detector`]: the [`Detector`] trait and the registry every detector is built from
//!   (by name, from a `robot::RobotSetup`; per frame a `robot::RobotView`).
//! * [`ga`]: the genetic-algorithm detectors (panmictic / cellular, with and without
//!   restarts) with integral-image fitness.
//!
//! The robot side sees only what crosses the robot boundary (crate `robot`): the frame,
//! its own camera model, its sensor controls and the field map; nothing here reads
//! ground truth. Nothing allocates per frame once the buffers have the frame's
//! size.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod calibration;
pub mod colour;
pub mod detector;
pub mod frontend;
pub mod ga;
pub mod quality;
pub mod scanlines;
pub mod segment;
mod simd;

pub use calibration::{CalibrationTable, Calibrator};
pub use colour::{ChannelBox, ColourClass, ColourError, ColourTable, ColourTables, Lut};
pub use detector::{Detector, DetectorError, OnFrontend, Registration, build, names, registry};
pub use frontend::Frontend;
pub use ga::{GaDetector, GaObject, GaParams, GaVariant, Genes};
pub use quality::QualityModel;
pub use scanlines::{ScanParams, Scanlines};
pub use segment::{ClassStats, Segmenter};
