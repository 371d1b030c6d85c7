//! One localizer being fed, with its logs: each frame it predicts with the odometry,
//! updates with the shared percepts and is asked for its estimate (the guard against a
//! non-finite estimate fails it alone); the error against ground truth goes into its
//! [`ErrorSeries`] and a row of `frames.csv`, the true and estimated poses into `gt.tum`
//! and `est.tum`.

use super::stream::Stream;
use super::{FRAMES_HEADER, RunError};
use crate::metrics::ErrorSeries;
use field::{Pose2, angle_diff};
use localization::{Estimate, Localizer};
use robot::RobotView;
use sim::{GroundTruth, Observation};
use std::fmt::Write as _;
use std::time::{Duration, Instant};

/// A localizer being fed, with its logs.
pub(super) struct Slot {
    /// Localizer name.
    pub name: String,
    /// The localizer.
    pub localizer: Box<dyn Localizer>,
    /// `frames.csv` so far.
    pub frames_csv: String,
    /// `gt.tum` so far.
    pub gt_tum: String,
    /// `est.tum` so far.
    pub est_tum: String,
    /// The per-frame errors behind the summary.
    pub errors: ErrorSeries,
    /// Wall time spent in this localizer.
    pub own_time: Duration,
    /// Why it stopped, if it did.
    pub failed: Option<RunError>,
    /// Its configuration hash.
    pub config_hash: String,
}

impl Slot {
    /// A slot for `localizer` in a run of `frames` frames (its logs sized for them).
    pub fn new(
        name: &str,
        localizer: Box<dyn Localizer>,
        config_hash: String,
        frames: u64,
    ) -> Slot {
        let mut frames_csv = String::with_capacity(frames as usize * 110 + 200);
        frames_csv.push_str(FRAMES_HEADER);
        frames_csv.push('\n');
        Slot {
            name: name.to_string(),
            localizer,
            frames_csv,
            gt_tum: String::with_capacity(frames as usize * 72),
            est_tum: String::with_capacity(frames as usize * 72),
            errors: ErrorSeries::default(),
            own_time: Duration::ZERO,
            failed: None,
            config_hash,
        }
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
        self.localizer.observe(view);
        self.localizer.predict(&view.odometry);
        self.localizer.update(&stream.percepts);
        let est = self.localizer.estimate();
        self.own_time += t1.elapsed();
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
        self.log(frame, obs.t_s, gt, &est, stream);
        Some(est)
    }

    /// The frame's row of `frames.csv` and lines of the TUM files.
    fn log(&mut self, frame: u64, t_s: f64, gt: &GroundTruth, est: &Estimate, stream: &Stream) {
        let pos_err = gt.pose.distance(&est.pose);
        let theta_err = angle_diff(est.pose.theta, gt.pose.theta).abs().to_degrees();
        let mirror_err = libm::hypot(est.pose.x + gt.pose.x, est.pose.y + gt.pose.y);
        self.errors.push(t_s, pos_err, theta_err, mirror_err);
        let s = &mut self.frames_csv;
        let _ = write!(s, "{frame},");
        for v in [
            t_s,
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
        let percepts = &stream.percepts;
        let quality = percepts
            .quality
            .as_ref()
            .map(|q| q.class.name())
            .unwrap_or("");
        let _ = writeln!(
            s,
            "{quality},{},{},{mirror_err:.6}",
            percepts.landmarks().count(),
            stream.event
        );
        tum_line(&mut self.gt_tum, t_s, &gt.pose);
        tum_line(&mut self.est_tum, t_s, &est.pose);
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
