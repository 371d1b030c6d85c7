//! The visibility model against the renderer's pixels: what `render::visibility` says
//! the camera sees of an object must be what the rendered frame shows of it. An object's
//! pixels are found exactly by rendering the scene twice with the object in two colours
//! (same noise stream, no blur): the pixels that differ are the object's, as drawn.

mod common;

use common::Rig;
use field::{FieldMap, Footprint, Material, Pose2};
use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use render::Clutter;
use render::SceneRobot;
use render::visibility::{Target, Visibility};

/// Which landmark (by map index) a name is.
fn index(field: &FieldMap, name: &str) -> usize {
    field
        .landmarks()
        .iter()
        .position(|l| l.name == name)
        .unwrap()
}

/// The field with the landmark `name` painted in another colour.
fn recoloured(field: &FieldMap, name: &str) -> FieldMap {
    let mut f = field.clone();
    let l = &field.landmarks()[index(field, name)];
    match l.kind {
        field::LandmarkKind::Goal { end } | field::LandmarkKind::Post { end, .. } => {
            if end == field::preset::End::Own {
                f.own_goal_material = Material::ClutterRed;
            } else {
                f.opp_goal_material = Material::ClutterRed;
            }
        }
        field::LandmarkKind::Beacon { .. } => {
            for b in &mut f.beacons {
                if (glam::DVec2::new(b.x_m, b.y_m) - l.position).length() < 1e-9 {
                    for band in &mut b.bands {
                        band.0 = Material::ClutterRed;
                    }
                }
            }
        }
    }
    f
}

/// Pixels of landmark `name` in the frame of `rig` at `pose` with `robots` and `panels`.
fn pixels(
    rig: &mut Rig,
    name: &str,
    pose: Pose2,
    robots: &[SceneRobot],
    panels: &[Clutter],
) -> usize {
    let field = rig.field.clone();
    let render = |rig: &mut Rig| {
        rig.render_full(
            pose,
            robots,
            None,
            panels,
            render::Lighting::default(),
            camera::SensorControls::default(),
            render::FrameEffects::default(),
            1,
        )
    };
    let a = render(rig);
    rig.field = recoloured(&field, name);
    let b = render(rig);
    rig.field = field;
    a.data
        .chunks_exact(3)
        .zip(b.data.chunks_exact(3))
        .filter(|(p, q)| p != q)
        .count()
}

/// The model's counts for landmark `name`.
fn model(
    rig: &Rig,
    name: &str,
    pose: Pose2,
    robots: &[SceneRobot],
    panels: &[Clutter],
) -> render::visibility::Seen {
    let scene = render::Scene {
        field: &rig.field,
        clutter: &[],
        robots,
        ball: None,
        occluders: panels,
        lighting: render::Lighting::default(),
    };
    let mut v = Visibility::new();
    v.begin(&scene, &rig.camera, &pose);
    v.measure(Target::Landmark(index(&rig.field, name)))
}

fn aibo_robot(x: f64, y: f64, heading: f64) -> SceneRobot {
    SceneRobot {
        pose: Pose2::new(x, y, heading),
        footprint: Footprint::Box {
            length_m: 0.30,
            width_m: 0.18,
        },
        height_m: 0.30,
        material: Material::RobotBody,
    }
}

#[test]
fn a_goal_seen_between_two_robots_is_partly_visible_as_in_the_image() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.0);
    let pose = Pose2::new(0.8, 0.0, 0.0);
    let robots = [aibo_robot(1.9, 0.22, 0.0), aibo_robot(1.9, -0.22, 0.0)];
    let free = pixels(&mut rig, "goal-opp", pose, &[], &[]);
    let seen = pixels(&mut rig, "goal-opp", pose, &robots, &[]);
    let m = model(&rig, "goal-opp", pose, &robots, &[]);
    eprintln!("pixels {seen}/{free}, model {m:?} {}", m.fraction());
    assert!(free > 500);
    let px = seen as f64 / free as f64;
    assert!(px > 0.1 && px < 0.9, "the gap shows part of the goal: {px}");
    assert!(
        (m.fraction() - px).abs() < 0.1,
        "model {} vs pixels {px}",
        m.fraction()
    );
}

