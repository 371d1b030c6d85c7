//! Component parameters checked before anything runs: every `[localizer.NAME]` and
//! `[detector.NAME]` table of a file is handed to its component once, when the file is
//! loaded (whether or not a run selects that component), so that an out-of-range, unknown
//! or wrong-typed parameter is a located input error (`path:line: key
//! `localizer.mcl.particles`: ...`) and not a failed run. The command line's `-p
//! NAME.KEY=VALUE` parameters are checked the same way, over each scenario's tables, by
//! [`check_overrides`].

use super::doc::{Doc, Issue};
use super::{Scenario, ScenarioError};
use crate::detector::{Detector, DetectorError};
use field::{ParamError, Params};
use localization::LocalizationError;
use std::collections::BTreeMap;

/// The parameters component `name` runs with: its table in the scenario file
/// (`tables` is the scenario's `localizer_params` or `detector_params`) with the command
/// line's `-p NAME.KEY=VALUE` values over it. The one place the two are merged.
pub fn component_params(
    tables: &BTreeMap<String, Params>,
    name: &str,
    overrides: &BTreeMap<String, Params>,
) -> Params {
    let base = tables.get(name).cloned().unwrap_or_default();
    match overrides.get(name) {
        Some(o) => base.merged(o),
        None => base,
    }
}

/// A component's refusal: the parameter's key (when the refusal names one) and the
/// message.
struct Refusal {
    key: Option<String>,
    message: String,
}

impl Refusal {
    fn of_param(e: &ParamError) -> Refusal {
        Refusal {
            key: Some(e.key().to_string()),
            message: e.to_string(),
        }
    }
}

/// Builds localizer `name` once with `params` in `sc`'s world (seed 0) and drops it.
/// An external component (`exec:PATH`) is not started: only the harness's own keys
/// (the timeouts) are checked, the rest is the client's.
fn try_localizer(sc: &Scenario, name: &str, params: &Params) -> Result<(), Refusal> {
    if crate::external::is_exec(name) {
        return crate::external::check_params(params).map_err(|e| Refusal::of_param(&e));
    }
    let landmarks = sc.world.field.landmarks();
    let setup = crate::boundary::setup(sc, &landmarks, crate::boundary::robot_seed(0), params);
    match crate::external::build_localizer(name, &setup) {
        Ok(_) => Ok(()),
        Err(crate::run::RunError::Localizer(LocalizationError::Param { source, .. })) => {
            Err(Refusal::of_param(&source))
        }
        Err(e) => Err(Refusal {
            key: None,
            message: e.to_string(),
        }),
    }
}

/// Builds detector `name` once for `sc` (seed 0) with the command-line `overrides`.
fn try_detector(
    sc: &Scenario,
    name: &str,
    overrides: &BTreeMap<String, Params>,
) -> Result<(), Refusal> {
    if crate::external::is_exec(name) {
        let params = crate::detector::params_for(name, sc, overrides);
        return crate::external::check_params(&params).map_err(|e| Refusal::of_param(&e));
    }
    match Detector::build(name, sc, 0, overrides) {
        Ok(_) => Ok(()),
        Err(DetectorError::Params { source, .. }) => Err(Refusal::of_param(&source)),
        Err(e) => Err(Refusal {
            key: None,
            message: e.to_string(),
        }),
    }
}

/// Checks every component table of a just-built scenario; the error points at the
/// refused key's line (the table's line when the refusal names no key).
pub(crate) fn check_tables(doc: &Doc<'_>, sc: &Scenario) -> Result<(), ScenarioError> {
    let locate = |table: &str, name: &str, r: Refusal| {
        let key = match r.key {
            Some(k) => format!("{table}.{name}.{k}"),
            None => format!("{table}.{name}"),
        };
        doc.error(Issue::new(key, r.message))
    };
    for (name, params) in &sc.localizer_params {
        // a copy: the scenario's own bag stays unread for the runs
        try_localizer(sc, name, &params.clone()).map_err(|r| locate("localizer", name, r))?;
    }
    let none = BTreeMap::new();
    for name in sc.detector_params.keys() {
        try_detector(sc, name, &none).map_err(|r| locate("detector", name, r))?;
    }
    Ok(())
}

/// Command-line parameters (`-p NAME.KEY=VALUE`) that a component refuses, or that name no
/// component. Displays as `-p mcl.particles=0: parameter `particles` = 0 is out of range:
/// allowed 1 ..= 100000 (with scenarios/kidnap-one.toml)`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct OverrideError {
    /// The component (`mcl`, `scanlines`).
    pub component: String,
    /// The refused parameter, when the refusal names one.
    pub key: Option<String>,
    /// The value given for it, as parsed.
    pub value: Option<String>,
    /// The scenario whose tables the parameters were merged over, when one was.
    pub scenario: Option<std::path::PathBuf>,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl OverrideError {
    fn render(&self) -> String {
        let mut s = match (&self.key, &self.value) {
            (Some(k), Some(v)) => format!("-p {}.{k}={v}: ", self.component),
            (Some(k), None) => format!("-p {}.{k}: ", self.component),
            _ => format!("-p {}.*: ", self.component),
        };
        s.push_str(&self.message);
        if let Some(p) = &self.scenario {
            s.push_str(&format!(" (with {})", p.display()));
        }
        s
    }
}

