//! Scene geometry for the renderer: world-space polygons grouped into objects, and the
//! clip → project → clip pipeline that turns them into image-space paths.
//!
//! Every polygon is transformed into the camera's optical frame with
//! [`CameraModel::robot_to_optical`], clipped against `z >= NEAR_PLANE_M`
//! (Sutherland–Hodgman) *before* projection with [`CameraModel::project_optical`], then
//! clipped in the image against a rectangle slightly larger than the frame so that the
//! rasteriser never sees huge or non-finite coordinates.
//!
//! Before any of that, a polygon (and an object, the union of its polygons) whose bounding
//! sphere lies wholly behind the near plane or wholly beyond one side of the clip
//! rectangle's viewing frustum is skipped ([`Projector::out`]): the clips would leave
//! nothing of it. The test takes a margin far above the rounding of the transforms, so it
//! skips only polygons whose every point the clips would drop; the frames are the same bit
//! for bit, and the transforms of objects out of view are saved.

use camera::CameraModel;
use camera::model::NEAR_PLANE_M;
use field::Pose2;
use glam::{DVec2, DVec3};

/// Margin of the image-space clip rectangle around the frame, pixels.
const GUARD_PX: f64 = 2.0;

/// One object: polygons painted with one surface, ordered by `key` (far first).
#[derive(Debug, Clone, Copy)]
pub(super) struct Obj {
    /// Surface index (the id painted into the pixmap).
    pub surface: u16,
    /// First polygon in [`Geometry::polys`].
    pub first: u32,
    /// One past the last polygon.
    pub end: u32,
    /// Squared distance from the camera centre to the object's reference point.
    pub key: f64,
    /// The shapes of its polygons ([`Geometry::shapes`]): first, one past the last.
    pub shapes: (u32, u32),
}

/// A sphere holding the points of a shape in the field frame (NaN where they are not
/// finite).
#[derive(Debug, Clone, Copy)]
pub(super) struct Bound {
    /// Centre.
    pub c: DVec3,
    /// Radius (grown a little over the farthest point's distance, for its rounding).
    pub r: f64,
}

impl Bound {
    /// A sphere around `c` of radius `r` (exact), grown for the rounding of the points a
    /// shape computes on it or inside it.
    fn new(c: DVec3, r: f64) -> Bound {
        Bound {
            c,
            r: r.abs() * (1.0 + 1e-9) + 1e-9,
        }
    }

    /// The sphere around the box of ground points `pts` (none empty).
    fn of_ground(pts: &[DVec2]) -> Bound {
        let (mut lo, mut hi) = (pts[0], pts[0]);
        for &p in &pts[1..] {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        Bound::new(((lo + hi) * 0.5).extend(0.0), (hi - lo).length() * 0.5)
    }
}

/// World-space polygons of one frame, in reusable buffers.
#[derive(Default)]
pub(super) struct Geometry {
    verts: Vec<DVec3>,
    /// `(first vertex, one past the last vertex, shape)`.
    polys: Vec<(u32, u32, u32)>,
    /// Per shape (a strip, panel, box, cylinder, sphere, ground polygon…: each call that
    /// adds polygons), a sphere holding its vertices.
    shapes: Vec<Bound>,
    /// Objects; the first `n_fixed` keep their insertion order, the rest get sorted.
    pub objs: Vec<Obj>,
    /// Number of leading objects drawn in insertion order (background, floor, carpet, lines).
    pub n_fixed: usize,
    /// The vertices, polygons and shapes of the first `n_fixed` objects.
    fixed: (usize, usize, usize),
    /// Camera centre in the field frame.
    pub eye: DVec3,
    open: Option<(u16, DVec3)>,
    open_first: u32,
    open_shape: u32,
    /// The rings' cosines and sines.
    trig: Trig,
}

/// Corners of a cylinder's cap.
const CAP_N: usize = 12;
/// Corners of a sphere's silhouette.
const SPHERE_N: usize = 20;

/// `(cos a, sin a)` at `a = i · 2π / n` for the cap and silhouette rings, made once (the
/// same libm calls every frame made before).
struct Trig {
    cap: [(f64, f64); CAP_N],
    sphere: [(f64, f64); SPHERE_N],
}

impl Default for Trig {
    fn default() -> Trig {
        fn ring<const N: usize>() -> [(f64, f64); N] {
            std::array::from_fn(|i| {
                let a = i as f64 * std::f64::consts::TAU / N as f64;
                (libm::cos(a), libm::sin(a))
            })
        }
        Trig {
            cap: ring(),
            sphere: ring(),
        }
    }
}

impl Geometry {
    /// Empties the buffers (keeping their capacity).
    pub fn clear(&mut self, eye: DVec3) {
        self.verts.clear();
        self.polys.clear();
        self.shapes.clear();
        self.objs.clear();
        self.n_fixed = 0;
        self.fixed = (0, 0, 0);
        self.eye = eye;
        self.open = None;
    }

