//! The objects a GA looks for, their 3-D models, and the projection of an individual's
//! model into image rectangles whose colour-class counts come from the integral images.
//!
//! Every model is a set of vertical *panels* (a ground segment A–B extruded from `z0`
//! to `z1` above the individual's reference point): the posts (panels of the post
//! diameter facing the camera) and the crossbar of an SPL goal, the back and side walls
//! of a four-legged box goal, the two coloured bands of a beacon (panels of the beacon's
//! diameter facing the camera). A panel's four corners go through the camera model; its
//! image is cut into vertical strips whose top and bottom come from the projected top and
//! bottom edges at the strip's centre column; there are as many strips as it takes for
//! neither an edge's v nor a side's u to move more than `strip_px` within one (at most
//! `max_strips`), so slanted edges (head yaw, tilt, oblique goals) are followed to a few
//! pixels and a goal seen face-on costs a handful of rectangles. The ball (`ga-ball`) is
//! a stack of slabs facing the camera, each the sphere's chord wide. Panels of *disjoint* models (posts, crossbar; bands) are counted
//! separately; the walls of a box goal are one *connected* silhouette (per strip the
//! union of the walls' intervals, which overlap in the image).

use super::Genes;
use super::sat::Integral;
use crate::colour::{ColourClass, N_CLASSES};
use camera::CameraModel;
use field::preset::{FieldMap, GoalKind, LandmarkId, LandmarkKind};
use field::{Material, ObjectKind};
use glam::{DVec2, DVec3};

/// Geometry of an object model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// SPL goal: two cylindrical posts and a crossbar.
    Posts {
        /// Post centres at ±this from the goal's centre, metres.
        half_width_m: f64,
        /// Post diameter (and crossbar thickness), metres.
        post_m: f64,
        /// Crossbar top height, metres.
        height_m: f64,
    },
    /// Four-legged box goal: back wall and two side walls.
    Box {
        /// Side walls at ±this, metres.
        half_width_m: f64,
        /// Wall thickness, metres.
        wall_m: f64,
        /// Wall height, metres.
        height_m: f64,
        /// Depth behind the goal line, metres.
        depth_m: f64,
    },
    /// A beacon's two coloured bands (upper class, lower class from [`GaObject`]).
    Beacon {
        /// Cylinder diameter, metres.
        diameter_m: f64,
        /// Lower band's bottom, metres.
        z_lower_m: f64,
        /// Between the bands, metres.
        z_mid_m: f64,
        /// Upper band's top, metres.
        z_top_m: f64,
    },
    /// The ball: a sphere resting on its reference point, seen as a stack of
    /// [`BALL_SLABS`] horizontal slabs facing the camera, each as wide as the sphere's
    /// chord at the slab's middle height (its silhouette to within a slab).
    Ball {
        /// Diameter, metres.
        diameter_m: f64,
    },
}

/// Slabs of the ball's silhouette ([`Shape::Ball`]).
pub const BALL_SLABS: usize = 6;

/// One object the detector keeps a population for.
#[derive(Debug, Clone, PartialEq)]
pub struct GaObject {
    /// Name used in logs and tests, e.g. `goal-yellow`, `beacon-left`.
    pub name: String,
    /// Percept kind.
    pub kind: ObjectKind,
    /// Colour reported in the percept.
    pub material: Material,
    /// The landmark, when the colours tell which one (`None` for two goals of one colour).
    pub landmark: Option<LandmarkId>,
    /// The model.
    pub shape: Shape,
    /// Colour class of the object (goals) or of its upper band (beacons).
    pub class: ColourClass,
    /// Colour class of the lower band (beacons; equal to `class` for goals).
    pub lower_class: ColourClass,
    /// Coloured area seen face-on, m² (seeds d from the pixel count).
    pub area_m2: f64,
    /// Height of the coloured area's centre above the reference point, metres (seeds β
    /// from the centroid).
    pub centre_height_m: f64,
}

impl GaObject {
    /// Whether the individual has a θ gene.
    pub fn has_theta(&self) -> bool {
        matches!(self.shape, Shape::Posts { .. } | Shape::Box { .. })
    }

