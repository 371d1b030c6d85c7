//! Derives the `vision` crate's default colour tables from rendered frames under nominal
//! light and writes `agents/vision/data/colour-tables.toml`.
//!
//! Offline only, so ground truth is allowed here: for each nominal scenario (four-legged
//! 2007 → the AIBO's YCbCr table, SPL 2008 → the NAO's YUV table) the camera renders a
//! fixed grid of robot poses (x, y, heading) with a ball 0.9 m ahead, and sample points of
//! known material (carpet away from lines, line centres, the inside of each goal's back
//! wall, the camera-facing middle of each beacon band, the ball's centre) are projected
//! into the frame; their pixels are the class's samples. Per class and channel the 1st and
//! 99th percentiles (after dropping samples more than `OUTLIER` levels from the
//! class's median in any channel: occluded sample points), widened by `MARGIN` levels and snapped outwards to the look-up
//! table's cells, are the box. Fixed seeds: reruns reproduce the file byte for byte.
//!
//! `cargo run --release --example derive_colour_tables`

use camera::{CameraModel, Frame, HeadJoints, SensorControls};
use field::geometry::Pose2;
use field::material::Material;
use field::preset::FieldMap;
use glam::{DVec2, DVec3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use render::{FrameEffects, Renderer, Scene};
use std::path::Path;
use vision::colour::{CELL, ColourClass};

/// Levels added on each side of the 1st–99th percentile range.
const MARGIN: i32 = 6;
/// Percentiles kept.
/// Samples farther than this from the class's median in any channel are dropped.
const OUTLIER: i32 = 40;
const P_LO: f64 = 0.01;
const P_HI: f64 = 0.99;

fn seg_dist(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    (a + ab * t - p).length()
}

fn near_marking(f: &FieldMap, p: DVec2) -> bool {
    let lines = f.lines();
    let (cc, r) = f.centre_circle();
    lines.iter().any(|l| seg_dist(p, l.from, l.to) < 0.1)
        || ((p - cc).length() - r).abs() < 0.1
        || f.penalty_marks().iter().any(|m| (p - *m).length() < 0.15)
}

/// Samples (class, world point) for a robot pose with the ball at `ball`.
fn sample_points(
    f: &FieldMap,
    pose: &Pose2,
    ball: DVec2,
    cam_xy: DVec2,
) -> Vec<(ColourClass, DVec3)> {
    let mut out = Vec::new();
    let (s, c) = (libm::sin(pose.theta), libm::cos(pose.theta));
    // carpet: a fan of ground points ahead
    for i in 0..12 {
        for j in -6..=6 {
            let d = 0.3 + 0.2 * i as f64;
            let a = j as f64 * 0.1;
            let local = DVec2::new(d * libm::cos(a), d * libm::sin(a));
            let p = DVec2::new(
                pose.x + c * local.x - s * local.y,
                pose.y + s * local.x + c * local.y,
            );
            let inside =
                p.x.abs() < f.field_length_m / 2.0 - 0.1 && p.y.abs() < f.field_width_m / 2.0 - 0.1;
            if inside && !near_marking(f, p) && (p - ball).length() > 0.15 {
                out.push((ColourClass::Green, p.extend(0.0)));
            }
        }
    }
    // lines: centre points, only near enough to be several pixels wide
    for l in f.lines() {
        let n = ((l.to - l.from).length() / 0.05) as usize;
        for k in 0..=n {
            let p = l.from + (l.to - l.from) * (k as f64 / n.max(1) as f64);
            if (p - cam_xy).length() < 1.2 {
                out.push((ColourClass::White, p.extend(0.0)));
            }
        }
    }
    // goals: the inside of the back wall (box goals) or the posts' camera-facing middle
    let g = &f.goal;
    let gx = -f.own_goal_line_x();
    for (sx, mat) in [(-1.0, f.own_goal_material), (1.0, f.opp_goal_material)] {
        let class = ColourClass::of_material(mat);
        match g.kind {
            field::preset::GoalKind::Box => {
                let xb = sx * (gx + g.depth_m - g.post_diameter_m / 2.0);
                for yi in -6..=6 {
                    for zi in 1..=5 {
                        let y = yi as f64 * (g.post_centre_y_m - 0.05) / 6.0;
                        let z = zi as f64 * g.height_m / 6.0;
                        out.push((class, DVec3::new(xb, y, z)));
                    }
                }
            }
            field::preset::GoalKind::Posts => {
                for y in [g.post_centre_y_m, -g.post_centre_y_m] {
                    let cpost = DVec2::new(sx * gx, y);
                    let toward = (cam_xy - cpost).normalize_or_zero() * g.post_diameter_m / 2.0;
                    for zi in 1..=9 {
                        let z = zi as f64 * (g.height_m - g.post_diameter_m) / 10.0;
                        out.push((class, (cpost + toward).extend(z)));
                    }
                }
            }
        }
    }
    // beacons: camera-facing middle of each band
    for b in &f.beacons {
        let cb = DVec2::new(b.x_m, b.y_m);
        let toward = (cam_xy - cb).normalize_or_zero() * b.diameter_m / 2.0;
        let mut z = 0.0;
        for &(mat, h) in &b.bands {
            for frac in [0.3, 0.5, 0.7] {
                out.push((
                    ColourClass::of_material(mat),
                    (cb + toward).extend(z + h * frac),
                ));
            }
            z += h;
        }
    }
    out.push((ColourClass::Orange, ball.extend(f.ball_diameter_m / 2.0)));
    out
}

fn percentile(v: &mut [u8], p: f64) -> i32 {
    v.sort_unstable();
    let i = ((v.len() - 1) as f64 * p).round() as usize;
    v[i] as i32
}

/// Renders the fixed pose grid of `sc` under `lighting` (every `stride`-th pose) and
/// returns the pixel samples per class id; `on_frame` sees every rendered frame.
pub fn collect_samples(
    sc: &fieldsim::scenario::Scenario,
    seed: u64,
    lighting: render::Lighting,
    stride: usize,
    on_frame: &mut dyn FnMut(&Frame),
) -> Vec<Vec<[u8; 3]>> {
    let f = &sc.world.field;
    let mut cam = CameraModel::for_robot(&sc.world.camera, &sc.world.robot);
    let (w, h) = (sc.world.camera.width, sc.world.camera.height);
    let cs = sc.world.camera.colour_space;
    let mut renderer = Renderer::new(w, h);
    let mut frame = Frame::new(w, h, cs);
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(seed, "derive-colour-tables"));
    let sensor = SensorControls::default();
    let effects = FrameEffects::default();
    let mut samples: Vec<Vec<[u8; 3]>> = vec![Vec::new(); 6];
    let hx = f.field_length_m / 2.0 - 0.6;
    let hy = f.field_width_m / 2.0 - 0.6;
    let mut k = 0usize;
    for xi in -2..=2 {
        for yi in -1..=1 {
            for ti in 0..8 {
                for pitch in [0.0, 0.3] {
                    k += 1;
                    if !(k - 1).is_multiple_of(stride.max(1)) {
                        continue;
                    }
                    let pose = Pose2::new(
                        xi as f64 * hx / 2.0,
                        yi as f64 * hy,
                        ti as f64 * std::f64::consts::FRAC_PI_4,
                    );
                    cam.set_pose(
                        HeadJoints {
                            yaw_rad: 0.0,
                            pitch_rad: pitch,
                        },
                        0.0,
                    );
                    let ball = DVec2::new(
                        pose.x + 0.9 * libm::cos(pose.theta),
                        pose.y + 0.9 * libm::sin(pose.theta),
                    );
                    let scene = Scene {
                        ball: Some(ball.extend(f.ball_diameter_m / 2.0)),
                        lighting,
                        ..Scene::of_field(f)
                    };
                    renderer.render(&scene, &cam, &pose, &sensor, &effects, &mut rng, &mut frame);
                    on_frame(&frame);
                    let (_, eye) = cam.world_extrinsics(&pose);
                    for (class, p) in sample_points(f, &pose, ball, eye.truncate()) {
                        let Some(px) = cam.project_world(&pose, p) else {
                            continue;
                        };
                        if px.x < 2.0
                            || px.y < 2.0
                            || px.x > w as f64 - 3.0
                            || px.y > h as f64 - 3.0
                        {
                            continue;
                        }
                        samples[class as usize].push(frame.pixel(px.x as u32, px.y as u32));
                    }
                }
            }
        }
    }
    samples
}

