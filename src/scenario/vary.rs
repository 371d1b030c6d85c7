//! `[vary]`: per-seed variation of a scenario. A loaded [`Scenario`] holds the written
//! values and a [`Vary`]; [`Scenario::for_seed`] draws, for one run seed, the start pose,
//! the tour's waypoints, the events' times, the absolute kidnap targets and offsets and the other
//! robots' start poses and tours, the occluders' places and motions and the kicks'
//! velocities, and returns the scenario that run uses, with the drawn values in
//! [`Scenario::drawn`] (recorded in `summary.json` as `vary`).
//!
//! Every group of draws has its own world-side random stream
//! (`field::seed::stream_seed(world_root, "vary-start")`, `"vary-waypoints"`,
//! `"vary-events"`, `"vary-kidnaps"`, `"vary-others"`, `"vary-occluders"`,
//! `"vary-kicks"`), so a new draw never shifts
//! another stream, and no other stream (odometry, image noise, events, the robot's) sees
//! a draw. Same seed ⇒ same draws ⇒ bit-identical run.
//!
//! Drawn values obey the rules written ones do (a pose on the carpet, its footprint
//! inside the carpet and clear of posts, goal walls, beacons and other robots; a
//! waypoint on the carpet; an event on one of the run's frames). A draw that breaks one
//! is drawn again from the same stream (so deterministically), up to [`MAX_DRAWS`]
//! times; if none of them is valid the run is refused with a [`VaryError`] naming the
//! value and the region drawn from.

use super::check::{self, footprint, overlap, placement};
use super::{Scenario, ScenarioError};
use field::Pose2;
use glam::DVec2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use sim::{Event, KidnapTarget};

/// Draws of one value before the run is refused.
pub const MAX_DRAWS: u32 = 1000;

/// A range of heading offsets, degrees, added to the written heading: uniform in
/// `[lo, hi]`.
pub type DegRange = [f64; 2];

/// What `[vary]` asks for (all zero: nothing varies).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vary {
    /// The start position: uniform in a disc of this radius around `[start]`, m.
    pub start_radius_m: f64,
    /// The start heading: `[start] theta_deg` plus a uniform offset in this range, deg.
    pub start_theta_deg: DegRange,
    /// Each tour waypoint: uniform in a disc of this radius around the written one, m.
    pub waypoint_jitter_m: f64,
    /// Each event's time: `at_s` plus a uniform offset in `[-x, x]`, s.
    pub event_jitter_s: f64,
    /// Each absolute kidnap target (`to = { … }`): uniform in a disc of this radius, m.
    pub kidnap_radius_m: f64,
    /// Each absolute kidnap target's heading: plus a uniform offset in this range, deg.
    pub kidnap_theta_deg: DegRange,
    /// Each other robot's start position: uniform in a disc of this radius, m.
    pub others_radius_m: f64,
    /// Each other robot's start heading: plus a uniform offset in this range, deg.
    pub others_theta_deg: DegRange,
    /// Each other robot's tour waypoint: uniform in a disc of this radius, m.
    pub others_waypoint_jitter_m: f64,
    /// Each occluder's place (its panel moved by one offset, uniform in a disc of this
    /// radius) and each point of its path (each its own offset), m.
    pub occluder_radius_m: f64,
    /// Each moving occluder's velocity (plus a vector uniform in a disc of this radius)
    /// or path speed (plus a uniform offset in `[-x, x]`, kept > 0), m/s.
    pub occluder_velocity_mps: f64,
    /// Each kick's velocity: plus a vector uniform in a disc of this radius, m/s (an
    /// impulse kick: plus one uniform in a disc of this radius × the ball's mass, N·s).
    pub kick_velocity_mps: f64,
}

impl Vary {
    /// True when nothing varies (no `[vary]` table, or every key 0).
    pub fn is_none(&self) -> bool {
        *self == Vary::default()
    }
}

/// A pose as recorded in `summary.json`: metres and degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DrawnPose {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
    /// Heading, degrees.
    pub theta_deg: f64,
}

impl From<&Pose2> for DrawnPose {
    fn from(p: &Pose2) -> DrawnPose {
        DrawnPose {
            x_m: p.x,
            y_m: p.y,
            theta_deg: p.theta.to_degrees(),
        }
    }
}

