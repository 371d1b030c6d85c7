//! The world and its step.
//!
//! # Physics
//! A top-down rapier2d world (no gravity, `enhanced-determinism`, f32 inside rapier,
//! f64 at this crate's interface). Dynamic bodies: the robot under test and every other
//! robot (footprint box → cuboid, circle → ball, mass from the preset, friction
//! [`ROBOT_FRICTION`], no restitution) and the ball (a dynamic ball of [`BALL_MASS_KG`],
//! restitution [`BALL_RESTITUTION`], rotation locked, rolling friction applied by us as a
//! constant deceleration `ball_rolling_decel_mps2` per tick). Static colliders: goal posts
//! (balls of the post diameter; the crossbar is overhead and the net is not modelled) or,
//! for the four-legged box goal, its two side walls and back wall; beacons (balls); and four
//! walls of [`CARPET_WALL_THICKNESS_M`] just outside the carpet so nothing leaves it.
//!
//! # One step
//! One camera frame is `substeps` fixed ticks of `dt = 1 / (frame_rate · substeps)`. The
//! tick counter is a `u64`; time is always derived as `tick as f64 · dt`, never summed.
//! Per step, in order:
//! 1. sensor controls (exposure, gain) requested by the *previous* command take effect;
//! 2. the scripted events of this frame fire (stable order of `config.events` by frame);
//! 3. `substeps` ticks: the walking engine moves its velocity towards the clamped command
//!    within the acceleration limits and sets the body's velocity (rotated into the field
//!    frame, plus any residual push slide); other robots follow their tours (below); the ball
//!    decelerates; the head joints move towards their targets; rapier resolves contacts;
//! 4. odometry: the believed motion (the integral of the walking engine's velocity, in the
//!    robot frame at the frame's start) with the noise of [`crate::odometry`] applied once;
//! 5. the frame is rendered (if `config.render`) with the robot's camera at capture.
//!
//! # Gross events
//! * blocked: the body is stopped by rapier while the walking engine (and so odometry)
//!   keeps going; [`GroundTruth::blocked`] when the robot advanced, along the believed
//!   direction, less than [`BLOCKED_RATIO`] of a believed step of at least
//!   [`BLOCKED_MIN_STEP_M`] (not reported on frames with a kidnap, fall or push slide);
//! * fall: the body lies still for `round(duration_s / dt)` ticks, the walking engine is
//!   reset and reports nothing, then the robot stands up facing `heading_after_rad` or its
//!   old heading plus a turn uniform in [−π, π) drawn from the stream `"events"` (drawn at
//!   the fall, always, so the stream does not depend on `heading_after_rad`);
//! * kidnap: the body is teleported, its velocity zeroed; the walking engine is untouched,
//!   so odometry reports nothing of it. The target is resolved from the true pose when the
//!   event fires ([`KidnapTarget`]: a pose, the mirrored pose, a random pose from the
//!   stream `"kidnap-random"` (at most [`MAX_RANDOM_DRAWS`] draws until one is clear), or
//!   an offset in the robot frame), then settled: a pose whose footprint hangs over the
//!   carpet edge, or stands on a post, goal wall, beacon or another robot (as it is at that
//!   moment), is replaced by the nearest clear one at the same heading (first the centre
//!   moved into the carpet, then rings of [`SETTLE_STEP_M`] around it). What was asked and
//!   where the robot landed are in [`World::kidnaps`];
//! * push: the impulse adds `impulse / mass` to a slide velocity that decays at
//!   [`PUSH_DECEL_MPS2`] (the feet's friction) and is added to the walking velocity each
//!   tick (setting the walking velocity every tick would otherwise cancel a rapier
//!   impulse after one tick);
//! * lighting: linear in time over `ramp_s` from the lighting at the event's start to the
//!   target (the gradient direction along the shorter arc), evaluated at each capture;
//! * blur and occluder: active at every capture with `tick ≤ fire_tick + round(duration/dt)`;
//!   blurs add up; a moving occluder ([`OccluderMotion`]) is placed at each capture where
//!   its motion has taken it `(tick − fire_tick) · dt` after it appeared (the renderer,
//!   the oracle and the detection scoring all read it there, through [`World::scene`]);
//! * kick: the ball's velocity is set, or changed by impulse / [`BALL_MASS_KG`], at the
//!   frame's start; then rapier (bounces off posts, walls and robots) and the rolling
//!   friction move it;
//! * exposure: sets the sensor's exposure at once (the robot may change it again with a
//!   later [`Command::sensor`]);
//! * odometry: the odometry noise model changes from this frame's odometry on;
//! * drop_frames: this frame and the next, `round(duration_s · frame_rate)` frames in
//!   all, are dropped ([`Observation::dropped`]); so is any frame with probability
//!   `drop_rate` (one uniform draw per frame from the stream `"frame-drop"`, made only
//!   when `drop_rate` > 0, on every frame so that a window does not shift the draws).
//!   A dropped frame is captured and rendered as usual (the image-noise stream is the
//!   same as without drops); it only never reaches the robot. A frame while penalized is
//!   not called dropped (no frame was captured);
//! * penalty: the robot is taken off the field for `round(duration_s / dt)` ticks: its
//!   body leaves the physics (nothing collides with it; the true pose stays where it was
//!   picked up, [`GroundTruth::penalized`] says it is off the field), the walking engine
//!   is stopped and reports nothing, a fall in progress ends, no frame is rendered
//!   ([`Observation::penalized`]: the harness hands the robot no frame, the oracle reports
//!   nothing); then it is put down at [`crate::event::penalty_return`], settled like a
//!   kidnap target, and that frame's events include `penalty-return`. An `announced`
//!   penalty is told to the robot ([`Observation::penalty_announced`] while it is off the
//!   field, cleared at the return frame), as the GameController tells it: penalized,
//!   then unpenalized, never where it is put down.
//!
//! # Other robots
//! Each stands at its start pose until its `start_delay_s` is over (`round(delay / dt)`
//! ticks), then walks its tour on ground truth: it turns towards the next waypoint at
//! [`OTHER_TURN_GAIN`] per radian of error (capped by its preset's turn rate) and walks
//! at its speed times the cosine of the error (nothing while facing away). Within
//! [`OTHER_REACH_M`] of a waypoint that has a heading it stops and turns on the spot until
//! it is within [`OTHER_HEADING_TOL_RAD`] of it; then it takes the next waypoint, after
//! the last one the first again (`looping`), or it stops for good (not `looping`).
//!
//! # Head
//! The head joints move towards the (range-clamped) targets at [`HEAD_YAW_SPEED_RPS`] and
//! [`HEAD_PITCH_SPEED_RPS`]; the mean yaw rate over the frame drives motion blur.