/// The box of one class from its samples (outliers dropped, percentiles, margin, cells),
/// with the number of samples kept; `None` with fewer than 20 kept.
pub fn class_box(all: &[[u8; 3]]) -> (Option<vision::ChannelBox>, usize) {
    if all.is_empty() {
        return (None, 0);
    }
    // samples whose projected point was occluded (a goal wall in front of the carpet, a
    // beacon in front of a line) are outliers: keep those within OUTLIER levels of the
    // per-channel median in every channel
    let med: Vec<i32> = (0..3)
        .map(|ch| percentile(&mut all.iter().map(|p| p[ch]).collect::<Vec<_>>(), 0.5))
        .collect();
    let s: Vec<[u8; 3]> = all
        .iter()
        .copied()
        .filter(|p| (0..3).all(|ch| (p[ch] as i32 - med[ch]).abs() <= OUTLIER))
        .collect();
    if s.len() < 20 {
        return (None, s.len());
    }
    let cell = CELL as i32;
    let bound = |ch: usize| {
        let mut v: Vec<u8> = s.iter().map(|p| p[ch]).collect();
        let lo = (percentile(&mut v, P_LO) - MARGIN).clamp(0, 255);
        let hi = (percentile(&mut v, P_HI) + MARGIN).clamp(0, 255);
        let lo = lo / cell * cell;
        let hi = (hi / cell + 1) * cell - 1;
        [lo as u8, hi.min(255) as u8]
    };
    (
        Some(vision::ChannelBox {
            y: bound(0),
            u: bound(1),
            v: bound(2),
        }),
        s.len(),
    )
}

