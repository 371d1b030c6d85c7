//! The scan-line detector (thesis §3, methods §2.2): vertical scan lines every `step`
//! columns over the cleaned class image; per object colour the runs of its class.
//!
//! * **Beacons**: a run of one band colour directly above a run of the other (gap ≤
//!   `max_gap` pixels); the vertical order (upper, lower) names the beacon by the field's
//!   band data. Distance from the two bands' known heights (see `point_from_run`).
//! * **Goals** (yellow, sky-blue; runs not used by a beacon): the leftmost and rightmost
//!   scan columns with a run of at least `min_run` pixels are the goal's ends (front posts
//!   / side walls at the goal line); each end's ground point (bottom projected to the
//!   ground when it is visible above carpet, else from the run's length and the goal's
//!   height) and their midpoint is the goal centre. A goal cut by the image border is
//!   reported from its longest run with half the quality. The goal's colour tells own from
//!   opponent (`field.own_goal_material` / `opp_goal_material`).
//! * **Ball**: the longest orange run below the horizon; its midpoint is the ball centre's
//!   image row, projected to the plane at the ball's radius.
//!
//! * **White posts** (only on fields whose goals are white posts, spl-2020; off
//!   elsewhere): white is also every field line, so a white run counts only when it
//!   *crosses the horizon* — its top above the horizon row and its bottom below it. Field
//!   lines (and the white ball) lie on the ground and stay below the horizon, the crossbar
//!   (0.7–0.8 m) stays above it while the camera is lower than the posts (the NAO's is at
//!   ~0.5 m; with the camera at or above the post top the feature is off). Per scan
//!   column the longest such run of at least `min_run` pixels (white runs separated only
//!   by unclassified pixels joined) is a candidate; when carpet
//!   is right below it and its top is inside the image, the height it implies (its
//!   bottom projected to the ground, its top edge's elevation at that distance) must be
//!   within ±25 % of the post height (rejects shorter white-ish things such as robots).
//!   Candidates in consecutive scan columns form one cluster = one post: its bearing is
//!   the cluster's middle column, its distance from the longest run's bottom projected to
//!   the ground when carpet is below it (unclassified pixels between the run and the
//!   carpet — blur, mixed edge pixels, the post's shaded foot — count to the post), else
//!   from the run's length and the post height;
//!   the post radius is added along the ray (the landmark is the post's centre). A
//!   cluster touching the image's left or right border gets half the quality. At most 4
//!   posts per frame. All four posts are white, so the percepts are
//!   `ObjectKind::Post`, white, `landmark: None` (the localizers match them against every
//!   white post, as with the oracle's percepts there). No `Goal` percepts are reported
//!   on these fields. Not checked: a white run reaching the image's bottom (e.g. a white
//!   object standing on a line that runs to the robot's feet) is measured from its top as
//!   if that were a post's top; robots are rendered `robot-body` grey, which the height
//!   filter would catch only when it stands on visible carpet.
//!
//! Ranges and bearings are converted from the camera to the robot's centre with the
//! camera's position in the robot frame.

use crate::colour::{ColourClass, ColourTables, Lut};
use crate::segment::{CLEANUP_K, Segmenter};
use camera::{CameraModel, ColourSpace, Frame};
use field::params::Int;
use field::preset::{Field, LandmarkId, LandmarkKind};
use field::{Material, ObjectKind, ParamError, Params, Percept, Percepts};
use glam::{DVec2, DVec3};

/// Scan-line detector parameters (scenario `[detector.scanlines]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScanParams {
    /// Columns between scan lines (`step`, default 4).
    pub step: usize,
    /// Shortest run that counts, pixels (`min_run`, default 3).
    pub min_run: usize,
    /// Clean-up neighbour count (`cleanup_k`, default 2; see [`crate::segment`]).
    pub cleanup_k: u8,
    /// Unclassified pixels tolerated inside a run and between beacon bands (`max_gap`,
    /// default 2).
    pub max_gap: usize,
}