    /// Empties the buffers but for the objects drawn in insertion order
    /// ([`fix_order`](Self::fix_order)), for a frame from `eye` (their sort keys are
    /// stale: they are never sorted).
    pub fn keep_fixed(&mut self, eye: DVec3) {
        let (verts, polys, shapes) = self.fixed;
        self.verts.truncate(verts);
        self.polys.truncate(polys);
        self.shapes.truncate(shapes);
        self.objs.truncate(self.n_fixed);
        self.eye = eye;
        self.open = None;
    }

    /// Starts an object painted with `surface`, sorted by distance to `reference`.
    pub fn begin(&mut self, surface: u16, reference: DVec3) {
        debug_assert!(self.open.is_none());
        self.open = Some((surface, reference));
        self.open_first = self.polys.len() as u32;
        self.open_shape = self.shapes.len() as u32;
    }

    /// Ends the current object.
    pub fn end(&mut self) {
        if let Some((surface, r)) = self.open.take() {
            let end = self.polys.len() as u32;
            if end > self.open_first {
                self.objs.push(Obj {
                    surface,
                    first: self.open_first,
                    end,
                    key: (r - self.eye).length_squared(),
                    shapes: (self.open_shape, self.shapes.len() as u32),
                });
            }
        }
    }

    /// Marks every object so far as drawn in insertion order, before the sorted ones.
    pub fn fix_order(&mut self) {
        self.n_fixed = self.objs.len();
        self.fixed = (self.verts.len(), self.polys.len(), self.shapes.len());
    }

    /// Starts a shape of the current object: the polygons added until the next holds
    /// their every vertex in the sphere `b`.
    fn shape(&mut self, b: Bound) {
        self.shapes.push(b);
    }

    /// Adds a polygon (any orientation, at least three vertices) of the current shape.
    fn poly(&mut self, pts: &[DVec3]) {
        if pts.len() < 3 {
            return;
        }
        let first = self.verts.len() as u32;
        self.verts.extend_from_slice(pts);
        self.push_poly(first);
    }

    /// Closes the polygon of the vertices from `first` on, of the current shape.
    fn push_poly(&mut self, first: u32) {
        let shape = self.shapes.len() as u32 - 1;
        self.polys.push((first, self.verts.len() as u32, shape));
    }

    /// A ground polygon (z = 0), a shape of its own.
    pub fn ground(&mut self, pts: &[DVec2]) {
        if pts.len() < 3 {
            return;
        }
        self.shape(Bound::of_ground(pts));
        self.ground_poly(pts);
    }

    /// A ground polygon of the current shape.
    fn ground_poly(&mut self, pts: &[DVec2]) {
        let first = self.verts.len() as u32;
        self.verts.extend(pts.iter().map(|p| p.extend(0.0)));
        self.push_poly(first);
    }

    /// A ground rectangle of width `w` around the segment `a`–`b`, extended by `w/2` at
    /// both ends (so that line corners join).
    pub fn ground_strip(&mut self, a: DVec2, b: DVec2, w: f64) {
        let d = b - a;
        let len = d.length();
        if len.is_nan() || len <= 1e-12 {
            return;
        }
        let t = d / len * (w / 2.0);
        let n = DVec2::new(-t.y, t.x);
        // the corners lie (len/2 + w/2, ±w/2) from the middle, along and across
        let (along, across) = (len / 2.0 + w.abs() / 2.0, w / 2.0);
        let r = (along * along + across * across).sqrt();
        self.shape(Bound::new(((a + b) * 0.5).extend(0.0), r));
        self.ground_poly(&[a - t - n, b + t - n, b + t + n, a - t + n]);
    }

