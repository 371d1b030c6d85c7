//! The messages of Foxglove's JSON schemas that recordings use, as serde types, and the
//! schemas themselves (`schemas/`, copied unchanged from Foxglove's schema repository,
//! MIT licence in `schemas/LICENSE`), plus the one schema of fieldsim's own (the errors).
//!
//! Field names and meanings are Foxglove's; byte fields are base64 text, as the JSON
//! encoding of those schemas wants them. Lengths are metres, angles radians (quaternions),
//! times nanoseconds of simulated time split into `sec` and `nsec`.

use field::{Material, Pose2};
use serde::Serialize;

/// Schema name, JSON Schema text.
pub type SchemaText = (&'static str, &'static str);

/// `foxglove.RawImage`.
pub const RAW_IMAGE: SchemaText = ("foxglove.RawImage", include_str!("schemas/RawImage.json"));
/// `foxglove.PoseInFrame`.
pub const POSE_IN_FRAME: SchemaText = (
    "foxglove.PoseInFrame",
    include_str!("schemas/PoseInFrame.json"),
);
/// `foxglove.FrameTransform`.
pub const FRAME_TRANSFORM: SchemaText = (
    "foxglove.FrameTransform",
    include_str!("schemas/FrameTransform.json"),
);
/// `foxglove.Log`.
pub const LOG: SchemaText = ("foxglove.Log", include_str!("schemas/Log.json"));
/// `foxglove.PointCloud`.
pub const POINT_CLOUD: SchemaText = (
    "foxglove.PointCloud",
    include_str!("schemas/PointCloud.json"),
);
/// `foxglove.SceneUpdate`.
pub const SCENE_UPDATE: SchemaText = (
    "foxglove.SceneUpdate",
    include_str!("schemas/SceneUpdate.json"),
);
/// fieldsim's own: a localizer's errors against ground truth at one frame.
pub const LOCALIZATION_ERROR: SchemaText = (
    "fieldsim.LocalizationError",
    r#"{
  "title": "fieldsim.LocalizationError",
  "description": "A localizer's errors against ground truth at one frame (as in frames.csv)",
  "type": "object",
  "properties": {
    "timestamp": {
      "type": "object",
      "title": "time",
      "properties": {
        "sec": { "type": "integer", "minimum": 0 },
        "nsec": { "type": "integer", "minimum": 0, "maximum": 999999999 }
      }
    },
    "pos_err_m": { "type": "number", "description": "distance from the estimate to the true position, m" },
    "theta_err_deg": { "type": "number", "description": "absolute heading error, degrees" },
    "mirror_err_m": { "type": "number", "description": "distance from the estimate to the 180-degree mirrored true position, m" },
    "confidence": { "type": "number", "description": "the localizer's own confidence in [0, 1]" }
  }
}
"#,
);

/// A time stamp.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Time {
    /// Whole seconds.
    pub sec: u64,
    /// Nanoseconds within the second.
    pub nsec: u32,
}

impl Time {
    /// From nanoseconds.
    pub fn from_ns(ns: u64) -> Time {
        Time {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A duration (0: forever).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i64,
    /// Nanoseconds.
    pub nsec: u32,
}

/// Zero: an entity stays until it is replaced.
pub const FOREVER: Duration = Duration { sec: 0, nsec: 0 };

/// `foxglove.Vector3`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// `foxglove.Quaternion`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Quaternion {
    /// A rotation by `theta` about z.
    pub fn yaw(theta: f64) -> Quaternion {
        let (s, c) = libm::sincos(0.5 * theta);
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// No rotation.
    pub const IDENTITY: Quaternion = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 1.0,
    };
}

/// `foxglove.Pose`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Pose {
    /// Position.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

impl Pose {
    /// A field pose at height `z`.
    pub fn of(p: &Pose2, z: f64) -> Pose {
        Pose {
            position: Vector3 { x: p.x, y: p.y, z },
            orientation: Quaternion::yaw(p.theta),
        }
    }

    /// A point at `(x, y, z)` with orientation `q`.
    pub fn at(x: f64, y: f64, z: f64, q: Quaternion) -> Pose {
        Pose {
            position: Vector3 { x, y, z },
            orientation: q,
        }
    }
}

/// `foxglove.Color`, components in `[0, 1]`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Opacity.
    pub a: f64,
}

impl Color {
    /// The display colour of a material, with opacity `a`.
    pub fn of(m: Material, a: f64) -> Color {
        let [r, g, b] = m.albedo();
        Color {
            r: r as f64,
            g: g as f64,
            b: b as f64,
            a,
        }
    }

    /// An RGBA colour.
    pub const fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
        Color { r, g, b, a }
    }
}

/// `foxglove.RawImage`.
#[derive(Debug, Serialize)]
pub struct RawImage<'a> {
    /// Capture time.
    pub timestamp: Time,
    /// The camera's frame.
    pub frame_id: &'a str,
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// `rgb8`.
    pub encoding: &'a str,
    /// Bytes per row.
    pub step: u32,
    /// The pixels, base64.
    pub data: &'a str,
}

/// `foxglove.PoseInFrame`.
#[derive(Debug, Serialize)]
pub struct PoseInFrame<'a> {
    /// Time.
    pub timestamp: Time,
    /// Reference frame.
    pub frame_id: &'a str,
    /// The pose.
    pub pose: Pose,
}

/// `foxglove.FrameTransform`.
#[derive(Debug, Serialize)]
pub struct FrameTransform<'a> {
    /// Time.
    pub timestamp: Time,
    /// Parent frame.
    pub parent_frame_id: &'a str,
    /// Child frame.
    pub child_frame_id: &'a str,
    /// Child origin in the parent frame.
    pub translation: Vector3,
    /// Child orientation in the parent frame.
    pub rotation: Quaternion,
}