/// Checks the command line's component parameters before any run starts: every name must
/// be a registered localizer or detector, and each component must accept its parameters
/// merged over every scenario's table (the bag a run would give it). Returns the first
/// refusal.
pub fn check_overrides(
    scenarios: &[Scenario],
    overrides: &BTreeMap<String, Params>,
) -> Result<(), OverrideError> {
    let localizers = localization::names();
    let detectors = crate::detector::names();
    for (name, params) in overrides {
        let refuse = |r: Refusal, scenario: Option<&Scenario>| {
            let value = r.key.as_ref().and_then(|k| {
                params
                    .iter()
                    .find(|(pk, _)| *pk == k)
                    .map(|(_, v)| v.to_string())
            });
            OverrideError {
                component: name.clone(),
                key: r.key,
                value,
                scenario: scenario.map(|s| s.path.clone()),
                message: r.message,
            }
        };
        if crate::external::is_exec(name) {
            // an external component (localizer or detector): the harness's own keys, over
            // either table
            for sc in scenarios {
                for tables in [&sc.localizer_params, &sc.detector_params] {
                    let merged = component_params(tables, name, overrides);
                    crate::external::check_params(&merged)
                        .map_err(|e| refuse(Refusal::of_param(&e), Some(sc)))?;
                }
            }
            continue;
        }
        let is_localizer = localizers.contains(&name.as_str()) || crate::external::is_linked(name);
        if !is_localizer && !detectors.contains(&name.as_str()) {
            return Err(refuse(
                Refusal {
                    key: None,
                    message: format!(
                        "no component is called `{name}`: localizers are {}; detectors are {}",
                        localizers.join(", "),
                        detectors.join(", ")
                    ),
                },
                None,
            ));
        }
        for sc in scenarios {
            let r = if is_localizer {
                try_localizer(
                    sc,
                    name,
                    &component_params(&sc.localizer_params, name, overrides),
                )
            } else {
                try_detector(sc, name, overrides)
            };
            r.map_err(|r| refuse(r, Some(sc)))?;
        }
    }
    Ok(())
}

/// Checks that every detector of a batch can see something in every scenario: a
/// scenario with `render = false` renders no frames, so a detector that needs them
/// ([`crate::detector::needs_frames`]) would report nothing in every frame and give a
/// plausible-looking table of misses. The error points at the `render` key.
pub fn check_frames(scenarios: &[Scenario], detectors: &[String]) -> Result<(), ScenarioError> {
    for sc in scenarios.iter().filter(|s| !s.world.render) {
        if let Some(d) = detectors
            .iter()
            .find(|d| crate::detector::needs_frames(d) == Some(true))
        {
            return Err(frames_refusal(sc, d));
        }
    }
    Ok(())
}

/// The refusal of detector `detector` in `sc`, which renders no frames.
pub(crate) fn frames_refusal(sc: &Scenario, detector: &str) -> ScenarioError {
    let frameless: Vec<&str> = crate::detector::names()
        .into_iter()
        .filter(|d| crate::detector::needs_frames(d) == Some(false))
        .collect();
    ScenarioError {
        path: sc.path.clone(),
        line: sc.render_line,
        key: Some("render".to_string()),
        message: format!(
            "render = false, but detector `{detector}` needs rendered frames (it would see \
             nothing): allowed render = false only with detectors that read no frames ({}); \
             remove the key or choose another detector",
            frameless.join(", ")
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use field::ParamValue;

    #[test]
    fn the_command_line_wins_over_the_file_key_by_key() {
        let mut file = Params::new();
        file.set("particles", ParamValue::Int(100));
        file.set("known_start", ParamValue::Bool(true));
        let tables = BTreeMap::from([("mcl".to_string(), file)]);
        let mut cli = Params::new();
        cli.set("particles", ParamValue::Int(300));
        let overrides = BTreeMap::from([("mcl".to_string(), cli)]);
        let p = component_params(&tables, "mcl", &overrides);
        let got: Vec<_> = p.iter().map(|(k, v)| (k.clone(), v.clone())).collect();
        assert!(
            got.contains(&("particles".into(), ParamValue::Int(300))),
            "{got:?}"
        );
        assert!(
            got.contains(&("known_start".into(), ParamValue::Bool(true))),
            "{got:?}"
        );
        assert_eq!(got.len(), 2);
        assert!(component_params(&tables, "ekf", &overrides).is_empty());
        assert_eq!(
            component_params(&BTreeMap::new(), "mcl", &overrides)
                .iter()
                .count(),
            1
        );
    }
}
