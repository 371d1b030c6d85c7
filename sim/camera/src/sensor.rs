//! The camera's sensor settings: exposure and gain, and (until the world's noise is split
//! out) the sensor noise the renderer applies. Plain data; the renderer (crate `render`)
//! gives them their meaning.

use serde::{Deserialize, Serialize};

/// Exposure (shutter) time at which nominal illuminance gives the calibrated colours.
pub const NOMINAL_EXPOSURE_MS: f64 = 10.0;

/// Camera sensor settings the robot can change (closed loop: from the next frame on).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorSettings {
    /// Exposure (shutter) time, milliseconds, in `[0.1, 100]`.
    pub exposure_ms: f64,
    /// Analogue gain, in `[0.25, 16]`.
    pub gain: f64,
    /// Read-noise standard deviation at gain 1, in units of full scale (default 0.004).
    pub read_noise: f64,
    /// Shot-noise scale: variance grows by this times the signal (default 0.0004).
    pub shot_noise: f64,
}

impl Default for SensorSettings {
    fn default() -> Self {
        SensorSettings {
            exposure_ms: NOMINAL_EXPOSURE_MS,
            gain: 1.0,
            read_noise: 0.004,
            shot_noise: 0.0004,
        }
    }
}
