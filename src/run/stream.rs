//! The shared stream of a job, once per frame whatever the number of localizers: the
//! pose the controller walks on, the walk and head command, stepping the world, the
//! detector's percepts (with the guard against a non-finite one) and their evaluation
//! against ground truth (`detections.csv`, the detection statistics), the frame's events,
//! and the percepts' way to the localizers: none from a dropped frame, and under percept
//! latency (`[sensor] latency_ms`) those of an earlier capture.

use super::RunError;
use super::slot::Slot;
use crate::detections::DetectionLog;
use crate::detector::Detector;
use crate::scenario::{ControlMode, Scenario};
use behavior::WaypointController;
use camera::SensorControls;
use field::{Landmark, Percepts, Pose2};
use robot::RobotView;
use sim::{Command, GroundTruth, Observation, World};
use std::collections::VecDeque;
use std::time::Duration;

/// The state of the shared stream between frames.
pub(super) struct Stream {
    controller: WaypointController,
    /// This frame's percepts, as the detector reported them at the capture (what
    /// `detections.csv` scores).
    pub percepts: Percepts,
    /// By how many frames the percepts are late ([`Scenario::latency_frames`]).
    delay: u64,
    /// Percepts on their way to the localizers under latency, oldest first.
    in_flight: VecDeque<(robot::Capture, Percepts)>,
    /// The percepts handed to the localizers this frame under latency (with no latency
    /// they are [`Stream::percepts`]).
    delivered: Percepts,
    /// The capture the localizers' percepts of this frame come from.
    pub delivered_from: Option<robot::Capture>,
    /// Frames dropped so far.
    pub dropped_frames: u64,
    /// This frame's rows of `detections.csv` (every localizer's log gets them).
    pub frame_detections: String,
    /// The detection evaluation (its statistics go into every summary).
    pub detection_log: DetectionLog,
    /// Frames at which a kidnap fired.
    pub kidnap_frames: Vec<usize>,
    /// Whether a kidnap fired at this frame.
    pub kidnap_now: bool,
    /// When the last kidnap fired: the start of its frame (the previous capture's time),
    /// where the world fires a frame's events, one frame period before the capture.
    pub kidnap_at_s: f64,
    /// When the robot came back from a penalty at this frame: the start of its frame (as
    /// [`Stream::kidnap_at_s`]); `None` on other frames.
    pub return_at_s: Option<f64>,
    /// Whether a penalty return happened so far.
    pub returned: bool,
    truth_pose: Pose2,
    /// Time of the last capture, seconds.
    pub t_s: f64,
    /// Wall time spent in the shared stream.
    pub shared_time: Duration,
    /// This frame's events, joined by `+`.
    pub event: String,
    /// Frames simulated so far (including the one in progress).
    pub frames: u64,
    /// This frame's first columns of `frames.csv`, the same in every localizer's: the
    /// frame, the time and the true pose (`frame,t_s,gt_x,gt_y,gt_theta_deg,`); written
    /// once per frame by [`Stream::log_columns`] rather than once per localizer.
    pub truth_columns: String,
    /// This frame's shared columns after the estimate and its errors: the percepts'
    /// quality class, their landmark count and the events (`quality,landmarks,event,`).
    pub percept_columns: String,
    /// This frame's line of `gt.tum` (every localizer's log gets it).
    pub truth_tum: String,
    sensor_request: Option<SensorControls>,
}

impl Stream {
    /// The stream at the start of a run of `sc` with a detector that reports `kinds`.
    pub fn new(sc: &Scenario, landmarks: &[Landmark], kinds: field::Kinds) -> Stream {
        Stream {
            controller: WaypointController::new(sc.tour.clone(), sc.controller),
            percepts: Percepts::default(),
            delay: sc.latency_frames(),
            in_flight: VecDeque::new(),
            delivered: Percepts::default(),
            delivered_from: None,
            dropped_frames: 0,
            frame_detections: String::new(),
            detection_log: DetectionLog::new(landmarks.len()).reporting(kinds),
            kidnap_frames: Vec::new(),
            kidnap_now: false,
            kidnap_at_s: 0.0,
            return_at_s: None,
            returned: false,
            truth_pose: sc.world.start,
            t_s: 0.0,
            shared_time: Duration::ZERO,
            event: String::new(),
            frames: 0,
            truth_columns: String::with_capacity(64),
            percept_columns: String::with_capacity(64),
            truth_tum: String::with_capacity(128),
            sensor_request: None,
        }
    }

    /// The pose the controller walks on: ground truth in scripted mode; in closed loop
    /// the estimate of `first` (the job's one localizer) while it runs (a panic in it
    /// fails it, and the walk goes on from ground truth).
    pub fn drive_pose(&self, control: ControlMode, first: Option<&mut Slot>, frame: u64) -> Pose2 {
        match control {
            ControlMode::Scripted => self.truth_pose,
            ControlMode::ClosedLoop => match first {
                Some(s) if s.failed.is_none() => {
                    let localizer = &s.localizer;
                    let est = super::guarded(
                        &s.name,
                        || format!("at frame {frame} (asked for its estimate to walk on)"),
                        || localizer.estimate().pose,
                    );
                    est.unwrap_or_else(|e| {
                        s.failed = Some(e);
                        self.truth_pose
                    })
                }
                _ => self.truth_pose,
            },
        }
    }

