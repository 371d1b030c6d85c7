//! The `fieldsim` command line as a library: `src/main.rs` only calls [`main`]. The flags
//! are in [`args`]; each command is a module here (`compare` and `merge`, `run`, `check`,
//! `render` and `report`, `list`, `params`), and the policy they share (default localizers, detector and
//! calibration, name checks, the job count, where default files are, the exit status of an
//! error) is in this file, with unit tests.
//!
//! Exit status: 0 success, 1 a run failed (or an output could not be written), 2 bad
//! input (usage, scenario files, unknown names, refused parameters).
//!
//! A new command is an args struct in [`args`], a module here and one arm in [`dispatch`].

/// Prints a result on stdout ([`stdio::print`]): `out!(...)?`.
macro_rules! out {
    ($($t:tt)*) => {
        $crate::cli::stdio::print(&format!($($t)*))
    };
}

/// A line on stderr that never fails ([`stdio::say`]).
macro_rules! say {
    ($($t:tt)*) => {
        $crate::cli::stdio::say(&format!($($t)*))
    };
}

pub mod args;
pub mod check;
pub mod compare;
pub mod list;
pub mod overrides;
pub mod params;
pub mod protocol;
pub mod render;
pub mod run;
pub mod stdio;

use crate::compare::{
    DEFAULT_CALIBRATION, DEFAULT_DETECTOR, DEFAULT_LOCALIZERS, Runner, Simulator,
};
use anyhow::Result;
pub use args::{Cli, Cmd};
use clap::Parser as _;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// How a command ended, when it did not fail with an error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    /// Everything done: status 0.
    Success,
    /// Done, but a run failed or a check did not pass: status 1.
    Failed,
}

impl Exit {
    /// [`Exit::Failed`] when `failed`, else [`Exit::Success`].
    pub fn failed_if(failed: bool) -> Exit {
        if failed { Exit::Failed } else { Exit::Success }
    }

    /// The exit status.
    pub fn code(self) -> u8 {
        match self {
            Exit::Success => 0,
            Exit::Failed => 1,
        }
    }
}

/// Bad input: exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0:#}")]
pub struct InputError(pub anyhow::Error);

/// Wraps an error as bad input (exit status 2).
pub fn input<E: Into<anyhow::Error>>(e: E) -> anyhow::Error {
    InputError(e.into()).into()
}

/// The exit status of a command's error: 2 for bad input ([`InputError`], an output
/// path that is not a regular file: [`crate::output::NotRegularFile`], or an output
/// directory another fieldsim is writing: [`crate::output::Locked`]), else 1.
pub fn error_status(e: &anyhow::Error) -> u8 {
    let refused_output = e
        .chain()
        .any(|c| crate::output::not_regular(c).is_some() || crate::output::locked(c).is_some());
    if e.downcast_ref::<InputError>().is_some() || refused_output {
        2
    } else {
        1
    }
}

/// Parses `args` (the program name first) and runs the command; prints errors on stderr as
/// `error: ...` and returns the exit status.
pub fn main<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            // usage errors go to stderr with status 2; --help and --version to stdout, 0
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    match dispatch(cli, &Simulator) {
        Ok(exit) => ExitCode::from(exit.code()),
        Err(e) => {
            say!("error: {e:#}");
            ExitCode::from(error_status(&e))
        }
    }
}

/// Runs a parsed command line; `runner` runs the simulations ([`Simulator`] in the
/// shipped binary; tests inject their own).
pub fn dispatch(cli: Cli, runner: &dyn Runner) -> Result<Exit> {
    match cli.command {
        None => compare::compare(default_compare(), runner),
        Some(Cmd::Compare(a)) => compare::compare(a, runner),
        Some(Cmd::Run(a)) => run::run(a, runner),
        Some(Cmd::Render(a)) => render::render(a),
        Some(Cmd::List) => list::list(),
        Some(Cmd::Params(a)) => params::params(a),
        Some(Cmd::Check(a)) => check::check(a, runner),
        Some(Cmd::Merge(a)) => compare::merge(a),
        Some(Cmd::Report(a)) => render::report(a),
        Some(Cmd::Protocol(a)) => protocol::protocol(a),
    }
}

/// What `fieldsim` without a command runs: `compare` on the default suite with 3 seeds into
/// `out/`.
pub fn default_compare() -> args::CompareArgs {
    args::CompareArgs {
        seeds: 3,
        out: PathBuf::from("out"),
        ..Default::default()
    }
}

/// Refuses a localizer name that is not registered, listing the known ones.
pub fn check_localizers(names: &[String]) -> Result<()> {
    let known = localization::names();
    for n in names {
        if crate::external::is_exec(n) {
            crate::external::check(n).map_err(|e| input(anyhow::anyhow!(e)))?;
        } else if !known.contains(&n.as_str()) && !crate::external::is_linked(n) {
            return Err(input(anyhow::anyhow!(
                "unknown localizer `{n}`; known: {}",
                known.join(", ")
            )));
        }
    }
    Ok(())
}

/// Refuses a detector name that is not registered, listing the known ones.
pub fn check_detectors(names: &[String]) -> Result<()> {
    for n in names {
        crate::detector::check(n).map_err(input)?;
    }
    Ok(())
}

/// `compare`'s localizers: the given ones, or [`DEFAULT_LOCALIZERS`]; the `--versus`
/// reference is added when it is not among them.
pub fn compare_localizers(given: Vec<String>, versus: Option<&str>) -> Vec<String> {
    let mut localizers: Vec<String> = if given.is_empty() {
        DEFAULT_LOCALIZERS.iter().map(|s| s.to_string()).collect()
    } else {
        given
    };
    if let Some(v) = versus
        && !localizers.iter().any(|l| l == v)
    {
        localizers.push(v.to_string());
    }
    localizers
}

