//! `fieldsim render`: one frame of a scenario as a PNG, from the robot's camera or from
//! above.

use crate::run::{FrameView, RunRequest, run_with_hook};
use crate::scenario::Scenario;
use anyhow::{Context as _, Result, anyhow};
use render::render_top_view;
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
            top_view(v)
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

fn top_view(v: &FrameView<'_>) -> (u32, u32, Vec<u8>) {
    // the world's own scene: what it rendered at this capture (other robots, ball,
    // clutter, the scripted occluders up at the moment)
    let scene = v.world.scene();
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_top_view_shows_a_scripted_occluder_while_it_is_up() {
        // the robot stands still; a panel at x = 1 m goes up at 0.5 s for 1 s
        let text = "description = \"test: an occluder goes up\"\nfield = \"four-legged-2007\"\nduration_s = 2.0\n\
             [start]\nx_m = 0.0\ny_m = 0.0\ntheta_deg = 0.0\n\
             [tour]\nlooping = false\nwaypoints = [ { x_m = 0.0, y_m = 0.0 } ]\n\
             [head]\npattern = \"fixed\"\nyaw_deg = 0.0\npitch_deg = 0.0\n\
             [[events]]\nat_s = 0.5\nkind = \"occluder\"\nfrom_m = [1.0, 0.0]\nto_m = [1.0, 1.5]\ntop_m = 2.0\nduration_s = 1.0\n";
        let sc = crate::scenario::load_str(text, Path::new("occluder.toml")).unwrap();
        let (w, h, before) = snapshot(&sc, "odometry", 1, 0.3, true).unwrap();
        let (w2, h2, during) = snapshot(&sc, "odometry", 1, 1.0, true).unwrap();
        assert_eq!((w, h), (w2, h2));
        // field x = 1 m is this many pixels right of the image's centre
        let column = f64::from(w) / 2.0 + 1.0 * TOP_PX_PER_M;
        let changed: Vec<(usize, usize)> = (0..(w * h) as usize)
            .filter(|i| before[3 * i..3 * i + 3] != during[3 * i..3 * i + 3])
            .map(|i| (i % w as usize, i / w as usize))
            .collect();
        assert!(!changed.is_empty(), "the panel is not drawn");
        assert!(
            changed
                .iter()
                .all(|&(x, _)| (x as f64 - column).abs() < 4.0),
            "only the panel's strip changes: {:?}",
            changed
                .iter()
                .find(|&&(x, _)| (x as f64 - column).abs() >= 4.0)
        );
    }
}
