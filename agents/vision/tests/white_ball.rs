//! The white SPL ball (spl-2020: white with black patches) through the scan-line
//! detector, on frames from the real renderer with the NAO V6 camera at 320 × 240 (as the
//! spl-2020 scenarios use it), head level: from robots on the carpet all around the ball,
//! 1.3–4.2 m away, the ball at the image centre and off to the sides, on open carpet and
//! on the centre spot (on the halfway line, which runs to the image bottom when the robot
//! looks along it), four noise seeds, still and with the motion blur of a head turning at
//! 0.6, 1.2 and 1.75 rad/s (the peak of the scenarios' sweep):
//!
//! * at least [`WITHIN_SHARE`] of the frames with the ball in view give a ball percept
//!   within [`WITHIN_M`] of the true range (the target on `nominal-spl-2020` is
//!   80 % within 0.10 m; these frames are harder on average, a quarter of them at the
//!   sweep's peak rate), and the mean error over all ball percepts is at most [`MAE_M`]
//!   (measured: 90 %, 0.013 m; the misses are mostly balls 3.6 m and more away at
//!   1.75 rad/s, whose white and black blur into grey);
//! * the same poses without a ball give no ball percept at all (lines, their crossings,
//!   the penalty mark and white posts are not a ball);
//! * a ball on a line that runs from it to the image bottom is ranged by its own disc.

mod common;

use common::Shot;
use field::preset::FieldMap;
use field::{ObjectKind, Params, Percepts, Pose2};
use glam::{DVec2, DVec3};
use vision::Scanlines;

/// Stated share of in-view frames ranged within [`WITHIN_M`].
const WITHIN_SHARE: f64 = 0.8;
/// Range error of a good ball percept, metres.
const WITHIN_M: f64 = 0.10;
/// Stated mean range error over the ball percepts, metres.
const MAE_M: f64 = 0.06;

/// The frame of `pose` with the ball at `ball` (or none): the ball percepts, and whether
/// the ball's centre is in the image (then at least about half of it is in view).
fn see(f: &FieldMap, pose: &Pose2, ball: Option<DVec2>, seed: u64, blur: f64) -> (Percepts, bool) {
    let (frame, cam) = common::render(
        f,
        pose,
        &Shot {
            robot: "nao-v6",
            size: Some((320, 240)),
            ball: ball.map(|b| DVec3::new(b.x, b.y, f.ball_diameter_m / 2.0)),
            seed,
            head_yaw_rate_rps: blur,
            ..Shot::default()
        },
    );
    let mut d = Scanlines::new(f, &Params::new()).unwrap();
    let mut out = Percepts::default();
    d.detect(&frame, &cam, &mut out);
    out.items.retain(|p| p.kind == ObjectKind::Ball);
    let in_view = ball.is_some_and(|b| {
        cam.project_world(pose, DVec3::new(b.x, b.y, f.ball_diameter_m / 2.0))
            .is_some_and(|px| cam.intrinsics().contains(px))
    });
    (out, in_view)
}

/// Robot poses on the carpet around `ball`: every 30° around it, at several distances,
/// facing it or turned so that it is seen a quarter of the image off centre.
fn poses(f: &FieldMap, ball: DVec2) -> Vec<Pose2> {
    let mut out = Vec::new();
    let half = f.carpet_half_extent() - DVec2::splat(0.2);
    for k in 0..12 {
        let a = k as f64 * std::f64::consts::TAU / 12.0;
        for (i, d) in [1.3, 1.8, 2.4, 3.0, 3.6, 4.2].into_iter().enumerate() {
            let p = ball + DVec2::new(libm::cos(a), libm::sin(a)) * d;
            if p.x.abs() > half.x || p.y.abs() > half.y {
                continue;
            }
            let facing = a + std::f64::consts::PI;
            let turn = [0.0, 0.22, -0.22][(k + i) % 3];
            out.push(Pose2::new(p.x, p.y, facing + turn));
        }
    }
    out
}

#[test]
fn the_spl_ball_is_ranged_within_a_tenth_of_a_metre_and_nothing_else_is_a_ball() {
    let f = FieldMap::spl_2020();
    // open carpet, and the centre spot on the halfway line
    let balls = [DVec2::new(1.6, 1.1), DVec2::new(0.0, 0.0)];
    let (mut frames, mut within, mut percepts, mut err_sum, mut false_pos) = (0, 0, 0, 0.0, 0);
    for ball in balls {
        for pose in poses(&f, ball) {
            for (seed, blur) in [(1, 0.0), (2, 0.6), (3, 1.2), (4, 1.75)] {
                let truth = (ball - DVec2::new(pose.x, pose.y)).length();
                let (out, in_view) = see(&f, &pose, Some(ball), seed, blur);
                if !in_view {
                    // at most about half of it in view: neither counted nor false
                    continue;
                }
                frames += 1;
                for p in &out.items {
                    percepts += 1;
                    err_sum += (p.range_m - truth).abs();
                }
                if out
                    .items
                    .iter()
                    .any(|p| (p.range_m - truth).abs() < WITHIN_M)
                {
                    within += 1;
                } else {
                    eprintln!(
                        "miss: ball {ball:?} pose {pose:?} seed {seed} blur {blur}: truth {truth:.3}, {:?}",
                        out.items
                            .iter()
                            .map(|p| (p.range_m, p.quality))
                            .collect::<Vec<_>>()
                    );
                }
                let (fp, _) = see(&f, &pose, None, seed, blur);
                for p in &fp.items {
                    eprintln!(
                        "false: pose {pose:?} seed {seed} blur {blur}: range {:.3} bearing {:.1} q {:.3}",
                        p.range_m,
                        p.bearing_rad.to_degrees(),
                        p.quality
                    );
                }
                false_pos += fp.items.len();
            }
        }
    }
    let share = within as f64 / frames as f64;
    let mae = err_sum / percepts.max(1) as f64;
    eprintln!(
        "{within}/{frames} = {:.1} % within {WITHIN_M} m; {percepts} percepts, MAE {mae:.3} m; {false_pos} false",
        100.0 * share
    );
    assert!(frames >= 300, "{frames} frames with the ball in view");
    assert!(share >= WITHIN_SHARE, "{share}");
    assert!(mae <= MAE_M, "{mae}");
    assert_eq!(false_pos, 0, "false ball percepts");
}