    /// The objects of a field: one goal per goal colour (with its landmark when the two
    /// goals differ in colour), one per beacon.
    pub fn of_field(field: &FieldMap) -> Vec<GaObject> {
        let lms = field.landmarks();
        let mut out = Vec::new();
        let g = &field.goal;
        let shape = match g.kind {
            GoalKind::Posts => Shape::Posts {
                half_width_m: g.post_centre_y_m,
                post_m: g.post_diameter_m,
                height_m: g.height_m,
            },
            GoalKind::Box => Shape::Box {
                half_width_m: g.post_centre_y_m,
                wall_m: g.post_diameter_m,
                height_m: g.height_m,
                depth_m: g.depth_m,
            },
        };
        let (area, centre) = match shape {
            Shape::Posts {
                half_width_m,
                post_m,
                height_m,
            } => {
                let posts = 2.0 * post_m * height_m;
                let bar = (2.0 * half_width_m - post_m) * post_m;
                (
                    posts + bar,
                    (posts * height_m / 2.0 + bar * (height_m - post_m / 2.0)) / (posts + bar),
                )
            }
            Shape::Box {
                half_width_m,
                wall_m,
                height_m,
                ..
            } => ((2.0 * half_width_m + wall_m) * height_m, height_m / 2.0),
            Shape::Beacon { .. } | Shape::Ball { .. } => unreachable!(),
        };
        let same = field.own_goal_material == field.opp_goal_material;
        let ends = [
            (field::End::Own, field.own_goal_material),
            (field::End::Opp, field.opp_goal_material),
        ];
        for (i, (end, m)) in ends.into_iter().enumerate() {
            if same && i == 1 {
                break;
            }
            let lm = lms
                .iter()
                .find(|l| l.kind == LandmarkKind::Goal { end })
                .map(|l| l.id);
            let class = ColourClass::of_material(m);
            out.push(GaObject {
                name: format!("goal-{}", class.name()),
                kind: ObjectKind::Goal,
                material: m,
                landmark: if same { None } else { lm },
                shape,
                class,
                lower_class: class,
                area_m2: area,
                centre_height_m: centre,
            });
        }
        for b in &field.beacons {
            let n = b.bands.len();
            if n < 2 {
                continue;
            }
            let z_lower: f64 = b.bands[..n - 2].iter().map(|x| x.1).sum();
            let z_mid = z_lower + b.bands[n - 2].1;
            let z_top = b.height_m();
            let lm = lms.iter().find(|l| {
                matches!(l.kind, LandmarkKind::Beacon { .. })
                    && (l.position - DVec2::new(b.x_m, b.y_m)).length() < 1e-9
            });
            out.push(GaObject {
                name: lm
                    .map(|l| l.name.clone())
                    .unwrap_or_else(|| "beacon".into()),
                kind: ObjectKind::Beacon,
                material: b.bands[n - 1].0,
                landmark: lm.map(|l| l.id),
                shape: Shape::Beacon {
                    diameter_m: b.diameter_m,
                    z_lower_m: z_lower,
                    z_mid_m: z_mid,
                    z_top_m: z_top,
                },
                class: ColourClass::of_material(b.bands[n - 1].0),
                lower_class: ColourClass::of_material(b.bands[n - 2].0),
                area_m2: b.diameter_m * (z_top - z_lower),
                centre_height_m: (z_lower + z_top) / 2.0,
            });
        }
        out
    }

    /// The ball of a field (`ga-ball`): orange, no landmark, no θ gene, seen face-on as a
    /// disc of the ball's diameter whose centre is a radius above the reference point.
    pub fn ball(field: &FieldMap) -> GaObject {
        let d = field.ball_diameter_m;
        GaObject {
            name: "ball".into(),
            kind: ObjectKind::Ball,
            material: Material::Orange,
            landmark: None,
            shape: Shape::Ball { diameter_m: d },
            class: ColourClass::Orange,
            lower_class: ColourClass::Orange,
            area_m2: std::f64::consts::PI * d * d / 4.0,
            centre_height_m: d / 2.0,
        }
    }

    /// The distinct colour classes of the object (F is the union of their pixels).
    pub fn classes(&self) -> ([ColourClass; 2], usize) {
        if self.class == self.lower_class {
            ([self.class, self.class], 1)
        } else {
            ([self.class, self.lower_class], 2)
        }
    }
}

/// A projected vertical panel: top and bottom edges in the image.
#[derive(Debug, Clone, Copy)]
struct Panel {
    /// Top edge ends (u, v).
    ta: DVec2,
    tb: DVec2,
    /// Bottom edge ends.
    ba: DVec2,
    bb: DVec2,
    /// The top and bottom edges as lines in u.
    top: Edge,
    bottom: Edge,
    umin: f64,
    umax: f64,
    class: u8,
}

