//! `camera`: the camera model and the frame type: what a robot knows about its camera.
//!
//! * [`CameraModel`]: intrinsics from the preset's field of view, mounting on the robot,
//!   head yaw/pitch and body pitch; projection robot/world → pixel, pixel → ground, and the
//!   horizon. The robot side uses this model as its own calibration (the GA detector
//!   projects 3-D object models with it); the world uses it to render.
//! * [`Frame`]: an 8-bit, three-channel image in the preset's colour space (BT.601 YCbCr
//!   studio range for the AIBO, full-range YUV for the NAO).
//! * [`SensorControls`]: what the robot may set of its sensor (exposure, gain).
//!
//! The renderer that makes frames lives in the world-side crate `render`; this crate has no
//! rendering code, so robot code that depends on it does not link the renderer.
//!
//! Frames: robot frame x forward, y left, z up, origin on the ground under the robot's
//! centre; camera (optical) frame x right, y down, z forward; pixel (u, v) with u to the
//! right and v down, pixel (i, j) covering `[i, i+1) × [j, j+1)`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod frame;
pub mod model;
pub mod preset;
pub mod sensor;

pub use frame::{ColourSpace, Frame};
pub use model::{CameraModel, HeadJoints, Horizon, Intrinsics, Mount};
pub use preset::{CameraError, CameraPreset};
pub use sensor::{EXPOSURE_MS_RANGE, GAIN_RANGE, NOMINAL_EXPOSURE_MS, SensorControls};
