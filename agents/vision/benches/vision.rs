//! Speed of the per-frame vision work on one rendered 208 × 160 AIBO frame under nominal
//! light (targets: segmentation ≤ 40 µs, scan lines ≤ 30 µs, medians on one core), and the
//! front end every real detector runs on, with static and automatic calibration.

use camera::{CameraModel, CameraPreset, Frame, HeadJoints, SensorControls};
use criterion::{Criterion, criterion_group, criterion_main};
use field::preset::FieldMap;
use field::{Params, Percepts, Pose2, RobotSpec};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use render::{FrameEffects, Renderer, Scene};
use std::hint::black_box;
use vision::{ColourTables, Lut, Scanlines, Segmenter};

fn frame() -> (FieldMap, Frame, CameraModel) {
    let field = FieldMap::four_legged_2007();
    let robot = RobotSpec::preset("aibo-ers7").unwrap();
    let preset = CameraPreset::preset("aibo-ers7").unwrap();
    let mut cam = CameraModel::for_robot(&preset, &robot);
    cam.set_pose(HeadJoints::default(), 0.0);
    let mut renderer = Renderer::new(preset.width, preset.height);
    let mut frame = Frame::new(preset.width, preset.height, preset.colour_space);
    let pose = Pose2::new(0.3, 0.4, 0.4);
    let scene = Scene {
        ball: Some(glam::DVec3::new(1.2, 0.6, field.ball_diameter_m / 2.0)),
        ..Scene::of_field(&field)
    };
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(1, "vision-bench"));
    renderer.render(
        &scene,
        &cam,
        &pose,
        &SensorControls::default(),
        &FrameEffects::default(),
        &mut rng,
        &mut frame,
    );
    (field, frame, cam)
}

fn bench(c: &mut Criterion) {
    let (field, frame, cam) = frame();
    let lut = Lut::build(&ColourTables::defaults().ycbcr);
    let mut seg = Segmenter::new(frame.width, frame.height, 2);
    c.bench_function("segmentation 208x160 (classify + clean-up + stats)", |b| {
        b.iter(|| {
            seg.segment(black_box(&frame), &lut);
            black_box(seg.stats(vision::ColourClass::Green).count)
        })
    });
    c.bench_function("classify 208x160 (look-up table only)", |b| {
        b.iter(|| {
            seg.classify(black_box(&frame), &lut);
            black_box(seg.raw()[0])
        })
    });
    // every kernel this machine runs (the line above uses the best)
    let mut ids = vec![0u8; frame.data.len() / 3];
    for kernel in vision::colour::Kernel::ALL {
        if kernel.is_available() {
            c.bench_function(&format!("classify 208x160 kernel {kernel:?}"), |b| {
                b.iter(|| {
                    lut.classify_with(kernel, black_box(&frame.data), &mut ids);
                    black_box(ids[0])
                })
            });
        }
    }
    c.bench_function("clean-up + stats 208x160", |b| {
        b.iter(|| {
            seg.clean_and_measure();
            black_box(seg.stats(vision::ColourClass::Green).count)
        })
    });
    let mut seg0 = Segmenter::new(frame.width, frame.height, 0);
    seg0.classify(&frame, &lut);
    c.bench_function("stats only (clean-up off) 208x160", |b| {
        b.iter(|| {
            seg0.clean_and_measure();
            black_box(seg0.stats(vision::ColourClass::Green).count)
        })
    });
    for mode in ["static", "auto"] {
        let mut p = Params::new();
        p.set("calibration", field::ParamValue::Str(mode.into()));
        let mut fe = vision::Frontend::new(&p).unwrap();
        let sensor = camera::SensorControls::default();
        let mut det = Scanlines::new(&field, &Params::new()).unwrap();
        let mut out = Percepts::default();
        c.bench_function(
            &format!("frontend {mode} 208x160 (calibration + segmentation + quality + scan lines)"),
            |b| {
                b.iter(|| {
                    fe.run(black_box(&frame), &sensor, &mut out, |seg, out| {
                        det.detect_segmented(seg, &cam, out)
                    });
                    black_box(out.items.len())
                })
            },
        );
    }
    c.bench_function("carpet key 208x160 (light estimate)", |b| {
        b.iter(|| black_box(vision::calibration::carpet_key(black_box(&frame))))
    });
    let mut det = Scanlines::new(&field, &Params::new()).unwrap();
    let mut out = Percepts::default();
    det.detect(&frame, &cam, &mut out);
    assert!(!out.items.is_empty(), "the bench frame shows something");
    c.bench_function("scanlines 208x160 (scan only)", |b| {
        b.iter(|| {
            out.clear();
            det.scan(black_box(&cam), &mut out);
            black_box(out.items.len())
        })
    });
    c.bench_function("scanlines 208x160 (segmentation + scan)", |b| {
        b.iter(|| {
            det.detect(black_box(&frame), &cam, &mut out);
            black_box(out.items.len())
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