/// A projected edge A–B as v of u: the differences taken once per panel rather than
/// once per strip (the same operations on the same values, so the same v bit for bit).
#[derive(Debug, Clone, Copy)]
struct Edge {
    ax: f64,
    ay: f64,
    /// `b.x − a.x`, `b.y − a.y`.
    du: f64,
    dv: f64,
    /// An edge seen end-on (|du| < 1e-9) has the v of its upper end (a top edge) or of
    /// its lower end (a bottom edge) everywhere.
    vertical: Option<f64>,
}

impl Edge {
    #[inline]
    fn new(a: DVec2, b: DVec2, top: bool) -> Edge {
        let du = b.x - a.x;
        Edge {
            ax: a.x,
            ay: a.y,
            du,
            dv: b.y - a.y,
            vertical: (du.abs() < 1e-9).then(|| if top { a.y.min(b.y) } else { a.y.max(b.y) }),
        }
    }

    /// v at column `u` (the end's v beyond either end).
    #[inline]
    fn v(&self, u: f64) -> f64 {
        if let Some(v) = self.vertical {
            return v;
        }
        let t = ((u - self.ax) / self.du).clamp(0.0, 1.0);
        self.ay + t * self.dv
    }
}

impl Panel {
    /// Strips for this panel: enough that neither the slope of the top and bottom edges
    /// nor the slant of the sides moves more than `strip_px` within one strip.
    #[inline]
    fn strips(&self, raster: &Raster) -> usize {
        let dv = (self.tb.y - self.ta.y)
            .abs()
            .max((self.bb.y - self.ba.y).abs());
        let du = (self.ta.x - self.ba.x)
            .abs()
            .max((self.tb.x - self.bb.x).abs());
        ((dv.max(du) / raster.strip_px).ceil() as usize).clamp(1, raster.max_strips.max(1))
    }

    #[inline]
    fn top(&self, u: f64) -> f64 {
        self.top.v(u)
    }
    #[inline]
    fn bottom(&self, u: f64) -> f64 {
        self.bottom.v(u)
    }
}

/// Where an individual's model lies: reference ground point (robot frame, with its
/// height), the direction from it towards the camera, and the camera's image size.
#[derive(Debug, Clone, Copy)]
pub struct Placement {
    /// Reference point (robot frame).
    pub reference: DVec3,
    /// Goal's outward normal (towards the field), horizontal unit vector.
    pub normal: DVec2,
}

impl Placement {
    /// The placement of `genes` seen by `camera` (β as in the genes).
    pub fn of(genes: &Genes, camera: &CameraModel) -> Placement {
        Self::from_view(genes, &View::of(camera))
    }

    /// The placement of `genes` from a precomputed [`View`].
    #[inline]
    pub fn from_view(genes: &Genes, view: &View) -> Placement {
        // `sincos` is `sin` and `cos` bit for bit (one argument reduction, the same
        // kernels; `sincos_is_sin_and_cos` below checks it)
        let (sa, ca) = libm::sincos(view.psi + genes.alpha_rad);
        let dir = DVec2::new(ca, sa);
        let xy = view.cam.truncate() + dir * genes.d_m;
        let z = view.cam.z - genes.d_m * libm::tan(view.gamma + genes.beta_rad);
        let to_cam = -dir;
        let (s, co) = libm::sincos(genes.theta_rad);
        let normal = DVec2::new(co * to_cam.x - s * to_cam.y, s * to_cam.x + co * to_cam.y);
        Placement {
            reference: xy.extend(z),
            normal,
        }
    }
}

/// What the genes are relative to: the camera's position, heading ψ and tilt γ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Camera centre, robot frame.
    pub cam: DVec3,
    /// Heading of the optical axis, robot frame, radians.
    pub psi: f64,
    /// Tilt below the horizontal, radians.
    pub gamma: f64,
}

impl View {
    /// The view of a camera.
    pub fn of(camera: &CameraModel) -> View {
        let fwd = camera.rotation_in_robot().x_axis;
        View {
            cam: camera.position_in_robot(),
            psi: libm::atan2(fwd.y, fwd.x),
            gamma: camera.tilt_rad(),
        }
    }
}

/// [`CameraModel::project_robot`] with the rotation transposed once per evaluation
/// instead of once per point (the same operations, so the same pixels bit for bit).
struct Fast {
    rt: glam::DMat3,
    pos: DVec3,
    fx: f64,
    fy: f64,
    cx: f64,
    cy: f64,
}

