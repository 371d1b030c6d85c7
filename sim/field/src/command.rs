//! Commands the robot side sends to its body.

use serde::{Deserialize, Serialize};

/// A walk request in the robot frame; the walking engine clamps it to the robot preset's
/// speed caps and acceleration limits.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WalkCommand {
    /// Forward speed, m/s.
    pub vx_mps: f64,
    /// Leftward speed, m/s.
    pub vy_mps: f64,
    /// Turn rate, rad/s (counter-clockwise).
    pub omega_rps: f64,
}

impl WalkCommand {
    /// Standing still.
    pub const STOP: WalkCommand = WalkCommand {
        vx_mps: 0.0,
        vy_mps: 0.0,
        omega_rps: 0.0,
    };
}
