//! The scan-line detector on frames from the real renderer (a dev-dependency through
//! `render`): from known poses it must measure a fully visible goal's distance within
//! 15 %, name the goal and the beacons correctly (the band order tells left from right),
//! and — with the static nominal thresholds — lose the goal under strong darkening, which
//! is why automatic calibration is needed. On spl-2020 (white goals) it must find the two
//! white posts of a goal in view with a NAO camera (ambiguous: `landmark: None`), take
//! no field line for a post, and judge a white object standing on a line by its foot. On
//! spl-2008 (coloured post goals) it must range goals and posts from the posts' feet
//! within the 0.25 m MAE, whole or cut by the image border, still or blurred,
//! no worse above quality 0.5, and lower a post's quality when its width or height
//! disagrees with its range.

mod common;

use camera::{CameraModel, Frame};
use common::Shot;
use field::preset::{FieldMap, LandmarkKind};
use field::{Footprint, Material, ObjectKind, Params, Percept, Percepts, Pose2};
use glam::DVec2;
use render::SceneRobot;
use vision::Scanlines;

/// Stated tolerance on the distance to a fully visible goal.
const GOAL_TOLERANCE: f64 = 0.15;

/// Stated tolerances on a white post: relative range, bearing (degrees).
const POST_RANGE_TOLERANCE: f64 = 0.15;
const POST_BEARING_TOLERANCE_DEG: f64 = 3.0;

fn render(field: &FieldMap, pose: &Pose2, illuminance: f64) -> (Frame, CameraModel) {
    render_on(field, pose, illuminance, "aibo-ers7", None)
}

/// Renders from `robot_name`'s camera (its own preset), at `size` if given (the
/// spl-2020 scenarios use the NAO V6 camera at 320 × 240).
fn render_on(
    field: &FieldMap,
    pose: &Pose2,
    illuminance: f64,
    robot_name: &str,
    size: Option<(u32, u32)>,
) -> (Frame, CameraModel) {
    render_with_robots(field, pose, illuminance, robot_name, size, &[])
}

fn render_with_robots(
    field: &FieldMap,
    pose: &Pose2,
    illuminance: f64,
    robot_name: &str,
    size: Option<(u32, u32)>,
    robots: &[SceneRobot],
) -> (Frame, CameraModel) {
    common::render(
        field,
        pose,
        &Shot {
            robot: robot_name,
            size,
            illuminance,
            robots,
            ..Shot::default()
        },
    )
}

fn detect(field: &FieldMap, pose: &Pose2, illuminance: f64) -> Percepts {
    let (frame, cam) = render(field, pose, illuminance);
    let mut d = Scanlines::new(field, &Params::new()).unwrap();
    let mut out = Percepts::default();
    d.detect(&frame, &cam, &mut out);
    out
}

/// Range and bearing of a field point from the robot's centre.
fn truth(pose: &Pose2, p: DVec2) -> (f64, f64) {
    let d = p - DVec2::new(pose.x, pose.y);
    let b = field::angle_diff(libm::atan2(d.y, d.x), pose.theta);
    (d.length(), b)
}

fn goals(p: &Percepts) -> Vec<&Percept> {
    p.items
        .iter()
        .filter(|x| x.kind == ObjectKind::Goal)
        .collect()
}

#[test]
fn fully_visible_goal_distance_within_tolerance_and_identified() {
    let f = FieldMap::four_legged_2007();
    let lms = f.landmarks();
    for (pose, name) in [
        (Pose2::new(0.8, 0.0, 0.0), "goal-opp"),
        (Pose2::new(0.3, 0.3, 0.1), "goal-opp"),
        (Pose2::new(-0.9, -0.2, std::f64::consts::PI), "goal-own"),
    ] {
        let lm = lms.iter().find(|l| l.name == name).unwrap();
        let out = detect(&f, &pose, 1.0);
        let g = goals(&out);
        assert_eq!(g.len(), 1, "{name} from {pose:?}: {:?}", out.items);
        assert_eq!(g[0].landmark, Some(lm.id), "{name}");
        assert_eq!(g[0].material, lm.material);
        let (r, b) = truth(&pose, lm.position);
        let rel = (g[0].range_m - r).abs() / r;
        eprintln!(
            "{name} from {pose:?}: range {:.3} m vs {r:.3} m ({:.1} %), bearing {:.2}° vs {:.2}°",
            g[0].range_m,
            rel * 100.0,
            g[0].bearing_rad.to_degrees(),
            b.to_degrees()
        );
        assert!(rel < GOAL_TOLERANCE, "{name}: {} vs {r}", g[0].range_m);
        assert!(field::angle_diff(g[0].bearing_rad, b).abs() < 0.1);
        assert!(g[0].quality > 0.0 && g[0].quality <= 1.0);
    }
}

