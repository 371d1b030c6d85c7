//! The run loop: one scenario × detector × seed, feeding one or more localizers.
//!
//! Per camera frame: the controller picks a walk command from a pose (ground truth in
//! `scripted` mode, the localizer's estimate in `closed-loop` mode), the world steps and
//! renders, the detector turns the frame into percepts, every localizer predicts with
//! the odometry and updates with the percepts, and the harness logs ground truth beside
//! each estimate. In scripted mode all localizers of a pairing see the identical stream
//! (the frame is rendered and detected once); in closed-loop mode each localizer drives
//! its own world.
//!
//! The rooms, one per job of a frame:
//! * `components`: building the detector, the world and one `slot` per localizer;
//! * `stream`: the shared stream: the walk command, stepping the world, the robot's
//!   view, detection and its evaluation against ground truth;
//! * `slot`: feeding one localizer and logging its estimate beside the truth;
//! * `logs`: where the logs go as the frames come (memory, the run directory, nowhere);
//! * `summary`: a finished slot's `summary.json`;
//! * `config`: the build id and the configuration hashes a resumed batch compares.
//!
//! This file holds the public types and the loop that strings the rooms together.

mod components;
mod config;
mod logs;
mod slot;
mod stream;
mod summary;

pub use config::{build_id, config_hash, run_config_hash};
pub use summary::PendingCommit;

use crate::detections::DetectionStats;
use crate::detector::UnknownDetector;
use crate::metrics::{ErrorStats, KidnapRecovery};
use crate::scenario::{ControlMode, Scenario};
use components::Components;
use field::Params;
use localization::{Estimate, LocalizationError};
use logs::Target;
use serde::{Deserialize, Serialize};
use sim::{GroundTruth, SimError, World};
use std::collections::BTreeMap;
use std::time::Instant;
use stream::Stream;
use summary::Finished;

/// Header of `frames.csv` (the contract's columns, in order; `mirror_err_m`, the distance
/// from the estimate to the 180°-mirrored ground truth, is appended after them).
pub const FRAMES_HEADER: &str = "frame,t_s,gt_x_m,gt_y_m,gt_theta_deg,est_x_m,est_y_m,est_theta_deg,pos_err_m,theta_err_deg,quality,percepts,event,mirror_err_m";
/// Header of `detections.csv`: the contract's columns, then `class` (goal, post, beacon,
/// ball) and `status` (`hit`, `false` or `missed`: see [`crate::detections`]).
pub const DETECTIONS_HEADER: &str = "frame,object,est_dist_m,true_dist_m,est_bearing_deg,true_bearing_deg,fitness,visible_frac,class,status";

