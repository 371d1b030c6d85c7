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
    let req = RunRequest {
        scenario,
        detector: &a.detector,
        localizers: &localizers,
        seed: a.seed,
        overrides: &overrides,
    };
    // each run directory is written as the run goes
    let (results, recorded) = match &a.record {
        None => (runner.run(&req, Some(&a.out)), None),
        Some(path) => {
            let (results, recorded) = record(path, &req, &a.out)?;
            (results, Some(recorded))
        }
    };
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
    if let Some(recorded) = recorded {
        let done = recorded?;
        say!(
            "recorded {} ({} frames, {} messages on {} channels, {} bytes)",
            a.record
                .as_deref()
                .unwrap_or(std::path::Path::new(""))
                .display(),
            done.frames,
            done.messages,
            done.channels,
            done.bytes
        );
    }
    Ok(Exit::failed_if(failed))
}

/// One result per localizer, as the runner returns them.
type Results = Vec<(String, Result<crate::run::Summary, crate::run::RunError>)>;

/// The run of `req` into `out`, recorded to `path` ([`crate::record`]): a path that is not
/// `.mcap` is bad input (exit 2), refused before anything runs. A recording that fails
/// while the run goes (a full disk) stops recording, not the run: the run directories are
/// whole and the command then fails with the recording's error.
fn record(
    path: &std::path::Path,
    req: &RunRequest<'_>,
    out: &std::path::Path,
) -> Result<(
    Results,
    Result<crate::record::Recorded, crate::record::RecordError>,
)> {
    use crate::record::{RecordError, Recorder};
    let mut rec = Recorder::create(path, req.scenario, req.detector, req.seed, req.localizers)
        .map_err(|e| match e {
            RecordError::NotMcap(_) => input(e),
            e => e.into(),
        })?;
    let results = crate::run::run_into_with_hook(req, Some(out), &mut |v| {
        rec.frame(v);
        true
    });
    Ok((results, rec.finish()))
}
