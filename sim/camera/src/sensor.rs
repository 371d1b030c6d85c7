//! What the robot controls of its camera's sensor: exposure time and analogue gain, with
//! their ranges. The sensor's *noise* (read and shot noise), motion blur and the light are
//! the world's (crate `render`, set only by the scenario): a robot can ask for an
//! exposure, never for a cleaner sensor.

use serde::{Deserialize, Serialize};
use std::ops::RangeInclusive;

/// Exposure (shutter) time at which nominal illuminance gives the calibrated colours.
pub const NOMINAL_EXPOSURE_MS: f64 = 10.0;
/// Exposure times the sensor accepts, milliseconds.
pub const EXPOSURE_MS_RANGE: RangeInclusive<f64> = 0.1..=100.0;
/// Analogue gains the sensor accepts.
pub const GAIN_RANGE: RangeInclusive<f64> = 0.25..=16.0;

/// Sensor controls the robot can set (closed loop: from the next frame on).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorControls {
    /// Exposure (shutter) time, milliseconds, in [`EXPOSURE_MS_RANGE`].
    pub exposure_ms: f64,
    /// Analogue gain, in [`GAIN_RANGE`].
    pub gain: f64,
}

impl Default for SensorControls {
    fn default() -> Self {
        SensorControls {
            exposure_ms: NOMINAL_EXPOSURE_MS,
            gain: 1.0,
        }
    }
}

impl SensorControls {
    /// Whether both controls lie in their ranges.
    pub fn in_range(&self) -> bool {
        EXPOSURE_MS_RANGE.contains(&self.exposure_ms) && GAIN_RANGE.contains(&self.gain)
    }

    /// A request as the sensor applies it: each control clamped into its range, a
    /// non-finite value keeping `old`'s.
    pub fn clamped(self, old: SensorControls) -> SensorControls {
        let finite_or = |v: f64, o: f64| if v.is_finite() { v } else { o };
        SensorControls {
            exposure_ms: finite_or(self.exposure_ms, old.exposure_ms)
                .clamp(*EXPOSURE_MS_RANGE.start(), *EXPOSURE_MS_RANGE.end()),
            gain: finite_or(self.gain, old.gain).clamp(*GAIN_RANGE.start(), *GAIN_RANGE.end()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_are_clamped_into_range_and_non_finite_values_keep_the_old_ones() {
        let old = SensorControls::default();
        let r = SensorControls {
            exposure_ms: 1e6,
            gain: f64::NAN,
        }
        .clamped(old);
        assert_eq!(r.exposure_ms, 100.0);
        assert_eq!(r.gain, old.gain);
        let r = SensorControls {
            exposure_ms: f64::NEG_INFINITY,
            gain: 0.0,
        }
        .clamped(old);
        assert_eq!(r.exposure_ms, old.exposure_ms);
        assert_eq!(r.gain, 0.25);
        assert!(r.in_range() && old.in_range());
        assert!(
            !SensorControls {
                exposure_ms: 0.01,
                gain: 1.0
            }
            .in_range()
        );
    }
}