    /// The walk command towards the tour from `drive`, the head pattern at the last
    /// capture's time and the sensor controls the detector asked for; one world step.
    pub fn step(
        &mut self,
        world: &mut World,
        sc: &Scenario,
        drive: &Pose2,
    ) -> (Observation, GroundTruth) {
        let command = Command {
            walk: self.controller.command(drive),
            head: sc.head.joints(self.t_s),
            sensor: self.sensor_request.take(),
        };
        world.step(&command)
    }

    /// Runs the detector on the robot's `view` into [`Stream::percepts`]; a non-finite
    /// percept is an error that fails the job (every localizer was fed it). A frame the
    /// robot does not get (dropped, or penalized: no capture) is not handed to the
    /// detector at all: nothing is seen.
    pub fn detect(
        &mut self,
        detector: &mut Detector,
        world: &World,
        view: &RobotView<'_>,
        name: &str,
        frame: u64,
    ) -> Result<(), RunError> {
        if view.percepts_from.is_none() {
            self.percepts.clear();
            return Ok(());
        }
        self.sensor_request = detector.detect(world, view, &mut self.percepts);
        if let Some(msg) = detector.failure() {
            return Err(RunError::External(msg.to_string()));
        }
        if crate::detector::percepts_finite(&self.percepts) {
            Ok(())
        } else {
            Err(RunError::NonFinite {
                component: format!("detector `{name}`"),
                frame,
            })
        }
    }

    /// Takes in the frame's ground truth (pose, time, events) and evaluates the percepts
    /// against it: `detections.csv`'s rows and the detection statistics.
    pub fn evaluate(
        &mut self,
        frame: u64,
        obs: &Observation,
        gt: &GroundTruth,
        world: &World,
        landmarks: &[Landmark],
    ) {
        self.truth_pose = gt.pose;
        self.kidnap_now = gt.events.contains(&"kidnap");
        if self.kidnap_now {
            self.kidnap_frames.push(frame as usize);
            // the frame's events fire at its start, the last capture's time
            self.kidnap_at_s = self.t_s;
        }
        self.return_at_s = gt.events.contains(&"penalty-return").then_some(self.t_s);
        self.returned |= self.return_at_s.is_some();
        self.t_s = obs.t_s;
        self.event.clear();
        self.event.push_str(&gt.events.join("+"));
        self.frame_detections.clear();
        if obs.dropped {
            // the detector was handed nothing: no row, no statistics
            self.dropped_frames += 1;
            if !self.event.is_empty() {
                self.event.push('+');
            }
            self.event.push_str(FRAME_DROPPED);
            return;
        }
        self.detection_log.frame(
            &mut self.frame_detections,
            frame,
            world,
            &self.percepts,
            gt,
            landmarks,
        );
    }

    /// Sends this frame's percepts (captured at `view.percepts_from`, if any) on their way
    /// and takes those due at `frame` ([`Stream::fed`], [`Stream::delivered_from`]): at
    /// once without latency; `delay` frames later with it (those of the last `delay`
    /// frames never arrive).
    pub fn deliver(&mut self, frame: u64, view: &RobotView<'_>) {
        if self.delay == 0 {
            self.delivered_from = view.percepts_from;
            return;
        }
        if let Some(c) = view.percepts_from {
            self.in_flight.push_back((c, self.percepts.clone()));
        }
        match self.in_flight.front() {
            Some((c, _)) if c.frame_index + self.delay <= frame => {
                let (c, p) = self.in_flight.pop_front().expect("a front element");
                self.delivered = p;
                self.delivered_from = Some(c);
            }
            _ => {
                self.delivered.clear();
                self.delivered_from = None;
            }
        }
    }

    /// This frame's columns and lines of the logs that do not depend on the localizer
    /// ([`Stream::truth_columns`], [`Stream::percept_columns`], [`Stream::truth_tum`]),
    /// from the capture time `t_s` and the truth `gt`; after [`Stream::evaluate`] and
    /// [`Stream::deliver`] (the events, the percepts fed).
    pub fn log_columns(&mut self, frame: u64, t_s: f64, gt: &GroundTruth) {
        use std::fmt::Write as _;
        let s = &mut self.truth_columns;
        s.clear();
        let _ = write!(s, "{frame},");
        for v in [t_s, gt.pose.x, gt.pose.y, gt.pose.theta.to_degrees()] {
            super::slot::fmt_f(s, v);
        }
        let percepts = if self.delay == 0 {
            &self.percepts
        } else {
            &self.delivered
        };
        let quality = percepts
            .quality
            .as_ref()
            .map(|q| q.class.name())
            .unwrap_or("");
        let s = &mut self.percept_columns;
        s.clear();
        let _ = write!(
            s,
            "{quality},{},{},",
            percepts.landmarks().count(),
            self.event
        );
        self.truth_tum.clear();
        super::slot::tum_line(&mut self.truth_tum, t_s, &gt.pose);
    }

    /// The percepts the localizers get this frame.
    pub fn fed(&self) -> &Percepts {
        if self.delay == 0 {
            &self.percepts
        } else {
            &self.delivered
        }
    }
}

/// The `event` column's mark of a frame the robot did not get (`frames.csv`).
pub const FRAME_DROPPED: &str = "frame-dropped";
