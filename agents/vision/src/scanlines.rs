//! The scan-line detector (thesis §3, methods §2.2): vertical scan lines every `step`
//! columns over the cleaned class image; per object colour the runs of its class.
//!
//! * **Beacons**: a run of one band colour directly above a run of the other (gap ≤
//!   `max_gap` pixels); the vertical order (upper, lower) names the beacon by the field's
//!   band data. Distance from the two bands' known heights (see `point_from_run`).
//! * **Box goals** (four-legged field: yellow, sky-blue; runs not used by a beacon, nor
//!   a beacon's band left over where its other band did not pair with it: a run of a
//!   colour of a detected beacon's bands that overlaps the rows where they paired,
//!   within a scan step of the columns where they did, is that beacon's edge; a run
//!   standing on an upright, whose foot on the carpet below is nearer than two thirds
//!   of the distance the run would have as a whole goal, is a band on its pole — a
//!   goal stands on the carpet, with at most the goal line between): the
//!   leftmost and rightmost scan columns with a run of at least `min_run` pixels are the
//!   goal's ends. The goal is reported at its goal line's centre (the landmark), the
//!   midpoint of its two **front corners** (the side walls' front faces): each end is
//!   followed pixel by pixel along its run's middle row to the outline's outermost
//!   column, and from there towards the outline's middle while the foot (the goal's
//!   pixels followed down, then carpet or a line right below, possibly past up to
//!   `max_gap` unclassified rows — a distant line too thin to be classified) goes on
//!   down the image; where it rises, the corner is passed. The outline's end is a front
//!   corner where the camera is between the side walls' outer faces, the near side
//!   wall's back corner (the goal's depth behind the goal line) where it is beyond one,
//!   whose outer face then runs down to the front corner; an end scan column lies up to
//!   a step inside the outline, where a distant goal shows its back wall through the
//!   mouth. When a side has no foot in view: each end column's ground point (bottom
//!   projected to the ground as above, else from the run's length and the goal's
//!   height) and their midpoint. Either way, when the two points lie farther apart
//!   than a goal's outline diagonal plus an
//!   eighth of their summed ranges (an end that is a sliver of a side wall, ranged from
//!   its length as if it were the whole goal's height), the longest run stands for
//!   the goal. A goal cut by the image border
//!   is reported from its longest run with half the quality. The goal's colour tells own
//!   from opponent (`field.own_goal_material` / `opp_goal_material`).
//! * **Ball** (orange): the longest orange run below the horizon; its midpoint is the ball
//!   centre's image row, projected to the plane at the ball's radius.
//! * **Ball** (white, the SPL ball with black patches on `spl-2020`, whose lines and
//!   goals are white too): its pixels are white or unclassified (the patches, the mixed
//!   edge). Seeds: on every other scan column, each stretch of such pixels below the
//!   horizon with at least two white pixels (one that goes on up to the horizon is a post
//!   or a robot). A ball on the carpet seen at image point p has a known image radius ρ(p):
//!   p's ray meets the plane at the ball's radius, and the ball's angular radius at that
//!   distance is `asin(r / D)`. So the seed's top edge (or its bottom edge when the top
//!   runs on into a line behind the ball; their mean when both are edges and agree) gives
//!   the centre row, the row through it the centre column, and the centroid of the ball
//!   pixels inside the disc of radius ρ refines the centre three times. **Distance**: the
//!   centre's ray to the plane at the ball's radius, through the camera model (sub-pixel
//!   from the centroid). The disc must be ≥ 90 % ball pixels, ≥ 10 % white, and from ρ ≥
//!   3 px ≥ 4 % patch pixels (below 3 px, where patches cannot show, ≥ 40 % white: a
//!   junction of lines too thin to be classified is otherwise a ball) (unclassified with white above and below in their column: a
//!   line's mixed edge has not); the ring around it ≥ 50 % green among its classified
//!   pixels; ρ ≥ 2.4 px (about 6 m with the NAO V6 at 320 × 240). **Apparent size**
//!   cross-check: in five columns across the disc the height of the ball pixels against
//!   the chord the range predicts (heights, because horizontal motion blur leaves them
//!   alone; the chord taken at the column's offset less half the blur the centre row
//!   shows): a column that runs on into a line proves nothing, one outside 0.7–1.35 × its
//!   chord (± 2 px) rejects the disc, and at least two must agree; the mean ratio's
//!   agreement (tolerance 25 %) is multiplied into the quality, with the disc's ball share
//!   and ring green share, halved for a disc cut by the image border. The best disc is the
//!   ball.
//! * **Posts** (SPL fields, whose goals are two posts under a crossbar: coloured on
//!   spl-2008, white on spl-2020; off while the camera is not below the crossbar). A post
//!   *crosses the horizon* while the camera is lower than its top; field lines (and a
//!   white ball) lie on the ground, below the horizon, and the crossbar stays above it.
//!   So posts are looked for pixel by pixel on the three rows just below the horizon
//!   (not only on the scan lines: a distant post blurred by the turning head can be
//!   three pixels wide): each stretch of the goal colour there is a candidate (stretches
//!   of different rows that overlap are one), its middle the post's axis and bearing.
//!   In the candidate's column with the most pixels of its colour from there down (the
//!   middle one on ties), its pixels are followed up and down (unclassified pixels
//!   bridged: blur breaks a thin post up): the **foot** is the first classified row below
//!   (the unclassified rows between are the post's blurred or shaded foot) when that is
//!   carpet, or a line below a coloured post, or before it an unclassified row whose
//!   stretch reaches well beyond the post's last row (a line too thin to be classified
//!   running under the post); for a white post whose white goes on into
//!   a line below it, the first row where the white stretch narrows to a line or widens
//!   along one is the foot too, and of the two feet the one whose implied height is
//!   nearer the post's is taken. The **distance** is the foot's pixel projected to the ground through the
//!   camera model (the top's edge is the less sharp one under motion blur); with the
//!   foot out of view, the top's elevation at the post height; with both out of view (a
//!   post close by), the apparent width. The post radius is added along the ray: the
//!   percept is the post's centre. Cross-checks, each an agreement `1 / (1 + (x/tol)²)`
//!   multiplied into the quality: the **height** implied by foot and top (`x` = height
//!   ratio − 1, tolerance 4 %; outside ±25 % the candidate is dropped: shorter objects
//!   such as robots), or 0.6 when the top or foot is out of view (0.36 when only the
//!   width ranged it); the **apparent width** against the width the range predicts
//!   (pixels beyond a slack of 6 narrower / 2 wider — motion blur leaves a post's mixed
//!   edge pixels unclassified — relative to the prediction, tolerance 0.35). A post
//!   touching the image's left or right border gets half the quality; a candidate that
//!   overlaps a better one is dropped; at most 4 posts per colour.
//!   Posts are reported as `ObjectKind::Post` in their colour with `landmark: None` (the
//!   two posts of one goal look alike; on spl-2020 all four do), as the oracle does.
//! * **Goals from posts** (coloured posts only: two white goals cannot be told apart, so
//!   spl-2020 gets posts only). Two posts of one colour whose distance apart is within
//!   0.8–1.25 × the goal's post spacing (at least one of them height-checked; the pair
//!   nearest the spacing) are the goal: its centre is their midpoint, its quality the
//!   lower post quality times the spacing agreement (tolerance 12 %). One post alone:
//!   the crossbar leaving its top is followed pixel column by pixel column, a straight
//!   line fitted to its top edge in the image, and the line's ends projected to the
//!   plane of the goal's top give the goal line's direction; the centre is half the post
//!   spacing from the post along it, with quality 0.7 × the post's × the share of half
//!   the spacing the crossbar showed. The goal's colour names it (own / opponent).
//!
//! Ranges and bearings are converted from the camera to the robot's centre with the
//! camera's position in the robot frame.

