//! The renderer: what the camera sees, in the preset's colour space, with lighting and
//! sensor effects. World side only: agents use the camera *model* (crate `camera`) and never
//! link this crate (tests/boundary.rs).
//!
//! # Light model
//! A surface of linear reflectance ρ (per RGB channel, [`field::Material::albedo`]) at
//! field position p delivers the linear sensor signal
//!
//! ```text
//! s = ρ · E(p) · T(K) · (exposure_ms / NOMINAL_EXPOSURE_MS) · gain
//! E(p) = illuminance · max(0.05, 1 + gradient · ⟨clamp(p), dir⟩ / (carpet_length / 2))
//! ```
//!
//! where `illuminance` is relative to the calibration level (1 = the light the default
//! colour tables were made under), `dir` the unit vector of `gradient_direction_rad`, and
//! `clamp(p)` the position clamped to the carpet rectangle. T(K) is the per-channel
//! white-balance error of a camera balanced for [`NOMINAL_COLOUR_TEMPERATURE_K`] under
//! black-body light of temperature K: Planck radiance at effective wavelengths
//! 610 / 545 / 465 nm relative to green, divided by the same ratio at the nominal
//! temperature (green ≡ 1; warmer light: more red, less blue).
//!
//! The ball is a sphere of the field's ball material; a white ball (`spl-2020`) is the SPL
//! ball, white with twelve black pentagonal patches on the sphere (a truncated
//! icosahedron's, about a quarter of the surface, in a fixed orientation: the patches do
//! not turn as the ball rolls), lit as one object like the ball.
//!
//! Where p is evaluated: ground surfaces (floor, carpet, lines) per pixel at the pixel
//! ray's ground point (rays at or above the horizon: far along the ray, i.e. the carpet
//! edge in that direction); upright objects per pixel on a vertical plane: a panel, a
//! wall and a goal's crossbar on their own plane, everything else (a beacon's bands, a
//! post, a box goal's wall, a robot, the ball) on the plane through its base centre square
//! to the line of sight, at the point where the pixel's ray meets that plane, kept within
//! the object's half width of the centre (a ray parallel to the plane, or meeting it behind
//! the camera: the centre); the ceiling at the centre spot. Under uniform light E is the
//! same everywhere and every surface is one signal.
//!
//! Then, per row: a horizontal box blur of width
//! `|head_yaw_rate| · exposure · fx + extra_blur_px` pixels (exact box over the
//! piecewise-constant row, edges extended) on the linear signal; gamma encoding
//! `Γ(s) = clamp(s, 0, 1)^(1/2.2)`; sensor noise `Γ(s) + (Γ(s + σ) − Γ(s)) · n`, clipped to
//! `[0, 1]`, with `σ(s) = sqrt(shot_noise · gain · s + (read_noise · gain)²)` (shot noise
//! from the photo-electrons, amplified by the gain; read noise ∝ gain: relative noise grows
//! in the dark, absolute noise with the gain) and `n` a standard normal deviate; finally
//! [`camera::ColourSpace::from_rgb`] (BT.601) into the frame.
//!
//! Implementation: objects are painted as surface *ids* into an id buffer without
//! anti-aliasing (tiny-skia's fill rule, ported: `raster.rs`) (ground layers first, then upright objects far to near by the distance
//! of their reference point, ties in insertion order), so the light model works on exact
//! float reflectances. The field lines are the exception: they are painted with
//! anti-aliasing into a coverage mask, and a floor or carpet pixel (one no upright object
//! covers) of coverage `a` takes `(1 − a)·ρ_ground + a·ρ_line`, so that a line thinner than
//! a pixel stays a continuous faint line instead of breaking into dashes. Γ and the noise
//! scale come from one log-domain LUT (bins of 1/128 relative width, signals below 2⁻¹⁶
//! are black). `n` is read from a fixed table of 65 536 normal deviates (Box–Muller from
//! its own fixed stream) in blocks of one row: per frame one `u64` key is drawn from the
//! caller's `rng`; row `v` reads its R, G and B noise from three consecutive runs of the
//! row's width at the table offset given by a counter-based hash of the key and `v`
//! (SplitMix64's output function of `key ^ ((v + 1)·0x9E3779B97F4A7C15)`, modulo the
//! table length less three rows), so each block is addressed by its position alone and the
//! bits do not depend on the order or the threads the rows are shaded in. A blur of up to
//! 48 taps is a fixed kernel of the pixels' overlaps with the window, evaluated only where
//! it changes anything: not inside a run of one constant signal at least a kernel wide,
//! which keeps its value; a row with pixels lit one by one takes the kernel up to 16 taps,
//! running sums over the whole row beyond (as does any blur wider than 48 taps).

#![forbid(unsafe_code)]

mod coverage;
mod geom;
mod light;
mod raster;
mod row;
mod top;
pub mod visibility;

pub use top::{TopView, render_top_view};

use camera::{CameraModel, Frame, SensorControls};
use field::{FieldMap, Footprint, GoalKind, LineSegment, Material, Pose2};
use glam::{DVec2, DVec3};
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::Rng;
use serde::{Deserialize, Serialize};

pub use camera::NOMINAL_EXPOSURE_MS;
/// Colour temperature the camera's white balance is set for.
pub const NOMINAL_COLOUR_TEMPERATURE_K: f64 = 5000.0;

/// A vertical coloured panel: clutter standing beyond the carpet that can fool colour
/// filters (`sim::WorldConfig::clutter`), or a scripted occluder. World side only: not
/// part of the [`FieldMap`] a team knows, and not nameable by robot code.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Clutter {
    /// One end of the panel's base, metres.
    pub from_m: [f64; 2],
    /// The other end, metres.
    pub to_m: [f64; 2],
    /// Bottom edge above the floor, metres.
    pub bottom_m: f64,
    /// Top edge above the floor, metres.
    pub top_m: f64,
    /// Colour.
    pub material: Material,
}

/// Scene lighting.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lighting {
    /// Illuminance relative to the calibration level (1 = nominal), in `(0, 20]`.
    pub illuminance: f64,
    /// Colour temperature of the light, kelvin, in `[2000, 12000]`.
    pub colour_temperature_k: f64,
    /// Relative illuminance change per half carpet length along `gradient_direction_rad`,
    /// in `[-0.9, 0.9]` (0 = uniform; 0.5 = 50 % brighter at the window side's edge).
    pub gradient: f64,
    /// Direction, in the field frame, in which the light gets stronger (the window), radians.
    pub gradient_direction_rad: f64,
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting {
            illuminance: 1.0,
            colour_temperature_k: NOMINAL_COLOUR_TEMPERATURE_K,
            gradient: 0.0,
            gradient_direction_rad: 0.0,
        }
    }
}

/// The camera sensor's noise: the world's, set only by the scenario (the robot controls
/// exposure and gain, [`camera::SensorControls`], never the noise).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorNoise {
    /// Read-noise standard deviation at gain 1, in units of full scale (default 0.004).
    pub read_noise: f64,
    /// Shot-noise scale: variance grows by this times the signal (default 0.0004).
    pub shot_noise: f64,
}

impl Default for SensorNoise {
    fn default() -> Self {
        SensorNoise {
            read_noise: 0.004,
            shot_noise: 0.0004,
        }
    }
}

impl SensorNoise {
    /// No noise at all (tests that compare pixels exactly).
    pub const NONE: SensorNoise = SensorNoise {
        read_noise: 0.0,
        shot_noise: 0.0,
    };
}

/// Per-frame effects that do not belong to the scene and that the robot does not
/// control: the world's side of the sensor.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrameEffects {
    /// Head yaw rate during the exposure, rad/s (drives motion blur).
    pub head_yaw_rate_rps: f64,
    /// Additional horizontal blur, pixels (the `blur` event).
    pub extra_blur_px: f64,
    /// Sensor noise.
    pub noise: SensorNoise,
}

/// A robot as the renderer draws it: a box or cylinder of its footprint and height.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneRobot {
    /// Pose on the field.
    pub pose: Pose2,
    /// Footprint.
    pub footprint: Footprint,
    /// Height, metres.
    pub height_m: f64,
    /// Colour.
    pub material: Material,
}

