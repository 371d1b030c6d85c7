//! Shared helpers for the renderer's integration tests: standard setups, one-call
//! rendering, YCbCr statistics, and a PNG dump for looking at frames
//! (set `FIELDSIM_DUMP_DIR=/tmp/...` to write them).
#![allow(dead_code)]

use camera::SensorControls;
use camera::{CameraModel, CameraPreset, Frame, HeadJoints};
use field::{FieldMap, Pose2, RobotSpec};
use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use render::Clutter;
use render::{FrameEffects, Lighting, Renderer, Scene, SceneRobot};

/// A camera of a robot preset with its default camera preset.
pub struct Rig {
    pub field: FieldMap,
    pub camera: CameraModel,
    pub preset: CameraPreset,
    pub renderer: Renderer,
}

impl Rig {
    pub fn new(field: FieldMap, robot: &str) -> Rig {
        let spec = RobotSpec::preset(robot).unwrap();
        let preset = CameraPreset::preset(&spec.camera).unwrap();
        let camera = CameraModel::for_robot(&preset, &spec);
        let renderer = Renderer::new(preset.width, preset.height);
        Rig {
            field,
            camera,
            preset,
            renderer,
        }
    }

    pub fn aibo() -> Rig {
        Rig::new(FieldMap::four_legged_2007(), "aibo-ers7")
    }

    pub fn head(&mut self, yaw: f64, pitch: f64) {
        self.camera.set_pose(
            HeadJoints {
                yaw_rad: yaw,
                pitch_rad: pitch,
            },
            0.0,
        );
    }

    pub fn frame(&self) -> Frame {
        Frame::new(
            self.preset.width,
            self.preset.height,
            self.preset.colour_space,
        )
    }

    /// Renders with everything given explicitly.
    #[allow(clippy::too_many_arguments)]
    pub fn render_full(
        &mut self,
        pose: Pose2,
        robots: &[SceneRobot],
        ball: Option<DVec3>,
        occluders: &[Clutter],
        lighting: Lighting,
        sensor: SensorControls,
        effects: FrameEffects,
        seed: u64,
    ) -> Frame {
        let scene = Scene {
            robots,
            ball,
            occluders,
            lighting,
            ..Scene::of_field(&self.field)
        };
        let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(seed, "test-render"));
        let mut out = self.frame();
        self.renderer.render(
            &scene,
            &self.camera,
            &pose,
            &sensor,
            &effects,
            &mut rng,
            &mut out,
        );
        out
    }

    /// Renders with nominal light and sensor, no effects.
    pub fn render(&mut self, pose: Pose2, robots: &[SceneRobot], ball: Option<DVec3>) -> Frame {
        self.render_full(
            pose,
            robots,
            ball,
            &[],
            Lighting::default(),
            SensorControls::default(),
            FrameEffects::default(),
            1,
        )
    }

    pub fn render_lit(&mut self, pose: Pose2, lighting: Lighting, sensor: SensorControls) -> Frame {
        self.render_full(
            pose,
            &[],
            None,
            &[],
            lighting,
            sensor,
            FrameEffects::default(),
            1,
        )
    }
}

/// Mean and standard deviation of channel `ch` over a rectangle of pixels.
pub fn stats(f: &Frame, x0: u32, y0: u32, x1: u32, y1: u32, ch: usize) -> (f64, f64) {
    let mut s = 0.0;
    let mut s2 = 0.0;
    let mut n = 0.0;
    for y in y0..y1 {
        for x in x0..x1 {
            let v = f64::from(f.pixel(x, y)[ch]);
            s += v;
            s2 += v * v;
            n += 1.0;
        }
    }
    let m = s / n;
    (m, (s2 / n - m * m).max(0.0).sqrt())
}

/// Writes a frame as an RGB PNG into `$FIELDSIM_DUMP_DIR/<name>.png` if that variable is
/// set; otherwise does nothing.
pub fn dump_png(f: &Frame, name: &str) {
    dump_rgb(&f.to_rgb8(), f.width, f.height, name);
}

/// Writes RGB8 data as a PNG (see [`dump_png`]).
pub fn dump_rgb(rgb: &[u8], width: u32, height: u32, name: &str) {
    let Ok(dir) = std::env::var("FIELDSIM_DUMP_DIR") else {
        return;
    };
    std::fs::create_dir_all(&dir).unwrap();
    let path = std::path::Path::new(&dir).join(format!("{name}.png"));
    let file = std::fs::File::create(path).unwrap();
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    enc.write_header().unwrap().write_image_data(rgb).unwrap();
}
