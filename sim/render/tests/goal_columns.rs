//! The renderer must put things where the camera model says they are: project the goal's
//! posts with `CameraModel::project_world` and check the goal colour in exactly those
//! columns (and not beside them). Catches any mismatch between the renderer's and the
//! model's geometry (axes, signs, principal point).

mod common;

use common::Rig;
use field::{FieldMap, Pose2};
use glam::DVec3;

/// Sky-blue in YCbCr / YUV: Cb far above neutral.
fn is_sky_blue(px: [u8; 3]) -> bool {
    px[1] > 150 && px[2] < 128
}

#[test]
fn spl_2008_posts_appear_in_the_projected_columns() {
    let mut rig = Rig::new(FieldMap::spl_2008(), "nao-v3");
    rig.head(0.0, 0.0);
    let pose = Pose2::new(0.6, 0.0, 0.0);
    let f = rig.render(pose, &[], None);
    let g = -rig.field.own_goal_line_x();
    let z = rig.field.goal.height_m / 2.0;
    let mut us = vec![];
    for y in [0.7, -0.7] {
        let px = rig
            .camera
            .project_world(&pose, DVec3::new(g, y, z))
            .unwrap();
        assert!(rig.camera.intrinsics().contains(px), "{px}");
        let (u, v) = (px.x as u32, px.y as u32);
        assert!(
            is_sky_blue(f.pixel(u, v)),
            "post column {u} row {v}: {:?}",
            f.pixel(u, v)
        );
        us.push((u, v));
    }
    // between the posts (under the crossbar) the background shows
    let (mid, v) = ((us[0].0 + us[1].0) / 2, us[0].1);
    assert!(!is_sky_blue(f.pixel(mid, v)), "{:?}", f.pixel(mid, v));
    // a post's half width is ~fx·0.05/2 m ≈ 9 px: 20 px outside is background
    assert!(!is_sky_blue(f.pixel(us[0].0 - 20, v)));
    assert!(!is_sky_blue(f.pixel(us[1].0 + 20, v)));
}

#[test]
fn box_goal_back_wall_fills_the_columns_between_its_projected_corners() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.0);
    let pose = Pose2::new(1.2, -0.2, 0.1);
    let f = rig.render(pose, &[], None);
    let g = &rig.field.goal;
    let xb = -rig.field.own_goal_line_x() + g.depth_m;
    let z = g.height_m / 2.0;
    let l = rig
        .camera
        .project_world(&pose, DVec3::new(xb, g.post_centre_y_m, z))
        .unwrap();
    let r = rig
        .camera
        .project_world(&pose, DVec3::new(xb, -g.post_centre_y_m, z))
        .unwrap();
    let v = l.y.round() as u32;
    let (ul, ur) = (l.x.ceil() as u32 + 1, r.x.floor() as u32 - 1);
    assert!(ur > ul + 20, "{ul} {ur}");
    let blue = (ul..ur).filter(|&u| is_sky_blue(f.pixel(u, v))).count();
    assert_eq!(
        blue,
        (ur - ul) as usize,
        "every column of the back wall is goal colour"
    );
    // outside the goal: beyond the outer front corners of the side walls
    let outer = g.post_centre_y_m + g.post_diameter_m / 2.0;
    let gx = -rig.field.own_goal_line_x();
    let proj = |x: f64, y: f64| {
        rig.camera
            .project_world(&pose, DVec3::new(x, y, z))
            .unwrap()
            .x
    };
    let left = proj(gx, outer).min(proj(xb, outer));
    let right = proj(gx, -outer).max(proj(xb, -outer));
    for u in [left.floor() as u32 - 3, right.ceil() as u32 + 3] {
        assert!(!is_sky_blue(f.pixel(u, v)), "column {u} outside the goal");
    }
    for u in [left.ceil() as u32 + 1, right.floor() as u32 - 1] {
        assert!(is_sky_blue(f.pixel(u, v)), "column {u} on a side wall");
    }
}
