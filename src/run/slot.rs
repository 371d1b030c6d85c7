//! One localizer being fed, with its logs: each frame it predicts with the odometry,
//! updates with the shared percepts and is asked for its estimate (a panic in these calls
//! and a non-finite estimate fail it alone); the error against ground truth goes into its
//! [`ErrorAccumulator`] and a row of `frames.csv`, the true and estimated poses into
//! `gt.tum` and `est.tum`, each written out as it comes ([`Logs`]).

use super::RunError;
use super::logs::{Logs, Target};
use super::stream::Stream;
use crate::metrics::{Displacement, ErrorAccumulator, displaced};
use crate::output::push_fixed;
use field::{Pose2, angle_diff};
use localization::{Estimate, Localizer};
use robot::RobotView;
use sim::{GroundTruth, Observation};
use std::time::{Duration, Instant};

/// A localizer being fed, with its logs.
pub(super) struct Slot {
    /// Localizer name.
    pub name: String,
    /// The localizer.
    pub localizer: Box<dyn Localizer>,
    /// Its logs.
    pub logs: Logs,
    /// The per-frame errors behind the summary.
    pub errors: ErrorAccumulator,
    /// Wall time spent in this localizer.
    pub own_time: Duration,
    /// Why it stopped, if it did.
    pub failed: Option<RunError>,
    /// Its configuration hash.
    pub config_hash: String,
    /// This frame's row of `frames.csv`, then its TUM lines (reused).
    row: String,
    est_line: String,
    /// The estimate logged at the frame before, against which a kidnap or penalty
    /// return is judged to have displaced the robot ([`displaced`]).
    last_est: Option<Pose2>,
}

impl Slot {
    /// A slot for `localizer` writing `logs` to `target`.
    pub fn new(
        name: &str,
        localizer: Box<dyn Localizer>,
        config_hash: String,
        logs: Logs,
        target: Target<'_>,
    ) -> Result<Slot, RunError> {
        let errors = ErrorAccumulator::new(logs.spill(target)?);
        Ok(Slot {
            name: name.to_string(),
            localizer,
            logs,
            errors,
            own_time: Duration::ZERO,
            failed: None,
            config_hash,
            row: String::with_capacity(256),
            est_line: String::with_capacity(128),
            last_est: None,
        })
    }

    /// Feeds one frame (odometry from `view`, the percepts and event of `stream`) and
    /// logs the estimate beside the truth `gt`. Returns the estimate; `None` when it was
    /// not finite, which fails the slot.
    pub fn feed(
        &mut self,
        frame: u64,
        obs: &Observation,
        gt: &GroundTruth,
        view: &RobotView<'_>,
        stream: &Stream,
    ) -> Option<Estimate> {
        let t1 = Instant::now();
        let localizer = &mut self.localizer;
        let fed = super::guarded(
            &self.name,
            || format!("at frame {frame}"),
            || {
                localizer.observe(view);
                localizer.predict(&view.odometry);
                localizer.update(stream.fed());
                localizer.estimate()
            },
        );
        self.own_time += t1.elapsed();
        let est = match fed {
            Ok(est) => est,
            Err(e) => {
                self.failed = Some(e);
                return None;
            }
        };
        if let Some(msg) = self.localizer.failure() {
            self.failed = Some(RunError::External(msg));
            return None;
        }
        if !est.pose.is_finite() {
            self.failed = Some(RunError::NonFinite {
                component: format!("localizer `{}`", self.name),
                frame,
            });
            return None;
        }
        self.log(obs.t_s, gt, &est, stream);
        self.failed.is_none().then_some(est)
    }

    /// The frame's row of `frames.csv` and lines of the TUM files, and `detections.csv`'s
    /// rows of the frame (shared by the job's localizers); a write that fails fails the
    /// slot.
    fn log(&mut self, t_s: f64, gt: &GroundTruth, est: &Estimate, stream: &Stream) {
        if let Err(e) = self.try_log(t_s, gt, est, stream) {
            self.failed = Some(e);
        }
    }

    fn try_log(
        &mut self,
        t_s: f64,
        gt: &GroundTruth,
        est: &Estimate,
        stream: &Stream,
    ) -> Result<(), RunError> {
        let pos_err = gt.pose.distance(&est.pose);
        let theta_err = angle_diff(est.pose.theta, gt.pose.theta).abs().to_degrees();
        let mirror_err = libm::hypot(est.pose.x + gt.pose.x, est.pose.y + gt.pose.y);
        // an event that put the robot where this localizer already believed it to be
        // tests no recovery; the truth is the one after the event
        let event = |at_s| Displacement {
            at_s,
            displaced: displaced(self.last_est.as_ref(), &gt.pose),
        };
        let kidnap = stream.kidnap_now.then(|| event(stream.kidnap_at_s));
        if let Some(at_s) = stream.return_at_s {
            let e = event(at_s);
            self.errors.penalty_return(e);
        }
        self.last_est = Some(est.pose);
        self.errors
            .push(t_s, pos_err, theta_err, mirror_err, kidnap)
            .map_err(|e| RunError::output(&self.spill_path(), e))?;
        // the columns every localizer shares come from the stream, formatted once
        let s = &mut self.row;
        s.clear();
        s.push_str(&stream.truth_columns);
        for v in [
            est.pose.x,
            est.pose.y,
            est.pose.theta.to_degrees(),
            pos_err,
            theta_err,
        ] {
            fmt_f(s, v);
        }
        s.push_str(&stream.percept_columns);
        push_fixed(s, mirror_err, 6);
        s.push('\n');
        self.logs.frames(&self.row)?;
        self.logs.detections(&stream.frame_detections)?;
        self.est_line.clear();
        tum_line(&mut self.est_line, t_s, &est.pose);
        self.logs.tum(&stream.truth_tum, &self.est_line)
    }

    /// Where the spill of the errors is (for an error message).
    fn spill_path(&self) -> std::path::PathBuf {
        self.logs
            .dir
            .as_ref()
            .map(|d| d.join(".errors.f64"))
            .unwrap_or_else(std::env::temp_dir)
    }
}

pub(super) fn fmt_f(s: &mut String, v: f64) {
    // fixed precision: the text (and so the digest) depends only on the value
    push_fixed(s, v, 6);
    s.push(',');
}

/// One TUM trajectory line: `t x y z qx qy qz qw`, z = 0, the heading as a rotation about
/// z (qz = sin(θ/2), qw = cos(θ/2)).
pub(super) fn tum_line(out: &mut String, t_s: f64, pose: &Pose2) {
    let half = 0.5 * pose.theta;
    // as `"{t_s:.6} {:.9} {:.9} 0 0 0 {:.9} {:.9}\n"` of x, y, qz, qw
    push_fixed(out, t_s, 6);
    out.push(' ');
    push_fixed(out, pose.x, 9);
    out.push(' ');
    push_fixed(out, pose.y, 9);
    out.push_str(" 0 0 0 ");
    push_fixed(out, libm::sin(half), 9);
    out.push(' ');
    push_fixed(out, libm::cos(half), 9);
    out.push('\n');
}