/// What the renderer draws: the field map, the world's clutter, and everything dynamic.
#[derive(Debug, Clone, Copy)]
pub struct Scene<'a> {
    /// The field.
    pub field: &'a FieldMap,
    /// Clutter beyond the carpet (the world's, drawn before the occluders).
    pub clutter: &'a [Clutter],
    /// Robots other than the one whose camera renders (occluders).
    pub robots: &'a [SceneRobot],
    /// The ball's centre, if on the field.
    pub ball: Option<DVec3>,
    /// Scripted occluders: vertical panels.
    pub occluders: &'a [Clutter],
    /// Lighting.
    pub lighting: Lighting,
}

impl<'a> Scene<'a> {
    /// The bare field under nominal light: no clutter, robots, ball or occluders. The one
    /// way to start a scene outside the world (tests, benches, examples), with the parts
    /// they need set over it: `Scene { ball, ..Scene::of_field(&field) }`. The world's own
    /// scene, with everything dynamic, is `sim::World::scene()`.
    pub fn of_field(field: &'a FieldMap) -> Scene<'a> {
        Scene {
            field,
            clutter: &[],
            robots: &[],
            ball: None,
            occluders: &[],
            lighting: Lighting::default(),
        }
    }
}

/// Linear reflectance of the dark, neutral ceiling / background above the walls.
const CEILING_ALBEDO: [f32; 3] = [0.04, 0.04, 0.045];
/// Side length of the penalty-mark cross, metres.
const PENALTY_MARK_SIZE_M: f64 = 0.10;
/// The blur is capped at this many frame widths − 1 (a longer smear is a flat row anyway).
const MAX_BLUR_FACTOR: usize = 4;
/// Segments of the polygonised centre circle.
const CIRCLE_SEGMENTS: usize = 48;

/// Taps up to which a blurred row takes the fixed kernel even where it has pixels lit one
/// by one (their pieces are blurred by the kernel, cheaper than running sums there); a
/// wider kernel only over rows of constant runs.
const KERNEL_TAPS_PER_PIXEL: usize = 16;
/// Id flag of a ground pixel partly covered by a line ([`Renderer::mask`]): the low bits
/// are the ground surface under the line.
const MIXED: u16 = 0x8000;

/// Where a surface's illuminance is evaluated.
#[derive(Debug, Clone, Copy)]
enum LightAt {
    /// Per pixel, at the pixel's ground point (clamped to the carpet).
    Ground,
    /// Once per object, at this field position (clamped to the carpet).
    Point(DVec2),
    /// Per pixel, where the pixel's ray meets the vertical plane through `q` along the
    /// horizontal unit vector `axis`, that point moved along the plane to within `half`
    /// metres of `q` (then clamped to the carpet): an upright object's face.
    Plane { q: DVec2, axis: DVec2, half: f64 },
}

impl LightAt {
    /// An upright object around `c` of half width `half` (metres), seen from `eye`: its
    /// light per pixel on the vertical plane through `c` square to the line of sight (a
    /// camera right above `c`: at `c`).
    fn facing(eye: DVec3, c: DVec2, half: f64) -> LightAt {
        let d = c - eye.truncate();
        let len = d.length();
        if len.is_nan() || len < 1e-6 {
            return LightAt::Point(c);
        }
        LightAt::Plane {
            q: c,
            axis: d.perp() / len,
            half,
        }
    }

    /// A vertical panel from `a` to `b`: its light per pixel on its own plane.
    fn panel(a: DVec2, b: DVec2) -> LightAt {
        let (mid, d) = ((a + b) / 2.0, b - a);
        let len = d.length();
        if len.is_nan() || len < 1e-9 {
            return LightAt::Point(mid);
        }
        LightAt::Plane {
            q: mid,
            axis: d / len,
            half: len / 2.0,
        }
    }
}

/// How a surface's signal is made in the shading rows.
#[derive(Debug, Clone, Copy)]
enum Lit {
    /// One signal for every pixel.
    Constant,
    /// Times the illuminance at each pixel's ground point.
    Ground,
    /// Times the illuminance on an upright face, per pixel.
    Plane(row::PlaneLight),
}

/// A painted surface: what an id in the pixmap stands for.
#[derive(Debug, Clone, Copy)]
struct Surface {
    albedo: [f32; 3],
    light: LightAt,
}

/// Reusable render buffers for one camera resolution. Rendering allocates nothing per frame;
/// the first frame, and a frame with a different field, grow the buffers once.
pub struct Renderer {
    width: u32,
    height: u32,
    /// Surface id per pixel (rows of `width`), painted without anti-aliasing.
    ids: Vec<u16>,
    /// The id rasteriser's path and edges.
    raster: raster::Raster,
    geom: geom::Geometry,
    clip: geom::ClipScratch,
    surfaces: Vec<Surface>,
    /// Per surface: linear signal before the per-pixel illuminance (if `lit` is not
    /// constant).
    lin: Vec<[f32; 3]>,
    lit: Vec<Lit>,
    /// Coverage of the field lines (exact area per pixel, [`coverage`]; 255 = fully
    /// covered): a ground pixel (floor or carpet) under a line takes the line's signal in
    /// that share.
    mask: Vec<u8>,
    coverage: coverage::Coverage,
    /// Surface ids of the floor, the carpet and the lines of the current frame.
    ground_ids: [u16; 3],
    /// Line coverage of one row (a copy of the mask's row).
    cov: Vec<u8>,
    /// Surface ids of one row.
    rid: Vec<u16>,
    /// Linear signal of one row per channel (R, G, B), before the blur, the row at
    /// [`light::BoxKernel::ROW_OFFSET`] with room for the kernel's edge extension.
    lrow: [Vec<f32>; 3],
    /// The same after the blur.
    brow: [Vec<f32>; 3],
    /// Gamma-encoded R', G', B' of one row.
    grow: [Vec<f32>; 3],
    /// The row's pixels packed for the interleaved store.
    packed: Vec<u32>,
    prefix: [Vec<f32>; 3],
    gauss: Vec<f32>,
    tone: Box<light::ToneLut>,
    pad: [Vec<f32>; 3],
    tone_key: Option<[f64; 3]>,
    field: Option<FieldMap>,
    /// Surfaces of the field's layers (ceiling, walls, floor, carpet, lines) kept from the
    /// last frame with their polygons in `geom` (0: none, to be built).
    fixed: usize,
    lines: Vec<LineSegment>,
    marks: Vec<DVec2>,
    /// The centre circle's inner and outer points at the segment angles, the first repeated
    /// at the end (none without a circle).
    circle: Vec<[DVec2; 2]>,
    /// Runs of one surface in the current row: pixels `u0..u1`, and their signal where it
    /// is constant.
    runs: Vec<(usize, usize, Option<[f32; 3]>)>,
    /// The same after a blur of at most [`light::MAX_TAPS`] taps: the interiors of
    /// constant runs (their value, untouched by the blur) and the pixels between them
    /// (`None`: blurred by the kernel).
    bruns: Vec<(usize, usize, Option<[f32; 3]>)>,
    /// Always take the portable copy of the shading rows and the rasteriser (tests compare
    /// the copies; the `FIELDSIM_RENDER_PORTABLE` environment variable sets it, e.g. to
    /// time it).
    portable: bool,
    /// The SPL ball's patch outlines ([`geom::ball_patches`]).
    patches: [[DVec3; geom::PATCH_VERTS]; geom::N_PATCHES],
}

impl Renderer {
    /// A renderer for frames of this size (a zero size is treated as 1).
    pub fn new(width: u32, height: u32) -> Renderer {
        let (w, h) = (width.max(1), height.max(1));
        Renderer {
            width,
            height,
            ids: vec![0; w as usize * h as usize],
            raster: raster::Raster::default(),
            geom: geom::Geometry::default(),
            clip: geom::ClipScratch::default(),
            surfaces: Vec::with_capacity(64),
            lin: Vec::with_capacity(64),
            lit: Vec::with_capacity(64),
            mask: vec![0; w as usize * h as usize],
            coverage: coverage::Coverage::new(w as usize, h as usize),
            ground_ids: [u16::MAX; 3],
            cov: vec![0; w as usize + row::SPAN_PAD],
            rid: vec![0; w as usize],
            lrow: std::array::from_fn(|_| vec![0.0; w as usize + row::SPAN_PAD]),
            brow: std::array::from_fn(|_| vec![0.0; w as usize]),
            grow: std::array::from_fn(|_| vec![0.0; w as usize]),
            packed: vec![0; w as usize],
            prefix: std::array::from_fn(|_| vec![0.0; MAX_BLUR_FACTOR * w as usize + 9]),
            gauss: light::gauss_table(),
            tone: light::ToneLut::new(),
            pad: std::array::from_fn(|_| {
                vec![0.0; (MAX_BLUR_FACTOR * w as usize + 8).max(w as usize + light::MAX_TAPS + 8)]
            }),
            tone_key: None,
            field: None,
            fixed: 0,
            lines: Vec::new(),
            marks: Vec::new(),
            circle: Vec::new(),
            runs: Vec::with_capacity(64),
            bruns: Vec::with_capacity(128),
            portable: std::env::var_os("FIELDSIM_RENDER_PORTABLE").is_some(),
            patches: geom::ball_patches(),
        }
    }

