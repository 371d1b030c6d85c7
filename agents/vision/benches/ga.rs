//! Speed of the GA detectors per object (target: ≤ 300 µs per object per 320 × 240 frame
//! for 12 × 24 on one core, medians). Frames: a 320 × 240 NAO frame (the nao-v6 camera's
//! field of view at half resolution, as the thesis used the NAO's 640 × 480 camera) on the
//! spl-2020 field and on the spl-2008 field (coloured goals, the thesis's setting), and a
//! 208 × 160 AIBO frame on the four-legged field; each shows one goal and nothing else
//! of a GA object's colours, so one population is evolved per frame. The integral images
//! (built once per frame for all objects) are measured on their own; the per-object
//! figures include them.

use camera::{CameraModel, CameraPreset, Frame, HeadJoints, SensorControls};
use criterion::{Criterion, criterion_group, criterion_main};
use field::preset::FieldMap;
use field::{Params, Percepts, Pose2, RobotSpec};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use render::{FrameEffects, Renderer, Scene};
use std::hint::black_box;
use vision::{ColourTables, GaDetector, GaVariant, Lut, Segmenter};

fn frame(
    field: &FieldMap,
    robot: &str,
    camera: &str,
    size: Option<(u32, u32)>,
    pose: Pose2,
) -> (Frame, CameraModel) {
    let spec = RobotSpec::preset(robot).unwrap();
    let mut preset = CameraPreset::preset(camera).unwrap();
    if let Some((w, h)) = size {
        preset.width = w;
        preset.height = h;
    }
    let mut cam = CameraModel::for_robot(&preset, &spec);
    cam.set_pose(HeadJoints::default(), 0.0);
    let mut renderer = Renderer::new(preset.width, preset.height);
    let mut frame = Frame::new(preset.width, preset.height, preset.colour_space);
    let scene = Scene::of_field(field);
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
    (frame, cam)
}

fn bench(c: &mut Criterion) {
    let cases = [
        (
            "nao 320x240 spl-2020",
            FieldMap::spl_2020(),
            frame(
                &FieldMap::spl_2020(),
                "nao-v6",
                "nao-v6",
                Some((320, 240)),
                Pose2::new(2.0, 0.3, 0.0),
            ),
        ),
        (
            "nao 320x240 spl-2008",
            FieldMap::spl_2008(),
            frame(
                &FieldMap::spl_2008(),
                "nao-v3",
                "nao-v3",
                None,
                Pose2::new(0.5, 0.2, 0.05),
            ),
        ),
        (
            "aibo 208x160 four-legged-2007",
            FieldMap::four_legged_2007(),
            frame(
                &FieldMap::four_legged_2007(),
                "aibo-ers7",
                "aibo-ers7",
                None,
                Pose2::new(0.8, 0.1, 0.05),
            ),
        ),
    ];
    let tables = ColourTables::defaults();
    for (name, field, (img, cam)) in &cases {
        let lut = Lut::build(tables.for_space(img.colour_space));
        let mut seg = Segmenter::new(img.width, img.height, 2);
        seg.segment(img, &lut);
        let mut probe = GaDetector::new(
            field,
            GaVariant::Cellular,
            &Params::new(),
            robot::RobotSeed::from_root(1),
        )
        .unwrap();
        let mut out = Percepts::default();
        probe.detect_segmented(&seg, cam, &mut out);
        assert_eq!(
            out.items.len(),
            1,
            "{name}: one object in view: {:?}",
            out.items
        );
        c.bench_function(&format!("ga integral images {name}"), |b| {
            b.iter(|| probe.load(black_box(&seg)))
        });
        for v in GaVariant::ALL {
            let mut d =
                GaDetector::new(field, v, &Params::new(), robot::RobotSeed::from_root(1)).unwrap();
            c.bench_function(&format!("{} per object {name}", v.name()), |b| {
                b.iter(|| {
                    d.recycle(&mut out);
                    d.detect_segmented(black_box(&seg), cam, &mut out);
                    black_box(out.items.len())
                })
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
