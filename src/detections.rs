//! Detection evaluation: which objects the robot's camera could see (a visible fraction
//! from ground truth), how each detection matches them, and the per-class statistics
//! that `summary.json` carries and `compare` aggregates per scenario × detector (issue 3's
//! evaluation: distance MAE, shares under 100 / 75 / 50 / 30 cm, MAE of the subsets above
//! a fitness, detection rate against visibility, false positives).

use crate::output::push_fixed;
use field::{Kinds, Landmark, ObjectKind, Percept, Percepts, Pose2, angle_diff};
use render::visibility::{Target, Visibility};
use serde::{Deserialize, Serialize};
use sim::{GroundTruth, World};
use std::fmt::Write as _;

/// An object counts as visible for the detection rate when at least this share of it is
/// in the image and unoccluded ([`render::visibility::VISIBLE_MIN`], the oracle's too).
pub const VISIBLE_MIN: f64 = render::visibility::VISIBLE_MIN;
/// Distance-error thresholds of the "share under" columns, metres.
pub const UNDER_M: [f64; 4] = [1.0, 0.75, 0.5, 0.3];
/// Fitness thresholds of the subset MAEs: detections with fitness strictly above each.
pub const FITNESS_ABOVE: [f64; 4] = [0.0, 0.25, 0.5, 0.75];
/// The classes, in table order.
pub const CLASSES: [&str; 4] = ["goal", "post", "beacon", "ball"];

/// Share of a landmark (by map index) or the ball in the image of the world's camera at
/// the true pose and unoccluded, by the world's visibility model
/// ([`render::visibility`]: the solids as drawn, robots by their footprint, panels).
pub fn visible_fraction(world: &World, target: Target) -> f64 {
    let mut v = Visibility::new();
    v.begin(&world.scene(), world.camera(), &world.truth().pose);
    v.measure(target).fraction()
}

/// One class's detection statistics of a run, as sums and counts (so runs aggregate by
/// adding them, and merged batches equal unsharded ones).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ClassStats {
    /// Detections of this class.
    pub detections: u64,
    /// Detections matched to an object of which something was visible (`status = hit`).
    pub hits: u64,
    /// Detections matched to nothing, or to an object of which nothing was visible.
    pub false_positives: u64,
    /// Sum of |estimated − true distance| over hits, metres.
    pub abs_err_sum_m: f64,
    /// Hits with distance error under each of [`UNDER_M`].
    pub under: [u64; 4],
    /// Hits with fitness above each of [`FITNESS_ABOVE`].
    pub fit_hits: [u64; 4],
    /// Their sum of distance errors, metres.
    pub fit_abs_err_sum_m: [f64; 4],
    /// Object-frames with a visible fraction of at least [`VISIBLE_MIN`].
    pub visible: u64,
    /// Of those, the ones at least one detection was matched to.
    pub detected: u64,
}

impl ClassStats {
    /// Adds another run's (or class's) counts.
    pub fn add(&mut self, o: &ClassStats) {
        self.detections += o.detections;
        self.hits += o.hits;
        self.false_positives += o.false_positives;
        self.abs_err_sum_m += o.abs_err_sum_m;
        for k in 0..4 {
            self.under[k] += o.under[k];
            self.fit_hits[k] += o.fit_hits[k];
            self.fit_abs_err_sum_m[k] += o.fit_abs_err_sum_m[k];
        }
        self.visible += o.visible;
        self.detected += o.detected;
    }

    fn hit(&mut self, err_m: f64, fitness: f64) {
        self.hits += 1;
        self.abs_err_sum_m += err_m;
        for (k, t) in UNDER_M.iter().enumerate() {
            if err_m < *t {
                self.under[k] += 1;
            }
        }
        for (k, t) in FITNESS_ABOVE.iter().enumerate() {
            if fitness > *t {
                self.fit_hits[k] += 1;
                self.fit_abs_err_sum_m[k] += err_m;
            }
        }
    }
}

/// Per-class detection statistics of one run (`summary.json`'s `detections`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct DetectionStats {
    /// Whole goals.
    pub goal: ClassStats,
    /// Single goal posts.
    pub post: ClassStats,
    /// Beacons.
    pub beacon: ClassStats,
    /// The ball.
    pub ball: ClassStats,
}

