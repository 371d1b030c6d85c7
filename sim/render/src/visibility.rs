//! What the camera can see of an object: the one visibility model of the world side,
//! shared by the `oracle` detector (which must not report what the camera cannot see) and
//! the harness's detection evaluation (which scores detections against it).
//!
//! # Geometry
//! Every object is the solid the renderer draws for it ([`crate::Renderer`]), with the same
//! dimensions: a box goal is its back wall and two side walls (cuboids of the post
//! diameter's thickness, the goal's height), a post goal its two post cylinders and the
//! crossbar; a *post* landmark of a box goal is the front end of its side wall (one post
//! diameter deep), of a post goal its cylinder; a beacon is one cylinder of its diameter
//! from the floor to its top; the ball a sphere; another robot the cuboid of its box
//! footprint (turned with its heading) or the cylinder of its circle footprint, up to its
//! height (not its bounding circle); clutter and scripted occluders are vertical panels.
//!
//! # Measure
//! [`Visibility::measure`] samples the box of the object's projected bounding corners in
//! the image plane and casts each sample pixel's ray through the scene: a ray that hits
//! the object is one of its samples, standing for its grid cell's area; it is
//! *unoccluded* when no other object's solid is entered nearer along the ray. The part
//! of the box inside the image is sampled at pixel centres (as the renderer paints a
//! pixel whose centre an object covers): a column per pixel and a row per 2, at most
//! 16 × 8 evenly spread when other solids can be in the way, 8 × 4 when only the image
//! border cuts the object, so a sliver of one pixel column at the border is seen; the parts
//! outside the image coarsely (at most 4 × 2 each: they only count to the whole). An
//! object reaching behind the camera's near plane is sampled on a 16 × 8 (8 × 4) grid of
//! the tangents of azimuth and elevation around the direction to it instead. The parts of
//! one goal (walls, posts, crossbar) never occlude each other: seen from the field (in
//! front of the goal line) no part of a goal hides another.
//!
//! Exact shortcuts keep the common frame cheap: an object whose ground-plane bounding
//! circles lie outside the wedge of azimuths the image's corner rays span, or whose
//! bounding corners all project beyond one image edge, has nothing in the image
//! (fraction 0, nothing cast);
//! an object no other solid can come between (by the objects' bounding circles in the
//! ground plane and their distances) whose corners all project inside the image is wholly
//! visible (fraction 1, nothing cast). [`Visibility::unoccluded`] measures occlusion alone,
//! wherever the object projects (the oracle without a field of view).
//!
//! The renderer paints far to near by each object's reference point rather than per
//! pixel, so in rare overlaps the image can differ from the exact geometry here; the
//! tests compare this model with rendered pixels.

use crate::{Clutter, Scene, SceneRobot};
use camera::CameraModel;
use field::{FieldMap, Footprint, GoalKind, LandmarkKind, Pose2};
use glam::{DMat3, DVec2, DVec3};

/// An object counts as visible when at least this share of it is in the image and
/// unoccluded (the detection evaluation's detection rate; the oracle's occlusion test).
pub const VISIBLE_MIN: f64 = 0.5;

/// Most columns and rows over the object's part inside the image when other solids can
/// be in the way.
const FINE: (usize, usize) = (16, 8);
/// The same when nothing can be in the way (only the image border cuts it).
const FINE_BORDER: (usize, usize) = (8, 4);
/// Most columns and rows over each part outside the image.
const COARSE: (usize, usize) = (4, 2);
/// Pixels per sample column at most (fewer columns where the limits above cap them).
const PX_PER_COL: f64 = 1.0;
/// Pixels per sample row at most (likewise).
const PX_PER_ROW: f64 = 2.0;
/// Largest tangent of the sampled extent (about 84°): objects reaching beside or behind
/// the camera are sampled up to it.
const TAN_MAX: f64 = 10.0;
/// Margin of the image's wedge of azimuths (tangent units) in the quick reject.
const WEDGE_MARGIN: f64 = 0.01;
/// A solid entered less than this much nearer than the object (metres along the ray)
/// does not occlude it (coincident faces).
const TIE_M: f64 = 1e-6;

