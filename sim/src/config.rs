//! Everything a world is built from. The harness fills this from a scenario file.

use crate::event::{Event, Kick, KidnapTarget, OccluderMotion, TimedEvent};
use crate::odometry::OdometryNoise;
use crate::world::SimError;
use camera::{CameraPreset, SensorControls};
use field::params::Real;
use field::{FieldMap, Footprint, Pose2, RobotSpec};
use glam::DVec2;
use render::{Clutter, Lighting, SensorNoise};

/// Another robot on the field: an obstacle and occluder that walks its own tour.
#[derive(Debug, Clone, PartialEq)]
pub struct OtherRobot {
    /// Name used in logs.
    pub name: String,
    /// Robot model.
    pub spec: RobotSpec,
    /// Start pose.
    pub start: Pose2,
    /// Waypoints it walks (on ground truth); empty = stands still.
    pub tour: Vec<OtherWaypoint>,
    /// Walking speed along its tour, m/s (capped by the preset).
    pub speed_mps: f64,
    /// Start again from the first waypoint after the last (`true`), or stop at the last.
    pub looping: bool,
    /// Time it stands still at its start pose before it walks, seconds (0 = walks from
    /// the first tick).
    pub start_delay_s: f64,
}

/// A waypoint of another robot's tour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OtherWaypoint {
    /// Position, field frame, metres.
    pub position: DVec2,
    /// Heading to turn to on arrival (field frame, radians), before it walks on; `None`:
    /// it walks on at once.
    pub heading_rad: Option<f64>,
}

impl From<DVec2> for OtherWaypoint {
    fn from(position: DVec2) -> OtherWaypoint {
        OtherWaypoint {
            position,
            heading_rad: None,
        }
    }
}

/// A complete world description.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldConfig {
    /// The field map (what a team knows of the field).
    pub field: FieldMap,
    /// Clutter beyond the carpet: panels that can fool colour filters. The world's, not the
    /// map's: the renderer draws it and the detection evaluation counts it as an occluder,
    /// robot code never receives it.
    pub clutter: Vec<Clutter>,
    /// The robot under test.
    pub robot: RobotSpec,
    /// Its camera.
    pub camera: CameraPreset,
    /// Camera frames per second (the run loop's rate).
    pub frame_rate_hz: f64,
    /// Physics ticks per camera frame.
    pub substeps: u32,
    /// Number of camera frames to simulate.
    pub frames: u64,
    /// True start pose of the robot under test.
    pub start: Pose2,
    /// Odometry noise model.
    pub odometry: OdometryNoise,
    /// Other robots.
    pub others: Vec<OtherRobot>,
    /// Ball start position, if there is a ball.
    pub ball: Option<DVec2>,
    /// Rolling-friction deceleration of the ball, m/s².
    pub ball_rolling_decel_mps2: f64,
    /// Lighting at the start.
    pub lighting: Lighting,
    /// Camera sensor controls (exposure, gain) at the start; the robot may change them.
    pub sensor: SensorControls,
    /// The camera sensor's noise: the world's, fixed for the run (the robot cannot ask
    /// for other noise).
    pub sensor_noise: SensorNoise,
    /// σ of the head-encoder (joint-angle) noise, radians: the head yaw and pitch the
    /// robot's camera model reports (`Observation::camera`) differ from the joints the
    /// frame was rendered with by an independent normal deviate of this σ per joint and
    /// frame (0 = exact encoders, no draw).
    pub head_encoder_sigma_rad: f64,
    /// Probability that a camera frame is lost on its way to the robot (0 = none, no
    /// draw): each frame is dropped independently with this probability, drawn from the
    /// world's stream `frame-drop` ([`drop_rate_key`]). A dropped frame is still
    /// captured, but the robot gets no image and no percepts of it
    /// (`Observation::dropped`); odometry arrives.
    pub drop_rate: f64,
    /// Whether frames are rendered (off only for oracle-only sweeps).
    pub render: bool,
    /// Scripted events, sorted by frame.
    pub events: Vec<TimedEvent>,
}

impl WorldConfig {
    /// Physics tick length, seconds.
    pub fn dt_s(&self) -> f64 {
        1.0 / (self.frame_rate_hz * f64::from(self.substeps))
    }

    /// Default sub-steps for a frame rate: at least 4, and a physics rate of ≥ 120 Hz.
    pub fn default_substeps(frame_rate_hz: f64) -> u32 {
        ((120.0 / frame_rate_hz).ceil() as u32).max(4)
    }