use crate::colour::{ColourClass, ColourTables, Lut};
use crate::segment::{CLEANUP_K, Segmenter, run_end};
use camera::{CameraModel, ColourSpace, Frame};
use field::params::Int;
use field::preset::{FieldMap, LandmarkId, LandmarkKind};
use field::{Kinds, Material, ObjectKind, ParamError, Params, Percept, Percepts};
use glam::{DVec2, DVec3};
use posts::{PostFix, PostGeometry, Span};

mod ball;
mod gather;
mod posts;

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

/// Most posts of one colour reported per frame.
const MAX_POSTS: usize = 4;
/// Quality factor of a goal placed from one post and the crossbar's direction (at most
/// this share of the post's quality: the direction is the less certain part).
const CROSSBAR_GOAL: f64 = 0.7;
/// A goal-coloured run on a white stand whose foot is nearer than this share of the
/// run's distance as a whole goal is not a goal (see `Scanlines::stands_on_upright`).
const STAND_RATIO: f64 = 0.67;
/// Most post candidates of one colour measured per frame.
const MAX_SPANS: usize = 8;

/// A colour whose goals are posts: what its posts and goal are reported as.
#[derive(Debug, Clone, Copy)]
struct PostColour {
    class: ColourClass,
    material: Material,
    /// The goal of this colour, when two posts of it may be reported as that goal (not
    /// for white posts: both goals are white).
    goal: Option<LandmarkId>,
}

