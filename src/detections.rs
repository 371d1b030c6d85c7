//! Detection evaluation: which objects the robot's camera could see (a visible fraction
//! from ground truth), how each detection matches them, and the per-class statistics
//! that `summary.json` carries and `compare` aggregates per scenario × detector (issue 3's
//! evaluation: distance MAE, shares under 100 / 75 / 50 / 30 cm, MAE of the subsets above
//! a fitness, detection rate against visibility, false positives).

use field::{FieldMap, Landmark, LandmarkKind, ObjectKind, Percept, Percepts, Pose2, angle_diff};
use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};
use sim::{GroundTruth, World};
use std::fmt::Write as _;

/// Columns of a visibility sample grid over an object's silhouette.
pub const SAMPLE_COLS: usize = 6;
/// Rows of the grid.
pub const SAMPLE_ROWS: usize = 6;
/// An object counts as visible for the detection rate when at least this share of it is
/// in the image and unoccluded.
pub const VISIBLE_MIN: f64 = 0.5;
/// Distance-error thresholds of the "share under" columns, metres.
pub const UNDER_M: [f64; 4] = [1.0, 0.75, 0.5, 0.3];
/// Fitness thresholds of the subset MAEs: detections with fitness strictly above each.
pub const FITNESS_ABOVE: [f64; 4] = [0.0, 0.25, 0.5, 0.75];
/// The classes, in table order.
pub const CLASSES: [&str; 4] = ["goal", "post", "beacon", "ball"];

/// An object's silhouette as the visibility test samples it: a vertical rectangle through
/// `centre`, facing the camera, `half_width_m` to each side, from `z0_m` to `z1_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Silhouette {
    /// Ground point of the object's axis.
    pub centre: DVec2,
    /// Half the width, metres.
    pub half_width_m: f64,
    /// Bottom, metres.
    pub z0_m: f64,
    /// Top, metres.
    pub z1_m: f64,
}

/// The silhouette of a landmark on a field: a goal's front (post to post, full height), a
/// post, a beacon's column.
pub fn landmark_silhouette(field: &FieldMap, l: &Landmark) -> Silhouette {
    let g = &field.goal;
    let half_width_m = match l.kind {
        LandmarkKind::Goal { .. } => g.post_centre_y_m + g.post_diameter_m / 2.0,
        LandmarkKind::Post { .. } => g.post_diameter_m / 2.0,
        LandmarkKind::Beacon { .. } => field
            .beacons
            .iter()
            .min_by(|a, b| {
                let da = (DVec2::new(a.x_m, a.y_m) - l.position).length();
                let db = (DVec2::new(b.x_m, b.y_m) - l.position).length();
                da.total_cmp(&db)
            })
            .map_or(0.05, |b| b.diameter_m / 2.0),
    };
    Silhouette {
        centre: l.position,
        half_width_m,
        z0_m: 0.0,
        z1_m: l.height_m,
    }
}

/// Whether the segment from `eye` to `p` passes through a vertical cylinder (centre `c`,
/// radius `r`, from the floor to `h`) before reaching `p`.
fn hits_cylinder(eye: DVec3, p: DVec3, c: DVec2, r: f64, h: f64) -> bool {
    let d = p - eye;
    let (dx, dy) = (d.x, d.y);
    let (fx, fy) = (eye.x - c.x, eye.y - c.y);
    let a = dx * dx + dy * dy;
    if a <= 0.0 {
        return false;
    }
    let b = 2.0 * (fx * dx + fy * dy);
    let cc = fx * fx + fy * fy - r * r;
    let disc = b * b - 4.0 * a * cc;
    if disc < 0.0 {
        return false;
    }
    let sq = disc.sqrt();
    // the part of the segment (t in 0..1, the target excluded) inside the circle
    let t0 = ((-b - sq) / (2.0 * a)).max(0.0);
    let t1 = ((-b + sq) / (2.0 * a)).min(1.0 - 1e-9);
    if t0 > t1 {
        return false;
    }
    // z is linear along the segment: the lowest point of the inside part is an end
    let z = (eye.z + d.z * t0).min(eye.z + d.z * t1);
    z < h
}

