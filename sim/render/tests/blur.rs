//! Motion blur: a head turning during the exposure smears vertical edges horizontally by
//! |yaw rate| · exposure · fx pixels; a still head keeps them sharp.

mod common;

use camera::SensorControls;
use common::Rig;
use field::{FieldMap, Pose2};
use render::{FrameEffects, Lighting, SensorNoise};

/// Columns of the post's mid-height row whose Cb lies strictly between background and
/// post (the smeared edge), in a noise-free frame.
fn edge_columns(yaw_rate: f64, extra: f64) -> usize {
    let mut rig = Rig::new(FieldMap::spl_2008(), "nao-v3");
    rig.head(0.0, 0.0);
    let sensor = SensorControls::default();
    let f = rig.render_full(
        Pose2::new(1.0, 0.7, 0.0),
        &[],
        None,
        &[],
        Lighting::default(),
        sensor,
        FrameEffects {
            head_yaw_rate_rps: yaw_rate,
            extra_blur_px: extra,
            noise: SensorNoise::NONE,
        },
        3,
    );
    // the post stands in the image centre; row at ~its mid-height (above the horizon)
    let v = f.height / 2 - 10;
    let row: Vec<u8> = (0..f.width).map(|u| f.pixel(u, v)[1]).collect();
    let post = row[(f.width / 2) as usize];
    let bg = row[5];
    assert!(post > bg + 40, "post {post} background {bg}");
    row.iter().filter(|&&c| c > bg + 3 && c < post - 3).count()
}

#[test]
fn fast_head_yaw_smears_a_post_edge_over_more_columns() {
    let still = edge_columns(0.0, 0.0);
    let fast = edge_columns(3.0, 0.0); // 3 rad/s · 10 ms · fx ≈ 11 px
    assert!(still <= 4, "still {still}");
    assert!(fast >= 12, "fast {fast}");
}

#[test]
fn extra_blur_widens_edges_too() {
    assert!(edge_columns(0.0, 8.0) >= 10);
}
