//! Automatic filter calibration (methods §2.6) exists to keep goals detectable when the
//! light changes: with frames from the real renderer at illuminance 0.3 and 2.5 the
//! static filters lose the goal while the automatic ones (honouring their own exposure
//! requests) keep it — the same assertion fails with calibration off. Also pinned: the
//! thesis's −20 % rule, the exposure direction, the front end's quality output, and that
//! the front end allocates nothing per frame after warm-up.

use camera::{Frame, SensorControls};
use field::preset::FieldMap;
use field::{Material, ObjectKind, ParamValue, Params, Percept, Percepts, Pose2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use render::{FrameEffects, Lighting, Scene};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use vision::{ColourClass, Frontend, Scanlines};

mod common;
use common::AiboRig;

struct Counting;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCS.with(|c| c.get())
}

struct Rig {
    aibo: AiboRig,
    rng: ChaCha8Rng,
}

impl Rig {
    fn new() -> Rig {
        Rig {
            aibo: AiboRig::new(),
            rng: ChaCha8Rng::from_seed(field::seed::stream_seed(3, "calibration-test")),
        }
    }

    fn render(&mut self, pose: &Pose2, illuminance: f64, sensor: &SensorControls) {
        let scene = Scene {
            lighting: Lighting {
                illuminance,
                ..Lighting::default()
            },
            ..Scene::of_field(&self.aibo.field)
        };
        self.aibo.renderer.render(
            &scene,
            &self.aibo.cam,
            pose,
            sensor,
            &FrameEffects::default(),
            &mut self.rng,
            &mut self.aibo.frame,
        );
    }
}

fn params(mode: &str) -> Params {
    let mut p = Params::new();
    p.set("calibration", ParamValue::Str(mode.into()));
    p
}

/// Poses from which the opponent goal is fully visible.
const POSES: [(f64, f64, f64); 3] = [(0.8, 0.0, 0.0), (0.3, 0.3, 0.1), (0.0, -0.4, -0.1)];

/// Share of frames (3 poses × 12 frames, the camera honouring exposure requests) in which
/// the goal is detected, and the exposures the camera ended with.
fn goal_rate(mode: &str, illuminance: f64) -> (f64, Vec<f64>) {
    let mut rig = Rig::new();
    let mut seen = 0;
    let mut total = 0;
    let mut exposures = Vec::new();
    for (x, y, t) in POSES {
        let pose = Pose2::new(x, y, t);
        let mut fe = Frontend::new(&params(mode)).unwrap();
        let mut det = Scanlines::new(&rig.aibo.field, &Params::new()).unwrap();
        let mut sensor = SensorControls::default();
        let mut pending: Option<SensorControls> = None;
        let mut out = Percepts::default();
        for _ in 0..12 {
            // like the world: a request applies from the frame after the next
            rig.render(&pose, illuminance, &sensor);
            let cam = rig.aibo.cam;
            let req = fe.run(&rig.aibo.frame, &sensor, &mut out, |seg, out| {
                det.detect_segmented(seg, &cam, out)
            });
            if let Some(p) = pending.take() {
                sensor = p;
            }
            pending = req.or(pending);
            seen += out.items.iter().any(|p| p.kind == ObjectKind::Goal) as u32;
            total += 1;
        }
        exposures.push(sensor.exposure_ms);
    }
    (f64::from(seen) / f64::from(total), exposures)
}

#[test]
fn automatic_calibration_keeps_the_goal_that_static_filters_lose_in_the_dark() {
    let (st, _) = goal_rate("static", 0.3);
    let (au, exp) = goal_rate("auto", 0.3);
    eprintln!("illuminance 0.3: static {st:.2}, auto {au:.2}, exposures {exp:?}");
    assert!(st < 0.5, "static filters should lose the goal: {st}");
    assert!(au > 0.8, "automatic calibration keeps the goal: {au}");
    assert!(
        exp.iter().all(|&e| e > 10.0),
        "a longer exposure in the dark: {exp:?}"
    );
}