/// What to measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// A landmark by its index in the field's landmark map (`FieldMap::landmarks`).
    Landmark(usize),
    /// The ball (nothing when the scene has none).
    Ball,
}

/// The result of [`Visibility::measure`]: shares of the object's sample rays (the counts
/// themselves depend on which path measured them, so only the shares are public).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Seen {
    /// Image area (pixels², or grid cells behind the camera) of the samples on the object.
    samples: f64,
    /// Of that, in the image.
    in_image: f64,
    /// Of that, unoccluded.
    visible: f64,
    /// Unoccluded, in the image or not.
    unoccluded: f64,
}

impl Seen {
    /// Share of the object that projects into the image (0 without samples).
    pub fn in_image_fraction(&self) -> f64 {
        ratio(self.in_image, self.samples)
    }

    /// Share of the object that is in the image and unoccluded (0 without samples).
    pub fn fraction(&self) -> f64 {
        ratio(self.visible, self.samples)
    }

    /// Share of the object's in-image part that is unoccluded (0 when none is in the image).
    pub fn unoccluded_in_image(&self) -> f64 {
        ratio(self.visible, self.in_image)
    }

    /// Share of the object that is unoccluded, wherever it projects.
    pub fn unoccluded_fraction(&self) -> f64 {
        ratio(self.unoccluded, self.samples)
    }

    /// A wholly visible object.
    fn whole() -> Seen {
        Seen {
            samples: 1.0,
            in_image: 1.0,
            visible: 1.0,
            unoccluded: 1.0,
        }
    }
}

