//! One client process: spawned with piped stdin, stdout and stderr; the harness writes a
//! message and waits for the reply line with a timeout. A reader thread turns stdout into
//! lines (so a hanging client is noticed: `recv_timeout`), another keeps the last
//! [`STDERR_LINES`] lines of stderr for the failure message. Dropping a [`Client`] kills
//! the process if it still runs and reaps it.

use std::collections::VecDeque;
use std::io::{BufRead, BufReader, BufWriter, Read, Write};
use std::path::Path;
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, sync_channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// How many of a client's last stderr lines a failure message keeps.
pub const STDERR_LINES: usize = 20;

/// Longest reply line accepted, bytes (a client writing garbage without newlines is cut
/// off here rather than growing the harness's memory).
pub const MAX_LINE_BYTES: usize = 64 << 20;

/// What went wrong talking to a client (the frame and the stderr tail are added by the
/// caller, [`super::failure_message`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProcessError {
    /// The program could not be started.
    #[error("cannot start `{path}`: {message}")]
    Spawn {
        /// The program.
        path: String,
        /// The operating system's reason.
        message: String,
    },
    /// Writing to the client's stdin failed (it exited or closed stdin).
    #[error("cannot write to the client (it exited or closed its stdin): {0}")]
    Write(String),
    /// No reply within the timeout.
    #[error("no reply within {0:?} (the client hangs, or is too slow: raise `timeout_s`)")]
    Timeout(Duration),
    /// The client closed its stdout (it exited or crashed).
    #[error("the client closed its stdout (it exited or crashed{status})")]
    Closed {
        /// `: exit status N` when known.
        status: String,
    },
    /// Reading stdout failed, or a line was too long or not UTF-8.
    #[error("cannot read the client's reply: {0}")]
    Read(String),
}

/// A running client.
pub struct Client {
    child: Child,
    stdin: Option<BufWriter<ChildStdin>>,
    lines: Receiver<Result<String, String>>,
    stderr: Arc<Mutex<VecDeque<String>>>,
    threads: Vec<JoinHandle<()>>,
}

impl Client {
    /// Starts `path` (no arguments; the working directory is the harness's).
    pub fn spawn(path: &Path) -> Result<Client, ProcessError> {
        let mut child = Command::new(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| ProcessError::Spawn {
                path: path.display().to_string(),
                message: e.to_string(),
            })?;
        let stdin = child
            .stdin
            .take()
            .map(|s| BufWriter::with_capacity(1 << 16, s));
        let stdout = child.stdout.take().expect("stdout is piped");
        let stderr_pipe = child.stderr.take().expect("stderr is piped");
        // one line in flight: the protocol is lock-step, so the reader never runs ahead
        // by more than the client's unrequested lines
        let (tx, lines) = sync_channel(4);
        let reader = std::thread::Builder::new()
            .name("exec-stdout".into())
            .spawn(move || {
                let mut r = BufReader::with_capacity(1 << 16, stdout);
                loop {
                    let mut buf = Vec::new();
                    let res = (&mut r)
                        .take(MAX_LINE_BYTES as u64 + 1)
                        .read_until(b'\n', &mut buf);
                    let msg = match res {
                        Ok(0) => return,
                        Ok(_) if buf.len() > MAX_LINE_BYTES => {
                            Err(format!("a line longer than {MAX_LINE_BYTES} bytes"))
                        }
                        Ok(_) => {
                            String::from_utf8(buf).map_err(|_| "a line that is not UTF-8".into())
                        }
                        Err(e) => Err(e.to_string()),
                    };
                    let stop = msg.is_err();
                    if tx.send(msg).is_err() || stop {
                        return;
                    }
                }
            })
            .expect("spawn the stdout reader");
        let stderr = Arc::new(Mutex::new(VecDeque::with_capacity(STDERR_LINES)));
        let tail = Arc::clone(&stderr);
        let err_reader = std::thread::Builder::new()
            .name("exec-stderr".into())
            .spawn(move || {
                let r = BufReader::new(stderr_pipe);
                for line in r.split(b'\n') {
                    let Ok(line) = line else { return };
                    let text = String::from_utf8_lossy(&line).trim_end().to_string();
                    let mut t = tail.lock().unwrap_or_else(|e| e.into_inner());
                    if t.len() == STDERR_LINES {
                        t.pop_front();
                    }
                    t.push_back(text);
                }
            })
            .expect("spawn the stderr reader");
        Ok(Client {
            child,
            stdin,
            lines,
            stderr,
            threads: vec![reader, err_reader],
        })
    }