use crate::config::WorldConfig;
use crate::event::{Event, Kick, KidnapRecord, KidnapTarget, OccluderMotion, TimedEvent};
use crate::placement::{self, Shape};
use camera::{CameraModel, Frame, HeadJoints, SensorControls};
use field::{
    Footprint, GoalKind, Landmark, Material, Pose2, RobotSpec, Side, WalkCommand, angle_diff,
};
use glam::{DVec2, Vec2};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rapier2d::dynamics::{CoefficientCombineRule, RigidBodyBuilder, RigidBodyHandle};
use rapier2d::geometry::ColliderBuilder;
use rapier2d::math::{Pose as RPose, Rotation as RRot};
use rapier2d::pipeline::PhysicsWorld;
use render::{Clutter, FrameEffects, Lighting, Renderer, Scene, SceneRobot};
use std::f64::consts::PI;
use thiserror::Error;

/// Head yaw speed, rad/s.
pub const HEAD_YAW_SPEED_RPS: f64 = 6.0;
/// Head pitch speed, rad/s.
pub const HEAD_PITCH_SPEED_RPS: f64 = 4.0;
/// Deceleration of the slide a push gives the robot, m/s².
pub const PUSH_DECEL_MPS2: f64 = 2.0;
/// Ball mass, kg (*approximate*: the rules give none for the old balls).
pub const BALL_MASS_KG: f64 = 0.05;
/// Ball restitution (combined with the other collider by the maximum).
pub const BALL_RESTITUTION: f64 = 0.6;
/// Friction coefficient of robot bodies.
pub const ROBOT_FRICTION: f64 = 0.2;
/// Thickness of the invisible walls around the carpet, metres.
pub const CARPET_WALL_THICKNESS_M: f64 = 0.5;
/// A frame is `blocked` when the robot advanced less than this share of the believed step.
pub const BLOCKED_RATIO: f64 = 0.5;
/// Believed steps shorter than this (metres per frame) are never called blocked.
pub const BLOCKED_MIN_STEP_M: f64 = 0.002;
/// Turn-rate gain of the other robots' waypoint following, 1/s.
pub const OTHER_TURN_GAIN: f64 = 3.0;
/// Another robot switches to its next waypoint within this distance, metres.
pub const OTHER_REACH_M: f64 = 0.05;
/// Another robot at a waypoint with a heading turns until it is within this of the
/// heading before it walks on, radians (2.9°).
pub const OTHER_HEADING_TOL_RAD: f64 = 0.05;
/// Draws of a `random` kidnap target before the last one is settled instead.
pub const MAX_RANDOM_DRAWS: u32 = 1000;
/// Ring spacing of the search for the nearest clear pose when a kidnap target is not one
/// the robot may stand on, metres.
pub const SETTLE_STEP_M: f64 = 0.01;

/// Errors building or running a world.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SimError {
    /// The configuration is impossible.
    #[error("invalid world: {0}")]
    Invalid(String),
}

/// What the robot side sends each frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Command {
    /// Walk request.
    pub walk: WalkCommand,
    /// Head joint targets (clamped to the preset's ranges; the head moves at a finite speed).
    pub head: HeadJoints,
    /// New sensor controls (exposure, gain), applied from the next frame on. The robot
    /// cannot ask for other noise: that is the scenario's (`WorldConfig::sensor_noise`).
    pub sensor: Option<SensorControls>,
}

/// What the robot receives for one frame: nothing here comes from ground truth except
/// through its sensors.
#[derive(Debug, Clone, Copy)]
pub struct Observation {
    /// Frame index (0-based).
    pub frame_index: u64,
    /// Physics tick at the frame's capture.
    pub tick: u64,
    /// Time of capture, seconds (derived from `tick`).
    pub t_s: f64,
    /// Odometry: the motion since the previous frame as the walking engine believes it,
    /// in the robot frame of the previous frame.
    pub odometry: Pose2,
    /// The robot's own camera model at the capture, with measured head joints (the true
    /// ones plus the head-encoder noise, `WorldConfig::head_encoder_sigma_rad`).
    pub camera: CameraModel,
    /// Sensor controls the frame was captured with.
    pub sensor: SensorControls,
    /// The robot knows when it lies on the ground (its IMU tells it).
    pub fallen: bool,
    /// The robot is off the field for a penalty: no frame was captured (the harness hands
    /// the robot none) and odometry is zero.
    pub penalized: bool,
    /// The robot is told it is penalized (an `announced` penalty is in force, as the
    /// GameController tells a robot): true on the frames it is off the field for such a
    /// penalty, false from the frame of its return on. Never true without `penalized`.
    pub penalty_announced: bool,
    /// The frame was lost on its way to the robot (`drop_rate`, a `drop_frames` event):
    /// the harness hands the robot no image and no percepts of it; odometry is reported
    /// as usual.
    pub dropped: bool,
}

/// What only the harness sees.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// Frame index.
    pub frame_index: u64,
    /// Physics tick.
    pub tick: u64,
    /// True pose of the robot under test.
    pub pose: Pose2,
    /// True ball position.
    pub ball: Option<DVec2>,
    /// True poses of the other robots.
    pub others: Vec<Pose2>,
    /// Names of the events that fired at this frame (`kidnap`, `lighting`, ...).
    pub events: Vec<&'static str>,
    /// Whether the robot is blocked by a contact this frame.
    pub blocked: bool,
    /// Whether the robot lies on the ground.
    pub fallen: bool,
    /// Whether the robot is off the field for a penalty (its pose is where it was picked
    /// up).
    pub penalized: bool,
}

