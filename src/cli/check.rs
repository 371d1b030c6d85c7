//! `fieldsim check`: the accuracy gate (`baselines/accuracy.toml`) and, with `--digests`,
//! the golden digests (`baselines/digests.toml`).

use super::args::CheckArgs;
use super::{Exit, default_file, input, jobs_or_all};
use crate::compare::{Progress, Runner};
use crate::{output, suite};
use anyhow::{Context as _, Result};
use std::path::PathBuf;
use std::time::Instant;

/// `check --digests`: reruns the digest file's sets; exit 1 when any run is not as
/// recorded (or, with `update`, failed).
pub fn check_digests(
    path: PathBuf,
    update: bool,
    jobs: Option<usize>,
    runner: &dyn Runner,
) -> Result<Exit> {
    use crate::check::digests;
    let file = digests::load(&path).map_err(input)?;
    let sets = digests::prepare(&file).map_err(|e| input(anyhow::anyhow!(e)))?;
    let jobs = jobs_or_all(jobs)?;
    crate::compare::check_run_count(digests::total_runs(&sets))
        .map_err(|e| input(anyhow::anyhow!("{}: {e}", path.display())))?;
    let t0 = Instant::now();
    let progress = Progress::stderr(digests::total_runs(&sets));
    let measured = digests::run(&sets, jobs, &progress, runner);
    progress.finish();
    let wall = t0.elapsed().as_secs_f64();
    let report = digests::judge(&file.digests, &measured);
    if update {
        if !report.failed.is_empty() {
            out!("{}", digests::table(&report, &path))?;
            say!(
                "error: {} run(s) failed; {} left unchanged",
                report.failed.len(),
                path.display()
            );
            return Ok(Exit::Failed);
        }
        let new = digests::updated(&measured);
        output::write_atomic(&path, digests::render(&file, &new).as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        out!("{}", digests::table(&report, &path))?;
        say!(
            "updated {}: {} digests ({} changed, {} new, {} removed) in {wall:.1} s",
            path.display(),
            new.len(),
            report.changed.len(),
            report.new.len(),
            report.missing.len()
        );
        return Ok(Exit::Success);
    }
    out!("{}", digests::table(&report, &path))?;
    say!(
        "{} of {} runs with their recorded digest in {wall:.1} s: {} changed, {} new, {} missing, {} failed{}",
        report.unchanged,
        report.runs(),
        report.changed.len(),
        report.new.len(),
        report.missing.len(),
        report.failed.len(),
        if report.passed() {
            String::new()
        } else {
            format!(
                " (after an intended change: fieldsim check --digests {} --update)",
                path.display()
            )
        }
    );
    Ok(Exit::failed_if(!report.passed()))
}

/// `check`: reruns the baseline's cases; exit 1 on a regression or a failed run. With
/// `--digests`, [`check_digests`].
pub fn check(a: CheckArgs, runner: &dyn Runner) -> Result<Exit> {
    use crate::check;
    if let Some(file) = a.digests {
        let path = file.unwrap_or_else(|| default_file(check::digests::DEFAULT_FILE));
        return check_digests(path, a.update, a.jobs, runner);
    }
    let path = a
        .baseline
        .unwrap_or_else(|| default_file("baselines/accuracy.toml"));
    let baseline = check::load(&path).map_err(input)?;
    let mut scenarios = Vec::with_capacity(baseline.cases.len());
    for c in &baseline.cases {
        // a scenario given as a relative file path is relative to the baseline file
        let arg = check::relative_to(&path, &c.scenario);
        let mut s = suite::load_all(std::slice::from_ref(&arg)).map_err(input)?;
        crate::scenario::check_frames(&s, std::slice::from_ref(&c.detector)).map_err(input)?;
        scenarios.push(s.remove(0));
    }
    let jobs = jobs_or_all(a.jobs)?;
    crate::compare::check_run_count(baseline.cases.iter().map(|c| c.seeds.len()).sum())
        .map_err(|e| input(anyhow::anyhow!("{}: {e}", path.display())))?;
    let t0 = Instant::now();
    let result = check::check(&baseline, &scenarios, jobs, runner);
    let wall = t0.elapsed().as_secs_f64();
    if a.update {
        let unchanged = || format!("{} left unchanged", path.display());
        if !result.failures.is_empty() {
            out!("{}", check::table(&result))?;
            say!(
                "error: {} run(s) failed; {}",
                result.failures.len(),
                unchanged()
            );
            return Ok(Exit::Failed);
        }
        let (new, dropped) = check::updated(&baseline, &result);
        if !dropped.is_empty() && !a.drop_non_finite {
            out!("{}", check::table(&result))?;
            for d in &dropped {
                say!(
                    "error: {d} has no finite value (a kidnap never recovered, or none): dropping it would remove its guard"
                );
            }
            say!(
                "error: {}; if the guard is to go, rerun with --update --drop-non-finite",
                unchanged()
            );
            return Ok(Exit::Failed);
        }
        for d in &dropped {
            say!("warning: dropped {d} (no finite value: a kidnap never recovered, or none)");
        }
        // never write a baseline that `check` would then refuse
        let text = check::render(&new);
        if let Err(e) = check::parse(&path, &text) {
            out!("{}", check::table(&result))?;
            say!(
                "error: the updated baseline would be refused by check ({}); {}",
                e.message,
                unchanged()
            );
            return Ok(Exit::Failed);
        }
        output::write_atomic(&path, text.as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        // the file is written before anything is printed
        out!("{}", check::table(&result))?;
        say!(
            "updated {} ({} cases) in {wall:.1} s",
            path.display(),
            new.cases.len()
        );
        return Ok(Exit::Success);
    }
    out!("{}", check::table(&result))?;
    let regressed = result.count(check::Judgement::Regressed);
    let better = result.count(check::Judgement::Better);
    say!(
        "{} metrics of {} cases checked in {wall:.1} s: {regressed} regressed, {better} better, {} failed runs",
        result.verdicts.len(),
        baseline.cases.len(),
        result.failures.len()
    );
    for v in result
        .verdicts
        .iter()
        .filter(|v| v.judgement == check::Judgement::Better)
    {
        say!(
            "error: {} {}: {:.4} is better than baseline {} by more than the tolerance (at least {:.4} expected): if that is intended, run fieldsim check --update to ratchet",
            v.case,
            v.metric,
            v.measured,
            v.baseline,
            v.lowest
        );
    }
    Ok(Exit::failed_if(!result.passed()))
}