impl DetectionStats {
    /// The statistics of a class by [`CLASSES`] name.
    pub fn class(&self, name: &str) -> Option<&ClassStats> {
        match name {
            "goal" => Some(&self.goal),
            "post" => Some(&self.post),
            "beacon" => Some(&self.beacon),
            "ball" => Some(&self.ball),
            _ => None,
        }
    }

    fn of_kind(&mut self, k: ObjectKind) -> &mut ClassStats {
        match k {
            ObjectKind::Goal => &mut self.goal,
            ObjectKind::Post => &mut self.post,
            ObjectKind::Beacon => &mut self.beacon,
            ObjectKind::Ball => &mut self.ball,
        }
    }

    /// Adds another run's counts.
    pub fn add(&mut self, o: &DetectionStats) {
        self.goal.add(&o.goal);
        self.post.add(&o.post);
        self.beacon.add(&o.beacon);
        self.ball.add(&o.ball);
    }
}

fn class_name(k: ObjectKind) -> &'static str {
    match k {
        ObjectKind::Goal => "goal",
        ObjectKind::Post => "post",
        ObjectKind::Beacon => "beacon",
        ObjectKind::Ball => "ball",
    }
}

/// The landmark a percept is of, by its identity or, when the detector could not tell,
/// the candidate of its kind and colour nearest in bearing.
pub fn true_landmark<'l>(
    p: &Percept,
    truth: &Pose2,
    landmarks: &'l [Landmark],
) -> Option<&'l Landmark> {
    if let Some(id) = p.landmark {
        return landmarks.get(id.0 as usize);
    }
    landmarks
        .iter()
        .filter(|l| ObjectKind::of_landmark(&l.kind) == p.kind && l.material == p.material)
        .min_by(|a, b| {
            let ba = angle_diff(truth.range_bearing_to(a.position).1, p.bearing_rad).abs();
            let bb = angle_diff(truth.range_bearing_to(b.position).1, p.bearing_rad).abs();
            ba.total_cmp(&bb)
        })
}

/// Evaluates a run's detections frame by frame and writes `detections.csv`'s rows.
/// Allocates nothing per frame once its buffers have grown.
pub struct DetectionLog {
    visibility: Visibility,
    /// Visible fraction per landmark, then the ball, of the current frame.
    frac: Vec<f64>,
    matched: Vec<bool>,
    /// The kinds the detector reports: visible objects of other kinds are neither
    /// counted nor listed as missed.
    kinds: Kinds,
    /// The statistics so far.
    pub stats: DetectionStats,
}

impl DetectionLog {
    /// A log for a map of `n_landmarks` landmarks, of a detector that reports every kind.
    pub fn new(n_landmarks: usize) -> DetectionLog {
        DetectionLog {
            visibility: Visibility::new(),
            frac: Vec::with_capacity(n_landmarks + 1),
            matched: Vec::with_capacity(n_landmarks + 1),
            kinds: Kinds::ALL,
            stats: DetectionStats::default(),
        }
    }

    /// The log of a detector that reports only `kinds` (`crate::detector::Detector::reports`):
    /// visible objects of other kinds are neither counted (no "post 0 %" rows for a
    /// detector of whole goals) nor listed as missed.
    #[must_use]
    pub fn reporting(mut self, kinds: Kinds) -> DetectionLog {
        self.kinds = kinds;
        self
    }

