//! The light and sensor model, observed the way a detector sees it: through Y, Cb, Cr of a
//! carpet patch. Darkness lowers Y and raises relative noise; colour temperature shifts
//! chroma; a gradient brightens one side; exposure acts like illuminance; and a fixed
//! colour box calibrated at nominal light fails under strong changes (what the detection
//! issue's automatic calibration must fix).

mod common;

use camera::SensorControls;
use common::{Rig, stats};
use field::Pose2;
use render::Lighting;

/// A clean carpet patch in front of the robot: rows and columns of the patch.
const PATCH: (u32, u32, u32, u32) = (50, 70, 160, 130);

/// AIBO looking down at the carpet at (≈ −1.0, −1.0), away from every line.
fn carpet_rig() -> (Rig, Pose2) {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.5);
    (rig, Pose2::new(-1.5, -1.0, 0.0))
}

fn lit(illuminance: f64) -> Lighting {
    Lighting {
        illuminance,
        ..Lighting::default()
    }
}

fn patch(f: &camera::Frame, ch: usize) -> (f64, f64) {
    stats(f, PATCH.0, PATCH.1, PATCH.2, PATCH.3, ch)
}

/// σ/mean of Y above the studio-range black level.
fn relative_noise(f: &camera::Frame) -> f64 {
    let (m, s) = patch(f, 0);
    s / (m - 16.0)
}

#[test]
fn patch_is_carpet_green() {
    let (mut rig, pose) = carpet_rig();
    let f = rig.render_lit(pose, lit(1.0), SensorControls::default());
    let rgb = f.to_rgb8();
    let i = ((100 * f.width + 100) * 3) as usize;
    assert!(
        rgb[i + 1] > rgb[i] + 40 && rgb[i + 1] > rgb[i + 2] + 40,
        "{:?}",
        &rgb[i..i + 3]
    );
}

#[test]
fn darker_scene_lowers_luma_and_raises_relative_noise() {
    let (mut rig, pose) = carpet_rig();
    let bright = rig.render_lit(pose, lit(1.0), SensorControls::default());
    let dark = rig.render_lit(pose, lit(0.15), SensorControls::default());
    assert!(patch(&dark, 0).0 < patch(&bright, 0).0 - 20.0);
    assert!(
        relative_noise(&dark) > 1.5 * relative_noise(&bright),
        "{} vs {}",
        relative_noise(&dark),
        relative_noise(&bright)
    );
}

#[test]
fn raising_gain_raises_absolute_noise() {
    let (mut rig, pose) = carpet_rig();
    let base = rig.render_lit(pose, lit(1.0), SensorControls::default());
    // same signal: a quarter of the light, four times the gain
    let gained = rig.render_lit(
        pose,
        lit(0.25),
        SensorControls {
            gain: 4.0,
            ..SensorControls::default()
        },
    );
    assert!((patch(&gained, 0).0 - patch(&base, 0).0).abs() < 1.0);
    assert!(patch(&gained, 0).1 > 2.0 * patch(&base, 0).1);
}

#[test]
fn warm_light_raises_cr_and_lowers_cb_cold_light_the_reverse() {
    let (mut rig, pose) = carpet_rig();
    let at = |rig: &mut Rig, k: f64| {
        let f = rig.render_lit(
            pose,
            Lighting {
                colour_temperature_k: k,
                ..Lighting::default()
            },
            SensorControls::default(),
        );
        (patch(&f, 1).0, patch(&f, 2).0)
    };
    let (cb0, cr0) = at(&mut rig, 5000.0);
    let (cb_w, cr_w) = at(&mut rig, 3000.0);
    let (cb_c, cr_c) = at(&mut rig, 9000.0);
    assert!(
        cr_w > cr0 + 3.0 && cb_w < cb0 - 3.0,
        "{cb0} {cr0} / {cb_w} {cr_w}"
    );
    assert!(
        cr_c < cr0 - 3.0 && cb_c > cb0 + 3.0,
        "{cb0} {cr0} / {cb_c} {cr_c}"
    );
}

#[test]
fn gradient_brightens_the_window_side_of_the_carpet() {
    let mut rig = Rig::aibo();
    rig.head(0.0, 0.5);
    // point-symmetric views of the same kind of carpet at x ≈ +2 and x ≈ −2
    let east = Pose2::new(1.5, 1.2, 0.0);
    let west = Pose2::new(-1.5, -1.2, std::f64::consts::PI);
    let grad = Lighting {
        gradient: 0.5,
        gradient_direction_rad: 0.0,
        ..Lighting::default()
    };
    let s = SensorControls::default();
    let (ye, yw) = (
        patch(&rig.render_lit(east, grad, s), 0).0,
        patch(&rig.render_lit(west, grad, s), 0).0,
    );
    assert!(ye > yw + 15.0, "{ye} {yw}");
    let flat = Lighting::default();
    let (fe, fw) = (
        patch(&rig.render_lit(east, flat, s), 0).0,
        patch(&rig.render_lit(west, flat, s), 0).0,
    );
    assert!((fe - fw).abs() < 1.0, "{fe} {fw}");
    assert!(ye > fe + 5.0 && yw < fw - 5.0);
}

#[test]
fn nominal_colour_box_fails_under_strong_light_changes() {
    let (mut rig, pose) = carpet_rig();
    let nominal = rig.render_lit(pose, lit(1.0), SensorControls::default());
    // calibrate a fixed YCbCr box at nominal light: mean ± 3σ + 4 per channel
    let bx: Vec<(f64, f64)> = (0..3)
        .map(|c| {
            let (m, s) = patch(&nominal, c);
            (m - 3.0 * s - 4.0, m + 3.0 * s + 4.0)
        })
        .collect();
    let inside = |f: &camera::Frame| {
        let mut n = 0;
        let mut k = 0;
        for y in PATCH.1..PATCH.3 {
            for x in PATCH.0..PATCH.2 {
                let p = f.pixel(x, y);
                n += 1;
                if (0..3).all(|c| (bx[c].0..=bx[c].1).contains(&f64::from(p[c]))) {
                    k += 1;
                }
            }
        }
        f64::from(k) / f64::from(n)
    };
    assert!(inside(&nominal) > 0.95, "{}", inside(&nominal));
    for level in [0.25, 4.0] {
        let f = rig.render_lit(pose, lit(level), SensorControls::default());
        assert!(inside(&f) < 0.05, "illuminance {level}: {}", inside(&f));
    }
}

#[test]
fn doubling_exposure_brightens_like_doubling_illuminance() {
    let (mut rig, pose) = carpet_rig();
    let base = rig.render_lit(pose, lit(1.0), SensorControls::default());
    let long = rig.render_lit(
        pose,
        lit(1.0),
        SensorControls {
            exposure_ms: 20.0,
            ..SensorControls::default()
        },
    );
    let bright = rig.render_lit(pose, lit(2.0), SensorControls::default());
    for c in 0..3 {
        assert!(
            (patch(&long, c).0 - patch(&bright, c).0).abs() < 0.5,
            "channel {c}"
        );
    }
    assert!(patch(&long, 0).0 > patch(&base, 0).0 + 15.0);
}
