//! Thin far lines stay continuous: a field line far enough away to be thinner than a pixel
//! in the image is painted with its coverage (anti-aliased), so every image column it
//! crosses shows it, brighter than the carpet, instead of the dashes left where a
//! point-sampled polygon misses the pixel centres.

mod common;

use camera::SensorControls;
use common::{Rig, dump_png};
use field::Pose2;
use glam::DVec3;
use render::{FrameEffects, Lighting, SensorNoise};

/// Luma at column `u`, row `v`.
fn luma(f: &camera::Frame, u: u32, v: u32) -> i32 {
    i32::from(f.data[3 * (v * f.width + u) as usize])
}

#[test]
fn a_far_line_thinner_than_a_pixel_stays_continuous() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.0);
    // the centre line (x = 0) about 2.6 m ahead, a little oblique, so that its image runs
    // across pixel rows
    let pose = Pose2::new(-2.6, 0.2, 0.06);
    let effects = FrameEffects {
        noise: SensorNoise::NONE,
        ..FrameEffects::default()
    };
    let f = rig.render_full(
        pose,
        &[],
        None,
        &[],
        Lighting::default(),
        SensorControls::default(),
        effects,
        1,
    );
    dump_png(&f, "far_centre_line");
    let w = rig.field.line_width_m;
    let (mut checked, mut thin) = (0, 0);
    let mut gaps = Vec::new();
    // walk the line's middle in small steps; every column it crosses must show it
    let mut last_u = None;
    for i in 0..=2000 {
        let y = -0.9 + 1.8 * f64::from(i) / 2000.0;
        let (Some(mid), Some(near), Some(far)) = (
            rig.camera.project_world(&pose, DVec3::new(0.0, y, 0.0)),
            rig.camera
                .project_world(&pose, DVec3::new(-w / 2.0, y, 0.0)),
            rig.camera.project_world(&pose, DVec3::new(w / 2.0, y, 0.0)),
        ) else {
            continue;
        };
        let u = mid.x.floor() as i64;
        if u < 2 || u >= i64::from(f.width) - 2 || Some(u) == last_u {
            continue;
        }
        last_u = Some(u);
        let v = mid.y.floor() as i64;
        if v < 3 || v + 10 >= i64::from(f.height) {
            continue;
        }
        // the line's height in the image at this column
        if (near.y - far.y).abs() < 1.0 {
            thin += 1;
        }
        let (u, v) = (u as u32, v as u32);
        let carpet = luma(&f, u, v + 8);
        let peak = (v - 2..=v + 2).map(|r| luma(&f, u, r)).max().unwrap();
        checked += 1;
        if peak - carpet < 8 {
            gaps.push((u, peak - carpet));
        }
    }
    assert!(checked > 100, "{checked} columns checked");
    assert!(
        thin * 10 > checked * 9,
        "{thin} of {checked} columns under a pixel"
    );
    assert!(
        gaps.is_empty(),
        "gaps in the line at columns (u, contrast): {gaps:?}"
    );
}
