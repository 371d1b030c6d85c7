//! The harness's side of the robot boundary: the one place that turns what the harness
//! has (the scenario, the world, the run seed) into what robot code may have (crate
//! `robot`):
//!
//! * [`setup`]: a [`RobotSetup`] from the scenario: its field map (no clutter), the
//!   robot's camera at rest, the frame rate, the announced start pose
//!   ([`Scenario::announced_start`]: the true one, none, or another), the robot seed;
//! * [`view`]: a [`RobotView`] from the world's [`Observation`] and the frame it rendered;
//! * [`robot_seed`] and [`world_root`]: the two roots every random stream of a run is
//!   derived from (robot side and world side), one-way from the run seed.
//!
//! Limit: the derivation is public and run seeds are small integers, so code that
//! deliberately enumerated candidate run seeds and compared its own streams could find the
//! run seed; what the roots guarantee is that no world stream follows from the robot seed
//! by computation, and that robot code is never handed the run seed.

use crate::scenario::Scenario;
use camera::CameraModel;
use field::{FieldMap, Landmark, Params};
use robot::{RobotSeed, RobotSetup, RobotView};
use sha2::{Digest, Sha256};
use sim::{Observation, World};

/// Domain label of the world root.
const WORLD_DOMAIN: &[u8] = b"fieldsim world root";
/// Domain label of the robot seed.
const ROBOT_DOMAIN: &[u8] = b"fieldsim robot seed";

/// The purposes of the world's random streams, each `stream_seed(world_root, purpose)`:
/// odometry noise, scripted-event draws, image noise (`sim::World`), the oracle.
pub const WORLD_STREAMS: &[&str] = &["odometry", "events", "image-noise", "oracle", "frame-drop"];

/// First 8 bytes (little-endian) of SHA-256(`domain` ‖ `seed` as 8 little-endian bytes).
fn root(domain: &[u8], seed: u64) -> u64 {
    let mut h = Sha256::new();
    h.update(domain);
    h.update(seed.to_le_bytes());
    let d = h.finalize();
    u64::from_le_bytes(d[..8].try_into().expect("a SHA-256 digest has 32 bytes"))
}

/// The root of the world's random streams ([`WORLD_STREAMS`]) for run `seed`:
/// SHA-256("fieldsim world root" ‖ seed). One-way, and domain-separated from
/// [`robot_seed`], so neither root can be computed from the other. (SplitMix64 would not
/// do: it is invertible.) The run seed itself never reaches robot code.
pub fn world_root(seed: u64) -> u64 {
    root(WORLD_DOMAIN, seed)
}

/// The robot's own seed for run `seed` (MCL particles, GA populations, ...):
/// SHA-256("fieldsim robot seed" ‖ seed), so no world stream can be computed from it
/// without the run seed.
pub fn robot_seed(seed: u64) -> RobotSeed {
    RobotSeed::from_root(root(ROBOT_DOMAIN, seed))
}

/// What a robot component of a run of `scenario` knows when it is built: `landmarks`
/// must be `scenario.world.field.landmarks()`, `params` the component's.
pub fn setup<'a>(
    scenario: &'a Scenario,
    landmarks: &'a [Landmark],
    seed: RobotSeed,
    params: &'a Params,
) -> RobotSetup<'a> {
    let w = &scenario.world;
    RobotSetup {
        field: &w.field,
        landmarks,
        camera: CameraModel::for_robot(&w.camera, &w.robot),
        frame_rate_hz: w.frame_rate_hz,
        start: scenario.announced_start(),
        seed,
        params,
    }
}

/// What the robot has of the frame `world` just stepped to (`obs` is that step's
/// observation): the frame when the world renders (none while penalized or when the frame
/// was dropped), the robot's own camera and sensor, odometry, and the field map `map`.
/// [`RobotView::percepts_from`] is this frame's capture when the robot gets the frame
/// (the run loop sets it to the capture of the percepts it hands the localizers).
pub fn view<'a>(world: &'a World, obs: &'a Observation, map: &'a FieldMap) -> RobotView<'a> {
    RobotView {
        frame_index: obs.frame_index,
        t_s: obs.t_s,
        // no frame while the robot is off the field for a penalty, nor when it was lost
        frame: (world.config().render && !obs.penalized && !obs.dropped).then(|| world.image()),
        camera: &obs.camera,
        head: obs.camera.joints(),
        sensor: obs.sensor,
        odometry: obs.odometry,
        fallen: obs.fallen,
        percepts_from: (!obs.penalized && !obs.dropped).then_some(robot::Capture {
            frame_index: obs.frame_index,
            t_s: obs.t_s,
        }),
        game_state: if obs.penalty_announced {
            robot::GameState::Penalized
        } else {
            robot::GameState::Playing
        },
        field: map,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use field::seed::stream_seed;

    /// Every purpose robot code derives a stream for today: each localizer's name (the
    /// particle filters use it) and each detector's (the GA variants use theirs).
    fn robot_purposes() -> Vec<&'static str> {
        localization::names()
            .into_iter()
            .chain(vision::names())
            .collect()
    }

    #[test]
    fn the_robot_seed_shares_no_stream_with_the_world() {
        for seed in [0, 1, 2, 3, 42, u64::MAX] {
            let world = world_root(seed);
            let robot = robot_seed(seed);
            assert_ne!(world, seed, "the world root is not the run seed");
            let world_streams: Vec<[u8; 32]> = WORLD_STREAMS
                .iter()
                .map(|p| stream_seed(world, p))
                .collect();
            for p in robot_purposes()
                .into_iter()
                .chain(WORLD_STREAMS.iter().copied())
            {
                let r = robot.stream(p);
                // not the world's streams, not the streams of the run seed itself
                assert!(!world_streams.contains(&r), "seed {seed}: robot stream {p}");
                assert_ne!(r, stream_seed(world, p), "seed {seed}: {p}");
                assert_ne!(r, stream_seed(seed, p), "seed {seed}: {p}");
            }
            // and the roots differ (a robot root equal to the world root would share every
            // stream)
            assert_ne!(robot, RobotSeed::from_root(world));
            assert_ne!(robot, RobotSeed::from_root(seed));
        }
    }

    #[test]
    fn the_roots_are_fixed_functions_of_the_run_seed() {
        assert_eq!(world_root(7), world_root(7));
        assert_eq!(robot_seed(7), robot_seed(7));
        assert_ne!(world_root(7), world_root(8));
        assert_ne!(robot_seed(7), robot_seed(8));
        // golden: SHA-256("fieldsim world root" || 1u64 LE), first 8 bytes LE (computed
        // independently); a change here changes every digest
        assert_eq!(world_root(1), 0x2c55_d6cb_e85d_da37);
        assert_eq!(robot_seed(1), RobotSeed::from_root(0x315f_fbc2_2fcd_a8bd));
    }
}
