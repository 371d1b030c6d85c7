//! Frames from the real renderer for the vision tests (`mod common;` in each test file):
//! one robot's own camera at a pose, on an empty field or with other robots, under a given
//! light, with the test noise stream (seed 7 unless the shot names another, purpose
//! "vision-test") and, if asked, the motion blur of a turning head.
#![allow(dead_code)] // each test binary uses its own subset

use camera::{CameraModel, CameraPreset, Frame, HeadJoints, SensorControls};
use field::preset::FieldMap;
use field::{Params, Percepts, Pose2, RobotSpec};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use render::SceneRobot;
use render::{FrameEffects, Lighting, Renderer, Scene};
use vision::{Frontend, Scanlines};

/// What to render: everything but the field and the pose has a default.
pub struct Shot<'a> {
    /// Robot preset whose camera (and mount) takes the frame.
    pub robot: &'a str,
    /// Image size instead of the camera preset's (the spl-2020 scenarios use 320 × 240).
    pub size: Option<(u32, u32)>,
    /// Head joints.
    pub joints: HeadJoints,
    /// Illuminance relative to calibration.
    pub illuminance: f64,
    /// Other robots in the scene.
    pub robots: &'a [SceneRobot],
    /// Ball centre, world metres (none by default).
    pub ball: Option<glam::DVec3>,
    /// Run seed of the sensor-noise stream (7 by default).
    pub seed: u64,
    /// Head yaw rate during the exposure, rad/s (motion blur; 0 by default).
    pub head_yaw_rate_rps: f64,
}

impl Default for Shot<'_> {
    fn default() -> Self {
        Shot {
            robot: "aibo-ers7",
            size: None,
            joints: HeadJoints::default(),
            illuminance: 1.0,
            robots: &[],
            ball: None,
            seed: 7,
            head_yaw_rate_rps: 0.0,
        }
    }
}

/// Renders `shot` of `field` from `pose`: the frame and the camera model that took it.
pub fn render(field: &FieldMap, pose: &Pose2, shot: &Shot<'_>) -> (Frame, CameraModel) {
    let spec = RobotSpec::preset(shot.robot).unwrap();
    let mut preset = CameraPreset::preset(&spec.camera).unwrap();
    if let Some((w, h)) = shot.size {
        preset.width = w;
        preset.height = h;
    }
    let mut cam = CameraModel::for_robot(&preset, &spec);
    cam.set_pose(shot.joints, 0.0);
    let mut renderer = Renderer::new(preset.width, preset.height);
    let mut frame = Frame::new(preset.width, preset.height, preset.colour_space);
    let scene = Scene {
        robots: shot.robots,
        ball: shot.ball,
        lighting: Lighting {
            illuminance: shot.illuminance,
            ..Lighting::default()
        },
        ..Scene::of_field(field)
    };
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(shot.seed, "vision-test"));
    renderer.render(
        &scene,
        &cam,
        pose,
        &SensorControls::default(),
        &FrameEffects {
            head_yaw_rate_rps: shot.head_yaw_rate_rps,
            ..FrameEffects::default()
        },
        &mut rng,
        &mut frame,
    );
    (frame, cam)
}

/// The AIBO on the four-legged field with the head level: its camera, a renderer and a
/// frame of the camera's size, for tests that render many frames from one camera.
pub struct AiboRig {
    /// The four-legged 2007 field.
    pub field: FieldMap,
    /// The AIBO's camera, head level.
    pub cam: CameraModel,
    /// Half the camera's horizontal field of view, rad.
    pub half_fov: f64,
    /// A renderer of the camera's size.
    pub renderer: Renderer,
    /// A frame of the camera's size and colour space.
    pub frame: Frame,
}

impl AiboRig {
    /// The rig with the AIBO ERS-7's presets.
    pub fn new() -> AiboRig {
        let field = FieldMap::four_legged_2007();
        let robot = RobotSpec::preset("aibo-ers7").unwrap();
        let preset = CameraPreset::preset("aibo-ers7").unwrap();
        let mut cam = CameraModel::for_robot(&preset, &robot);
        cam.set_pose(HeadJoints::default(), 0.0);
        AiboRig {
            field,
            cam,
            half_fov: preset.hfov_deg.to_radians() / 2.0,
            renderer: Renderer::new(preset.width, preset.height),
            frame: Frame::new(preset.width, preset.height, preset.colour_space),
        }
    }
}

impl AiboRig {
    /// Runs `frames` frames from `pose` under `lighting` and `effects` through `fe` and
    /// `scanlines` (the camera honouring the front end's exposure requests one frame late,
    /// as the world does), the image noise from `rng`; returns the last frame's percepts.
    pub fn settle(
        &mut self,
        lighting: Lighting,
        effects: &FrameEffects,
        pose: Pose2,
        rng: &mut ChaCha8Rng,
        fe: &mut Frontend,
        frames: usize,
    ) -> Percepts {
        let scene = Scene {
            lighting,
            ..Scene::of_field(&self.field)
        };
        let mut det = Scanlines::new(&self.field, &Params::new()).unwrap();
        let mut out = Percepts::default();
        let mut sensor = SensorControls::default();
        let mut pending: Option<SensorControls> = None;
        for _ in 0..frames {
            self.renderer.render(
                &scene,
                &self.cam,
                &pose,
                &sensor,
                effects,
                rng,
                &mut self.frame,
            );
            let cam = self.cam;
            let req = fe.run(&self.frame, &sensor, &mut out, |seg, out| {
                det.detect_segmented(seg, &cam, out)
            });
            if let Some(p) = pending.take() {
                sensor = p;
            }
            pending = req.or(pending);
        }
        out
    }
}
