//! A small deterministic test driver for the Gaussian localizers, standing in for `sim`
//! (which agents may not depend on): a ground-truth tour, exact odometry deltas
//! (`truth[k-1].between(truth[k])`, identity across a kidnap), and exact percepts of the
//! landmarks within ±30° of the heading and 6 m of the robot, filled from the truth.
#![allow(dead_code, clippy::needless_range_loop)]

use field::{FieldMap, Landmark, ObjectKind, Params, Percept, Percepts, Pose2, angle_diff};
use localization::{Estimate, LocalizerStats, RobotSetup, build};

/// Frames per second.
pub const HZ: usize = 30;
/// Half the field of view of the exact percepts, radians.
pub const HALF_FOV: f64 = std::f64::consts::PI / 6.0;
/// Range of the exact percepts, metres.
pub const MAX_RANGE: f64 = 6.0;

/// Ground truth and the odometry reported for each frame (`odom[0]` is unused).
#[derive(Debug, Clone)]
pub struct Trajectory {
    pub truth: Vec<Pose2>,
    pub odom: Vec<Pose2>,
}

/// A tour: an ellipse around the centre spot (semi-axes 30 % of the carpet's extent,
/// one lap in 40 s) while the heading turns steadily at 0.7 rad/s, so the robot looks
/// at every landmark in turn.
pub fn tour(field: &FieldMap, frames: usize) -> Trajectory {
    let (a, b) = (0.3 * field.carpet_length_m, 0.3 * field.carpet_width_m);
    let w = std::f64::consts::TAU / 40.0;
    let truth: Vec<Pose2> = (0..frames)
        .map(|k| {
            let t = k as f64 / HZ as f64;
            Pose2::new(a * libm::cos(w * t), b * libm::sin(w * t), 0.7 * t)
        })
        .collect();
    let odom = odometry_of(&truth, &[]);
    Trajectory { truth, odom }
}

/// Exact odometry deltas of a truth sequence; at the frames in `kidnaps` the odometry
/// reports nothing (identity).
pub fn odometry_of(truth: &[Pose2], kidnaps: &[usize]) -> Vec<Pose2> {
    (0..truth.len())
        .map(|k| {
            if k == 0 || kidnaps.contains(&k) {
                Pose2::IDENTITY
            } else {
                truth[k - 1].between(&truth[k])
            }
        })
        .collect()
}

/// The tour with a kidnap at frame `at`: from then on the truth is the tour rotated by
/// π about the centre spot (the same ellipse, the robot carried to the opposite point,
/// ≥ 2·min semi-axis away), and the odometry says nothing of the carry.
pub fn kidnapped_tour(field: &FieldMap, frames: usize, at: usize) -> Trajectory {
    let mut t = tour(field, frames);
    for p in &mut t.truth[at..] {
        *p = Pose2::new(-p.x, -p.y, p.theta + std::f64::consts::PI);
    }
    t.odom = odometry_of(&t.truth, &[at]);
    t
}

/// Exact percepts from `truth` of the landmarks within the field of view and range;
/// `identify` gives every percept its landmark id, else posts of one goal stay
/// unidentified (as a colour detector sees them).
pub fn exact_percepts(truth: &Pose2, landmarks: &[Landmark], identify: bool, out: &mut Percepts) {
    out.clear();
    for l in landmarks {
        let (r, b) = truth.range_bearing_to(l.position);
        if r > MAX_RANGE || b.abs() > HALF_FOV {
            continue;
        }
        let known = identify || ObjectKind::of_landmark(&l.kind) != ObjectKind::Post;
        out.items.push(Percept::of_landmark(l, r, b, known));
    }
}

/// What one run recorded, per frame (frame 0 is the estimate before any input).
#[derive(Debug, Clone)]
pub struct Run {
    pub estimates: Vec<Estimate>,
    pub pos_err: Vec<f64>,
    pub theta_err: Vec<f64>,
    pub percepts: Vec<usize>,
    pub stats: LocalizerStats,
}

impl Run {
    /// First frame from which position error < `pos` and heading error < `theta` hold
    /// in every later frame of `range` (None if they never settle there).
    pub fn settled_from(
        &self,
        range: std::ops::Range<usize>,
        pos: f64,
        theta: f64,
    ) -> Option<usize> {
        let mut from = None;
        for k in range {
            if self.pos_err[k] < pos && self.theta_err[k] < theta {
                from.get_or_insert(k);
            } else {
                from = None;
            }
        }
        from
    }

    /// First frame at or after `from` that starts `hold` consecutive frames with position
    /// error < `pos` and heading error < `theta`.
    pub fn recovered(&self, from: usize, hold: usize, pos: f64, theta: f64) -> Option<usize> {
        let mut start = None;
        for k in from..self.pos_err.len() {
            if self.pos_err[k] < pos && self.theta_err[k] < theta {
                let s = *start.get_or_insert(k);
                if k + 1 - s >= hold {
                    return Some(s);
                }
            } else {
                start = None;
            }
        }
        None
    }
}

/// Runs localizer `name` over a trajectory with exact percepts.
pub fn run(
    name: &str,
    field: &FieldMap,
    params: &Params,
    start: Pose2,
    traj: &Trajectory,
    identify: bool,
    seed: u64,
) -> Run {
    let landmarks = field.landmarks();
    let ctx = RobotSetup {
        field,
        landmarks: &landmarks,
        camera: robot::example_camera(),
        frame_rate_hz: 30.0,
        start: Some(start),
        seed: localization::RobotSeed::from_root(seed),
        params,
    };
    let mut loc = build(name, &ctx).expect("builds");
    let mut out = Run {
        estimates: vec![],
        pos_err: vec![],
        theta_err: vec![],
        percepts: vec![],
        stats: LocalizerStats::default(),
    };
    let mut percepts = Percepts::default();
    for (k, truth) in traj.truth.iter().enumerate() {
        if k > 0 {
            loc.predict(&traj.odom[k]);
            exact_percepts(truth, &landmarks, identify, &mut percepts);
            loc.update(&percepts);
        }
        let e = loc.estimate();
        out.pos_err.push(e.pose.distance(truth));
        out.theta_err
            .push(angle_diff(e.pose.theta, truth.theta).abs());
        out.percepts
            .push(if k > 0 { percepts.items.len() } else { 0 });
        out.estimates.push(e);
    }
    out.stats = loc.stats();
    out
}

/// True when `c` is finite, symmetric and positive-definite (Cholesky succeeds).
pub fn is_spd(c: &[[f64; 3]; 3]) -> bool {
    for i in 0..3 {
        for j in 0..3 {
            if !c[i][j].is_finite()
                || (c[i][j] - c[j][i]).abs() > 1e-9 * (c[i][i].abs() + c[j][j].abs())
            {
                return false;
            }
        }
    }
    let mut l = [[0.0f64; 3]; 3];
    for i in 0..3 {
        for j in 0..=i {
            let mut s = c[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            if i == j {
                if s.is_nan() || s <= 0.0 {
                    return false;
                }
                l[i][i] = s.sqrt();
            } else {
                l[i][j] = s / l[j][j];
            }
        }
    }
    true
}

/// Parameters from key/value pairs.
pub fn params(kv: &[(&str, field::ParamValue)]) -> Params {
    let mut p = Params::new();
    for (k, v) in kv {
        p.set(*k, v.clone());
    }
    p
}
