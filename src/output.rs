//! Files that are never half-written: everything goes to a temporary name beside its
//! destination (`.NAME.tmp-PID`) and is renamed into place, so an interrupted batch leaves
//! whole files only.
//!
//! Interrupting (Ctrl-C, `kill`): the first [`write_atomic`] installs a handler for SIGINT
//! and SIGTERM (Unix). With no write in progress, the handler ends the process at once
//! (status 128 + signal: 130 for SIGINT); otherwise the writes in progress finish (rename
//! included), no new one starts, and the last one to finish ends the process. A process
//! killed outright (SIGKILL) can leave a temporary behind: the next write of the same
//! destination removes the temporaries of processes that no longer exist.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Writes `bytes` to `path` atomically (temporary file in the same directory, fsync,
/// rename). Creates the parent directory. Fails with [`std::io::ErrorKind::Interrupted`]
/// once the process has been asked to stop (see the module docs).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    install_interrupt_guard();
    let _writing = Writing::begin()?;
    let dir = path.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = temp_prefix(&name);
    remove_stale_temps(dir, &prefix);
    let tmp = dir.join(format!("{prefix}{}", std::process::id()));
    let written = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written
}

/// The temporary names of destination `name` start with this; the writer's process id
/// follows.
pub fn temp_prefix(name: &str) -> String {
    format!(".{name}.tmp-")
}

/// Removes `dir`'s temporaries with `prefix` left by processes that no longer exist (Linux:
/// `/proc/PID`; elsewhere nothing is removed, as liveness cannot be told).
fn remove_stale_temps(dir: &Path, prefix: &str) {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return;
    }
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for e in entries.flatten() {
        let file_name = e.file_name();
        let Some(pid) = file_name
            .to_str()
            .and_then(|n| n.strip_prefix(prefix))
            .and_then(|p| p.parse::<u32>().ok())
        else {
            continue;
        };
        if pid != me && !proc.join(pid.to_string()).exists() {
            let _ = fs::remove_file(e.path());
        }
    }
}

/// The interrupt protocol's state in one word, so that every transition is one atomic
/// step: the number of writes in progress, and [`STOP`] once a signal asked to stop.
static STATE: AtomicUsize = AtomicUsize::new(0);
/// Set in [`STATE`] by the signal handler; the signal number is kept in [`SIGNAL`].
const STOP: usize = 1 << (usize::BITS - 1);
/// The signal that asked to stop.
static SIGNAL: AtomicUsize = AtomicUsize::new(0);

/// A write in progress: counted in [`STATE`] from [`Writing::begin`] to the drop.
struct Writing;

impl Writing {
    fn begin() -> std::io::Result<Writing> {
        let before = STATE.fetch_add(1, Ordering::SeqCst);
        if before & STOP != 0 {
            // another thread has seen the last write finish and is ending the process
            STATE.fetch_sub(1, Ordering::SeqCst);
            return Err(std::io::Error::new(
                std::io::ErrorKind::Interrupted,
                "interrupted: no new file is started",
            ));
        }
        Ok(Writing)
    }
}

impl Drop for Writing {
    fn drop(&mut self) {
        if STATE.fetch_sub(1, Ordering::SeqCst) == STOP | 1 {
            // the last write in progress when the signal came: every file is whole
            std::process::exit(128 + SIGNAL.load(Ordering::SeqCst) as i32);
        }
    }
}

/// Installs the SIGINT/SIGTERM handler of the module docs (once; [`write_atomic`] calls it,
/// a program may call it earlier). Does nothing on other platforms than Unix.
pub fn install_interrupt_guard() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(sys::install);
}

#[cfg(unix)]
mod sys {
    use super::{Ordering, SIGNAL, STATE, STOP};
    use std::ffi::c_int;

    /// POSIX signal numbers (the same on every Unix).
    const SIGINT: c_int = 2;
    const SIGTERM: c_int = 15;

    unsafe extern "C" {
        /// `signal(2)`: the handler is a function address (`sighandler_t`).
        fn signal(signum: c_int, handler: usize) -> usize;
        /// `_exit(2)`: ends the process without running anything (async-signal-safe).
        fn _exit(status: c_int) -> !;
    }

    /// Only async-signal-safe operations: atomics and `_exit`.
    extern "C" fn on_signal(sig: c_int) {
        SIGNAL.store(sig as usize, Ordering::SeqCst);
        let before = STATE.fetch_or(STOP, Ordering::SeqCst);
        if before & !STOP == 0 {
            // SAFETY: `_exit` is async-signal-safe and takes any status.
            unsafe { _exit(128 + sig) }
        }
        // else the last write in progress ends the process when it is done
    }

    pub(super) fn install() {
        let handler = on_signal as extern "C" fn(c_int) as usize;
        for sig in [SIGINT, SIGTERM] {
            // SAFETY: installs a handler that only touches atomics and calls `_exit`; the
            // previous handler (returned) is the default, which is not needed again.
            unsafe {
                signal(sig, handler);
            }
        }
    }
}

#[cfg(not(unix))]
mod sys {
    pub(super) fn install() {}
}

/// The run directory of the contract: `OUT/<scenario>/<detector>/<localizer>/seed-<N>/`.
pub fn run_dir(out: &Path, scenario: &str, detector: &str, localizer: &str, seed: u64) -> PathBuf {
    out.join(scenario)
        .join(detector)
        .join(localizer)
        .join(format!("seed-{seed}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("fieldsim-atomic-{}", std::process::id()));
        let p = dir.join("a/b.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(p.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn a_temporary_of_a_dead_process_is_removed_by_the_next_write_of_its_file() {
        if !Path::new("/proc/self").exists() {
            return; // liveness cannot be told here: nothing is removed
        }
        let dir = std::env::temp_dir().join(format!("fieldsim-stale-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        // above Linux's largest pid (2^22): no such process
        let dead = dir.join(format!("{}4999999", temp_prefix("b.txt")));
        // this process's own, and another file's: kept
        let mine = dir.join(format!("{}{}", temp_prefix("b.txt"), std::process::id()));
        let other = dir.join(format!("{}4999999", temp_prefix("c.txt")));
        for f in [&dead, &mine, &other] {
            fs::write(f, b"half").unwrap();
        }
        write_atomic(&dir.join("b.txt"), b"whole").unwrap();
        assert!(!dead.exists());
        assert!(other.exists());
        // (the own temporary was the one just renamed into place)
        assert!(!mine.exists());
        assert_eq!(fs::read(dir.join("b.txt")).unwrap(), b"whole");
        fs::remove_dir_all(dir).unwrap();
    }
}