impl ScanParams {
    /// Reads the parameters (defaults and ranges in the field docs).
    pub fn from_params(p: &Params) -> Result<ScanParams, ParamError> {
        Ok(ScanParams {
            step: p.int(Int::new(
                "step",
                4,
                1..=32,
                "px",
                "columns between scan lines",
            ))? as usize,
            min_run: p.int(Int::new(
                "min_run",
                3,
                1..=100,
                "px",
                "shortest run of one colour that counts",
            ))? as usize,
            cleanup_k: p.int(CLEANUP_K)? as u8,
            max_gap: p.int(Int::new(
                "max_gap",
                2,
                0..=16,
                "px",
                "unclassified pixels tolerated inside a run and between beacon bands",
            ))? as usize,
        })
    }
}

/// A vertical run of one class in one scan column: rows `top..=bottom`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Run {
    class: ColourClass,
    top: usize,
    bottom: usize,
}

impl Run {
    fn len(&self) -> usize {
        self.bottom + 1 - self.top
    }
}

/// A run chosen for an object, with its column.
#[derive(Debug, Clone, Copy)]
struct Seen {
    u: usize,
    run: Run,
}

#[derive(Debug, Clone, Copy)]
struct BeaconPattern {
    id: Option<LandmarkId>,
    upper: ColourClass,
    lower: ColourClass,
    z_bottom: f64,
    z_top: f64,
    material: Material,
    radius: f64,
}

/// Scan columns of one white post candidate (consecutive scan columns).
#[derive(Debug, Clone, Copy)]
struct PostCluster {
    first_u: usize,
    last_u: usize,
    longest: Seen,
}

/// Most white posts reported per frame.
const MAX_POSTS: usize = 4;

/// Accepted ratio of a post candidate's implied height to the post height.
const POST_HEIGHT_RATIO: (f64, f64) = (0.75, 1.25);

#[derive(Debug, Clone, Copy, Default)]
struct GoalTrack {
    left: Option<Seen>,
    right: Option<Seen>,
    longest: Option<Seen>,
    columns: usize,
}

/// The scan-line detector.
#[derive(Debug, Clone)]
pub struct Scanlines {
    params: ScanParams,
    lut_ycbcr: Lut,
    lut_yuv: Lut,
    seg: Segmenter,
    runs: Vec<Run>,
    beacons: Vec<BeaconPattern>,
    own_goal: (Material, Option<LandmarkId>),
    opp_goal: (Material, Option<LandmarkId>),
    goal_height_m: f64,
    ball_radius_m: f64,
    ball_material: Material,
    /// White posts: their material when this field's goals are white posts.
    white_posts: Option<Material>,
    post_radius_m: f64,
}

impl Scanlines {
    /// Builds the detector for `field` with the committed default colour tables.
    pub fn new(field: &Field, params: &Params) -> Result<Scanlines, ParamError> {
        Self::with_tables(field, params, &ColourTables::defaults())
    }

    /// Builds the detector with explicit colour tables.
    pub fn with_tables(
        field: &Field,
        params: &Params,
        tables: &ColourTables,
    ) -> Result<Scanlines, ParamError> {
        let params = ScanParams::from_params(params)?;
        let landmarks = field.landmarks();
        let goal_id = |end| {
            landmarks
                .iter()
                .find(|l| l.kind == LandmarkKind::Goal { end })
                .map(|l| l.id)
        };
        let mut beacons = Vec::new();
        for b in &field.beacons {
            let n = b.bands.len();
            if n < 2 {
                continue;
            }
            let z_bottom: f64 = b.bands[..n - 2].iter().map(|x| x.1).sum();
            let id = landmarks
                .iter()
                .find(|l| {
                    matches!(l.kind, LandmarkKind::Beacon { .. })
                        && (l.position - DVec2::new(b.x_m, b.y_m)).length() < 1e-9
                })
                .map(|l| l.id);
            beacons.push(BeaconPattern {
                id,
                upper: ColourClass::of_material(b.bands[n - 1].0),
                lower: ColourClass::of_material(b.bands[n - 2].0),
                z_bottom,
                z_top: b.height_m(),
                material: b.bands[n - 1].0,
                radius: b.diameter_m / 2.0,
            });
        }
        Ok(Scanlines {
            params,
            lut_ycbcr: Lut::build(&tables.ycbcr),
            lut_yuv: Lut::build(&tables.yuv),
            seg: Segmenter::new(0, 0, params.cleanup_k),
            runs: Vec::with_capacity(64),
            beacons,
            own_goal: (field.own_goal_material, goal_id(field::preset::End::Own)),
            opp_goal: (field.opp_goal_material, goal_id(field::preset::End::Opp)),
            goal_height_m: field.goal.height_m,
            ball_radius_m: field.ball_diameter_m / 2.0,
            ball_material: field.ball_material,
            white_posts: [field.own_goal_material, field.opp_goal_material]
                .into_iter()
                .find(|m| ColourClass::of_material(*m) == ColourClass::White)
                .filter(|_| field.goal.kind == field::preset::GoalKind::Posts),
            post_radius_m: field.goal.post_diameter_m / 2.0,
        })
    }