/// Why a run could not complete.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A localizer could not be built.
    #[error(transparent)]
    Localizer(#[from] LocalizationError),
    /// The detector is unknown.
    #[error(transparent)]
    Detector(#[from] UnknownDetector),
    /// The world could not be built.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The scenario cannot run this detector (it renders no frames, the detector needs
    /// them: [`crate::scenario::check_frames`], which the CLI runs before any run).
    #[error(transparent)]
    Scenario(crate::scenario::ScenarioError),
    /// `[vary]` drew no valid value for this seed.
    #[error(transparent)]
    Vary(#[from] crate::scenario::VaryError),
    /// An external component (`exec:PATH`) could not be started, or its process
    /// crashed, hung or replied with garbage: the message names the frame and holds the
    /// client's last stderr lines.
    #[error("{0}")]
    External(String),
    /// A localizer panicked: only its own run fails (the other localizers of a
    /// shared-stream job go on and are written).
    #[error("{component} panicked {when}: {message}")]
    Panicked {
        /// The component's name.
        component: String,
        /// When: `at frame N`, `while being built`, `while reporting its statistics`.
        when: String,
        /// The panic's message.
        message: String,
    },
    /// A log of the run could not be written (a full disk, a read-only directory, an
    /// output path that is not a regular file: [`crate::output::not_regular`] finds it).
    #[error("writing {}: {source}", path.display())]
    Output {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// A component produced NaN or infinity.
    #[error("{component} produced a non-finite value at frame {frame}")]
    NonFinite {
        /// The component's name.
        component: String,
        /// The frame.
        frame: u64,
    },
}

/// What to run.
#[derive(Debug, Clone)]
pub struct RunRequest<'a> {
    /// The scenario.
    pub scenario: &'a Scenario,
    /// Detector name.
    pub detector: &'a str,
    /// Localizer names (all fed from one stream in scripted mode).
    pub localizers: &'a [String],
    /// Run seed.
    pub seed: u64,
    /// Parameters from the command line per component name, over the scenario's.
    pub overrides: &'a BTreeMap<String, Params>,
}

/// `summary.json` of one run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Localizer name.
    pub localizer: String,
    /// Detector name.
    pub detector: String,
    /// Run seed.
    pub seed: u64,
    /// Control mode.
    pub control: String,
    /// Camera frames simulated.
    pub frames: u64,
    /// Error statistics.
    #[serde(flatten)]
    pub stats: ErrorStats,
    /// Whether the field is point-symmetric ([`crate::metrics::point_symmetric`]): only
    /// then does `mirror_share` measure confusion between twin poses (the tables show it
    /// as "–" elsewhere).
    #[serde(default = "symmetric_unknown")]
    pub symmetric_field: bool,
    /// Recovery after each kidnap.
    pub kidnaps: Vec<KidnapRecovery>,
    /// Recovery after each return from a penalty (the same definition as a kidnap's,
    /// from the start of the frame the robot was put back in: [`KidnapRecovery`]).
    #[serde(default)]
    pub penalty_returns: Vec<KidnapRecovery>,
    /// The values `[vary]` drew for this seed (absent when the scenario varies nothing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vary: Option<crate::scenario::Drawn>,
    /// Detection statistics per class (the run's detector against ground truth; in
    /// scripted mode the same for every localizer of a seed).
    #[serde(default)]
    pub detections: DetectionStats,
    /// Camera frames the robot did not get (`[sensor] drop_rate`, `drop_frames` events):
    /// each is marked `frame-dropped` in `frames.csv`'s `event` column.
    #[serde(default)]
    pub dropped_frames: u64,
    /// By how many frames the percepts reached the localizers late
    /// (`[sensor] latency_ms`; 0 = with their own frame).
    #[serde(default)]
    pub latency_frames: u64,
    /// Resets or injections the localizer reports.
    pub resets: u64,
    /// In a run without kidnaps and penalty returns, every reset is a false one: `resets`
    /// then, `null` in runs with either (where resets are expected).
    #[serde(default)]
    pub false_resets: Option<u64>,
    /// Frames per second of wall time for this run (its share of the shared stream plus
    /// its own localizer time).
    pub frames_per_s: f64,
    /// Simulated seconds per wall second.
    pub real_time_factor: f64,
    /// SHA-256 of `frames.csv`: equal digests mean bit-identical runs.
    pub digest: String,
    /// Hash of everything that determines the run (scenario file, detector, localizer,
    /// parameters, seed, fieldsim version, the executable's [`build_id`]).
    pub config_hash: String,
    /// fieldsim version.
    pub fieldsim_version: String,
}

/// A summary written before [`Summary::symmetric_field`] existed: its mirror share is
/// shown, as it was.
fn symmetric_unknown() -> bool {
    true
}

/// One finished run: its logs and summary (the logs kept in memory: [`run`],
/// [`run_with_hook`]).
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// `frames.csv` contents.
    pub frames_csv: String,
    /// `detections.csv` contents.
    pub detections_csv: String,
    /// `gt.tum`: the ground-truth trajectory in TUM format (`t x y z qx qy qz qw`).
    pub gt_tum: String,
    /// `est.tum`: the estimated trajectory in TUM format, frame by frame beside `gt.tum`.
    pub est_tum: String,
    /// `summary.json` contents.
    pub summary: Summary,
}

/// Runs one request. In scripted mode all localizers share one world; in closed-loop
/// mode each gets its own. Returns one result per localizer, in request order: a
/// localizer that fails (NaN, a refused parameter) fails alone.
///
/// Frames are rendered only when the detector needs them (a batch of `oracle` runs skips
/// the renderer, its most expensive stage); the logs are the same either way, because
/// rendering draws from its own random stream and nothing else reads the image.
pub fn run(req: &RunRequest<'_>) -> Vec<(String, Result<RunOutput, RunError>)> {
    settle(dispatch(req, false, Target::Memory, &mut |_| true))
}

/// Each result with its commit applied (in request order): a commit that fails fails its
/// run.
fn settle(results: Vec<(String, Finished)>) -> Vec<(String, Result<RunOutput, RunError>)> {
    results
        .into_iter()
        .map(|(name, r)| {
            let r = r.and_then(|(o, pending)| {
                pending.map_or(Ok(()), PendingCommit::apply)?;
                Ok(o)
            });
            (name, r)
        })
        .collect()
}

