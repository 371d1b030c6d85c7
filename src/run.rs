//! The run loop: one scenario × detector × seed, feeding one or more localizers.
//!
//! Per camera frame: the controller picks a walk command from a pose (ground truth in
//! `scripted` mode, the localizer's estimate in `closed-loop` mode), the world steps and
//! renders, the detector turns the frame into percepts, every localizer predicts with
//! the odometry and updates with the percepts, and the harness logs ground truth beside
//! each estimate. In scripted mode all localizers of a pairing see the identical stream
//! (the frame is rendered and detected once); in closed-loop mode each localizer drives
//! its own world.

use crate::detections::{DetectionLog, DetectionStats};
use crate::detector::{Detector, UnknownDetector};
use crate::metrics::{ErrorSeries, ErrorStats, KidnapRecovery};
use crate::scenario::{ControlMode, Scenario};
use behavior::WaypointController;
use field::{Params, Percepts, Pose2, angle_diff};
use localization::{Estimate, LocalizationError, Localizer};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use sim::{Command, GroundTruth, SimError, World};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::time::{Duration, Instant};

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

/// A localizer being fed, with its logs.
struct Slot {
    name: String,
    localizer: Box<dyn Localizer>,
    frames_csv: String,
    gt_tum: String,
    est_tum: String,
    errors: ErrorSeries,
    own_time: Duration,
    failed: Option<RunError>,
    config_hash: String,
}

/// Hex SHA-256.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    let mut s = String::with_capacity(64);
    for b in d {
        let _ = write!(s, "{b:02x}");
    }
    s
}

/// The parameters a component gets: the scenario's table, then the command line's.
fn params_for(
    name: &str,
    scenario_params: &BTreeMap<String, Params>,
    overrides: &BTreeMap<String, Params>,
) -> Params {
    let base = scenario_params.get(name).cloned().unwrap_or_default();
    match overrides.get(name) {
        Some(o) => base.merged(o),
        None => base,
    }
}

/// Identity of the running executable: the SHA-256 of its bytes, computed once per
/// process ("unknown" when it cannot be read). Part of [`config_hash`], so that a
/// resumed `compare` never reuses a summary made by other code (during development the
/// version does not change with every edit).
pub fn build_id() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        // streamed in 64 KiB chunks: reading the whole executable (tens of MB) at once
        // would set the process's peak memory for the rest of a batch
        let hash = || -> std::io::Result<String> {
            use std::io::Read as _;
            let mut f = std::fs::File::open(std::env::current_exe()?)?;
            let mut h = Sha256::new();
            let mut buf = vec![0u8; 1 << 16];
            loop {
                let n = f.read(&mut buf)?;
                if n == 0 {
                    break;
                }
                h.update(&buf[..n]);
            }
            let mut s = String::with_capacity(64);
            for b in h.finalize() {
                let _ = write!(s, "{b:02x}");
            }
            Ok(s)
        };
        hash().unwrap_or_else(|_| "unknown".to_string())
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
    for (k, v) in detector_params.iter() {
        let _ = writeln!(text, "detector-param {k}={v}");
    }
    sha256_hex(text.as_bytes())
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
    let params = params_for(localizer, &scenario.localizer_params, overrides);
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
    match req.scenario.control {
        ControlMode::Scripted => run_shared(req, req.localizers, render_always, hook),
        ControlMode::ClosedLoop => req
            .localizers
            .iter()
            .flat_map(|l| run_shared(req, std::slice::from_ref(l), render_always, hook))
            .collect(),
    }
}

fn fmt_f(s: &mut String, v: f64) {
    // fixed precision: the text (and so the digest) depends only on the value
    let _ = write!(s, "{v:.6},");
}

/// One TUM trajectory line: `t x y z qx qy qz qw`, z = 0, the heading as a rotation about
/// z (qz = sin(θ/2), qw = cos(θ/2)).
fn tum_line(out: &mut String, t_s: f64, pose: &Pose2) {
    let half = 0.5 * pose.theta;
    let _ = writeln!(
        out,
        "{t_s:.6} {:.9} {:.9} 0 0 0 {:.9} {:.9}",
        pose.x,
        pose.y,
        libm::sin(half),
        libm::cos(half)
    );
}

