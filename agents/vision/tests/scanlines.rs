//! The scan-line detector on frames from the real renderer (a dev-dependency through
//! `camera`): from known poses it must measure a fully visible goal's distance within
//! 15 %, name the goal and the beacons correctly (the band order tells left from right),
//! and — with the static nominal thresholds — lose the goal under strong darkening, which
//! is why automatic calibration is needed. On spl-2020 (white goals) it must find the two
//! white posts of a goal in view with a NAO camera (ambiguous: `landmark: None`) and take
//! no field line for a post.

mod common;

use camera::{CameraModel, Frame};
use common::Shot;
use field::preset::{Field, LandmarkKind};
use field::{Footprint, Material, ObjectKind, Params, Percept, Percepts, Pose2};
use glam::DVec2;
use render::SceneRobot;
use vision::Scanlines;

/// Stated tolerance on the distance to a fully visible goal.
const GOAL_TOLERANCE: f64 = 0.15;

/// Stated tolerances on a white post: relative range, bearing (degrees).
const POST_RANGE_TOLERANCE: f64 = 0.15;
const POST_BEARING_TOLERANCE_DEG: f64 = 3.0;

fn render(field: &Field, pose: &Pose2, illuminance: f64) -> (Frame, CameraModel) {
    render_on(field, pose, illuminance, "aibo-ers7", None)
}

/// Renders from `robot_name`'s camera (its own preset), at `size` if given (the
/// spl-2020 scenarios use the NAO V6 camera at 320 × 240).
fn render_on(
    field: &Field,
    pose: &Pose2,
    illuminance: f64,
    robot_name: &str,
    size: Option<(u32, u32)>,
) -> (Frame, CameraModel) {
    render_with_robots(field, pose, illuminance, robot_name, size, &[])
}

fn render_with_robots(
    field: &Field,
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

fn detect(field: &Field, pose: &Pose2, illuminance: f64) -> Percepts {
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
    let f = Field::four_legged_2007();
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

#[test]
fn beacon_band_order_tells_left_from_right() {
    let f = Field::four_legged_2007();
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
    let f = Field::four_legged_2007();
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
    let f = Field::spl_2020();
    let pose = Pose2::new(2.0, 0.0, 0.0);
    assert!(goals(&detect(&f, &pose, 1.0)).is_empty());
}

fn detect_nao(field: &Field, pose: &Pose2) -> Percepts {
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
    let f = Field::spl_2020();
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
    let f = Field::spl_2020();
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
fn no_posts_on_fields_with_coloured_goals() {
    let f = Field::spl_2008();
    let out = detect_nao(&f, &Pose2::new(1.5, 0.0, 0.0));
    assert!(posts(&out).is_empty(), "{:?}", out.items);
    assert_eq!(goals(&out).len(), 1, "the coloured goal is still found");
}

#[test]
fn white_object_shorter_than_a_post_is_not_a_post() {
    // a white box of a NAO's size (0.57 m, taller than the camera, so it crosses the
    // horizon) 2 m ahead on carpet (off the halfway line, so carpet is visible below
    // it), no goal in view: its implied height is ~70 % of the post's
    let f = Field::spl_2020();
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
