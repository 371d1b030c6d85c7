//! The field from above: true pose, estimate, other robots and the ball (`--view top`).

use super::Scene;
use field::Pose2;

/// A top-down RGB image.
pub struct TopView {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// RGB8, row-major.
    pub rgb: Vec<u8>,
}

/// Draws the scene from above at `px_per_m`, with the robot's true pose and, if given, the
/// estimate.
pub fn render_top_view(
    scene: &Scene<'_>,
    px_per_m: f64,
    truth: &Pose2,
    estimate: Option<&Pose2>,
) -> TopView {
    let _ = (scene, px_per_m, truth, estimate);
    todo!("top view")
}
