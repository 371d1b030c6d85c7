//! Recordings a person can scrub through: `fieldsim run … --record FILE.mcap`.
//!
//! A [`Recorder`] observes a run frame by frame (the run loop's hook,
//! [`crate::run::run_with_hook`], with what the loop already has: the world, ground
//! truth, the percepts, every localizer and its estimate) and writes an MCAP file
//! (Foxglove's `mcap` crate: zstd chunks, message and chunk indexes, a summary with
//! statistics) whose messages are JSON in Foxglove's schemas, so that Foxglove opens it
//! as it is (docs/recording.md lists the topics and how to view them).
//!
//! Topics, `{w}` being empty in scripted mode (one world feeds every localizer) and
//! `/run/NAME` in closed loop (each localizer drives a world of its own):
//! * `{w}/camera/image` `foxglove.RawImage` (`rgb8`), every frame, when the scenario
//!   renders;
//! * `{w}/truth/pose` `foxglove.PoseInFrame` and `{w}/tf` `foxglove.FrameTransform`
//!   (`field` → `truth`, or `truth/NAME` in closed loop, and `field` → `estimate/NAME`);
//! * `{w}/percepts` `foxglove.SceneUpdate`: each percept as a ray from the true pose;
//! * `{w}/events` `foxglove.Log`: one message per scenario event that fired;
//! * `/localizer/NAME/pose` `foxglove.PoseInFrame`, `/localizer/NAME/error`
//!   `fieldsim.LocalizationError` (the errors of `frames.csv`, plottable), and, for
//!   localizers that expose their belief, `/localizer/NAME/particles`
//!   `foxglove.PointCloud` (particles or grid cells: `x`, `y`, `z`, `theta`, `weight`)
//!   and `/localizer/NAME/hypotheses` `foxglove.SceneUpdate` (each Gaussian as its 2σ
//!   ellipse and a heading arrow);
//! * `/field` `foxglove.SceneUpdate` once at time 0: carpet, lines, landmarks.
//!
//! Log times are simulated time in nanoseconds. The messages depend only on the run (no
//! wall time in them; the summary section lists channels and schemas in the `mcap`
//! crate's hash-map order), and recording reads the run without changing it: the logs
//! and digests are those of the same run without `--record`. The file is written under a temporary
//! name beside its destination and renamed into place when complete.

pub mod foxglove;

use crate::run::FrameView;
use crate::scenario::{ControlMode, Scenario};
use base64::Engine as _;
use field::{FieldMap, Material, Percept, Pose2, angle_diff};
use foxglove::{
    Arrow, Color, Cylinder, FrameTransform, Line, Log, PackedField, PointCloud, Pose, PoseInFrame,
    Quaternion, RawImage, SceneEntity, SceneUpdate, SchemaText, Solid, Text, Time, Vector3,
};
use localization::{Belief, Estimate};
use mcap::records::MessageHeader;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Why a recording failed.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The path does not name an `.mcap` file.
    #[error("--record {0}: the recording's name must end in .mcap (Foxglove opens files by it)")]
    NotMcap(PathBuf),
    /// Creating, writing or renaming the file failed.
    #[error("recording {path}: {source}")]
    Io {
        /// The destination.
        path: PathBuf,
        /// Why.
        #[source]
        source: std::io::Error,
    },
    /// The MCAP writer failed.
    #[error("recording {path}: {source}")]
    Mcap {
        /// The destination.
        path: PathBuf,
        /// Why.
        #[source]
        source: mcap::McapError,
    },
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recorded {
    /// Messages written.
    pub messages: u64,
    /// Channels.
    pub channels: usize,
    /// Frames observed (over every job).
    pub frames: u64,
    /// File size, bytes.
    pub bytes: u64,
}

/// The channels of one job's world.
struct JobChannels {
    image: Option<u16>,
    truth: u16,
    tf: u16,
    percepts: u16,
    events: u16,
    truth_frame: String,
}

/// The channels of one localizer.
struct LocalizerChannels {
    pose: u16,
    error: u16,
    particles: Option<u16>,
    hypotheses: Option<u16>,
    frame: String,
    prefix: String,
}