impl Fast {
    fn of(camera: &CameraModel) -> Fast {
        let k = camera.intrinsics();
        Fast {
            rt: camera.rotation_in_robot().transpose(),
            pos: camera.position_in_robot(),
            fx: k.fx,
            fy: k.fy,
            cx: k.cx,
            cy: k.cy,
        }
    }

    #[inline]
    fn project(&self, p: DVec3) -> Option<DVec2> {
        let d = self.rt * (p - self.pos);
        let c = DVec3::new(-d.y, -d.z, d.x);
        if c.z < camera::model::NEAR_PLANE_M {
            return None;
        }
        Some(DVec2::new(
            self.cx + self.fx * c.x / c.z,
            self.cy + self.fy * c.y / c.z,
        ))
    }
}

/// Pixel counts of one evaluation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Counts {
    /// |P|: projected pixels inside the image.
    pub projected: u64,
    /// |P ∩ F|.
    pub hits: u64,
    /// |F|: pixels of the object's classes in the image.
    pub filtered: u64,
    /// Bounding box `[x0, y0, x1, y1)` of the projection inside the image (empty when
    /// `x1 <= x0`).
    pub bbox: [i32; 4],
}

impl Counts {
    /// min(|P∩F| / |P|, |P∩F| / |F|), 0 when either is empty.
    pub fn fitness(&self) -> f64 {
        if self.projected == 0 || self.filtered == 0 {
            return 0.0;
        }
        let h = self.hits as f64;
        (h / self.projected as f64)
            .min(h / self.filtered as f64)
            .clamp(0.0, 1.0)
    }
}

/// Projection settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Raster {
    /// Largest change of an edge's v (or a side's u) within one strip, pixels.
    pub strip_px: f64,
    /// Most strips per panel (and per connected silhouette: twice this).
    pub max_strips: usize,
}

/// Reusable projection buffer.
#[derive(Debug, Clone, Default)]
pub struct Projector {
    panels: Vec<Panel>,
}

impl Projector {
    /// Counts for an individual's placement of `obj` against the integral images.
    pub fn count(
        &mut self,
        obj: &GaObject,
        place: &Placement,
        camera: &CameraModel,
        sats: &[Integral; N_CLASSES],
        raster: &Raster,
    ) -> Counts {
        let (cls, n) = obj.classes();
        let filtered: u64 = cls[..n]
            .iter()
            .map(|c| sats[*c as usize].total() as u64)
            .sum();
        let mut out = Counts {
            filtered,
            ..Counts::default()
        };
        if filtered == 0 {
            return out;
        }
        self.panels.clear();
        let cam_xy = camera.position_in_robot().truncate();
        let camera = &Fast::of(camera);
        let r = place.reference;
        let z0 = r.z;
        // a panel of width `w` centred on `c` facing the camera
        let facing = |c: DVec2, w: f64| {
            let v = (c - cam_xy).normalize_or_zero();
            let p = DVec2::new(-v.y, v.x) * (w / 2.0);
            (c - p, c + p)
        };
        match obj.shape {
            Shape::Posts {
                half_width_m,
                post_m,
                height_m,
            } => {
                let l = DVec2::new(-place.normal.y, place.normal.x);
                let c = r.truncate();
                let id = obj.class as u8;
                for s in [-1.0, 1.0] {
                    let (a, b) = facing(c + l * (s * half_width_m), post_m);
                    self.push(camera, a, b, z0, z0 + height_m, id);
                }
                let inner = (half_width_m - post_m / 2.0).max(0.0);
                self.push(
                    camera,
                    c - l * inner,
                    c + l * inner,
                    z0 + height_m - post_m,
                    z0 + height_m,
                    id,
                );
                self.count_disjoint(sats, raster, &mut out);
            }
            Shape::Box {
                half_width_m,
                wall_m,
                height_m,
                depth_m,
            } => {
                let l = DVec2::new(-place.normal.y, place.normal.x);
                let c = r.truncate();
                let back = c - place.normal * depth_m;
                let id = obj.class as u8;
                let hw = half_width_m + wall_m / 2.0;
                self.push(camera, back - l * hw, back + l * hw, z0, z0 + height_m, id);
                for s in [-1.0, 1.0] {
                    let side = l * (s * half_width_m);
                    self.push(camera, c + side, back + side, z0, z0 + height_m, id);
                }
                self.count_connected(sats, raster, &mut out);
            }
            Shape::Beacon {
                diameter_m,
                z_lower_m,
                z_mid_m,
                z_top_m,
            } => {
                let (a, b) = facing(r.truncate(), diameter_m);
                // the bands share the corners between them: projected once
                let p = |g: DVec2, z: f64| camera.project(g.extend(z));
                let (za, zm, zt) = (z0 + z_lower_m, z0 + z_mid_m, z0 + z_top_m);
                let (ma, mb) = (p(a, zm), p(b, zm));
                self.push_corners([ma, mb, p(a, za), p(b, za)], obj.lower_class as u8);
                self.push_corners([p(a, zt), p(b, zt), ma, mb], obj.class as u8);
                self.count_disjoint(sats, raster, &mut out);
            }
            Shape::Ball { diameter_m } => {
                let rad = diameter_m / 2.0;
                let h = diameter_m / BALL_SLABS as f64;
                for k in 0..BALL_SLABS {
                    let mid = (k as f64 + 0.5) * h - rad;
                    let w = 2.0 * (rad * rad - mid * mid).max(0.0).sqrt();
                    let (a, b) = facing(r.truncate(), w);
                    let z = z0 + k as f64 * h;
                    self.push(camera, a, b, z, z + h, obj.class as u8);
                }
                self.count_connected(sats, raster, &mut out);
            }
        }
        out
    }

