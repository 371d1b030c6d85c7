//! External components: a localizer or detector served by another process over the
//! lock-step JSON-lines protocol of `docs/protocol.md` ([`protocol`]), selected as
//! `exec:PATH` wherever a localizer or detector name is accepted.
//!
//! The harness starts PATH once per run, writes the [`protocol::Hello`] (what a robot
//! knows: `robot::RobotSetup`) and waits for `ready`; then per camera frame it writes one
//! frame message (what the robot has: `robot::RobotView` and the percepts) and waits for
//! the one reply, so a deterministic client gives bit-identical runs. A client that
//! cannot be started, crashes, hangs past its timeout, replies with malformed JSON, a
//! wrong frame number or a non-finite number fails only its own run: the message names
//! the component, the frame and the reason, with the client's last stderr lines.
//!
//! Two parameters are the harness's own and are not forwarded: `timeout_s` (per-frame
//! reply timeout, default [`TIMEOUT_S`]`.default`) and `startup_timeout_s` (for the
//! `ready` reply: interpreters and imports take time). Every other key of
//! `[localizer."exec:PATH"]` / `-p exec:PATH.KEY=VALUE` goes to the client in `hello`.

mod detector;
mod localizer;
pub mod process;
pub mod protocol;
pub mod schema;

pub use detector::ExecDetector;
pub use localizer::ExecLocalizer;

use field::params::Real;
use field::{ParamError, ParamValue, Params};
use process::Client;
use protocol::{CameraAtRest, Hello, Reply, Role};
use robot::RobotSetup;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

/// The prefix that selects an external component: `exec:PATH`.
pub const PREFIX: &str = "exec:";

/// Per-frame reply timeout (the harness's own key, not forwarded to the client).
pub const TIMEOUT_S: Real = Real::new(
    "timeout_s",
    10.0,
    0.001..=3600.0,
    "s",
    "seconds the harness waits for each frame's reply before failing the run",
);

/// Timeout for the `ready` reply to `hello` (the harness's own key).
pub const STARTUP_TIMEOUT_S: Real = Real::new(
    "startup_timeout_s",
    60.0,
    0.001..=3600.0,
    "s",
    "seconds the harness waits for the client's `ready` after `hello`",
);

/// The program of an `exec:PATH` name, or `None` for any other name.
pub fn exec_path(name: &str) -> Option<&str> {
    name.strip_prefix(PREFIX)
}

/// Whether `name` selects an external component.
pub fn is_exec(name: &str) -> bool {
    name.starts_with(PREFIX)
}

/// Checks an `exec:PATH` name before anything runs: PATH must name an existing,
/// executable file. `Ok` for every other name (the registries check those).
pub fn check(name: &str) -> Result<(), String> {
    let Some(path) = exec_path(name) else {
        return Ok(());
    };
    if path.is_empty() {
        return Err(format!(
            "`{name}`: expected exec:PATH, the program serving the component (e.g. exec:clients/python/odometry.py)"
        ));
    }
    let meta =
        std::fs::metadata(path).map_err(|e| format!("`{name}`: cannot use `{path}`: {e}"))?;
    if !meta.is_file() {
        return Err(format!("`{name}`: `{path}` is not a file"));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        if meta.permissions().mode() & 0o111 == 0 {
            return Err(format!(
                "`{name}`: `{path}` is not executable (chmod +x, with a #! line for a script)"
            ));
        }
    }
    Ok(())
}

/// The identity of an external component's program for configuration hashes (the
/// SHA-256 of the file), so a resumed batch never reuses a run of another version of the
/// client; `None` for other names.
pub fn identity(name: &str) -> Option<String> {
    let path = exec_path(name)?;
    let file = std::fs::File::open(path).ok();
    Some(match file.map(crate::sha256::hex_of_reader) {
        Some(Ok(h)) => h,
        _ => "unreadable".to_string(),
    })
}