/// Another robot's state.
struct OtherState {
    body: RigidBodyHandle,
    tour: Vec<crate::OtherWaypoint>,
    next: usize,
    speed_mps: f64,
    max_turn_rps: f64,
    looping: bool,
    /// The first tick it walks on (`round(start_delay_s / dt)`).
    start_tick: u64,
    /// A non-looping tour is over: it stands at its last waypoint.
    done: bool,
}

/// A lighting ramp in progress.
#[derive(Debug, Clone, Copy)]
struct Ramp {
    from: Lighting,
    to: Lighting,
    start_tick: u64,
    ramp_s: f64,
}

/// The simulated world.
pub struct World {
    config: WorldConfig,
    dt: f64,
    events: Vec<TimedEvent>,
    next_event: usize,
    physics: PhysicsWorld,
    robot: RigidBodyHandle,
    others: Vec<OtherState>,
    ball: Option<RigidBodyHandle>,
    landmarks: Vec<Landmark>,
    /// The field's fixed obstacles (for settling kidnap targets).
    obstacles: Vec<Shape>,
    kidnaps: Vec<KidnapRecord>,
    // walking engine
    walk_vel: WalkCommand,
    push_vel: DVec2,
    fallen_until: Option<u64>,
    heading_after: f64,
    penalized_until: Option<u64>,
    penalty_side: Option<Side>,
    penalty_x_m: Option<f64>,
    penalty_announced: bool,
    returned: bool,
    // head, camera, sensor, light
    head: HeadJoints,
    head_yaw_rate_rps: f64,
    camera: CameraModel,
    sensor: SensorControls,
    pending_sensor: Option<SensorControls>,
    lighting: Lighting,
    ramp: Option<Ramp>,
    blurs: Vec<(u64, f64)>,
    occluder_ends: Vec<u64>,
    /// The active occluders as they appeared, when, and how they move (beside
    /// `occluders`, which holds them where they are at the last capture).
    occluder_motions: Vec<(Clutter, u64, OccluderMotion)>,
    occluders: Vec<Clutter>,
    scene_robots: Vec<SceneRobot>,
    // random streams
    /// The odometry noise in force (`config.odometry` until an `odometry` event).
    odo_noise: crate::OdometryNoise,
    odo_rng: ChaCha8Rng,
    event_rng: ChaCha8Rng,
    image_rng: ChaCha8Rng,
    kidnap_rng: ChaCha8Rng,
    /// Head-encoder noise (drawn only when `head_encoder_sigma_rad` > 0).
    encoder_rng: ChaCha8Rng,
    /// Frame drops (drawn only when `drop_rate` > 0).
    drop_rng: ChaCha8Rng,
    /// Frames before this index are dropped (`drop_frames` events).
    drop_until: u64,
    // output
    renderer: Option<Renderer>,
    frame: Frame,
    tick: u64,
    frame_index: u64,
    truth: GroundTruth,
    believed: Pose2,
    odometry: Pose2,
}

fn to_v(p: DVec2) -> Vec2 {
    Vec2::new(p.x as f32, p.y as f32)
}

fn rapier_pose(p: &Pose2) -> RPose {
    RPose::from_parts(
        to_v(p.position()),
        RRot::from_cos_sin_unchecked(libm::cos(p.theta) as f32, libm::sin(p.theta) as f32),
    )
}

fn collider_of(fp: &Footprint, mass_kg: f64) -> ColliderBuilder {
    let b = match *fp {
        Footprint::Box { length_m, width_m } => {
            ColliderBuilder::cuboid((length_m / 2.0) as f32, (width_m / 2.0) as f32)
        }
        Footprint::Circle { diameter_m } => ColliderBuilder::ball((diameter_m / 2.0) as f32),
    };
    b.mass(mass_kg as f32)
        .friction(ROBOT_FRICTION as f32)
        .restitution(0.0)
}

/// `v` moved towards `target` by at most `step`.
fn approach(v: f64, target: f64, step: f64) -> f64 {
    if target > v {
        (v + step).min(target)
    } else {
        (v - step).max(target)
    }
}

fn finite_or(v: f64, fallback: f64) -> f64 {
    if v.is_finite() { v } else { fallback }
}

/// The scene of a world with configuration `config`: its field and clutter, the other
/// robots, the ball (its centre a radius above the ground), the active occluders and the
/// light ([`World::scene`]; a free function so that `step` can render while it borrows
/// the renderer).
fn scene_of<'a>(
    config: &'a WorldConfig,
    robots: &'a [SceneRobot],
    ball: Option<DVec2>,
    occluders: &'a [Clutter],
    lighting: Lighting,
) -> Scene<'a> {
    Scene {
        field: &config.field,
        clutter: &config.clutter,
        robots,
        ball: ball.map(|b| b.extend(config.field.ball_diameter_m / 2.0)),
        occluders,
        lighting,
    }
}

