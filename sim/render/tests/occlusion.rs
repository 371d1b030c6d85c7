//! Painter's order: a ball behind a robot must be hidden, and drawn again when the robot
//! moves away or stands behind it. Occlusion is what makes detections fail in crowds.

mod common;

use common::Rig;
use field::{Footprint, Material, Pose2};
use glam::DVec3;
use render::SceneRobot;

fn is_orange(px: [u8; 3]) -> bool {
    px[2] > 160 && px[1] < 110
}

fn orange_pixels(f: &camera::Frame) -> usize {
    f.data
        .chunks_exact(3)
        .filter(|p| is_orange([p[0], p[1], p[2]]))
        .count()
}

fn robot_at(x: f64, y: f64) -> SceneRobot {
    SceneRobot {
        pose: Pose2::new(x, y, 0.0),
        footprint: Footprint::Box {
            length_m: 0.30,
            width_m: 0.18,
        },
        height_m: 0.30,
        material: Material::RobotBody,
    }
}

#[test]
fn ball_behind_a_robot_is_hidden_and_reappears_when_the_robot_moves() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.1);
    let pose = Pose2::new(0.0, 0.0, 0.0);
    let ball = Some(DVec3::new(1.2, 0.0, 0.0425));
    let free = rig.render(pose, &[], ball);
    assert!(orange_pixels(&free) > 50, "{}", orange_pixels(&free));
    let hidden = rig.render(pose, &[robot_at(0.6, 0.0)], ball);
    assert_eq!(orange_pixels(&hidden), 0);
    let moved = rig.render(pose, &[robot_at(0.6, 0.8)], ball);
    assert_eq!(orange_pixels(&moved), orange_pixels(&free));
}

#[test]
fn ball_in_front_of_a_robot_is_drawn_over_it() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.1);
    let pose = Pose2::new(0.0, 0.0, 0.0);
    let ball = Some(DVec3::new(0.6, 0.0, 0.0425));
    let free = rig.render(pose, &[], ball);
    let front = rig.render(pose, &[robot_at(1.2, 0.0)], ball);
    assert!(orange_pixels(&free) > 100);
    assert_eq!(orange_pixels(&front), orange_pixels(&free));
}