/// A component name as one directory name: `exec:clients/python/odometry.py` becomes
/// `exec_clients_python_odometry.py` (every other name is unchanged).
pub fn dir_name(name: &str) -> Cow<'_, str> {
    if name.contains(['/', '\\', ':']) {
        Cow::Owned(name.replace(['/', '\\', ':'], "_"))
    } else {
        Cow::Borrowed(name)
    }
}

/// What the harness reads of an external component's parameters, and what it forwards.
#[derive(Debug, Clone, PartialEq)]
pub struct Settings {
    /// Per-frame reply timeout.
    pub timeout: Duration,
    /// Timeout for `ready`.
    pub startup_timeout: Duration,
    /// Every other key, for the client.
    pub params: BTreeMap<String, ParamValue>,
}

impl Settings {
    /// Reads [`TIMEOUT_S`] and [`STARTUP_TIMEOUT_S`] from `params`; the rest is the
    /// client's. Fails on an out-of-range timeout.
    pub fn from_params(params: &Params) -> Result<Settings, ParamError> {
        let timeout = params.real(TIMEOUT_S)?;
        let startup = params.real(STARTUP_TIMEOUT_S)?;
        let params = params
            .iter()
            .filter(|(k, _)| *k != TIMEOUT_S.key && *k != STARTUP_TIMEOUT_S.key)
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        Ok(Settings {
            timeout: Duration::from_secs_f64(timeout),
            startup_timeout: Duration::from_secs_f64(startup),
            params,
        })
    }
}

/// The robot-side seed a client gets: the low 53 bits (exact in a JSON double) of the
/// first 8 bytes (little-endian) of the robot
/// seed's stream `exec` (one-way: it reveals neither the robot's root nor the world's).
pub fn client_seed(setup: &RobotSetup<'_>) -> u64 {
    let s = setup.seed.stream("exec");
    u64::from_le_bytes([s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7]]) & ((1 << 53) - 1)
}

/// The `hello` message for a component `name` built from `setup`.
pub fn hello(name: &str, role: Role, setup: &RobotSetup<'_>, settings: &Settings) -> Hello {
    Hello {
        kind: "hello".into(),
        protocol: protocol::VERSION,
        role,
        name: name.to_string(),
        field: setup.field.clone(),
        landmarks: setup.landmarks.to_vec(),
        camera: CameraAtRest {
            intrinsics: *setup.camera.intrinsics(),
            mount: *setup.camera.mount(),
        },
        frame_rate_hz: setup.frame_rate_hz,
        start: setup.start,
        seed: client_seed(setup),
        params: settings.params.clone(),
    }
}

/// A started client speaking the protocol: the exchange of one message and its reply,
/// and failure messages with the client's last stderr lines.
struct Session {
    name: String,
    client: Client,
    timeout: Duration,
    frames: u64,
}

impl Session {
    /// Starts the client of `name`, sends `hello` and waits for `ready`.
    fn start(name: &str, role: Role, setup: &RobotSetup<'_>) -> Result<Session, String> {
        check(name)?;
        let settings = Settings::from_params(setup.params).map_err(|e| format!("`{name}`: {e}"))?;
        let path = exec_path(name).expect("checked: an exec name");
        let client = Client::spawn(Path::new(path)).map_err(|e| format!("`{name}`: {e}"))?;
        let mut s = Session {
            name: name.to_string(),
            client,
            timeout: settings.timeout,
            frames: 0,
        };
        let hello = hello(name, role, setup, &settings);
        let line = serde_json::to_vec(&hello).expect("hello serialises");
        let reply = s
            .client
            .send(&line, &[])
            .and_then(|_| s.client.recv(settings.startup_timeout));
        let reply = match reply {
            Ok(r) => r,
            Err(e) => return Err(s.fail(None, &e.to_string())),
        };
        match serde_json::from_str::<Reply>(&reply) {
            Ok(Reply::Ready { protocol }) if protocol == protocol::VERSION => Ok(s),
            Ok(Reply::Ready { protocol }) => Err(s.fail(
                None,
                &format!(
                    "the client speaks protocol version {protocol}; this harness speaks {}",
                    protocol::VERSION
                ),
            )),
            Ok(Reply::Error { message }) => {
                Err(s.fail(None, &format!("the client refused to start: {message}")))
            }
            Ok(other) => Err(s.fail(
                None,
                &format!(
                    "expected `ready` after `hello`, got `{}`",
                    reply_kind(&other)
                ),
            )),
            Err(e) => Err(s.fail(None, &malformed(&reply, &e))),
        }
    }