fn run_shared(
    req: &RunRequest<'_>,
    names: &[String],
    render_always: bool,
    hook: &mut dyn FnMut(&FrameView<'_>) -> bool,
) -> Vec<(String, Result<RunOutput, RunError>)> {
    let fail_all = |e: &dyn Fn() -> RunError| names.iter().map(|n| (n.clone(), Err(e()))).collect();
    let sc = req.scenario;
    let mut detector = match Detector::build(req.detector, sc, req.seed, req.overrides) {
        Ok(d) => d,
        Err(e) => return fail_all(&|| RunError::Detector(e.clone())),
    };
    let mut config = sc.world.clone();
    config.render &= render_always || detector.needs_frames();
    let mut world = match World::new(config, crate::boundary::world_root(req.seed)) {
        Ok(w) => w,
        Err(e) => return fail_all(&|| RunError::Sim(e.clone())),
    };
    let landmarks = sc.world.field.landmarks();
    let detector_params = crate::detector::params_for(req.detector, sc, req.overrides);
    let mut slots: Vec<Slot> = Vec::with_capacity(names.len());
    let mut results: Vec<(String, Option<Result<RunOutput, RunError>>)> = Vec::new();
    for name in names {
        let params = params_for(name, &sc.localizer_params, req.overrides);
        let setup = crate::boundary::setup(
            sc,
            &landmarks,
            crate::boundary::robot_seed(req.seed),
            &params,
        );
        match localization::build(name, &setup) {
            Ok(localizer) => {
                let mut frames_csv = String::with_capacity(sc.world.frames as usize * 110 + 200);
                frames_csv.push_str(FRAMES_HEADER);
                frames_csv.push('\n');
                slots.push(Slot {
                    name: name.clone(),
                    localizer,
                    frames_csv,
                    gt_tum: String::with_capacity(sc.world.frames as usize * 72),
                    est_tum: String::with_capacity(sc.world.frames as usize * 72),
                    errors: ErrorSeries::default(),
                    own_time: Duration::ZERO,
                    failed: None,
                    config_hash: config_hash(
                        sc,
                        req.detector,
                        &detector_params,
                        name,
                        &params,
                        req.seed,
                    ),
                });
                results.push((name.clone(), None));
            }
            Err(e) => results.push((name.clone(), Some(Err(RunError::Localizer(e))))),
        }
    }

    let mut controller = WaypointController::new(sc.tour.clone(), sc.controller);
    let mut percepts = Percepts::default();
    let mut detections_csv = String::from(DETECTIONS_HEADER);
    detections_csv.push('\n');
    let mut detection_log = DetectionLog::new(&sc.world.field, &landmarks);
    let mut kidnap_frames: Vec<usize> = Vec::new();
    let mut truth_pose = sc.world.start;
    let mut t_s = 0.0;
    let mut shared_time = Duration::ZERO;
    let mut event = String::new();
    let mut estimates: Vec<Estimate> = Vec::with_capacity(names.len());
    let mut frames = 0;
    let mut sensor_request = None;

    for frame in 0..sc.world.frames {
        frames = frame + 1;
        let t0 = Instant::now();
        // the pose the controller walks on
        let drive_pose = match sc.control {
            ControlMode::Scripted => truth_pose,
            ControlMode::ClosedLoop => match slots.first() {
                Some(s) if s.failed.is_none() => s.localizer.estimate().pose,
                _ => truth_pose,
            },
        };
        let command = Command {
            walk: controller.command(&drive_pose),
            head: sc.head.joints(t_s),
            sensor: sensor_request.take(),
        };
        let (obs, gt) = world.step(&command);
        let robot_view = crate::boundary::view(&world, &obs, &sc.world.field);
        sensor_request = detector.detect(&world, &robot_view, &mut percepts);
        if !crate::detector::percepts_finite(&percepts) {
            for slot in slots.iter_mut().filter(|s| s.failed.is_none()) {
                slot.failed = Some(RunError::NonFinite {
                    component: format!("detector `{}`", req.detector),
                    frame,
                });
            }
            break;
        }
        truth_pose = gt.pose;
        t_s = obs.t_s;
        if gt.events.contains(&"kidnap") {
            kidnap_frames.push(frame as usize);
        }
        event.clear();
        event.push_str(&gt.events.join("+"));
        detection_log.frame(
            &mut detections_csv,
            frame,
            &world,
            &percepts,
            &gt,
            &landmarks,
        );
        shared_time += t0.elapsed();

        for slot in slots.iter_mut().filter(|s| s.failed.is_none()) {
            let t1 = Instant::now();
            slot.localizer.predict(&robot_view.odometry);
            slot.localizer.update(&percepts);
            let est = slot.localizer.estimate();
            slot.own_time += t1.elapsed();
            if !est.pose.is_finite() {
                slot.failed = Some(RunError::NonFinite {
                    component: format!("localizer `{}`", slot.name),
                    frame,
                });
                continue;
            }
            let pos_err = gt.pose.distance(&est.pose);
            let theta_err = angle_diff(est.pose.theta, gt.pose.theta).abs().to_degrees();
            let mirror_err = libm::hypot(est.pose.x + gt.pose.x, est.pose.y + gt.pose.y);
            slot.errors.push(obs.t_s, pos_err, theta_err, mirror_err);
            let s = &mut slot.frames_csv;
            let _ = write!(s, "{frame},");
            for v in [
                obs.t_s,
                gt.pose.x,
                gt.pose.y,
                gt.pose.theta.to_degrees(),
                est.pose.x,
                est.pose.y,
                est.pose.theta.to_degrees(),
                pos_err,
                theta_err,
            ] {
                fmt_f(s, v);
            }
            let quality = percepts
                .quality
                .as_ref()
                .map(|q| q.class.name())
                .unwrap_or("");
            let _ = writeln!(
                s,
                "{quality},{},{event},{mirror_err:.6}",
                percepts.landmarks().count()
            );
            tum_line(&mut slot.gt_tum, obs.t_s, &gt.pose);
            tum_line(&mut slot.est_tum, obs.t_s, &est.pose);
            estimates.push(est);
        }
        let view = FrameView {
            frame,
            world: &world,
            truth: &gt,
            estimates: &estimates,
        };
        let go_on = hook(&view);
        estimates.clear();
        if !go_on {
            break;
        }
    }

    let sim_s = t_s;
    let mut slots = slots.into_iter();
    results
        .into_iter()
        .map(|(name, r)| {
            if let Some(r) = r {
                return (name, r);
            }
            let slot = slots.next().expect("one slot per built localizer");
            if let Some(e) = slot.failed {
                return (name, Err(e));
            }
            let wall = (shared_time + slot.own_time).as_secs_f64().max(1e-9);
            let summary = Summary {
                scenario: sc.name.clone(),
                localizer: slot.name.clone(),
                detector: req.detector.to_string(),
                seed: req.seed,
                control: sc.control.name().to_string(),
                frames,
                stats: slot.errors.stats(),
                kidnaps: slot.errors.kidnap_recoveries(&kidnap_frames),
                detections: detection_log.stats,
                resets: slot.localizer.stats().resets,
                false_resets: kidnap_frames
                    .is_empty()
                    .then(|| slot.localizer.stats().resets),
                frames_per_s: frames as f64 / wall,
                real_time_factor: sim_s / wall,
                digest: sha256_hex(slot.frames_csv.as_bytes()),
                config_hash: slot.config_hash,
                fieldsim_version: env!("CARGO_PKG_VERSION").to_string(),
            };
            (
                name,
                Ok(RunOutput {
                    frames_csv: slot.frames_csv,
                    gt_tum: slot.gt_tum,
                    est_tum: slot.est_tum,
                    detections_csv: detections_csv.clone(),
                    summary,
                }),
            )
        })
        .collect()
}
