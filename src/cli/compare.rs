//! `fieldsim compare` (and `fieldsim` without a command) and `fieldsim merge`.

use super::args::{CompareArgs, MergeArgs};
use super::overrides::{parse_params, set_calibration};
use super::{
    Exit, check_detectors, check_localizers, compare_detectors, compare_localizers, input,
    jobs_or_all,
};
use crate::compare::{
    Batch, Manifest, Progress, Runner, add_versus, aggregate, detection_rows, full_markdown,
    merge as merge_shards, run_batch_with, write_comparison_with,
};
use crate::suite;
use anyhow::{Context as _, Result};
use std::time::Instant;

/// `compare`: runs the batch, writes the tables and the manifest into `--out`, prints the
/// tables; exit 1 when a run failed.
pub fn compare(a: CompareArgs, runner: &dyn Runner) -> Result<Exit> {
    let localizers = compare_localizers(a.localizers, a.versus.as_deref());
    let (detectors, calibration) = compare_detectors(a.detectors, a.calibration);
    check_localizers(&localizers)?;
    check_detectors(&detectors)?;
    // sizes first: nothing is listed, loaded or run for a batch that is refused
    if crate::compare::check_seed_count(a.seeds).is_err() {
        return Err(input(anyhow::anyhow!(
            "--seeds {}: allowed 1 ..= {} seeds in one batch",
            a.seeds,
            crate::compare::MAX_SEEDS
        )));
    }
    let jobs = jobs_or_all(a.jobs)?;
    let mut overrides = parse_params(&a.params).map_err(input)?;
    set_calibration(&mut overrides, &detectors, calibration.as_deref());
    let scenarios = suite::load_all(&a.scenarios).map_err(input)?;
    crate::scenario::check_overrides(&scenarios, &overrides).map_err(input)?;
    crate::scenario::check_frames(&scenarios, &detectors).map_err(input)?;
    let seeds: Vec<u64> = (1..=a.seeds).collect();
    let t0 = Instant::now();
    let batch = Batch {
        scenarios: &scenarios,
        detectors: &detectors,
        localizers: &localizers,
        seeds: &seeds,
        jobs,
        out: Some(&a.out),
        overrides: &overrides,
        shard: a.shard,
        resume: !a.fresh,
        runner,
    };
    batch.validate().map_err(input)?;
    // one batch at a time in a directory; a read-only one is noticed before anything runs
    let _lock = crate::output::lock_dir(&a.out)
        .with_context(|| format!("locking the output directory {}", a.out.display()))?;
    let progress = Progress::stderr(0);
    let records = run_batch_with(&batch, &progress, true);
    progress.finish();
    let mut rows = aggregate(&records);
    if let Some(v) = &a.versus {
        add_versus(&mut rows, &records, v);
    }
    let det_rows = detection_rows(&records);
    write_comparison_with(&a.out, &rows, Some(&det_rows))
        .with_context(|| format!("writing the comparison into {}", a.out.display()))?;
    Manifest::new(&batch, &records)
        .write(&a.out)
        .with_context(|| format!("writing the manifest into {}", a.out.display()))?;
    for r in &records {
        if let Some(why) = &r.rerun {
            say!(
                "ran {} again: {why}",
                crate::output::run_dir(&a.out, &r.scenario, &r.detector, &r.localizer, r.seed)
                    .display()
            );
        }
    }
    let reused = records.iter().filter(|r| r.reused).count();
    if reused > 0 {
        say!(
            "skipped {reused} of {} runs: their summary.json in {} is of the same configuration",
            records.len(),
            a.out.display()
        );
    }
    out!("{}", full_markdown(&rows, Some(&det_rows)))?;
    let wall = t0.elapsed().as_secs_f64();
    let frames: u64 = records
        .iter()
        .filter(|r| !r.reused)
        .filter_map(|r| r.result.as_ref().ok().map(|s| s.frames))
        .sum();
    let failed = records.iter().filter(|r| r.result.is_err()).count();
    // why runs failed (a full disk, say) is said here too, not only in compare.md
    const SHOWN: usize = 10;
    for r in records.iter().filter(|r| r.result.is_err()).take(SHOWN) {
        if let Err(e) = &r.result {
            say!(
                "error: {} / {} / {} / seed {}: {e}",
                r.scenario,
                r.detector,
                r.localizer,
                r.seed
            );
        }
    }
    if failed > SHOWN {
        say!(
            "error: ... and {} more failed runs (all in compare.md)",
            failed - SHOWN
        );
    }
    say!(
        "{} runs ({} failed, {reused} reused) in {:.1} s on {} jobs: {:.0} localizer-frames/s run; tables in {}",
        records.len(),
        failed,
        wall,
        jobs,
        frames as f64 / wall,
        a.out.join("compare.md").display()
    );
    Ok(Exit::failed_if(failed > 0))
}

/// `merge`: combines shard directories into one comparison; exit 1 when a run failed.
pub fn merge(a: MergeArgs) -> Result<Exit> {
    let _lock = crate::output::lock_dir(&a.out)
        .with_context(|| format!("locking the output directory {}", a.out.display()))?;
    let (_, records) = merge_shards(&a.dirs).map_err(input)?;
    let mut rows = aggregate(&records);
    if let Some(v) = &a.versus {
        add_versus(&mut rows, &records, v);
    }
    let det_rows = detection_rows(&records);
    write_comparison_with(&a.out, &rows, Some(&det_rows))
        .with_context(|| format!("writing the comparison into {}", a.out.display()))?;
    out!("{}", full_markdown(&rows, Some(&det_rows)))?;
    let failed = records.iter().filter(|r| r.result.is_err()).count();
    say!(
        "merged {} runs ({failed} failed) from {} directories; tables in {}",
        records.len(),
        a.dirs.len(),
        a.out.join("compare.md").display()
    );
    Ok(Exit::failed_if(failed > 0))
}