    /// Writes `header` (one JSON line, without its newline) and then `payload` raw bytes,
    /// and flushes.
    pub fn send(&mut self, header: &[u8], payload: &[u8]) -> Result<(), ProcessError> {
        let w = self
            .stdin
            .as_mut()
            .ok_or_else(|| ProcessError::Write("stdin already closed".into()))?;
        let res = w
            .write_all(header)
            .and_then(|_| w.write_all(b"\n"))
            .and_then(|_| w.write_all(payload))
            .and_then(|_| w.flush());
        res.map_err(|e| ProcessError::Write(e.to_string()))
    }

    /// The next line the client writes (without its newline), waiting at most `timeout`.
    pub fn recv(&mut self, timeout: Duration) -> Result<String, ProcessError> {
        match self.lines.recv_timeout(timeout) {
            Ok(Ok(mut line)) => {
                while line.ends_with('\n') || line.ends_with('\r') {
                    line.pop();
                }
                Ok(line)
            }
            Ok(Err(e)) => Err(ProcessError::Read(e)),
            Err(RecvTimeoutError::Timeout) => Err(ProcessError::Timeout(timeout)),
            Err(RecvTimeoutError::Disconnected) => {
                // give a crashing process a moment to be reaped, for its status (up to
                // 2 s: a loaded machine may not run its exit at once; only failures wait)
                let mut status = String::new();
                for _ in 0..1000 {
                    if let Ok(Some(s)) = self.child.try_wait() {
                        status = format!(": {s}");
                        break;
                    }
                    std::thread::sleep(Duration::from_millis(2));
                }
                Err(ProcessError::Closed { status })
            }
        }
    }

    /// The client's last stderr lines (at most [`STDERR_LINES`]), oldest first. Waits
    /// briefly for the stderr reader when the process has exited, so a crashing client's
    /// last words are in.
    pub fn stderr_tail(&mut self) -> Vec<String> {
        if let Ok(Some(_)) = self.child.try_wait()
            && let Some(h) = self.threads.get(1)
        {
            // up to 2 s (a loaded machine may not run the reader at once); only a failed
            // run asks for the tail
            for _ in 0..1000 {
                if h.is_finished() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(2));
            }
        }
        let t = self.stderr.lock().unwrap_or_else(|e| e.into_inner());
        t.iter().cloned().collect()
    }

    /// Closes stdin (after `farewell`, if any), gives the client `grace` to exit, then kills
    /// it. Returns its exit status when it exited by itself.
    pub fn finish(
        &mut self,
        farewell: Option<&[u8]>,
        grace: Duration,
    ) -> Option<std::process::ExitStatus> {
        if let Some(f) = farewell {
            let _ = self.send(f, &[]);
        }
        self.stdin = None;
        let steps = (grace.as_millis() / 2).max(1);
        for _ in 0..steps {
            if let Ok(Some(s)) = self.child.try_wait() {
                return Some(s);
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
        None
    }

    /// Kills the process now.
    pub fn kill(&mut self) {
        self.stdin = None;
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Client {
    fn drop(&mut self) {
        self.stdin = None;
        if !matches!(self.child.try_wait(), Ok(Some(_))) {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
        // the reader threads are not joined: they end when the pipes close (a grandchild
        // holding them open must not block the harness)
    }
}