    /// Length of one camera frame, seconds (`substeps · dt`).
    pub fn frame_dt_s(&self) -> f64 {
        1.0 / self.frame_rate_hz
    }

    /// A small, noise-free configuration for a field preset, for tests and examples:
    /// the field's era robot and camera (`four-legged-2007` → `aibo-ers7`, `spl-2008` →
    /// `nao-v3`, `spl-2020` → `nao-v6`), 30 frames/s with the default sub-steps, 300
    /// frames, start at (−1, 0) facing +x, no odometry noise, no other robots, no ball
    /// (rolling deceleration 0.4 m/s² if one is added), nominal light and sensor,
    /// rendering off, no events.
    pub fn example(field_preset: &str) -> Result<WorldConfig, SimError> {
        let field = FieldMap::preset(field_preset).map_err(|e| SimError::Invalid(e.to_string()))?;
        let robot_name = match field_preset {
            "four-legged-2007" => "aibo-ers7",
            "spl-2008" => "nao-v3",
            _ => "nao-v6",
        };
        let robot = RobotSpec::preset(robot_name).map_err(|e| SimError::Invalid(e.to_string()))?;
        let camera =
            CameraPreset::preset(&robot.camera).map_err(|e| SimError::Invalid(e.to_string()))?;
        Ok(WorldConfig {
            field,
            clutter: vec![],
            robot,
            camera,
            frame_rate_hz: 30.0,
            substeps: Self::default_substeps(30.0),
            frames: 300,
            start: Pose2::new(-1.0, 0.0, 0.0),
            odometry: OdometryNoise::none(),
            others: vec![],
            ball: None,
            ball_rolling_decel_mps2: 0.4,
            lighting: Lighting::default(),
            sensor: SensorControls::default(),
            sensor_noise: SensorNoise::default(),
            head_encoder_sigma_rad: 0.0,
            drop_rate: 0.0,
            render: false,
            events: vec![],
        })
    }