    /// Renders the scene seen by `camera` on the robot at `robot` into `out` (whose size
    /// and colour space must match the renderer's and the camera preset's).
    ///
    /// Never panics on geometry: anything behind the near plane or outside the image is
    /// clipped away. A frame whose size differs from the renderer's is left untouched
    /// (debug builds assert).
    #[allow(clippy::too_many_arguments)]
    pub fn render(
        &mut self,
        scene: &Scene<'_>,
        camera: &CameraModel,
        robot: &Pose2,
        sensor: &SensorControls,
        effects: &FrameEffects,
        rng: &mut ChaCha8Rng,
        out: &mut Frame,
    ) {
        debug_assert_eq!((out.width, out.height), (self.width, self.height));
        let n = self.width as usize * self.height as usize;
        if (out.width, out.height) != (self.width, self.height) || out.data.len() != n * 3 || n == 0
        {
            return;
        }
        if self.field.as_ref() != Some(scene.field) {
            self.field = Some(scene.field.clone());
            self.fixed = 0;
            self.lines = scene.field.lines();
            self.marks = scene.field.penalty_marks();
            self.circle = circle_points(scene.field);
        }
        let (_, eye) = camera.world_extrinsics(robot);
        self.build(scene, eye);
        self.rasterise(camera, robot);
        self.shade(scene, camera, robot, sensor, effects, rng, out);
    }

    fn surface(&mut self, albedo: [f32; 3], light: LightAt) -> u16 {
        self.surfaces.push(Surface { albedo, light });
        (self.surfaces.len() - 1) as u16
    }

    /// Builds the frame's polygons and surfaces: fixed-order ground layers first, then the
    /// upright objects (sorted far to near).
    fn build(&mut self, scene: &Scene<'_>, eye: DVec3) {
        let f = scene.field;
        if self.fixed > 0 {
            // the field's layers as the last frame built them (they depend on the field
            // alone: nothing of them on the eye, the scene or the light)
            self.surfaces.truncate(self.fixed);
            self.geom.keep_fixed(eye);
        } else {
            self.surfaces.clear();
            self.geom.clear(eye);
            self.build_layers(f);
            self.fixed = self.surfaces.len();
        }
        self.build_objects(scene, eye);
    }

    /// The field's layers, drawn first in this order: the ceiling (id 0), the walls, the
    /// floor, the carpet, the lines.
    fn build_layers(&mut self, f: &FieldMap) {
        // id 0: ceiling / background (the pixmap's fill)
        self.surface(CEILING_ALBEDO, LightAt::Point(DVec2::ZERO));
        let half = f.carpet_half_extent();
        let room = half + DVec2::splat(f.wall_distance_m);
        let border = f.border_material.albedo();
        // walls: a convex room seen from inside, so they never overlap each other
        let corners = [
            DVec2::new(room.x, room.y),
            DVec2::new(-room.x, room.y),
            DVec2::new(-room.x, -room.y),
            DVec2::new(room.x, -room.y),
        ];
        if f.wall_height_m > 0.0 {
            for i in 0..4 {
                let (a, b) = (corners[i], corners[(i + 1) % 4]);
                let mid = (a + b) / 2.0;
                let id = self.surface(border, LightAt::panel(a, b));
                self.geom.begin(id, mid.extend(0.0));
                self.geom.panel(a, b, 0.0, f.wall_height_m);
                self.geom.end();
            }
        }
        let floor = self.surface(border, LightAt::Ground);
        self.geom.begin(floor, DVec3::ZERO);
        self.geom.ground(&corners);
        self.geom.end();
        let carpet = self.surface(Material::Carpet.albedo(), LightAt::Ground);
        self.geom.begin(carpet, DVec3::ZERO);
        self.geom.ground(&[
            DVec2::new(half.x, half.y),
            DVec2::new(-half.x, half.y),
            DVec2::new(-half.x, -half.y),
            DVec2::new(half.x, -half.y),
        ]);
        self.geom.end();
        // lines, centre circle, penalty marks: one surface, painted into the coverage mask
        let w = f.line_width_m;
        let id = self.surface(Material::Line.albedo(), LightAt::Ground);
        self.ground_ids = [floor, carpet, id];
        self.geom.begin(id, DVec3::ZERO);
        for l in &self.lines {
            self.geom.ground_strip(l.from, l.to, w);
        }
        // the centre circle's ring of quads, from the points made with the field
        for q in self.circle.windows(2) {
            let ([ri0, ro0], [ri1, ro1]) = (q[0], q[1]);
            self.geom.ground(&[ri0, ro0, ro1, ri1]);
        }
        for &m in &self.marks {
            let d = DVec2::new(PENALTY_MARK_SIZE_M / 2.0, 0.0);
            self.geom.ground_strip(m - d, m + d, w);
            self.geom.ground_strip(m - d.perp(), m + d.perp(), w);
        }
        self.geom.end();
        self.geom.fix_order();
    }

    /// The frame's upright objects, sorted far to near.
    fn build_objects(&mut self, scene: &Scene<'_>, eye: DVec3) {
        let f = scene.field;
        // goals
        let g = &f.goal;
        let gx = -f.own_goal_line_x();
        let d = g.post_diameter_m;
        for (s, mat) in [(-1.0, f.own_goal_material), (1.0, f.opp_goal_material)] {
            let alb = mat.albedo();
            let x0 = s * gx;
            match g.kind {
                GoalKind::Box => {
                    let xm = s * (gx + g.depth_m / 2.0);
                    let xb = s * (gx + g.depth_m);
                    let walls = [
                        // (centre, half extents along x and y)
                        (
                            DVec2::new(xb, 0.0),
                            DVec2::new(d / 2.0, g.post_centre_y_m + d / 2.0),
                        ),
                        (
                            DVec2::new(xm, g.post_centre_y_m),
                            DVec2::new(g.depth_m / 2.0, d / 2.0),
                        ),
                        (
                            DVec2::new(xm, -g.post_centre_y_m),
                            DVec2::new(g.depth_m / 2.0, d / 2.0),
                        ),
                    ];
                    for (c, h) in walls {
                        let id = self.surface(alb, LightAt::facing(eye, c, h.length()));
                        self.geom.begin(id, c.extend(g.height_m / 2.0));
                        self.geom.cuboid(c, DVec2::X, h, 0.0, g.height_m);
                        self.geom.end();
                    }
                }
                GoalKind::Posts => {
                    for y in [g.post_centre_y_m, -g.post_centre_y_m] {
                        let c = DVec2::new(x0, y);
                        let id = self.surface(alb, LightAt::facing(eye, c, d / 2.0));
                        self.geom.begin(id, c.extend(g.height_m / 2.0));
                        self.geom.cylinder(c, d / 2.0, 0.0, g.height_m, true);
                        self.geom.end();
                    }
                    let c = DVec2::new(x0, 0.0);
                    let light = LightAt::panel(
                        DVec2::new(x0, -g.post_centre_y_m),
                        DVec2::new(x0, g.post_centre_y_m),
                    );
                    let id = self.surface(alb, light);
                    self.geom.begin(id, c.extend(g.height_m - d / 2.0));
                    self.geom.cuboid(
                        c,
                        DVec2::X,
                        DVec2::new(d / 2.0, g.post_centre_y_m),
                        (g.height_m - d).max(0.0),
                        g.height_m,
                    );
                    self.geom.end();
                }
            }
        }
        // beacons: bands from the ground up, all with the beacon's sort key
        for b in &f.beacons {
            let c = DVec2::new(b.x_m, b.y_m);
            let reference = c.extend(b.height_m() / 2.0);
            let mut z = 0.0;
            let n = b.bands.len();
            for (i, &(mat, h)) in b.bands.iter().enumerate() {
                let light = LightAt::facing(eye, c, b.diameter_m / 2.0);
                let id = self.surface(mat.albedo(), light);
                self.geom.begin(id, reference);
                self.geom
                    .cylinder(c, b.diameter_m / 2.0, z, z + h, i + 1 == n);
                self.geom.end();
                z += h;
            }
        }
        // ball
        if let Some(ball) = scene.ball {
            let light = LightAt::facing(eye, ball.truncate(), f.ball_diameter_m / 2.0);
            let id = self.surface(f.ball_material.albedo(), light);
            self.geom.begin(id, ball);
            self.geom.sphere(ball, f.ball_diameter_m / 2.0);
            self.geom.end();
            if f.ball_material == Material::White {
                // the SPL ball's black patches: the same reference point, so the stable
                // sort draws them right after the ball, and the same light
                let id = self.surface(Material::Black.albedo(), light);
                self.geom.begin(id, ball);
                self.geom
                    .sphere_patches(ball, f.ball_diameter_m / 2.0, &self.patches);
                self.geom.end();
            }
        }
        // other robots
        for r in scene.robots {
            let c = r.pose.position();
            let half = match r.footprint {
                Footprint::Box { length_m, width_m } => {
                    DVec2::new(length_m, width_m).length() / 2.0
                }
                Footprint::Circle { diameter_m } => diameter_m / 2.0,
            };
            let id = self.surface(r.material.albedo(), LightAt::facing(eye, c, half));
            self.geom.begin(id, c.extend(r.height_m / 2.0));
            match r.footprint {
                Footprint::Box { length_m, width_m } => self.geom.cuboid(
                    c,
                    r.pose.heading(),
                    DVec2::new(length_m / 2.0, width_m / 2.0),
                    0.0,
                    r.height_m,
                ),
                Footprint::Circle { diameter_m } => {
                    self.geom
                        .cylinder(c, diameter_m / 2.0, 0.0, r.height_m, true)
                }
            }
            self.geom.end();
        }
        // clutter and scripted occluders: vertical panels
        for p in scene.clutter.iter().chain(scene.occluders.iter()) {
            let (a, b) = (DVec2::from(p.from_m), DVec2::from(p.to_m));
            let mid = (a + b) / 2.0;
            let id = self.surface(p.material.albedo(), LightAt::panel(a, b));
            self.geom
                .begin(id, mid.extend((p.bottom_m + p.top_m) / 2.0));
            self.geom.panel(a, b, p.bottom_m, p.top_m);
            self.geom.end();
        }
        self.geom.sort();
    }

