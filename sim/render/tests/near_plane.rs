//! Near-plane clipping and robustness: the carpet and lines extend behind the camera in
//! almost every frame, and robots stand next to posts and on lines. Rendering must never
//! panic, objects behind the camera must not leak into the image, and objects touching
//! the camera must fill it.

mod common;

use common::Rig;
use field::{FieldMap, Footprint, Material, Pose2};
use glam::DVec3;
use proptest::prelude::*;
use render::SceneRobot;

fn valid_ycbcr(f: &camera::Frame) -> bool {
    f.data.len() == (f.width * f.height * 3) as usize
        && f.data.chunks_exact(3).all(|p| {
            (16..=235).contains(&p[0]) && (16..=240).contains(&p[1]) && (16..=240).contains(&p[2])
        })
}

#[test]
fn camera_touching_a_post_sees_the_post_in_the_middle() {
    let mut rig = Rig::new(FieldMap::spl_2008(), "nao-v3");
    rig.head(0.0, 0.0);
    let post = DVec3::new(-rig.field.own_goal_line_x(), 0.7, 0.0);
    // camera centre ~2 cm in front of the post's surface
    let fwd = rig.camera.position_in_robot().x;
    let pose = Pose2::new(post.x - 0.05 - 0.02 - fwd, post.y, 0.0);
    let f = rig.render(pose, &[], None);
    let c = f.pixel(f.width / 2, f.height / 2);
    assert!(c[1] > 150, "sky-blue post fills the centre: {c:?}");
}

#[test]
fn robot_standing_on_a_line_sees_it_and_the_carpet() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 1.2);
    // on the halfway line, looking along it
    let f = rig.render(
        Pose2::new(0.0, -1.0, std::f64::consts::FRAC_PI_2),
        &[],
        None,
    );
    let white = f.data.chunks_exact(3).filter(|p| p[0] > 150).count();
    let green = f
        .data
        .chunks_exact(3)
        .filter(|p| p[0] < 110 && p[1] < 128)
        .count();
    assert!(white > 500 && green > 500, "white {white} green {green}");
}

#[test]
fn robot_behind_the_camera_is_not_drawn() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.2);
    let pose = Pose2::new(0.5, 0.5, 0.3);
    let behind = SceneRobot {
        pose: Pose2::new(0.5 - 0.4 * libm::cos(0.3), 0.5 - 0.4 * libm::sin(0.3), 0.0),
        footprint: Footprint::Box {
            length_m: 0.3,
            width_m: 0.18,
        },
        height_m: 0.3,
        material: Material::RobotDark,
    };
    assert_eq!(
        rig.render(pose, &[behind], None),
        rig.render(pose, &[], None)
    );
}

#[test]
fn same_seed_same_frame_other_seed_other_noise() {
    let mut rig = Rig::aibo();
    let pose = Pose2::new(-1.0, 0.3, 0.4);
    let l = render::Lighting::default();
    let s = camera::SensorControls::default();
    let e = render::FrameEffects::default();
    let a = rig.render_full(pose, &[], None, &[], l, s, e, 5);
    let b = rig.render_full(pose, &[], None, &[], l, s, e, 5);
    let c = rig.render_full(pose, &[], None, &[], l, s, e, 6);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
    #[test]
    fn rendering_never_panics_on_the_carpet(
        fi in 0usize..3, x in -1.0f64..1.0, y in -1.0f64..1.0, t in -3.2f64..3.2,
        yaw in -2.0f64..2.0, pitch in -0.6f64..1.3, bx in -1.0f64..1.0, by in -1.0f64..1.0,
    ) {
        let field = FieldMap::preset(FieldMap::PRESETS[fi]).unwrap();
        let robot = if fi == 0 { "aibo-ers7" } else { "nao-v3" };
        let half = field.carpet_half_extent();
        let mut rig = Rig::new(field, robot);
        rig.head(yaw, pitch);
        let pose = Pose2::new(x * half.x, y * half.y, t);
        let other = SceneRobot {
            pose: Pose2::new(bx * half.x, by * half.y, t * 0.7),
            footprint: Footprint::Circle { diameter_m: 0.3 },
            height_m: 0.5,
            material: Material::RobotBody,
        };
        let ball = Some(DVec3::new(by * half.x, bx * half.y, 0.05));
        let f = rig.render(pose, &[other], ball);
        if fi == 0 {
            prop_assert!(valid_ycbcr(&f));
        } else {
            prop_assert_eq!(f.data.len(), (f.width * f.height * 3) as usize);
        }
    }
}