/// Whether the segment from `eye` to `p` passes through a vertical panel before `p`.
fn hits_panel(eye: DVec3, p: DVec3, a: DVec2, b: DVec2, bottom: f64, top: f64) -> bool {
    let d = DVec2::new(p.x - eye.x, p.y - eye.y);
    let e = b - a;
    let denom = d.perp_dot(e);
    if denom == 0.0 {
        return false;
    }
    let w = a - DVec2::new(eye.x, eye.y);
    let t = w.perp_dot(e) / denom;
    let s = w.perp_dot(d) / denom;
    if !(0.0..1.0 - 1e-9).contains(&t) || !(0.0..=1.0).contains(&s) {
        return false;
    }
    let z = eye.z + (p.z - eye.z) * t;
    (bottom..=top).contains(&z)
}

/// Share of a silhouette's sample grid ([`SAMPLE_COLS`] × [`SAMPLE_ROWS`] cell centres)
/// that projects into the image of the world's camera at the true pose and whose line of
/// sight from the camera passes through no other robot (its bounding circle up to its
/// height), scripted occluder or clutter panel. Other landmarks do not occlude (a post in
/// front of a beacon is not accounted for).
pub fn visible_fraction(world: &World, s: &Silhouette) -> f64 {
    let pose = world.truth().pose;
    let cam = world.camera();
    let (_, eye) = cam.world_extrinsics(&pose);
    let to = s.centre - DVec2::new(eye.x, eye.y);
    // across the line of sight (any direction when the camera is above the object)
    let across = if to.length() > 1e-9 {
        to.normalize().perp()
    } else {
        DVec2::Y
    };
    // Quick exact reject: when the rectangle's four corners all project (are in front of
    // the camera) and all lie beyond one edge of the image, so does every sample (a
    // perspective projection maps the convex rectangle into the convex hull of its
    // corners' images), and nothing is visible. Most landmarks are out of view in most
    // frames; this skips their 36 projections and occlusion tests.
    let intr = cam.intrinsics();
    let (w, h) = (f64::from(intr.width), f64::from(intr.height));
    let mut corners = [DVec2::ZERO; 4];
    let mut all_in_front = true;
    for (k, (u, z)) in [(-1.0, s.z0_m), (1.0, s.z0_m), (-1.0, s.z1_m), (1.0, s.z1_m)]
        .into_iter()
        .enumerate()
    {
        match cam.project_world(&pose, (s.centre + across * (u * s.half_width_m)).extend(z)) {
            Some(px) => corners[k] = px,
            None => all_in_front = false,
        }
    }
    if all_in_front
        && (corners.iter().all(|c| c.x < 0.0)
            || corners.iter().all(|c| c.x >= w)
            || corners.iter().all(|c| c.y < 0.0)
            || corners.iter().all(|c| c.y >= h))
    {
        return 0.0;
    }
    let clutter = &world.config().clutter;
    let mut seen = 0usize;
    for i in 0..SAMPLE_COLS {
        let u = ((i as f64 + 0.5) / SAMPLE_COLS as f64) * 2.0 - 1.0;
        let g = s.centre + across * (u * s.half_width_m);
        for j in 0..SAMPLE_ROWS {
            let v = (j as f64 + 0.5) / SAMPLE_ROWS as f64;
            let p = g.extend(s.z0_m + (s.z1_m - s.z0_m) * v);
            match cam.project_world(&pose, p) {
                Some(px) if cam.intrinsics().contains(px) => {}
                _ => continue,
            }
            let robot = world.scene_robots().iter().any(|r| {
                hits_cylinder(
                    eye,
                    p,
                    r.pose.position(),
                    r.footprint.bounding_radius_m(),
                    r.height_m,
                )
            });
            let panel = world.occluders().iter().chain(clutter.iter()).any(|c| {
                hits_panel(
                    eye,
                    p,
                    DVec2::from(c.from_m),
                    DVec2::from(c.to_m),
                    c.bottom_m,
                    c.top_m,
                )
            });
            if !robot && !panel {
                seen += 1;
            }
        }
    }
    seen as f64 / (SAMPLE_COLS * SAMPLE_ROWS) as f64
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
    silhouettes: Vec<Silhouette>,
    /// Visible fraction per landmark, then the ball, of the current frame.
    frac: Vec<f64>,
    matched: Vec<bool>,
    /// The statistics so far.
    pub stats: DetectionStats,
}

