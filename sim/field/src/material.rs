//! Surface materials and their reflectance.
//!
//! The renderer paints materials; the light model turns reflectance into radiance. Values
//! are linear-light RGB reflectances in `[0, 1]`, chosen so that under nominal light the
//! camera sees the usual RoboCup colours. They are data: a scenario may override them.

use serde::{Deserialize, Serialize};

/// A surface whose reflectance the renderer knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Material {
    /// Green field carpet.
    Carpet,
    /// White field lines.
    Line,
    /// Yellow goal paint.
    Yellow,
    /// Sky-blue goal paint.
    SkyBlue,
    /// White goal posts (SPL 2020) and beacon bases.
    White,
    /// Orange ball.
    Orange,
    /// Black patches of the SPL 2020 ball.
    Black,
    /// Neutral grey-brown floor and walls beyond the carpet.
    Border,
    /// Robot body shell (light grey).
    RobotBody,
    /// Darker robot parts (joints, jersey).
    RobotDark,
    /// Clutter that resembles the orange of the ball.
    ClutterOrange,
    /// Clutter that resembles goal yellow.
    ClutterYellow,
    /// Clutter that resembles sky-blue.
    ClutterBlue,
    /// Red clutter (a spectator's shirt, a banner).
    ClutterRed,
}

impl Material {
    /// Every material, in a fixed order.
    pub const ALL: [Material; 14] = [
        Material::Carpet,
        Material::Line,
        Material::Yellow,
        Material::SkyBlue,
        Material::White,
        Material::Orange,
        Material::Black,
        Material::Border,
        Material::RobotBody,
        Material::RobotDark,
        Material::ClutterOrange,
        Material::ClutterYellow,
        Material::ClutterBlue,
        Material::ClutterRed,
    ];

    /// Linear-light RGB reflectance.
    pub fn albedo(self) -> [f32; 3] {
        match self {
            Material::Carpet => [0.06, 0.26, 0.05],
            Material::Line => [0.78, 0.78, 0.76],
            Material::Yellow => [0.80, 0.62, 0.02],
            Material::SkyBlue => [0.03, 0.30, 0.72],
            Material::White => [0.82, 0.82, 0.80],
            Material::Orange => [0.85, 0.20, 0.02],
            Material::Black => [0.03, 0.03, 0.03],
            Material::Border => [0.22, 0.18, 0.14],
            Material::RobotBody => [0.55, 0.55, 0.57],
            Material::RobotDark => [0.10, 0.10, 0.12],
            Material::ClutterOrange => [0.70, 0.22, 0.06],
            Material::ClutterYellow => [0.70, 0.55, 0.08],
            Material::ClutterBlue => [0.06, 0.25, 0.60],
            Material::ClutterRed => [0.55, 0.04, 0.05],
        }
    }

    /// The kebab-case name used in files.
    pub fn name(self) -> &'static str {
        match self {
            Material::Carpet => "carpet",
            Material::Line => "line",
            Material::Yellow => "yellow",
            Material::SkyBlue => "sky-blue",
            Material::White => "white",
            Material::Orange => "orange",
            Material::Black => "black",
            Material::Border => "border",
            Material::RobotBody => "robot-body",
            Material::RobotDark => "robot-dark",
            Material::ClutterOrange => "clutter-orange",
            Material::ClutterYellow => "clutter-yellow",
            Material::ClutterBlue => "clutter-blue",
            Material::ClutterRed => "clutter-red",
        }
    }
}
