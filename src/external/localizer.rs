//! [`ExecLocalizer`]: a [`Localizer`] served by a client process. `observe` and
//! `predict` keep the frame's time, state and odometry; `update` sends the frame message
//! with the percepts and waits for the estimate. After a failure the localizer keeps its
//! last estimate and reports the failure ([`Localizer::failure`]); the run loop fails the
//! run with it.

use super::Session;
use super::protocol::{CaptureMsg, EstimateReply, GameStateMsg, LocalizerFrame, Reply, Role};
use camera::HeadJoints;
use field::{Percepts, Pose2};
use localization::{Belief, Estimate, Localizer, LocalizerStats, RobotSetup, RobotView};
use robot::GameState;

/// A localizer served by the program of an `exec:PATH` name.
pub struct ExecLocalizer {
    session: Session,
    frame: u64,
    t_s: f64,
    fallen: bool,
    head: HeadJoints,
    percepts_from: Option<CaptureMsg>,
    game_state: GameStateMsg,
    frame_dt_s: f64,
    observed: bool,
    odometry: Pose2,
    estimate: Estimate,
    resets: u64,
    belief: Belief,
    failure: Option<String>,
    buf: Vec<u8>,
}

impl ExecLocalizer {
    /// Starts the client of `name` (`exec:PATH`) with what `setup` holds and waits for
    /// its `ready`. The estimate before the first frame is the announced start pose (the
    /// centre spot when none is announced).
    pub fn start(name: &str, setup: &RobotSetup<'_>) -> Result<ExecLocalizer, String> {
        let session = Session::start(name, Role::Localizer, setup)?;
        Ok(ExecLocalizer {
            session,
            frame: 0,
            t_s: 0.0,
            fallen: false,
            head: HeadJoints::default(),
            percepts_from: None,
            game_state: GameStateMsg::Playing,
            frame_dt_s: 1.0 / setup.frame_rate_hz,
            observed: false,
            odometry: Pose2::IDENTITY,
            estimate: Estimate {
                pose: setup.start_or_centre(),
                covariance: [[0.0; 3]; 3],
                confidence: 1.0,
            },
            resets: 0,
            belief: Belief::default(),
            failure: None,
            buf: Vec::with_capacity(4096),
        })
    }

    fn take(&mut self, frame: u64, r: EstimateReply) -> Result<(), String> {
        if r.frame != frame {
            return Err(format!(
                "the reply is for frame {}, expected frame {frame}",
                r.frame
            ));
        }
        let cov = r.covariance.unwrap_or([[0.0; 3]; 3]);
        let confidence = r.confidence.unwrap_or(1.0);
        let finite = r.pose.is_finite()
            && cov.iter().flatten().all(|v| v.is_finite())
            && confidence.is_finite();
        if !finite {
            return Err("the estimate holds a non-finite number".to_string());
        }
        self.estimate = Estimate {
            pose: Pose2::new(r.pose.x, r.pose.y, r.pose.theta),
            covariance: cov,
            confidence,
        };
        if let Some(n) = r.resets {
            self.resets = n;
        }
        self.belief.samples = r
            .particles
            .unwrap_or_default()
            .into_iter()
            .map(|[x, y, t, w]| (Pose2::new(x, y, t), w))
            .collect();
        self.belief.hypotheses = r
            .hypotheses
            .unwrap_or_default()
            .into_iter()
            .map(|h| (h.pose, h.covariance.unwrap_or([[0.0; 3]; 3]), h.weight))
            .collect();
        Ok(())
    }
}

impl Localizer for ExecLocalizer {
    fn name(&self) -> &'static str {
        "exec"
    }

    fn observe(&mut self, view: &RobotView<'_>) {
        self.frame = view.frame_index;
        self.t_s = view.t_s;
        self.fallen = view.fallen;
        self.head = view.head;
        self.percepts_from = view.percepts_from.map(|c| CaptureMsg {
            frame: c.frame_index,
            t_s: c.t_s,
        });
        self.game_state = match view.game_state {
            GameState::Playing => GameStateMsg::Playing,
            GameState::Penalized => GameStateMsg::Penalized,
        };
        self.observed = true;
    }

    fn predict(&mut self, odometry: &Pose2) {
        self.odometry = *odometry;
    }

    fn update(&mut self, percepts: &Percepts) {
        if self.failure.is_some() {
            return;
        }
        if !self.observed {
            // driven without `observe` (a caller of the trait alone): count frames
            self.t_s = (self.session.frames + 1) as f64 * self.frame_dt_s;
            self.frame = self.session.frames;
            self.percepts_from = Some(CaptureMsg {
                frame: self.frame,
                t_s: self.t_s,
            });
            self.game_state = GameStateMsg::Playing;
        }
        self.observed = false;
        let frame = self.frame;
        let msg = LocalizerFrame {
            kind: "frame",
            frame,
            t_s: self.t_s,
            odometry: self.odometry,
            fallen: self.fallen,
            head: self.head,
            percepts: &percepts.items,
            quality: percepts.quality.as_ref(),
            percepts_from: self.percepts_from,
            game_state: self.game_state,
        };
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &msg).expect("a frame serialises");
        let header = std::mem::take(&mut self.buf);
        let res = self.session.exchange(frame, &header, &[]);
        self.buf = header;
        let res = match res {
            Ok(Reply::Estimate(r)) => self
                .take(frame, r)
                .map_err(|why| self.session.fail(Some(frame), &why)),
            Ok(other) => Err(self.session.fail(
                Some(frame),
                &format!(
                    "expected an `estimate` reply, got `{}`",
                    super::reply_kind(&other)
                ),
            )),
            Err(e) => Err(e),
        };
        if let Err(e) = res {
            self.failure = Some(e);
        }
    }

    fn estimate(&self) -> Estimate {
        self.estimate
    }

    fn stats(&self) -> LocalizerStats {
        LocalizerStats {
            resets: self.resets,
        }
    }

    fn failure(&self) -> Option<String> {
        self.failure.clone()
    }

    fn belief(&self) -> Belief {
        self.belief.clone()
    }
}

impl Drop for ExecLocalizer {
    fn drop(&mut self) {
        if self.failure.is_none() {
            self.session.finish();
        }
    }
}