impl DetectionLog {
    /// A log for the landmarks of `field` (in map order).
    pub fn new(field: &FieldMap, landmarks: &[Landmark]) -> DetectionLog {
        DetectionLog {
            silhouettes: landmarks
                .iter()
                .map(|l| landmark_silhouette(field, l))
                .collect(),
            frac: Vec::with_capacity(landmarks.len() + 1),
            matched: Vec::with_capacity(landmarks.len() + 1),
            stats: DetectionStats::default(),
        }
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
        for s in &self.silhouettes {
            self.frac.push(visible_fraction(world, s));
        }
        let ball = gt.ball.map(|b| {
            let r = world.ball_radius_m();
            visible_fraction(
                world,
                &Silhouette {
                    centre: b,
                    half_width_m: r,
                    z0_m: 0.0,
                    z1_m: 2.0 * r,
                },
            )
        });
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
            let _ = write!(out, "{frame},{name},{:.4},", p.range_m);
            if let Some((r, _)) = truth {
                let _ = write!(out, "{r:.4}");
            }
            let _ = write!(out, ",{:.3},", p.bearing_rad.to_degrees());
            if let Some((_, b)) = truth {
                let _ = write!(out, "{:.3}", b.to_degrees());
            }
            let _ = writeln!(out, ",{:.4},{frac:.4},{class},{status}", p.quality);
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
        let l = w.landmarks().iter().find(|l| l.name == name).unwrap();
        visible_fraction(w, &landmark_silhouette(&w.config().field, l))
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
        let mut log = DetectionLog::new(&w.config().field, &landmarks);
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
        // a 2 m tall panel from the line of sight to the goal's centre leftwards: of the
        // goal's 6 sample columns the 3 left of the centre are behind it
        let w = standing_world(
            "[[events]]\nat_s = 0.5\nkind = \"occluder\"\nfrom_m = [1.0, 0.0]\nto_m = [1.0, 1.5]\ntop_m = 2.0\nduration_s = 1.0\n",
            20,
        );
        assert!(!w.occluders().is_empty(), "the occluder is up at 0.63 s");
        assert_eq!(frac_of(&w, "goal-opp"), 0.5);
        assert_eq!(frac_of(&w, "post-opp-left"), 0.0);
        assert_eq!(frac_of(&w, "post-opp-right"), 1.0);
    }

    #[test]
    fn a_robot_between_the_camera_and_a_point_occludes_it_only_below_its_top() {
        let eye = DVec3::new(0.0, 0.0, 0.3);
        let p = DVec3::new(4.0, 0.0, 0.3);
        // a 0.5 m tall robot of radius 0.2 m at x = 2
        assert!(hits_cylinder(eye, p, DVec2::new(2.0, 0.0), 0.2, 0.5));
        // 0.19 m off the line: still inside the circle; 0.21 m: beside it
        assert!(hits_cylinder(eye, p, DVec2::new(2.0, 0.19), 0.2, 0.5));
        assert!(!hits_cylinder(eye, p, DVec2::new(2.0, 0.21), 0.2, 0.5));
        // lower than the line of sight: it passes above
        assert!(!hits_cylinder(eye, p, DVec2::new(2.0, 0.0), 0.2, 0.25));
        // behind the target or behind the camera: no occlusion
        assert!(!hits_cylinder(eye, p, DVec2::new(5.0, 0.0), 0.2, 0.5));
        assert!(!hits_cylinder(eye, p, DVec2::new(-1.0, 0.0), 0.2, 0.5));
        // a sight line rising from 0.3 to 1.3 m enters a 0.5 m robot at x = 1.8 (z = 0.75):
        // above it; the same robot at x = 0.5 (z ≈ 0.38 at entry) blocks it
        let high = DVec3::new(4.0, 0.0, 1.3);
        assert!(!hits_cylinder(eye, high, DVec2::new(2.0, 0.0), 0.2, 0.5));
        assert!(hits_cylinder(eye, high, DVec2::new(0.5, 0.0), 0.2, 0.5));
    }

    #[test]
    fn a_panel_occludes_between_its_bottom_and_top_edges() {
        let eye = DVec3::new(0.0, 0.0, 0.3);
        let p = DVec3::new(4.0, 0.0, 0.3);
        let (a, b) = (DVec2::new(2.0, -1.0), DVec2::new(2.0, 1.0));
        assert!(hits_panel(eye, p, a, b, 0.0, 0.5));
        assert!(
            !hits_panel(eye, p, a, b, 0.4, 0.5),
            "the sight line passes below"
        );
        assert!(!hits_panel(
            eye,
            p,
            a + DVec2::Y * 1.5,
            b + DVec2::Y * 1.5,
            0.0,
            0.5
        ));
        assert!(!hits_panel(
            eye,
            p,
            a + DVec2::X * 3.0,
            b + DVec2::X * 3.0,
            0.0,
            0.5
        ));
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