#[test]
fn a_beacon_behind_a_panel_is_not_visible_and_not_in_the_image() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.0);
    let field = rig.field.clone();
    let b = &field.beacons[0];
    let name = field.landmarks()[index(&field, "beacon-left")].name.clone();
    let target = field.landmarks()[index(&field, &name)].position;
    // the robot 2 m from the beacon, looking at it; a 4 m wall half way
    let dir = (target - glam::DVec2::new(b.x_m, b.y_m - 2.0)).normalize();
    let at = target - dir * 2.0;
    let pose = Pose2::new(at.x, at.y, libm::atan2(dir.y, dir.x));
    let mid = (at + target) / 2.0;
    let wall = [Clutter {
        from_m: (mid + dir.perp() * 2.0).to_array(),
        to_m: (mid - dir.perp() * 2.0).to_array(),
        bottom_m: 0.0,
        top_m: 1.5,
        material: Material::Border,
    }];
    assert!(pixels(&mut rig, &name, pose, &[], &[]) > 100);
    assert!(model(&rig, &name, pose, &[], &[]).fraction() > 0.99);
    assert_eq!(pixels(&mut rig, &name, pose, &[], &wall), 0);
    let m = model(&rig, &name, pose, &[], &wall);
    assert_eq!((m.fraction(), m.unoccluded_fraction()), (0.0, 0.0), "{m:?}");
    assert_eq!(m.in_image_fraction(), 1.0, "{m:?}");
}

#[test]
fn a_robot_occludes_by_its_footprint_not_its_bounding_circle() {
    // a 0.30 x 0.18 m box robot beside the line of sight: the sight line passes 0.12 m
    // from its centre, inside its bounding circle (0.17 m) but outside its side (0.09 m)
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.0);
    let pose = Pose2::new(0.8, 0.0, 0.0);
    let name = "post-opp-left";
    let post = rig.field.landmarks()[index(&rig.field, name)].position;
    let at = pose.position() + (post - pose.position()) * 0.5;
    let side = (post - pose.position()).normalize().perp();
    let robot = [aibo_robot(
        at.x + side.x * 0.12,
        at.y + side.y * 0.12,
        libm::atan2(post.y, post.x - 0.8),
    )];
    let m = model(&rig, "goal-opp", pose, &robot, &[]);
    let free = model(&rig, "goal-opp", pose, &[], &[]);
    assert!(m.fraction() > 0.0 && free.fraction() == 1.0);
    // the post's own column: the model sees it all, as the image does
    let line = robot[0].pose.position() - at;
    assert!(line.length() < robot[0].footprint.bounding_radius_m());
    let pm = {
        let scene = render::Scene {
            field: &rig.field,
            clutter: &[],
            robots: &robot,
            ball: None,
            occluders: &[],
            lighting: render::Lighting::default(),
        };
        let mut v = Visibility::new();
        v.begin(&scene, &rig.camera, &pose);
        v.measure(Target::Landmark(index(&rig.field, name)))
    };
    assert!(pm.fraction() > 0.9, "{pm:?}");
}

