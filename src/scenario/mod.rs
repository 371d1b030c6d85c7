//! Scenario files (TOML): parsing, validation, and conversion into a world configuration
//! and the robot side's configuration. The format is documented key by key in
//! `docs/scenarios.md`; every error names the file, the line and the key.

use behavior::{ControllerConfig, HeadScan, Tour};
use field::Params;
use sim::{OracleConfig, WorldConfig};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// How the robot's controller is fed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControlMode {
    /// The controller walks the tour on the localizer's estimate.
    ClosedLoop,
    /// The controller walks the tour on ground truth: every localizer sees the same stream.
    Scripted,
}

impl ControlMode {
    /// Name as written in files.
    pub fn name(self) -> &'static str {
        match self {
            ControlMode::ClosedLoop => "closed-loop",
            ControlMode::Scripted => "scripted",
        }
    }
}

/// A loaded, validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name: the file stem (`kidnap-one`).
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// One line on what it tests.
    pub description: String,
    /// The world.
    pub world: WorldConfig,
    /// Control mode.
    pub control: ControlMode,
    /// The tour of the robot under test.
    pub tour: Tour,
    /// Controller settings.
    pub controller: ControllerConfig,
    /// Head motion.
    pub head: HeadScan,
    /// Oracle detector settings.
    pub oracle: OracleConfig,
    /// Parameters per localizer name (`[localizer.mcl]` tables).
    pub localizer_params: BTreeMap<String, Params>,
    /// Parameters per detector name (`[detector.scanlines]` tables).
    pub detector_params: BTreeMap<String, Params>,
    /// SHA-256 (hex) of the file's bytes: part of a run's configuration hash.
    pub file_sha256: String,
}

/// A scenario that could not be loaded. Displays as `path:line: key `k`: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct ScenarioError {
    /// The file.
    pub path: PathBuf,
    /// 1-based line, when known.
    pub line: Option<usize>,
    /// Dotted key path (`events[2].to`), when known.
    pub key: Option<String>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl ScenarioError {
    fn render(&self) -> String {
        let mut s = self.path.display().to_string();
        if let Some(l) = self.line {
            s.push_str(&format!(":{l}"));
        }
        s.push_str(": ");
        if let Some(k) = &self.key {
            s.push_str(&format!("key `{k}`: "));
        }
        s.push_str(&self.message);
        s
    }
}

/// Loads and validates a scenario file.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    let _ = path;
    todo!("scenario loading")
}