/// [`run`], streaming each localizer's logs into its run directory under `out`
/// ([`crate::output::run_dir`]) as the frames come, so that a run's memory does not grow
/// with its length: `frames.csv`, `detections.csv`, `gt.tum` and `est.tum` under
/// temporary names, renamed into place when the run completes, then `summary.json` last
/// (a failed earlier attempt's `error.txt` removed). A run that fails leaves no file of
/// this attempt under a final name. With `out` = `None` nothing is written (the digests
/// are still taken). Returns each localizer's summary, in request order.
pub fn run_into(
    req: &RunRequest<'_>,
    out: Option<&std::path::Path>,
) -> Vec<(String, Result<Summary, RunError>)> {
    let target = match out {
        Some(dir) => Target::Disk(dir),
        None => Target::Discard,
    };
    settle(dispatch(req, false, target, &mut |_| true))
        .into_iter()
        .map(|(name, r)| (name, r.map(|o| o.summary)))
        .collect()
}

/// A run's summary with the commit that completes it on disk, if any
/// ([`run_into_deferred`]).
pub type Deferred = Result<(Summary, Option<PendingCommit>), RunError>;

/// [`run_into`] leaving the last step of each run written to disk to the caller: its
/// logs are written out under temporary names, and the returned [`PendingCommit`] syncs
/// them, renames them into place and writes `summary.json` when applied. A batch applies
/// the commits on a thread of their own, so that its workers go on simulating while the
/// disk syncs. With `out` = `None` there is nothing to commit (`None` beside each
/// summary).
pub fn run_into_deferred(
    req: &RunRequest<'_>,
    out: Option<&std::path::Path>,
) -> Vec<(String, Deferred)> {
    let target = match out {
        Some(dir) => Target::Disk(dir),
        None => Target::Discard,
    };
    dispatch(req, false, target, &mut |_| true)
        .into_iter()
        .map(|(name, r)| (name, r.map(|(o, p)| (o.summary, p))))
        .collect()
}

/// What a hook sees after each frame.
pub struct FrameView<'a> {
    /// Frame index.
    pub frame: u64,
    /// The world after the step (image, configuration).
    pub world: &'a World,
    /// Ground truth at the capture.
    pub truth: &'a GroundTruth,
    /// The step's observation, from which the localizers' [`crate::boundary::view`] of
    /// the frame was made (odometry, camera, sensor): a hook can feed further localizers
    /// exactly what the run loop fed its own.
    pub observation: &'a sim::Observation,
    /// The estimate of each localizer still running, in request order.
    pub estimates: &'a [Estimate],
    /// The localizers this job feeds, as requested (all of them in scripted mode, one in
    /// closed loop, where each localizer drives a world of its own).
    pub job: &'a [String],
    /// The percepts every localizer was fed this frame (the detector's of this frame, or
    /// under `[sensor] latency_ms` those of an earlier capture; none from a dropped
    /// frame).
    pub percepts: &'a field::Percepts,
    slots: &'a [slot::Slot],
}

impl FrameView<'_> {
    /// The localizers still running, in request order, beside [`FrameView::estimates`]:
    /// their names and the localizers themselves (for their
    /// [`localization::Localizer::belief`]).
    pub fn localizers(&self) -> impl Iterator<Item = (&str, &dyn localization::Localizer)> {
        self.slots
            .iter()
            .filter(|s| s.failed.is_none())
            .map(|s| (s.name.as_str(), &*s.localizer))
    }
}