    /// One frame: computes every object's visible fraction, matches the percepts, adds
    /// to the statistics and appends the frame's rows to `out` (one per detection, then
    /// one `missed` row per object partly visible that no detection matched).
    pub fn frame(
        &mut self,
        out: &mut String,
        frame: u64,
        world: &World,
        percepts: &Percepts,
        gt: &GroundTruth,
        landmarks: &[Landmark],
    ) {
        let n = landmarks.len();
        self.frac.clear();
        self.visibility
            .begin(&world.scene(), world.camera(), &gt.pose);
        for i in 0..n {
            let f = self.visibility.measure(Target::Landmark(i)).fraction();
            self.frac.push(f);
        }
        let ball = gt
            .ball
            .map(|_| self.visibility.measure(Target::Ball).fraction());
        self.frac.push(ball.unwrap_or(0.0));
        self.matched.clear();
        self.matched.resize(n + 1, false);
        for p in &percepts.items {
            // the object: a landmark index, or n for the ball
            let (name, object, truth) = if p.kind == ObjectKind::Ball {
                match gt.ball {
                    Some(b) => ("ball", Some(n), Some(gt.pose.range_bearing_to(b))),
                    None => ("ball", None, None),
                }
            } else {
                match true_landmark(p, &gt.pose, landmarks) {
                    Some(l) => (
                        l.name.as_str(),
                        Some(l.id.0 as usize),
                        Some(gt.pose.range_bearing_to(l.position)),
                    ),
                    None => ("unknown", None, None),
                }
            };
            let frac = object.map_or(0.0, |o| self.frac[o]);
            let class = class_name(p.kind);
            let st = self.stats.of_kind(p.kind);
            st.detections += 1;
            let status = match (object, truth) {
                (Some(o), Some((range, _))) if frac > 0.0 => {
                    st.hit((p.range_m - range).abs(), p.quality);
                    self.matched[o] = true;
                    "hit"
                }
                _ => {
                    st.false_positives += 1;
                    "false"
                }
            };
            // written piecewise: no temporary strings per detection
            // as `"{frame},{name},{range:.4},{r:.4},{bearing:.3},{b:.3},{quality:.4},{frac:.4},{class},{status}\n"`
            let _ = write!(out, "{frame},{name},");
            push_fixed(out, p.range_m, 4);
            out.push(',');
            if let Some((r, _)) = truth {
                push_fixed(out, r, 4);
            }
            out.push(',');
            push_fixed(out, p.bearing_rad.to_degrees(), 3);
            out.push(',');
            if let Some((_, b)) = truth {
                push_fixed(out, b.to_degrees(), 3);
            }
            out.push(',');
            push_fixed(out, p.quality, 4);
            out.push(',');
            push_fixed(out, frac, 4);
            let _ = writeln!(out, ",{class},{status}");
        }
        for (o, &frac) in self.frac.iter().enumerate() {
            let (kind, name, pos) = if o < n {
                let l = &landmarks[o];
                (
                    ObjectKind::of_landmark(&l.kind),
                    l.name.as_str(),
                    l.position,
                )
            } else {
                match gt.ball {
                    Some(b) => (ObjectKind::Ball, "ball", b),
                    None => continue,
                }
            };
            if !self.kinds.contains(kind) {
                continue;
            }
            if frac >= VISIBLE_MIN {
                let st = self.stats.of_kind(kind);
                st.visible += 1;
                if self.matched[o] {
                    st.detected += 1;
                }
            }
            if frac > 0.0 && !self.matched[o] {
                let (r, b) = gt.pose.range_bearing_to(pos);
                let _ = writeln!(
                    out,
                    "{frame},{name},,{r:.4},,{:.3},,{frac:.4},{},missed",
                    b.to_degrees(),
                    class_name(kind)
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use field::WalkCommand;
    use sim::Command;

    /// A world where the robot stands at the centre spot looking at the opponent goal
    /// with a level, fixed head, after `frames` frames; `extra` is appended to the file.
    fn standing_world(extra: &str, frames: usize) -> World {
        let text = format!(
            "description = \"test: standing at the centre spot\"\nfield = \"four-legged-2007\"\nduration_s = 2.0\n\
             [start]\nx_m = 0.0\ny_m = 0.0\ntheta_deg = 0.0\n\
             [tour]\nlooping = false\nwaypoints = [ {{ x_m = 0.0, y_m = 0.0 }} ]\n\
             [head]\npattern = \"fixed\"\nyaw_deg = 0.0\npitch_deg = 0.0\n{extra}"
        );
        let sc = crate::scenario::load_str(&text, std::path::Path::new("standing.toml")).unwrap();
        let mut w = World::new(sc.world.clone(), 1).unwrap();
        for _ in 0..frames {
            w.step(&Command {
                walk: WalkCommand::default(),
                head: sc.head.joints(w.t_s()),
                sensor: None,
            });
        }
        w
    }

    fn frac_of(w: &World, name: &str) -> f64 {
        let i = w.landmarks().iter().position(|l| l.name == name).unwrap();
        visible_fraction(w, Target::Landmark(i))
    }

    #[test]
    fn the_goal_ahead_is_fully_visible_and_the_one_behind_not_at_all() {
        let w = standing_world("", 1);
        assert_eq!(frac_of(&w, "goal-opp"), 1.0);
        assert_eq!(frac_of(&w, "post-opp-left"), 1.0);
        assert_eq!(frac_of(&w, "goal-own"), 0.0);
        assert_eq!(frac_of(&w, "post-own-right"), 0.0);
    }

    #[test]
    fn a_frame_logs_hits_false_positives_and_missed_objects() {
        let w = standing_world("", 1);
        let gt = w.truth().clone();
        let landmarks = w.landmarks().to_vec();
        let by = |name: &str| landmarks.iter().find(|l| l.name == name).unwrap();
        let (opp, own) = (by("goal-opp"), by("goal-own"));
        let (r_opp, b_opp) = gt.pose.range_bearing_to(opp.position);
        let mut percepts = Percepts::default();
        // the goal ahead, 0.2 m too far, fitness 0.6; the goal behind the robot (a false
        // positive: nothing of it is in view)
        let mut hit = Percept::of_landmark(opp, r_opp + 0.2, b_opp, true);
        hit.quality = 0.6;
        percepts.items.push(hit);
        percepts
            .items
            .push(Percept::of_landmark(own, 3.0, 0.0, true));
        let mut log = DetectionLog::new(landmarks.len());
        let mut out = String::new();
        log.frame(&mut out, 4, &w, &percepts, &gt, &landmarks);
        let rows: Vec<Vec<&str>> = out.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(rows[0][1], "goal-opp");
        assert_eq!(
            (rows[0][7], rows[0][8], rows[0][9]),
            ("1.0000", "goal", "hit")
        );
        assert_eq!(
            (rows[1][1], rows[1][7], rows[1][9]),
            ("goal-own", "0.0000", "false")
        );
        // both posts of the goal ahead are in view and were not reported: missed
        let missed: Vec<&str> = rows
            .iter()
            .filter(|r| r[9] == "missed")
            .map(|r| r[1])
            .collect();
        assert!(missed.contains(&"post-opp-left") && missed.contains(&"post-opp-right"));
        assert!(
            rows.iter()
                .filter(|r| r[9] == "missed")
                .all(|r| r[2].is_empty())
        );
        let g = log.stats.goal;
        assert_eq!((g.detections, g.hits, g.false_positives), (2, 1, 1));
        assert!((g.abs_err_sum_m - 0.2).abs() < 1e-9);
        assert_eq!(g.under, [1, 1, 1, 1]);
        assert_eq!(g.fit_hits, [1, 1, 1, 0]);
        assert_eq!((g.visible, g.detected), (1, 1));
        let p = log.stats.post;
        assert_eq!((p.detections, p.visible, p.detected), (0, 2, 0));
    }

    #[test]
    fn a_panel_over_the_left_half_of_the_sight_lines_hides_half_the_goal() {
        // a 2 m tall panel from the line of sight to the goal's centre leftwards: the
        // goal's left half and its left post are behind it
        let w = standing_world(
            "[[events]]\nat_s = 0.5\nkind = \"occluder\"\nfrom_m = [1.0, 0.0]\nto_m = [1.0, 1.5]\ntop_m = 2.0\nduration_s = 1.0\n",
            20,
        );
        assert!(!w.occluders().is_empty(), "the occluder is up at 0.63 s");
        let goal = frac_of(&w, "goal-opp");
        assert!((goal - 0.5).abs() < 0.05, "{goal}");
        assert_eq!(frac_of(&w, "post-opp-left"), 0.0);
        assert_eq!(frac_of(&w, "post-opp-right"), 1.0);
    }

    #[test]
    fn a_goal_seen_between_two_robots_is_a_hit() {
        // two robots 0.30 m apart in front of the goal: their bounding circles (0.17 m
        // radius) close the gap (the former model saw nothing of the goal), their bodies
        // (0.18 m wide) leave 0.12 m through which the goal is in view
        let others = "[[others]]\nname = \"a\"\nrobot = \"aibo-ers7\"\nstart = { x_m = 1.9, y_m = 0.15, theta_deg = 0.0 }\n\
                      [[others]]\nname = \"b\"\nrobot = \"aibo-ers7\"\nstart = { x_m = 1.9, y_m = -0.15, theta_deg = 0.0 }\n";
        let w = standing_world(others, 1);
        let gt = w.truth().clone();
        let landmarks = w.landmarks().to_vec();
        let opp = landmarks.iter().find(|l| l.name == "goal-opp").unwrap();
        let frac = frac_of(&w, "goal-opp");
        assert!(frac > 0.05 && frac < 0.9, "{frac}");
        let (r, b) = gt.pose.range_bearing_to(opp.position);
        let mut percepts = Percepts::default();
        percepts
            .items
            .push(Percept::of_landmark(opp, r + 0.1, b, true));
        let mut log = DetectionLog::new(landmarks.len());
        let mut out = String::new();
        log.frame(&mut out, 0, &w, &percepts, &gt, &landmarks);
        assert!(out.lines().next().unwrap().ends_with(",goal,hit"), "{out}");
        assert_eq!(
            (log.stats.goal.hits, log.stats.goal.false_positives),
            (1, 0)
        );
    }

    #[test]
    fn objects_of_kinds_the_detector_does_not_report_are_neither_counted_nor_missed() {
        // a detector of whole goals: the two posts of the goal ahead are in view, but it
        // is not scored on them (no "post 0 %" row), and no `missed` row names them
        let w = standing_world("", 1);
        let gt = w.truth().clone();
        let landmarks = w.landmarks().to_vec();
        let opp = landmarks.iter().find(|l| l.name == "goal-opp").unwrap();
        let (r, b) = gt.pose.range_bearing_to(opp.position);
        let mut percepts = Percepts::default();
        percepts.items.push(Percept::of_landmark(opp, r, b, true));
        let goals = Kinds::NONE.with(ObjectKind::Goal);
        let mut log = DetectionLog::new(landmarks.len()).reporting(goals);
        let mut out = String::new();
        log.frame(&mut out, 0, &w, &percepts, &gt, &landmarks);
        assert!(!out.contains(",post,"), "{out}");
        assert_eq!((log.stats.goal.visible, log.stats.goal.detected), (1, 1));
        assert_eq!(log.stats.post, ClassStats::default());
        // every kind (the oracle): the posts are visible and missed
        let mut log = DetectionLog::new(landmarks.len());
        let mut out = String::new();
        log.frame(&mut out, 0, &w, &percepts, &gt, &landmarks);
        assert_eq!((log.stats.post.visible, log.stats.post.detected), (2, 0));
        assert!(out.contains(",post,missed"), "{out}");
    }

    #[test]
    fn class_stats_count_hits_thresholds_and_fitness_subsets() {
        let mut s = ClassStats::default();
        // errors 0.2, 0.6, 0.9, 1.5 m at fitness 0.1, 0.3, 0.8, 0.0
        for (e, f) in [(0.2, 0.1), (0.6, 0.3), (0.9, 0.8), (1.5, 0.0)] {
            s.hit(e, f);
        }
        assert_eq!(s.hits, 4);
        assert!((s.abs_err_sum_m - 3.2).abs() < 1e-12);
        // under 1 m: 0.2, 0.6, 0.9; under 0.75: 0.2, 0.6; under 0.5 and 0.3: 0.2
        assert_eq!(s.under, [3, 2, 1, 1]);
        // fitness > 0: three (not the 0.0); > 0.25: 0.3, 0.8; > 0.5 and > 0.75: 0.8
        assert_eq!(s.fit_hits, [3, 2, 1, 1]);
        assert!((s.fit_abs_err_sum_m[0] - 1.7).abs() < 1e-12);
        assert!((s.fit_abs_err_sum_m[1] - 1.5).abs() < 1e-12);
        assert!((s.fit_abs_err_sum_m[3] - 0.9).abs() < 1e-12);
        let mut t = s;
        t.add(&s);
        assert_eq!((t.hits, t.under[0]), (8, 6));
    }
}
