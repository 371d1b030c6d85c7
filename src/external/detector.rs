//! [`ExecDetector`]: a detector served by a client process. Each frame it sends the
//! header line (time, head joints, body pitch, sensor controls, image size) and the raw
//! image bytes, and takes the percepts (and optionally new sensor controls) from the
//! reply. After a failure it reports no percepts and [`ExecDetector::failure`] says why;
//! the run loop then fails every run the detector feeds.

use super::Session;
use super::protocol::{DetectorFrame, ImageHeader, PerceptsReply, Reply, Role};
use camera::SensorControls;
use field::Percepts;
use robot::{RobotSetup, RobotView};

/// A detector served by the program of an `exec:PATH` name.
pub struct ExecDetector {
    session: Session,
    failure: Option<String>,
    buf: Vec<u8>,
}

impl ExecDetector {
    /// Starts the client of `name` (`exec:PATH`) with what `setup` holds and waits for
    /// its `ready`.
    pub fn start(name: &str, setup: &RobotSetup<'_>) -> Result<ExecDetector, String> {
        Ok(ExecDetector {
            session: Session::start(name, Role::Detector, setup)?,
            failure: None,
            buf: Vec::with_capacity(512),
        })
    }

    /// Why the detector stopped working, if it did (the run fails with this message).
    pub fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }

    fn exchange(
        &mut self,
        view: &RobotView<'_>,
        out: &mut Percepts,
    ) -> Result<Option<SensorControls>, String> {
        let frame = view.frame_index;
        let Some(image) = view.frame else {
            return Err(self.session.fail(
                Some(frame),
                "the run renders no frames (the scenario sets render = false)",
            ));
        };
        let msg = DetectorFrame {
            kind: "frame",
            frame,
            t_s: view.t_s,
            head: view.head,
            body_pitch_rad: view.camera.body_pitch_rad(),
            sensor: view.sensor,
            fallen: view.fallen,
            image: ImageHeader {
                width: image.width,
                height: image.height,
                colour_space: image.colour_space.name(),
                bytes: image.data.len(),
            },
        };
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, &msg).expect("a frame serialises");
        let header = std::mem::take(&mut self.buf);
        let reply = self.session.exchange(frame, &header, &image.data);
        self.buf = header;
        match reply? {
            Reply::Percepts(PerceptsReply {
                frame: f,
                percepts,
                quality,
                sensor,
            }) => {
                if f != frame {
                    return Err(self.session.fail(
                        Some(frame),
                        &format!("the reply is for frame {f}, expected frame {frame}"),
                    ));
                }
                out.items = percepts;
                out.quality = quality;
                Ok(sensor)
            }
            other => Err(self.session.fail(
                Some(frame),
                &format!(
                    "expected a `percepts` reply, got `{}`",
                    super::reply_kind(&other)
                ),
            )),
        }
    }
}

impl vision::Detector for ExecDetector {
    fn name(&self) -> &'static str {
        "exec"
    }

    fn needs_frames(&self) -> bool {
        true
    }

    fn detect(&mut self, view: &RobotView<'_>, out: &mut Percepts) -> Option<SensorControls> {
        out.items.clear();
        out.quality = None;
        if self.failure.is_some() {
            return None;
        }
        match self.exchange(view, out) {
            Ok(s) => s,
            Err(e) => {
                out.items.clear();
                out.quality = None;
                self.failure = Some(e);
                None
            }
        }
    }
}

impl Drop for ExecDetector {
    fn drop(&mut self) {
        if self.failure.is_none() {
            self.session.finish();
        }
    }
}
