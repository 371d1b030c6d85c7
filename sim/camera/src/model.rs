//! The camera model: intrinsics, mounting, head joints, body pitch; projection and the
//! horizon. Pure geometry in `f64`, trigonometry through `libm`.

use crate::preset::CameraPreset;
use field::{Pose2, RobotSpec};
use glam::{DMat3, DVec2, DVec3};
use serde::{Deserialize, Serialize};

/// Points closer than this in front of the camera (metres along the optical axis) are not
/// projected: the near plane.
pub const NEAR_PLANE_M: f64 = 0.01;

/// Pinhole intrinsics derived from a preset's resolution and field of view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Intrinsics {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Focal length in pixels along u.
    pub fx: f64,
    /// Focal length in pixels along v.
    pub fy: f64,
    /// Principal point u (pixel edges are integers, so the centre is `width / 2`).
    pub cx: f64,
    /// Principal point v.
    pub cy: f64,
}

impl Intrinsics {
    /// Intrinsics of a preset: `fx = (w/2) / tan(hfov/2)`, principal point at the centre.
    pub fn from_preset(p: &CameraPreset) -> Intrinsics {
        let w = f64::from(p.width);
        let h = f64::from(p.height);
        Intrinsics {
            width: p.width,
            height: p.height,
            fx: (w / 2.0) / libm::tan(p.hfov_deg.to_radians() / 2.0),
            fy: (h / 2.0) / libm::tan(p.vfov_deg.to_radians() / 2.0),
            cx: w / 2.0,
            cy: h / 2.0,
        }
    }

    /// True when a pixel position lies inside the image.
    pub fn contains(&self, px: DVec2) -> bool {
        px.x >= 0.0 && px.y >= 0.0 && px.x < f64::from(self.width) && px.y < f64::from(self.height)
    }
}

/// Where the camera sits on the robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mount {
    /// Height of the head's pitch axis above the ground (yaw axis through the robot's
    /// centre), metres.
    pub pitch_axis_height_m: f64,
    /// Camera forward of the pitch axis, metres.
    pub camera_forward_m: f64,
    /// Camera above the pitch axis, metres.
    pub camera_above_m: f64,
    /// Fixed downward tilt of the camera in the head, radians.
    pub camera_tilt_rad: f64,
}

impl Mount {
    /// The mount of a robot preset: camera at `camera_height_m` with the head level.
    pub fn from_robot(r: &RobotSpec) -> Mount {
        Mount {
            pitch_axis_height_m: r.camera_height_m - r.camera_above_pitch_axis_m,
            camera_forward_m: r.camera_forward_m,
            camera_above_m: r.camera_above_pitch_axis_m,
            camera_tilt_rad: r.camera_tilt_rad,
        }
    }
}

/// Head joint angles.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct HeadJoints {
    /// Yaw, radians, counter-clockwise (positive = looking left).
    pub yaw_rad: f64,
    /// Pitch, radians, positive = looking down.
    pub pitch_rad: f64,
}

/// The horizon line in the image: where the ground plane's points at infinity project.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Horizon {
    /// v of the horizon at u = 0.
    pub v_left: f64,
    /// v of the horizon at u = width.
    pub v_right: f64,
}

impl Horizon {
    /// v of the horizon at column u.
    pub fn v_at(&self, u: f64, width: f64) -> f64 {
        self.v_left + (self.v_right - self.v_left) * (u / width)
    }
}

/// A calibrated camera on a robot with its current head joints and body pitch.
///
/// The extrinsics (camera in the robot frame) are recomputed whenever the joints change.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraModel {
    intrinsics: Intrinsics,
    mount: Mount,
    joints: HeadJoints,
    body_pitch_rad: f64,
    /// Rotation camera-head axes (x fwd, y left, z up) → robot frame.
    rot: DMat3,
    /// Camera centre in the robot frame.
    pos: DVec3,
}

