//! `fieldsim run`: one scenario, one seed, one or more localizers.

use super::args::RunArgs;
use super::overrides::{parse_params, set_calibration};
use super::{Exit, check_detectors, check_localizers, input};
use crate::compare::Runner;
use crate::run::RunRequest;
use crate::{output, suite};
use anyhow::{Context as _, Result};

/// `run`: writes each localizer's run directory and prints its summary; exit 1 when a run
/// failed.
pub fn run(a: RunArgs, runner: &dyn Runner) -> Result<Exit> {
    let localizers = if a.localizers.is_empty() {
        vec!["odometry".to_string()]
    } else {
        a.localizers
    };
    check_localizers(&localizers)?;
    check_detectors(std::slice::from_ref(&a.detector))?;
    let mut overrides = parse_params(&a.params).map_err(input)?;
    set_calibration(
        &mut overrides,
        std::slice::from_ref(&a.detector),
        a.calibration.as_deref(),
    );
    let scenario = suite::load_all(std::slice::from_ref(&a.scenario)).map_err(input)?;
    crate::scenario::check_overrides(&scenario, &overrides).map_err(input)?;
    crate::scenario::check_frames(&scenario, std::slice::from_ref(&a.detector)).map_err(input)?;
    let scenario = &scenario[0];
    // one fieldsim at a time in a directory; a read-only one is noticed before running
    let _lock = output::lock_dir(&a.out)
        .with_context(|| format!("locking the output directory {}", a.out.display()))?;
    // each run directory is written as the run goes
    let results = runner.run(
        &RunRequest {
            scenario,
            detector: &a.detector,
            localizers: &localizers,
            seed: a.seed,
            overrides: &overrides,
        },
        Some(&a.out),
    );
    // every run directory is written before anything is printed
    let mut failed = false;
    let mut refused = None;
    let mut written = Vec::new();
    for (name, r) in results {
        let dir = output::run_dir(&a.out, &scenario.name, &a.detector, &name, a.seed);
        match r {
            Ok(summary) => written.push((serde_json::to_string_pretty(&summary)?, dir)),
            Err(e) if matches!(e, crate::run::RunError::Output { .. }) => {
                failed = true;
                match crate::output::not_regular(&e) {
                    Some(n) => refused = Some(n.clone()),
                    None => say!("error: {e}"),
                }
            }
            Err(e) => {
                failed = true;
                let msg = e.to_string();
                let kept =
                    output::write_atomic(&dir.join("error.txt"), format!("{msg}\n").as_bytes())
                        .map(|_| format!(" (kept in {})", dir.join("error.txt").display()))
                        .unwrap_or_default();
                say!(
                    "error: run {} / {} / {name} failed{kept}: {msg}",
                    scenario.name,
                    a.detector
                );
            }
        }
    }
    for (json, dir) in &written {
        out!("{json}\n")?;
        say!("wrote {}", dir.display());
    }
    if let Some(n) = refused {
        return Err(n.into());
    }
    Ok(Exit::failed_if(failed))
}