/// `compare`'s detectors and filter calibration: without `--detector`, the main job's
/// detector with automatic calibration unless `--calibration` says otherwise; with
/// `--detector`, those and `--calibration` as given.
pub fn compare_detectors(
    given: Vec<String>,
    calibration: Option<String>,
) -> (Vec<String>, Option<String>) {
    if given.is_empty() {
        (
            vec![DEFAULT_DETECTOR.to_string()],
            calibration.or_else(|| Some(DEFAULT_CALIBRATION.to_string())),
        )
    } else {
        (given, calibration)
    }
}

/// `--jobs` (refused outside `1 ..= MAX_JOBS`: bad input), or every core (at most
/// [`crate::compare::MAX_JOBS`]).
pub fn jobs_or_all(jobs: Option<usize>) -> Result<usize> {
    match jobs {
        Some(j) => {
            crate::compare::check_jobs(j).map_err(input)?;
            Ok(j)
        }
        None => Ok(std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(crate::compare::MAX_JOBS)),
    }
}

/// The file at `rel` in the working directory when it exists, else the one in the source
/// tree this build was made from.
pub fn default_file(rel: &str) -> PathBuf {
    let local = PathBuf::from(rel);
    if local.is_file() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("fieldsim").chain(args.iter().copied()))
    }

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn no_command_is_compare_on_the_default_suite_with_three_seeds_into_out() {
        assert!(parse(&[]).unwrap().command.is_none());
        let a = default_compare();
        assert_eq!((a.seeds, a.out.as_path()), (3, Path::new("out")));
        assert!(a.scenarios.is_empty() && a.localizers.is_empty() && a.detectors.is_empty());
        assert!(!a.fresh && a.shard.is_none() && a.versus.is_none());
    }

    #[test]
    fn the_main_job_is_scanlines_with_auto_calibration_unless_told_otherwise() {
        assert_eq!(
            compare_detectors(vec![], None),
            (strings(&["scanlines"]), Some("auto".to_string()))
        );
        assert_eq!(
            compare_detectors(vec![], Some("static".into())),
            (strings(&["scanlines"]), Some("static".to_string()))
        );
        // an explicit detector keeps the static filters unless asked
        assert_eq!(
            compare_detectors(strings(&["ga-cellular"]), None),
            (strings(&["ga-cellular"]), None)
        );
    }

    #[test]
    fn versus_adds_its_reference_to_the_localizers_once() {
        let main = compare_localizers(vec![], None);
        assert_eq!(main, strings(DEFAULT_LOCALIZERS));
        assert_eq!(
            compare_localizers(strings(&["odometry"]), Some("ekf")),
            strings(&["odometry", "ekf"])
        );
        assert_eq!(
            compare_localizers(strings(&["ekf", "mcl"]), Some("ekf")),
            strings(&["ekf", "mcl"])
        );
    }

    #[test]
    fn unknown_names_are_bad_input_listing_the_known_ones() {
        let e = check_localizers(&strings(&["ekf", "kalmann"])).unwrap_err();
        assert_eq!(error_status(&e), 2);
        let msg = e.to_string();
        assert!(msg.contains("kalmann") && msg.contains("odometry"), "{msg}");
        let e = check_detectors(&strings(&["eyes"])).unwrap_err();
        assert_eq!(error_status(&e), 2);
        assert!(e.to_string().contains("oracle"), "{e}");
        assert!(check_localizers(&strings(&localization::names())).is_ok());
        assert!(check_detectors(&strings(&["oracle", "scanlines"])).is_ok());
        // any other error is status 1
        assert_eq!(error_status(&anyhow::anyhow!("disk on fire")), 1);
    }

    #[test]
    fn check_digests_takes_an_optional_file_and_excludes_baseline() {
        let Some(Cmd::Check(a)) = parse(&["check", "--digests"]).unwrap().command else {
            panic!("not check")
        };
        assert_eq!(a.digests, Some(None));
        let Some(Cmd::Check(a)) = parse(&["check", "--digests", "d.toml", "--update"])
            .unwrap()
            .command
        else {
            panic!("not check")
        };
        assert_eq!(a.digests, Some(Some(PathBuf::from("d.toml"))));
        assert!(a.update);
        let Some(Cmd::Check(a)) = parse(&["check"]).unwrap().command else {
            panic!("not check")
        };
        assert_eq!(a.digests, None);
        let e = parse(&["check", "--digests", "--baseline", "b.toml"])
            .err()
            .unwrap();
        assert!(e.use_stderr());
    }

    #[test]
    fn a_shard_is_parsed_and_checked_by_the_flags() {
        let Some(Cmd::Compare(a)) = parse(&["compare", "--shard", "2/3"]).unwrap().command else {
            panic!("not compare")
        };
        assert_eq!(a.shard.map(|s| (s.index, s.count)), Some((2, 3)));
        for bad in ["0/2", "3/2", "1", "a/b"] {
            assert!(parse(&["compare", "--shard", bad]).is_err(), "{bad}");
        }
    }

    #[test]
    fn default_files_prefer_the_working_directory_then_the_source_tree() {
        let p = default_file("baselines/no-such-file.toml");
        assert_eq!(
            p,
            Path::new(env!("CARGO_MANIFEST_DIR")).join("baselines/no-such-file.toml")
        );
    }
}