    /// Paints every object's surface id into the id buffer, in painter's order: on x86-64
    /// CPUs with AVX2 compiled for them, as the shading rows are ([`Renderer::shade_rows`]:
    /// the same scalar IEEE operations, only the fills and roundings take the wider
    /// instructions, so the same ids and line coverage; `vector_unit_does_not_change_a_frame`
    /// compares the copies).
    fn rasterise(&mut self, camera: &CameraModel, robot: &Pose2) {
        #[cfg(target_arch = "x86_64")]
        if !self.portable
            && let Some(simd) = pulp::x86::V3::try_new()
        {
            simd.vectorize(Rasterise {
                renderer: self,
                camera,
                robot,
            });
            return;
        }
        self.rasterise_impl(camera, robot);
    }

    /// The work of [`Renderer::rasterise`] (inlined into each copy).
    #[inline(always)]
    fn rasterise_impl(&mut self, camera: &CameraModel, robot: &Pose2) {
        // every row is cleared to 0 by the first span written into it (or at the end)
        self.raster.begin_frame(self.height.max(1));
        let lines = self.ground_ids[2];
        let proj = geom::Projector::new(camera, robot);
        for i in 0..self.geom.objs.len() {
            let o = self.geom.objs[i];
            if o.surface == lines {
                // the lines' coverage, exact: a line thinner than a pixel stays continuous
                // (a point-sampled fill breaks it into dashes where it misses the pixel
                // centres)
                self.geom
                    .image_polys(&o, &proj, &mut self.clip, &mut self.coverage);
                continue;
            }
            self.raster.clear();
            if self
                .geom
                .outline(&o, &proj, &mut self.clip, &mut self.raster)
            {
                self.raster.fill(
                    &mut self.ids,
                    self.width.max(1),
                    self.height.max(1),
                    o.surface,
                );
            }
        }
        self.raster.end_frame(&mut self.ids, self.width.max(1));
        self.coverage.finish(&mut self.mask);
    }

    /// The light model, per pixel: surface signal × illuminance, blur, noise, clipping,
    /// gamma, BT.601.
    #[allow(clippy::too_many_arguments)]
    fn shade(
        &mut self,
        scene: &Scene<'_>,
        camera: &CameraModel,
        robot: &Pose2,
        sensor: &SensorControls,
        effects: &FrameEffects,
        rng: &mut ChaCha8Rng,
        out: &mut Frame,
    ) {
        let l = &scene.lighting;
        let half = scene.field.carpet_half_extent();
        let ill = light::Illuminance::new(l, half);
        let wb = light::white_balance(l.colour_temperature_k);
        let exposure = sensor.exposure_ms.max(0.0) / NOMINAL_EXPOSURE_MS;
        let gain = sensor.gain.max(0.0);
        let k = exposure * gain;
        self.lin.clear();
        self.lit.clear();
        for s in &self.surfaces {
            // under uniform light every surface is one signal (E is the same everywhere)
            let (e, lit) = match s.light {
                LightAt::Point(p) => (ill.at(p), Lit::Constant),
                LightAt::Ground | LightAt::Plane { .. } if ill.uniform() => {
                    (ill.at(DVec2::ZERO), Lit::Constant)
                }
                LightAt::Ground => (1.0, Lit::Ground),
                LightAt::Plane { q, axis, half } => (
                    1.0,
                    Lit::Plane(row::PlaneLight {
                        q: [q.x as f32, q.y as f32],
                        axis: [axis.x as f32, axis.y as f32],
                        half: half as f32,
                    }),
                ),
            };
            let m = k * e;
            self.lin.push([
                (f64::from(s.albedo[0]) * wb[0] * m) as f32,
                (f64::from(s.albedo[1]) * wb[1] * m) as f32,
                (f64::from(s.albedo[2]) * wb[2] * m) as f32,
            ]);
            self.lit.push(lit);
        }
        let noise = effects.noise;
        let key = [noise.shot_noise, noise.read_noise, gain];
        if self.tone_key != Some(key) {
            light::tone_lut(&mut self.tone, noise.shot_noise, noise.read_noise, gain);
            self.tone_key = Some(key);
        }
        let intr = *camera.intrinsics();
        let blur_px = effects.head_yaw_rate_rps.abs() * sensor.exposure_ms.max(0.0) / 1000.0
            * intr.fx
            + effects.extra_blur_px.max(0.0);
        let max_blur = ((MAX_BLUR_FACTOR - 1) * self.width as usize) as f64;
        let blur_px = if blur_px.is_finite() {
            blur_px.min(max_blur)
        } else {
            0.0
        };
        // per-pixel ground point: ray d = fwd − left·xn − up·yn from the camera centre c
        let (rot, c) = camera.world_extrinsics(robot);
        let (fwd, left, up) = (
            rot.x_axis.as_vec3(),
            rot.y_axis.as_vec3(),
            rot.z_axis.as_vec3(),
        );
        let xn0 = ((0.5 - intr.cx) / intr.fx) as f32;
        let dxn = (1.0 / intr.fx) as f32;
        let (w, h) = (self.width as usize, self.height as usize);
        let rows = Rows {
            rays: row::GroundRays {
                d0: [0.0; 3],
                dl: (left * dxn).to_array(),
                c: [c.x as f32, c.y as f32, c.z as f32],
                half: [half.x as f32, half.y as f32],
                lin: ill.linear(),
            },
            fwd,
            left,
            up,
            xn0,
            cy: intr.cy,
            fy: intr.fy,
            w,
            h,
            cs: out.colour_space,
            blur_px,
            kernel: light::BoxKernel::new(blur_px),
        };
        self.shade_rows(&rows, rng, &mut out.data);
    }