impl World {
    /// Builds a world; the run seed derives every random stream. Fails with
    /// [`SimError::Invalid`] when [`WorldConfig::validate`] refuses the configuration.
    pub fn new(config: WorldConfig, seed: u64) -> Result<World, SimError> {
        config.validate()?;
        let dt = config.dt_s();
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vec2::ZERO;
        physics.integration_parameters.dt = dt as f32;

        let dynamic = |pose: &Pose2| {
            RigidBodyBuilder::dynamic()
                .pose(rapier_pose(pose))
                .can_sleep(false)
        };
        let (robot, _) = physics.insert(
            dynamic(&config.start),
            collider_of(&config.robot.footprint, config.robot.mass_kg),
        );
        let mut others = Vec::with_capacity(config.others.len());
        for o in &config.others {
            let (body, _) = physics.insert(
                dynamic(&o.start),
                collider_of(&o.spec.footprint, o.spec.mass_kg),
            );
            others.push(OtherState {
                body,
                tour: o.tour.clone(),
                next: 0,
                speed_mps: o.speed_mps.min(o.spec.max_forward_mps),
                max_turn_rps: o.spec.max_turn_rps,
                looping: o.looping,
                start_tick: (o.start_delay_s / dt).round() as u64,
                done: false,
            });
        }
        let field = &config.field;
        let ball_radius = field.ball_diameter_m / 2.0;
        let ball = config.ball.map(|b| {
            physics
                .insert(
                    RigidBodyBuilder::dynamic()
                        .translation(to_v(b))
                        .lock_rotations()
                        .can_sleep(false),
                    ColliderBuilder::ball(ball_radius as f32)
                        .mass(BALL_MASS_KG as f32)
                        .restitution(BALL_RESTITUTION as f32)
                        .restitution_combine_rule(CoefficientCombineRule::Max)
                        .friction(0.1),
                )
                .0
        });

        // static geometry
        let gx = -field.own_goal_line_x();
        let py = field.goal.post_centre_y_m;
        let thick = field.goal.post_diameter_m;
        for s in [-1.0, 1.0] {
            match field.goal.kind {
                GoalKind::Posts => {
                    for y in [-py, py] {
                        physics.insert_collider(
                            ColliderBuilder::ball((thick / 2.0) as f32)
                                .translation(to_v(DVec2::new(s * gx, y))),
                            None,
                        );
                    }
                }
                GoalKind::Box => {
                    let depth = field.goal.depth_m.max(thick);
                    for y in [-py, py] {
                        physics.insert_collider(
                            ColliderBuilder::cuboid((depth / 2.0) as f32, (thick / 2.0) as f32)
                                .translation(to_v(DVec2::new(s * (gx + depth / 2.0), y))),
                            None,
                        );
                    }
                    physics.insert_collider(
                        ColliderBuilder::cuboid((thick / 2.0) as f32, (py + thick / 2.0) as f32)
                            .translation(to_v(DVec2::new(s * (gx + depth + thick / 2.0), 0.0))),
                        None,
                    );
                }
            }
        }
        for b in &field.beacons {
            physics.insert_collider(
                ColliderBuilder::ball((b.diameter_m / 2.0) as f32)
                    .translation(to_v(DVec2::new(b.x_m, b.y_m))),
                None,
            );
        }
        let h = field.carpet_half_extent();
        let t = CARPET_WALL_THICKNESS_M;
        for s in [-1.0, 1.0] {
            physics.insert_collider(
                ColliderBuilder::cuboid((t / 2.0) as f32, (h.y + t) as f32)
                    .translation(to_v(DVec2::new(s * (h.x + t / 2.0), 0.0))),
                None,
            );
            physics.insert_collider(
                ColliderBuilder::cuboid((h.x + t) as f32, (t / 2.0) as f32)
                    .translation(to_v(DVec2::new(0.0, s * (h.y + t / 2.0)))),
                None,
            );
        }

        let mut events = config.events.clone();
        events.sort_by_key(|e| e.frame); // stable
        let n_occluders = events
            .iter()
            .filter(|e| matches!(e.event, Event::Occluder { .. }))
            .count();
        let n_blurs = events
            .iter()
            .filter(|e| matches!(e.event, Event::Blur { .. }))
            .count();
        let cam = &config.camera;
        let frame = Frame::new(cam.width, cam.height, cam.colour_space);
        let renderer = config.render.then(|| Renderer::new(cam.width, cam.height));
        let camera = CameraModel::for_robot(&config.camera, &config.robot);
        let rng = |purpose: &str| ChaCha8Rng::from_seed(field::seed::stream_seed(seed, purpose));
        let truth = GroundTruth {
            frame_index: 0,
            tick: 0,
            pose: config.start,
            ball: config.ball,
            others: config.others.iter().map(|o| o.start).collect(),
            events: Vec::with_capacity(events.len()),
            blocked: false,
            fallen: false,
            penalized: false,
        };
        let n_kidnaps = events
            .iter()
            .filter(|e| matches!(e.event, Event::Kidnap { .. }))
            .count();
        let mut world = World {
            landmarks: config.field.landmarks(),
            obstacles: placement::obstacles(&config.field, |x| x.to_string())
                .into_iter()
                .map(|o| o.1)
                .collect(),
            kidnaps: Vec::with_capacity(n_kidnaps),
            dt,
            events,
            next_event: 0,
            physics,
            robot,
            others,
            ball,
            walk_vel: WalkCommand::STOP,
            push_vel: DVec2::ZERO,
            fallen_until: None,
            heading_after: 0.0,
            penalized_until: None,
            penalty_side: None,
            penalty_x_m: None,
            penalty_announced: false,
            returned: false,
            head: HeadJoints::default(),
            head_yaw_rate_rps: 0.0,
            camera,
            sensor: config.sensor,
            pending_sensor: None,
            lighting: config.lighting,
            ramp: None,
            blurs: Vec::with_capacity(n_blurs),
            occluder_ends: Vec::with_capacity(n_occluders),
            occluder_motions: Vec::with_capacity(n_occluders),
            occluders: Vec::with_capacity(n_occluders),
            scene_robots: Vec::with_capacity(config.others.len()),
            odo_noise: config.odometry,
            odo_rng: rng("odometry"),
            event_rng: rng("events"),
            image_rng: rng("image-noise"),
            kidnap_rng: rng("kidnap-random"),
            encoder_rng: rng("head-encoder"),
            drop_rng: rng("frame-drop"),
            drop_until: 0,
            renderer,
            frame,
            tick: 0,
            frame_index: 0,
            truth,
            believed: Pose2::IDENTITY,
            odometry: Pose2::IDENTITY,
            config,
        };
        world.clamp_head_into_range();
        world.update_scene_robots();
        Ok(world)
    }

    /// The configuration.
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// The camera image of the last step (black when rendering is off). Kept inside the
    /// world so that stepping allocates nothing.
    pub fn image(&self) -> &Frame {
        &self.frame
    }

    /// Ground truth at the last capture (before the first step: the start state, with
    /// frame index and tick 0).
    pub fn truth(&self) -> &GroundTruth {
        &self.truth
    }

    /// The other robots as the renderer and the top view draw them, at the last capture.
    pub fn scene_robots(&self) -> &[SceneRobot] {
        &self.scene_robots
    }

    /// The lighting at the last capture.
    pub fn lighting(&self) -> Lighting {
        self.lighting
    }

    /// The sensor controls of the last capture (or the start controls).
    pub fn sensor(&self) -> SensorControls {
        self.sensor
    }

    /// Scripted occluder panels active at the last capture.
    pub fn occluders(&self) -> &[Clutter] {
        &self.occluders
    }

    /// The true ball position at the last capture.
    pub fn ball(&self) -> Option<DVec2> {
        self.truth.ball
    }