    /// Checks that the world is possible: positive frame rate and sub-steps, valid field,
    /// camera and robot presets, every start pose, waypoint, ball and kidnap target on the
    /// carpet, lighting and sensor settings in their documented ranges, finite
    /// non-negative durations. The message names the offending key.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |msg: String| Err(SimError::Invalid(msg));
        if !(self.frame_rate_hz.is_finite() && self.frame_rate_hz > 0.0) {
            return bad(format!(
                "frame_rate_hz = {} must be finite and > 0",
                self.frame_rate_hz
            ));
        }
        if self.substeps == 0 {
            return bad("substeps = 0: at least one physics tick per frame".into());
        }
        if !(self.dt_s().is_finite() && self.dt_s() > 0.0) {
            return bad(format!(
                "physics tick dt = {} s is not positive",
                self.dt_s()
            ));
        }
        self.field
            .validate()
            .map_err(|e| SimError::Invalid(e.to_string()))?;
        self.camera
            .validate()
            .map_err(|e| SimError::Invalid(e.to_string()))?;
        validate_robot("robot", &self.robot)?;
        let on_carpet = |what: &str, p: DVec2| {
            if p.is_finite() && self.field.on_carpet(p) {
                Ok(())
            } else {
                let h = self.field.carpet_half_extent();
                bad(format!(
                    "{what} = ({}, {}) is off the carpet (|x| <= {}, |y| <= {})",
                    p.x, p.y, h.x, h.y
                ))
            }
        };
        if !self.start.is_finite() {
            return bad(format!("start = {:?} is not finite", self.start));
        }
        on_carpet("start", self.start.position())?;
        for (i, o) in self.others.iter().enumerate() {
            validate_robot(&format!("others[{i}] `{}`", o.name), &o.spec)?;
            if !o.start.is_finite() {
                return bad(format!("others[{i}].start = {:?} is not finite", o.start));
            }
            on_carpet(&format!("others[{i}].start"), o.start.position())?;
            for (j, w) in o.tour.iter().enumerate() {
                on_carpet(&format!("others[{i}].tour[{j}]"), w.position)?;
                if w.heading_rad.is_some_and(|h| !h.is_finite()) {
                    return bad(format!("others[{i}].tour[{j}].heading_rad is not finite"));
                }
            }
            if !(o.start_delay_s.is_finite() && o.start_delay_s >= 0.0) {
                return bad(format!(
                    "others[{i}].start_delay_s = {} must be finite and >= 0",
                    o.start_delay_s
                ));
            }
            if !(o.speed_mps.is_finite() && o.speed_mps >= 0.0) {
                return bad(format!(
                    "others[{i}].speed_mps = {} must be finite and >= 0",
                    o.speed_mps
                ));
            }
        }
        if let Some(b) = self.ball {
            on_carpet("ball", b)?;
        }
        if !(self.ball_rolling_decel_mps2.is_finite() && self.ball_rolling_decel_mps2 >= 0.0) {
            return bad(format!(
                "ball_rolling_decel_mps2 = {} must be finite and >= 0",
                self.ball_rolling_decel_mps2
            ));
        }
        validate_lighting("lighting", &self.lighting)?;
        validate_sensor("sensor", &self.sensor, &self.sensor_noise)?;
        let enc = head_encoder_key();
        if !enc.allows(self.head_encoder_sigma_rad.to_degrees()) {
            return bad(format!(
                "sensor.head_encoder_sigma_deg = {} must be in [0, 10]",
                self.head_encoder_sigma_rad.to_degrees()
            ));
        }
        if !drop_rate_key().allows(self.drop_rate) {
            return bad(format!(
                "sensor.drop_rate = {} must be in [0, 1]",
                self.drop_rate
            ));
        }
        validate_odometry(&self.odometry)?;
        let duration = |key: String, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                bad(format!("{key} = {v} must be finite and >= 0"))
            }
        };
        for (i, e) in self.events.iter().enumerate() {
            let key = format!("events[{i}] ({} at frame {})", e.event.kind(), e.frame);
            match &e.event {
                Event::Kidnap { to } => match to {
                    KidnapTarget::At(to) => {
                        if !to.is_finite() {
                            return bad(format!("{key}: to = {to:?} is not finite"));
                        }
                        on_carpet(&format!("{key}: to"), to.position())?;
                    }
                    KidnapTarget::By(by) => {
                        if !by.is_finite() {
                            return bad(format!("{key}: by = {by:?} is not finite"));
                        }
                    }
                    KidnapTarget::Mirror | KidnapTarget::Random => {}
                },
                Event::Lighting { target, ramp_s } => {
                    validate_lighting(&format!("{key}: target"), target)?;
                    duration(format!("{key}: ramp_s"), *ramp_s)?;
                }
                Event::Push { impulse_ns } => {
                    if !impulse_ns.is_finite() {
                        return bad(format!("{key}: impulse_ns is not finite"));
                    }
                }
                Event::Fall {
                    duration_s,
                    heading_after_rad,
                } => {
                    duration(format!("{key}: duration_s"), *duration_s)?;
                    if heading_after_rad.is_some_and(|h| !h.is_finite()) {
                        return bad(format!("{key}: heading_after_rad is not finite"));
                    }
                }
                Event::Blur { px, duration_s } => {
                    duration(format!("{key}: px"), *px)?;
                    duration(format!("{key}: duration_s"), *duration_s)?;
                }
                Event::Occluder {
                    panel,
                    duration_s,
                    motion,
                } => {
                    duration(format!("{key}: duration_s"), *duration_s)?;
                    match motion {
                        OccluderMotion::Still => {}
                        OccluderMotion::Velocity(v) => {
                            if !v.is_finite() {
                                return bad(format!("{key}: velocity is not finite"));
                            }
                        }
                        OccluderMotion::Path { points, speed_mps } => {
                            if points.is_empty() || !points.iter().all(|p| p.is_finite()) {
                                return bad(format!(
                                    "{key}: a path needs at least one point, all finite"
                                ));
                            }
                            if !(speed_mps.is_finite() && *speed_mps > 0.0) {
                                return bad(format!(
                                    "{key}: path speed_mps = {speed_mps} must be finite and > 0"
                                ));
                            }
                        }
                    }
                    let finite = panel
                        .from_m
                        .iter()
                        .chain(panel.to_m.iter())
                        .all(|v| v.is_finite());
                    if !(finite
                        && panel.bottom_m.is_finite()
                        && panel.top_m.is_finite()
                        && panel.top_m > panel.bottom_m)
                    {
                        return bad(format!(
                            "{key}: panel must have finite ends and top_m > bottom_m"
                        ));
                    }
                }
                Event::Kick { kick } => {
                    if self.ball.is_none() {
                        return bad(format!("{key}: a kick needs a ball (`ball` is None)"));
                    }
                    let (Kick::Velocity(v) | Kick::Impulse(v)) = kick;
                    if !v.is_finite() {
                        return bad(format!("{key}: {kick:?} is not finite"));
                    }
                }
                Event::Odometry { noise } => {
                    if let Err(SimError::Invalid(m)) = validate_odometry(noise) {
                        return bad(format!("{key}: {m}"));
                    }
                }
                Event::Penalty {
                    duration_s, x_m, ..
                } => {
                    duration(format!("{key}: duration_s"), *duration_s)?;
                    if let Some(x) = x_m {
                        on_carpet(&format!("{key}: x_m"), DVec2::new(*x, 0.0))?;
                    }
                }
                Event::DropFrames { duration_s } => {
                    duration(format!("{key}: duration_s"), *duration_s)?;
                    if (duration_s * self.frame_rate_hz).round() < 1.0 {
                        return bad(format!(
                            "{key}: duration_s = {duration_s} drops no frame: at least half \
                             a frame ({} s)",
                            0.5 / self.frame_rate_hz
                        ));
                    }
                }
                Event::Exposure { exposure_ms } => {
                    if !sensor_keys()[0].allows(*exposure_ms) {
                        return bad(format!(
                            "{key}: exposure_ms = {exposure_ms} must be in [0.1, 100]"
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

fn validate_robot(what: &str, r: &RobotSpec) -> Result<(), SimError> {
    let bad = |key: &str, v: f64, allowed: &str| {
        Err(SimError::Invalid(format!(
            "{what} `{}`: {key} = {v} must be {allowed}",
            r.name
        )))
    };
    match r.footprint {
        Footprint::Box { length_m, width_m } => {
            for (k, v) in [
                ("footprint.length_m", length_m),
                ("footprint.width_m", width_m),
            ] {
                if !(v.is_finite() && v > 0.0 && v < 10.0) {
                    return bad(k, v, "in (0, 10) m");
                }
            }
        }
        Footprint::Circle { diameter_m } => {
            if !(diameter_m.is_finite() && diameter_m > 0.0 && diameter_m < 10.0) {
                return bad("footprint.diameter_m", diameter_m, "in (0, 10) m");
            }
        }
    }
    let positive = [
        ("mass_kg", r.mass_kg),
        ("body_height_m", r.body_height_m),
        ("camera_height_m", r.camera_height_m),
        ("max_accel_mps2", r.max_accel_mps2),
        ("max_turn_accel_rps2", r.max_turn_accel_rps2),
    ];
    for (k, v) in positive {
        if !(v.is_finite() && v > 0.0) {
            return bad(k, v, "finite and > 0");
        }
    }
    let nonneg = [
        ("max_forward_mps", r.max_forward_mps),
        ("max_backward_mps", r.max_backward_mps),
        ("max_side_mps", r.max_side_mps),
        ("max_turn_rps", r.max_turn_rps),
    ];
    for (k, v) in nonneg {
        if !(v.is_finite() && v >= 0.0) {
            return bad(k, v, "finite and >= 0");
        }
    }
    for (k, [lo, hi]) in [
        ("head_yaw_range_rad", r.head_yaw_range_rad),
        ("head_pitch_range_rad", r.head_pitch_range_rad),
    ] {
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return bad(k, lo, "a finite range [lo, hi] with lo <= hi");
        }
    }
    Ok(())
}

/// The numeric keys of `[lighting]` (and of a `lighting` event) with their ranges: the
/// scenario loader checks a file against them and [`WorldConfig::validate`] a
/// configuration, so a value the loader accepts always runs. The defaults are
/// [`Lighting::default`]'s; `gradient_direction_deg` is any finite angle (wrapped).
pub fn lighting_keys() -> [Real; 3] {
    let d = Lighting::default();
    [
        Real::new(
            "illuminance",
            d.illuminance,
            0.0..=20.0,
            "",
            "relative to the calibration level",
        )
        .above_min(),
        Real::new(
            "colour_temperature_k",
            d.colour_temperature_k,
            2000.0..=12000.0,
            "K",
            "warmer (lower) light looks yellower",
        ),
        Real::new(
            "gradient",
            d.gradient,
            -0.9..=0.9,
            "",
            "relative illuminance change per half carpet length along the direction",
        ),
    ]
}

/// The keys of `[sensor]` with their ranges (see [`lighting_keys`]); `exposure_ms` is
/// also the range of an `exposure` event.
pub fn sensor_keys() -> [Real; 4] {
    let d = SensorControls::default();
    let n = SensorNoise::default();
    [
        Real::new(
            "exposure_ms",
            d.exposure_ms,
            camera::EXPOSURE_MS_RANGE,
            "ms",
            "shutter time",
        ),
        Real::new("gain", d.gain, 0.25..=16.0, "", "analogue gain"),
        Real::new(
            "read_noise",
            n.read_noise,
            0.0..=0.1,
            "full scale",
            "read-noise σ at gain 1",
        ),
        Real::new(
            "shot_noise",
            n.shot_noise,
            0.0..=0.01,
            "full scale",
            "shot-noise variance per unit signal",
        ),
    ]
}

/// The `[sensor]` key of the head-encoder noise ([`WorldConfig::head_encoder_sigma_rad`],
/// declared in degrees).
pub fn head_encoder_key() -> Real {
    Real::new(
        "head_encoder_sigma_deg",
        0.0,
        0.0..=10.0,
        "deg",
        "head-encoder σ: the measured head yaw and pitch differ from the true joints by \
         this per joint and frame",
    )
}

/// The `[sensor]` key of the frame-drop probability ([`WorldConfig::drop_rate`]).
pub fn drop_rate_key() -> Real {
    Real::new(
        "drop_rate",
        0.0,
        0.0..=1.0,
        "",
        "probability that a camera frame is lost on its way to the robot (no image, no \
         percepts; odometry still arrives)",
    )
}

fn validate_lighting(what: &str, l: &Lighting) -> Result<(), SimError> {
    let [il, ct, gr] = lighting_keys();
    let ok = il.allows(l.illuminance)
        && ct.allows(l.colour_temperature_k)
        && gr.allows(l.gradient)
        && l.gradient_direction_rad.is_finite();
    if ok {
        Ok(())
    } else {
        Err(SimError::Invalid(format!(
            "{what} = {l:?}: illuminance must be in (0, 20], colour_temperature_k in \
             [2000, 12000], gradient in [-0.9, 0.9], gradient_direction_rad finite"
        )))
    }
}

fn validate_sensor(what: &str, s: &SensorControls, n: &SensorNoise) -> Result<(), SimError> {
    let [ex, ga, rn, sn] = sensor_keys();
    let ok = ex.allows(s.exposure_ms)
        && ga.allows(s.gain)
        && rn.allows(n.read_noise)
        && sn.allows(n.shot_noise);
    if ok {
        Ok(())
    } else {
        Err(SimError::Invalid(format!(
            "{what} = {s:?}, {n:?}: exposure_ms must be in [0.1, 100], gain in [0.25, 16], \
             read_noise in [0, 0.1], shot_noise in [0, 0.01]"
        )))
    }
}

fn validate_odometry(o: &OdometryNoise) -> Result<(), SimError> {
    for (d, v) in crate::odometry::keys().iter().zip(o.values()) {
        if !crate::odometry::in_range(d, v) {
            let shown = if d.is_angle() { v.to_degrees() } else { v };
            return Err(SimError::Invalid(format!(
                "odometry.{} = {shown} {}: allowed {} ..= {}",
                d.key, d.unit, d.min, d.max
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The configuration with one `[odometry]` value set as the loader sets it (angles
    /// converted to radians).
    fn with_odometry(i: usize, file_value: f64) -> WorldConfig {
        let d = &crate::odometry::keys()[i];
        let v = if d.is_angle() {
            file_value.to_radians()
        } else {
            file_value
        };
        let mut values = OdometryNoise::default().values();
        values[i] = v;
        let [x, y, t, tm, xf, yf, tf, bx, by, bt] = values;
        let mut cfg = WorldConfig::example("four-legged-2007").unwrap();
        cfg.odometry = OdometryNoise {
            noise: field::MotionNoise {
                x_per_m: x,
                y_per_m: y,
                theta_per_rad: t,
                theta_rad_per_m: tm,
                x_floor_m: xf,
                y_floor_m: yf,
                theta_floor_rad: tf,
            },
            bias_x: bx,
            bias_y: by,
            bias_theta_rps: bt,
        };
        cfg
    }

    #[test]
    fn every_declared_odometry_extreme_is_a_valid_world_and_beyond_is_not() {
        // before the loader and the world shared one table, bias_theta_deg_per_s = 90
        // (documented) failed every run: the world allowed |bias| < 1 rad/s
        for (i, d) in crate::odometry::keys().iter().enumerate() {
            for v in [d.min, d.max] {
                with_odometry(i, v)
                    .validate()
                    .unwrap_or_else(|e| panic!("odometry.{} = {v}: {e}", d.key));
            }
            let e = with_odometry(i, d.max * 1.01 + 0.01)
                .validate()
                .unwrap_err();
            assert!(e.to_string().contains(d.key), "{e}");
        }
    }
}