/// A point as recorded in `summary.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DrawnPoint {
    /// x, m.
    pub x_m: f64,
    /// y, m.
    pub y_m: f64,
}

impl From<DVec2> for DrawnPoint {
    fn from(p: DVec2) -> DrawnPoint {
        DrawnPoint { x_m: p.x, y_m: p.y }
    }
}

/// One event's drawn time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrawnEvent {
    /// The event's kind.
    pub kind: String,
    /// When it fires: its frame's time, s.
    pub at_s: f64,
    /// Its frame.
    pub frame: u64,
}

/// Another robot's drawn start and tour.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrawnOther {
    /// Its name.
    pub name: String,
    /// Start pose.
    pub start: DrawnPose,
    /// Tour waypoints.
    pub tour: Vec<DrawnPoint>,
}

/// An occluder as drawn (`summary.json`'s `vary.occluders`, in firing order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrawnOccluder {
    /// One end of the panel's base where it appears, m.
    pub from: DrawnPoint,
    /// The other end, m.
    pub to: DrawnPoint,
    /// Its velocity (`velocity_mps`), m/s; absent when it does not move so.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub velocity_mps: Option<DrawnPoint>,
    /// Its path's points (`path_m`), m; empty when it has none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<DrawnPoint>,
    /// Its speed along the path, m/s; absent without a path.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_mps: Option<f64>,
}

/// A kick as drawn (`summary.json`'s `vary.kicks`, in firing order): the velocity it
/// sets (m/s) or the impulse it adds (N·s), as `x_m`, `y_m` of a [`DrawnPoint`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DrawnKick {
    /// `velocity` or `impulse`.
    pub kind: String,
    /// The vector: m/s for a velocity, N·s for an impulse.
    pub value: DrawnPoint,
}

/// The values one run seed drew (`summary.json`'s `vary`): what the run used, whether or
/// not the key that varies it is set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Drawn {
    /// Start pose of the robot under test.
    pub start: DrawnPose,
    /// Its tour's waypoints (positions; headings are the written ones).
    pub waypoints: Vec<DrawnPoint>,
    /// Every event, in firing order.
    pub events: Vec<DrawnEvent>,
    /// The absolute kidnap targets (`to = { … }`), in firing order.
    pub kidnap_targets: Vec<DrawnPose>,
    /// The kidnap offsets (`by = { … }`), in firing order (absent when there are none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kidnap_offsets: Vec<DrawnPose>,
    /// The other robots.
    pub others: Vec<DrawnOther>,
    /// The occluders, in firing order (absent when the scenario has none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub occluders: Vec<DrawnOccluder>,
    /// The kicks, in firing order (absent when the scenario has none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kicks: Vec<DrawnKick>,
    /// Draws refused by the validity rules and drawn again (all groups together).
    pub redraws: u32,
}

/// A seed for which no valid value could be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{scenario}: seed {seed}: `[vary]` drew no valid {what} in {MAX_DRAWS} draws: {rule}; \
     allowed: a region (a smaller radius or heading range) where valid values are common"
)]
pub struct VaryError {
    /// The scenario's name.
    pub scenario: String,
    /// The run seed.
    pub seed: u64,
    /// The value (`the start pose`, `events[1]'s time`).
    pub what: String,
    /// The last draw's refusal.
    pub rule: String,
}

/// Uniform in a disc of radius `r` around `c` (no draw when `r` is 0).
fn in_disc(rng: &mut ChaCha8Rng, c: DVec2, r: f64) -> DVec2 {
    if r <= 0.0 {
        return c;
    }
    let u: f64 = rng.random_range(0.0..1.0);
    let phi: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
    let d = r * u.sqrt();
    c + DVec2::new(d * libm::cos(phi), d * libm::sin(phi))
}

/// `theta` plus a uniform offset in `range` degrees (no draw when the range is `[0, 0]`).
fn turned(rng: &mut ChaCha8Rng, theta: f64, range: DegRange) -> f64 {
    if range == [0.0, 0.0] {
        return theta;
    }
    let off = if range[0] == range[1] {
        range[0]
    } else {
        rng.random_range(range[0]..=range[1])
    };
    field::wrap_angle(theta + off.to_radians())
}