    /// The rows of [`Renderer::shade`]: on x86-64 CPUs with AVX2 (the x86-64-v3 level,
    /// detected at run time) compiled for it, through a `pulp` token (`V3::try_new`
    /// succeeds only where the CPU has the features, and `vectorize` runs the same code
    /// inlined into a function compiled with them: no `unsafe` of ours). Both copies do the
    /// same per-lane IEEE operations in the same order (Rust never contracts a multiply and
    /// an add into a fused multiply-add), so they give the same bits:
    /// `vector_unit_does_not_change_a_frame` compares them.
    fn shade_rows(&mut self, rows: &Rows, rng: &mut ChaCha8Rng, out: &mut [u8]) {
        #[cfg(target_arch = "x86_64")]
        if !self.portable
            && let Some(simd) = pulp::x86::V3::try_new()
        {
            simd.vectorize(ShadeRows {
                renderer: self,
                rows,
                rng,
                out,
                simd,
            });
            return;
        }
        self.shade_rows_impl(rows, rng, out, None);
    }

    /// The rows (inlined into each copy of [`Renderer::shade_rows`]).
    #[inline(always)]
    fn shade_rows_impl(
        &mut self,
        rows: &Rows,
        rng: &mut ChaCha8Rng,
        out: &mut [u8],
        simd: Option<row::Simd>,
    ) {
        let Rows {
            mut rays,
            fwd,
            left,
            up,
            xn0,
            cy,
            fy,
            w,
            h,
            cs,
            blur_px,
            kernel,
        } = *rows;
        let ids = &self.ids;
        let mask = &self.mask;
        let nsurf = self.lin.len();
        let [floor, carpet, line] = self.ground_ids;
        let line_id = usize::from(line).min(nsurf.saturating_sub(1));
        let key = rng.next_u64();
        let blurred = blur_px > 1e-3;
        // the signal rows hold the row at an offset, with room on either side for the
        // blur kernel's edge extension (grown once, on the first frame)
        const OFF: usize = light::BoxKernel::ROW_OFFSET;
        for r in &mut self.lrow {
            let need = OFF + w + light::BoxKernel::ROW_TAIL;
            if r.len() < need {
                r.resize(need, 0.0);
            }
        }
        for v in 0..h {
            let yn = ((v as f64 + 0.5 - cy) / fy) as f32;
            rays.d0 = (fwd - up * yn - left * xn0).to_array();
            let row_ids = &ids[v * w..(v + 1) * w];
            // the lines' pixels marked where the row has line coverage (outside the bytes
            // the coverage wrote, the mask is zero: the ids stay as painted)
            let span = self.coverage.row_span(v);
            if span.0 < span.1.min(w) {
                self.cov[..w].copy_from_slice(&mask[v * w..(v + 1) * w]);
            }
            let ground = [floor, carpet, line];
            let rid = marked_row(row_ids, &self.cov[..w], span, &mut self.rid, ground, simd);
            // runs of one surface: a constant signal, or the surface's signal times the
            // illuminance at each pixel's ground point or on its upright face, or the mix
            // of a ground surface and the lines by each pixel's coverage
            let [lr, lg, lb] = &mut self.lrow;
            self.runs.clear();
            let mut u0 = 0;
            while u0 < w {
                let key = rid[u0];
                let u1 = run_end(rid, u0, simd);
                let id = usize::from(key & !MIXED);
                let id = if id < nsurf { id } else { 0 };
                let s = self.lin[id];
                // the span kernels may fill up to seven pixels past the run (the rows'
                // padding, or the runs after it, which fill their own pixels later)
                let (r, g, b) = (&mut lr[OFF..], &mut lg[OFF..], &mut lb[OFF..]);
                if key & MIXED != 0 {
                    let sl = self.lin[line_id];
                    let scale = matches!(self.lit[id], Lit::Ground).then_some(&rays);
                    row::mix(s, sl, &self.cov, scale, u0, u1, r, g, b);
                    self.runs.push((u0, u1, None));
                    u0 = u1;
                    continue;
                }
                match self.lit[id] {
                    Lit::Constant => {
                        // the signal row is read at a constant run only by the blur
                        // (unblurred, its tone mapping takes the run's value)
                        if blurred {
                            r[u0..u1].fill(s[0]);
                            g[u0..u1].fill(s[1]);
                            b[u0..u1].fill(s[2]);
                        }
                        self.runs.push((u0, u1, Some(s)));
                    }
                    Lit::Ground => {
                        row::ground_light(&rays, u0, u1, s, r, g, b);
                        self.runs.push((u0, u1, None));
                    }
                    Lit::Plane(pl) => {
                        row::plane_light(&rays, &pl, u0, u1, s, r, g, b);
                        self.runs.push((u0, u1, None));
                    }
                }
                u0 = u1;
            }
            // the blur: by the fixed kernel, only where it changes anything (not inside a
            // constant run wider than the kernel), where the kernel is narrow or the row
            // all constant runs; a wider kernel in a row lit per pixel (where it would run
            // over every pixel of the ground), or a blur too wide for the kernel, by
            // running sums over the whole row
            let by_kernel = blurred
                && kernel.as_ref().is_some_and(|k| {
                    k.taps() <= KERNEL_TAPS_PER_PIXEL || self.runs.iter().all(|r| r.2.is_some())
                });
            // with the vector unit, the fixed-kernel blur toned in the same pass below
            // (light::blur_tone: the bits of the two passes)
            let fused = by_kernel && w >= 8 && simd.is_some();
            if let (true, Some(kern)) = (by_kernel, &kernel) {
                blurred_runs(&self.runs, kern, w, &mut self.bruns);
                if !fused {
                    let [r, g, b] = &mut self.lrow;
                    let [dr, dg, db] = &mut self.brow;
                    let (rows, dst) = (
                        [&mut r[..], &mut g[..], &mut b[..]],
                        [&mut dr[..], &mut dg[..], &mut db[..]],
                    );
                    light::blur_pieces(kern, rows, w, &self.bruns, dst, simd);
                }
            } else if blurred {
                let [r, g, b] = &self.lrow;
                let row = OFF..OFF + w;
                let (src, dst) = ([&r[row.clone()], &g[row.clone()], &b[row]], &mut self.brow);
                light::blur_rows(src, dst, &mut self.pad, &mut self.prefix, blur_px);
            }
            // the row's offset into the noise table, from the frame's key and the row
            // index; its three channels read three consecutive runs of it
            let off = light::noise_offset(key, v, light::GAUSS_LEN - 3 * w);
            let noise: [&[f32]; 3] =
                std::array::from_fn(|ch| &self.gauss[off + ch * w..off + (ch + 1) * w]);
            let [gr, gg, gb] = &mut self.grow;
            let grows = [&mut gr[..], &mut gg[..], &mut gb[..]];
            match (simd, &kernel) {
                #[cfg(target_arch = "x86_64")]
                (Some(simd), Some(kern)) if fused => {
                    let [r, g, b] = &mut self.lrow;
                    let rows = [&mut r[..], &mut g[..], &mut b[..]];
                    let tone = &self.tone;
                    light::blur_tone(kern, rows, w, &self.bruns, noise, tone, grows, simd);
                }
                _ => {
                    let [br, bg, bb] = &self.brow;
                    let [lr, lg, lb] = &self.lrow;
                    let row = OFF..OFF + w;
                    let (s, runs) = match (blurred, by_kernel) {
                        (true, false) => ([&br[..w], &bg[..w], &bb[..w]], None),
                        (true, true) => ([&br[..w], &bg[..w], &bb[..w]], Some(&self.bruns[..])),
                        (false, _) => (
                            [&lr[row.clone()], &lg[row.clone()], &lb[row]],
                            Some(&self.runs[..]),
                        ),
                    };
                    row::tone_rows(s, noise, &self.tone, grows, runs, simd);
                }
            }
            let out_row = &mut out[v * w * 3..(v + 1) * w * 3];
            let [gr, gg, gb] = &self.grow;
            row::convert_row(cs, gr, gg, gb, &mut self.packed, out_row, simd);
        }
    }
}

/// [`Renderer::shade_rows_impl`] as the operation `pulp` runs inside its function compiled
/// for AVX2: a call that is always inlined there (a closure's body is inlined only at the
/// compiler's discretion, and where it is not, every vector operation becomes a call).
#[cfg(target_arch = "x86_64")]
struct ShadeRows<'a> {
    renderer: &'a mut Renderer,
    rows: &'a Rows,
    rng: &'a mut ChaCha8Rng,
    out: &'a mut [u8],
    simd: pulp::x86::V3,
}