    /// Projects a panel; skipped when a corner is behind the near plane.
    fn push(&mut self, camera: &Fast, a: DVec2, b: DVec2, z0: f64, z1: f64, class: u8) {
        let p = |g: DVec2, z: f64| camera.project(g.extend(z));
        self.push_corners([p(a, z1), p(b, z1), p(a, z0), p(b, z0)], class);
    }

    /// A panel of projected corners (top A, top B, bottom A, bottom B); skipped when one
    /// is behind the near plane.
    fn push_corners(&mut self, corners: [Option<DVec2>; 4], class: u8) {
        let [Some(ta), Some(tb), Some(ba), Some(bb)] = corners else {
            return;
        };
        let umin = ta.x.min(tb.x).min(ba.x).min(bb.x);
        let umax = ta.x.max(tb.x).max(ba.x).max(bb.x);
        self.panels.push(Panel {
            ta,
            tb,
            ba,
            bb,
            top: Edge::new(ta, tb, true),
            bottom: Edge::new(ba, bb, false),
            umin,
            umax,
            class,
        });
    }

    fn count_disjoint(&self, sats: &[Integral; N_CLASSES], raster: &Raster, out: &mut Counts) {
        let Some(first) = self.panels.first() else {
            return;
        };
        let sat0 = &sats[first.class as usize];
        let (w, h) = (sat0.width() as f64, sat0.height() as f64);
        for p in &self.panels {
            let (lo, hi) = (p.umin.max(0.0), p.umax.min(w));
            if hi <= lo || p.umax - p.umin <= 0.0 {
                continue;
            }
            let n = p.strips(raster);
            let du = (p.umax - p.umin) / n as f64;
            let sat = &sats[p.class as usize];
            for k in 0..n {
                let u0 = p.umin + du * k as f64;
                let u1 = u0 + du;
                if u1 <= 0.0 || u0 >= w {
                    continue;
                }
                let uc = (u0 + u1) / 2.0;
                let (vt, vb) = (p.top(uc), p.bottom(uc));
                rect(sat, u0, vt, u1, vb, w, h, out);
            }
        }
    }

    fn count_connected(&self, sats: &[Integral; N_CLASSES], raster: &Raster, out: &mut Counts) {
        let Some(first) = self.panels.first() else {
            return;
        };
        let sat = &sats[first.class as usize];
        let (w, h) = (sat.width() as f64, sat.height() as f64);
        let umin = self
            .panels
            .iter()
            .map(|p| p.umin)
            .fold(f64::INFINITY, f64::min);
        let umax = self
            .panels
            .iter()
            .map(|p| p.umax)
            .fold(f64::NEG_INFINITY, f64::max);
        if umax <= umin || umax <= 0.0 || umin >= w {
            return;
        }
        let n = self
            .panels
            .iter()
            .map(|p| p.strips(raster))
            .sum::<usize>()
            .clamp(1, 2 * raster.max_strips.max(1));
        let du = (umax - umin) / n as f64;
        for k in 0..n {
            let u0 = umin + du * k as f64;
            let u1 = u0 + du;
            if u1 <= 0.0 || u0 >= w {
                continue;
            }
            let uc = (u0 + u1) / 2.0;
            let (mut vt, mut vb) = (f64::INFINITY, f64::NEG_INFINITY);
            for p in &self.panels {
                if uc >= p.umin && uc <= p.umax {
                    vt = vt.min(p.top(uc));
                    vb = vb.max(p.bottom(uc));
                }
            }
            if vb > vt {
                rect(sat, u0, vt, u1, vb, w, h, out);
            }
        }
    }
}

