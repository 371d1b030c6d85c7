//! `behavior`: what the robot decides to do. A [`Tour`] of waypoints walked by a
//! [`WaypointController`] on a pose (the estimate in closed loop, ground truth in scripted
//! mode: the harness chooses which pose to hand in), and a [`HeadScan`] pattern.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use camera::HeadJoints;
use field::{Pose2, WalkCommand, angle_diff};
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// One waypoint: a position and, optionally, a heading to reach there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    /// Position, metres.
    pub position: DVec2,
    /// Heading to turn to on arrival, radians; `None` = don't care.
    pub heading_rad: Option<f64>,
}

/// A tour: waypoints walked in order, optionally looping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tour {
    /// The waypoints.
    pub waypoints: Vec<Waypoint>,
    /// Start again from the first waypoint after the last.
    pub looping: bool,
}

/// Controller gains and tolerances.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ControllerConfig {
    /// Forward speed request, m/s (the walking engine caps it).
    pub speed_mps: f64,
    /// Turn-rate gain per radian of heading error, 1/s.
    pub turn_gain: f64,
    /// Turn-rate request cap, rad/s.
    pub max_turn_rps: f64,
    /// A waypoint counts as reached within this distance, metres.
    pub reach_m: f64,
    /// Heading tolerance at a waypoint with a heading, radians.
    pub heading_tol_rad: f64,
    /// Heading error above which the robot turns on the spot before walking, radians.
    pub turn_in_place_rad: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            speed_mps: 0.25,
            turn_gain: 2.0,
            max_turn_rps: 1.0,
            reach_m: 0.10,
            heading_tol_rad: 0.10,
            turn_in_place_rad: 0.8,
        }
    }
}

/// Walks a tour on whatever pose it is given.
#[derive(Debug, Clone)]
pub struct WaypointController {
    tour: Tour,
    config: ControllerConfig,
    next: usize,
    finished: bool,
}

impl WaypointController {
    /// A controller at the tour's first waypoint.
    pub fn new(tour: Tour, config: ControllerConfig) -> Self {
        let finished = tour.waypoints.is_empty();
        WaypointController {
            tour,
            config,
            next: 0,
            finished,
        }
    }

    /// Index of the waypoint being approached.
    pub fn target_index(&self) -> usize {
        self.next
    }

    /// True once a non-looping tour is done.
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// The walk command for a robot believed to be at `pose`.
    pub fn command(&mut self, pose: &Pose2) -> WalkCommand {
        if self.finished {
            return WalkCommand::STOP;
        }
        let c = self.config;
        let wp = self.tour.waypoints[self.next];
        let to = wp.position - pose.position();
        let dist = to.length();
        if dist < c.reach_m {
            let heading_ok = wp
                .heading_rad
                .is_none_or(|h| angle_diff(h, pose.theta).abs() < c.heading_tol_rad);
            if heading_ok {
                self.advance();
                return WalkCommand::STOP;
            }
            let err = angle_diff(wp.heading_rad.unwrap_or(pose.theta), pose.theta);
            return WalkCommand {
                vx_mps: 0.0,
                vy_mps: 0.0,
                omega_rps: (c.turn_gain * err).clamp(-c.max_turn_rps, c.max_turn_rps),
            };
        }
        let bearing = angle_diff(libm::atan2(to.y, to.x), pose.theta);
        let omega = (c.turn_gain * bearing).clamp(-c.max_turn_rps, c.max_turn_rps);
        if bearing.abs() > c.turn_in_place_rad {
            return WalkCommand {
                vx_mps: 0.0,
                vy_mps: 0.0,
                omega_rps: omega,
            };
        }
        // slow down when close, and when not facing the waypoint
        let speed = c.speed_mps * (dist / 0.3).min(1.0) * libm::cos(bearing).max(0.0);
        WalkCommand {
            vx_mps: speed,
            vy_mps: 0.0,
            omega_rps: omega,
        }
    }

    fn advance(&mut self) {
        self.next += 1;
        if self.next >= self.tour.waypoints.len() {
            if self.tour.looping {
                self.next = 0;
            } else {
                self.next = self.tour.waypoints.len() - 1;
                self.finished = true;
            }
        }
    }
}

/// Head motion pattern.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "pattern")]
pub enum HeadScan {
    /// Fixed head.
    Fixed {
        /// Yaw, radians.
        yaw_rad: f64,
        /// Pitch, radians (positive = down).
        pitch_rad: f64,
    },
    /// Sinusoidal yaw sweep.
    Sweep {
        /// Yaw amplitude, radians.
        yaw_amplitude_rad: f64,
        /// Period, seconds.
        period_s: f64,
        /// Pitch, radians.
        pitch_rad: f64,
    },
}

impl HeadScan {
    /// Joint targets at time `t_s`.
    pub fn joints(&self, t_s: f64) -> HeadJoints {
        match *self {
            HeadScan::Fixed { yaw_rad, pitch_rad } => HeadJoints { yaw_rad, pitch_rad },
            HeadScan::Sweep {
                yaw_amplitude_rad,
                period_s,
                pitch_rad,
            } => HeadJoints {
                yaw_rad: yaw_amplitude_rad * libm::sin(std::f64::consts::TAU * t_s / period_s),
                pitch_rad,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walks_towards_the_waypoint_and_advances() {
        let tour = Tour {
            waypoints: vec![
                Waypoint {
                    position: DVec2::new(1.0, 0.0),
                    heading_rad: None,
                },
                Waypoint {
                    position: DVec2::new(1.0, 1.0),
                    heading_rad: None,
                },
            ],
            looping: false,
        };
        let mut c = WaypointController::new(tour, ControllerConfig::default());
        let cmd = c.command(&Pose2::new(0.0, 0.0, 0.0));
        assert!(cmd.vx_mps > 0.0 && cmd.omega_rps.abs() < 1e-9);
        c.command(&Pose2::new(0.95, 0.0, 0.0));
        assert_eq!(c.target_index(), 1);
        let cmd = c.command(&Pose2::new(1.0, 0.0, 0.0));
        assert!(cmd.omega_rps > 0.0, "turns left towards (1, 1)");
        c.command(&Pose2::new(1.0, 0.95, 1.57));
        assert!(c.finished());
    }

    #[test]
    fn sweep_is_periodic() {
        let s = HeadScan::Sweep {
            yaw_amplitude_rad: 1.0,
            period_s: 4.0,
            pitch_rad: 0.2,
        };
        assert!((s.joints(1.0).yaw_rad - 1.0).abs() < 1e-12);
        assert!(s.joints(4.0).yaw_rad.abs() < 1e-9);
    }
}