/// A box goal is open at the front and the landmark is its goal line's centre, between
/// the side walls' front faces: ranged from the feet of its outline's ends it must not be
/// reported behind the goal line (an end scan column inside the outline sees the back
/// wall through the mouth, and from beyond a side wall the outline's end is that wall's
/// back corner, both up to the goal's depth, 0.3 m, behind). From 32 poses 1–4.5 m in
/// front of the goal, straight on and from beyond a side wall, head level, no blur: the
/// mean signed range error within ±2 cm (it was +7.8 cm with the ends' feet taken as on
/// the goal line) and every error within 10 cm (the foot's pixel at 4.5 m is 0.36 m of
/// ground; it was 27 cm), the bearing within 0.03 rad (it was up to 0.083).
#[test]
fn box_goal_is_ranged_to_its_goal_line() {
    let f = FieldMap::four_legged_2007();
    let goal = f
        .landmarks()
        .into_iter()
        .find(|l| l.name == "goal-opp")
        .unwrap()
        .position;
    let mut errors = Vec::new();
    for y in [0.0, 0.2, 0.6, 0.9] {
        for d in [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5] {
            let at = DVec2::new(goal.x - d, y);
            let pose = Pose2::new(at.x, at.y, libm::atan2(goal.y - at.y, goal.x - at.x));
            let out = detect(&f, &pose, 1.0);
            let g = goals(&out);
            assert_eq!(g.len(), 1, "from {pose:?}: {:?}", out.items);
            let (r, b) = truth(&pose, goal);
            let e = g[0].range_m - r;
            eprintln!(
                "from y {y:.1}, {d:.1} m: range {:.3} vs {r:.3} m ({e:+.3})",
                g[0].range_m
            );
            assert!(e.abs() < 0.10, "from {pose:?}: {} vs {r} m", g[0].range_m);
            assert!(field::angle_diff(g[0].bearing_rad, b).abs() < 0.03);
            errors.push(e);
        }
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(mean.abs() < 0.02, "mean signed range error {mean:+.3} m");
}

#[test]
fn beacon_band_order_tells_left_from_right() {
    let f = FieldMap::four_legged_2007();
    let lms = f.landmarks();
    let id_of = |side| {
        lms.iter()
            .find(|l| l.kind == LandmarkKind::Beacon { side })
            .unwrap()
    };
    for (theta, side) in [
        (std::f64::consts::FRAC_PI_2, field::preset::Side::Left),
        (-std::f64::consts::FRAC_PI_2, field::preset::Side::Right),
    ] {
        let pose = Pose2::new(0.3, 0.0, theta);
        let lm = id_of(side);
        let out = detect(&f, &pose, 1.0);
        let b: Vec<_> = out
            .items
            .iter()
            .filter(|p| p.kind == ObjectKind::Beacon)
            .collect();
        assert_eq!(b.len(), 1, "{side:?}: {:?}", out.items);
        assert_eq!(b[0].landmark, Some(lm.id), "{side:?}");
        let (r, _) = truth(&pose, lm.position);
        eprintln!("beacon {side:?}: range {:.3} m vs {r:.3} m", b[0].range_m);
        assert!((b[0].range_m - r).abs() / r < GOAL_TOLERANCE);
    }
}

#[test]
fn static_thresholds_lose_the_goal_under_strong_darkening() {
    let f = FieldMap::four_legged_2007();
    let pose = Pose2::new(0.8, 0.0, 0.0);
    assert_eq!(
        goals(&detect(&f, &pose, 1.0)).len(),
        1,
        "seen in nominal light"
    );
    assert!(
        goals(&detect(&f, &pose, 0.25)).is_empty(),
        "lost at illuminance 0.25"
    );
}

#[test]
fn white_goals_of_spl_2020_are_not_reported() {
    let f = FieldMap::spl_2020();
    let pose = Pose2::new(2.0, 0.0, 0.0);
    assert!(goals(&detect(&f, &pose, 1.0)).is_empty());
}

fn detect_nao(field: &FieldMap, pose: &Pose2) -> Percepts {
    let (frame, cam) = render_on(field, pose, 1.0, "nao-v6", Some((320, 240)));
    let mut d = Scanlines::new(field, &Params::new()).unwrap();
    let mut out = Percepts::default();
    d.detect(&frame, &cam, &mut out);
    out
}

fn posts(p: &Percepts) -> Vec<&Percept> {
    p.items
        .iter()
        .filter(|x| x.kind == ObjectKind::Post)
        .collect()
}

#[test]
fn white_posts_of_a_goal_in_view_are_found_within_tolerance() {
    let f = FieldMap::spl_2020();
    let lms = f.landmarks();
    for (pose, end) in [
        (Pose2::new(2.0, 0.0, 0.0), "opp"),
        (Pose2::new(1.8, 0.2, 0.05), "opp"),
        (Pose2::new(-2.2, -0.3, std::f64::consts::PI), "own"),
    ] {
        let out = detect_nao(&f, &pose);
        let ps = posts(&out);
        assert_eq!(ps.len(), 2, "{end} goal from {pose:?}: {:?}", out.items);
        for side in ["left", "right"] {
            let name = format!("post-{end}-{side}");
            let lm = lms.iter().find(|l| l.name == name).unwrap();
            let (r, b) = truth(&pose, lm.position);
            let p = ps
                .iter()
                .min_by(|x, y| {
                    field::angle_diff(x.bearing_rad, b)
                        .abs()
                        .total_cmp(&field::angle_diff(y.bearing_rad, b).abs())
                })
                .unwrap();
            let rel = (p.range_m - r).abs() / r;
            let db = field::angle_diff(p.bearing_rad, b).abs().to_degrees();
            eprintln!(
                "{name} from {pose:?}: range {:.3} m vs {r:.3} m ({:.1} %), bearing {:.2}° vs {:.2}°",
                p.range_m,
                rel * 100.0,
                p.bearing_rad.to_degrees(),
                b.to_degrees()
            );
            assert!(rel < POST_RANGE_TOLERANCE, "{name}: {} vs {r}", p.range_m);
            assert!(db < POST_BEARING_TOLERANCE_DEG, "{name}: {db}°");
            assert_eq!(p.material, lm.material);
            assert_eq!(p.landmark, None, "all four posts are white: ambiguous");
            assert!(p.quality > 0.0 && p.quality <= 1.0);
        }
        assert!(goals(&out).is_empty());
    }
}

#[test]
fn field_lines_alone_give_no_white_post() {
    let f = FieldMap::spl_2020();
    // looking across the centre circle and the halfway line at the far touch line: no
    // goal in the field of view
    for pose in [
        Pose2::new(0.0, -1.8, std::f64::consts::FRAC_PI_2),
        Pose2::new(-1.0, 1.5, -std::f64::consts::FRAC_PI_2),
    ] {
        let out = detect_nao(&f, &pose);
        assert!(posts(&out).is_empty(), "{pose:?}: {:?}", out.items);
    }
}

#[test]
fn coloured_post_goal_gives_its_posts_in_its_colour_and_the_goal() {
    let f = FieldMap::spl_2008();
    let out = detect_nao(&f, &Pose2::new(1.5, 0.0, 0.0));
    let ps = posts(&out);
    assert_eq!(ps.len(), 2, "{:?}", out.items);
    for p in &ps {
        assert_eq!(p.material, Material::SkyBlue);
        assert_eq!(p.landmark, None, "the two posts of a goal look alike");
    }
    let g = goals(&out);
    assert_eq!(g.len(), 1, "{:?}", out.items);
    let opp = f
        .landmarks()
        .into_iter()
        .find(|l| l.name == "goal-opp")
        .unwrap();
    assert_eq!(g[0].landmark, Some(opp.id));
}

#[test]
fn white_object_shorter_than_a_post_is_not_a_post() {
    // a white box of a NAO's size (0.57 m, taller than the camera, so it crosses the
    // horizon) 2 m ahead on carpet (off the halfway line, so carpet is visible below
    // it), no goal in view: its implied height is ~70 % of the post's
    let f = FieldMap::spl_2020();
    let pose = Pose2::new(0.5, -1.8, std::f64::consts::FRAC_PI_2);
    let body = SceneRobot {
        pose: Pose2::new(0.5, 0.2, 0.0),
        footprint: Footprint::Box {
            length_m: 0.2,
            width_m: 0.3,
        },
        height_m: 0.57,
        material: Material::White,
    };
    let (frame, cam) = render_with_robots(&f, &pose, 1.0, "nao-v6", Some((320, 240)), &[body]);
    let mut d = Scanlines::new(&f, &Params::new()).unwrap();
    let mut out = Percepts::default();
    d.detect(&frame, &cam, &mut out);
    assert!(posts(&out).is_empty(), "{:?}", out.items);
    // the same box as tall as a post is taken for one (the filter is the height)
    let tall = SceneRobot {
        height_m: f.goal.height_m,
        ..body
    };
    let (frame, cam) = render_with_robots(&f, &pose, 1.0, "nao-v6", Some((320, 240)), &[tall]);
    d.detect(&frame, &cam, &mut out);
    let ps = posts(&out);
    assert_eq!(ps.len(), 1, "{:?}", out.items);
    assert!(
        (ps[0].range_m - 2.0).abs() / 2.0 < POST_RANGE_TOLERANCE,
        "{:?}",
        ps[0]
    );
}

/// Stated bound on the mean absolute distance error of spl-2008 goals and posts (issue
/// 13: ≤ 0.25 m on the nominal tour), overall and above quality 0.5.
const SPL_2008_MAE_M: f64 = 0.25;

/// One frame's goal and post detections on spl-2008 against the truth: (distance error,
/// quality) per detection of a goal or post, and whether the goal was reported.
struct Scored {
    errors: Vec<(f64, f64)>,
    goal: bool,
}

fn score_spl_2008(f: &FieldMap, pose: &Pose2, out: &Percepts) -> Scored {
    let lms = f.landmarks();
    let mut errors = Vec::new();
    let mut goal = false;
    for p in &out.items {
        let lm = match (p.kind, p.landmark) {
            (ObjectKind::Goal, Some(id)) => {
                goal = true;
                &lms[id.0 as usize]
            }
            (ObjectKind::Post, None) => lms
                .iter()
                .filter(|l| matches!(l.kind, LandmarkKind::Post { .. }) && l.material == p.material)
                .min_by(|a, b| {
                    let da = field::angle_diff(truth(pose, a.position).1, p.bearing_rad).abs();
                    let db = field::angle_diff(truth(pose, b.position).1, p.bearing_rad).abs();
                    da.total_cmp(&db)
                })
                .unwrap(),
            _ => continue,
        };
        assert_eq!(p.material, lm.material, "{p:?}");
        let (r, b) = truth(pose, lm.position);
        assert!(
            field::angle_diff(p.bearing_rad, b).abs() < 3f64.to_radians(),
            "{} from {pose:?}: bearing {:.2}° vs {:.2}°",
            lm.name,
            p.bearing_rad.to_degrees(),
            b.to_degrees()
        );
        errors.push(((p.range_m - r).abs(), p.quality));
    }
    Scored { errors, goal }
}

/// Whether both posts of the goal at `end_x` project inside the image, foot and top.
fn both_posts_in_view(f: &FieldMap, pose: &Pose2, cam: &CameraModel, end_x: f64) -> bool {
    let (w, h) = (
        cam.intrinsics().width as f64,
        cam.intrinsics().height as f64,
    );
    [f.goal.post_centre_y_m, -f.goal.post_centre_y_m]
        .into_iter()
        .all(|y| {
            [0.0, f.goal.height_m].into_iter().all(|z| {
                cam.project_world(pose, glam::DVec3::new(end_x, y, z))
                    .is_some_and(|px| px.x > 2.0 && px.x < w - 2.0 && px.y > 2.0 && px.y < h - 2.0)
            })
        })
}

#[test]
fn spl_2008_goals_and_posts_are_ranged_from_the_posts_feet_within_the_stated_mae() {
    // the NAO V3 on the 2008 field, looking at the sky-blue goal from across the half
    // and at the yellow one from the other side; head turned so the goal is whole or cut
    // by the image border; still and with the motion blur of a head sweeping at 1.9 rad/s
    // (the nominal tour's fastest); three noise seeds
    let f = FieldMap::spl_2008();
    let gx = -f.own_goal_line_x();
    let mut all = Vec::new();
    let (mut whole, mut whole_found) = (0, 0);
    for (x, y, theta) in [
        (-1.0, 0.0, 0.0),
        (0.5, 1.0, -0.3),
        (1.2, -0.8, 0.25),
        (1.8, 0.3, 0.0),
        (-1.5, -0.6, std::f64::consts::PI),
    ] {
        let pose = Pose2::new(x, y, theta);
        for yaw in [0.0f64, 0.35, -0.35] {
            for (seed, rate) in [(1, 0.0), (2, 1.9), (3, 1.9)] {
                let (frame, cam) = common::render(
                    &f,
                    &pose,
                    &Shot {
                        robot: "nao-v3",
                        joints: camera::HeadJoints {
                            yaw_rad: yaw,
                            pitch_rad: 0.0,
                        },
                        seed,
                        head_yaw_rate_rps: rate,
                        ..Shot::default()
                    },
                );
                let mut d = Scanlines::new(&f, &Params::new()).unwrap();
                let mut out = Percepts::default();
                d.detect(&frame, &cam, &mut out);
                let s = score_spl_2008(&f, &pose, &out);
                let end_x = if theta.abs() > 1.0 { -gx } else { gx };
                if both_posts_in_view(&f, &pose, &cam, end_x) {
                    whole += 1;
                    whole_found += s.goal as usize;
                }
                all.extend(s.errors);
            }
        }
    }
    let mae = |min_q: f64| {
        let sel: Vec<f64> = all.iter().filter(|e| e.1 > min_q).map(|e| e.0).collect();
        (sel.iter().sum::<f64>() / sel.len().max(1) as f64, sel.len())
    };
    let (all_mae, n) = mae(-1.0);
    let (hi_mae, n_hi) = mae(0.5);
    eprintln!(
        "{n} goal/post detections: MAE {all_mae:.4} m; {n_hi} above quality 0.5: MAE {hi_mae:.4} m; \
         goal whole in view {whole}, reported {whole_found}"
    );
    assert!(n >= 60, "too few detections: {n}");
    assert!(all_mae <= SPL_2008_MAE_M, "MAE {all_mae} m");
    // no worse at higher quality (within a centimetre: pixel quantisation)
    assert!(
        n_hi > 0 && hi_mae <= all_mae + 0.01,
        "above quality 0.5: MAE {hi_mae} m vs {all_mae} m"
    );
    assert_eq!(
        whole_found, whole,
        "a goal with both posts in view is reported"
    );
}

/// The quality of the one post seen with `object` standing 2 m ahead of a NAO V3 on
/// spl-2008, no goal in view (`None` when no post is reported).
fn lone_post_quality(f: &FieldMap, object: SceneRobot) -> Option<(f64, f64)> {
    let pose = Pose2::new(0.0, -1.5, std::f64::consts::FRAC_PI_2);
    let (frame, cam) = common::render(
        f,
        &pose,
        &Shot {
            robot: "nao-v3",
            robots: &[object],
            ..Shot::default()
        },
    );
    let mut d = Scanlines::new(f, &Params::new()).unwrap();
    let mut out = Percepts::default();
    d.detect(&frame, &cam, &mut out);
    assert!(goals(&out).is_empty(), "{:?}", out.items);
    let ps = posts(&out);
    assert!(ps.len() <= 1, "{:?}", out.items);
    ps.first().map(|p| (p.range_m, p.quality))
}

#[test]
fn post_quality_falls_when_width_or_height_disagree_with_the_range() {
    let f = FieldMap::spl_2008();
    let post = |diameter_m: f64, height_m: f64| SceneRobot {
        pose: Pose2::new(0.0, 0.5, 0.0),
        footprint: Footprint::Circle { diameter_m },
        height_m,
        material: Material::SkyBlue,
    };
    let (range, q_post) = lone_post_quality(&f, post(f.goal.post_diameter_m, f.goal.height_m))
        .expect("a post-sized sky-blue column is a post");
    eprintln!("post-sized: range {range:.3} m, quality {q_post:.3}");
    assert!((range - 2.0).abs() < 0.05, "range {range}");
    assert!(q_post > 0.8, "quality {q_post}");
    // three times as wide: the range from its foot predicts a third of its width
    let wide = lone_post_quality(&f, post(3.0 * f.goal.post_diameter_m, f.goal.height_m));
    // 80 % of the height: its top is where a post's would be 20 % nearer
    let short = lone_post_quality(&f, post(f.goal.post_diameter_m, 0.8 * f.goal.height_m));
    eprintln!("wide: {wide:?}, short: {short:?}");
    for (name, q) in [("wide", wide), ("short", short)] {
        let q = q.map_or(0.0, |x| x.1);
        assert!(q < 0.5 * q_post, "{name}: quality {q} vs a post's {q_post}");
    }
}

#[test]
fn white_object_standing_on_a_line_to_the_image_bottom_is_judged_by_its_foot() {
    // a NAO V6 standing on the halfway line, looking along it: the line runs from the
    // image bottom to a white column standing on it 1.6 m ahead, so the column's white
    // run goes on to the image bottom; its foot is where the white narrows to the line
    let f = FieldMap::spl_2020();
    let pose = Pose2::new(0.0, -2.8, std::f64::consts::FRAC_PI_2);
    let column = |height_m: f64| SceneRobot {
        pose: Pose2::new(0.0, -1.2, 0.0),
        footprint: Footprint::Circle {
            diameter_m: f.goal.post_diameter_m,
        },
        height_m,
        material: Material::White,
    };
    let see = |height_m: f64| {
        let (frame, cam) = render_with_robots(
            &f,
            &pose,
            1.0,
            "nao-v6",
            Some((320, 240)),
            &[column(height_m)],
        );
        let mut d = Scanlines::new(&f, &Params::new()).unwrap();
        let mut out = Percepts::default();
        d.detect(&frame, &cam, &mut out);
        out
    };
    // as tall as a post: a post, ranged within the stated tolerance
    let out = see(f.goal.height_m);
    let ps = posts(&out);
    assert_eq!(ps.len(), 1, "{:?}", out.items);
    let r = 1.6;
    eprintln!("post-height column: range {:.3} m vs {r} m", ps[0].range_m);
    assert!(
        (ps[0].range_m - r).abs() / r < POST_RANGE_TOLERANCE,
        "{:?}",
        ps[0]
    );
    // as tall as a NAO (taller than the camera, so it crosses the horizon): not a post
    let out = see(0.57);
    assert!(posts(&out).is_empty(), "{:?}", out.items);
}

#[test]
fn scanlines_declares_the_kinds_it_reports_on_each_field() {
    use field::{Kinds, ObjectKind as K};
    let reports = |f: &FieldMap| Scanlines::new(f, &Params::new()).unwrap().reports();
    let kinds = |ks: &[K]| ks.iter().fold(Kinds::NONE, |a, &k| a.with(k));
    // box goals (whole goals, never posts), beacons, the orange ball
    assert_eq!(
        reports(&FieldMap::four_legged_2007()),
        kinds(&[K::Goal, K::Beacon, K::Ball])
    );
    // coloured post goals: the posts and the goal they make; no beacons
    assert_eq!(
        reports(&FieldMap::spl_2008()),
        kinds(&[K::Goal, K::Post, K::Ball])
    );
    // two white goals cannot be told apart: posts only; the white SPL ball
    assert_eq!(reports(&FieldMap::spl_2020()), kinds(&[K::Post, K::Ball]));
}

/// Near a box goal: wherever it lies in the image, head still or turning (the turn
/// blurring the picture), and seen askew with the head turned towards it (under many noise
/// seeds), a reported goal is ranged within 30 %, and the goal is reported in most frames.
/// An end column holding only a sliver of a side wall's foot (no carpet right under it),
/// ranged from its length as if it were the whole goal's height, once put such a goal,
/// 1.8 m away, at 8.5–11 m with full quality.
#[test]
fn a_goal_near_by_is_ranged_wherever_it_lies_in_the_image() {
    let f = FieldMap::four_legged_2007();
    let lms = f.landmarks();
    let mut d = Scanlines::new(&f, &Params::new()).unwrap();
    let (mut frames, mut reported, mut bad, mut worst) = (0, 0, 0, (0.0f64, String::new()));
    let mut shoot = |name: &str, pose: Pose2, shot: &Shot<'_>| {
        let lm = lms.iter().find(|l| l.name == name).unwrap();
        let (frame, cam) = common::render(&f, &pose, shot);
        let mut out = Percepts::default();
        d.detect(&frame, &cam, &mut out);
        frames += 1;
        let (r, _) = truth(&pose, lm.position);
        for g in goals(&out).iter().filter(|g| g.landmark == Some(lm.id)) {
            reported += 1;
            let rel = (g.range_m - r).abs() / r;
            bad += usize::from(rel >= 0.3);
            if rel > worst.0 {
                worst = (
                    rel,
                    format!(
                        "{name} from {pose:?}, seed {}: {} m vs {r:.3} m",
                        shot.seed, g.range_m
                    ),
                );
            }
        }
    };
    for (name, toward) in [("goal-opp", 1.0), ("goal-own", -1.0)] {
        let gx = toward * f.field_length_m / 2.0;
        // the body facing the goal, turned by up to 20° either way
        for dist in [1.5, 1.7] {
            for y in [-0.8, 0.0, 0.8] {
                for rate in [0.0, -1.1] {
                    for step in -20..=20 {
                        let (x, y) = (gx - toward * dist, y);
                        let heading = libm::atan2(-y, gx - x) + f64::from(step).to_radians();
                        let shot = Shot {
                            head_yaw_rate_rps: rate,
                            ..Shot::default()
                        };
                        shoot(name, Pose2::new(x, y, heading), &shot);
                    }
                }
            }
        }
        // beside the goal, the body turned away and the head 45° back towards it
        for seed in 1..=10 {
            for k in -3..=3 {
                let y = 0.806 + 0.01 * f64::from(k);
                let pose = Pose2::new(1.204, y, (-65.6f64).to_radians());
                let pose = if toward > 0.0 {
                    pose
                } else {
                    Pose2::new(-pose.x, -pose.y, pose.theta + std::f64::consts::PI)
                };
                let shot = Shot {
                    seed,
                    joints: camera::HeadJoints {
                        yaw_rad: 44.8f64.to_radians(),
                        pitch_rad: 0.0,
                    },
                    head_yaw_rate_rps: -1.1,
                    ..Shot::default()
                };
                shoot(name, pose, &shot);
            }
        }
    }
    eprintln!(
        "{reported} of {frames} frames report the goal, {bad} misranged; worst {:.1} %: {}",
        worst.0 * 100.0,
        worst.1
    );
    assert!(bad == 0, "{bad} misranged, worst: {}", worst.1);
    assert!(reported * 10 >= frames * 9, "{reported} of {frames}");
}
