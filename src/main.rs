//! The `fieldsim` command line. Exit status: 0 success, 1 a run failed, 2 bad input
//! (usage, scenario files, unknown names).

use anyhow::{Context as _, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use field::Params;
use fieldsim::cli::overrides::{parse_params as parse_param_args, set_calibration};
use fieldsim::compare::{
    Batch, DEFAULT_CALIBRATION, DEFAULT_DETECTOR, DEFAULT_LOCALIZERS, Manifest, Progress, Shard,
    add_versus, aggregate, detection_rows, full_markdown, merge, run_batch_with,
    write_comparison_with,
};
use fieldsim::run::{RunRequest, run};
use fieldsim::{detector, output, suite};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// Deterministic RoboCup soccer-field simulator and localization evaluation harness.
///
/// Without a command, runs `compare` on the default suite.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Cmd>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Side-by-side table of every scenario × detector × localizer × seed.
    Compare(CompareArgs),
    /// One scenario, one seed: writes the run directories and prints the summaries.
    Run(RunArgs),
    /// Renders one frame of a scenario to PNG.
    Render(RenderArgs),
    /// Lists scenarios, localizers, detectors and presets.
    List,
    /// Every parameter of a localizer or detector: default, range, unit, meaning.
    Params(ParamsArgs),
    /// CI regression gate: reruns the baseline's cases, exit 1 on any regression.
    Check(CheckArgs),
    /// Combines `compare --shard i/n` output directories into one comparison.
    Merge(MergeArgs),
    /// Writes DIR/report.html: tables, plots, sample frames of a compare directory.
    Report(ReportArgs),
}

#[derive(clap::Args)]
struct ParamsArgs {
    /// A localizer or detector (`fieldsim list` names them); without it, every one.
    name: Option<String>,
}

#[derive(clap::Args)]
struct ReportArgs {
    /// A `compare --out` (or `merge --out`) directory.
    dir: PathBuf,
    /// Scenario files, directories or names for the sample frames and the field under the
    /// trajectories (default: the default suite's file of each scenario's name).
    #[arg(long = "scenario", short = 's')]
    scenarios: Vec<String>,
}

#[derive(clap::Args)]
struct MergeArgs {
    /// Shard output directories.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Where to write compare.md, compare.csv and compare.json.
    #[arg(long)]
    out: PathBuf,
    /// Paired differences against localizer L, as `compare --versus L`.
    #[arg(long, value_name = "L")]
    versus: Option<String>,
}

#[derive(clap::Args)]
struct CheckArgs {
    /// Baseline file (default: `baselines/accuracy.toml` here, else the one this build was
    /// made from).
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// Rewrite the baseline's values from this run instead of judging them.
    #[arg(long)]
    update: bool,
    /// Parallel runs (default: all cores).
    #[arg(long, short = 'j')]
    jobs: Option<usize>,
    /// Check golden digests instead: rerun every run of FILE's sets (default:
    /// `baselines/digests.toml`) and name each run whose digest changed; with `--update`,
    /// rewrite FILE's digests.
    #[arg(long, value_name = "FILE", num_args = 0..=1, conflicts_with = "baseline")]
    digests: Option<Option<PathBuf>>,
}

#[derive(clap::Args, Default)]
struct CompareArgs {
    /// Scenario files, directories, or names from the default suite (default: the suite).
    scenarios: Vec<String>,
    /// Localizers to compare (repeatable; default: the main ones, see `fieldsim list`).
    #[arg(long = "localizer", short = 'l')]
    localizers: Vec<String>,
    /// Detectors (repeatable; default: scanlines with `--calibration auto`, the main job's).
    #[arg(long = "detector", short = 'd')]
    detectors: Vec<String>,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 3)]
    seeds: u64,
    /// Parallel runs (default: all cores).
    #[arg(long, short = 'j')]
    jobs: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Component parameter `NAME.KEY=VALUE` (e.g. `odometry.sigma_x_per_m=0.2`), over the
    /// scenario's `[localizer.NAME]` / `[detector.NAME]` tables.
    #[arg(long = "param", short = 'p')]
    params: Vec<String>,
    /// Colour-filter calibration of every real detector: `static` (the committed tables)
    /// or `auto` (luminance-driven recalibration and exposure control); the same as
    /// `-p DETECTOR.calibration=MODE` for each of them.
    #[arg(long, value_parser = ["static", "auto"])]
    calibration: Option<String>,
    /// Run only shard I of N (`I/N`, 1-based): the jobs whose index in the batch's fixed
    /// order is I-1 modulo N; combine the shards' directories with `fieldsim merge`.
    #[arg(long)]
    shard: Option<Shard>,
    /// Run everything again, even runs whose summary.json in the output directory is of
    /// the same configuration (by default those are skipped and their summary reused).
    #[arg(long)]
    fresh: bool,
    /// Paired differences of every localizer against localizer L (same seeds), with
    /// bootstrap intervals: an extra table in compare.md, extra columns in compare.csv.
    /// L is added to the localizers when it is not among them.
    #[arg(long, value_name = "L")]
    versus: Option<String>,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Scenario file or name.
    scenario: String,
    /// Localizers (repeatable; default: odometry).
    #[arg(long = "localizer", short = 'l')]
    localizers: Vec<String>,
    /// Detector.
    #[arg(long, short = 'd', default_value = "oracle")]
    detector: String,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Component parameter `NAME.KEY=VALUE`.
    #[arg(long = "param", short = 'p')]
    params: Vec<String>,
    /// Colour-filter calibration of every real detector: `static` (the committed tables)
    /// or `auto` (luminance-driven recalibration and exposure control); the same as
    /// `-p DETECTOR.calibration=MODE` for each of them.
    #[arg(long, value_parser = ["static", "auto"])]
    calibration: Option<String>,
}