fn ratio(a: f64, b: f64) -> f64 {
    if b > 0.0 {
        (a / b).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// A solid as the renderer draws it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solid {
    /// A box: centre, unit axis of the first half extent, half extents, bottom, top.
    Cuboid {
        /// Centre in the ground plane.
        c: DVec2,
        /// Unit direction of `half.x`.
        axis: DVec2,
        /// Half extents along `axis` and across it.
        half: DVec2,
        /// Bottom, metres.
        z0: f64,
        /// Top, metres.
        z1: f64,
    },
    /// A vertical cylinder.
    Cylinder {
        /// Centre in the ground plane.
        c: DVec2,
        /// Radius.
        r: f64,
        /// Bottom, metres.
        z0: f64,
        /// Top, metres.
        z1: f64,
    },
    /// A vertical panel of no thickness from `a` to `b`.
    Panel {
        /// One end of the base.
        a: DVec2,
        /// The other end.
        b: DVec2,
        /// Bottom edge, metres.
        z0: f64,
        /// Top edge, metres.
        z1: f64,
    },
    /// A sphere.
    Sphere {
        /// Centre.
        c: DVec3,
        /// Radius.
        r: f64,
    },
}

impl Solid {
    /// The solid of another robot as drawn.
    pub fn of_robot(r: &SceneRobot) -> Solid {
        let c = r.pose.position();
        match r.footprint {
            Footprint::Box { length_m, width_m } => Solid::Cuboid {
                c,
                axis: r.pose.heading(),
                half: DVec2::new(length_m / 2.0, width_m / 2.0),
                z0: 0.0,
                z1: r.height_m,
            },
            Footprint::Circle { diameter_m } => Solid::Cylinder {
                c,
                r: diameter_m / 2.0,
                z0: 0.0,
                z1: r.height_m,
            },
        }
    }

    /// The solid of a panel.
    pub fn of_panel(p: &Clutter) -> Solid {
        Solid::Panel {
            a: DVec2::from(p.from_m),
            b: DVec2::from(p.to_m),
            z0: p.bottom_m,
            z1: p.top_m,
        }
    }

    /// The ground-plane bounding circle (centre, radius).
    fn circle(&self) -> (DVec2, f64) {
        match *self {
            Solid::Cuboid { c, half, .. } => (c, half.length()),
            Solid::Cylinder { c, r, .. } => (c, r),
            Solid::Panel { a, b, .. } => ((a + b) / 2.0, (b - a).length() / 2.0),
            Solid::Sphere { c, r } => (c.truncate(), r),
        }
    }

    /// Bottom and top.
    fn z_range(&self) -> (f64, f64) {
        match *self {
            Solid::Cuboid { z0, z1, .. }
            | Solid::Cylinder { z0, z1, .. }
            | Solid::Panel { z0, z1, .. } => (z0, z1),
            Solid::Sphere { c, r } => (c.z - r, c.z + r),
        }
    }

    /// The 8 corners of a box that contains the solid (a cylinder's and sphere's square
    /// box turned towards `facing`, a panel's two ends at both heights, doubled).
    fn corners(&self, facing: DVec2) -> [DVec3; 8] {
        let (z0, z1) = self.z_range();
        let (c, ax, half) = match *self {
            Solid::Cuboid { c, axis, half, .. } => (c, axis, half),
            Solid::Cylinder { c, r, .. } => (c, facing, DVec2::splat(r)),
            Solid::Sphere { c, r } => (c.truncate(), facing, DVec2::splat(r)),
            Solid::Panel { a, b, .. } => {
                let m = (a + b) / 2.0;
                let d = (b - a) / 2.0;
                let len = d.length();
                let ax = if len > 0.0 { d / len } else { DVec2::X };
                (m, ax, DVec2::new(len, 0.0))
            }
        };
        let across = ax.perp();
        let mut out = [DVec3::ZERO; 8];
        let mut k = 0;
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                let g = c + ax * (sx * half.x) + across * (sy * half.y);
                out[k] = g.extend(z0);
                out[k + 1] = g.extend(z1);
                k += 2;
            }
        }
        out
    }

    /// Where the ray `o + t·d` (t ≥ 0) enters the solid (0 when `o` is inside), if it does.
    pub fn entry(&self, o: DVec3, d: DVec3) -> Option<f64> {
        let (lo, hi) = match *self {
            Solid::Cuboid {
                c,
                axis,
                half,
                z0,
                z1,
            } => {
                let rel = o.truncate() - c;
                let across = axis.perp();
                let (ox, oy) = (rel.dot(axis), rel.dot(across));
                let (dx, dy) = (d.truncate().dot(axis), d.truncate().dot(across));
                let (a0, a1) = slab(ox, dx, -half.x, half.x)?;
                let (b0, b1) = slab(oy, dy, -half.y, half.y)?;
                let (c0, c1) = slab(o.z, d.z, z0, z1)?;
                (a0.max(b0).max(c0), a1.min(b1).min(c1))
            }
            Solid::Cylinder { c, r, z0, z1 } => {
                let (a0, a1) = disc(o.truncate() - c, d.truncate(), r)?;
                let (c0, c1) = slab(o.z, d.z, z0, z1)?;
                (a0.max(c0), a1.min(c1))
            }
            Solid::Panel { a, b, z0, z1 } => {
                let dd = d.truncate();
                let e = b - a;
                let denom = dd.perp_dot(e);
                if denom == 0.0 {
                    return None;
                }
                let w = a - o.truncate();
                let t = w.perp_dot(e) / denom;
                let s = w.perp_dot(dd) / denom;
                let z = o.z + d.z * t;
                if !(0.0..=1.0).contains(&s) || !(z0..=z1).contains(&z) {
                    return None;
                }
                (t, t)
            }
            Solid::Sphere { c, r } => {
                let oc = o - c;
                let a = d.length_squared();
                if a <= 0.0 {
                    return None;
                }
                let b = oc.dot(d);
                let disc = b * b - a * (oc.length_squared() - r * r);
                if disc < 0.0 {
                    return None;
                }
                let sq = disc.sqrt();
                ((-b - sq) / a, (-b + sq) / a)
            }
        };
        let lo = lo.max(0.0);
        (hi >= lo).then_some(lo)
    }
}

