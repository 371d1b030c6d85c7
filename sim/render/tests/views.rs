//! Whole frames from typical poses: the picture must look like a RoboCup field (mostly
//! green below the horizon, white lines, goal and beacon colours, dark above the walls),
//! and every pixel must be a legal value of the colour space. With `FIELDSIM_DUMP_DIR`
//! set, the frames are written as PNGs for a human to look at.

mod common;

use camera::ColourSpace;
use common::{Rig, dump_png, dump_rgb};
use field::{FieldMap, Footprint, Material, Pose2};
use glam::DVec3;
use render::Scene;
use render::{SceneRobot, render_top_view};

/// Fraction of pixels in rows `y0..y1` whose RGB is "green" (g dominates clearly).
fn green_fraction(f: &camera::Frame, y0: u32, y1: u32) -> f64 {
    let rgb = f.to_rgb8();
    let mut n = 0;
    let mut g = 0;
    for y in y0..y1 {
        for x in 0..f.width {
            let i = ((y * f.width + x) * 3) as usize;
            let (r, gg, b) = (rgb[i] as i32, rgb[i + 1] as i32, rgb[i + 2] as i32);
            n += 1;
            if gg > r + 30 && gg > b + 30 {
                g += 1;
            }
        }
    }
    f64::from(g) / f64::from(n)
}

#[test]
fn aibo_view_of_goal_and_beacon_is_mostly_carpet_below_the_horizon() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.15);
    let robots = [SceneRobot {
        pose: Pose2::new(-0.8, 0.3, 2.5),
        footprint: Footprint::Box {
            length_m: 0.3,
            width_m: 0.18,
        },
        height_m: 0.3,
        material: Material::RobotBody,
    }];
    let f = rig.render(
        Pose2::new(-2.0, 0.8, 0.17),
        &robots,
        Some(DVec3::new(-1.2, 0.6, 0.0425)),
    );
    dump_png(&f, "aibo_goal_beacon");
    assert_eq!(f.colour_space, ColourSpace::YCbCr);
    assert!(f.data.chunks_exact(3).all(|p| (16..=235).contains(&p[0])));
    assert!(green_fraction(&f, 120, 160) > 0.5);
}

#[test]
fn nao_views_show_carpet_and_dark_ceiling() {
    for (name, field) in [
        ("spl2008", FieldMap::spl_2008()),
        ("spl2020", FieldMap::spl_2020()),
    ] {
        let mut rig = Rig::new(field, "nao-v3");
        rig.head(0.2, 0.25);
        let f = rig.render(
            Pose2::new(1.5, -1.0, 0.3),
            &[],
            Some(DVec3::new(2.3, -0.6, 0.05)),
        );
        dump_png(&f, &format!("nao_{name}"));
        assert!(green_fraction(&f, 180, 240) > 0.5, "{name}");
        // looking up: the top rows show walls / ceiling, not carpet
        rig.head(0.0, -0.6);
        let f = rig.render(Pose2::new(0.0, 0.0, 0.0), &[], None);
        dump_png(&f, &format!("nao_{name}_up"));
        assert!(green_fraction(&f, 0, 20) < 0.05, "{name}");
    }
}

#[test]
fn top_view_shows_green_carpet_and_both_markers() {
    let field = FieldMap::four_legged_2007();
    let scene = Scene {
        ball: Some(DVec3::new(0.5, 0.5, 0.04)),
        ..Scene::of_field(&field)
    };
    let truth = Pose2::new(-1.0, 0.5, 0.3);
    let est = Pose2::new(-0.6, 0.2, 0.5);
    let t = render_top_view(&scene, 50.0, &truth, Some(&est));
    dump_rgb(&t.rgb, t.width, t.height, "top");
    assert_eq!(t.rgb.len(), (t.width * t.height * 3) as usize);
    let at = |x: f64, y: f64| {
        let px = ((x + 4.0) * 50.0) as u32;
        let py = ((3.0 - y) * 50.0) as u32;
        let i = ((py * t.width + px) * 3) as usize;
        [t.rgb[i], t.rgb[i + 1], t.rgb[i + 2]]
    };
    let c = at(1.5, -1.0);
    assert!(c[1] > c[0] + 30 && c[1] > c[2] + 30, "carpet {c:?}");
    let back = truth.position() - truth.heading() * 0.06;
    assert_eq!(at(back.x, back.y), [0, 0, 0], "truth marker");
    let m = at(-0.6 + 0.10, 0.2);
    assert_eq!(m, [255, 0, 255], "estimate ring");
}