#[derive(Clone, Copy, ValueEnum)]
enum View {
    /// The frame exactly as the robot gets it, converted to RGB.
    Camera,
    /// The field from above: true pose, estimate, other robots, ball.
    Top,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scenario file or name.
    scenario: String,
    /// Time of the frame, seconds.
    #[arg(long)]
    at: f64,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// What to draw.
    #[arg(long, value_enum, default_value_t = View::Camera)]
    view: View,
    /// Localizer whose estimate the top view shows.
    #[arg(long, default_value = "odometry")]
    localizer: String,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
}

/// Bad input: exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0:#}")]
struct InputError(anyhow::Error);

fn input<E: Into<anyhow::Error>>(e: E) -> anyhow::Error {
    InputError(e.into()).into()
}

fn parse_params(args: &[String]) -> Result<BTreeMap<String, Params>> {
    parse_param_args(args).map_err(input)
}

fn check_localizers(names: &[String]) -> Result<()> {
    let known = localization::names();
    for n in names {
        if !known.contains(&n.as_str()) {
            return Err(input(anyhow::anyhow!(
                "unknown localizer `{n}`; known: {}",
                known.join(", ")
            )));
        }
    }
    Ok(())
}

fn check_detectors(names: &[String]) -> Result<()> {
    for n in names {
        detector::check(n).map_err(input)?;
    }
    Ok(())
}

fn compare(a: CompareArgs) -> Result<ExitCode> {
    let mut localizers: Vec<String> = if a.localizers.is_empty() {
        DEFAULT_LOCALIZERS.iter().map(|s| s.to_string()).collect()
    } else {
        a.localizers
    };
    if let Some(v) = &a.versus
        && !localizers.contains(v)
    {
        localizers.push(v.clone());
    }
    // no --detector: the main job's detector, with automatic calibration unless
    // --calibration says otherwise
    let (detectors, calibration) = if a.detectors.is_empty() {
        (
            vec![DEFAULT_DETECTOR.to_string()],
            a.calibration
                .or_else(|| Some(DEFAULT_CALIBRATION.to_string())),
        )
    } else {
        (a.detectors, a.calibration)
    };
    check_localizers(&localizers)?;
    check_detectors(&detectors)?;
    if a.seeds == 0 {
        return Err(input(anyhow::anyhow!(
            "--seeds 0: at least one seed is needed"
        )));
    }
    let mut overrides = parse_params(&a.params)?;
    set_calibration(&mut overrides, &detectors, calibration.as_deref());
    let scenarios = suite::load_all(&a.scenarios).map_err(input)?;
    fieldsim::scenario::check_overrides(&scenarios, &overrides).map_err(input)?;
    let seeds: Vec<u64> = (1..=a.seeds).collect();
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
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
    };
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
    let reused = records.iter().filter(|r| r.reused).count();
    if reused > 0 {
        eprintln!(
            "skipped {reused} of {} runs: their summary.json in {} is of the same configuration",
            records.len(),
            a.out.display()
        );
    }
    print!("{}", full_markdown(&rows, Some(&det_rows)));
    let wall = t0.elapsed().as_secs_f64();
    let frames: u64 = records
        .iter()
        .filter(|r| !r.reused)
        .filter_map(|r| r.result.as_ref().ok().map(|s| s.frames))
        .sum();
    let failed = records.iter().filter(|r| r.result.is_err()).count();
    eprintln!(
        "{} runs ({} failed, {reused} reused) in {:.1} s on {} jobs: {:.0} localizer-frames/s run; tables in {}",
        records.len(),
        failed,
        wall,
        jobs,
        frames as f64 / wall,
        a.out.join("compare.md").display()
    );
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The file at `rel` here, else the one this build was made from.
fn default_file(rel: &str) -> PathBuf {
    let local = PathBuf::from(rel);
    if local.is_file() {
        local
    } else {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
    }
}