#[test]
fn automatic_calibration_keeps_the_goal_that_static_filters_lose_in_bright_light() {
    let (st, _) = goal_rate("static", 2.5);
    let (au, exp) = goal_rate("auto", 2.5);
    eprintln!("illuminance 2.5: static {st:.2}, auto {au:.2}, exposures {exp:?}");
    assert!(st < 0.5, "static filters should lose the goal: {st}");
    assert!(au > 0.8, "automatic calibration keeps the goal: {au}");
    assert!(
        exp.iter().all(|&e| e < 10.0),
        "a shorter exposure in bright light: {exp:?}"
    );
}

#[test]
fn nominal_light_needs_no_exposure_change_and_both_modes_see_the_goal() {
    for mode in ["static", "auto"] {
        let (rate, exp) = goal_rate(mode, 1.0);
        assert!(rate > 0.9, "{mode}: {rate}");
        assert!(exp.iter().all(|&e| e == 10.0), "{mode}: {exp:?}");
    }
}

/// A frame of carpet-green with one wide yellow and one larger sky-blue rectangle.
fn synthetic_frame() -> Frame {
    let t = vision::ColourTables::defaults().ycbcr;
    let mid = |b: &vision::ChannelBox| {
        [b.y, b.u, b.v].map(|r| ((u16::from(r[0]) + u16::from(r[1])) / 2) as u8)
    };
    let mut f = Frame::new(208, 160, camera::ColourSpace::YCbCr);
    for y in 0..160 {
        for x in 0..208 {
            let c = if (20..40).contains(&y) && (10..90).contains(&x) {
                mid(&t.yellow)
            } else if (60..140).contains(&y) && (100..200).contains(&x) {
                mid(&t.sky_blue)
            } else {
                mid(&t.green)
            };
            f.set_pixel(x, y, c);
        }
    }
    f
}

#[test]
fn a_goal_outnumbered_by_the_other_colour_costs_its_filter_twenty_percent() {
    let f = synthetic_frame();
    let mut fe = Frontend::new(&params("auto")).unwrap();
    fe.process(&f, &SensorControls::default());
    let cal = fe.calibrator().unwrap();
    assert_eq!(cal.filter_quality(ColourClass::Yellow), 1.0);
    let field = FieldMap::four_legged_2007();
    let lm = field
        .landmarks()
        .into_iter()
        .find(|l| {
            l.material == Material::Yellow
                && matches!(l.kind, field::preset::LandmarkKind::Goal { .. })
        })
        .unwrap();
    let mut out = Percepts {
        items: vec![Percept::of_landmark(&lm, 2.0, 0.0, true)],
        quality: None,
    };
    fe.finish(&mut out);
    let cal = fe.calibrator().unwrap();
    // yellow (1600 px, wide: σx > σy) is outnumbered by sky-blue (8000 px): −20 % only
    assert!((cal.filter_quality(ColourClass::Yellow) - 0.8).abs() < 1e-12);
    assert_eq!(cal.filter_quality(ColourClass::SkyBlue), 1.0);
    // and the frame's quality is reported with the documented features
    let q = out.quality.unwrap();
    assert_eq!(q.features.len(), vision::quality::N_FEATURES);
    assert!(
        (q.features[6] - 1600.0 / (208.0 * 160.0)).abs() < 1e-6,
        "yellow count share"
    );
}

#[test]
fn the_front_end_allocates_nothing_per_frame_after_warm_up() {
    for mode in ["static", "auto"] {
        let mut rig = Rig::new();
        let pose = Pose2::new(0.8, 0.0, 0.0);
        rig.render(&pose, 1.0, &SensorControls::default());
        let frame = rig.aibo.frame.clone();
        let cam = rig.aibo.cam;
        let mut fe = Frontend::new(&params(mode)).unwrap();
        let mut det = Scanlines::new(&rig.aibo.field, &Params::new()).unwrap();
        let mut out = Percepts::default();
        let sensor = SensorControls::default();
        let mut step = |fe: &mut Frontend, out: &mut Percepts| {
            fe.run(&frame, &sensor, out, |seg, out| {
                det.detect_segmented(seg, &cam, out)
            })
        };
        for _ in 0..3 {
            step(&mut fe, &mut out);
        }
        let before = allocations();
        for _ in 0..10 {
            assert!(step(&mut fe, &mut out).is_none());
        }
        let n = allocations() - before;
        assert_eq!(n, 0, "{mode}: {n} allocations in 10 frames");
        assert!(out.quality.is_some() && !out.items.is_empty());
    }
}
