//! `fieldsim list`: scenarios, localizers, detectors and presets.

use super::Exit;
use crate::compare::DEFAULT_LOCALIZERS;
use crate::{detector, suite};
use anyhow::Result;

/// `list`.
pub fn list() -> Result<Exit> {
    println!("scenarios ({}):", suite::default_dir().display());
    match suite::load_all(&[]) {
        Ok(all) => {
            for s in all {
                println!("  {:<28} {}", s.name, s.description);
            }
        }
        Err(e) => println!("  (cannot load the suite: {e})"),
    }
    println!("localizers (* = in the default comparison):");
    for r in localization::registry() {
        let star = if DEFAULT_LOCALIZERS.contains(&r.name) {
            "*"
        } else {
            " "
        };
        println!("{star} {:<28} {}", r.name, r.description);
    }
    println!("detectors:");
    for (n, d) in detector::detectors() {
        println!("  {n:<28} {d}");
    }
    println!("parameters of each: fieldsim params NAME");
    println!("field presets:  {}", field::FieldMap::PRESETS.join(", "));
    println!("robot presets:  {}", field::RobotSpec::PRESETS.join(", "));
    println!(
        "camera presets: {}",
        camera::CameraPreset::PRESETS.join(", ")
    );
    Ok(Exit::Success)
}