    /// Sends one frame (header line and payload) and returns the reply line.
    fn exchange(&mut self, frame: u64, header: &[u8], payload: &[u8]) -> Result<Reply, String> {
        self.frames = frame + 1;
        let line = match self
            .client
            .send(header, payload)
            .and_then(|_| self.client.recv(self.timeout))
        {
            Ok(l) => l,
            Err(e) => return Err(self.fail(Some(frame), &e.to_string())),
        };
        match serde_json::from_str::<Reply>(&line) {
            Ok(Reply::Error { message }) => Err(self.fail(
                Some(frame),
                &format!("the client reported an error: {message}"),
            )),
            Ok(r) => Ok(r),
            Err(e) => Err(self.fail(Some(frame), &malformed(&line, &e))),
        }
    }

    /// The failure message of this client (frame, reason, its last stderr lines); kills
    /// the client.
    fn fail(&mut self, frame: Option<u64>, reason: &str) -> String {
        // a crashing client's last lines may still be on their way
        std::thread::sleep(Duration::from_millis(20));
        let tail = self.client.stderr_tail();
        self.client.kill();
        failure_message(&self.name, frame, reason, &tail)
    }

    /// Says `end` and lets the client exit.
    fn finish(&mut self) {
        let end = protocol::End {
            kind: "end",
            frames: self.frames,
        };
        let line = serde_json::to_vec(&end).expect("end serialises");
        self.client.finish(Some(&line), Duration::from_secs(2));
    }
}

/// `\`exec:x\` failed at frame 12: REASON` and the stderr tail, one indented line each.
pub fn failure_message(name: &str, frame: Option<u64>, reason: &str, stderr: &[String]) -> String {
    let mut s = match frame {
        Some(f) => format!("`{name}` failed at frame {f}: {reason}"),
        None => format!("`{name}` failed before the first frame: {reason}"),
    };
    if stderr.is_empty() {
        s.push_str("\n  (the client wrote nothing to stderr)");
    } else {
        let _ = write!(s, "\n  the client's last {} stderr lines:", stderr.len());
        for l in stderr {
            let _ = write!(s, "\n  | {l}");
        }
    }
    s
}

fn malformed(line: &str, e: &serde_json::Error) -> String {
    let shown: String = line.chars().take(200).collect();
    let more = if shown.len() < line.len() { "..." } else { "" };
    format!("malformed reply `{shown}{more}`: {e}")
}

fn reply_kind(r: &Reply) -> &'static str {
    match r {
        Reply::Ready { .. } => "ready",
        Reply::Estimate(_) => "estimate",
        Reply::Percepts(_) => "percepts",
        Reply::Error { .. } => "error",
    }
}