/// The parameter interval in which `o + t·d` lies in `[lo, hi]`.
fn slab(o: f64, d: f64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    if d == 0.0 {
        return (lo..=hi)
            .contains(&o)
            .then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let (a, b) = ((lo - o) / d, (hi - o) / d);
    Some((a.min(b), a.max(b)))
}

/// The parameter interval in which the 2-D ray `o + t·d` lies in the disc of radius `r`
/// around the origin.
fn disc(o: DVec2, d: DVec2, r: f64) -> Option<(f64, f64)> {
    let a = d.length_squared();
    let cc = o.length_squared() - r * r;
    if a <= 0.0 {
        return (cc <= 0.0).then_some((f64::NEG_INFINITY, f64::INFINITY));
    }
    let b = o.dot(d);
    let disc = b * b - a * cc;
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    Some(((-b - sq) / a, (-b + sq) / a))
}

/// Group of solids that belong to one physical object (its parts never occlude each
/// other); `NONE` for solids that are objects of their own.
const NONE: u16 = u16::MAX;
/// The ball's group.
const BALL: u16 = u16::MAX - 1;

/// The visibility model with its reused buffers (module docs).
#[derive(Debug, Clone, Default)]
pub struct Visibility {
    /// The field the static solids were built for.
    field: Option<FieldMap>,
    /// Per landmark: its solids (a range of `target_solids`) and its group.
    landmarks: Vec<(std::ops::Range<usize>, u16)>,
    target_solids: Vec<Solid>,
    /// The field's solids that can occlude: goal parts and beacons, with groups.
    field_solids: Vec<(u16, Solid)>,
    /// The frame's occluders: the field's, then robots, scripted panels and the ball.
    occluders: Vec<(u16, Solid)>,
    /// Indices into `occluders` that can come between the camera and the target.
    near: Vec<usize>,
    eye: DVec3,
    /// Robot frame → field frame.
    rot: DMat3,
    camera: Option<CameraModel>,
    pose: Pose2,
    /// The image's wedge of azimuths: forward ground direction, tangent bounds.
    wedge: Option<(DVec2, f64, f64)>,
    ball: Option<Solid>,
}

impl Visibility {
    /// An empty model; [`begin`](Self::begin) sets the scene.
    pub fn new() -> Visibility {
        Visibility::default()
    }

    /// Sets the frame: the scene, and the camera on the robot at `pose` (true pose).
    /// Allocates only when the field changes (or buffers first grow).
    pub fn begin(&mut self, scene: &Scene<'_>, camera: &CameraModel, pose: &Pose2) {
        if self.field.as_ref() != Some(scene.field) {
            self.build_field(scene.field);
        }
        self.occluders.clear();
        self.occluders.extend_from_slice(&self.field_solids);
        for p in scene.clutter {
            self.occluders.push((NONE, Solid::of_panel(p)));
        }
        for r in scene.robots {
            self.occluders.push((NONE, Solid::of_robot(r)));
        }
        for p in scene.occluders {
            self.occluders.push((NONE, Solid::of_panel(p)));
        }
        self.ball = scene.ball.map(|c| Solid::Sphere {
            c,
            r: scene.field.ball_diameter_m / 2.0,
        });
        if let Some(b) = self.ball {
            self.occluders.push((BALL, b));
        }
        self.eye = camera.world_extrinsics(pose).1;
        let (sn, cs) = (libm::sin(pose.theta), libm::cos(pose.theta));
        self.rot = DMat3::from_cols(DVec3::new(cs, sn, 0.0), DVec3::new(-sn, cs, 0.0), DVec3::Z);
        self.camera = Some(*camera);
        self.pose = *pose;
        // the image's wedge of azimuths: its four corner rays bound every pixel's when all
        // point ahead of the camera's forward ground direction (no pixel looks straight
        // down or up, so azimuth is monotonic along every image line)
        let k = *camera.intrinsics();
        let fwd = (self.rot * camera.pixel_ray(DVec2::new(k.cx, k.cy))).truncate();
        self.wedge = None;
        if fwd.length() > 1e-6 {
            let f = fwd.normalize();
            let (w, h) = (f64::from(k.width), f64::from(k.height));
            let mut lo_hi = Some((f64::INFINITY, f64::NEG_INFINITY));
            for c in [
                DVec2::ZERO,
                DVec2::new(w, 0.0),
                DVec2::new(0.0, h),
                DVec2::new(w, h),
            ] {
                let d = (self.rot * camera.pixel_ray(c)).truncate();
                let along = d.dot(f);
                lo_hi = lo_hi.filter(|_| along > 1e-3).map(|(lo, hi)| {
                    let t = d.dot(f.perp()) / along;
                    (lo.min(t), hi.max(t))
                });
            }
            self.wedge = lo_hi.map(|(lo, hi)| (f, lo - WEDGE_MARGIN, hi + WEDGE_MARGIN));
        }
    }

    /// True when no part of `solids` can be in the image: their bounding circles lie
    /// outside the image's wedge of azimuths (or behind the camera).
    fn outside_wedge(&self, solids: &[Solid]) -> bool {
        let Some((f, wlo, whi)) = self.wedge else {
            return false;
        };
        let e2 = self.eye.truncate();
        solids.iter().all(|s| {
            let (c, r) = s.circle();
            let v = c - e2;
            let (along, side) = (v.dot(f), v.dot(f.perp()));
            if along + r < 0.0 {
                return true;
            }
            if along <= r {
                return false;
            }
            let (d0, d1) = (along - r, along + r);
            let lo = ((side - r) / d0).min((side - r) / d1);
            let hi = ((side + r) / d0).max((side + r) / d1);
            hi < wlo || lo > whi
        })
    }

    fn build_field(&mut self, f: &FieldMap) {
        self.landmarks.clear();
        self.target_solids.clear();
        self.field_solids.clear();
        let g = &f.goal;
        let gx = -f.own_goal_line_x();
        let d = g.post_diameter_m;
        // the goal parts as the renderer draws them, per goal (group 0 own, 1 opp)
        let goal_parts = |s: f64| -> Vec<Solid> {
            match g.kind {
                GoalKind::Box => {
                    let xm = s * (gx + g.depth_m / 2.0);
                    let xb = s * (gx + g.depth_m);
                    vec![
                        cuboid(
                            DVec2::new(xb, 0.0),
                            DVec2::new(d / 2.0, g.post_centre_y_m + d / 2.0),
                            0.0,
                            g.height_m,
                        ),
                        cuboid(
                            DVec2::new(xm, g.post_centre_y_m),
                            DVec2::new(g.depth_m / 2.0, d / 2.0),
                            0.0,
                            g.height_m,
                        ),
                        cuboid(
                            DVec2::new(xm, -g.post_centre_y_m),
                            DVec2::new(g.depth_m / 2.0, d / 2.0),
                            0.0,
                            g.height_m,
                        ),
                    ]
                }
                GoalKind::Posts => {
                    let x0 = s * gx;
                    vec![
                        Solid::Cylinder {
                            c: DVec2::new(x0, g.post_centre_y_m),
                            r: d / 2.0,
                            z0: 0.0,
                            z1: g.height_m,
                        },
                        Solid::Cylinder {
                            c: DVec2::new(x0, -g.post_centre_y_m),
                            r: d / 2.0,
                            z0: 0.0,
                            z1: g.height_m,
                        },
                        cuboid(
                            DVec2::new(x0, 0.0),
                            DVec2::new(d / 2.0, g.post_centre_y_m),
                            (g.height_m - d).max(0.0),
                            g.height_m,
                        ),
                    ]
                }
            }
        };
        let own = goal_parts(-1.0);
        let opp = goal_parts(1.0);
        for (group, parts) in [(0u16, &own), (1, &opp)] {
            for &p in parts {
                self.field_solids.push((group, p));
            }
        }
        for (i, b) in f.beacons.iter().enumerate() {
            self.field_solids.push((
                2 + i as u16,
                Solid::Cylinder {
                    c: DVec2::new(b.x_m, b.y_m),
                    r: b.diameter_m / 2.0,
                    z0: 0.0,
                    z1: b.height_m(),
                },
            ));
        }
        for l in f.landmarks() {
            let start = self.target_solids.len();
            let group = match l.kind {
                LandmarkKind::Goal { end } | LandmarkKind::Post { end, .. } => {
                    let own_end = end == field::preset::End::Own;
                    let parts = if own_end { &own } else { &opp };
                    if matches!(l.kind, LandmarkKind::Goal { .. }) {
                        self.target_solids.extend_from_slice(parts);
                    } else {
                        // the post: the front end of the side wall, or the post itself
                        self.target_solids.push(match g.kind {
                            GoalKind::Box => {
                                let s = if own_end { -1.0 } else { 1.0 };
                                cuboid(
                                    DVec2::new(s * (gx + d / 2.0), l.position.y),
                                    DVec2::splat(d / 2.0),
                                    0.0,
                                    g.height_m,
                                )
                            }
                            GoalKind::Posts => Solid::Cylinder {
                                c: l.position,
                                r: d / 2.0,
                                z0: 0.0,
                                z1: g.height_m,
                            },
                        });
                    }
                    u16::from(!own_end)
                }
                LandmarkKind::Beacon { .. } => {
                    let i = f
                        .beacons
                        .iter()
                        .position(|b| (DVec2::new(b.x_m, b.y_m) - l.position).length() < 1e-9)
                        .unwrap_or(0);
                    let b = &f.beacons[i];
                    self.target_solids.push(Solid::Cylinder {
                        c: l.position,
                        r: b.diameter_m / 2.0,
                        z0: 0.0,
                        z1: b.height_m(),
                    });
                    2 + i as u16
                }
            };
            self.landmarks
                .push((start..self.target_solids.len(), group));
        }
        self.field = Some(f.clone());
    }

    /// What the camera sees of `target` in the frame set by [`begin`](Self::begin)
    /// (module docs). Allocates nothing once the buffers have grown.
    pub fn measure(&mut self, target: Target) -> Seen {
        self.measure_in(target, true)
    }

    /// The share of `target` no other object occludes, wherever it projects (in the image
    /// or not): a grid over the tangents of azimuth and elevation around the direction to
    /// it (the oracle's occlusion test without a field of view).
    pub fn unoccluded(&mut self, target: Target) -> f64 {
        self.measure_in(target, false).unoccluded_fraction()
    }

    fn measure_in(&mut self, target: Target, image: bool) -> Seen {
        let Some(camera) = self.camera else {
            return Seen::default();
        };
        let (range, group) = match target {
            Target::Landmark(i) => match self.landmarks.get(i) {
                Some((r, g)) => (r.clone(), *g),
                None => return Seen::default(),
            },
            Target::Ball => (0..0, BALL),
        };
        let ball;
        let solids: &[Solid] = match target {
            Target::Landmark(_) => &self.target_solids[range],
            Target::Ball => match self.ball {
                Some(b) => {
                    ball = b;
                    std::slice::from_ref(&ball)
                }
                None => return Seen::default(),
            },
        };
        if image && self.outside_wedge(solids) {
            return Seen::default();
        }
        let eye = self.eye;
        let pose = self.pose;
        let e2 = eye.truncate();
        // the direction to the object, and its angular extent around it
        let (mut centre, mut weight) = (DVec2::ZERO, 0.0);
        for s in solids {
            let (c, r) = s.circle();
            centre += c * r.max(1e-3);
            weight += r.max(1e-3);
        }
        let to = centre / weight - e2;
        let facing = if to.length() > 1e-9 {
            to.normalize()
        } else {
            DVec2::X
        };
        let across = facing.perp();
        let intr = *camera.intrinsics();
        let (w, h) = (f64::from(intr.width), f64::from(intr.height));
        // the extent in tangent space: across / along (azimuth), height / ground distance
        // (elevation); a corner beside or behind the camera widens it to ±TAN_MAX
        let tan = |num: f64, den: f64| {
            if den > 1e-9 {
                (num / den).clamp(-TAN_MAX, TAN_MAX)
            } else {
                TAN_MAX.copysign(num)
            }
        };
        let mut az = (f64::INFINITY, f64::NEG_INFINITY);
        let mut el = (f64::INFINITY, f64::NEG_INFINITY);
        let mut px_box = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        let mut far = 0.0f64;
        let (mut all_front, mut all_in) = (true, true);
        let mut beyond = [true; 4];
        for s in solids {
            for p in s.corners(facing) {
                let v = p.truncate() - e2;
                let (along, side) = (v.dot(facing), v.dot(across));
                az = (az.0.min(tan(side, along)), az.1.max(tan(side, along)));
                let e = tan(p.z - eye.z, v.length());
                el = (el.0.min(e), el.1.max(e));
                far = far.max(v.length());
                match camera.project_world(&pose, p) {
                    Some(px) => {
                        all_in &= intr.contains(px);
                        beyond[0] &= px.x < 0.0;
                        beyond[1] &= px.x >= w;
                        beyond[2] &= px.y < 0.0;
                        beyond[3] &= px.y >= h;
                        px_box = (px_box.0.min(px), px_box.1.max(px));
                    }
                    None => {
                        all_front = false;
                        all_in = false;
                    }
                }
            }
        }
        // (the box of a cylinder or sphere contains it: rejecting by the box is exact)
        if image && all_front && beyond.iter().any(|&b| b) {
            return Seen::default();
        }
        // which other solids can come between (bounding circles in the ground plane,
        // their azimuth extent bounded over the circle's depth)
        self.near.clear();
        for (k, (g, o)) in self.occluders.iter().enumerate() {
            if *g == group && group != NONE {
                continue;
            }
            let (c, r) = o.circle();
            let v = c - e2;
            if v.length() - r > far {
                continue;
            }
            let (along, side) = (v.dot(facing), v.dot(across));
            if along > r {
                let (d0, d1) = (along - r, along + r);
                let lo = ((side - r) / d0).min((side - r) / d1);
                let hi = ((side + r) / d0).max((side + r) / d1);
                if hi < az.0 || lo > az.1 {
                    continue;
                }
            } else if along + r < 0.0 && az.0 > -TAN_MAX && az.1 < TAN_MAX {
                // wholly behind the camera while the object is in front
                continue;
            }
            self.near.push(k);
        }
        if self.near.is_empty() && (all_in || !image) {
            return Seen::whole();
        }
        let mut seen = Seen::default();
        let occluded = |d: DVec3, t: f64| {
            self.near.iter().any(|&k| {
                self.occluders[k]
                    .1
                    .entry(eye, d)
                    .is_some_and(|u| u < t - TIE_M)
            })
        };
        let hit = |d: DVec3| {
            solids
                .iter()
                .filter_map(|s| s.entry(eye, d))
                .min_by(f64::total_cmp)
        };
        let fine = if self.near.is_empty() {
            FINE_BORDER
        } else {
            FINE
        };
        if all_front && image {
            // in the image plane: the part of the corners' box inside the image finely
            // (a sliver at the border is seen), the parts outside coarsely (they only
            // count to the whole); every sample stands for its cell's area
            let (lo, hi) = px_box;
            let (ilo, ihi) = (lo.max(DVec2::ZERO), hi.min(DVec2::new(w, h)));
            let rot = self.rot;
            let mut sample = |u: f64, v: f64, cell: f64, inside: bool| {
                let d = rot * camera.pixel_ray(DVec2::new(u, v));
                let Some(t) = hit(d) else { return };
                let open = !occluded(d, t);
                seen.samples += cell;
                seen.unoccluded += if open { cell } else { 0.0 };
                if inside {
                    seen.in_image += cell;
                    seen.visible += if open { cell } else { 0.0 };
                }
            };
            // inside: the pixel centres in the box (as the renderer paints a pixel whose
            // centre the object covers), every one up to the grid's limits
            let first = |lo: f64| (lo - 0.5).ceil().max(0.0);
            let (kx, ky) = (first(ilo.x), first(ilo.y));
            let nx = ((ihi.x - 0.5).floor().min(w - 1.0) - kx + 1.0).max(0.0);
            let ny = ((ihi.y - 0.5).floor().min(h - 1.0) - ky + 1.0).max(0.0);
            if nx >= 1.0 && ny >= 1.0 {
                let cols = (nx / PX_PER_COL).ceil().min(fine.0 as f64);
                let rows = (ny / PX_PER_ROW).ceil().min(fine.1 as f64);
                let cell = nx * ny / (cols * rows);
                for i in 0..cols as usize {
                    let u = kx + ((i as f64 + 0.5) * nx / cols).floor() + 0.5;
                    for j in 0..rows as usize {
                        let v = ky + ((j as f64 + 0.5) * ny / rows).floor() + 0.5;
                        sample(u, v, cell, true);
                    }
                }
            }
            let mut part = |a: DVec2, b: DVec2, grid: (usize, usize)| {
                let size = b - a;
                if size.x <= 0.0 || size.y <= 0.0 {
                    return;
                }
                let cols = (size.x / PX_PER_COL).ceil().clamp(1.0, grid.0 as f64) as usize;
                let rows = (size.y / PX_PER_ROW).ceil().clamp(1.0, grid.1 as f64) as usize;
                let cell = size.x * size.y / (cols * rows) as f64;
                for i in 0..cols {
                    let u = a.x + size.x * (i as f64 + 0.5) / cols as f64;
                    for j in 0..rows {
                        let v = a.y + size.y * (j as f64 + 0.5) / rows as f64;
                        sample(u, v, cell, false);
                    }
                }
            };
            // outside: left and right strips at full height, top and bottom between
            part(lo, DVec2::new(ilo.x.min(hi.x), hi.y), COARSE);
            part(DVec2::new(ihi.x.max(lo.x), lo.y), hi, COARSE);
            part(
                DVec2::new(ilo.x, lo.y),
                DVec2::new(ihi.x, ilo.y.min(hi.y)),
                COARSE,
            );
            part(
                DVec2::new(ilo.x, ihi.y.max(lo.y)),
                DVec2::new(ihi.x, hi.y),
                COARSE,
            );
            return seen;
        }
        // reaching behind the camera: a grid over the tangents of azimuth and elevation
        let (cols, rows) = (fine.0, fine.1);
        let cell = 1.0;
        for i in 0..cols {
            let ta = az.0 + (az.1 - az.0) * (i as f64 + 0.5) / cols as f64;
            let hdir = facing + across * ta;
            let hl = hdir.length();
            for j in 0..rows {
                let te = el.0 + (el.1 - el.0) * (j as f64 + 0.5) / rows as f64;
                let d = hdir.extend(te * hl);
                let Some(t) = hit(d) else { continue };
                let open = !occluded(d, t);
                let in_image = camera
                    .project_world(&pose, eye + d * t)
                    .is_some_and(|px| intr.contains(px));
                seen.samples += cell;
                seen.unoccluded += if open { cell } else { 0.0 };
                if in_image {
                    seen.in_image += cell;
                    seen.visible += if open { cell } else { 0.0 };
                }
            }
        }
        seen
    }
}

fn cuboid(c: DVec2, half: DVec2, z0: f64, z1: f64) -> Solid {
    Solid::Cuboid {
        c,
        axis: DVec2::X,
        half,
        z0,
        z1,
    }
}