    /// The parameters in use.
    pub fn params(&self) -> &ScanParams {
        &self.params
    }

    /// The segmentation of the last frame (classes, statistics).
    pub fn segmenter(&self) -> &Segmenter {
        &self.seg
    }

    /// Segments `frame` and replaces `out` with this frame's percepts (cleared first,
    /// keeping its allocation). Uses only the frame, the robot's own camera model and the
    /// field map.
    pub fn detect(&mut self, frame: &Frame, camera: &CameraModel, out: &mut Percepts) {
        out.clear();
        let lut = match frame.colour_space {
            ColourSpace::YCbCr => &self.lut_ycbcr,
            ColourSpace::Yuv => &self.lut_yuv,
        };
        self.seg.segment(frame, lut);
        self.scan(camera, out);
    }

    /// The scan-line part of [`detect`](Self::detect) alone, over the segmentation already
    /// in [`segmenter`](Self::segmenter) (appends to `out`).
    pub fn scan(&mut self, camera: &CameraModel, out: &mut Percepts) {
        // an empty stand-in while the own segmentation is borrowed (no heap allocation)
        let seg = std::mem::replace(&mut self.seg, Segmenter::new(0, 0, self.params.cleanup_k));
        self.scan_segmented(&seg, camera, out);
        self.seg = seg;
    }

    /// Replaces `out` with the percepts of a frame segmented elsewhere (the
    /// [`Frontend`](crate::Frontend)'s calibrated look-up tables): `seg` must hold that
    /// frame's segmentation. This detector's own `cleanup_k` and segmentation are not used.
    pub fn detect_segmented(&mut self, seg: &Segmenter, camera: &CameraModel, out: &mut Percepts) {
        out.clear();
        self.scan_segmented(seg, camera, out);
    }

