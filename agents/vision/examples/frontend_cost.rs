//! The front end + scan lines over N frames, for instruction counts under callgrind
//! (`valgrind --tool=callgrind`, once with N = 0 and once with N > 0: the difference over
//! N is the cost per frame). The frame is the one of `benches/vision.rs` (208 × 160 AIBO,
//! pose (0.3, 0.4, 0.4), the ball at (1.2, 0.6)), under nominal light or the suite's
//! window gradient (0.6 towards +y, 6000 K).
//!
//! `cargo run --release -p vision --example frontend_cost -- MODE LIGHT N` with MODE
//! `static` | `auto-frame` (one light per frame) | `auto` (local light) and LIGHT
//! `nominal` | `window`.

use camera::{CameraModel, CameraPreset, Frame, HeadJoints, SensorControls};
use field::preset::FieldMap;
use field::{ParamValue, Params, Percepts, Pose2, RobotSpec};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use render::{FrameEffects, Lighting, Renderer, Scene};
use std::hint::black_box;
use vision::{Frontend, Scanlines};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [mode, light, n] = &args[..] else {
        eprintln!("usage: frontend_cost static|auto-frame|auto nominal|window N");
        std::process::exit(2);
    };
    let n: usize = n.parse().expect("N: a frame count");
    let field = FieldMap::four_legged_2007();
    let robot = RobotSpec::preset("aibo-ers7").unwrap();
    let preset = CameraPreset::preset("aibo-ers7").unwrap();
    let mut cam = CameraModel::for_robot(&preset, &robot);
    cam.set_pose(HeadJoints::default(), 0.0);
    let mut renderer = Renderer::new(preset.width, preset.height);
    let mut frame = Frame::new(preset.width, preset.height, preset.colour_space);
    let lighting = match light.as_str() {
        "nominal" => Lighting::default(),
        "window" => Lighting {
            illuminance: 1.0,
            colour_temperature_k: 6000.0,
            gradient: 0.6,
            gradient_direction_rad: std::f64::consts::FRAC_PI_2,
        },
        other => panic!("unknown light {other}"),
    };
    let scene = Scene {
        ball: Some(glam::DVec3::new(1.2, 0.6, field.ball_diameter_m / 2.0)),
        lighting,
        ..Scene::of_field(&field)
    };
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(1, "vision-bench"));
    renderer.render(
        &scene,
        &cam,
        &Pose2::new(0.3, 0.4, 0.4),
        &SensorControls::default(),
        &FrameEffects::default(),
        &mut rng,
        &mut frame,
    );
    let mut p = Params::new();
    let (cal, local) = match mode.as_str() {
        "static" => ("static", false),
        "auto-frame" => ("auto", false),
        "auto" => ("auto", true),
        other => panic!("unknown mode {other}"),
    };
    p.set("calibration", ParamValue::Str(cal.into()));
    p.set("local_light", ParamValue::Bool(local));
    let mut fe = Frontend::new(&p).unwrap();
    let mut det = Scanlines::new(&field, &Params::new()).unwrap();
    let mut out = Percepts::default();
    let sensor = SensorControls::default();
    // warm-up (buffers, first calibration), not counted: both runs do it
    for _ in 0..3 {
        fe.run(&frame, &sensor, &mut out, |seg, out| {
            det.detect_segmented(seg, &cam, out)
        });
    }
    for _ in 0..n {
        fe.run(black_box(&frame), &sensor, &mut out, |seg, out| {
            det.detect_segmented(seg, &cam, out)
        });
        black_box(out.items.len());
    }
    let local_cells = fe
        .calibrator()
        .and_then(|c| c.local())
        .map_or(0, |l| l.local_cells());
    println!(
        "{mode} {light}: {} percepts, {local_cells} local cells",
        out.items.len()
    );
}
