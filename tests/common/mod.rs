//! Helpers shared by the end-to-end test binaries (`mod common;` in each).
#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `fieldsim` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fieldsim"))
}

/// A fresh scratch directory for one test of one test binary.
pub fn scratch(binary: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fieldsim-{binary}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 3 s scenario on the 2007 field with one kidnap at `kidnap_at_s`, written into `dir`.
pub fn short_scenario(dir: &Path, name: &str, control: &str, kidnap_at_s: f64) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(
        &p,
        format!(
            r#"description = "test: a short tour with one kidnap"
field = "four-legged-2007"
duration_s = 3.0
control = "{control}"

[start]
x_m = -1.0
y_m = 0.0

[tour]
looping = true
waypoints = [ {{ x_m = 1.0, y_m = 0.5 }}, {{ x_m = -1.0, y_m = -0.5 }} ]

[[events]]
at_s = {kidnap_at_s:?}
kind = "kidnap"
to = {{ x_m = 0.5, y_m = 0.5, theta_deg = 90 }}
"#
        ),
    )
    .unwrap();
    p
}

/// Asserts success, showing both streams otherwise.
pub fn ok(out: &Output) -> &Output {
    assert!(
        out.status.success(),
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}