/// Where a beacon's two bands paired in one frame: scan columns `first..=last`, rows
/// `top..=bottom` (the union over those columns).
#[derive(Debug, Clone, Copy)]
struct BandBox {
    first: usize,
    last: usize,
    top: usize,
    bottom: usize,
}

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
    /// The scan columns of the frame's cleaned classes, each contiguous (column `k`, at
    /// `u = step / 2 + k · step`, is `columns[k * h..(k + 1) * h]`).
    columns: Vec<u8>,
    /// The white ball's reused buffers.
    ball_scratch: ball::Scratch,
    /// The frame's goal-coloured runs (box goals), kept until the beacons are known.
    goal_runs: Vec<Seen>,
    beacons: Vec<BeaconPattern>,
    own_goal: (Material, Option<LandmarkId>),
    opp_goal: (Material, Option<LandmarkId>),
    goal_height_m: f64,
    /// The farthest apart two points of a box goal can be on the ground: the diagonal of
    /// its outline (width between the side walls' outer faces, depth).
    goal_span_m: f64,
    ball_radius_m: f64,
    ball_material: Material,
    /// Post goals: their geometry (`None` on fields with box goals).
    post_geo: Option<PostGeometry>,
    /// The post colours (one for white goals, two for coloured ones).
    post_colours: [Option<PostColour>; 2],
    /// The kinds of object it reports on this field.
    reports: Kinds,
}

impl Scanlines {
    /// Builds the detector for `field` with the committed default colour tables.
    pub fn new(field: &FieldMap, params: &Params) -> Result<Scanlines, ParamError> {
        Self::with_tables(field, params, &ColourTables::defaults())
    }