#[cfg(target_arch = "x86_64")]
impl pulp::NullaryFnOnce for ShadeRows<'_> {
    type Output = ();

    #[inline(always)]
    fn call(self) {
        let ShadeRows {
            renderer,
            rows,
            rng,
            out,
            simd,
        } = self;
        renderer.shade_rows_impl(rows, rng, out, Some(simd));
    }
}

/// The centre circle of `f` as [`Renderer::circle`] keeps it: per segment angle
/// `i · 2π / CIRCLE_SEGMENTS`, `i = 0 ..= CIRCLE_SEGMENTS`, the points on the line's inner
/// and outer edge.
fn circle_points(f: &FieldMap) -> Vec<[DVec2; 2]> {
    let (cc, r) = f.centre_circle();
    if r <= 0.0 {
        return Vec::new();
    }
    let w = f.line_width_m;
    let (ri, ro) = ((r - w / 2.0).max(0.0), r + w / 2.0);
    let at = |i: usize, rad: f64| {
        let a = i as f64 * std::f64::consts::TAU / CIRCLE_SEGMENTS as f64;
        cc + DVec2::new(libm::cos(a), libm::sin(a)) * rad
    };
    (0..=CIRCLE_SEGMENTS)
        .map(|i| [at(i, ri), at(i, ro)])
        .collect()
}

/// [`Renderer::rasterise_impl`] as the operation `pulp` runs inside its function compiled
/// for AVX2 (as [`ShadeRows`] for the shading rows).
#[cfg(target_arch = "x86_64")]
struct Rasterise<'a> {
    renderer: &'a mut Renderer,
    camera: &'a CameraModel,
    robot: &'a Pose2,
}

#[cfg(target_arch = "x86_64")]
impl pulp::NullaryFnOnce for Rasterise<'_> {
    type Output = ();

    #[inline(always)]
    fn call(self) {
        self.renderer.rasterise_impl(self.camera, self.robot);
    }
}

/// The surface ids of a row (`rid`) from the painted ones (`ids`) and the lines' coverage
/// `cov`: a ground pixel (`floor` or `carpet`) under a line fully covered is the line's,
/// partly covered the ground surface's id flagged as [`MIXED`]; every other pixel keeps
/// its id. With `simd`, sixteen pixels at a time as compares and blends of the same
/// selects, the rest one at a time.
#[inline(always)]
fn mark_lines(
    ids: &[u16],
    cov: &[u8],
    rid: &mut [u16],
    [floor, carpet, line]: [u16; 3],
    simd: Option<row::Simd>,
) {
    let n = ids.len().min(cov.len()).min(rid.len());
    let (ids, cov, rid) = (&ids[..n], &cov[..n], &mut rid[..n]);
    let one = |id: u16, c: u8| {
        let ground = c != 0 && (id == floor || id == carpet);
        let mixed = if c == 255 { line } else { id | MIXED };
        if ground { mixed } else { id }
    };
    let done = match simd {
        #[cfg(target_arch = "x86_64")]
        Some(simd) => {
            let (avx, avx2) = (simd.avx, simd.avx2);
            let set = |x: u16| avx._mm256_set1_epi16(x as i16);
            let (vfloor, vcarpet, vline, vmixed) = (set(floor), set(carpet), set(line), set(MIXED));
            let (zero, full) = (set(0), set(255));
            let chunks = ids
                .chunks_exact(16)
                .zip(cov.chunks_exact(16))
                .zip(rid.chunks_exact_mut(16));
            for ((i16s, c16), d16) in chunks {
                let (Ok(i16s), Ok(c16), Ok(d16)) = (
                    <&[u16; 16]>::try_from(i16s),
                    <&[u8; 16]>::try_from(c16),
                    <&mut [u16; 16]>::try_from(d16),
                ) else {
                    break;
                };
                let id = pulp::cast(*i16s);
                let c = avx2._mm256_cvtepu8_epi16(pulp::cast(*c16));
                let on_ground = avx2._mm256_or_si256(
                    avx2._mm256_cmpeq_epi16(id, vfloor),
                    avx2._mm256_cmpeq_epi16(id, vcarpet),
                );
                // ground = c ≠ 0 and on the ground; mixed = c = 255 ? line : id | MIXED
                let ground = avx2._mm256_andnot_si256(avx2._mm256_cmpeq_epi16(c, zero), on_ground);
                let mixed = avx2._mm256_blendv_epi8(
                    avx2._mm256_or_si256(id, vmixed),
                    vline,
                    avx2._mm256_cmpeq_epi16(c, full),
                );
                *d16 = pulp::cast(avx2._mm256_blendv_epi8(id, mixed, ground));
            }
            n - n % 16
        }
        #[cfg(not(target_arch = "x86_64"))]
        Some(never) => match never {},
        None => 0,
    };
    for ((d, &id), &c) in rid[done..].iter_mut().zip(&ids[done..]).zip(&cov[done..]) {
        *d = one(id, c);
    }
}

/// A row's surface ids with the lines marked ([`mark_lines`]), where `cov` (the row's
/// line coverage) may be non-zero only at the pixels `span.0..span.1`: the painted ids
/// `ids` themselves where the span is empty, else them copied into `rid` and marked from
/// the span's start rounded down to a multiple of sixteen (the vector marking's chunks) to
/// its end (outside it the marking keeps every id).
#[inline(always)]
fn marked_row<'a>(
    ids: &'a [u16],
    cov: &[u8],
    span: (usize, usize),
    rid: &'a mut [u16],
    ground: [u16; 3],
    simd: Option<row::Simd>,
) -> &'a [u16] {
    let n = ids.len().min(cov.len()).min(rid.len());
    let (a, b) = (span.0, span.1.min(n));
    if a >= b {
        return ids;
    }
    let rid = &mut rid[..n];
    rid.copy_from_slice(&ids[..n]);
    let x = a - a % 16;
    mark_lines(&ids[x..b], &cov[x..b], &mut rid[x..b], ground, simd);
    rid
}

/// The end of the run of equal ids that starts at `u0 < ids.len()`: sixteen ids at a time
/// while they all match (with `simd`, one vector compare whose lanes' mismatches, as a bit
/// mask, give the first that differs), then, with `simd` in a row of sixteen ids or more,
/// the row's last sixteen in one compare (the ids before the ones left unread taken as
/// equal), else one at a time.
#[inline(always)]
fn run_end(ids: &[u16], u0: usize, simd: Option<row::Simd>) -> usize {
    let id = ids[u0];
    let mut u1 = u0 + 1;
    for c in ids[u1..].as_chunks::<16>().0 {
        match simd {
            #[cfg(target_arch = "x86_64")]
            Some(simd) => {
                let (avx, avx2) = (simd.avx, simd.avx2);
                let same =
                    avx2._mm256_cmpeq_epi16(pulp::cast(*c), avx._mm256_set1_epi16(id as i16));
                // two bits per id, set where it differs from the run's
                let differ = !(avx2._mm256_movemask_epi8(same) as u32);
                if differ != 0 {
                    return u1 + differ.trailing_zeros() as usize / 2;
                }
            }
            #[cfg(not(target_arch = "x86_64"))]
            Some(never) => match never {},
            None => {
                if c.iter().fold(0, |a, &x| a | (x ^ id)) != 0 {
                    break;
                }
            }
        }
        u1 += 16;
    }
    // fewer than sixteen ids left (or a mismatch among the sixteen without simd)
    #[cfg(target_arch = "x86_64")]
    if let (Some(simd), Some(start)) = (simd, ids.len().checked_sub(16))
        && u1 < ids.len()
        && let Ok(c) = <&[u16; 16]>::try_from(&ids[start..])
    {
        let (avx, avx2) = (simd.avx, simd.avx2);
        let same = avx2._mm256_cmpeq_epi16(pulp::cast(*c), avx._mm256_set1_epi16(id as i16));
        // two bits per id, set where it differs from the run's, cleared before u1
        // (start ≤ u1 < start + 16)
        let before = 2 * (u1 - start).min(15) as u32;
        let differ = !(avx2._mm256_movemask_epi8(same) as u32) & (u32::MAX << before);
        return if differ != 0 {
            start + differ.trailing_zeros() as usize / 2
        } else {
            ids.len()
        };
    }
    u1 + ids[u1..].iter().take_while(|&&x| x == id).count()
}