/// Reused buffers: nothing is allocated per message beyond what serde_json and the
/// belief need.
#[derive(Default)]
struct Scratch {
    json: Vec<u8>,
    b64: String,
    bytes: Vec<u8>,
}

/// Writes one run's recording; see the module docs.
pub struct Recorder {
    out: Option<mcap::Writer<BufWriter<File>>>,
    path: PathBuf,
    tmp: PathBuf,
    control: ControlMode,
    file: String,
    field: FieldMap,
    schemas: BTreeMap<&'static str, u16>,
    sequence: BTreeMap<u16, u32>,
    job: Option<JobChannels>,
    localizers: BTreeMap<String, LocalizerChannels>,
    scratch: Scratch,
    frames: u64,
    error: Option<RecordError>,
}

const FIELD: &str = "field";
const CAMERA: &str = "camera";
/// Samples lighter than this fraction of the heaviest are left out of a point cloud
/// (invisible when coloured by weight; a converged grid's far cells are most of it).
pub const PRUNE: f64 = 1e-4;
/// Height of the rays and poses above the carpet (so they are not hidden by it), m.
const LIFT_M: f64 = 0.02;

impl Recorder {
    /// Starts a recording of a run of `scenario` with `detector`, `seed` and the
    /// requested `localizers` at `path` (which must end in `.mcap`; its directory is
    /// created). The field's static scene and the run's metadata are written at once.
    pub fn create(
        path: &Path,
        scenario: &Scenario,
        detector: &str,
        seed: u64,
        localizers: &[String],
    ) -> Result<Recorder, RecordError> {
        if path.extension().and_then(|e| e.to_str()) != Some("mcap") {
            return Err(RecordError::NotMcap(path.to_path_buf()));
        }
        let io = |source| RecordError::Io {
            path: path.to_path_buf(),
            source,
        };
        crate::output::check_replaceable(path).map_err(io)?;
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        std::fs::create_dir_all(dir).map_err(io)?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = dir.join(format!(
            "{}{}",
            crate::output::temp_prefix(&name),
            std::process::id()
        ));
        let _ = std::fs::remove_file(&tmp);
        let f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(io)?;
        // zstd at its default level (3): on nominal-four-legged-2007 a third smaller than
        // level 1 for 60 % more recording time (docs/recording.md has the numbers)
        let writer = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            // one thread: the run's own core; more would make the overhead look smaller
            .compression_threads(0)
            .library(format!("fieldsim {}", env!("CARGO_PKG_VERSION")))
            .create(BufWriter::with_capacity(1 << 20, f));
        let mut rec = Recorder {
            out: None,
            path: path.to_path_buf(),
            tmp,
            control: scenario.control,
            file: scenario.path.display().to_string(),
            field: scenario.world.field.clone(),
            schemas: BTreeMap::new(),
            sequence: BTreeMap::new(),
            job: None,
            localizers: BTreeMap::new(),
            scratch: Scratch::default(),
            frames: 0,
            error: None,
        };
        match writer {
            Ok(w) => rec.out = Some(w),
            Err(e) => return Err(rec.mcap_error(e)),
        }
        let meta: BTreeMap<String, String> = [
            ("scenario", scenario.name.clone()),
            ("scenario_file", rec.file.clone()),
            ("detector", detector.to_string()),
            ("seed", seed.to_string()),
            ("localizers", localizers.join(",")),
            ("control", scenario.control.name().to_string()),
            ("frame_rate_hz", scenario.world.frame_rate_hz.to_string()),
            ("frames", scenario.world.frames.to_string()),
            ("fieldsim_version", env!("CARGO_PKG_VERSION").to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        let written = rec.writer().write_metadata(&mcap::records::Metadata {
            name: "fieldsim".to_string(),
            metadata: meta,
        });
        if let Err(e) = written {
            return Err(rec.mcap_error(e));
        }
        let field = rec.channel(foxglove::SCENE_UPDATE, "/field");
        let entities = field_scene(&rec.field);
        rec.send(
            field,
            0,
            &SceneUpdate {
                deletions: [],
                entities: &entities,
            },
        );
        match rec.error.take() {
            Some(e) => Err(e),
            None => Ok(rec),
        }
    }

    /// Records one frame (the run loop's hook). Returns false once writing failed, which
    /// stops the run; [`Recorder::finish`] then reports why.
    pub fn frame(&mut self, v: &FrameView<'_>) -> bool {
        if self.error.is_some() {
            return false;
        }
        if v.frame == 0 || self.job.is_none() {
            self.start_job(v);
        }
        self.frames += 1;
        let ns = (v.world.t_s() * 1e9).round() as u64;
        let t = Time::from_ns(ns);
        let Some(job) = self.job.take() else {
            return false;
        };
        if let Some(ch) = job.image {
            let frame = v.world.image();
            let rgb = frame.to_rgb8();
            let s = &mut self.scratch;
            s.b64.clear();
            base64::engine::general_purpose::STANDARD.encode_string(&rgb, &mut s.b64);
            let b64 = std::mem::take(&mut s.b64);
            self.send(
                ch,
                ns,
                &RawImage {
                    timestamp: t,
                    frame_id: CAMERA,
                    width: frame.width,
                    height: frame.height,
                    encoding: "rgb8",
                    step: frame.width * 3,
                    data: &b64,
                },
            );
            self.scratch.b64 = b64;
        }
        let truth = v.truth.pose;
        self.send(
            job.truth,
            ns,
            &PoseInFrame {
                timestamp: t,
                frame_id: FIELD,
                pose: Pose::of(&truth, 0.0),
            },
        );
        self.transform(job.tf, ns, &job.truth_frame, &truth);
        let rays = percept_scene(t, &job.truth_frame, v.percepts);
        self.send(
            job.percepts,
            ns,
            &SceneUpdate {
                deletions: [],
                entities: std::slice::from_ref(&rays),
            },
        );
        for event in &v.truth.events {
            self.send(
                job.events,
                ns,
                &Log {
                    timestamp: t,
                    level: 2,
                    message: event,
                    name: "scenario",
                    file: &self.file.clone(),
                    line: 0,
                },
            );
        }
        for ((name, localizer), est) in v.localizers().zip(v.estimates) {
            let belief = localizer.belief();
            self.localizer(name, ns, &truth, est, &belief, job.tf);
        }
        self.job = Some(job);
        self.error.is_none()
    }

    /// Completes the file (summary, indexes) and renames it into place.
    pub fn finish(mut self) -> Result<Recorded, RecordError> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let mut w = self.out.take().expect("the writer is kept until finish");
        let summary = match w.finish() {
            Ok(s) => s,
            Err(e) => return Err(self.mcap_error(e)),
        };
        let io = |source| RecordError::Io {
            path: self.path.clone(),
            source,
        };
        let f = w
            .into_inner()
            .into_inner()
            .map_err(|e| io(e.into_error()))?;
        f.sync_all().map_err(io)?;
        let bytes = f.metadata().map_err(io)?.len();
        drop(f);
        std::fs::rename(&self.tmp, &self.path).map_err(io)?;
        let stats = summary.stats.unwrap_or_default();
        Ok(Recorded {
            messages: stats.message_count,
            channels: summary.channels.len(),
            frames: self.frames,
            bytes,
        })
    }

    /// Channels for the job that starts with this frame (its world and its localizers).
    fn start_job(&mut self, v: &FrameView<'_>) {
        let (prefix, truth_frame) = match (self.control, v.job) {
            (ControlMode::ClosedLoop, [name]) => (format!("/run/{name}"), format!("truth/{name}")),
            _ => (String::new(), "truth".to_string()),
        };
        let image = v
            .world
            .config()
            .render
            .then(|| self.channel(foxglove::RAW_IMAGE, &format!("{prefix}/camera/image")));
        let job = JobChannels {
            image,
            truth: self.channel(foxglove::POSE_IN_FRAME, &format!("{prefix}/truth/pose")),
            tf: self.channel(foxglove::FRAME_TRANSFORM, &format!("{prefix}/tf")),
            percepts: self.channel(foxglove::SCENE_UPDATE, &format!("{prefix}/percepts")),
            events: self.channel(foxglove::LOG, &format!("{prefix}/events")),
            truth_frame,
        };
        for name in v.job {
            let prefix = format!("/localizer/{name}");
            let ch = LocalizerChannels {
                pose: self.channel(foxglove::POSE_IN_FRAME, &format!("{prefix}/pose")),
                error: self.channel(foxglove::LOCALIZATION_ERROR, &format!("{prefix}/error")),
                particles: None,
                hypotheses: None,
                frame: format!("estimate/{name}"),
                prefix,
            };
            self.localizers.insert(name.clone(), ch);
        }
        self.job = Some(job);
    }

    /// One localizer's messages of a frame.
    fn localizer(
        &mut self,
        name: &str,
        ns: u64,
        truth: &Pose2,
        est: &Estimate,
        belief: &Belief,
        tf: u16,
    ) {
        let Some(mut ch) = self.localizers.remove(name) else {
            return;
        };
        let t = Time::from_ns(ns);
        self.send(
            ch.pose,
            ns,
            &PoseInFrame {
                timestamp: t,
                frame_id: FIELD,
                pose: Pose::of(&est.pose, 0.0),
            },
        );
        self.transform(tf, ns, &ch.frame, &est.pose);
        self.send(
            ch.error,
            ns,
            &foxglove::LocalizationError {
                timestamp: t,
                pos_err_m: truth.distance(&est.pose),
                theta_err_deg: angle_diff(est.pose.theta, truth.theta).abs().to_degrees(),
                mirror_err_m: libm::hypot(est.pose.x + truth.x, est.pose.y + truth.y),
                confidence: est.confidence,
            },
        );
        if !belief.samples.is_empty() {
            let id = match ch.particles {
                Some(id) => id,
                None => {
                    let id =
                        self.channel(foxglove::POINT_CLOUD, &format!("{}/particles", ch.prefix));
                    ch.particles = Some(id);
                    id
                }
            };
            self.cloud(id, t, ns, &belief.samples);
        }
        if !belief.hypotheses.is_empty() {
            let id = match ch.hypotheses {
                Some(id) => id,
                None => {
                    let id =
                        self.channel(foxglove::SCENE_UPDATE, &format!("{}/hypotheses", ch.prefix));
                    ch.hypotheses = Some(id);
                    id
                }
            };
            let entity = hypotheses_scene(t, name, &belief.hypotheses);
            self.send(
                id,
                ns,
                &SceneUpdate {
                    deletions: [],
                    entities: std::slice::from_ref(&entity),
                },
            );
        }
        self.localizers.insert(name.to_string(), ch);
    }

    /// Weighted samples as a point cloud in the field frame: `x`, `y`, `z`, `theta`,
    /// `weight`, each a little-endian f32; samples below [`PRUNE`] × the heaviest weight
    /// are left out.
    fn cloud(&mut self, ch: u16, t: Time, ns: u64, samples: &[(Pose2, f64)]) {
        const FIELDS: [PackedField; 5] = [
            PackedField {
                name: "x",
                offset: 0,
                kind: 7,
            },
            PackedField {
                name: "y",
                offset: 4,
                kind: 7,
            },
            PackedField {
                name: "z",
                offset: 8,
                kind: 7,
            },
            PackedField {
                name: "theta",
                offset: 12,
                kind: 7,
            },
            PackedField {
                name: "weight",
                offset: 16,
                kind: 7,
            },
        ];
        let s = &mut self.scratch;
        s.bytes.clear();
        let keep = PRUNE * samples.iter().map(|s| s.1).fold(0.0, f64::max);
        for (p, w) in samples.iter().filter(|s| s.1 >= keep) {
            for v in [p.x, p.y, LIFT_M, p.theta, *w] {
                s.bytes.extend_from_slice(&(v as f32).to_le_bytes());
            }
        }
        s.b64.clear();
        base64::engine::general_purpose::STANDARD.encode_string(&s.bytes, &mut s.b64);
        let b64 = std::mem::take(&mut s.b64);
        self.send(
            ch,
            ns,
            &PointCloud {
                timestamp: t,
                frame_id: FIELD,
                pose: Pose::at(0.0, 0.0, 0.0, Quaternion::IDENTITY),
                point_stride: 20,
                fields: &FIELDS,
                data: &b64,
            },
        );
        self.scratch.b64 = b64;
    }

    /// `field` → `child` at `pose`.
    fn transform(&mut self, ch: u16, ns: u64, child: &str, pose: &Pose2) {
        self.send(
            ch,
            ns,
            &FrameTransform {
                timestamp: Time::from_ns(ns),
                parent_frame_id: FIELD,
                child_frame_id: child,
                translation: Vector3 {
                    x: pose.x,
                    y: pose.y,
                    z: 0.0,
                },
                rotation: Quaternion::yaw(pose.theta),
            },
        );
    }

    fn writer(&mut self) -> &mut mcap::Writer<BufWriter<File>> {
        self.out.as_mut().expect("the writer is kept until finish")
    }

    fn mcap_error(&self, source: mcap::McapError) -> RecordError {
        RecordError::Mcap {
            path: self.path.clone(),
            source,
        }
    }

    /// The channel of `topic` with `schema` (its schema added once); 0 after an error.
    fn channel(&mut self, schema: SchemaText, topic: &str) -> u16 {
        let (name, text) = schema;
        let sid = match self.schemas.get(name) {
            Some(&id) => Ok(id),
            None => self
                .writer()
                .add_schema(name, "jsonschema", text.as_bytes()),
        };
        let cid = sid.and_then(|sid| {
            self.schemas.insert(name, sid);
            self.writer()
                .add_channel(sid, topic, "json", &BTreeMap::new())
        });
        match cid {
            Ok(id) => id,
            Err(e) => {
                self.error.get_or_insert(self.mcap_error(e));
                0
            }
        }
    }

    /// Writes `msg` as JSON on channel `ch` at `ns`.
    fn send<T: serde::Serialize>(&mut self, ch: u16, ns: u64, msg: &T) {
        if self.error.is_some() {
            return;
        }
        let mut json = std::mem::take(&mut self.scratch.json);
        json.clear();
        serde_json::to_writer(&mut json, msg).expect("recording messages serialise");
        let seq = self.sequence.entry(ch).or_insert(0);
        *seq += 1;
        let header = MessageHeader {
            channel_id: ch,
            sequence: *seq,
            log_time: ns,
            publish_time: ns,
        };
        if let Err(e) = self.writer().write_to_known_channel(&header, &json) {
            self.error = Some(self.mcap_error(e));
        }
        self.scratch.json = json;
    }
}

impl Drop for Recorder {
    /// An unfinished recording leaves no file: its temporary is removed.
    fn drop(&mut self) {
        if let Some(w) = self.out.take() {
            // the writer's own drop would finish the file: drop its output unfinished
            let _ = w.into_inner();
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// The field at time 0: the carpet, the painted lines, every landmark as a cylinder of
/// its height with its name.
fn field_scene(f: &FieldMap) -> Vec<SceneEntity<'static>> {
    let t = Time::from_ns(0);
    let mut carpet = SceneEntity::new(t, FIELD, "carpet");
    carpet.cubes.push(Solid {
        pose: Pose::at(0.0, 0.0, -0.005, Quaternion::IDENTITY),
        size: Vector3 {
            x: f.carpet_length_m,
            y: f.carpet_width_m,
            z: 0.01,
        },
        color: Color::of(Material::Carpet, 1.0),
    });
    let mut lines = SceneEntity::new(t, FIELD, "lines");
    let white = Color::of(Material::Line, 1.0);
    let up = |x: f64, y: f64| Vector3 { x, y, z: 0.001 };
    lines.lines.push(Line {
        kind: 2,
        pose: Pose::at(0.0, 0.0, 0.0, Quaternion::IDENTITY),
        thickness: f.line_width_m,
        scale_invariant: false,
        points: f
            .lines()
            .iter()
            .flat_map(|l| [up(l.from.x, l.from.y), up(l.to.x, l.to.y)])
            .collect(),
        color: white,
        colors: [],
        indices: [],
    });
    let r = (f.centre_circle_diameter_m - f.line_width_m) / 2.0;
    lines.lines.push(Line {
        kind: 1,
        pose: Pose::at(0.0, 0.0, 0.0, Quaternion::IDENTITY),
        thickness: f.line_width_m,
        scale_invariant: false,
        points: (0..64)
            .map(|k| {
                let (s, c) = libm::sincos(k as f64 * std::f64::consts::TAU / 64.0);
                up(r * c, r * s)
            })
            .collect(),
        color: white,
        colors: [],
        indices: [],
    });
    let mut marks = SceneEntity::new(t, FIELD, "landmarks");
    for l in f.landmarks() {
        let d = match l.kind {
            field::LandmarkKind::Beacon { .. } => 0.1,
            _ => f.goal.post_diameter_m.max(0.05),
        };
        marks.cylinders.push(Cylinder {
            pose: Pose::at(
                l.position.x,
                l.position.y,
                l.height_m / 2.0,
                Quaternion::IDENTITY,
            ),
            size: Vector3 {
                x: d,
                y: d,
                z: l.height_m,
            },
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Color::of(l.material, 0.9),
        });
        marks.texts.push(Text {
            pose: Pose::at(
                l.position.x,
                l.position.y,
                l.height_m + 0.08,
                Quaternion::IDENTITY,
            ),
            billboard: true,
            font_size: 12.0,
            scale_invariant: true,
            color: Color::rgba(1.0, 1.0, 1.0, 1.0),
            text: l.name.clone(),
        });
    }
    vec![carpet, lines, marks]
}

/// The frame's percepts as rays from the robot (`frame`), in the colour of what was seen;
/// the frame's quality class as metadata.
fn percept_scene<'a>(t: Time, frame: &'a str, percepts: &field::Percepts) -> SceneEntity<'a> {
    let mut e = SceneEntity::new(t, frame, "percepts");
    for p in &percepts.items {
        e.lines.push(ray(p));
    }
    if let Some(q) = &percepts.quality {
        e.metadata.push(foxglove::KeyValue {
            key: "quality",
            value: q.class.name().to_string(),
        });
    }
    e.metadata.push(foxglove::KeyValue {
        key: "percepts",
        value: percepts.items.len().to_string(),
    });
    e
}

fn ray(p: &Percept) -> Line {
    let (s, c) = libm::sincos(p.bearing_rad);
    Line {
        kind: 0,
        pose: Pose::at(0.0, 0.0, 0.0, Quaternion::IDENTITY),
        thickness: 0.015,
        scale_invariant: false,
        points: vec![
            Vector3 {
                x: 0.0,
                y: 0.0,
                z: LIFT_M,
            },
            Vector3 {
                x: p.range_m * c,
                y: p.range_m * s,
                z: LIFT_M,
            },
        ],
        color: Color::of(p.material, 0.5 + 0.5 * p.quality.clamp(0.0, 1.0)),
        colors: [],
        indices: [],
    }
}

/// Gaussian hypotheses in the field frame: the 2σ ellipse of (x, y) as a flat sphere and
/// the mean heading as an arrow, opacity by weight.
fn hypotheses_scene<'a>(
    t: Time,
    id: &'a str,
    hyps: &[(Pose2, [[f64; 3]; 3], f64)],
) -> SceneEntity<'a> {
    let mut e = SceneEntity::new(t, FIELD, id);
    let wmax = hyps.iter().map(|h| h.2).fold(0.0, f64::max);
    for (mean, cov, w) in hyps {
        let rel = if wmax > 0.0 { w / wmax } else { 0.0 };
        let alpha = 0.15 + 0.6 * rel;
        let (a, b, c) = (cov[0][0], cov[0][1], cov[1][1]);
        let half = 0.5 * (a + c);
        let root = libm::hypot(0.5 * (a - c), b);
        let (l1, l2) = ((half + root).max(0.0), (half - root).max(0.0));
        let angle = 0.5 * libm::atan2(2.0 * b, a - c);
        e.spheres.push(Solid {
            pose: Pose::at(mean.x, mean.y, LIFT_M, Quaternion::yaw(angle)),
            size: Vector3 {
                x: 4.0 * l1.sqrt(),
                y: 4.0 * l2.sqrt(),
                z: 0.005,
            },
            color: Color::rgba(0.2, 0.5, 1.0, alpha),
        });
        e.arrows.push(Arrow {
            pose: Pose::of(mean, LIFT_M),
            shaft_length: 0.2,
            shaft_diameter: 0.02,
            head_length: 0.08,
            head_diameter: 0.05,
            color: Color::rgba(0.2, 0.5, 1.0, alpha.max(0.4)),
        });
        e.metadata.push(foxglove::KeyValue {
            key: "weight",
            value: format!("{w:.6}"),
        });
    }
    e
}
