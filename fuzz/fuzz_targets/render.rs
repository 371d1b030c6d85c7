//! The renderer: any robot pose on the carpet and head angles within the robot's range,
//! decoded from the fuzzer's bytes (never a non-finite value), render a frame without a
//! panic.
#![no_main]

use camera::SensorControls;
use render::{FrameEffects, Renderer, Scene};
use camera::{CameraModel, CameraPreset, Frame, HeadJoints};
use field::{FieldMap, Pose2, RobotSpec};
use libfuzzer_sys::fuzz_target;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;

/// A fraction in [0, 1] from 4 bytes.
fn unit(b: &[u8]) -> f64 {
    f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])) / f64::from(u32::MAX)
}

fuzz_target!(|data: &[u8]| {
    if data.len() < 29 {
        return;
    }
    let field = FieldMap::preset(FieldMap::PRESETS[data[0] as usize % 3]).unwrap();
    let spec = RobotSpec::preset(fieldsim::scenario::default_robot(&field.name)).unwrap();
    let cam = CameraPreset::preset(&spec.camera).unwrap();
    let half = field.carpet_half_extent();
    let f = |i: usize| unit(&data[1 + 4 * i..5 + 4 * i]);
    let lerp = |r: [f64; 2], t: f64| r[0] + (r[1] - r[0]) * t;
    let pose = Pose2::new(
        (2.0 * f(0) - 1.0) * half.x,
        (2.0 * f(1) - 1.0) * half.y,
        (2.0 * f(2) - 1.0) * std::f64::consts::PI,
    );
    let joints = HeadJoints {
        yaw_rad: lerp(spec.head_yaw_range_rad, f(3)),
        pitch_rad: lerp(spec.head_pitch_range_rad, f(4)),
    };
    let effects = FrameEffects {
        head_yaw_rate_rps: (2.0 * f(5) - 1.0) * 10.0,
        extra_blur_px: f(6) * 100.0,
        ..FrameEffects::default()
    };
    assert!(pose.x.is_finite() && pose.y.is_finite() && pose.theta.is_finite());
    let mut model = CameraModel::for_robot(&cam, &spec);
    model.set_pose(joints, 0.0);
    let mut renderer = Renderer::new(cam.width, cam.height);
    let mut frame = Frame::new(cam.width, cam.height, cam.colour_space);
    let seed = u64::from(data[0]);
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(seed, "fuzz-render"));
    let scene = Scene::of_field(&field);
    renderer.render(
        &scene,
        &model,
        &pose,
        &SensorControls::default(),
        &effects,
        &mut rng,
        &mut frame,
    );
});
