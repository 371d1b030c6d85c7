//! The command line's flags (clap). Parsing only: what the flags mean is in the
//! command modules beside this one.

use crate::compare::Shard;
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Deterministic RoboCup soccer-field simulator and localization evaluation harness.
///
/// Without a command, runs `compare` on the default suite.
#[derive(Parser)]
#[command(version, about, long_about = None)]
pub struct Cli {
    /// The command (none: `compare` on the default suite).
    #[command(subcommand)]
    pub command: Option<Cmd>,
}

/// The commands.
#[derive(Subcommand)]
pub enum Cmd {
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
    /// The process protocol of `exec:PATH` components: version, messages, JSON Schema.
    Protocol(ProtocolArgs),
}

/// `fieldsim protocol`.
#[derive(clap::Args)]
pub struct ProtocolArgs {
    /// Print the JSON Schema of every message (both directions).
    #[arg(long)]
    pub schema: bool,
    /// Serve as a trivial localizer client on stdin/stdout (answers every frame with the
    /// announced start pose): the protocol's overhead benchmark runs it.
    #[arg(long, hide = true)]
    pub trivial_client: bool,
}

/// `fieldsim params`.
#[derive(clap::Args)]
pub struct ParamsArgs {
    /// A localizer or detector (`fieldsim list` names them); without it, every one.
    pub name: Option<String>,
}

/// `fieldsim report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// A `compare --out` (or `merge --out`) directory.
    pub dir: PathBuf,
    /// Scenario files, directories or names for the sample frames and the field under the
    /// trajectories (default: the default suite's file of each scenario's name).
    #[arg(long = "scenario", short = 's')]
    pub scenarios: Vec<String>,
}

/// `fieldsim merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// Shard output directories.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write compare.md, compare.csv and compare.json.
    #[arg(long)]
    pub out: PathBuf,
    /// Paired differences against localizer L, as `compare --versus L`.
    #[arg(long, value_name = "L")]
    pub versus: Option<String>,
}

/// `fieldsim check`.
#[derive(clap::Args)]
pub struct CheckArgs {
    /// Baseline file (default: `baselines/accuracy.toml` here, else the one this build was
    /// made from).
    #[arg(long)]
    pub baseline: Option<PathBuf>,
    /// Rewrite the baseline's values from this run instead of judging them.
    #[arg(long)]
    pub update: bool,
    /// With --update: drop a guarded metric that has no finite value any more (a kidnap
    /// never recovered) instead of refusing to update.
    #[arg(long, requires = "update")]
    pub drop_non_finite: bool,
    /// Parallel runs (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Check golden digests instead: rerun every run of FILE's sets (default:
    /// `baselines/digests.toml`) and name each run whose digest changed; with `--update`,
    /// rewrite FILE's digests.
    #[arg(long, value_name = "FILE", num_args = 0..=1, conflicts_with = "baseline")]
    pub digests: Option<Option<PathBuf>>,
}

/// `fieldsim compare` (and no command at all).
#[derive(clap::Args, Default)]
pub struct CompareArgs {
    /// Scenario files, directories, or names from the default suite (default: the suite).
    pub scenarios: Vec<String>,
    /// Localizers to compare (repeatable; default: the main ones, see `fieldsim list`).
    #[arg(long = "localizer", short = 'l')]
    pub localizers: Vec<String>,
    /// Detectors (repeatable; default: scanlines with `--calibration auto`, the main job's).
    #[arg(long = "detector", short = 'd')]
    pub detectors: Vec<String>,
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
    /// Parallel runs (default: all cores).
    #[arg(long, short = 'j')]
    pub jobs: Option<usize>,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Component parameter `NAME.KEY=VALUE` (e.g. `odometry.sigma_x_per_m=0.2`), over the
    /// scenario's `[localizer.NAME]` / `[detector.NAME]` tables.
    #[arg(long = "param", short = 'p')]
    pub params: Vec<String>,
    /// Colour-filter calibration of every real detector: `static` (the committed tables)
    /// or `auto` (luminance-driven recalibration and exposure control); the same as
    /// `-p DETECTOR.calibration=MODE` for each of them.
    #[arg(long, value_parser = ["static", "auto"])]
    pub calibration: Option<String>,
    /// Run only shard I of N (`I/N`, 1-based): the jobs whose index in the batch's fixed
    /// order is I-1 modulo N; combine the shards' directories with `fieldsim merge`.
    #[arg(long)]
    pub shard: Option<Shard>,
    /// Run everything again, even runs whose summary.json in the output directory is of
    /// the same configuration (by default those are skipped and their summary reused).
    #[arg(long)]
    pub fresh: bool,
    /// Paired differences of every localizer against localizer L (same seeds), with
    /// bootstrap intervals: an extra table in compare.md, extra columns in compare.csv.
    /// L is added to the localizers when it is not among them.
    #[arg(long, value_name = "L")]
    pub versus: Option<String>,
}

/// `fieldsim run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Scenario file or name.
    pub scenario: String,
    /// Localizers (repeatable; default: odometry).
    #[arg(long = "localizer", short = 'l')]
    pub localizers: Vec<String>,
    /// Detector.
    #[arg(long, short = 'd', default_value = "oracle")]
    pub detector: String,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Component parameter `NAME.KEY=VALUE`.
    #[arg(long = "param", short = 'p')]
    pub params: Vec<String>,
    /// Colour-filter calibration of every real detector: `static` (the committed tables)
    /// or `auto` (luminance-driven recalibration and exposure control); the same as
    /// `-p DETECTOR.calibration=MODE` for each of them.
    #[arg(long, value_parser = ["static", "auto"])]
    pub calibration: Option<String>,
    /// Also write the run as an MCAP recording with Foxglove's schemas (camera image,
    /// ground truth, estimates, beliefs, percepts, errors, events: docs/recording.md).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
}

/// What `fieldsim render` draws.
#[derive(Clone, Copy, ValueEnum)]
pub enum View {
    /// The frame exactly as the robot gets it, converted to RGB.
    Camera,
    /// The field from above: true pose, estimate, other robots, ball.
    Top,
}

/// `fieldsim render`.
#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scenario file or name.
    pub scenario: String,
    /// Time of the frame, seconds.
    #[arg(long)]
    pub at: f64,
    /// Run seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// What to draw.
    #[arg(long, value_enum, default_value_t = View::Camera)]
    pub view: View,
    /// Localizer whose estimate the top view shows.
    #[arg(long, default_value = "odometry")]
    pub localizer: String,
    /// Output PNG.
    #[arg(long)]
    pub out: PathBuf,
}