/// [`run`], calling `hook` after every frame; the run stops early when it returns false.
/// Frames are always rendered (when the scenario renders at all), so the hook can look at
/// `world.image()` whatever the detector.
pub fn run_with_hook(
    req: &RunRequest<'_>,
    hook: &mut dyn FnMut(&FrameView<'_>) -> bool,
) -> Vec<(String, Result<RunOutput, RunError>)> {
    settle(dispatch(req, true, Target::Memory, hook))
}

/// [`run_into`] (the logs streamed into the run directories under `out`), calling
/// `hook` after every frame as [`run_with_hook`] does.
pub fn run_into_with_hook(
    req: &RunRequest<'_>,
    out: Option<&std::path::Path>,
    hook: &mut dyn FnMut(&FrameView<'_>) -> bool,
) -> Vec<(String, Result<Summary, RunError>)> {
    let target = match out {
        Some(dir) => Target::Disk(dir),
        None => Target::Discard,
    };
    settle(dispatch(req, true, target, hook))
        .into_iter()
        .map(|(name, r)| (name, r.map(|o| o.summary)))
        .collect()
}

fn dispatch(
    req: &RunRequest<'_>,
    render_always: bool,
    target: Target<'_>,
    hook: &mut dyn FnMut(&FrameView<'_>) -> bool,
) -> Vec<(String, Finished)> {
    // the scenario this seed runs: `[vary]`'s draws come from world-side streams
    let varied = match req
        .scenario
        .for_seed(req.seed, crate::boundary::world_root(req.seed))
    {
        Ok(s) => s,
        Err(e) => {
            return req
                .localizers
                .iter()
                .map(|n| (n.clone(), Err(RunError::Vary(e.clone()))))
                .collect();
        }
    };
    let req = &RunRequest {
        scenario: &varied,
        ..req.clone()
    };
    match req.scenario.control {
        ControlMode::Scripted => run_job(req, req.localizers, render_always, target, hook),
        ControlMode::ClosedLoop => req
            .localizers
            .iter()
            .flat_map(|l| run_job(req, std::slice::from_ref(l), render_always, target, hook))
            .collect(),
    }
}

/// One job: one world feeding the localizers `names`.
fn run_job(
    req: &RunRequest<'_>,
    names: &[String],
    render_always: bool,
    target: Target<'_>,
    hook: &mut dyn FnMut(&FrameView<'_>) -> bool,
) -> Vec<(String, Finished)> {
    let sc = req.scenario;
    let mut c = match Components::build(req, names, render_always, target) {
        Ok(c) => c,
        Err(e) => {
            return names
                .iter()
                .map(|n| (n.clone(), Err(e.duplicate())))
                .collect();
        }
    };
    let mut stream = Stream::new(sc, &c.landmarks, c.detector.reports());
    let mut estimates: Vec<Estimate> = Vec::with_capacity(names.len());
    for frame in 0..sc.world.frames {
        stream.frames = frame + 1;
        let t0 = Instant::now();
        let drive = stream.drive_pose(sc.control, c.slots.first_mut(), frame);
        let (obs, gt) = stream.step(&mut c.world, sc, &drive);
        let mut view = crate::boundary::view(&c.world, &obs, &sc.world.field);
        if let Err(e) = stream.detect(&mut c.detector, &c.world, &view, req.detector, frame) {
            for slot in c.slots.iter_mut().filter(|s| s.failed.is_none()) {
                slot.failed = Some(e.duplicate());
            }
            break;
        }
        stream.evaluate(frame, &obs, &gt, &c.world, &c.landmarks);
        stream.deliver(frame, &view);
        stream.log_columns(frame, obs.t_s, &gt);
        view.percepts_from = stream.delivered_from;
        stream.shared_time += t0.elapsed();

        for slot in c.slots.iter_mut().filter(|s| s.failed.is_none()) {
            if let Some(est) = slot.feed(frame, &obs, &gt, &view, &stream) {
                estimates.push(est);
            }
        }
        let go_on = hook(&FrameView {
            frame,
            world: &c.world,
            truth: &gt,
            observation: &obs,
            estimates: &estimates,
            job: names,
            percepts: stream.fed(),
            slots: &c.slots,
        });
        estimates.clear();
        if !go_on {
            break;
        }
    }
    summary::finish(req, c, &stream)
}

/// The message of a caught panic's payload (`"panic"` when it is neither text nor a
/// string).
pub fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// Runs `f`, one call into a localizer, turning a panic into the [`RunError::Panicked`]
/// of localizer `name` (`when` says at which point), so that a panicking localizer fails
/// its own run only.
pub(crate) fn guarded<T>(
    name: &str,
    when: impl FnOnce() -> String,
    f: impl FnOnce() -> T,
) -> Result<T, RunError> {
    // the localizer is never called again after a panic (its slot is failed), so no
    // broken invariant of it can be observed
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| RunError::Panicked {
        component: format!("localizer `{name}`"),
        when: when(),
        message: panic_message(p.as_ref()),
    })
}

impl RunError {
    /// A log `path` could not be written.
    pub(crate) fn output(path: &std::path::Path, source: std::io::Error) -> RunError {
        RunError::Output {
            path: path.to_path_buf(),
            source,
        }
    }

    /// A copy of an error that fails every localizer of a job (the error types of the
    /// build steps are `Clone`; a non-finite value is rebuilt).
    fn duplicate(&self) -> RunError {
        match self {
            RunError::Localizer(e) => RunError::Localizer(e.clone()),
            RunError::Detector(e) => RunError::Detector(e.clone()),
            RunError::Sim(e) => RunError::Sim(e.clone()),
            RunError::Scenario(e) => RunError::Scenario(e.clone()),
            RunError::Vary(e) => RunError::Vary(e.clone()),
            RunError::External(m) => RunError::External(m.clone()),
            RunError::Panicked {
                component,
                when,
                message,
            } => RunError::Panicked {
                component: component.clone(),
                when: when.clone(),
                message: message.clone(),
            },
            RunError::Output { path, source } => RunError::Output {
                path: path.clone(),
                source: std::io::Error::new(source.kind(), source.to_string()),
            },
            RunError::NonFinite { component, frame } => RunError::NonFinite {
                component: component.clone(),
                frame: *frame,
            },
        }
    }
}