    /// A vertical panel from the ground segment `a`–`b`, between heights `z0` and `z1`.
    pub fn panel(&mut self, a: DVec2, b: DVec2, z0: f64, z1: f64) {
        let (half, dz) = ((b - a).length() / 2.0, (z1 - z0) / 2.0);
        let c = ((a + b) * 0.5).extend((z0 + z1) / 2.0);
        self.shape(Bound::new(c, (half * half + dz * dz).sqrt()));
        self.panel_poly(a, b, z0, z1);
    }

    /// A panel's polygon, of the current shape.
    fn panel_poly(&mut self, a: DVec2, b: DVec2, z0: f64, z1: f64) {
        self.poly(&[a.extend(z0), b.extend(z0), b.extend(z1), a.extend(z1)]);
    }

    /// A box: an oriented rectangle footprint (centre, unit x axis, half extents) between
    /// heights. All faces but the bottom; the painted union is the silhouette.
    pub fn cuboid(&mut self, c: DVec2, ax: DVec2, half: DVec2, z0: f64, z1: f64) {
        // the corners lie (±half.x, ±half.y) from the centre along the unit axes
        let dz = (z1 - z0) / 2.0;
        let r = (half.length_squared() + dz * dz).sqrt() * ax.length().max(1.0);
        self.shape(Bound::new(c.extend((z0 + z1) / 2.0), r));
        let ay = DVec2::new(-ax.y, ax.x);
        let k = [
            c + ax * half.x + ay * half.y,
            c - ax * half.x + ay * half.y,
            c - ax * half.x - ay * half.y,
            c + ax * half.x - ay * half.y,
        ];
        for i in 0..4 {
            self.panel_poly(k[i], k[(i + 1) % 4], z0, z1);
        }
        self.poly(&[
            k[0].extend(z1),
            k[1].extend(z1),
            k[2].extend(z1),
            k[3].extend(z1),
        ]);
    }

    /// A vertical cylinder: a camera-facing quad of its diameter plus, if `caps`, its top
    /// and bottom discs (12-gons). The painted union approximates the silhouette.
    pub fn cylinder(&mut self, c: DVec2, r: f64, z0: f64, z1: f64, caps: bool) {
        // the quad's corners and the caps' lie r from the axis
        let dz = (z1 - z0) / 2.0;
        self.shape(Bound::new(
            c.extend((z0 + z1) / 2.0),
            (r * r + dz * dz).sqrt(),
        ));
        let v = c - self.eye.truncate();
        let l = v.length();
        let side = if l > 1e-9 {
            DVec2::new(-v.y, v.x) / l * r
        } else {
            DVec2::new(0.0, r)
        };
        self.panel_poly(c - side, c + side, z0, z1);
        if caps {
            let mut ring = [DVec3::ZERO; CAP_N];
            for z in [z0, z1] {
                for (p, &(cos, sin)) in ring.iter_mut().zip(&self.trig.cap) {
                    *p = DVec3::new(c.x + r * cos, c.y + r * sin, z);
                }
                self.poly(&ring);
            }
        }
    }

    /// A sphere: its exact silhouette circle (where the tangent cone from the eye touches
    /// it), as a 20-gon in 3-D. Nothing when the eye is inside the sphere.
    pub fn sphere(&mut self, c: DVec3, r: f64) {
        let v = c - self.eye;
        let d2 = v.length_squared();
        if d2.is_nan() || d2 <= r * r * 1.0001 {
            return;
        }
        let q = self.eye + v * (1.0 - r * r / d2);
        let rho = r * (d2 - r * r).sqrt() / d2.sqrt();
        let n = v / d2.sqrt();
        let helper = if n.z.abs() < 0.9 { DVec3::Z } else { DVec3::X };
        let e1 = n.cross(helper).normalize();
        let e2 = n.cross(e1);
        // the silhouette circle lies on the sphere
        self.shape(Bound::new(c, r));
        let mut ring = [DVec3::ZERO; SPHERE_N];
        for (p, &(cos, sin)) in ring.iter_mut().zip(&self.trig.sphere) {
            *p = q + (e1 * cos + e2 * sin) * rho;
        }
        self.poly(&ring);
    }