    /// The scan over an external segmentation (appends to `out`).
    fn scan_segmented(&mut self, seg: &Segmenter, camera: &CameraModel, out: &mut Percepts) {
        let (w, h) = (seg.width(), seg.height());
        if w == 0 || h == 0 {
            return;
        }
        let p = self.params;
        let horizon = camera.horizon();
        let mut beacon_best: [Option<Seen>; 4] = [None; 4];
        let mut yellow = GoalTrack::default();
        let mut blue = GoalTrack::default();
        let mut ball: Option<Seen> = None;
        let cam = camera.position_in_robot();
        let posts_on = self.white_posts.is_some() && cam.z < self.goal_height_m;
        let mut posts: [Option<PostCluster>; MAX_POSTS] = [None; MAX_POSTS];
        let mut n_posts: usize = 0;
        let mut u = p.step / 2;
        while u < w {
            self.column_runs(seg, u);
            let n = self.runs.len();
            if posts_on && let Some(hz) = horizon.map(|hz| hz.v_at(u as f64 + 0.5, w as f64)) {
                let cand = self.post_candidate(seg, camera, cam, u, hz);
                if let Some(r) = cand {
                    let seen = Seen { u, run: r };
                    let last = n_posts.checked_sub(1).and_then(|i| posts[i].as_mut());
                    match last {
                        Some(c) if c.last_u + p.step == u => {
                            c.last_u = u;
                            if r.len() > c.longest.run.len() {
                                c.longest = seen;
                            }
                        }
                        _ if n_posts < MAX_POSTS => {
                            posts[n_posts] = Some(PostCluster {
                                first_u: u,
                                last_u: u,
                                longest: seen,
                            });
                            n_posts += 1;
                        }
                        _ => {}
                    }
                }
            }
            let mut used = [false; 64];
            // beacons: upper band run directly above a lower band run
            for i in 0..n.saturating_sub(1) {
                let (a, b) = (self.runs[i], self.runs[i + 1]);
                if a.len() < p.min_run || b.len() < p.min_run || b.top > a.bottom + 1 + p.max_gap {
                    continue;
                }
                for (k, pat) in self.beacons.iter().enumerate().take(4) {
                    if a.class == pat.upper && b.class == pat.lower {
                        let run = Run {
                            class: a.class,
                            top: a.top,
                            bottom: b.bottom,
                        };
                        if beacon_best[k].is_none_or(|s| run.len() > s.run.len()) {
                            beacon_best[k] = Some(Seen { u, run });
                        }
                        if i + 1 < used.len() {
                            used[i] = true;
                            used[i + 1] = true;
                        }
                    }
                }
            }
            for (i, r) in self.runs.iter().enumerate() {
                if r.len() < p.min_run || used.get(i).copied().unwrap_or(false) {
                    continue;
                }
                let seen = Seen { u, run: *r };
                let track = match r.class {
                    ColourClass::Yellow => &mut yellow,
                    ColourClass::SkyBlue => &mut blue,
                    ColourClass::Orange => {
                        let mid = (r.top + r.bottom) as f64 / 2.0 + 0.5;
                        let below =
                            horizon.is_none_or(|hz| mid >= hz.v_at(u as f64 + 0.5, w as f64) - 2.0);
                        if below && ball.is_none_or(|b| r.len() > b.run.len()) {
                            ball = Some(seen);
                        }
                        continue;
                    }
                    _ => continue,
                };
                if track.left.is_none() {
                    track.left = Some(seen);
                }
                if track.right.is_none_or(|s| s.u != u) {
                    track.columns += 1;
                }
                // the longest run of this column stands for it at the ends
                if track
                    .right
                    .is_none_or(|s| s.u != u || r.len() > s.run.len())
                {
                    track.right = Some(seen);
                }
                if track
                    .left
                    .is_some_and(|s| s.u == u && r.len() > s.run.len())
                {
                    track.left = Some(seen);
                }
                if track.longest.is_none_or(|s| r.len() > s.run.len()) {
                    track.longest = Some(seen);
                }
            }
            u += p.step;
        }
        // white posts
        if let Some(material) = self.white_posts {
            let share = seg.stats(ColourClass::White).kept_share();
            for c in posts.iter().flatten() {
                let s = Seen {
                    u: (c.first_u + c.last_u) / 2,
                    run: c.longest.run,
                };
                let Some(surface) = self.post_point(seg, camera, cam, s) else {
                    continue;
                };
                let dir = (surface - cam.truncate()).normalize_or_zero();
                let centre = surface + dir * self.post_radius_m;
                let cut = c.first_u < p.step || c.last_u + p.step >= w;
                let mut q = (s.run.len() as f64 / (4.0 * p.min_run as f64)).min(1.0) * share;
                if cut {
                    q *= 0.5;
                }
                out.items
                    .push(percept(ObjectKind::Post, material, None, centre, q));
            }
        }
        // goals
        for (track, class) in [(yellow, ColourClass::Yellow), (blue, ColourClass::SkyBlue)] {
            let Some(longest) = track.longest else {
                continue;
            };
            let material = if class == ColourClass::of_material(self.own_goal.0) {
                self.own_goal
            } else if class == ColourClass::of_material(self.opp_goal.0) {
                self.opp_goal
            } else {
                continue;
            };
            let (l, r) = (
                track.left.unwrap_or(longest),
                track.right.unwrap_or(longest),
            );
            let cut = l.u < p.step || r.u + p.step >= w;
            let goal_point = |s: Seen| self.goal_point(seg, camera, cam, s);
            let point = if cut || track.columns < 2 {
                goal_point(longest)
            } else {
                match (goal_point(l), goal_point(r)) {
                    (Some(a), Some(b)) => Some((a + b) / 2.0),
                    _ => goal_point(longest),
                }
            };
            let Some(pt) = point else { continue };
            let share = seg.stats(class).kept_share();
            let mut q = (longest.run.len() as f64 / (4.0 * p.min_run as f64)).min(1.0) * share;
            if cut {
                q *= 0.5;
            }
            out.items
                .push(percept(ObjectKind::Goal, material.0, material.1, pt, q));
        }
        // beacons
        for (k, pat) in self.beacons.iter().enumerate().take(4) {
            let Some(s) = beacon_best[k] else { continue };
            let Some(surface) =
                point_from_run(camera, cam, s, pat.z_top, pat.z_bottom, h).map(|x| x.0)
            else {
                continue;
            };
            let dir = (surface - cam.truncate()).normalize_or_zero();
            let centre = surface + dir * pat.radius;
            let share = seg
                .stats(pat.upper)
                .kept_share()
                .min(seg.stats(pat.lower).kept_share());
            let q = (s.run.len() as f64 / (4.0 * p.min_run as f64)).min(1.0) * share;
            out.items
                .push(percept(ObjectKind::Beacon, pat.material, pat.id, centre, q));
        }
        // ball
        if let Some(s) = ball {
            let r = self.ball_radius_m;
            let mid = DVec2::new(
                s.u as f64 + 0.5,
                (s.run.top + s.run.bottom + 1) as f64 / 2.0,
            );
            let pt = if cam.z > r + 0.05 {
                camera.pixel_to_plane(mid, r)
            } else {
                point_from_run(camera, cam, s, 2.0 * r, 0.0, h).map(|x| x.0)
            };
            if let Some(pt) = pt {
                let share = seg.stats(ColourClass::Orange).kept_share();
                let q = (s.run.len() as f64 / (2.0 * p.min_run as f64)).min(1.0) * share;
                out.items
                    .push(percept(ObjectKind::Ball, self.ball_material, None, pt, q));
            }
        }
    }