#[test]
fn a_ball_on_a_line_that_runs_to_the_image_bottom_is_ranged_by_its_own_disc() {
    // robots on the halfway line looking along it at the ball on the centre spot: the
    // line runs from the image bottom up to the ball (and on behind it), so the ball's
    // white goes on into the line's below it
    let f = FieldMap::spl_2020();
    let ball = DVec2::ZERO;
    for d in [1.6, 2.2, 2.8, 3.4] {
        for (y, theta) in [
            (-d, std::f64::consts::FRAC_PI_2),
            (d, -std::f64::consts::FRAC_PI_2),
        ] {
            for seed in [1, 2] {
                let pose = Pose2::new(0.0, y, theta);
                let (out, in_view) = see(&f, &pose, Some(ball), seed, 0.0);
                assert!(in_view);
                assert_eq!(out.items.len(), 1, "{d} m, seed {seed}: {:?}", out.items);
                let err = out.items[0].range_m - d;
                eprintln!("{d} m, seed {seed}: error {err:+.3} m");
                assert!(
                    err.abs() < WITHIN_M,
                    "{d} m, seed {seed}: {:?}",
                    out.items[0]
                );
            }
        }
    }
}

/// Debugging aid (ignored): `BALL_DEBUG="x,y,theta,seed,blur[,ball_x,ball_y]"` writes the
/// frame and its segmentation to /tmp/ball-frame.ppm and /tmp/ball-seg.ppm.
#[test]
#[ignore]
fn dump_one_frame() {
    let Ok(spec) = std::env::var("BALL_DEBUG") else {
        return;
    };
    let v: Vec<f64> = spec.split(',').map(|x| x.parse().unwrap()).collect();
    let f = FieldMap::spl_2020();
    let pose = Pose2::new(v[0], v[1], v[2]);
    let ball = (v.len() >= 7).then(|| DVec3::new(v[5], v[6], f.ball_diameter_m / 2.0));
    let (frame, cam) = common::render(
        &f,
        &pose,
        &Shot {
            robot: "nao-v6",
            size: Some((320, 240)),
            ball,
            seed: v[3] as u64,
            head_yaw_rate_rps: v[4],
            ..Shot::default()
        },
    );
    let mut d = Scanlines::new(&f, &Params::new()).unwrap();
    let mut out = Percepts::default();
    d.detect(&frame, &cam, &mut out);
    let (w, h) = (frame.width as usize, frame.height as usize);
    let mut rgb = Vec::new();
    let mut seg = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let i = 3 * (y * w + x);
            let p = frame.data[i..i + 3].try_into().unwrap();
            let c = frame.colour_space.to_rgb(p);
            rgb.extend(c.map(|c| (c * 255.0) as u8));
            let id = d.segmenter().class_at(x, y) as usize;
            let col = [
                [255, 0, 255],
                [0, 120, 0],
                [255, 255, 255],
                [255, 255, 0],
                [0, 160, 255],
                [255, 128, 0],
            ][id];
            seg.extend(col);
        }
    }
    for p in &out.items {
        let pt = DVec3::new(
            p.range_m * libm::cos(p.bearing_rad),
            p.range_m * libm::sin(p.bearing_rad),
            if p.kind == ObjectKind::Ball {
                0.05
            } else {
                0.0
            },
        );
        if let Some(px) = cam.project_robot(pt) {
            eprintln!("{:?} at px {px:?}: {:?}", p.kind, p);
            let (x, y) = (px.x as i64, px.y as i64);
            for dx in -1..=1 {
                for dy in -1..=1 {
                    let (xx, yy) = (x + dx, y + dy);
                    if (dx == 0 || dy == 0)
                        && xx >= 0
                        && yy >= 0
                        && (xx as usize) < w
                        && (yy as usize) < h
                    {
                        let i = 3 * (yy as usize * w + xx as usize);
                        seg[i..i + 3].copy_from_slice(&[255, 0, 0]);
                    }
                }
            }
        }
    }
    let head = format!("P6 {w} {h} 255\n");
    std::fs::write("/tmp/ball-frame.ppm", [head.as_bytes(), &rgb].concat()).unwrap();
    std::fs::write("/tmp/ball-seg.ppm", [head.as_bytes(), &seg].concat()).unwrap();
}