    /// The ball's radius, metres.
    pub fn ball_radius_m(&self) -> f64 {
        self.config.field.ball_diameter_m / 2.0
    }

    /// The robot's camera model at the last capture (the same as the observation's).
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// Head joints at the last capture.
    pub fn head(&self) -> HeadJoints {
        self.head
    }

    /// The kidnaps so far, in firing order: the target, the pose it fired at, the pose
    /// it resolved to and where the robot landed.
    pub fn kidnaps(&self) -> &[KidnapRecord] {
        &self.kidnaps
    }

    /// The field's landmark map, computed once (`config().field.landmarks()`).
    pub fn landmarks(&self) -> &[Landmark] {
        &self.landmarks
    }

    /// Physics ticks simulated so far.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// Simulated time, seconds: `tick as f64 · dt`.
    pub fn t_s(&self) -> f64 {
        self.tick as f64 * self.dt
    }

    /// Index of the next frame to be stepped (= frames stepped so far).
    pub fn frame_index(&self) -> u64 {
        self.frame_index
    }

    /// True when `config.frames` frames have been stepped.
    pub fn finished(&self) -> bool {
        self.frame_index >= self.config.frames
    }

    /// The walking engine's current velocity (after clamping and acceleration limits).
    pub fn walk_velocity(&self) -> WalkCommand {
        self.walk_vel
    }

    /// The noise-free believed motion of the last frame (what odometry reported before
    /// its noise): for harness diagnostics and tests, not for the robot side.
    pub fn believed_odometry(&self) -> Pose2 {
        self.believed
    }