    /// The patches of a patched ball (centre `c`, radius `r`; `patches` the unit
    /// directions of each patch's outline from the centre, see [`ball_patches`]): each
    /// patch's outline on the sphere, cut where it passes the silhouette (the plane of the
    /// circle [`sphere`](Self::sphere) draws, so that only the half facing the eye is
    /// drawn). Nothing when the eye is inside the sphere.
    pub fn sphere_patches(&mut self, c: DVec3, r: f64, patches: &[[DVec3; PATCH_VERTS]]) {
        let v = self.eye - c;
        let d2 = v.length_squared();
        if d2.is_nan() || d2 <= r * r * 1.0001 {
            return;
        }
        let d = d2.sqrt();
        let u = v / d;
        // a point of the sphere is in view when (p - c)·u > r² / d
        let cut = r * r / d;
        // the outlines lie on the sphere, their cuts on chords of it
        self.shape(Bound::new(c, r));
        for patch in patches {
            let first = self.verts.len();
            for i in 0..PATCH_VERTS {
                let (a, b) = (c + patch[i] * r, c + patch[(i + 1) % PATCH_VERTS] * r);
                let (sa, sb) = ((a - c).dot(u) - cut, (b - c).dot(u) - cut);
                if sa >= 0.0 {
                    self.verts.push(a);
                }
                if (sa >= 0.0) != (sb >= 0.0) {
                    self.verts.push(a + (b - a) * (sa / (sa - sb)));
                }
            }
            if self.verts.len() - first >= 3 {
                self.push_poly(first as u32);
            } else {
                self.verts.truncate(first);
            }
        }
    }

    /// Sorts the non-fixed objects far to near (ties: insertion order).
    pub fn sort(&mut self) {
        let tail = &mut self.objs[self.n_fixed..];
        // stable sort: equal keys keep their (deterministic) insertion order
        tail.sort_by(|a, b| b.key.total_cmp(&a.key));
    }

    /// Appends the image-space outline of object `o`'s polygons to `raster`'s path, each a
    /// closed contour, all in the same (positive-area) orientation so that a winding fill
    /// paints their union. Returns whether anything was added.
    #[inline(always)]
    pub fn outline(
        &self,
        o: &Obj,
        proj: &Projector<'_>,
        s: &mut ClipScratch,
        raster: &mut crate::raster::Raster,
    ) -> bool {
        self.image_polys(o, proj, s, raster)
    }

