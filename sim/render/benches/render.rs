//! Render-time benchmarks on deterministic scenes: the design budget is ≤ 150 µs median
//! for one 208 × 160 frame on one core.

use camera::SensorControls;
use camera::{CameraModel, CameraPreset, Frame, HeadJoints};
use criterion::{Criterion, criterion_group, criterion_main};
use field::{FieldMap, Material, Pose2, RobotSpec};
use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use render::{FrameEffects, Lighting, Renderer, Scene, SceneRobot};
use std::hint::black_box;

struct Case {
    field: FieldMap,
    camera: CameraModel,
    renderer: Renderer,
    frame: Frame,
    pose: Pose2,
    robots: Vec<SceneRobot>,
    ball: DVec3,
    lighting: Lighting,
    effects: FrameEffects,
}

impl Case {
    fn new(field: FieldMap, robot: &str, pose: Pose2, head: HeadJoints, ball: DVec3) -> Case {
        let spec = RobotSpec::preset(robot).unwrap();
        let preset = CameraPreset::preset(&spec.camera).unwrap();
        let mut camera = CameraModel::for_robot(&preset, &spec);
        camera.set_pose(head, 0.0);
        let other = SceneRobot {
            pose: Pose2::new(pose.x + 1.0, pose.y + 0.2, 2.5),
            footprint: spec.footprint,
            height_m: spec.body_height_m,
            material: Material::RobotBody,
        };
        Case {
            field,
            camera,
            renderer: Renderer::new(preset.width, preset.height),
            frame: Frame::new(preset.width, preset.height, preset.colour_space),
            pose,
            robots: vec![other],
            ball,
            lighting: Lighting {
                gradient: 0.3,
                gradient_direction_rad: 0.7,
                ..Lighting::default()
            },
            effects: FrameEffects::default(),
        }
    }

    fn run(&mut self, rng: &mut ChaCha8Rng) {
        let scene = Scene {
            robots: &self.robots,
            ball: Some(self.ball),
            lighting: self.lighting,
            ..Scene::of_field(&self.field)
        };
        self.renderer.render(
            &scene,
            &self.camera,
            &self.pose,
            &SensorControls::default(),
            &self.effects,
            rng,
            &mut self.frame,
        );
        black_box(&self.frame);
    }
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(7, "bench-render"));
    // AIBO on the 2007 field: the sky-blue goal and the left beacon in view
    let mut aibo = Case::new(
        FieldMap::four_legged_2007(),
        "aibo-ers7",
        Pose2::new(-2.0, 0.8, 0.17),
        HeadJoints {
            yaw_rad: 0.0,
            pitch_rad: 0.15,
        },
        DVec3::new(-1.2, 0.6, 0.0425),
    );
    c.bench_function("render four-legged-2007 aibo 208x160", |b| {
        b.iter(|| aibo.run(&mut rng))
    });
    aibo.effects = FrameEffects {
        head_yaw_rate_rps: 2.0,
        extra_blur_px: 0.0,
        ..FrameEffects::default()
    };
    c.bench_function("render four-legged-2007 aibo 208x160 blurred", |b| {
        b.iter(|| aibo.run(&mut rng))
    });
    // the suite's common path: uniform light (every scenario but the window gradient),
    // the head sweeping (motion blur)
    aibo.lighting = Lighting::default();
    c.bench_function(
        "render four-legged-2007 aibo 208x160 uniform light blurred",
        |b| b.iter(|| aibo.run(&mut rng)),
    );
    // NAO on today's field at 320 × 240
    let mut nao = Case::new(
        FieldMap::spl_2020(),
        "nao-v3",
        Pose2::new(1.5, -1.0, 0.3),
        HeadJoints {
            yaw_rad: 0.2,
            pitch_rad: 0.25,
        },
        DVec3::new(2.3, -0.6, 0.05),
    );
    c.bench_function("render spl-2020 nao 320x240", |b| {
        b.iter(|| nao.run(&mut rng))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