    /// Builds the detector with explicit colour tables.
    pub fn with_tables(
        field: &FieldMap,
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
        let posts_field = field.goal.kind == field::preset::GoalKind::Posts;
        let mut post_colours = [None; 2];
        if posts_field {
            let own = (field.own_goal_material, goal_id(field::preset::End::Own));
            let opp = (field.opp_goal_material, goal_id(field::preset::End::Opp));
            let mut n = 0;
            for (material, id) in [own, opp] {
                let class = ColourClass::of_material(material);
                if class == ColourClass::None
                    || post_colours
                        .iter()
                        .flatten()
                        .any(|p: &PostColour| p.class == class)
                {
                    continue;
                }
                // two goals alike (white) cannot be told apart: posts only
                let alike = class == ColourClass::of_material(own.0)
                    && class == ColourClass::of_material(opp.0);
                post_colours[n] = Some(PostColour {
                    class,
                    material,
                    goal: if alike { None } else { id },
                });
                n += 1;
            }
        }
        let mut reports = Kinds::NONE;
        if !beacons.is_empty() {
            reports = reports.with(ObjectKind::Beacon);
        }
        if !posts_field || post_colours.iter().flatten().any(|p| p.goal.is_some()) {
            reports = reports.with(ObjectKind::Goal);
        }
        if posts_field && post_colours.iter().any(Option::is_some) {
            reports = reports.with(ObjectKind::Post);
        }
        if matches!(
            ColourClass::of_material(field.ball_material),
            ColourClass::Orange | ColourClass::White
        ) {
            reports = reports.with(ObjectKind::Ball);
        }
        Ok(Scanlines {
            reports,
            params,
            lut_ycbcr: Lut::build(&tables.ycbcr),
            lut_yuv: Lut::build(&tables.yuv),
            seg: Segmenter::new(0, 0, params.cleanup_k),
            runs: Vec::with_capacity(64),
            columns: Vec::new(),
            ball_scratch: ball::Scratch::default(),
            goal_runs: Vec::with_capacity(256),
            beacons,
            own_goal: (field.own_goal_material, goal_id(field::preset::End::Own)),
            opp_goal: (field.opp_goal_material, goal_id(field::preset::End::Opp)),
            goal_height_m: field.goal.height_m,
            goal_span_m: (2.0 * field.goal.post_centre_y_m + field.goal.post_diameter_m)
                .hypot(field.goal.depth_m),
            ball_radius_m: field.ball_diameter_m / 2.0,
            ball_material: field.ball_material,
            post_geo: posts_field.then_some(PostGeometry {
                height_m: field.goal.height_m,
                radius_m: field.goal.post_diameter_m / 2.0,
                spacing_m: 2.0 * field.goal.post_centre_y_m,
            }),
            post_colours,
        })
    }

