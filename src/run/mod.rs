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
//! * `summary`: a finished slot's `summary.json`;
//! * `config`: the build id and the configuration hashes a resumed batch compares.
//!
//! This file holds the public types and the loop that strings the rooms together.

mod components;
mod config;
mod slot;
mod stream;
mod summary;

pub use config::{build_id, config_hash, run_config_hash};

use crate::detections::DetectionStats;
use crate::detector::UnknownDetector;
use crate::metrics::{ErrorStats, KidnapRecovery};
use crate::scenario::{ControlMode, Scenario};
use components::Components;
use field::Params;
use localization::{Estimate, LocalizationError};
use serde::{Deserialize, Serialize};
use sim::{GroundTruth, SimError, World};
use std::collections::BTreeMap;
use std::time::Instant;
use stream::Stream;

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
    /// Recovery after each kidnap.
    pub kidnaps: Vec<KidnapRecovery>,
    /// The values `[vary]` drew for this seed (absent when the scenario varies nothing).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vary: Option<crate::scenario::Drawn>,
    /// Detection statistics per class (the run's detector against ground truth; in
    /// scripted mode the same for every localizer of a seed).
    #[serde(default)]
    pub detections: DetectionStats,
    /// Resets or injections the localizer reports.
    pub resets: u64,
    /// In a run without kidnaps, every reset is a false one: `resets` then, `null` in runs
    /// with kidnaps (where resets are expected).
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

/// One finished run: its logs and summary.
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
    dispatch(req, false, &mut |_| true)
}

/// What a hook sees after each frame.
pub struct FrameView<'a> {
    /// Frame index.
    pub frame: u64,
    /// The world after the step (image, configuration).
    pub world: &'a World,
    /// Ground truth at the capture.
    pub truth: &'a GroundTruth,
    /// The estimate of each localizer still running, in request order.
    pub estimates: &'a [Estimate],
}

/// [`run`], calling `hook` after every frame; the run stops early when it returns false.
/// Frames are always rendered (when the scenario renders at all), so the hook can look at
/// `world.image()` whatever the detector.
pub fn run_with_hook(
    req: &RunRequest<'_>,
    hook: &mut dyn FnMut(&FrameView<'_>) -> bool,
) -> Vec<(String, Result<RunOutput, RunError>)> {
    dispatch(req, true, hook)
}

fn dispatch(
    req: &RunRequest<'_>,
    render_always: bool,
    hook: &mut dyn FnMut(&FrameView<'_>) -> bool,
) -> Vec<(String, Result<RunOutput, RunError>)> {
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
        ControlMode::Scripted => run_job(req, req.localizers, render_always, hook),
        ControlMode::ClosedLoop => req
            .localizers
            .iter()
            .flat_map(|l| run_job(req, std::slice::from_ref(l), render_always, hook))
            .collect(),
    }
}

/// One job: one world feeding the localizers `names`.
fn run_job(
    req: &RunRequest<'_>,
    names: &[String],
    render_always: bool,
    hook: &mut dyn FnMut(&FrameView<'_>) -> bool,
) -> Vec<(String, Result<RunOutput, RunError>)> {
    let sc = req.scenario;
    let mut c = match Components::build(req, names, render_always) {
        Ok(c) => c,
        Err(e) => {
            return names
                .iter()
                .map(|n| (n.clone(), Err(e.duplicate())))
                .collect();
        }
    };
    let mut stream = Stream::new(sc, &c.landmarks);
    let mut estimates: Vec<Estimate> = Vec::with_capacity(names.len());
    for frame in 0..sc.world.frames {
        stream.frames = frame + 1;
        let t0 = Instant::now();
        let drive = stream.drive_pose(sc.control, c.slots.first());
        let (obs, gt) = stream.step(&mut c.world, sc, &drive);
        let view = crate::boundary::view(&c.world, &obs, &sc.world.field);
        if let Err(e) = stream.detect(&mut c.detector, &c.world, &view, req.detector, frame) {
            for slot in c.slots.iter_mut().filter(|s| s.failed.is_none()) {
                slot.failed = Some(e.duplicate());
            }
            break;
        }
        stream.evaluate(frame, &obs, &gt, &c.world, &c.landmarks);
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
            estimates: &estimates,
        });
        estimates.clear();
        if !go_on {
            break;
        }
    }
    summary::finish(req, c, &stream)
}

impl RunError {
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
            RunError::NonFinite { component, frame } => RunError::NonFinite {
                component: component.clone(),
                frame: *frame,
            },
        }
    }
}