/// `foxglove.Log`.
#[derive(Debug, Serialize)]
pub struct Log<'a> {
    /// Time.
    pub timestamp: Time,
    /// 2 = INFO.
    pub level: u8,
    /// The message.
    pub message: &'a str,
    /// Source name.
    pub name: &'a str,
    /// Source file.
    pub file: &'a str,
    /// Source line.
    pub line: u32,
}

/// `foxglove.PackedElementField`.
#[derive(Debug, Serialize)]
pub struct PackedField {
    /// Field name.
    pub name: &'static str,
    /// Byte offset in a point.
    pub offset: u32,
    /// 7 = FLOAT32.
    #[serde(rename = "type")]
    pub kind: u8,
}

/// `foxglove.PointCloud`.
#[derive(Debug, Serialize)]
pub struct PointCloud<'a> {
    /// Time.
    pub timestamp: Time,
    /// Reference frame.
    pub frame_id: &'a str,
    /// Origin of the cloud in the frame.
    pub pose: Pose,
    /// Bytes per point.
    pub point_stride: u32,
    /// The fields of a point.
    pub fields: &'a [PackedField],
    /// The points, base64.
    pub data: &'a str,
}

/// `foxglove.SceneUpdate` (no deletions: entities are replaced by id).
#[derive(Debug, Serialize)]
pub struct SceneUpdate<'a> {
    /// Deletions (none).
    pub deletions: [(); 0],
    /// Entities.
    pub entities: &'a [SceneEntity<'a>],
}

/// `foxglove.KeyValuePair`.
#[derive(Debug, Serialize)]
pub struct KeyValue<'a> {
    /// Key.
    pub key: &'a str,
    /// Value.
    pub value: String,
}

/// `foxglove.SceneEntity`.
#[derive(Debug, Serialize)]
pub struct SceneEntity<'a> {
    /// Time.
    pub timestamp: Time,
    /// Reference frame.
    pub frame_id: &'a str,
    /// Identifier (an entity with the same id replaces this one).
    pub id: &'a str,
    /// How long it stays (0: until replaced).
    pub lifetime: Duration,
    /// Whether it moves with its frame.
    pub frame_locked: bool,
    /// Key-value pairs.
    pub metadata: Vec<KeyValue<'a>>,
    /// Arrows.
    pub arrows: Vec<Arrow>,
    /// Cubes.
    pub cubes: Vec<Solid>,
    /// Spheres.
    pub spheres: Vec<Solid>,
    /// Cylinders.
    pub cylinders: Vec<Cylinder>,
    /// Lines.
    pub lines: Vec<Line>,
    /// Triangles (none).
    pub triangles: [(); 0],
    /// Texts.
    pub texts: Vec<Text>,
    /// Models (none).
    pub models: [(); 0],
}

impl<'a> SceneEntity<'a> {
    /// An empty entity `id` in `frame_id` at `timestamp`, locked to its frame, staying
    /// until it is replaced.
    pub fn new(timestamp: Time, frame_id: &'a str, id: &'a str) -> SceneEntity<'a> {
        SceneEntity {
            timestamp,
            frame_id,
            id,
            lifetime: FOREVER,
            frame_locked: true,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: [],
            texts: Vec::new(),
            models: [],
        }
    }
}

/// `foxglove.ArrowPrimitive`.
#[derive(Debug, Serialize)]
pub struct Arrow {
    /// Tail and direction (+x).
    pub pose: Pose,
    /// Shaft length.
    pub shaft_length: f64,
    /// Shaft diameter.
    pub shaft_diameter: f64,
    /// Head length.
    pub head_length: f64,
    /// Head diameter.
    pub head_diameter: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CubePrimitive` and `foxglove.SpherePrimitive`.
#[derive(Debug, Serialize)]
pub struct Solid {
    /// Centre.
    pub pose: Pose,
    /// Size along each axis.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// `foxglove.CylinderPrimitive`.
#[derive(Debug, Serialize)]
pub struct Cylinder {
    /// Centre.
    pub pose: Pose,
    /// Bounding box.
    pub size: Vector3,
    /// Bottom diameter scale.
    pub bottom_scale: f64,
    /// Top diameter scale.
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// `foxglove.LinePrimitive`.
#[derive(Debug, Serialize)]
pub struct Line {
    /// 0 strip, 1 loop, 2 list.
    #[serde(rename = "type")]
    pub kind: u8,
    /// Origin of the points.
    pub pose: Pose,
    /// Thickness, metres.
    pub thickness: f64,
    /// Whether the thickness is in pixels.
    pub scale_invariant: bool,
    /// Points.
    pub points: Vec<Vector3>,
    /// Colour.
    pub color: Color,
    /// Per-point colours (none).
    pub colors: [(); 0],
    /// Indices (none: all points in order).
    pub indices: [(); 0],
}

/// `foxglove.TextPrimitive`.
#[derive(Debug, Serialize)]
pub struct Text {
    /// Position.
    pub pose: Pose,
    /// Faces the viewer.
    pub billboard: bool,
    /// Size.
    pub font_size: f64,
    /// Whether the size is in pixels.
    pub scale_invariant: bool,
    /// Colour.
    pub color: Color,
    /// The text.
    pub text: String,
}

/// fieldsim.LocalizationError.
#[derive(Debug, Serialize)]
pub struct LocalizationError {
    /// Time.
    pub timestamp: Time,
    /// Position error, m.
    pub pos_err_m: f64,
    /// Heading error, degrees.
    pub theta_err_deg: f64,
    /// Distance to the mirrored truth, m.
    pub mirror_err_m: f64,
    /// The localizer's confidence.
    pub confidence: f64,
}