fn jobs_or_all(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn check_digests(path: PathBuf, update: bool, jobs: Option<usize>) -> Result<ExitCode> {
    use fieldsim::check::digests;
    let file = digests::load(&path).map_err(input)?;
    let sets = digests::prepare(&file).map_err(|e| input(anyhow::anyhow!(e)))?;
    let jobs = jobs_or_all(jobs);
    let t0 = Instant::now();
    let progress = Progress::stderr(digests::total_runs(&sets));
    let measured = digests::run(&sets, jobs, &progress);
    progress.finish();
    let wall = t0.elapsed().as_secs_f64();
    let report = digests::judge(&file.digests, &measured);
    if update {
        if !report.failed.is_empty() {
            print!("{}", digests::table(&report, &path));
            eprintln!(
                "error: {} run(s) failed; {} left unchanged",
                report.failed.len(),
                path.display()
            );
            return Ok(ExitCode::from(1));
        }
        let new = digests::updated(&measured);
        output::write_atomic(&path, digests::render(&file, &new).as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        print!("{}", digests::table(&report, &path));
        eprintln!(
            "updated {}: {} digests ({} changed, {} new, {} removed) in {wall:.1} s",
            path.display(),
            new.len(),
            report.changed.len(),
            report.new.len(),
            report.missing.len()
        );
        return Ok(ExitCode::SUCCESS);
    }
    print!("{}", digests::table(&report, &path));
    eprintln!(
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
    Ok(if report.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn check(a: CheckArgs) -> Result<ExitCode> {
    use fieldsim::check;
    if let Some(file) = a.digests {
        let path = file.unwrap_or_else(|| default_file(check::digests::DEFAULT_FILE));
        return check_digests(path, a.update, a.jobs);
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
        scenarios.push(s.remove(0));
    }
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let t0 = Instant::now();
    let result = check::check(&baseline, &scenarios, jobs);
    print!("{}", check::table(&result));
    let wall = t0.elapsed().as_secs_f64();
    if a.update {
        if !result.failures.is_empty() {
            eprintln!(
                "error: {} run(s) failed; {} left unchanged",
                result.failures.len(),
                path.display()
            );
            return Ok(ExitCode::from(1));
        }
        let (new, dropped) = check::updated(&baseline, &result);
        for d in dropped {
            eprintln!("warning: dropped {d} (no finite value: a kidnap never recovered, or none)");
        }
        output::write_atomic(&path, check::render(&new).as_bytes())
            .with_context(|| format!("writing {}", path.display()))?;
        eprintln!(
            "updated {} ({} cases) in {wall:.1} s",
            path.display(),
            new.cases.len()
        );
        return Ok(ExitCode::SUCCESS);
    }
    let regressed = result.verdicts.iter().filter(|v| !v.ok).count();
    eprintln!(
        "{} metrics of {} cases checked in {wall:.1} s: {regressed} regressed, {} failed runs",
        result.verdicts.len(),
        baseline.cases.len(),
        result.failures.len()
    );
    Ok(if result.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn merge_dirs(a: MergeArgs) -> Result<ExitCode> {
    let (_, records) = merge(&a.dirs).map_err(input)?;
    let mut rows = aggregate(&records);
    if let Some(v) = &a.versus {
        add_versus(&mut rows, &records, v);
    }
    let det_rows = detection_rows(&records);
    write_comparison_with(&a.out, &rows, Some(&det_rows))
        .with_context(|| format!("writing the comparison into {}", a.out.display()))?;
    print!("{}", full_markdown(&rows, Some(&det_rows)));
    let failed = records.iter().filter(|r| r.result.is_err()).count();
    eprintln!(
        "merged {} runs ({failed} failed) from {} directories; tables in {}",
        records.len(),
        a.dirs.len(),
        a.out.join("compare.md").display()
    );
    Ok(if failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn run_one(a: RunArgs) -> Result<ExitCode> {
    let localizers = if a.localizers.is_empty() {
        vec!["odometry".to_string()]
    } else {
        a.localizers
    };
    check_localizers(&localizers)?;
    check_detectors(std::slice::from_ref(&a.detector))?;
    let mut overrides = parse_params(&a.params)?;
    set_calibration(
        &mut overrides,
        std::slice::from_ref(&a.detector),
        a.calibration.as_deref(),
    );
    let scenario = suite::load_all(std::slice::from_ref(&a.scenario)).map_err(input)?;
    fieldsim::scenario::check_overrides(&scenario, &overrides).map_err(input)?;
    let scenario = &scenario[0];
    let results = run(&RunRequest {
        scenario,
        detector: &a.detector,
        localizers: &localizers,
        seed: a.seed,
        overrides: &overrides,
    });
    let mut failed = false;
    for (name, r) in results {
        match r {
            Ok(o) => {
                let dir = output::run_dir(&a.out, &scenario.name, &a.detector, &name, a.seed);
                let json = serde_json::to_string_pretty(&o.summary)?;
                fieldsim::compare::write_run(&a.out, &o)
                    .with_context(|| format!("writing {}", dir.display()))?;
                println!("{json}");
                eprintln!("wrote {}", dir.display());
            }
            Err(e) => {
                failed = true;
                eprintln!(
                    "error: run {} / {} / {name} failed: {e}",
                    scenario.name, a.detector
                );
            }
        }
    }
    Ok(if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

fn list() -> Result<ExitCode> {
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
    for (n, d) in detector::DETECTORS {
        println!("  {n:<28} {d}");
    }
    println!("parameters of each: fieldsim params NAME");
    println!("field presets:  {}", field::Field::PRESETS.join(", "));
    println!("robot presets:  {}", field::RobotSpec::PRESETS.join(", "));
    println!(
        "camera presets: {}",
        camera::CameraPreset::PRESETS.join(", ")
    );
    Ok(ExitCode::SUCCESS)
}

fn params(a: ParamsArgs) -> Result<ExitCode> {
    use fieldsim::params_doc;
    let components = match &a.name {
        Some(n) => vec![params_doc::component(n).map_err(input)?],
        None => params_doc::all(),
    };
    let texts: Vec<String> = components.iter().map(params_doc::text).collect();
    println!("{}", texts.join("\n").trim_end());
    Ok(ExitCode::SUCCESS)
}

fn render(a: RenderArgs) -> Result<ExitCode> {
    check_localizers(std::slice::from_ref(&a.localizer))?;
    let scenario = suite::load_all(std::slice::from_ref(&a.scenario)).map_err(input)?;
    let sc = &scenario[0];
    let max_s = sc.world.frames as f64 / sc.world.frame_rate_hz;
    if !(a.at.is_finite() && a.at >= 0.0 && a.at < max_s) {
        bail!(input(anyhow::anyhow!(
            "--at {}: allowed 0 <= at < {max_s} (the scenario's duration)",
            a.at
        )));
    }
    let (w, h, rgb) =
        fieldsim::snapshot::snapshot(sc, &a.localizer, a.seed, a.at, matches!(a.view, View::Top))?;
    fieldsim::snapshot::write_png(&a.out, w, h, &rgb)?;
    eprintln!("wrote {} ({w} × {h})", a.out.display());
    Ok(ExitCode::SUCCESS)
}

fn report(a: ReportArgs) -> Result<ExitCode> {
    use fieldsim::report::{ReportError, write_report};
    let given = if a.scenarios.is_empty() {
        Vec::new()
    } else {
        suite::load_all(&a.scenarios).map_err(input)?
    };
    let t0 = Instant::now();
    let r = match write_report(&a.dir, &given) {
        Ok(r) => r,
        Err(e @ ReportError::NotACompareDir { .. }) => return Err(input(e)),
        Err(e) => return Err(e.into()),
    };
    for n in &r.notes {
        eprintln!("note: {n}");
    }
    eprintln!(
        "wrote {} ({:.1} MB, {} images) and {} plot files in {} in {:.1} s",
        r.path.display(),
        r.bytes as f64 / 1e6,
        r.images,
        r.plot_files.len(),
        a.dir.join(fieldsim::report::PLOTS_DIR).display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => compare(CompareArgs {
            seeds: 3,
            out: PathBuf::from("out"),
            ..Default::default()
        }),
        Some(Cmd::Compare(a)) => compare(a),
        Some(Cmd::Run(a)) => run_one(a),
        Some(Cmd::Render(a)) => render(a),
        Some(Cmd::List) => list(),
        Some(Cmd::Params(a)) => params(a),
        Some(Cmd::Check(a)) => check(a),
        Some(Cmd::Merge(a)) => merge_dirs(a),
        Some(Cmd::Report(a)) => report(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<InputError>().is_some() {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
