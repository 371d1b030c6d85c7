//! The harness's side of the robot boundary: the one place that turns what the harness
//! has (the scenario, the world, the run seed) into what robot code may have (crate
//! `robot`):
//!
//! * [`setup`]: a [`RobotSetup`] from the scenario: its field map (no clutter), the
//!   robot's camera at rest, the frame rate, the announced start pose, the robot seed;
//! * [`view`]: a [`RobotView`] from the world's [`Observation`] and the frame it rendered;
//! * [`robot_seed`] and [`world_root`]: the two roots every random stream of a run is
//!   derived from (robot side and world side).

use crate::scenario::Scenario;
use camera::CameraModel;
use field::{FieldMap, Landmark, Params};
use robot::{RobotSeed, RobotSetup, RobotView};
use sim::{Observation, World};

/// The root of the world's random streams (odometry, image noise, events, oracle) for
/// run `seed`.
pub fn world_root(seed: u64) -> u64 {
    seed
}

/// The robot's own seed for run `seed` (MCL particles, GA populations, ...).
pub fn robot_seed(seed: u64) -> RobotSeed {
    RobotSeed::from_root(seed)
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
        start: Some(w.start),
        seed,
        params,
    }
}

/// What the robot has of the frame `world` just stepped to (`obs` is that step's
/// observation): the frame when the world renders, the robot's own camera and sensor,
/// odometry, and the field map `map`.
pub fn view<'a>(world: &'a World, obs: &'a Observation, map: &'a FieldMap) -> RobotView<'a> {
    RobotView {
        frame_index: obs.frame_index,
        t_s: obs.t_s,
        frame: world.config().render.then(|| world.image()),
        camera: &obs.camera,
        head: obs.camera.joints(),
        sensor: obs.sensor,
        odometry: obs.odometry,
        fallen: obs.fallen,
        field: map,
    }
}