/// How a linked-in localizer is built: from what the robot knows, like a registered
/// one; a refused parameter is an error.
pub type LocalizerBuilder =
    fn(&RobotSetup<'_>) -> Result<Box<dyn localization::Localizer>, ParamError>;

/// Localizers registered by a program that links the harness ([`register_localizer`]).
static LINKED: std::sync::Mutex<Vec<(&'static str, LocalizerBuilder)>> =
    std::sync::Mutex::new(Vec::new());

/// Registers a localizer implemented outside the agents crates under `name`, for every
/// later run of this process (`run`, `compare`'s batches, `check`): a program that links
/// the harness as a library calls this once, then names it like a built-in
/// (`examples/custom_localizer.rs`). A name of the registry or an `exec:` name is
/// refused, as is registering a name twice with another builder.
pub fn register_localizer(name: &'static str, build: LocalizerBuilder) -> Result<(), String> {
    if localization::names().contains(&name) || is_exec(name) {
        return Err(format!("`{name}` is a built-in or external name"));
    }
    let mut linked = LINKED.lock().unwrap_or_else(|e| e.into_inner());
    match linked.iter().find(|(n, _)| *n == name) {
        Some((_, b)) if std::ptr::fn_addr_eq(*b, build) => Ok(()),
        Some(_) => Err(format!("`{name}` is registered already")),
        None => {
            linked.push((name, build));
            Ok(())
        }
    }
}

/// The builder of a linked-in localizer, if `name` is one.
fn linked(name: &str) -> Option<LocalizerBuilder> {
    let linked = LINKED.lock().unwrap_or_else(|e| e.into_inner());
    linked.iter().find(|(n, _)| *n == name).map(|(_, b)| *b)
}

/// Whether `name` is a localizer registered through [`register_localizer`].
pub fn is_linked(name: &str) -> bool {
    linked(name).is_some()
}

/// Builds localizer `name` for a run: an [`ExecLocalizer`] for `exec:PATH`, a linked-in
/// one ([`register_localizer`]), else the registry's (`localization::build`).
pub fn build_localizer(
    name: &str,
    setup: &RobotSetup<'_>,
) -> Result<Box<dyn localization::Localizer>, crate::run::RunError> {
    if let Some(build) = linked(name) {
        let param = |source| localization::LocalizationError::Param {
            localizer: name.to_string(),
            source,
        };
        let loc = build(setup).map_err(param)?;
        setup.params.finish(name).map_err(param)?;
        return Ok(loc);
    }
    if is_exec(name) {
        ExecLocalizer::start(name, setup)
            .map(|l| Box::new(l) as Box<dyn localization::Localizer>)
            .map_err(crate::run::RunError::External)
    } else {
        localization::build(name, setup).map_err(crate::run::RunError::Localizer)
    }
}

/// Checks an external component's parameters without starting it (scenario loading and
/// `-p` checks): the harness's timeouts must be in range; the rest is the client's.
pub fn check_params(params: &Params) -> Result<(), ParamError> {
    Settings::from_params(params).map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exec_names_become_one_directory_and_others_stay() {
        assert_eq!(dir_name("mcl"), "mcl");
        assert_eq!(
            dir_name("exec:clients/python/odometry.py"),
            "exec_clients_python_odometry.py"
        );
    }

    #[test]
    fn the_harness_keeps_its_timeouts_and_forwards_the_rest() {
        let mut p = Params::new();
        p.set("timeout_s", ParamValue::Float(0.5));
        p.set("particles", ParamValue::Int(200));
        let s = Settings::from_params(&p).unwrap();
        assert_eq!(s.timeout, Duration::from_millis(500));
        assert_eq!(s.startup_timeout, Duration::from_secs(60));
        assert_eq!(s.params.keys().collect::<Vec<_>>(), ["particles"]);
        p.set("timeout_s", ParamValue::Float(0.0));
        assert!(check_params(&p).is_err());
    }

    #[test]
    fn a_missing_or_non_executable_program_is_refused_by_name() {
        assert!(check("mcl").is_ok());
        let e = check("exec:").unwrap_err();
        assert!(e.contains("expected exec:PATH"), "{e}");
        let e = check("exec:/no/such/client").unwrap_err();
        assert!(e.contains("cannot use `/no/such/client`"), "{e}");
        let e = check("exec:Cargo.toml").unwrap_err();
        assert!(e.contains("not executable"), "{e}");
    }

    #[test]
    fn the_failure_message_names_frame_reason_and_stderr() {
        let m = failure_message("exec:x", Some(3), "boom", &["a".into(), "b".into()]);
        assert_eq!(
            m,
            "`exec:x` failed at frame 3: boom\n  the client's last 2 stderr lines:\n  | a\n  | b"
        );
    }
}