/// The classes with boxes, in file order.
pub const CLASSES: [ColourClass; 5] = [
    ColourClass::Green,
    ColourClass::White,
    ColourClass::Yellow,
    ColourClass::SkyBlue,
    ColourClass::Orange,
];

/// Loads a committed scenario by name.
pub fn load_scenario(scenario: &str) -> fieldsim::scenario::Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    fieldsim::scenario::load(&root.join("scenarios").join(format!("{scenario}.toml")))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Derives one colour space's table; returns the TOML section and the sample counts.
fn derive(scenario: &str, seed: u64) -> (String, String) {
    let sc = load_scenario(scenario);
    let cs = sc.world.camera.colour_space;
    let samples = collect_samples(&sc, seed, sc.world.lighting, 1, &mut |_| {});
    let mut toml = String::new();
    let mut counts = String::new();
    for class in CLASSES {
        let all = &samples[class as usize];
        let (b, kept) = class_box(all);
        let b = b.unwrap_or_else(|| panic!("{scenario}: only {kept} samples of {}", class.name()));
        toml.push_str(&format!("\n[{}.{}]\n", cs.name(), class.name()));
        for (name, [lo, hi]) in ["y", "u", "v"].iter().zip(b.channels()) {
            toml.push_str(&format!("{name} = [{lo}, {hi}]\n"));
        }
        counts.push_str(&format!(
            "# {} {}: {} samples, {} kept\n",
            cs.name(),
            class.name(),
            all.len(),
            kept
        ));
    }
    let _ = Material::ALL;
    (toml, counts)
}

fn main() {
    let (aibo, aibo_n) = derive("nominal-four-legged-2007", 2007);
    let (nao, nao_n) = derive("nominal-spl-2008", 2008);
    let text = format!(
        "# Default colour tables of the vision crate: inclusive [lo, hi] per channel (Y, Cb/U, Cr/V).\n\
         # Generated by `cargo run --release --example derive_colour_tables`: do not edit by hand.\n\
         # Per class and channel: 1st-99th percentile of pixels sampled at known positions in\n\
         # rendered frames under nominal light (outliers > {OUTLIER} levels from the median dropped),\n\
         # widened by {MARGIN} levels, snapped to {CELL}-level cells.\n\
         {aibo_n}{nao_n}{aibo}{nao}"
    );
    let out = Path::new(env!("CARGO_MANIFEST_DIR")).join("agents/vision/data/colour-tables.toml");
    std::fs::write(&out, text).expect("write colour tables");
    println!("wrote {}", out.display());
}