    /// The kinds of object it reports on its field: goals (box goals, and goals of two
    /// coloured posts), posts (post goals), beacons (where the field has them), the ball
    /// (orange or white). Whole box goals are never reported as posts, and the two white
    /// goals of `spl-2020` only as posts.
    pub fn reports(&self) -> Kinds {
        self.reports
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
        // per beacon pattern, the box its two bands matched in: first and last column,
        // top and bottom row
        let mut beacon_box: [Option<BandBox>; 4] = [None; 4];
        let mut ball: Option<Seen> = None;
        let cam = camera.position_in_robot();
        // posts cross the horizon only while the camera is below the crossbar
        let post_geo = self
            .post_geo
            .filter(|g| cam.z < g.height_m - 2.0 * g.radius_m);
        let box_goals = self.post_geo.is_none();
        self.goal_runs.clear();
        self.gather_columns(seg);
        let mut u = p.step / 2;
        let mut k = 0;
        while u < w {
            self.column_runs(k, h);
            k += 1;
            let n = self.runs.len();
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
                        let bx = beacon_box[k].get_or_insert(BandBox {
                            first: u,
                            last: u,
                            top: run.top,
                            bottom: run.bottom,
                        });
                        bx.last = u;
                        bx.top = bx.top.min(run.top);
                        bx.bottom = bx.bottom.max(run.bottom);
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
                match r.class {
                    ColourClass::Yellow | ColourClass::SkyBlue
                        if box_goals
                            && !self.stands_on_upright(
                                camera,
                                cam,
                                h,
                                seen,
                                &self.runs[i + 1..],
                            ) =>
                    {
                        self.goal_runs.push(seen);
                    }
                    ColourClass::Orange => {
                        let mid = (r.top + r.bottom) as f64 / 2.0 + 0.5;
                        let below =
                            horizon.is_none_or(|hz| mid >= hz.v_at(u as f64 + 0.5, w as f64) - 2.0);
                        if below && ball.is_none_or(|b| r.len() > b.run.len()) {
                            ball = Some(seen);
                        }
                    }
                    _ => {}
                }
            }
            u += p.step;
        }
        // goal tracks, from the goal-coloured runs that are not a detected beacon's band:
        // where the beacon's other band is too short to pair (its edge columns, a band
        // cut by blur), a band alone is left over, and taken for a goal it is reported
        // many metres away at the beacon's bearing. Such a run lies beside (within a scan
        // step of) the columns where that beacon's bands paired and overlaps their rows;
        // a goal seen beside or behind the beacon keeps its other columns and rows.
        let mut yellow = GoalTrack::default();
        let mut blue = GoalTrack::default();
        for &seen in &self.goal_runs {
            let r = seen.run;
            let in_beacon = self.beacons.iter().zip(&beacon_box).any(|(pat, bx)| {
                bx.is_some_and(|bx| {
                    (pat.upper == r.class || pat.lower == r.class)
                        && seen.u + p.step >= bx.first
                        && seen.u <= bx.last + p.step
                        && r.top <= bx.bottom + p.max_gap
                        && r.bottom + p.max_gap >= bx.top
                })
            });
            if in_beacon {
                continue;
            }
            let track = if r.class == ColourClass::Yellow {
                &mut yellow
            } else {
                &mut blue
            };
            let u = seen.u;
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
        // posts, and goals from two posts
        if let Some(geo) = post_geo {
            for pc in self.post_colours.iter().flatten() {
                let Some(hz) = horizon else { break };
                let share = seg.stats(pc.class).kept_share();
                let mut spans = [Span::default(); MAX_SPANS];
                let n_spans = posts::find(seg, pc.class, &hz, &mut spans);
                let mut fixes: [Option<(PostFix, f64)>; MAX_POSTS] = [None; MAX_POSTS];
                let mut n_fix = 0;
                for sp in &spans[..n_spans] {
                    let Some(fix) = posts::measure(seg, camera, cam, &geo, pc.class, sp, p.min_run)
                    else {
                        continue;
                    };
                    let mut q = share * fix.agreement;
                    if fix.cut {
                        q *= 0.5;
                    }
                    if n_fix < MAX_POSTS {
                        fixes[n_fix] = Some((fix, q));
                        n_fix += 1;
                    }
                }
                let mut list = [PostFix::default(); MAX_POSTS];
                for (i, f) in fixes.iter().flatten().enumerate() {
                    list[i] = f.0;
                }
                let pair = posts::best_pair(&list[..n_fix], &geo);
                for (fix, q) in fixes.iter().flatten() {
                    out.items
                        .push(percept(ObjectKind::Post, pc.material, None, fix.centre, *q));
                }
                let Some(goal) = pc.goal else { continue };
                if let Some((i, j, kk)) = pair {
                    let (a, b) = (fixes[i].expect("listed"), fixes[j].expect("listed"));
                    let q = a.1.min(b.1) * posts::agreement(kk - 1.0, posts::SPACING_TOLERANCE);
                    let centre = (a.0.centre + b.0.centre) / 2.0;
                    out.items.push(percept(
                        ObjectKind::Goal,
                        pc.material,
                        Some(goal),
                        centre,
                        q,
                    ));
                } else if n_fix == 1 {
                    // one post: the crossbar leaving it points at the goal's centre
                    let (fix, q) = fixes[0].expect("listed");
                    let hz = horizon.map_or(h as f64, |hz| hz.v_at(fix.u, w as f64));
                    if let Some((centre, share)) =
                        posts::centre_from_crossbar(seg, camera, &geo, pc.class, &fix, hz)
                    {
                        let q = q * CROSSBAR_GOAL * share;
                        out.items.push(percept(
                            ObjectKind::Goal,
                            pc.material,
                            Some(goal),
                            centre,
                            q,
                        ));
                    }
                }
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
            // the front corners' midpoint (the goal line's centre), else the end columns'
            // midpoint, unless the ends lie farther apart than one goal can
            // (with a quarter of their mean range for ranging error): an end column whose
            // run is a sliver of the goal (a side wall's foot, no carpet right under it)
            // is ranged from its length as if it were the whole goal's height, many
            // metres too far; the longest run then stands for the goal
            let point = if cut || track.columns < 2 {
                goal_point(longest)
            } else if let Some(pt) = self.goal_from_corners(seg, camera, l, r) {
                Some(pt)
            } else {
                match (goal_point(l), goal_point(r)) {
                    (Some(a), Some(b))
                        if (a - b).length()
                            <= self.goal_span_m + 0.125 * (a.length() + b.length()) =>
                    {
                        Some((a + b) / 2.0)
                    }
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
        // ball: the white SPL ball by its disc, an orange one by its longest run
        if ColourClass::of_material(self.ball_material) == ColourClass::White {
            let found = ball::find(
                seg,
                camera,
                self.ball_radius_m,
                horizon.as_ref(),
                p.step,
                &mut self.ball_scratch,
            );
            if let Some(fix) = found {
                let q = fix.quality * seg.stats(ColourClass::White).kept_share();
                out.items.push(percept(
                    ObjectKind::Ball,
                    self.ball_material,
                    None,
                    fix.centre,
                    q,
                ));
            }
        } else if let Some(s) = ball {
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
    /// carpet (or a line) is visible right below it, or below at most `max_gap`
    /// unclassified rows (a distant line along the goal's base, too thin to be
    /// classified), else from the run's length and the goal height.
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
            // up to `max_gap` unclassified rows first: a line too thin to be classified
            // (partly covering its pixels) along the goal's base, or the mixed edge
            let c = (below..h.min(below + 1 + self.params.max_gap))
                .map(|v| seg.class_at(s.u, v))
                .find(|&c| c != ColourClass::None)
                .unwrap_or(ColourClass::None);
            if matches!(c, ColourClass::Green | ColourClass::White) {
                let px = DVec2::new(s.u as f64 + 0.5, below as f64);
                if let Some(g) = camera.pixel_to_ground(px) {
                    return Some(g);
                }
            }
        }
        point_from_run(camera, cam, s, self.goal_height_m, 0.0, h).map(|x| x.0)
    }

    /// The goal-line centre of a box goal (robot frame) from its two front corners, `l`
    /// and `r` the leftmost and rightmost scan columns' runs. The goal is open at the
    /// front: its side walls run back from the goal line to the back wall, and the
    /// landmark is the goal line's centre, between the side walls' front faces. An end
    /// scan column lies up to a step inside the goal's outline, where it may see a side
    /// wall's face or, through the mouth, the back wall, whose feet are up to the goal's
    /// depth behind the goal line; and where the camera is beyond a side wall's outer
    /// face, the outline's end on that side is the wall's back corner. Seen from the
    /// field, each front corner is the nearest point of the goal on its side (a side
    /// wall's outer face recedes from it, its inner face and the back wall lie behind
    /// it): so each end is followed pixel by pixel along its run's middle row to the
    /// outline's outermost column, and from there inwards to the outline's middle, the
    /// column whose foot is lowest in the image (the outermost on ties) is the front
    /// corner. `None` when a side has no column with a foot on the carpet (or a line) in
    /// view, or the two corners lie farther apart than the goal's outline diagonal (with
    /// an eighth of their summed ranges for ranging error).
    fn goal_from_corners(
        &self,
        seg: &Segmenter,
        camera: &CameraModel,
        l: Seen,
        r: Seen,
    ) -> Option<DVec2> {
        let (ul, vl) = self.outline_end(seg, l, -1)?;
        let (ur, vr) = self.outline_end(seg, r, 1)?;
        if ur < ul {
            return None;
        }
        let mid = (ul + ur) / 2;
        let class = l.run.class;
        let corner = |cols: &mut dyn Iterator<Item = usize>, v: usize| -> Option<DVec2> {
            let mut best: Option<(usize, usize)> = None;
            for u in cols {
                let Some(below) = self.foot_in_column(seg, class, u, v) else {
                    continue;
                };
                match best {
                    // the foot rises: past the corner
                    Some(b) if below < b.1 => break,
                    Some(b) if below == b.1 => {}
                    _ => best = Some((u, below)),
                }
            }
            let (u, below) = best?;
            camera.pixel_to_ground(DVec2::new(u as f64 + 0.5, below as f64))
        };
        let a = corner(&mut (ul..=mid), vl)?;
        let b = corner(&mut (mid..=ur).rev(), vr)?;
        if (a - b).length() > self.goal_span_m + 0.125 * (a.length() + b.length()) {
            return None;
        }
        Some((a + b) / 2.0)
    }

    /// The outermost column of a box goal's outline at one end, and the row it was found
    /// on: from the middle row of the end scan column's run `s`, the goal's pixels
    /// followed outwards (`dir` −1: left, +1: right) to the last one of its class.
    fn outline_end(&self, seg: &Segmenter, s: Seen, dir: isize) -> Option<(usize, usize)> {
        let w = seg.width();
        let class = s.run.class;
        let v = (s.run.top + s.run.bottom) / 2;
        if seg.class_at(s.u, v) != class {
            return None;
        }
        let mut u = s.u;
        loop {
            let next = u as isize + dir;
            if next < 0 || next >= w as isize || seg.class_at(next as usize, v) != class {
                return Some((u, v));
            }
            u = next as usize;
        }
    }

    /// The row below a goal's pixels of `class` in column `u` from row `v` down
    /// (unclassified pixels bridged, as a run's gaps are), when carpet or a line is right
    /// below it (past at most `max_gap` unclassified rows, as [`Self::goal_point`]);
    /// `None` when row `v` is not of `class`, or something else is below.
    fn foot_in_column(
        &self,
        seg: &Segmenter,
        class: ColourClass,
        u: usize,
        v: usize,
    ) -> Option<usize> {
        let h = seg.height();
        if seg.class_at(u, v) != class {
            return None;
        }
        let gap = self.params.max_gap;
        let (mut bottom, mut y) = (v, v + 1);
        while y < h && y <= bottom + 1 + gap {
            match seg.class_at(u, y) {
                c if c == class => bottom = y,
                ColourClass::None => {}
                _ => break,
            }
            y += 1;
        }
        let below = bottom + 1;
        let c = (below..h.min(below + 1 + gap))
            .map(|y| seg.class_at(u, y))
            .find(|&c| c != ColourClass::None)?;
        matches!(c, ColourClass::Green | ColourClass::White).then_some(below)
    }

    /// Whether the goal-coloured run `s` stands on an upright (a beacon's pole, and its
    /// other band) rather than on the carpet. `below` are the column's runs under `s`,
    /// top down: followed through white runs and runs of the other goal colour
    /// (unclassified pixels between them skipped) to the first carpet run, whose top is the upright's foot;
    /// it is one when the foot is nearer than [`STAND_RATIO`] × the distance `s` would
    /// have as a whole goal (from its length and the goal's height). Under a goal the
    /// white is the goal line, whose far edge is the goal's base, only the line's width
    /// nearer. Under a beacon band whose other band did not pair with it (blurred
    /// narrower than the scan step, or not classified in this light) it is the pole,
    /// standing where the band is, a fraction of that distance away: a 0.1 m band 2.8 m
    /// away looks like a 0.3 m goal 8.4 m away to a camera at the goal's height. More of
    /// the run's own colour below (a goal broken up by noise), any other class (a ball),
    /// or no carpet before the image bottom decides nothing.
    fn stands_on_upright(
        &self,
        camera: &CameraModel,
        cam: DVec3,
        h: usize,
        s: Seen,
        below: &[Run],
    ) -> bool {
        let mut foot = None;
        for b in below {
            match b.class {
                ColourClass::Green => {
                    foot = Some(b.top);
                    break;
                }
                ColourClass::White | ColourClass::Yellow | ColourClass::SkyBlue => {}
                _ => return false,
            }
        }
        // the goal run right on the carpet: nothing stands under it
        let Some(foot) = foot.filter(|&f| f > s.run.bottom + 1 + self.params.max_gap) else {
            return false;
        };
        let Some(foot) = camera.pixel_to_ground(DVec2::new(s.u as f64 + 0.5, foot as f64)) else {
            return false;
        };
        let Some((whole, _)) = point_from_run(camera, cam, s, self.goal_height_m, 0.0, h) else {
            return false;
        };
        let c = cam.truncate();
        (foot - c).length() < STAND_RATIO * (whole - c).length()
    }

    /// Copies the scan columns of `seg`'s cleaned classes into [`Scanlines::columns`],
    /// one after the other (the run lists read them top down; a column of the row-major
    /// image is `w` bytes apart from pixel to pixel).
    fn gather_columns(&mut self, seg: &Segmenter) {
        let (w, h) = (seg.width(), seg.height());
        let step = self.params.step;
        let n = w.saturating_sub(step / 2).div_ceil(step);
        self.columns.resize(n * h, 0);
        gather::gather(seg.cleaned(), w, h, step, &mut self.columns);
    }

    /// Fills the reused run list for scan column `k` (of height `h`, gathered by
    /// [`gather_columns`](Self::gather_columns)): gaps of up to `max_gap` unclassified
    /// pixels inside a run are bridged; green and white runs are kept as separators.
    /// Taken run of equal ids by run (eight at a time), the same runs as pixel by pixel:
    /// inside a run of equal ids, every pixel after the first extends the run the first
    /// one started or extended.
    fn column_runs(&mut self, k: usize, h: usize) {
        self.runs.clear();
        let col = &self.columns[k * h..(k + 1) * h];
        let gap = self.params.max_gap;
        let mut cur: Option<Run> = None;
        let mut v = 0;
        while v < h {
            let c = ColourClass::from_id(col[v]);
            let end = run_end(col, v);
            if c != ColourClass::None {
                match cur.as_mut() {
                    Some(r) if r.class == c && v <= r.bottom + 1 + gap => r.bottom = end - 1,
                    _ => {
                        if let Some(r) = cur.take() {
                            self.runs.push(r);
                        }
                        cur = Some(Run {
                            class: c,
                            top: v,
                            bottom: end - 1,
                        });
                    }
                }
            }
            v = end;
        }
        if let Some(r) = cur {
            self.runs.push(r);
        }
    }

    /// The run list of column `u` pixel by pixel, as it was before the gathered columns
    /// (the reference of `tests::column_runs_are_the_pixel_by_pixel_ones`).
    #[cfg(test)]
    fn column_runs_reference(&self, seg: &Segmenter, u: usize) -> Vec<Run> {
        let mut runs = Vec::new();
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
                        runs.push(r);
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
            runs.push(r);
        }
        runs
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

#[cfg(test)]
mod tests {
    use super::{ScanParams, Scanlines};
    use crate::segment::Segmenter;
    use field::Params;
    use field::params::ParamValue;
    use field::preset::FieldMap;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn column_runs_are_the_pixel_by_pixel_ones() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let field = FieldMap::preset("spl-2020").expect("a preset");
        for (w, h) in [(320usize, 240usize), (208, 160), (7, 5), (1, 3)] {
            for step in [1usize, 2, 3, 4, 5, 8, 32] {
                for gap in [0usize, 1, 2, 5] {
                    let mut params = Params::new();
                    params.set("step", ParamValue::Int(step as i64));
                    params.set("max_gap", ParamValue::Int(gap as i64));
                    let mut d = Scanlines::new(&field, &params).expect("a detector");
                    assert_eq!(
                        *d.params(),
                        ScanParams {
                            step,
                            max_gap: gap,
                            ..*d.params()
                        }
                    );
                    // runs of random length and class (ids past the classes read as none)
                    let mut ids = Vec::with_capacity(w * h);
                    while ids.len() < w * h {
                        let id = if rng.random_range(0..20) == 0 {
                            7
                        } else {
                            rng.random_range(0..6)
                        };
                        let len = rng.random_range(1..12);
                        ids.extend(std::iter::repeat_n(id, len));
                    }
                    ids.truncate(w * h);
                    let seg = Segmenter::from_cleaned(w, h, ids);
                    d.gather_columns(&seg);
                    let (mut u, mut k) = (step / 2, 0);
                    while u < w {
                        d.column_runs(k, h);
                        assert_eq!(
                            d.runs,
                            d.column_runs_reference(&seg, u),
                            "u {u} step {step}"
                        );
                        u += step;
                        k += 1;
                    }
                }
            }
        }
    }
}
