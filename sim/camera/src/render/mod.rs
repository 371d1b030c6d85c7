//! The renderer: what the camera sees, in the preset's colour space, with lighting and
//! sensor effects. World side only: agents use the camera *model*, never this module.
//!
//! # Light model
//! A surface of linear reflectance ρ (per RGB channel, [`field::Material::albedo`]) at
//! field position p delivers the sensor signal
//!
//! ```text
//! s = ρ · E(p) · T(K) · (exposure_ms / NOMINAL_EXPOSURE_MS) · gain
//! E(p) = illuminance · max(0.05, 1 + gradient · ⟨p, dir⟩ / (carpet_length / 2))
//! ```
//!
//! where `illuminance` is relative to the calibration level (1 = the light the default
//! colour tables were made under), `dir` the unit vector of `gradient_direction_rad`, and
//! T(K) the per-channel white-balance error of a camera balanced for
//! [`NOMINAL_COLOUR_TEMPERATURE_K`] under light of colour temperature K (warmer light:
//! more red, less blue). The signal saturates at 1 (clipping), is gamma-encoded
//! (`s^(1/2.2)`), gets sensor noise whose standard deviation grows with gain and in the
//! dark (shot + read noise), a horizontal motion blur of
//! `|head_yaw_rate| · exposure · fx` pixels plus any scripted blur, and is finally converted
//! to 8-bit YCbCr / YUV (BT.601).

mod top;

pub use top::{TopView, render_top_view};

use crate::frame::Frame;
use crate::model::CameraModel;
use field::{Clutter, Field, Footprint, Material, Pose2};
use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Exposure (shutter) time at which nominal illuminance gives the calibrated colours.
pub const NOMINAL_EXPOSURE_MS: f64 = 10.0;
/// Colour temperature the camera's white balance is set for.
pub const NOMINAL_COLOUR_TEMPERATURE_K: f64 = 5000.0;

/// Scene lighting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lighting {
    /// Illuminance relative to the calibration level (1 = nominal), in `(0, 20]`.
    pub illuminance: f64,
    /// Colour temperature of the light, kelvin, in `[2000, 12000]`.
    pub colour_temperature_k: f64,
    /// Relative illuminance change per half carpet length along `gradient_direction_rad`,
    /// in `[-0.9, 0.9]` (0 = uniform; 0.5 = 50 % brighter at the window side's edge).
    pub gradient: f64,
    /// Direction, in the field frame, in which the light gets stronger (the window), radians.
    pub gradient_direction_rad: f64,
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            illuminance: 1.0,
            colour_temperature_k: NOMINAL_COLOUR_TEMPERATURE_K,
            gradient: 0.0,
            gradient_direction_rad: 0.0,
        }
    }
}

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

/// Per-frame effects that do not belong to the scene.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameEffects {
    /// Head yaw rate during the exposure, rad/s (drives motion blur).
    pub head_yaw_rate_rps: f64,
    /// Additional horizontal blur, pixels (the `blur` event).
    pub extra_blur_px: f64,
}

/// A robot as the renderer draws it: a box or cylinder of its footprint and height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneRobot {
    /// Pose on the field.
    pub pose: Pose2,
    /// Footprint.
    pub footprint: Footprint,
    /// Height, metres.
    pub height_m: f64,
    /// Colour.
    pub material: Material,
}

/// Everything dynamic the renderer needs besides the field.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// The field.
    pub field: &'a Field,
    /// Robots other than the one whose camera renders (occluders).
    pub robots: &'a [SceneRobot],
    /// The ball's centre, if on the field.
    pub ball: Option<DVec3>,
    /// Scripted occluders: vertical panels.
    pub occluders: &'a [Clutter],
    /// Lighting.
    pub lighting: Lighting,
}

/// Reusable render buffers for one camera resolution. Rendering allocates nothing per frame.
pub struct Renderer {
    width: u32,
    height: u32,
}

impl Renderer {
    /// A renderer for frames of this size.
    pub fn new(width: u32, height: u32) -> Renderer {
        Renderer { width, height }
    }

    /// Renders the scene seen by `camera` on the robot at `robot` into `out` (whose size
    /// and colour space must match the renderer's and the camera preset's).
    pub fn render(
        &mut self,
        scene: &Scene<'_>,
        camera: &CameraModel,
        robot: &Pose2,
        sensor: &SensorSettings,
        effects: &FrameEffects,
        rng: &mut ChaCha8Rng,
        out: &mut Frame,
    ) {
        let _ = (scene, camera, robot, sensor, effects, rng);
        debug_assert_eq!((out.width, out.height), (self.width, self.height));
        todo!("renderer")
    }
}
