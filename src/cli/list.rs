//! `fieldsim list`: scenarios, localizers, detectors and presets.

use super::Exit;
use crate::compare::DEFAULT_LOCALIZERS;
use crate::{detector, suite};
use anyhow::Result;
use std::fmt::Write as _;

/// `list`.
pub fn list() -> Result<Exit> {
    let mut t = String::new();
    let _ = writeln!(t, "scenarios ({}):", suite::default_dir().display());
    match suite::load_all(&[]) {
        Ok(all) => {
            for s in all {
                let _ = writeln!(t, "  {:<28} {}", s.name, s.description);
            }
        }
        Err(e) => {
            let _ = writeln!(t, "  (cannot load the suite: {e})");
        }
    }
    let _ = writeln!(t, "localizers (* = in the default comparison):");
    for r in localization::registry() {
        let star = if DEFAULT_LOCALIZERS.contains(&r.name) {
            "*"
        } else {
            " "
        };
        let _ = writeln!(t, "{star} {:<28} {}", r.name, r.description);
    }
    let _ = writeln!(t, "detectors:");
    for (n, d) in detector::detectors() {
        let _ = writeln!(t, "  {n:<28} {d}");
    }
    let _ = writeln!(
        t,
        "  {:<28} your own localizer or detector in another process (any language):\n  \
         {:<28} -l exec:clients/python/odometry.py, -d exec:PATH; docs/protocol.md,\n  \
         {:<28} `fieldsim protocol --schema`; -p exec:PATH.timeout_s=S (default 10)",
        "exec:PATH", "", ""
    );
    let _ = writeln!(t, "parameters of each: fieldsim params NAME");
    let _ = writeln!(t, "field presets:  {}", field::FieldMap::PRESETS.join(", "));
    let _ = writeln!(
        t,
        "robot presets:  {}",
        field::RobotSpec::PRESETS.join(", ")
    );
    let _ = writeln!(
        t,
        "camera presets: {}",
        camera::CameraPreset::PRESETS.join(", ")
    );
    out!("{t}")?;
    Ok(Exit::Success)
}
