//! Camera presets as data.

use crate::frame::ColourSpace;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors from camera preset lookup and validation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CameraError {
    /// No preset of that name.
    #[error("unknown camera preset `{0}`; known: aibo-ers7, nao-v3, nao-v6")]
    UnknownPreset(String),
    /// A value is out of range.
    #[error("camera `{camera}`: `{key}` = {value} is invalid: {allowed}")]
    Invalid {
        /// Preset name.
        camera: String,
        /// Offending key.
        key: &'static str,
        /// Offending value.
        value: f64,
        /// What is allowed.
        allowed: &'static str,
    },
}

/// A camera: resolution, field of view, colour space and frame rate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraPreset {
    /// Preset name.
    pub name: String,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Horizontal field of view, degrees.
    pub hfov_deg: f64,
    /// Vertical field of view, degrees.
    pub vfov_deg: f64,
    /// Native colour space of the frames.
    pub colour_space: ColourSpace,
    /// Nominal frame rate, frames per second.
    pub fps: f64,
}

impl CameraPreset {
    /// Names of the presets.
    pub const PRESETS: [&'static str; 3] = ["aibo-ers7", "nao-v3", "nao-v6"];

    /// Looks a preset up by name.
    pub fn preset(name: &str) -> Result<CameraPreset, CameraError> {
        let (w, h, hf, vf, cs) = match name {
            // rUNSWift 2005 vision constants; frame rate *unverified*
            "aibo-ers7" => (208, 160, 56.9, 45.2, ColourSpace::YCbCr),
            // 640 × 480 sensor used at 320 × 240, as in the thesis
            "nao-v3" => (320, 240, 47.8, 36.8, ColourSpace::Yuv),
            "nao-v6" => (640, 480, 56.3, 43.7, ColourSpace::Yuv),
            other => return Err(CameraError::UnknownPreset(other.to_string())),
        };
        Ok(CameraPreset {
            name: name.to_string(),
            width: w,
            height: h,
            hfov_deg: hf,
            vfov_deg: vf,
            colour_space: cs,
            fps: 30.0,
        })
    }

    /// Checks resolution, field of view and frame rate.
    pub fn validate(&self) -> Result<(), CameraError> {
        let bad = |key, value: f64, allowed| {
            Err(CameraError::Invalid {
                camera: self.name.clone(),
                key,
                value,
                allowed,
            })
        };
        if !(8..=4096).contains(&self.width) {
            return bad("width", self.width as f64, "8 ..= 4096 pixels");
        }
        if !(8..=4096).contains(&self.height) {
            return bad("height", self.height as f64, "8 ..= 4096 pixels");
        }
        if !(self.hfov_deg.is_finite() && self.hfov_deg > 1.0 && self.hfov_deg < 170.0) {
            return bad("hfov_deg", self.hfov_deg, "1 < hfov_deg < 170");
        }
        if !(self.vfov_deg.is_finite() && self.vfov_deg > 1.0 && self.vfov_deg < 170.0) {
            return bad("vfov_deg", self.vfov_deg, "1 < vfov_deg < 170");
        }
        if !(self.fps.is_finite() && self.fps > 0.0 && self.fps <= 1000.0) {
            return bad("fps", self.fps, "0 < fps <= 1000");
        }
        Ok(())
    }
}
