//! Shared deterministic driver for the sampling-family tests (localizers cannot use `sim`):
//! a ground-truth tour, exact odometry deltas and exact percepts of the landmarks within
//! ±30° of the heading and 6 m.
#![allow(dead_code)]

use field::{FieldMap, ParamValue, Params, Percept, Percepts, Pose2};
use localization::{Localizer, RobotSetup, build};

/// The five particle filters (the MCL family), in registry order.
pub const PARTICLE_FILTERS: [&str; 5] = [
    "mcl",
    "mcl-reinit",
    "mcl-restarts",
    "augmented-mcl",
    "sensor-resetting",
];

/// The tour: a rounded rectangle walked at 0.3 m/s and 30 Hz, turning on the spot at
/// the corners, so every landmark comes into view in turn.
pub fn tour(field: &FieldMap, frames: usize) -> Vec<Pose2> {
    tour_from(field, frames, 0.0)
}

/// [`tour`] starting at heading `theta0` (rad) instead of 0: the robot first turns on the
/// spot to face the second corner.
pub fn tour_from(field: &FieldMap, frames: usize, theta0: f64) -> Vec<Pose2> {
    let h = field.carpet_half_extent();
    let (ax, ay) = (h.x * 0.5, h.y * 0.45);
    let corners = [(-ax, -ay), (ax, -ay), (ax, ay), (-ax, ay)];
    let v = 0.3 / 30.0;
    let w = 1.5 / 30.0;
    let mut out = Vec::with_capacity(frames);
    let mut pose = Pose2::new(corners[0].0, corners[0].1, theta0);
    let mut k = 1;
    while out.len() < frames {
        out.push(pose);
        let (tx, ty) = corners[k % 4];
        let (dx, dy) = (tx - pose.x, ty - pose.y);
        let want = libm::atan2(dy, dx);
        let turn = field::angle_diff(want, pose.theta);
        if turn.abs() > 1e-9 {
            pose = Pose2::new(pose.x, pose.y, pose.theta + turn.clamp(-w, w));
        } else if (dx * dx + dy * dy).sqrt() <= v {
            pose = Pose2::new(tx, ty, pose.theta);
            k += 1;
        } else {
            pose = pose.compose(&Pose2::new(v, 0.0, 0.0));
        }
    }
    out
}

/// Exact percepts of the landmarks within ±30° of the heading and 6 m.
pub fn percepts(field: &FieldMap, truth: &Pose2) -> Percepts {
    let mut ps = Percepts::default();
    for l in field.landmarks() {
        let (r, b) = truth.range_bearing_to(l.position);
        if b.abs() <= 30f64.to_radians() && r <= 6.0 {
            ps.items.push(Percept::of_landmark(&l, r, b, true));
        }
    }
    ps
}

/// Parameters from `(key, value)` pairs.
pub fn params(kv: &[(&str, ParamValue)]) -> Params {
    let mut p = Params::new();
    for (k, v) in kv {
        p.set(*k, v.clone());
    }
    p
}

/// Builds `name` on `field` with `start`, `seed` and `params`.
pub fn make(
    name: &str,
    field: &FieldMap,
    start: Pose2,
    seed: u64,
    p: &Params,
) -> Box<dyn Localizer> {
    let lm = field.landmarks();
    let ctx = RobotSetup {
        field,
        landmarks: &lm,
        camera: robot::example_camera(),
        frame_rate_hz: 30.0,
        start: Some(start),
        seed: localization::RobotSeed::from_root(seed),
        params: p,
    };
    build(name, &ctx).unwrap()
}

/// Runs `loc` along `truth` (frame 0 is the start: no predict), returning the position
/// error per frame. At frame `kidnap`, if any, the odometry says nothing (the robot was
/// carried to wherever `truth` says).
pub fn run(
    loc: &mut dyn Localizer,
    field: &FieldMap,
    truth: &[Pose2],
    kidnap: Option<usize>,
) -> Vec<f64> {
    let mut err = Vec::with_capacity(truth.len());
    for i in 0..truth.len() {
        if i > 0 {
            let odo = if kidnap == Some(i) {
                Pose2::IDENTITY
            } else {
                truth[i - 1].between(&truth[i])
            };
            loc.predict(&odo);
        }
        loc.update(&percepts(field, &truth[i]));
        err.push(loc.estimate().pose.distance(&truth[i]));
    }
    err
}

/// Estimates of a run, for determinism checks.
pub fn estimates(loc: &mut dyn Localizer, field: &FieldMap, truth: &[Pose2]) -> Vec<[u64; 3]> {
    let mut out = Vec::new();
    for i in 0..truth.len() {
        if i > 0 {
            loc.predict(&truth[i - 1].between(&truth[i]));
        }
        loc.update(&percepts(field, &truth[i]));
        let p = loc.estimate().pose;
        out.push([p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()]);
    }
    out
}

/// First frame from which the error stays below `tol` to the end (None if never).
pub fn settled_from(err: &[f64], tol: f64) -> Option<usize> {
    let mut from = None;
    for (i, &e) in err.iter().enumerate() {
        if e < tol {
            from.get_or_insert(i);
        } else {
            from = None;
        }
    }
    from
}