    /// The scene at the last capture (for the top view and for rendering elsewhere).
    /// The one place a world's scene is assembled: `step` renders it, snapshots draw it
    /// from above.
    pub fn scene(&self) -> Scene<'_> {
        scene_of(
            &self.config,
            &self.scene_robots,
            self.truth.ball,
            &self.occluders,
            self.lighting,
        )
    }

    fn body_pose(&self, h: RigidBodyHandle) -> Pose2 {
        let b = &self.physics.bodies[h];
        let t = b.translation();
        let r = b.rotation();
        Pose2::new(
            f64::from(t.x),
            f64::from(t.y),
            libm::atan2(f64::from(r.im), f64::from(r.re)),
        )
    }

    fn set_body_pose(&mut self, h: RigidBodyHandle, p: &Pose2) {
        let b = &mut self.physics.bodies[h];
        b.set_position(rapier_pose(p), true);
        b.set_linvel(Vec2::ZERO, true);
        b.set_angvel(0.0, true);
    }

    fn update_scene_robots(&mut self) {
        self.scene_robots.clear();
        for (i, o) in self.config.others.iter().enumerate() {
            let pose = self.body_pose(self.others[i].body);
            self.scene_robots.push(SceneRobot {
                pose,
                footprint: o.spec.footprint,
                height_m: o.spec.body_height_m,
                material: Material::RobotBody,
            });
        }
    }

    fn clamp_head_into_range(&mut self) {
        let r = &self.config.robot;
        self.head.yaw_rad = self
            .head
            .yaw_rad
            .clamp(r.head_yaw_range_rad[0], r.head_yaw_range_rad[1]);
        self.head.pitch_rad = self
            .head
            .pitch_rad
            .clamp(r.head_pitch_range_rad[0], r.head_pitch_range_rad[1]);
    }

    /// Ticks covering `duration_s`, rounded to the nearest tick.
    fn ticks_of(&self, duration_s: f64) -> u64 {
        (duration_s / self.dt).round() as u64
    }

    fn lighting_at(&self, tick: u64) -> Lighting {
        let Some(r) = self.ramp else {
            return self.lighting;
        };
        let elapsed = (tick - r.start_tick) as f64 * self.dt;
        let a = if r.ramp_s <= 0.0 {
            1.0
        } else {
            (elapsed / r.ramp_s).min(1.0)
        };
        let lerp = |x: f64, y: f64| x + (y - x) * a;
        Lighting {
            illuminance: lerp(r.from.illuminance, r.to.illuminance),
            colour_temperature_k: lerp(r.from.colour_temperature_k, r.to.colour_temperature_k),
            gradient: lerp(r.from.gradient, r.to.gradient),
            gradient_direction_rad: r.from.gradient_direction_rad
                + angle_diff(r.to.gradient_direction_rad, r.from.gradient_direction_rad) * a,
        }
    }

    fn fire(&mut self, event: &Event) {
        let tick = self.tick;
        match event {
            Event::Kidnap { to } => {
                let from = self.body_pose(self.robot);
                let blocked = self.blocked_shapes();
                let wanted = match *to {
                    KidnapTarget::At(p) => p,
                    KidnapTarget::Mirror => Pose2::new(-from.x, -from.y, from.theta + PI),
                    KidnapTarget::By(d) => from.compose(&d),
                    KidnapTarget::Random => self.random_pose(&blocked),
                };
                let landed = self.settle(&wanted, &blocked).unwrap_or(from);
                let h = self.robot;
                self.set_body_pose(h, &landed);
                self.push_vel = DVec2::ZERO;
                self.kidnaps.push(KidnapRecord {
                    frame: self.frame_index,
                    target: *to,
                    from,
                    wanted,
                    landed,
                });
            }
            Event::Lighting { target, ramp_s } => {
                let from = self.lighting_at(tick);
                self.lighting = from;
                self.ramp = Some(Ramp {
                    from,
                    to: *target,
                    start_tick: tick,
                    ramp_s: *ramp_s,
                });
            }
            Event::Push { impulse_ns } => {
                self.push_vel += *impulse_ns / self.config.robot.mass_kg;
            }
            Event::Fall {
                duration_s,
                heading_after_rad,
            } => {
                let turn: f64 = self.event_rng.random_range(-PI..PI);
                let old = self.body_pose(self.robot).theta;
                self.heading_after = heading_after_rad.unwrap_or(old + turn);
                let until = tick + self.ticks_of(*duration_s);
                self.fallen_until = Some(self.fallen_until.map_or(until, |u| u.max(until)));
                self.walk_vel = WalkCommand::STOP;
            }
            Event::Blur { px, duration_s } => {
                let end = tick + self.ticks_of(*duration_s);
                self.blurs.push((end, *px));
            }
            Event::Occluder {
                panel,
                duration_s,
                motion,
            } => {
                let end = tick + self.ticks_of(*duration_s);
                self.occluder_ends.push(end);
                self.occluders.push(panel.clone());
                self.occluder_motions
                    .push((panel.clone(), tick, motion.clone()));
            }
            Event::Kick { kick } => {
                if let Some(h) = self.ball {
                    let b = &mut self.physics.bodies[h];
                    let v = b.linvel();
                    let v = DVec2::new(f64::from(v.x), f64::from(v.y));
                    let v = match *kick {
                        Kick::Velocity(v) => v,
                        Kick::Impulse(i) => v + i / BALL_MASS_KG,
                    };
                    b.set_linvel(to_v(v), true);
                }
            }
            Event::Exposure { exposure_ms } => {
                self.sensor.exposure_ms = *exposure_ms;
            }
            Event::Odometry { noise } => {
                self.odo_noise = *noise;
            }
            Event::DropFrames { duration_s } => {
                let n = (duration_s * self.config.frame_rate_hz).round() as u64;
                self.drop_until = self.drop_until.max(self.frame_index + n.max(1));
            }
            Event::Penalty {
                duration_s,
                side,
                x_m,
                announced,
            } => {
                let until = tick + self.ticks_of(*duration_s);
                // a penalty that lengthens an announced one keeps it announced
                self.penalty_announced =
                    *announced || (self.penalized_until.is_some() && self.penalty_announced);
                self.penalized_until = Some(self.penalized_until.map_or(until, |u| u.max(until)));
                self.penalty_side = *side;
                self.penalty_x_m = *x_m;
                self.walk_vel = WalkCommand::STOP;
                self.push_vel = DVec2::ZERO;
                self.fallen_until = None;
                let b = &mut self.physics.bodies[self.robot];
                b.set_linvel(Vec2::ZERO, true);
                b.set_angvel(0.0, true);
                b.set_enabled(false);
            }
        }
    }

    /// Puts a penalized robot back when its time off the field is over.
    fn maybe_return(&mut self) {
        if let Some(until) = self.penalized_until
            && self.tick >= until
        {
            self.penalized_until = None;
            let field = &self.config.field;
            let at = self.body_pose(self.robot);
            let side = self.penalty_side.unwrap_or(match self.truth.ball {
                Some(b) if b.y >= 0.0 => Side::Right,
                Some(_) => Side::Left,
                None if at.y >= 0.0 => Side::Left,
                None => Side::Right,
            });
            let x = self
                .penalty_x_m
                .unwrap_or_else(|| crate::event::penalty_return_x(field));
            let wanted = crate::event::penalty_return(field, side, x);
            let blocked = self.blocked_shapes();
            let landed = self.settle(&wanted, &blocked).unwrap_or(at);
            let h = self.robot;
            self.physics.bodies[h].set_enabled(true);
            self.set_body_pose(h, &landed);
            self.returned = true;
            self.penalty_announced = false;
        }
    }

    /// What a kidnapped robot may not be put down on: the field's obstacles and the other
    /// robots where they are now.
    fn blocked_shapes(&self) -> Vec<Shape> {
        let mut out = self.obstacles.clone();
        for (i, o) in self.config.others.iter().enumerate() {
            out.push(placement::footprint(
                &o.spec,
                &self.body_pose(self.others[i].body),
            ));
        }
        out
    }

    /// A `random` kidnap target: a uniform heading, then a uniform position in the region
    /// the footprint fits the carpet at that heading, drawn again while it is not clear.
    fn random_pose(&mut self, blocked: &[Shape]) -> Pose2 {
        let (field, spec) = (&self.config.field, &self.config.robot);
        let mut p = Pose2::IDENTITY;
        for _ in 0..MAX_RANDOM_DRAWS {
            let theta: f64 = self.kidnap_rng.random_range(-PI..PI);
            let a = placement::allowed_half_extent(field, spec, &Pose2::new(0.0, 0.0, theta))
                .max(DVec2::ZERO);
            let x: f64 = self.kidnap_rng.random_range(-1.0..=1.0) * a.x;
            let y: f64 = self.kidnap_rng.random_range(-1.0..=1.0) * a.y;
            p = Pose2::new(x, y, theta);
            if placement::clear(field, spec, &p, blocked) {
                break;
            }
        }
        p
    }

    /// `wanted` when the robot may stand there, else the nearest pose at its heading where
    /// it may: its centre moved into the carpet, then rings of [`SETTLE_STEP_M`] around
    /// that; `None` when no pose on the carpet is clear at that heading.
    fn settle(&self, wanted: &Pose2, blocked: &[Shape]) -> Option<Pose2> {
        let (field, spec) = (&self.config.field, &self.config.robot);
        if !wanted.is_finite() {
            return None;
        }
        if placement::clear(field, spec, wanted, blocked) {
            return Some(*wanted);
        }
        let a = placement::allowed_half_extent(field, spec, wanted).max(DVec2::ZERO);
        let c = DVec2::new(wanted.x.clamp(-a.x, a.x), wanted.y.clamp(-a.y, a.y));
        let at = |p: DVec2| Pose2::new(p.x, p.y, wanted.theta);
        if placement::clear(field, spec, &at(c), blocked) {
            return Some(at(c));
        }
        let rings = (2.0 * a.length() / SETTLE_STEP_M).ceil() as u32;
        for k in 1..=rings {
            let r = f64::from(k) * SETTLE_STEP_M;
            let n = ((2.0 * PI * f64::from(k)).ceil() as u32).max(8);
            for j in 0..n {
                let phi = 2.0 * PI * f64::from(j) / f64::from(n);
                let p = at(c + DVec2::new(r * libm::cos(phi), r * libm::sin(phi)));
                if placement::clear(field, spec, &p, blocked) {
                    return Some(p);
                }
            }
        }
        None
    }

    /// Stands the robot up when its time on the ground is over.
    fn maybe_get_up(&mut self) {
        if let Some(until) = self.fallen_until
            && self.tick >= until
        {
            self.fallen_until = None;
            let mut p = self.body_pose(self.robot);
            p.theta = field::wrap_angle(self.heading_after);
            let h = self.robot;
            self.set_body_pose(h, &p);
        }
    }

    /// One physics tick.
    fn tick_once(&mut self, target: &WalkCommand, head: &HeadJoints, walked: &mut bool) {
        let dt = self.dt;
        self.maybe_get_up();
        self.maybe_return();
        let penalized = self.penalized_until.is_some();
        let fallen = self.fallen_until.is_some();
        let spec = &self.config.robot;

        // walking engine
        if fallen || penalized {
            self.walk_vel = WalkCommand::STOP;
        } else {
            let v = &mut self.walk_vel;
            let dvx = target.vx_mps - v.vx_mps;
            let dvy = target.vy_mps - v.vy_mps;
            let dv = (dvx * dvx + dvy * dvy).sqrt();
            let max_dv = spec.max_accel_mps2 * dt;
            if dv <= max_dv {
                v.vx_mps = target.vx_mps;
                v.vy_mps = target.vy_mps;
            } else {
                v.vx_mps += dvx * (max_dv / dv);
                v.vy_mps += dvy * (max_dv / dv);
            }
            v.omega_rps = approach(v.omega_rps, target.omega_rps, spec.max_turn_accel_rps2 * dt);
            let w = *v;
            if w.vx_mps != 0.0 || w.vy_mps != 0.0 || w.omega_rps != 0.0 {
                *walked = true;
                self.believed = self.believed.compose(&Pose2::new(
                    w.vx_mps * dt,
                    w.vy_mps * dt,
                    w.omega_rps * dt,
                ));
            }
        }

        // head
        self.head.yaw_rad = approach(self.head.yaw_rad, head.yaw_rad, HEAD_YAW_SPEED_RPS * dt);
        self.head.pitch_rad = approach(
            self.head.pitch_rad,
            head.pitch_rad,
            HEAD_PITCH_SPEED_RPS * dt,
        );

        // the robot's body
        let pose = self.body_pose(self.robot);
        let (s, c) = (libm::sin(pose.theta), libm::cos(pose.theta));
        let w = self.walk_vel;
        let v_field = DVec2::new(c * w.vx_mps - s * w.vy_mps, s * w.vx_mps + c * w.vy_mps);
        let v = v_field + self.push_vel;
        if !penalized {
            let b = &mut self.physics.bodies[self.robot];
            b.set_linvel(to_v(v), true);
            b.set_angvel(w.omega_rps as f32, true);
        }
        let p = self.push_vel.length();
        if p > 0.0 {
            let left = (p - PUSH_DECEL_MPS2 * dt).max(0.0);
            self.push_vel *= left / p;
        }

        // other robots
        let tick = self.tick;
        for i in 0..self.others.len() {
            let pose = self.body_pose(self.others[i].body);
            let o = &mut self.others[i];
            let (mut lin, mut ang) = (DVec2::ZERO, 0.0);
            if !o.tour.is_empty() && !o.done && tick >= o.start_tick {
                let max_turn = o.max_turn_rps;
                let turn = |err: f64| (OTHER_TURN_GAIN * err).clamp(-max_turn, max_turn);
                let mut d = o.tour[o.next].position - pose.position();
                let mut turning = false;
                if d.length() < OTHER_REACH_M {
                    // arrived: turn to the waypoint's heading first, if it has one
                    let err = o.tour[o.next]
                        .heading_rad
                        .map_or(0.0, |h| angle_diff(h, pose.theta));
                    if err.abs() > OTHER_HEADING_TOL_RAD {
                        ang = turn(err);
                        turning = true;
                    } else if !o.looping && o.next + 1 == o.tour.len() {
                        o.done = true;
                    } else {
                        o.next = (o.next + 1) % o.tour.len();
                        d = o.tour[o.next].position - pose.position();
                    }
                }
                if !turning && !o.done && d.length() >= OTHER_REACH_M {
                    let err = angle_diff(libm::atan2(d.y, d.x), pose.theta);
                    ang = turn(err);
                    let fwd = o.speed_mps * libm::cos(err).max(0.0);
                    lin = pose.heading() * fwd;
                }
            }
            let b = &mut self.physics.bodies[o.body];
            b.set_linvel(to_v(lin), true);
            b.set_angvel(ang as f32, true);
        }

        // ball: rolling friction
        if let Some(h) = self.ball {
            let b = &mut self.physics.bodies[h];
            let v = b.linvel();
            let s = f64::from(v.length());
            if s > 0.0 {
                let left = (s - self.config.ball_rolling_decel_mps2 * dt).max(0.0);
                b.set_linvel(v * (left / s) as f32, true);
            }
        }

        self.physics.step();
        self.tick += 1;
    }

    /// Advances one camera frame under `command` and returns what the robot observes and
    /// the ground truth at the capture.
    pub fn step(&mut self, command: &Command) -> (Observation, GroundTruth) {
        // 1. sensor settings requested last frame
        if let Some(s) = self.pending_sensor.take() {
            self.sensor = s;
        }
        if let Some(s) = command.sensor {
            self.pending_sensor = Some(s.clamped(self.sensor));
        }

        // 2. events of this frame
        self.truth.events.clear();
        let mut disturbed = false;
        // the timeline is taken out while its events fire (no clone, no allocation)
        let events = std::mem::take(&mut self.events);
        while self.next_event < events.len() && events[self.next_event].frame <= self.frame_index {
            let event = &events[self.next_event].event;
            self.fire(event);
            disturbed |= matches!(event, Event::Kidnap { .. } | Event::Fall { .. });
            self.truth.events.push(event.kind());
            self.next_event += 1;
        }
        self.events = events;
        // frame drops: one draw per frame when drops are random, whatever else happens
        let random_drop =
            self.config.drop_rate > 0.0 && self.drop_rng.random::<f64>() < self.config.drop_rate;
        let dropped_now = random_drop || self.frame_index < self.drop_until;

        // 3. ticks
        let spec = &self.config.robot;
        let target = WalkCommand {
            vx_mps: finite_or(command.walk.vx_mps, 0.0)
                .clamp(-spec.max_backward_mps, spec.max_forward_mps),
            vy_mps: finite_or(command.walk.vy_mps, 0.0)
                .clamp(-spec.max_side_mps, spec.max_side_mps),
            omega_rps: finite_or(command.walk.omega_rps, 0.0)
                .clamp(-spec.max_turn_rps, spec.max_turn_rps),
        };
        let head = HeadJoints {
            yaw_rad: finite_or(command.head.yaw_rad, self.head.yaw_rad)
                .clamp(spec.head_yaw_range_rad[0], spec.head_yaw_range_rad[1]),
            pitch_rad: finite_or(command.head.pitch_rad, self.head.pitch_rad)
                .clamp(spec.head_pitch_range_rad[0], spec.head_pitch_range_rad[1]),
        };
        let start_pose = self.body_pose(self.robot);
        let yaw0 = self.head.yaw_rad;
        disturbed |= self.push_vel != DVec2::ZERO
            || self.fallen_until.is_some()
            || self.penalized_until.is_some();
        self.believed = Pose2::IDENTITY;
        let mut walked = false;
        for _ in 0..self.config.substeps {
            self.tick_once(&target, &head, &mut walked);
        }
        self.maybe_get_up();
        self.maybe_return();
        let penalized = self.penalized_until.is_some();
        if std::mem::take(&mut self.returned) {
            self.truth.events.push("penalty-return");
            disturbed = true;
        }
        let frame_dt = self.config.frame_dt_s();
        self.head_yaw_rate_rps = (self.head.yaw_rad - yaw0) / frame_dt;

        // 4. odometry
        let noise = self.odo_noise;
        let n: [f64; 3] = [
            self.odo_rng.sample(StandardNormal),
            self.odo_rng.sample(StandardNormal),
            self.odo_rng.sample(StandardNormal),
        ];
        let b = self.believed;
        self.odometry = if walked {
            let [sx, sy, st] = noise.noise.sigmas(&b);
            Pose2::new(
                b.x * (1.0 + noise.bias_x) + sx * n[0],
                b.y * (1.0 + noise.bias_y) + sy * n[1],
                b.theta + noise.bias_theta_rps * frame_dt + st * n[2],
            )
        } else {
            Pose2::IDENTITY
        };

        // 5. state at capture
        let tick = self.tick;
        if self.ramp.is_some() {
            self.lighting = self.lighting_at(tick);
            if self
                .ramp
                .is_some_and(|r| (tick - r.start_tick) as f64 * self.dt >= r.ramp_s)
            {
                self.lighting = self.ramp.map(|r| r.to).unwrap_or(self.lighting);
                self.ramp = None;
            }
        }
        self.blurs.retain(|b| tick <= b.0);
        let mut i = 0;
        while i < self.occluders.len() {
            if tick > self.occluder_ends[i] {
                self.occluders.remove(i);
                self.occluder_ends.remove(i);
                self.occluder_motions.remove(i);
            } else {
                let (base, fired, motion) = &self.occluder_motions[i];
                if !matches!(motion, OccluderMotion::Still) {
                    let [a, b] = [DVec2::from(base.from_m), DVec2::from(base.to_m)];
                    let d = motion.offset((a + b) / 2.0, (tick - fired) as f64 * self.dt);
                    let o = &mut self.occluders[i];
                    o.from_m = (a + d).to_array();
                    o.to_m = (b + d).to_array();
                }
                i += 1;
            }
        }
        let pose = self.body_pose(self.robot);
        let fallen = self.fallen_until.is_some();
        let blocked = if disturbed || fallen {
            false
        } else {
            let bt = DVec2::new(b.x, b.y);
            let bl = bt.length();
            let actual = start_pose.between(&pose);
            bl >= BLOCKED_MIN_STEP_M
                && DVec2::new(actual.x, actual.y).dot(bt) / bl < BLOCKED_RATIO * bl
        };
        self.update_scene_robots();
        self.camera.set_pose(self.head, 0.0);
        self.truth.frame_index = self.frame_index;
        self.truth.tick = tick;
        self.truth.pose = pose;
        self.truth.ball = self.ball.map(|h| {
            let t = self.physics.bodies[h].translation();
            DVec2::new(f64::from(t.x), f64::from(t.y))
        });
        self.truth.others.clear();
        for r in &self.scene_robots {
            self.truth.others.push(r.pose);
        }
        self.truth.blocked = blocked;
        self.truth.fallen = fallen;
        self.truth.penalized = penalized;

        // 6. render (nothing while the robot is off the field: the frame keeps the last
        // capture, and the harness hands the robot none)
        if let Some(renderer) = self.renderer.as_mut().filter(|_| !penalized) {
            // [`World::scene`], borrowing only the fields the renderer does not write
            let scene = scene_of(
                &self.config,
                &self.scene_robots,
                self.truth.ball,
                &self.occluders,
                self.lighting,
            );
            let effects = FrameEffects {
                head_yaw_rate_rps: self.head_yaw_rate_rps,
                extra_blur_px: self.blurs.iter().map(|b| b.1).sum(),
                noise: self.config.sensor_noise,
            };
            renderer.render(
                &scene,
                &self.camera,
                &pose,
                &self.sensor,
                &effects,
                &mut self.image_rng,
                &mut self.frame,
            );
        }

        // the robot's camera model: the joints as its encoders read them
        let mut camera = self.camera;
        let enc = self.config.head_encoder_sigma_rad;
        if enc > 0.0 {
            let n: [f64; 2] = [
                self.encoder_rng.sample(StandardNormal),
                self.encoder_rng.sample(StandardNormal),
            ];
            let measured = HeadJoints {
                yaw_rad: self.head.yaw_rad + enc * n[0],
                pitch_rad: self.head.pitch_rad + enc * n[1],
            };
            camera.set_pose(measured, 0.0);
        }
        let obs = Observation {
            frame_index: self.frame_index,
            tick,
            t_s: tick as f64 * self.dt,
            odometry: self.odometry,
            camera,
            sensor: self.sensor,
            fallen,
            penalized,
            penalty_announced: penalized && self.penalty_announced,
            dropped: dropped_now && !penalized,
        };
        self.frame_index += 1;
        (obs, self.truth.clone())
    }

    /// The spec of the robot under test.
    pub fn robot(&self) -> &RobotSpec {
        &self.config.robot
    }
}