/// What every row of a frame's shading shares.
#[derive(Debug, Clone, Copy)]
struct Rows {
    rays: row::GroundRays,
    fwd: glam::Vec3,
    left: glam::Vec3,
    up: glam::Vec3,
    xn0: f32,
    cy: f64,
    fy: f64,
    w: usize,
    h: usize,
    cs: camera::ColourSpace,
    blur_px: f64,
    /// The blur as a fixed kernel, if it has at most [`light::MAX_TAPS`] taps.
    kernel: Option<light::BoxKernel>,
}

/// The runs of a row after a blur by `kern` (row width `w`): each constant run's interior,
/// where every tap lies in the run (edges extended), keeps its value; the rest of it, and
/// every run lit per pixel, is blurred (`None`; neighbouring such pixels merged).
fn blurred_runs(
    runs: &[(usize, usize, Option<[f32; 3]>)],
    kern: &light::BoxKernel,
    w: usize,
    out: &mut Vec<(usize, usize, Option<[f32; 3]>)>,
) {
    out.clear();
    let mut push = |a: usize, b: usize, c: Option<[f32; 3]>| {
        if a >= b {
            return;
        }
        if let (None, Some(last)) = (c, out.last_mut())
            && last.2.is_none()
            && last.1 == a
        {
            last.1 = b;
            return;
        }
        out.push((a, b, c));
    };
    let (left, right) = (kern.lo.unsigned_abs(), kern.hi.unsigned_abs());
    for &(a, b, constant) in runs {
        let Some(k) = constant else {
            push(a, b, None);
            continue;
        };
        // pixel x is inside when x − left ≥ a (or the run starts the row) and
        // x + right < b (or the run ends it)
        let ia = if a == 0 { 0 } else { (a + left).min(b) };
        let ib = if b == w {
            w
        } else {
            b.saturating_sub(right).max(a)
        };
        if ia < ib {
            push(a, ia, None);
            push(ia, ib, Some(k));
            push(ib, b, None);
        } else {
            push(a, b, None);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::row::convert_row;
    use super::*;
    use camera::{CameraPreset, ColourSpace, HeadJoints};
    use field::RobotSpec;
    use rand_chacha::rand_core::SeedableRng;

    /// A small seeded generator for the tests' random inputs (Knuth's MMIX LCG, the high
    /// bits): each call gives a value in `0..n` (`0` for `n = 0`).
    pub(crate) fn lcg(seed: u64) -> impl FnMut(u64) -> u64 {
        let mut state = seed;
        move |n| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            (state >> 33) % n.max(1)
        }
    }

    /// One frame of `field` from `pose`, with everything that takes a different path
    /// through the shading: a gradient, motion blur (or none), lines, a robot, the ball, a
    /// panel.
    fn frame(field: &FieldMap, robot: &str, pose: Pose2, blur: f64, portable: bool) -> Frame {
        let spec = RobotSpec::preset(robot).unwrap();
        let preset = CameraPreset::preset(&spec.camera).unwrap();
        let mut camera = CameraModel::for_robot(&preset, &spec);
        camera.set_pose(
            HeadJoints {
                yaw_rad: 0.1,
                pitch_rad: 0.2,
            },
            0.0,
        );
        let robots = [SceneRobot {
            pose: Pose2::new(pose.x + 1.0, pose.y + 0.2, 2.5),
            footprint: spec.footprint,
            height_m: spec.body_height_m,
            material: Material::RobotBody,
        }];
        let panel = [Clutter {
            from_m: [pose.x + 2.0, pose.y - 0.5],
            to_m: [pose.x + 2.2, pose.y + 0.1],
            bottom_m: 0.05,
            top_m: 0.3,
            material: Material::ClutterBlue,
        }];
        let scene = Scene {
            field,
            clutter: &[],
            robots: &robots,
            ball: Some(DVec3::new(
                pose.x + 0.8,
                pose.y - 0.2,
                field.ball_diameter_m / 2.0,
            )),
            occluders: &panel,
            lighting: Lighting {
                gradient: 0.4,
                gradient_direction_rad: 0.9,
                ..Lighting::default()
            },
        };
        let mut renderer = Renderer::new(preset.width, preset.height);
        renderer.portable = portable;
        let mut out = Frame::new(preset.width, preset.height, preset.colour_space);
        let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(3, "test-render"));
        let effects = FrameEffects {
            head_yaw_rate_rps: blur,
            ..FrameEffects::default()
        };
        let sensor = SensorControls::default();
        renderer.render(
            &scene, &camera, &pose, &sensor, &effects, &mut rng, &mut out,
        );
        out
    }

    /// The AVX2 copy of the shading rows (where the CPU has AVX2) and the portable copy
    /// give the same bytes: results never depend on the machine's vector unit.
    #[test]
    fn vector_unit_does_not_change_a_frame() {
        #[cfg(target_arch = "x86_64")]
        if !pulp::x86::V3::is_available() {
            eprintln!("no AVX2 on this CPU: both runs take the portable copy");
        }
        for (field, robot) in [
            (FieldMap::four_legged_2007(), "aibo-ers7"),
            (FieldMap::spl_2020(), "nao-v3"),
        ] {
            for (pose, blur) in [
                (Pose2::new(-2.0, 0.8, 0.17), 0.0),
                (Pose2::new(-1.0, -0.5, 0.4), 2.5),
                (Pose2::new(0.5, 0.3, 3.0), 6.0),
            ] {
                let fast = frame(&field, robot, pose, blur, false);
                let portable = frame(&field, robot, pose, blur, true);
                assert!(fast == portable, "{robot} at {pose:?}, blur {blur}");
            }
        }
    }

    /// The share of dark pixels (luma below 80) inside the ball's image, seen from `d`
    /// metres with a level head and no noise, and the number of ball pixels.
    fn dark_share_of_ball(
        field: &FieldMap,
        robot: &str,
        size: Option<(u32, u32)>,
        d: f64,
    ) -> (f64, usize) {
        let spec = RobotSpec::preset(robot).unwrap();
        let mut preset = CameraPreset::preset(&spec.camera).unwrap();
        if let Some((w, h)) = size {
            preset.width = w;
            preset.height = h;
        }
        let camera = CameraModel::for_robot(&preset, &spec);
        let pose = Pose2::new(-d, 0.1, 0.0);
        let ball = DVec3::new(0.0, 0.0, field.ball_diameter_m / 2.0);
        let scene = Scene {
            ball: Some(ball),
            ..Scene::of_field(field)
        };
        let mut renderer = Renderer::new(preset.width, preset.height);
        let mut out = Frame::new(preset.width, preset.height, preset.colour_space);
        let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(1, "test-render"));
        let effects = FrameEffects {
            noise: SensorNoise::NONE,
            ..FrameEffects::default()
        };
        renderer.render(
            &scene,
            &camera,
            &pose,
            &SensorControls::default(),
            &effects,
            &mut rng,
            &mut out,
        );
        let c = camera
            .project_world(&pose, ball)
            .expect("the ball is ahead");
        let top = camera
            .project_world(&pose, ball + DVec3::Z * field.ball_diameter_m / 2.0)
            .unwrap();
        let rho = (c - top).length();
        let (mut n, mut dark) = (0, 0);
        for v in 0..out.height as usize {
            for u in 0..out.width as usize {
                let d = DVec2::new(u as f64 + 0.5, v as f64 + 0.5) - c;
                if d.length() < 0.8 * rho {
                    n += 1;
                    if out.data[3 * (v * out.width as usize + u)] < 80 {
                        dark += 1;
                    }
                }
            }
        }
        (dark as f64 / n.max(1) as f64, n)
    }

    /// The spl-2020 ball is the SPL ball, white with black patches (about a quarter of its
    /// surface); the orange balls of the older fields have none.
    #[test]
    fn the_spl_ball_has_black_patches_and_the_orange_balls_none() {
        let (share, n) = dark_share_of_ball(&FieldMap::spl_2020(), "nao-v6", Some((320, 240)), 1.2);
        assert!(n > 300, "{n} pixels");
        assert!((0.1..0.45).contains(&share), "dark share {share}");
        for (field, robot, d) in [
            (FieldMap::four_legged_2007(), "aibo-ers7", 0.6),
            (FieldMap::spl_2008(), "nao-v3", 2.0),
        ] {
            let (share, n) = dark_share_of_ball(&field, robot, None, d);
            assert!(n > 20, "{} : {n} pixels", field.name);
            assert_eq!(share, 0.0, "{}", field.name);
        }
    }

    /// The patches cover about a quarter of the sphere and each spans about 20° from its
    /// centre (a truncated icosahedron's pentagons).
    #[test]
    fn ball_patches_are_twelve_pentagons_of_about_twenty_degrees() {
        let patches = geom::ball_patches();
        let phi = (1.0 + 5f64.sqrt()) / 2.0;
        for patch in &patches {
            let centre = patch.iter().copied().sum::<DVec3>().normalize();
            for p in patch {
                assert!((p.length() - 1.0).abs() < 1e-12);
                let a = p.dot(centre).acos().to_degrees();
                assert!((15.0..22.0).contains(&a), "{a}°");
            }
        }
        // the centres are the icosahedron's vertices: 63.4° between neighbours
        let c0 = patches[0].iter().copied().sum::<DVec3>().normalize();
        let near = patches[1..]
            .iter()
            .map(|p| {
                p.iter()
                    .copied()
                    .sum::<DVec3>()
                    .normalize()
                    .dot(c0)
                    .acos()
                    .to_degrees()
            })
            .fold(f64::INFINITY, f64::min);
        let want = (1.0 / 5f64.sqrt()).acos().to_degrees();
        assert!((near - want).abs() < 0.5, "{near} vs {want} (φ = {phi})");
    }

    /// The end of a run found sixteen ids at a time (with the vector unit's bit mask where
    /// the CPU has AVX2, the portable compare else) is where the ids first differ, from
    /// every start in rows of runs of every length.
    #[test]
    fn run_end_is_where_the_ids_first_differ() {
        #[cfg(target_arch = "x86_64")]
        let simds = [None, pulp::x86::V3::try_new()];
        #[cfg(not(target_arch = "x86_64"))]
        let simds: [Option<row::Simd>; 1] = [None];
        let mut next = lcg(0x1234_5678_9ABC_DEF1u64);
        for w in [1, 15, 16, 17, 31, 33, 208, 320] {
            for max in [2, 8, 20, 70, 400] {
                let mut ids = Vec::with_capacity(w);
                while ids.len() < w {
                    let id = next(5) as u16 | if next(4) == 0 { MIXED } else { 0 };
                    let len = 1 + next(max) as usize;
                    ids.extend(std::iter::repeat_n(id, len.min(w - ids.len())));
                }
                for u0 in 0..w {
                    let want = u0 + ids[u0..].iter().take_while(|&&x| x == ids[u0]).count();
                    for simd in simds {
                        assert_eq!(run_end(&ids, u0, simd), want, "w {w} from {u0} {simd:?}");
                    }
                }
            }
        }
    }

    /// The row's surface ids with the lines marked (sixteen pixels at a time in AVX2
    /// registers where the CPU has them) are those of the per-pixel selects, for every
    /// combination of ground and other ids with no, partial and full coverage, in rows of
    /// every length around a chunk's.
    #[test]
    fn lines_are_marked_as_the_per_pixel_selects_say() {
        #[cfg(target_arch = "x86_64")]
        let simds = [None, pulp::x86::V3::try_new()];
        #[cfg(not(target_arch = "x86_64"))]
        let simds: [Option<row::Simd>; 1] = [None];
        let (floor, carpet, line) = (3u16, 4u16, 5u16);
        let mut next = lcg(0x00DD_BA11_u64);
        for n in [0, 1, 15, 16, 17, 33, 208, 320] {
            for _ in 0..50 {
                let ids: Vec<u16> = (0..n).map(|_| next(8) as u16).collect();
                let cov: Vec<u8> = (0..n)
                    .map(|_| [0, 255, 1, 128, 254][next(5) as usize])
                    .collect();
                let want: Vec<u16> = ids
                    .iter()
                    .zip(&cov)
                    .map(|(&id, &c)| {
                        if c == 0 || (id != floor && id != carpet) {
                            id
                        } else if c == 255 {
                            line
                        } else {
                            id | MIXED
                        }
                    })
                    .collect();
                for simd in simds {
                    let mut got = vec![u16::MAX; n];
                    mark_lines(&ids, &cov, &mut got, [floor, carpet, line], simd);
                    assert_eq!(got, want, "{n} pixels, {simd:?}");
                }
            }
        }
    }

    /// The row's ids marked only over the span of its line coverage (from a multiple of
    /// sixteen), or not at all where the span is empty, equal the whole row marked, for
    /// coverage anywhere in the span (its ends included) and zero outside, in rows of
    /// every length around a chunk's.
    #[test]
    fn lines_marked_over_the_coverage_span_equal_the_whole_row_marked() {
        #[cfg(target_arch = "x86_64")]
        let simds = [None, pulp::x86::V3::try_new()];
        #[cfg(not(target_arch = "x86_64"))]
        let simds: [Option<row::Simd>; 1] = [None];
        let ground = [3u16, 4u16, 5u16];
        let mut next = lcg(0x005E_A50F_u64);
        for n in [1usize, 15, 16, 17, 33, 208, 320] {
            for round in 0..60 {
                let ids: Vec<u16> = (0..n).map(|_| next(8) as u16).collect();
                let (a, b) = if round % 5 == 0 {
                    (0, 0)
                } else {
                    let a = next(n as u64) as usize;
                    (a, a + 1 + next((n - a) as u64) as usize)
                };
                let mut cov = vec![0u8; n];
                for (u, c) in cov.iter_mut().enumerate().take(b).skip(a) {
                    // the span's ends always covered (as the coverage's span is tight)
                    *c = if u == a || u + 1 == b {
                        [255, 1, 128][next(3) as usize]
                    } else {
                        [0, 255, 1, 128, 254][next(5) as usize]
                    };
                }
                for simd in simds {
                    let mut want = vec![u16::MAX; n];
                    mark_lines(&ids, &cov, &mut want, ground, simd);
                    let mut rid = vec![u16::MAX; n];
                    let got = marked_row(&ids, &cov, (a, b), &mut rid, ground, simd);
                    assert_eq!(got, &want[..], "{n} pixels, span {a}..{b}, {simd:?}");
                }
            }
        }
    }

    /// A blurred row keeps the interiors of its constant runs (where every tap of the
    /// kernel lies in the run, or beyond the row's edge) and blurs the rest.
    #[test]
    fn blurred_runs_keep_only_what_the_kernel_cannot_change() {
        let kern = light::BoxKernel::new(4.2).unwrap(); // taps −2 ..= 2
        assert_eq!((kern.lo, kern.hi), (-2, 2));
        let (k1, k2, k3) = (Some([0.1f32; 3]), Some([0.2f32; 3]), Some([0.3f32; 3]));
        let runs = [(0, 50, k1), (50, 53, k2), (53, 100, None), (100, 208, k3)];
        let mut out = Vec::new();
        blurred_runs(&runs, &kern, 208, &mut out);
        // run 2 (narrower than the kernel) and run 3 (lit per pixel) are blurred whole,
        // with the edges of runs 1 and 4: one blurred piece
        assert_eq!(out, vec![(0, 48, k1), (48, 102, None), (102, 208, k3)]);
        // a run narrower than the kernel is blurred whole; a whole-row run is kept
        blurred_runs(&[(0, 208, k1)], &kern, 208, &mut out);
        assert_eq!(out, vec![(0, 208, k1)]);
    }

    /// The renderer's row conversion is a rewrite of `ColourSpace::from_rgb` for speed: it
    /// must agree with it to within one code value over the whole (sampled) colour cube.
    #[test]
    fn row_conversion_matches_from_rgb() {
        let steps: Vec<f32> = (0..=32).map(|i| i as f32 / 32.0).collect();
        for cs in [ColourSpace::YCbCr, ColourSpace::Yuv] {
            let mut worst = 0;
            for &r in &steps {
                for &g in &steps {
                    let b: Vec<f32> = steps.clone();
                    let rr = vec![r; b.len()];
                    let gg = vec![g; b.len()];
                    let mut out = vec![0u8; 3 * b.len()];
                    let mut packed = vec![0u32; b.len()];
                    convert_row(cs, &rr, &gg, &b, &mut packed, &mut out, None);
                    for (i, &bb) in b.iter().enumerate() {
                        let want = cs.from_rgb(r, g, bb);
                        for c in 0..3 {
                            worst =
                                worst.max((i32::from(out[3 * i + c]) - i32::from(want[c])).abs());
                        }
                    }
                }
            }
            assert!(worst <= 1, "{cs:?}: worst difference {worst}");
        }
    }
}
