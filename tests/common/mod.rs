//! Helpers shared by the end-to-end test binaries (`mod common;` in each).
#![allow(dead_code)] // each test binary uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `fieldsim` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_fieldsim"))
}

/// A fresh scratch directory for one test of one test binary (removed when the test
/// passes, see [`Scratch`]).
pub fn scratch(binary: &str, name: &str) -> Scratch {
    let d = std::env::temp_dir().join(format!("fieldsim-{binary}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    Scratch(d)
}

/// A scratch directory, removed when the test that made it passes (dropped without a
/// panic); a failing test leaves it for inspection. Derefs to its path.
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for Scratch {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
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

/// Whether external tools must be present: `FIELDSIM_REQUIRE_TOOLS=1` (set by `.ci/run`)
/// or a CI environment (`CI` set and not `false`).
pub fn tools_required() -> bool {
    std::env::var_os("FIELDSIM_REQUIRE_TOOLS").is_some_and(|v| v == "1")
        || std::env::var_os("CI").is_some_and(|v| !v.is_empty() && v != "false" && v != "0")
}

/// Called when an external tool a test needs is missing: in CI (see [`tools_required`])
/// the test fails with `install`; on a developer's machine it says loudly on stderr that
/// this check did not run, and the caller returns.
pub fn tool_missing(tool: &str, install: &str) {
    if tools_required() {
        panic!("{tool} is missing: {install} (CI requires it: FIELDSIM_REQUIRE_TOOLS / CI)");
    }
    eprintln!(
        "SKIPPED: {tool} is missing, so this end-to-end check did NOT run ({install}; \
         `.ci/run` installs it and requires it)"
    );
}
