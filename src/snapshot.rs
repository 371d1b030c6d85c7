//! `fieldsim render`: one frame of a scenario as a PNG, from the robot's camera or from
//! above.

use crate::run::{FrameView, RunRequest, run_with_hook};
use crate::scenario::Scenario;
use anyhow::{Context as _, Result, anyhow};
use field::Material;
use glam::DVec3;
use render::{Lighting, Scene, SceneRobot, render_top_view};
use std::collections::BTreeMap;
use std::path::Path;

/// Pixels per metre of the top view.
pub const TOP_PX_PER_M: f64 = 80.0;

/// Runs `scenario` with `localizer` up to `at_s` and returns the frame there as RGB8
/// `(width, height, pixels)`: the camera image, or the top view when `top`.
pub fn snapshot(
    scenario: &Scenario,
    localizer: &str,
    seed: u64,
    at_s: f64,
    top: bool,
) -> Result<(u32, u32, Vec<u8>)> {
    let target = (at_s * scenario.world.frame_rate_hz).round() as u64;
    let target = target.min(scenario.world.frames.saturating_sub(1));
    let mut image: Option<(u32, u32, Vec<u8>)> = None;
    let overrides = BTreeMap::new();
    let localizers = [localizer.to_string()];
    let req = RunRequest {
        scenario,
        detector: "oracle",
        localizers: &localizers,
        seed,
        overrides: &overrides,
    };
    let mut hook = |v: &FrameView<'_>| {
        if v.frame < target {
            return true;
        }
        image = Some(if top {
            top_view(scenario, v)
        } else {
            let f = v.world.image();
            (f.width, f.height, f.to_rgb8())
        });
        false
    };
    for (name, r) in run_with_hook(&req, &mut hook) {
        r.map_err(|e| anyhow!("run with `{name}` failed: {e}"))?;
    }
    image.ok_or_else(|| anyhow!("the run ended before {at_s} s"))
}

fn top_view(scenario: &Scenario, v: &FrameView<'_>) -> (u32, u32, Vec<u8>) {
    let robots: Vec<SceneRobot> = scenario
        .world
        .others
        .iter()
        .zip(&v.truth.others)
        .map(|(o, pose)| SceneRobot {
            pose: *pose,
            footprint: o.spec.footprint,
            height_m: o.spec.body_height_m,
            material: Material::RobotBody,
        })
        .collect();
    let r = scenario.world.field.ball_diameter_m / 2.0;
    let scene = Scene {
        field: &scenario.world.field,
        clutter: &scenario.world.clutter,
        robots: &robots,
        ball: v.truth.ball.map(|b| DVec3::new(b.x, b.y, r)),
        occluders: &[],
        lighting: Lighting::default(),
    };
    let est = v.estimates.first().map(|e| e.pose);
    let t = render_top_view(&scene, TOP_PX_PER_M, &v.truth.pose, est.as_ref());
    (t.width, t.height, t.rgb)
}

/// Writes RGB8 pixels as a PNG (atomically).
pub fn write_png(path: &Path, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
    let mut bytes = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut bytes, width, height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut w = enc.write_header().context("PNG header")?;
        w.write_image_data(rgb).context("PNG data")?;
    }
    crate::output::write_atomic(path, &bytes).with_context(|| format!("writing {}", path.display()))
}
