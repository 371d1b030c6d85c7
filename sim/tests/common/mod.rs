//! Shared helpers for the `sim` integration tests: small noise-free configurations and
//! a loop that steps a world under a constant command.
#![allow(dead_code)]

use field::{LandmarkId, Pose2, WalkCommand};
use sim::{Command, GroundTruth, Observation, OracleConfig, World, WorldConfig};

/// The four-legged field with the AIBO, noise-free, rendering off.
pub fn aibo() -> WorldConfig {
    WorldConfig::example("four-legged-2007").unwrap()
}

/// The 2008 SPL field (posts) with the NAO V3, noise-free, rendering off.
pub fn nao_2008() -> WorldConfig {
    WorldConfig::example("spl-2008").unwrap()
}

/// A walk command.
pub fn walk(vx: f64, vy: f64, omega: f64) -> Command {
    Command {
        walk: WalkCommand {
            vx_mps: vx,
            vy_mps: vy,
            omega_rps: omega,
        },
        ..Command::default()
    }
}

/// Steps `n` frames under `cmd`, returning every observation and truth.
pub fn run(world: &mut World, cmd: &Command, n: usize) -> Vec<(Observation, GroundTruth)> {
    (0..n).map(|_| world.step(cmd)).collect()
}

/// Composes the odometry steps of a run: the believed path end, in the start frame.
pub fn integrate_odometry(steps: &[(Observation, GroundTruth)]) -> Pose2 {
    steps
        .iter()
        .fold(Pose2::IDENTITY, |acc, (o, _)| acc.compose(&o.odometry))
}

/// The oracle without noise, dropout or false positives: it reports exactly what is
/// visible.
pub fn exact_oracle() -> OracleConfig {
    OracleConfig {
        range_sigma_rel: 0.0,
        range_sigma_m: 0.0,
        bearing_sigma_rad: 0.0,
        dropout: 0.0,
        false_positive: 0.0,
        ..OracleConfig::default()
    }
}

/// The id of the landmark named `name` (`goal-opp`, `beacon-left`, ...) in `world`.
pub fn landmark_id(world: &World, name: &str) -> LandmarkId {
    world
        .landmarks()
        .iter()
        .find(|l| l.name == name)
        .unwrap()
        .id
}