/// Random robots and panels in front of the camera on every field: for each goal and
/// beacon wholly in the image, the model's share of it left unoccluded matches the
/// share of its pixels the occluders leave.
#[test]
fn the_model_agrees_with_the_rendered_pixels_in_random_crowds() {
    let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(5, "visibility-test"));
    let mut errors = Vec::new();
    let mut partial = 0;
    for (field, robot) in [
        (FieldMap::four_legged_2007(), "aibo-ers7"),
        (FieldMap::spl_2008(), "nao-v3"),
    ] {
        let mut rig = Rig::new(field, robot);
        rig.head(0.0, 0.0);
        let names: Vec<String> = rig
            .field
            .landmarks()
            .iter()
            .filter(|l| !matches!(l.kind, field::LandmarkKind::Post { .. }))
            .map(|l| l.name.clone())
            .collect();
        let marks: Vec<glam::DVec2> = rig.field.landmarks().iter().map(|l| l.position).collect();
        for _ in 0..40 {
            // looking roughly at a random goal or beacon
            let at = glam::DVec2::new(rng.random_range(-1.5..1.5), rng.random_range(-1.0..1.0));
            let to = marks[rng.random_range(0..marks.len())] - at;
            let heading = libm::atan2(to.y, to.x) + rng.random_range(-0.3..0.3);
            let pose = Pose2::new(at.x, at.y, heading);
            let ahead =
                |d: f64, s: f64| pose.position() + pose.heading() * d + pose.heading().perp() * s;
            let robots: Vec<SceneRobot> = (0..3)
                .map(|_| {
                    let p = ahead(rng.random_range(0.5..2.5), rng.random_range(-0.8..0.8));
                    aibo_robot(p.x, p.y, rng.random_range(-3.1..3.1))
                })
                .collect();
            let a = ahead(rng.random_range(1.0..3.0), rng.random_range(-1.0..0.0));
            let b = a + pose.heading().perp() * rng.random_range(0.2..0.6);
            let panels = [Clutter {
                from_m: a.to_array(),
                to_m: b.to_array(),
                bottom_m: 0.0,
                top_m: rng.random_range(0.1..0.6),
                material: Material::Border,
            }];
            for name in &names {
                let free_m = model(&rig, name, pose, &[], &[]);
                if free_m.fraction() == 0.0 || free_m.in_image_fraction() < 1.0 {
                    continue;
                }
                let free_px = pixels(&mut rig, name, pose, &[], &[]);
                if free_px < 40 {
                    continue;
                }
                let occ_px = pixels(&mut rig, name, pose, &robots, &panels);
                let occ_m = model(&rig, name, pose, &robots, &panels);
                let px = occ_px as f64 / free_px as f64;
                let m = occ_m.fraction() / free_m.fraction();
                errors.push((m - px).abs());
                partial += usize::from(px > 0.05 && px < 0.95);
                assert!(
                    (m - px).abs() < 0.12,
                    "{name} at {pose:?}: model {m:.3}, pixels {px:.3}"
                );
            }
        }
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let max = errors.iter().copied().fold(0.0, f64::max);
    eprintln!(
        "{} objects ({partial} partly occluded), |model - pixels| mean {mean:.3}, max {max:.3}",
        errors.len()
    );
    assert!(partial >= 10, "{partial} partly occluded objects compared");
    assert!(mean < 0.03, "mean error {mean}");
}

#[test]
fn the_ball_behind_a_robot_is_hidden_and_beside_it_seen() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.1);
    let pose = Pose2::new(0.0, 0.0, 0.0);
    let ball = Some(DVec3::new(1.2, 0.0, 0.0425));
    let measure = |robots: &[SceneRobot]| {
        let scene = render::Scene {
            field: &rig.field,
            clutter: &[],
            robots,
            ball,
            occluders: &[],
            lighting: render::Lighting::default(),
        };
        let mut v = Visibility::new();
        v.begin(&scene, &rig.camera, &pose);
        v.measure(Target::Ball)
    };
    assert_eq!(measure(&[]).fraction(), 1.0);
    assert_eq!(measure(&[aibo_robot(0.6, 0.0, 0.0)]).fraction(), 0.0);
    assert_eq!(measure(&[aibo_robot(0.6, 0.8, 0.0)]).fraction(), 1.0);
}

#[test]
fn a_sliver_of_a_goal_at_the_image_border_is_seen_exactly_when_the_image_shows_it() {
    // turning away from the goal until it leaves the image: the model says some of it is
    // visible exactly in the frames whose pixels show some of it
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.0);
    let mut border = 0;
    for k in 0..100 {
        let pose = Pose2::new(0.8, 0.2, 0.56 + 0.0005 * f64::from(k));
        let px = pixels(&mut rig, "goal-opp", pose, &[], &[]);
        let m = model(&rig, "goal-opp", pose, &[], &[]);
        assert_eq!(
            px > 0,
            m.fraction() > 0.0,
            "heading {:.2}: {px} pixels, {m:?}",
            pose.theta
        );
        border += usize::from(px > 0 && px < 60);
    }
    assert!(border >= 3, "{border} frames with a sliver");
}
