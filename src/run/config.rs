//! What identifies a run's configuration: the executable's build id and the
//! configuration hash that a resumed batch compares with a stored `summary.json` to
//! decide whether the run is still valid.

use crate::scenario::{Scenario, component_params};
use field::Params;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Identity of the running executable: the SHA-256 of its bytes, computed once per
/// process ("unknown" when it cannot be read). Part of [`config_hash`], so that a
/// resumed `compare` never reuses a summary made by other code (during development the
/// version does not change with every edit).
pub fn build_id() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        // streamed: reading the whole executable (tens of MB) at once would set the
        // process's peak memory for the rest of a batch
        std::env::current_exe()
            .and_then(std::fs::File::open)
            .and_then(crate::sha256::hex_of_reader)
            .unwrap_or_else(|_| "unknown".to_string())
    })
}

/// Hash of a run's configuration: what `compare` compares to decide whether a stored
/// summary is still valid.
pub fn config_hash(
    scenario: &Scenario,
    detector: &str,
    detector_params: &Params,
    localizer: &str,
    params: &Params,
    seed: u64,
) -> String {
    let mut text = format!(
        "fieldsim {}\nbuild {}\nscenario {}\ndetector {detector}\nlocalizer {localizer}\nseed {seed}\n",
        env!("CARGO_PKG_VERSION"),
        build_id(),
        scenario.file_sha256
    );
    for (k, v) in params.iter() {
        let _ = writeln!(text, "param {k}={v}");
    }
    // an external component's program is part of its configuration
    for name in [detector, localizer] {
        if let Some(id) = crate::external::identity(name) {
            let _ = writeln!(text, "program {name} {id}");
        }
    }
    for (k, v) in detector_params.iter() {
        let _ = writeln!(text, "detector-param {k}={v}");
    }
    crate::sha256::hex(text.as_bytes())
}

/// The [`config_hash`] of one localizer's run of a request: with the parameters the run
/// would give it (the scenario's table, then the command line's).
pub fn run_config_hash(
    scenario: &Scenario,
    detector: &str,
    localizer: &str,
    overrides: &BTreeMap<String, Params>,
    seed: u64,
) -> String {
    let params = component_params(&scenario.localizer_params, localizer, overrides);
    let detector_params = crate::detector::params_for(detector, scenario, overrides);
    config_hash(
        scenario,
        detector,
        &detector_params,
        localizer,
        &params,
        seed,
    )
}