    /// Hands `sink` each of object `o`'s polygons in the image (clipped at the near
    /// plane, projected, clipped to the frame and its guard band; at least three points
    /// and a non-zero area) and twice its signed area. Returns whether there was any.
    #[inline(always)]
    pub fn image_polys(
        &self,
        o: &Obj,
        proj: &Projector<'_>,
        s: &mut ClipScratch,
        sink: &mut impl PolySink,
    ) -> bool {
        // one shape: its sphere decides for the object; several (the lines): for each
        let (s0, s1) = o.shapes;
        if s1 == s0 + 1 && proj.out(self.shapes[s0 as usize]) {
            return false;
        }
        let each = s1 > s0 + 1;
        let mut shape = (u32::MAX, false);
        let mut any = false;
        for &(a, b, sh) in &self.polys[o.first as usize..o.end as usize] {
            if each {
                if sh != shape.0 {
                    shape = (sh, proj.out(self.shapes[sh as usize]));
                }
                if shape.1 {
                    continue;
                }
            }
            let pts = &self.verts[a as usize..b as usize];
            s.opt.clear();
            s.opt.extend(pts.iter().map(|&p| proj.to_optical(p)));
            clip_near(&s.opt, &mut s.opt2);
            if s.opt2.len() < 3 {
                continue;
            }
            s.img.clear();
            s.img.extend(
                s.opt2
                    .iter()
                    .filter_map(|&p| proj.camera.project_optical(p)),
            );
            clip_rect(&mut s.img, &mut s.img2, proj.w, proj.h);
            let poly = &s.img;
            if poly.len() < 3 {
                continue;
            }
            let mut area2 = 0.0;
            for i in 0..poly.len() {
                let (p, q) = (poly[i], poly[(i + 1) % poly.len()]);
                area2 += p.x * q.y - q.x * p.y;
            }
            if area2.is_nan() || area2.abs() <= 1e-9 {
                continue;
            }
            sink.poly(poly, area2);
            any = true;
        }
        any
    }
}

/// What takes an object's polygons in the image ([`Geometry::image_polys`]): a trait
/// rather than a closure so that its call is inlined (with the vector unit's features
/// where the caller has them).
pub(super) trait PolySink {
    /// One polygon (image coordinates) and twice its signed area (non-zero).
    fn poly(&mut self, pts: &[DVec2], area2: f64);
}

/// The id rasteriser's path takes each polygon as a closed contour, all in the same
/// (positive-area) orientation so that a winding fill paints their union.
impl PolySink for crate::raster::Raster {
    #[inline(always)]
    fn poly(&mut self, pts: &[DVec2], area2: f64) {
        let pt = |p: &DVec2| [p.x as f32, p.y as f32];
        if area2 > 0.0 {
            self.contour(pts.iter().map(pt));
        } else {
            self.contour(pts.iter().rev().map(pt));
        }
    }
}

/// Outline points of one ball patch: its five edges, each in [`PATCH_EDGE_STEPS`]
/// pieces whose ends lie on the sphere (so the outline follows the ball's curvature).
pub(super) const PATCH_VERTS: usize = 5 * PATCH_EDGE_STEPS;
/// Pieces per patch edge.
const PATCH_EDGE_STEPS: usize = 3;
/// Number of patches of the SPL ball.
pub(super) const N_PATCHES: usize = 12;

/// The unit outline directions of the SPL ball's black patches, in the ball's frame: the
/// twelve pentagons of a truncated icosahedron (the classic football). Each sits around
/// an icosahedron vertex `V` (the cyclic permutations of `(0, ±1, ±φ)`), with corners at
/// `V + (W − V) / 3` for the five neighbours `W` of `V`, i.e. where the icosahedron's edges
/// are cut: a patch spans about 20° from its centre, and the twelve cover about a quarter
/// of the surface. The ball's frame is turned by a fixed rotation (about z by 0.4 rad,
/// then about x by 0.7 rad) so that no patch faces the camera squarely by construction.
pub(super) fn ball_patches() -> [[DVec3; PATCH_VERTS]; N_PATCHES] {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let mut ico = [DVec3::ZERO; N_PATCHES];
    let mut n = 0;
    for a in [-1.0, 1.0] {
        for b in [-phi, phi] {
            for p in [
                DVec3::new(0.0, a, b),
                DVec3::new(a, b, 0.0),
                DVec3::new(b, 0.0, a),
            ] {
                ico[n] = p;
                n += 1;
            }
        }
    }
    let (sz, cz) = (libm::sin(0.4), libm::cos(0.4));
    let (sx, cx) = (libm::sin(0.7), libm::cos(0.7));
    let turn = |p: DVec3| {
        let q = DVec3::new(cz * p.x - sz * p.y, sz * p.x + cz * p.y, p.z);
        DVec3::new(q.x, cx * q.y - sx * q.z, sx * q.y + cx * q.z)
    };
    let mut out = [[DVec3::ZERO; PATCH_VERTS]; N_PATCHES];
    for (k, &v) in ico.iter().enumerate() {
        // the five neighbours (edge length 2), in angular order around v
        let e1 = v.normalize().any_orthonormal_vector();
        let e2 = v.normalize().cross(e1);
        let mut corners = [(0.0, DVec3::ZERO); 5];
        let mut m = 0;
        for &w in &ico {
            if ((w - v).length() - 2.0).abs() < 1e-9 && m < 5 {
                let p = v + (w - v) / 3.0;
                corners[m] = (libm::atan2((p - v).dot(e2), (p - v).dot(e1)), p);
                m += 1;
            }
        }
        debug_assert_eq!(m, 5, "an icosahedron vertex has five neighbours");
        corners.sort_by(|a, b| a.0.total_cmp(&b.0));
        for i in 0..5 {
            let (a, b) = (corners[i].1, corners[(i + 1) % 5].1);
            for j in 0..PATCH_EDGE_STEPS {
                let t = j as f64 / PATCH_EDGE_STEPS as f64;
                out[k][i * PATCH_EDGE_STEPS + j] = turn((a + (b - a) * t).normalize());
            }
        }
    }
    out
}

/// Scratch buffers of the clipper.
#[derive(Default)]
pub(super) struct ClipScratch {
    opt: Vec<DVec3>,
    opt2: Vec<DVec3>,
    img: Vec<DVec2>,
    img2: Vec<DVec2>,
}

/// Field frame → optical frame → pixels, through the camera model.
pub(super) struct Projector<'a> {
    /// The camera.
    pub camera: &'a CameraModel,
    robot: Pose2,
    sin: f64,
    cos: f64,
    w: f64,
    h: f64,
    /// The clip frustum's sides in the optical frame: a point `p` (in front of the camera)
    /// projects outside the clip rectangle on side `i` where `planes[i] · p < 0`
    /// (left, right, top, bottom); with each normal's length.
    planes: [(DVec3, f64); 4],
    /// Skip the shapes out of view ([`Projector::out`]); tests turn it off to compare.
    cull: bool,
}