/// Draws until `valid` accepts (at most [`MAX_DRAWS`] times).
fn draw_valid<T>(
    redraws: &mut u32,
    what: &dyn Fn() -> String,
    mut draw: impl FnMut() -> T,
    mut valid: impl FnMut(&T) -> Result<(), String>,
    fail: &dyn Fn(String, String) -> VaryError,
) -> Result<T, VaryError> {
    let mut last = String::new();
    for i in 0..MAX_DRAWS {
        let v = draw();
        match valid(&v) {
            Ok(()) => {
                *redraws += i;
                return Ok(v);
            }
            Err(e) => last = e,
        }
    }
    Err(fail(what(), last))
}

impl Scenario {
    /// The scenario run `seed` uses: the written one when nothing varies, else with the
    /// values drawn from the world-side streams of `world_root` (see the module docs) and
    /// recorded in [`Scenario::drawn`].
    pub fn for_seed(&self, seed: u64, world_root: u64) -> Result<Scenario, VaryError> {
        if self.vary.is_none() {
            return Ok(self.clone());
        }
        let v = self.vary;
        let stream =
            |purpose: &str| ChaCha8Rng::from_seed(field::seed::stream_seed(world_root, purpose));
        let fail = |what: String, rule: String| VaryError {
            scenario: self.name.clone(),
            seed,
            what,
            rule,
        };
        let mut out = self.clone();
        let mut redraws = 0;
        let w = &self.world;
        let msg = |i: super::doc::Issue| i.message;

        // the start pose, clear of the other robots' written starts
        let mut rng = stream("vary-start");
        let start = draw_valid(
            &mut redraws,
            &|| "start pose".to_string(),
            || {
                let p = in_disc(&mut rng, w.start.position(), v.start_radius_m);
                let t = turned(&mut rng, w.start.theta, v.start_theta_deg);
                Pose2::new(p.x, p.y, t)
            },
            |p| {
                placement(&w.field, &w.robot, "start", "the drawn start pose", p).map_err(msg)?;
                let own = footprint(&w.robot, p);
                match w
                    .others
                    .iter()
                    .find(|o| overlap(&own, &footprint(&o.spec, &o.start)))
                {
                    Some(o) => Err(format!("the drawn start pose overlaps {}", o.name)),
                    None => Ok(()),
                }
            },
            &fail,
        )?;
        out.world.start = start;

        // the tour
        let mut rng = stream("vary-waypoints");
        for (i, wp) in out.tour.waypoints.iter_mut().enumerate() {
            let c = wp.position;
            wp.position = draw_valid(
                &mut redraws,
                &|| format!("position of waypoint {i}"),
                || in_disc(&mut rng, c, v.waypoint_jitter_m),
                |p| check::on_carpet(&w.field, "tour", "the drawn waypoint", *p).map_err(msg),
                &fail,
            )?;
        }

        // the other robots: clear of the drawn start and of each other
        let mut rng = stream("vary-others");
        let own = footprint(&w.robot, &start);
        for i in 0..out.world.others.len() {
            let o = out.world.others[i].clone();
            let placed: Vec<_> = out.world.others[..i]
                .iter()
                .map(|q| footprint(&q.spec, &q.start))
                .collect();
            let s = draw_valid(
                &mut redraws,
                &|| format!("start pose of {}", o.name),
                || {
                    let p = in_disc(&mut rng, o.start.position(), v.others_radius_m);
                    Pose2::new(
                        p.x,
                        p.y,
                        turned(&mut rng, o.start.theta, v.others_theta_deg),
                    )
                },
                |p| {
                    placement(&w.field, &o.spec, "others", "the drawn start pose", p)
                        .map_err(msg)?;
                    let shape = footprint(&o.spec, p);
                    if overlap(&shape, &own) {
                        return Err("it overlaps the robot under test".to_string());
                    }
                    if placed.iter().any(|q| overlap(&shape, q)) {
                        return Err("it overlaps another robot".to_string());
                    }
                    Ok(())
                },
                &fail,
            )?;
            let mut tour = Vec::with_capacity(o.tour.len());
            for (j, c) in o.tour.iter().enumerate() {
                let position = draw_valid(
                    &mut redraws,
                    &|| format!("waypoint {j} of {}", o.name),
                    || in_disc(&mut rng, c.position, v.others_waypoint_jitter_m),
                    |p| check::on_carpet(&w.field, "others", "the drawn waypoint", *p).map_err(msg),
                    &fail,
                )?;
                // headings are the written ones
                tour.push(sim::OtherWaypoint { position, ..*c });
            }
            out.world.others[i].start = s;
            out.world.others[i].tour = tour;
        }

        // event times, then absolute kidnap targets
        let fps = w.frame_rate_hz;
        let mut rng = stream("vary-events");
        for (i, e) in out.world.events.iter_mut().enumerate() {
            if v.event_jitter_s <= 0.0 {
                break;
            }
            let at = e.frame as f64 / fps;
            e.frame = draw_valid(
                &mut redraws,
                &|| format!("time of events[{i}] (in firing order)"),
                || {
                    let t = at + rng.random_range(-v.event_jitter_s..=v.event_jitter_s);
                    (t * fps).round()
                },
                |f| {
                    if *f >= 0.0 && (*f as u64) < w.frames {
                        Ok(())
                    } else {
                        Err(format!(
                            "the drawn frame {f} is not one of the run's frames 0..={}",
                            w.frames - 1
                        ))
                    }
                },
                &fail,
            )? as u64;
        }
        // stable: events drawn onto the same frame keep their written order
        out.world.events.sort_by_key(|e| e.frame);
        let mut rng = stream("vary-kidnaps");
        let mut kidnap_targets = Vec::new();
        let mut kidnap_offsets = Vec::new();
        for (i, e) in out.world.events.iter_mut().enumerate() {
            match &mut e.event {
                Event::Kidnap {
                    to: KidnapTarget::At(to),
                } => {
                    let c = *to;
                    *to = draw_valid(
                        &mut redraws,
                        &|| format!("kidnap target of events[{i}] (in firing order)"),
                        || {
                            let p = in_disc(&mut rng, c.position(), v.kidnap_radius_m);
                            Pose2::new(p.x, p.y, turned(&mut rng, c.theta, v.kidnap_theta_deg))
                        },
                        |p| {
                            placement(&w.field, &w.robot, "to", "the drawn kidnap target", p)
                                .map_err(msg)
                        },
                        &fail,
                    )?;
                    kidnap_targets.push(DrawnPose::from(&*to));
                }
                // an offset varies like a target (where it lands is settled at the event)
                Event::Kidnap {
                    to: KidnapTarget::By(by),
                } => {
                    let p = in_disc(&mut rng, by.position(), v.kidnap_radius_m);
                    *by = Pose2::new(p.x, p.y, turned(&mut rng, by.theta, v.kidnap_theta_deg));
                    kidnap_offsets.push(DrawnPose::from(&*by));
                }
                // `mirror` and `random` are not jittered: the twin pose is the point of
                // the one, and the other is drawn anew per seed already
                _ => {}
            }
        }

        // occluders: place, path, velocity or speed
        let mut rng = stream("vary-occluders");
        let mut occluders = Vec::new();
        for (i, e) in out.world.events.iter_mut().enumerate() {
            let Event::Occluder { panel, motion, .. } = &mut e.event else {
                continue;
            };
            let what = |part: &str| format!("{part} of events[{i}] (in firing order)");
            let coord = |p: DVec2| {
                if p.x.abs() <= 100.0 && p.y.abs() <= 100.0 {
                    Ok(())
                } else {
                    Err(format!(
                        "the drawn point ({}, {}) is beyond ±100 m",
                        check::fmt_num(p.x),
                        check::fmt_num(p.y)
                    ))
                }
            };
            let (a, b) = (DVec2::from(panel.from_m), DVec2::from(panel.to_m));
            let d = draw_valid(
                &mut redraws,
                &|| what("the occluder's place"),
                || in_disc(&mut rng, DVec2::ZERO, v.occluder_radius_m),
                |d| coord(a + *d).and(coord(b + *d)),
                &fail,
            )?;
            panel.from_m = (a + d).to_array();
            panel.to_m = (b + d).to_array();
            let mut drawn = DrawnOccluder {
                from: DrawnPoint::from(a + d),
                to: DrawnPoint::from(b + d),
                velocity_mps: None,
                path: Vec::new(),
                speed_mps: None,
            };
            match motion {
                sim::OccluderMotion::Still => {}
                sim::OccluderMotion::Velocity(vel) => {
                    let c = *vel;
                    *vel = draw_valid(
                        &mut redraws,
                        &|| what("the occluder's velocity"),
                        || in_disc(&mut rng, c, v.occluder_velocity_mps),
                        |w| {
                            if w.x.abs() <= 10.0 && w.y.abs() <= 10.0 {
                                Ok(())
                            } else {
                                Err("a drawn velocity component is beyond ±10 m/s".into())
                            }
                        },
                        &fail,
                    )?;
                    drawn.velocity_mps = Some(DrawnPoint::from(*vel));
                }
                sim::OccluderMotion::Path { points, speed_mps } => {
                    for p in points.iter_mut() {
                        let c = *p;
                        *p = draw_valid(
                            &mut redraws,
                            &|| what("a path point"),
                            || in_disc(&mut rng, c, v.occluder_radius_m),
                            |q| coord(*q),
                            &fail,
                        )?;
                        drawn.path.push(DrawnPoint::from(*p));
                    }
                    let c = *speed_mps;
                    let dv = v.occluder_velocity_mps;
                    *speed_mps = draw_valid(
                        &mut redraws,
                        &|| what("the occluder's path speed"),
                        || {
                            if dv > 0.0 {
                                c + rng.random_range(-dv..=dv)
                            } else {
                                c
                            }
                        },
                        |s| {
                            if *s > 0.0 && *s <= 10.0 {
                                Ok(())
                            } else {
                                Err(format!(
                                    "the drawn speed {} is not in (0, 10] m/s",
                                    check::fmt_num(*s)
                                ))
                            }
                        },
                        &fail,
                    )?;
                    drawn.speed_mps = Some(*speed_mps);
                }
            }
            occluders.push(drawn);
        }

        // kicks: velocity or impulse
        let mut rng = stream("vary-kicks");
        let mut kicks = Vec::new();
        for (i, e) in out.world.events.iter_mut().enumerate() {
            let Event::Kick { kick } = &mut e.event else {
                continue;
            };
            let (c, limit, r, kind) = match *kick {
                sim::Kick::Velocity(c) => (c, 10.0, v.kick_velocity_mps, "velocity"),
                sim::Kick::Impulse(c) => (
                    c,
                    0.5,
                    v.kick_velocity_mps * sim::world::BALL_MASS_KG,
                    "impulse",
                ),
            };
            let drawn = draw_valid(
                &mut redraws,
                &|| format!("the kick {kind} of events[{i}] (in firing order)"),
                || in_disc(&mut rng, c, r),
                |w| {
                    let inside = w.x.abs() <= limit && w.y.abs() <= limit;
                    if inside && (kind == "velocity" || *w != DVec2::ZERO) {
                        Ok(())
                    } else {
                        Err(format!(
                            "the drawn {kind} ({}, {}) has a component beyond ±{} (or is \
                             a zero impulse)",
                            check::fmt_num(w.x),
                            check::fmt_num(w.y),
                            check::fmt_num(limit)
                        ))
                    }
                },
                &fail,
            )?;
            *kick = match kick {
                sim::Kick::Velocity(_) => sim::Kick::Velocity(drawn),
                sim::Kick::Impulse(_) => sim::Kick::Impulse(drawn),
            };
            kicks.push(DrawnKick {
                kind: kind.to_string(),
                value: DrawnPoint::from(drawn),
            });
        }

        out.drawn = Some(Drawn {
            start: DrawnPose::from(&start),
            waypoints: out
                .tour
                .waypoints
                .iter()
                .map(|w| w.position.into())
                .collect(),
            events: out
                .world
                .events
                .iter()
                .map(|e| DrawnEvent {
                    kind: e.event.kind().to_string(),
                    at_s: e.frame as f64 / fps,
                    frame: e.frame,
                })
                .collect(),
            kidnap_targets,
            kidnap_offsets,
            others: out
                .world
                .others
                .iter()
                .map(|o| DrawnOther {
                    name: o.name.clone(),
                    start: DrawnPose::from(&o.start),
                    tour: o.tour.iter().map(|p| p.position.into()).collect(),
                })
                .collect(),
            occluders,
            kicks,
            redraws,
        });
        Ok(out)
    }
}

/// Returns the error as a scenario error (for the load-time check of seed 0's draws).
pub(crate) fn as_scenario_error(s: &Scenario, e: VaryError) -> ScenarioError {
    ScenarioError {
        path: s.path.clone(),
        line: None,
        key: Some("vary".to_string()),
        message: e.to_string(),
    }
}