    /// Ground point (robot frame) of a goal run: the bottom projected to the ground when
    /// carpet is visible right below it, else from the run's length and the goal height.
    fn goal_point(
        &self,
        seg: &Segmenter,
        camera: &CameraModel,
        cam: DVec3,
        s: Seen,
    ) -> Option<DVec2> {
        let h = seg.height();
        let below = s.run.bottom + 1;
        if below < h {
            let c = seg.class_at(s.u, below);
            if matches!(c, ColourClass::Green | ColourClass::White) {
                let px = DVec2::new(s.u as f64 + 0.5, below as f64);
                if let Some(g) = camera.pixel_to_ground(px) {
                    return Some(g);
                }
            }
        }
        point_from_run(camera, cam, s, self.goal_height_m, 0.0, h).map(|x| x.0)
    }

    /// Ground point (robot frame) where carpet starts below a run: the first classified
    /// pixel below the run must be green; unclassified pixels between (mixed edge pixels,
    /// blur, the shaded foot of a post) are counted to the object, so the carpet's first
    /// row is projected to the ground.
    fn ground_below(seg: &Segmenter, camera: &CameraModel, s: Seen) -> Option<DVec2> {
        let first = (s.run.bottom + 1..seg.height())
            .find(|&v| seg.class_at(s.u, v) != ColourClass::None)?;
        if seg.class_at(s.u, first) != ColourClass::Green {
            return None;
        }
        camera.pixel_to_ground(DVec2::new(s.u as f64 + 0.5, first as f64))
    }

    /// Ground point (robot frame) of a white post's near surface: the run's bottom
    /// projected to the ground when carpet is right below it, else from the run's length
    /// and the post height.
    fn post_point(
        &self,
        seg: &Segmenter,
        camera: &CameraModel,
        cam: DVec3,
        s: Seen,
    ) -> Option<DVec2> {
        Self::ground_below(seg, camera, s).or_else(|| {
            point_from_run(camera, cam, s, self.goal_height_m, 0.0, seg.height()).map(|x| x.0)
        })
    }

    /// The post candidate of column `u` (runs in [`Self::runs`]), horizon at row `hz`:
    /// the longest white run, after joining white runs separated only by unclassified
    /// pixels (blur and noise break a thin post), that is at least `min_run` long, crosses
    /// the horizon and passes [`Self::post_height_plausible`].
    fn post_candidate(
        &self,
        seg: &Segmenter,
        camera: &CameraModel,
        cam: DVec3,
        u: usize,
        hz: f64,
    ) -> Option<Run> {
        let mut best: Option<Run> = None;
        let mut i = 0;
        while i < self.runs.len() {
            let mut r = self.runs[i];
            i += 1;
            if r.class != ColourClass::White {
                continue;
            }
            while i < self.runs.len() && self.runs[i].class == ColourClass::White {
                r.bottom = self.runs[i].bottom;
                i += 1;
            }
            if r.len() >= self.params.min_run
                && (r.top as f64) < hz
                && ((r.bottom + 1) as f64) > hz
                && best.is_none_or(|b| r.len() > b.len())
                && self.post_height_plausible(seg, camera, cam, Seen { u, run: r })
            {
                best = Some(r);
            }
        }
        best
    }