impl<'a> Projector<'a> {
    /// For a camera on a robot at `robot`.
    pub fn new(camera: &'a CameraModel, robot: &Pose2) -> Projector<'a> {
        let k = camera.intrinsics();
        let (w, h) = (f64::from(k.width), f64::from(k.height));
        // u = cx + fx·x/z ≥ −G ⇔ fx·x + (cx + G)·z ≥ 0 (z > 0), and so on
        let plane = |n: DVec3| (n, n.length());
        Projector {
            camera,
            robot: *robot,
            sin: libm::sin(robot.theta),
            cos: libm::cos(robot.theta),
            w,
            h,
            planes: [
                plane(DVec3::new(k.fx, 0.0, k.cx + GUARD_PX)),
                plane(DVec3::new(-k.fx, 0.0, w + GUARD_PX - k.cx)),
                plane(DVec3::new(0.0, k.fy, k.cy + GUARD_PX)),
                plane(DVec3::new(0.0, -k.fy, h + GUARD_PX - k.cy)),
            ],
            cull: true,
        }
    }

    /// Whether the field-frame sphere `b` lies wholly behind the near plane or wholly beyond
    /// one side of the clip frustum, so that the clips leave nothing of any polygon inside
    /// it. The sphere is grown by a
    /// margin (a micrometre, more for far spheres) many orders above the rounding of the
    /// transform and the projection, so that every vertex, and every point the near clip
    /// makes on an edge, of a polygon in a sphere called out lies behind the near plane or
    /// projects beyond the same side of the clip rectangle in floating point too. A NaN
    /// sphere is never out.
    #[inline]
    pub fn out(&self, b: Bound) -> bool {
        let c = self.to_optical(b.c);
        let r = b.r + 1e-6 * (1.0 + c.length() + b.r);
        // a NaN compares false: not out
        self.cull
            && (c.z + r < NEAR_PLANE_M
                || self.planes.iter().any(|&(n, len)| n.dot(c) + len * r < 0.0))
    }

    /// A field-frame point in the camera's optical frame.
    #[inline(always)]
    pub fn to_optical(&self, p: DVec3) -> DVec3 {
        let dx = p.x - self.robot.x;
        let dy = p.y - self.robot.y;
        let local = DVec3::new(
            self.cos * dx + self.sin * dy,
            -self.sin * dx + self.cos * dy,
            p.z,
        );
        self.camera.robot_to_optical(local)
    }
}

/// Sutherland–Hodgman clip of a polygon against `z >= NEAR_PLANE_M` (optical frame).
/// Vertices created on the plane get exactly `z = NEAR_PLANE_M`; non-finite vertices are
/// dropped.
#[inline(always)]
pub(super) fn clip_near(input: &[DVec3], out: &mut Vec<DVec3>) {
    out.clear();
    // every vertex in front of the plane (and finite): the clip keeps them all, in order,
    // and creates none
    if input.iter().all(|a| a.z >= NEAR_PLANE_M && a.is_finite()) {
        out.extend_from_slice(input);
        return;
    }
    let n = input.len();
    for i in 0..n {
        let a = input[i];
        let b = input[(i + 1) % n];
        let ina = a.z >= NEAR_PLANE_M && a.is_finite();
        let inb = b.z >= NEAR_PLANE_M && b.is_finite();
        if ina {
            out.push(a);
        }
        if ina != inb && a.is_finite() && b.is_finite() {
            let t = (NEAR_PLANE_M - a.z) / (b.z - a.z);
            let mut p = a + (b - a) * t;
            p.z = NEAR_PLANE_M;
            out.push(p);
        }
    }
}

/// Clips an image polygon in place against the frame grown by [`GUARD_PX`].
#[inline(always)]
fn clip_rect(poly: &mut Vec<DVec2>, tmp: &mut Vec<DVec2>, w: f64, h: f64) {
    clip_to(
        poly,
        tmp,
        [-GUARD_PX, w + GUARD_PX],
        [-GUARD_PX, h + GUARD_PX],
    );
}

/// One Sutherland–Hodgman pass of [`clip_to`]: the points of `poly` on the kept side of
/// the line `x = lim` (`Y`: `y = lim`), kept where `c >= lim` if `GE` else `c <= lim`, into
/// `tmp`, with the crossing points on the line (exactly on it in the clipped coordinate).
#[inline(always)]
fn clip_pass<const Y: bool, const GE: bool>(poly: &[DVec2], tmp: &mut Vec<DVec2>, lim: f64) {
    tmp.clear();
    let coord = |p: DVec2| if Y { p.y } else { p.x };
    let inside = |p: DVec2| {
        if GE { coord(p) >= lim } else { coord(p) <= lim }
    };
    let n = poly.len();
    for i in 0..n {
        let a = poly[i];
        let b = poly[if i + 1 == n { 0 } else { i + 1 }];
        let (ia, ib) = (inside(a), inside(b));
        if ia {
            tmp.push(a);
        }
        if ia != ib {
            let (ca, cb) = (coord(a), coord(b));
            let t = (lim - ca) / (cb - ca);
            let mut p = a + (b - a) * t;
            if Y {
                p.y = lim;
            } else {
                p.x = lim;
            }
            tmp.push(p);
        }
    }
}

/// Sutherland–Hodgman clip of `poly` in place to `x[0] ..= x[1]` × `y[0] ..= y[1]` (`tmp`
/// scratch); fewer than three points left: empty. Shared by the id polygons
/// ([`clip_rect`]) and the line coverage (`coverage.rs`).
#[inline(always)]
pub(crate) fn clip_to(poly: &mut Vec<DVec2>, tmp: &mut Vec<DVec2>, x: [f64; 2], y: [f64; 2]) {
    // every point inside the rectangle: each of the four passes keeps them all, in order,
    // and creates none (a NaN coordinate is outside every limit and goes the long way)
    if poly
        .iter()
        .all(|p| p.x >= x[0] && p.x <= x[1] && p.y >= y[0] && p.y <= y[1])
    {
        if poly.len() < 3 {
            poly.clear();
        }
        return;
    }
    // the four passes in order: x >= x0, x <= x1, y >= y0, y <= y1
    for pass in 0..4 {
        match pass {
            0 => clip_pass::<false, true>(poly, tmp, x[0]),
            1 => clip_pass::<false, false>(poly, tmp, x[1]),
            2 => clip_pass::<true, true>(poly, tmp, y[0]),
            _ => clip_pass::<true, false>(poly, tmp, y[1]),
        }
        std::mem::swap(poly, tmp);
        if poly.len() < 3 {
            poly.clear();
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use camera::{CameraPreset, HeadJoints};
    use field::RobotSpec;
    use rand::RngExt;
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::SeedableRng;

    /// Collects the image polygons.
    impl PolySink for Vec<(Vec<DVec2>, f64)> {
        fn poly(&mut self, pts: &[DVec2], area2: f64) {
            self.push((pts.to_vec(), area2));
        }
    }

    /// Every kind of shape, at random places around random cameras (some near the camera,
    /// straddling the near plane, some straddling a side of the frustum or just beyond
    /// it, some metres away): the image polygons with the shapes out of view skipped are
    /// those without, bit for bit, and a good share of the shapes is skipped.
    #[test]
    fn culling_skips_only_what_the_clips_would_drop() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let patches = ball_patches();
        let (mut shapes, mut skipped) = (0usize, 0usize);
        for case in 0..600 {
            let robot = ["aibo-ers7", "nao-v6"][case % 2];
            let spec = RobotSpec::preset(robot).unwrap();
            let preset = CameraPreset::preset(&spec.camera).unwrap();
            let mut camera = CameraModel::for_robot(&preset, &spec);
            camera.set_pose(
                HeadJoints {
                    yaw_rad: rng.random_range(-1.5..1.5),
                    pitch_rad: rng.random_range(-0.5..1.0),
                },
                rng.random_range(-0.2..0.2),
            );
            let pose = Pose2::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-2.0..2.0),
                rng.random_range(-3.2..3.2),
            );
            let (_, eye) = camera.world_extrinsics(&pose);
            let proj = Projector::new(&camera, &pose);
            let mut all = Projector::new(&camera, &pose);
            all.cull = false;
            let mut g = Geometry::default();
            g.clear(eye);
            let spread = [0.3, 1.5, 6.0][case % 3];
            let at = |rng: &mut ChaCha8Rng| {
                DVec2::new(
                    eye.x + rng.random_range(-spread..spread),
                    eye.y + rng.random_range(-spread..spread),
                )
            };
            for i in 0..24u16 {
                g.begin(i, DVec3::ZERO);
                let (a, b) = (at(&mut rng), at(&mut rng));
                let z0 = rng.random_range(0.0..0.3);
                let z1 = z0 + rng.random_range(0.01..0.6);
                match i % 8 {
                    0 => g.ground_strip(a, b, rng.random_range(0.005..0.1)),
                    1 => g.ground(&[a, b, at(&mut rng), at(&mut rng)]),
                    2 => g.panel(a, b, z0, z1),
                    3 => {
                        let t: f64 = rng.random_range(-3.2..3.2);
                        let ax = DVec2::new(libm::cos(t), libm::sin(t));
                        let half =
                            DVec2::new(rng.random_range(0.01..0.4), rng.random_range(0.01..0.4));
                        g.cuboid(a, ax, half, z0, z1);
                    }
                    4 => g.cylinder(a, rng.random_range(0.01..0.2), z0, z1, i % 16 == 4),
                    5 => g.sphere(a.extend(0.05), 0.05),
                    6 => g.sphere_patches(a.extend(0.05), 0.05, &patches),
                    _ => {
                        // several strips in one object, as the lines are
                        for _ in 0..6 {
                            g.ground_strip(at(&mut rng), at(&mut rng), 0.05);
                        }
                    }
                }
                g.end();
            }
            let mut s = ClipScratch::default();
            for o in &g.objs {
                let (mut got, mut want) = (Vec::new(), Vec::new());
                let a = g.image_polys(o, &proj, &mut s, &mut got);
                let b = g.image_polys(o, &all, &mut s, &mut want);
                assert_eq!((a, &got), (b, &want), "case {case}, object {}", o.surface);
                for sh in o.shapes.0..o.shapes.1 {
                    shapes += 1;
                    skipped += usize::from(proj.out(g.shapes[sh as usize]));
                }
            }
        }
        assert!(skipped * 4 > shapes, "{skipped} of {shapes} shapes skipped");
        eprintln!("{skipped} of {shapes} shapes skipped");
    }
}
