//! Renders the render bench's frames in a loop, for instruction counts under callgrind
//! (`valgrind --tool=callgrind target/release/examples/profile_render aibo 200`) or for a
//! profiler. Cases: `aibo` (208 × 160), `aibo-blur` (the same with the head turning at
//! 2 rad/s), `aibo-flat` and `aibo-flat-blur` (the same under uniform light, as in every
//! suite scenario but one), `nao` (320 × 240 on spl-2020). Prints a checksum of the last
//! frame and one of all frames, so that two builds can be compared for identical output,
//! and the median and minimum wall time per frame (`scripts/measure_speed.sh`).

use camera::SensorControls;
use camera::{CameraModel, CameraPreset, Frame, HeadJoints};
use field::{FieldMap, Material, Pose2, RobotSpec};
use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use render::{FrameEffects, Lighting, Renderer, Scene, SceneRobot};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let case = args.get(1).map_or("aibo", String::as_str);
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200);
    let (field, robot, pose, head, ball, yaw_rate) = match case {
        "aibo" | "aibo-blur" | "aibo-flat" | "aibo-flat-blur" => (
            FieldMap::four_legged_2007(),
            "aibo-ers7",
            Pose2::new(-2.0, 0.8, 0.17),
            (0.0, 0.15),
            DVec3::new(-1.2, 0.6, 0.0425),
            if case.ends_with("blur") { 2.0 } else { 0.0 },
        ),
        "nao" => (
            FieldMap::spl_2020(),
            "nao-v3",
            Pose2::new(1.5, -1.0, 0.3),
            (0.2, 0.25),
            DVec3::new(2.3, -0.6, 0.05),
            0.0,
        ),
        other => {
            eprintln!("unknown case {other}: aibo, aibo-blur, aibo-flat, aibo-flat-blur or nao");
            std::process::exit(2);
        }
    };
    let spec = RobotSpec::preset(robot).expect("robot preset");
    let preset = CameraPreset::preset(&spec.camera).expect("camera preset");
    let mut camera = CameraModel::for_robot(&preset, &spec);
    camera.set_pose(
        HeadJoints {
            yaw_rad: head.0,
            pitch_rad: head.1,
        },
        0.0,
    );
    let robots = [SceneRobot {
        pose: Pose2::new(pose.x + 1.0, pose.y + 0.2, 2.5),
        footprint: spec.footprint,
        height_m: spec.body_height_m,
        material: Material::RobotBody,
    }];
    let scene = Scene {
        robots: &robots,
        ball: Some(ball),
        lighting: Lighting {
            gradient: if case.starts_with("aibo-flat") {
                0.0
            } else {
                0.3
            },
            gradient_direction_rad: 0.7,
            ..Lighting::default()
        },
        ..Scene::of_field(&field)
    };
    let effects = FrameEffects {
        head_yaw_rate_rps: yaw_rate,
        extra_blur_px: 0.0,
        ..FrameEffects::default()
    };
    let mut renderer = Renderer::new(preset.width, preset.height);
    let mut frame = Frame::new(preset.width, preset.height, preset.colour_space);
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(7, "bench-render"));
    // wall time per frame (median and minimum; on a shared machine the minimum is the
    // least disturbed, under callgrind neither means anything)
    let mut us = Vec::with_capacity(n);
    let mut all = 0u64;
    for _ in 0..n {
        let t0 = std::time::Instant::now();
        renderer.render(
            &scene,
            &camera,
            &pose,
            &SensorControls::default(),
            &effects,
            &mut rng,
            &mut frame,
        );
        us.push(t0.elapsed().as_secs_f64() * 1e6);
        all = frame.data.iter().fold(all.rotate_left(1), |h, &b| {
            h.wrapping_mul(1_099_511_628_211) ^ u64::from(b)
        });
    }
    us.sort_by(f64::total_cmp);
    let (median, min) = us
        .get(us.len() / 2)
        .map_or((f64::NAN, f64::NAN), |&m| (m, us[0]));
    let sum = frame.data.iter().fold(0u64, |h, &b| {
        h.wrapping_mul(1_099_511_628_211) ^ u64::from(b)
    });
    println!(
        "{case} ({}x{}): {n} frames, checksum of the last {sum:016x} (of all {all:016x}); µs per frame (median / min): {median:.1} / {min:.1}",
        preset.width, preset.height
    );
}