    /// False when a post candidate standing on visible carpet, with its top inside the
    /// image, implies a height outside [`POST_HEIGHT_RATIO`] of the post height (true when
    /// it cannot be checked).
    fn post_height_plausible(
        &self,
        seg: &Segmenter,
        camera: &CameraModel,
        cam: DVec3,
        s: Seen,
    ) -> bool {
        if s.run.top == 0 {
            return true;
        }
        let Some(g) = Self::ground_below(seg, camera, s) else {
            return true;
        };
        let d = (g - cam.truncate()).length();
        let r = camera.pixel_ray(DVec2::new(s.u as f64 + 0.5, s.run.top as f64));
        let top = cam.z + d * r.z / r.truncate().length().max(1e-9);
        let ratio = top / self.goal_height_m;
        (POST_HEIGHT_RATIO.0..=POST_HEIGHT_RATIO.1).contains(&ratio)
    }

    /// Fills the reused run list for column `u` (gaps of up to `max_gap` unclassified
    /// pixels inside a run are bridged; green and white runs are kept as separators).
    fn column_runs(&mut self, seg: &Segmenter, u: usize) {
        self.runs.clear();
        let (w, h) = (seg.width(), seg.height());
        let cl = seg.cleaned();
        let gap = self.params.max_gap;
        let mut cur: Option<Run> = None;
        for v in 0..h {
            let c = ColourClass::from_id(cl[v * w + u]);
            if c == ColourClass::None {
                continue;
            }
            match cur.as_mut() {
                Some(r) if r.class == c && v <= r.bottom + 1 + gap => r.bottom = v,
                _ => {
                    if let Some(r) = cur.take() {
                        self.runs.push(r);
                    }
                    cur = Some(Run {
                        class: c,
                        top: v,
                        bottom: v,
                    });
                }
            }
        }
        if let Some(r) = cur {
            self.runs.push(r);
        }
    }
}

fn percept(
    kind: ObjectKind,
    material: Material,
    id: Option<LandmarkId>,
    p: DVec2,
    q: f64,
) -> Percept {
    Percept {
        kind,
        material,
        landmark: id,
        range_m: p.length(),
        bearing_rad: libm::atan2(p.y, p.x),
        orientation_rad: None,
        quality: q.clamp(0.0, 1.0),
        population: Vec::new(),
    }
}

/// Robot-frame ground point below an object whose run spans heights `z_bottom..z_top`
/// (metres above the ground): the horizontal distance from the camera solves
/// `tan(elevation_top) − tan(elevation_bottom) = (z_top − z_bottom) / d` with the
/// elevations of the run's top and bottom pixel edges, along the run's middle ray. A run
/// touching the image's top or bottom border is cut: then the visible end alone is
/// intersected with its plane. Returns the point and whether the run was cut.
fn point_from_run(
    camera: &CameraModel,
    cam: DVec3,
    s: Seen,
    z_top: f64,
    z_bottom: f64,
    height: usize,
) -> Option<(DVec2, bool)> {
    let u = s.u as f64 + 0.5;
    let vt = s.run.top as f64;
    let vb = (s.run.bottom + 1) as f64;
    let cut_top = s.run.top == 0;
    let cut_bottom = s.run.bottom + 1 >= height;
    match (cut_top, cut_bottom) {
        (false, false) => {
            let elev = |v: f64| {
                let r = camera.pixel_ray(DVec2::new(u, v));
                r.z / r.truncate().length().max(1e-9)
            };
            let dt = elev(vt) - elev(vb);
            if dt <= 1e-6 {
                return None;
            }
            let d = (z_top - z_bottom) / dt;
            let mid = camera.pixel_ray(DVec2::new(u, (vt + vb) / 2.0));
            let dir = mid.truncate().normalize_or_zero();
            Some((cam.truncate() + dir * d, false))
        }
        (true, false) if (cam.z - z_bottom).abs() > 0.05 => camera
            .pixel_to_plane(DVec2::new(u, vb), z_bottom)
            .map(|p| (p, true)),
        (false, true) if (cam.z - z_top).abs() > 0.05 => camera
            .pixel_to_plane(DVec2::new(u, vt), z_top)
            .map(|p| (p, true)),
        _ => None,
    }
}