/// Rotation about z.
fn rot_z(a: f64) -> DMat3 {
    let (s, c) = (libm::sin(a), libm::cos(a));
    DMat3::from_cols(
        DVec3::new(c, s, 0.0),
        DVec3::new(-s, c, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
    )
}

/// Rotation about y by `a`, positive tipping +x downwards (towards −z).
fn rot_y_down(a: f64) -> DMat3 {
    let (s, c) = (libm::sin(a), libm::cos(a));
    DMat3::from_cols(
        DVec3::new(c, 0.0, -s),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(s, 0.0, c),
    )
}

/// Optical frame (x right, y down, z forward) → head axes (x fwd, y left, z up).
#[inline]
fn optical_to_axes(d: DVec3) -> DVec3 {
    DVec3::new(d.z, -d.x, -d.y)
}

/// Head axes → optical frame.
#[inline]
fn axes_to_optical(d: DVec3) -> DVec3 {
    DVec3::new(-d.y, -d.z, d.x)
}

impl CameraModel {
    /// A camera with the given intrinsics and mount, head level, body upright.
    pub fn new(intrinsics: Intrinsics, mount: Mount) -> CameraModel {
        let mut m = CameraModel {
            intrinsics,
            mount,
            joints: HeadJoints::default(),
            body_pitch_rad: 0.0,
            rot: DMat3::IDENTITY,
            pos: DVec3::ZERO,
        };
        m.update_extrinsics();
        m
    }

    /// The camera of a robot preset with a camera preset.
    pub fn for_robot(camera: &CameraPreset, robot: &RobotSpec) -> CameraModel {
        CameraModel::new(Intrinsics::from_preset(camera), Mount::from_robot(robot))
    }

    /// Sets head joints and body pitch (radians, positive = leaning forward).
    pub fn set_pose(&mut self, joints: HeadJoints, body_pitch_rad: f64) {
        self.joints = joints;
        self.body_pitch_rad = body_pitch_rad;
        self.update_extrinsics();
    }

    fn update_extrinsics(&mut self) {
        let body = rot_y_down(self.body_pitch_rad);
        let yaw = rot_z(self.joints.yaw_rad);
        let pitch = rot_y_down(self.joints.pitch_rad);
        let tilt = rot_y_down(self.mount.camera_tilt_rad);
        let head = body * yaw * pitch;
        self.rot = head * tilt;
        let axis = body * DVec3::new(0.0, 0.0, self.mount.pitch_axis_height_m);
        self.pos =
            axis + head * DVec3::new(self.mount.camera_forward_m, 0.0, self.mount.camera_above_m);
    }

    /// Intrinsics.
    pub fn intrinsics(&self) -> &Intrinsics {
        &self.intrinsics
    }

    /// Mount.
    pub fn mount(&self) -> &Mount {
        &self.mount
    }

    /// Current head joints.
    pub fn joints(&self) -> HeadJoints {
        self.joints
    }

    /// Current body pitch, radians.
    pub fn body_pitch_rad(&self) -> f64 {
        self.body_pitch_rad
    }

    /// Camera centre in the robot frame, metres.
    pub fn position_in_robot(&self) -> DVec3 {
        self.pos
    }

    /// Rotation whose columns are the camera's forward, left and up axes in the robot frame.
    pub fn rotation_in_robot(&self) -> DMat3 {
        self.rot
    }

    /// The camera's tilt below the horizontal, radians (positive = looking down): the γ
    /// that the GA detector's derived-β option uses.
    pub fn tilt_rad(&self) -> f64 {
        let fwd = self.rot.x_axis;
        -libm::atan2(fwd.z, (fwd.x * fwd.x + fwd.y * fwd.y).sqrt())
    }

    /// A robot-frame point in the optical frame (x right, y down, z forward).
    #[inline]
    pub fn robot_to_optical(&self, p: DVec3) -> DVec3 {
        axes_to_optical(self.rot.transpose() * (p - self.pos))
    }

    /// A point in the optical frame to its pixel, or `None` behind the near plane.
    /// The pixel may lie outside the image; use [`Intrinsics::contains`].
    #[inline]
    pub fn project_optical(&self, c: DVec3) -> Option<DVec2> {
        if c.z < NEAR_PLANE_M {
            return None;
        }
        let k = &self.intrinsics;
        Some(DVec2::new(k.cx + k.fx * c.x / c.z, k.cy + k.fy * c.y / c.z))
    }

    /// A robot-frame point to its pixel, or `None` behind the near plane.
    #[inline]
    pub fn project_robot(&self, p: DVec3) -> Option<DVec2> {
        self.project_optical(self.robot_to_optical(p))
    }

    /// A field-frame point to its pixel for a robot at `robot`.
    pub fn project_world(&self, robot: &Pose2, p: DVec3) -> Option<DVec2> {
        let local = robot.inverse_transform_point(p.truncate());
        self.project_robot(local.extend(p.z))
    }

    /// Unit viewing ray of a pixel, in the robot frame.
    pub fn pixel_ray(&self, px: DVec2) -> DVec3 {
        let k = &self.intrinsics;
        let d = DVec3::new((px.x - k.cx) / k.fx, (px.y - k.cy) / k.fy, 1.0);
        (self.rot * optical_to_axes(d)).normalize()
    }

    /// Where a pixel's ray meets the ground (z = 0), in the robot frame; `None` when the
    /// ray points at or above the horizon.
    pub fn pixel_to_ground(&self, px: DVec2) -> Option<DVec2> {
        self.pixel_to_plane(px, 0.0)
    }

    /// Where a pixel's ray meets the horizontal plane at height `z_m`, robot frame.
    pub fn pixel_to_plane(&self, px: DVec2, z_m: f64) -> Option<DVec2> {
        let d = self.pixel_ray(px);
        let dz = z_m - self.pos.z;
        if d.z.abs() < 1e-12 || dz / d.z <= 0.0 {
            return None;
        }
        let t = dz / d.z;
        Some((self.pos + d * t).truncate())
    }

    /// The horizon line, or `None` when the camera looks straight up or down.
    pub fn horizon(&self) -> Option<Horizon> {
        // ray direction d = rot · (1, −(u−cx)/fx, −(v−cy)/fy); horizon where d.z = 0.
        let k = &self.intrinsics;
        let r = self.rot.row(2); // z components of the forward, left, up axes
        if r.z.abs() < 1e-12 {
            return None;
        }
        let v_at = |u: f64| k.cy + k.fy * (r.x - r.y * (u - k.cx) / k.fx) / r.z;
        Some(Horizon {
            v_left: v_at(0.0),
            v_right: v_at(f64::from(k.width)),
        })
    }

    /// Camera pose in the field frame for a robot at `robot`: (rotation of the camera's
    /// forward/left/up axes, centre).
    pub fn world_extrinsics(&self, robot: &Pose2) -> (DMat3, DVec3) {
        let rz = rot_z(robot.theta);
        (
            rz * self.rot,
            DVec3::new(robot.x, robot.y, 0.0) + rz * self.pos,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn aibo() -> CameraModel {
        let cam = CameraPreset::preset("aibo-ers7").unwrap();
        CameraModel::for_robot(&cam, &RobotSpec::aibo_ers7())
    }

    #[test]
    fn point_on_the_optical_axis_lands_on_the_principal_point() {
        let m = aibo();
        let p = m.position_in_robot() + DVec3::new(2.0, 0.0, 0.0);
        let px = m.project_robot(p).unwrap();
        assert!(
            (px.x - 104.0).abs() < 1e-9 && (px.y - 80.0).abs() < 1e-9,
            "{px}"
        );
    }

    #[test]
    fn point_at_the_edge_of_the_fov_lands_on_the_image_edge() {
        let m = aibo();
        let half = (56.9f64 / 2.0).to_radians();
        // left of the axis by the half field of view: u = 0
        let p = m.position_in_robot() + DVec3::new(1.0, libm::tan(half), 0.0);
        let px = m.project_robot(p).unwrap();
        assert!(px.x.abs() < 1e-9, "{px}");
    }

    #[test]
    fn points_behind_the_camera_are_rejected() {
        let m = aibo();
        assert!(m.project_robot(DVec3::new(-1.0, 0.0, 0.2)).is_none());
        assert!(m.project_robot(m.position_in_robot()).is_none());
    }

    #[test]
    fn horizon_is_the_centre_row_when_level_and_moves_up_when_looking_down() {
        let mut m = aibo();
        let h = m.horizon().unwrap();
        assert!((h.v_left - 80.0).abs() < 1e-9 && (h.v_right - 80.0).abs() < 1e-9);
        m.set_pose(
            HeadJoints {
                yaw_rad: 0.3,
                pitch_rad: 0.2,
            },
            0.0,
        );
        let h = m.horizon().unwrap();
        let expect = 80.0 - m.intrinsics().fy * libm::tan(0.2);
        assert!((h.v_left - expect).abs() < 1e-6, "{h:?} {expect}");
        // a point far away on the ground projects onto the horizon
        let far = m.pixel_to_ground(DVec2::new(50.0, h.v_at(50.0, 208.0) + 0.01));
        assert!(far.unwrap().length() > 50.0);
        assert!(
            m.pixel_to_ground(DVec2::new(50.0, h.v_at(50.0, 208.0) - 1.0))
                .is_none()
        );
    }

    #[test]
    fn tilt_follows_pitch_and_body_pitch() {
        let mut m = aibo();
        m.set_pose(
            HeadJoints {
                yaw_rad: 0.5,
                pitch_rad: 0.3,
            },
            0.1,
        );
        assert!((m.tilt_rad() - 0.4).abs() < 0.02, "{}", m.tilt_rad());
    }

    proptest! {
        #[test]
        fn world_pixel_ground_round_trip(x in -2.0f64..2.0, y in -2.0f64..2.0, t in -3.0f64..3.0,
                                         yaw in -1.5f64..1.5, pitch in -0.2f64..1.2,
                                         gx in -3.0f64..3.0, gy in -3.0f64..3.0) {
            let mut m = aibo();
            m.set_pose(HeadJoints { yaw_rad: yaw, pitch_rad: pitch }, 0.0);
            let robot = Pose2::new(x, y, t);
            let g = DVec3::new(gx, gy, 0.0);
            if let Some(px) = m.project_world(&robot, g) {
                let back = m.pixel_to_ground(px).map(|p| robot.transform_point(p));
                prop_assert!(back.is_some());
                prop_assert!((back.unwrap() - g.truncate()).length() < 1e-6);
            }
        }
    }
}