/// Adds one image rectangle (rounded to pixel edges, clipped to the image).
#[allow(clippy::too_many_arguments)]
#[inline]
fn rect(sat: &Integral, u0: f64, v0: f64, u1: f64, v1: f64, w: f64, h: f64, out: &mut Counts) {
    // round half up of non-negative values
    let x0 = pixel_edge(u0, w);
    let x1 = pixel_edge(u1, w);
    let y0 = pixel_edge(v0, h);
    let y1 = pixel_edge(v1, h);
    if x1 <= x0 || y1 <= y0 {
        return;
    }
    out.projected += ((x1 - x0) * (y1 - y0)) as u64;
    let b = &mut out.bbox;
    if b[2] <= b[0] {
        *b = [x0, y0, x1, y1];
    } else {
        *b = [b[0].min(x0), b[1].min(y0), b[2].max(x1), b[3].max(y1)];
    }
    out.hits += sat.rect(x0, y0, x1, y1) as u64;
}

/// `(v.clamp(0.0, hi) + 0.5) as i32` (`hi` ≥ 0) without `clamp`'s check of its bounds:
/// NaN and −0 go to 0 as there.
#[inline]
fn pixel_edge(v: f64, hi: f64) -> i32 {
    let c = if v > 0.0 {
        if v < hi { v } else { hi }
    } else {
        0.0
    };
    (c + 0.5) as i32
}

#[cfg(test)]
mod tests {
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn pixel_edges_are_those_of_clamp_and_rounding() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let specials = [
            0.0,
            -0.0,
            0.5,
            -0.5,
            0.49999999999999994,
            207.5,
            208.0,
            208.49999999999997,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e300,
            -1e300,
            f64::MIN_POSITIVE,
        ];
        for hi in [0.0, 1.0, 160.0, 208.0, 240.0, 320.0] {
            let want = |v: f64| (v.clamp(0.0, hi) + 0.5) as i32;
            for v in specials {
                assert_eq!(super::pixel_edge(v, hi), want(v), "{v} in [0, {hi}]");
            }
            for _ in 0..100_000 {
                let v = rng.random_range(-50.0..400.0);
                assert_eq!(super::pixel_edge(v, hi), want(v), "{v} in [0, {hi}]");
            }
        }
    }

    #[test]
    fn sincos_is_sin_and_cos() {
        let same = |x: f64| {
            let (s, c) = libm::sincos(x);
            assert_eq!(s.to_bits(), libm::sin(x).to_bits(), "sin {x:e}");
            assert_eq!(c.to_bits(), libm::cos(x).to_bits(), "cos {x:e}");
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        // the genes' angles (a few turns), every binade down to the small-angle branches
        for _ in 0..200_000 {
            same(rng.random_range(-20.0..20.0));
        }
        for e in -1074..=1023 {
            for _ in 0..16 {
                let bits = (((e + 1075).clamp(0, 2046) as u64) << 52)
                    | (rng.random::<u64>() & ((1 << 52) - 1));
                same(f64::from_bits(bits));
                same(-f64::from_bits(bits));
            }
        }
        // around the branch points: 2^-27·√2 (sincos's small-angle branch), 2^-26 (sin's),
        // π/4 and the multiples of π/2
        for centre in [
            2f64.powf(-27.0) * std::f64::consts::SQRT_2,
            2f64.powi(-26),
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            3.0 * std::f64::consts::FRAC_PI_2,
        ] {
            let b = centre.to_bits();
            for d in 0..2000u64 {
                same(f64::from_bits(b + d));
                same(f64::from_bits(b - d));
                same(-f64::from_bits(b + d));
            }
        }
        for x in [0.0, -0.0, f64::INFINITY, f64::NEG_INFINITY] {
            same(x);
        }
        let (s, c) = libm::sincos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }
}
