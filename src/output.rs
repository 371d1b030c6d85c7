//! Files that are never half-written: everything goes to a temporary name beside its
//! destination (`.NAME.tmp-PID`) and is renamed into place, so an interrupted batch leaves
//! whole files only. Only regular files are ever replaced: a device, FIFO, symlink or
//! directory at an output path is refused ([`NotRegularFile`]).
//!
//! Interrupting (Ctrl-C, `kill`): the first [`write_atomic`] starts a thread that receives
//! SIGINT and SIGTERM (Unix, through `signal-hook`: no signal handler of ours, no unsafe
//! code). With no write in progress, the process ends at once (status 128 + signal: 130 for
//! SIGINT, 143 for SIGTERM); otherwise the writes in progress finish (rename included), no
//! new one starts, and the last one counted ends the process ([`Guard`]). A process
//! killed outright (SIGKILL) can leave a temporary behind: the next write of the same
//! destination removes the temporaries of processes that no longer exist.
//!
//! An output directory is written by one fieldsim at a time: [`lock_dir`] takes an
//! exclusive lock on `DIR/.fieldsim.lock` (an advisory `flock`, released when the process
//! ends however it ends, so a lock file left behind never blocks) and records the holder
//! in it; a second batch into the same directory is refused ([`Locked`], exit 2) with
//! the holder's process id and command line.

mod fixed;

pub use fixed::push_fixed;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// An output path that holds something other than a regular file (a device, a FIFO, a
/// symlink, a directory, a socket): fieldsim never replaces it. Carried inside the
/// [`std::io::Error`] that [`write_atomic`] returns ([`not_regular`] finds it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{} is {kind}, not a regular file: fieldsim replaces only regular files (remove it, or write elsewhere)", path.display())]
pub struct NotRegularFile {
    /// The output path.
    pub path: PathBuf,
    /// What is there: "a symlink", "a FIFO", "a character device", ...
    pub kind: &'static str,
}

/// What a non-regular file type is, in words.
pub(crate) fn kind_of(t: &fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt as _;
        if t.is_fifo() {
            return "a FIFO";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_symlink() {
        "a symlink"
    } else if t.is_dir() {
        "a directory"
    } else {
        "not a file"
    }
}

/// Refuses an output path that exists and is not a regular file (a symlink is refused
/// too, not followed): the error carries a [`NotRegularFile`].
pub fn check_replaceable(path: &Path) -> std::io::Result<()> {
    match fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => Err(std::io::Error::other(NotRegularFile {
            path: path.to_path_buf(),
            kind: kind_of(&m.file_type()),
        })),
        _ => Ok(()),
    }
}

/// The [`NotRegularFile`] inside an error's chain, if any.
pub fn not_regular<'a>(e: &'a (dyn std::error::Error + 'static)) -> Option<&'a NotRegularFile> {
    let mut cur: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(err) = cur {
        if let Some(n) = err.downcast_ref::<NotRegularFile>() {
            return Some(n);
        }
        if let Some(io) = err.downcast_ref::<std::io::Error>()
            && let Some(n) = io
                .get_ref()
                .and_then(|i| i.downcast_ref::<NotRegularFile>())
        {
            return Some(n);
        }
        cur = err.source();
    }
    None
}

/// Writes `bytes` to `path` atomically (temporary file in the same directory, fsync,
/// rename). Creates the parent directory. Refuses a `path` that exists and is not a
/// regular file ([`check_replaceable`]). Fails with [`std::io::ErrorKind::Interrupted`]
/// once the process has been asked to stop (see the module docs).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    install_interrupt_guard();
    check_replaceable(path)?;
    let _writing = Writing::begin()?;
    let tmp = temp_beside(path)?;
    let written = (|| {
        // a new file: never through whatever (a symlink, say) might already have the name
        let _ = fs::remove_file(&tmp);
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written
}

/// This process's temporary name beside `path` (its directory created, stale temporaries
/// of earlier processes removed): what [`write_atomic`] and [`StreamingFile`] write
/// before renaming into place.
fn temp_beside(path: &Path) -> std::io::Result<PathBuf> {
    let dir = path.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let prefix = temp_prefix(&name);
    remove_stale_temps(dir, &prefix);
    Ok(dir.join(format!("{prefix}{}", std::process::id())))
}

/// A file written piece by piece as a run goes (`frames.csv`, the TUM files), under a
/// temporary name beside its destination like [`write_atomic`]'s, renamed into place by
/// [`StreamingFile::commit`]. Dropped uncommitted (a failed run), or when a signal ends
/// the process, its temporary is removed: the destination is never half written.
pub struct StreamingFile {
    dest: PathBuf,
    tmp: PathBuf,
    out: std::io::BufWriter<fs::File>,
    committed: bool,
}

impl StreamingFile {
    /// Starts writing `dest` (creating its directory). Refuses a `dest` that exists and
    /// is not a regular file ([`check_replaceable`]), before anything is written.
    pub fn create(dest: &Path) -> std::io::Result<StreamingFile> {
        install_interrupt_guard();
        // counted as a write while the temporary comes into being: a signal meanwhile
        // waits for it to be registered and created, and then removes it
        let _writing = Writing::begin()?;
        check_replaceable(dest)?;
        let tmp = temp_beside(dest)?;
        let _ = fs::remove_file(&tmp);
        // registered before it exists: a signal between the two removes nothing
        STREAMING
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(tmp.clone());
        let file = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp);
        let file = match file {
            Ok(f) => f,
            Err(e) => {
                unregister(&tmp);
                return Err(e);
            }
        };
        Ok(StreamingFile {
            dest: dest.to_path_buf(),
            tmp,
            out: std::io::BufWriter::with_capacity(1 << 15, file),
            committed: false,
        })
    }

    /// Appends `bytes`.
    pub fn write(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.out.write_all(bytes)
    }

    /// The destination.
    pub fn dest(&self) -> &Path {
        &self.dest
    }

    /// Writes out what is buffered (the file stays under its temporary name until
    /// [`StreamingFile::commit`]).
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.out.flush()
    }

    /// Flushes, syncs and renames the file into place (counted as a write in progress, so
    /// a signal waits for the rename: see the module docs).
    pub fn commit(mut self) -> std::io::Result<()> {
        let _writing = Writing::begin()?;
        check_replaceable(&self.dest)?;
        self.out.flush()?;
        self.out.get_ref().sync_all()?;
        fs::rename(&self.tmp, &self.dest)?;
        self.committed = true;
        unregister(&self.tmp);
        Ok(())
    }
}

impl Drop for StreamingFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_file(&self.tmp);
            unregister(&self.tmp);
        }
    }
}

fn unregister(tmp: &Path) {
    let mut temps = STREAMING.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(i) = temps.iter().position(|t| t == tmp) {
        temps.swap_remove(i);
    }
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

/// The interrupt protocol: the number of writes in progress and, once a signal asked to
/// stop, a stop bit, in one word, so that every transition is one atomic step. Its
/// methods say when the caller must end the process (with the status they return); they
/// never end it themselves, so the protocol is unit-tested.
pub struct Guard {
    state: AtomicUsize,
    signal: AtomicUsize,
    /// Set once a caller has been told to end the process: it is told to one caller only.
    ending: std::sync::atomic::AtomicBool,
}

impl Guard {
    /// Set in the state once a signal asked to stop.
    const STOP: usize = 1 << (usize::BITS - 1);

    /// No write in progress, no signal.
    pub const fn new() -> Guard {
        Guard {
            state: AtomicUsize::new(0),
            signal: AtomicUsize::new(0),
            ending: std::sync::atomic::AtomicBool::new(false),
        }
    }

    /// A write wants to start. `Ok`: it is counted until [`Guard::end`]. `Err`: a signal
    /// asked to stop, so no new write starts; `Err(Some(status))` when this refused writer
    /// was counted last and must end the process.
    pub fn begin(&self) -> Result<(), Option<i32>> {
        if self.enter() {
            Err(self.refuse())
        } else {
            Ok(())
        }
    }

    /// First half of [`Guard::begin`]: counts the write; true when stopping.
    fn enter(&self) -> bool {
        self.state.fetch_add(1, Ordering::SeqCst) & Self::STOP != 0
    }

    /// Second half of a refused [`Guard::begin`]: uncounts the write. A refused writer
    /// can be the last one counted (a write in progress at the signal finished between
    /// its count and its uncount, and so did not see itself last): then it ends the
    /// process, like the last write to finish.
    fn refuse(&self) -> Option<i32> {
        self.leave()
    }

    /// A counted write is done: `Some(status)` when a signal asked to stop and this was
    /// the last write in progress (every file is whole): the caller ends the process.
    pub fn end(&self) -> Option<i32> {
        self.leave()
    }

    /// Uncounts one write; the exit status when it was the last one after a signal.
    fn leave(&self) -> Option<i32> {
        if self.state.fetch_sub(1, Ordering::SeqCst) == Self::STOP | 1 {
            self.end_once()
        } else {
            None
        }
    }

    /// Signal `sig` asks to stop: `Some(status)` when no write is in progress (the caller
    /// ends the process now), else `None` (the last write to finish ends it).
    pub fn stop(&self, sig: i32) -> Option<i32> {
        self.signal.store(sig as usize, Ordering::SeqCst);
        let before = self.state.fetch_or(Self::STOP, Ordering::SeqCst);
        if before & !Self::STOP == 0 {
            self.end_once()
        } else {
            None
        }
    }

    /// The exit status for the first caller that finds the count at zero after a signal;
    /// `None` for any later one. Once the last write is done, a writer refused afterwards
    /// also counts itself in and out "last": were it told to end the process too, its
    /// `exit` could cut short the first caller's removal of the streamed temporaries
    /// (which left `.detections.csv.tmp-PID` behind in CI).
    fn end_once(&self) -> Option<i32> {
        (!self.ending.swap(true, Ordering::SeqCst)).then(|| self.status())
    }

    /// 128 + the signal that asked to stop.
    fn status(&self) -> i32 {
        128 + self.signal.load(Ordering::SeqCst) as i32
    }
}

impl Default for Guard {
    fn default() -> Self {
        Guard::new()
    }
}

/// The process's guard.
static GUARD: Guard = Guard::new();

/// The temporaries of the [`StreamingFile`]s being written: removed when a signal ends
/// the process, so an interrupted run leaves neither a half file under a final name nor
/// a temporary behind.
static STREAMING: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// Ends the process with `status` (asked for by a signal) after removing the temporaries
/// of the files still being streamed.
fn exit_after_signal(status: i32) -> ! {
    // the lock is held until the process ends: no temporary is registered or unregistered
    // meanwhile, and whoever else reaches here waits instead of ending the process first
    let temps = STREAMING.lock().unwrap_or_else(|e| e.into_inner());
    for t in temps.iter() {
        let _ = fs::remove_file(t);
    }
    std::process::exit(status)
}

/// A write in progress: counted in [`GUARD`] from [`Writing::begin`] to the drop.
struct Writing;

impl Writing {
    fn begin() -> std::io::Result<Writing> {
        match GUARD.begin() {
            Ok(()) => Ok(Writing),
            Err(Some(status)) => exit_after_signal(status),
            Err(None) => Err(std::io::Error::new(
                std::io::ErrorKind::Interrupted,
                "interrupted: no new file is started",
            )),
        }
    }
}

impl Drop for Writing {
    fn drop(&mut self) {
        if let Some(status) = GUARD.end() {
            // the last write in progress when the signal came: every file is whole
            exit_after_signal(status);
        }
    }
}

/// Installs the SIGINT/SIGTERM handling of the module docs (once; [`write_atomic`] calls
/// it, a program may call it earlier). Does nothing on other platforms than Unix.
pub fn install_interrupt_guard() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(sys::install);
}

#[cfg(unix)]
mod sys {
    use super::{GUARD, exit_after_signal};
    use signal_hook::consts::{SIGINT, SIGTERM};
    use signal_hook::iterator::Signals;

    fn warn(e: &std::io::Error) {
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "warning: cannot watch for Ctrl-C ({e}): an interrupt may leave a temporary file"
        );
    }

    /// A thread that receives SIGINT and SIGTERM (signal-hook's own handler wakes it) and
    /// runs the protocol outside signal context.
    pub(super) fn install() {
        let mut signals = match Signals::new([SIGINT, SIGTERM]) {
            Ok(s) => s,
            Err(e) => {
                warn(&e);
                return;
            }
        };
        let spawned = std::thread::Builder::new()
            .name("fieldsim-signals".into())
            .spawn(move || {
                for sig in signals.forever() {
                    if let Some(status) = GUARD.stop(sig) {
                        exit_after_signal(status);
                    }
                }
            });
        if let Err(e) = spawned {
            warn(&e);
        }
    }
}

#[cfg(not(unix))]
mod sys {
    pub(super) fn install() {}
}

/// The run directory of the contract: `OUT/<scenario>/<detector>/<localizer>/seed-<N>/`.
pub fn run_dir(out: &Path, scenario: &str, detector: &str, localizer: &str, seed: u64) -> PathBuf {
    // an `exec:PATH` component is one directory (`exec_PATH` with `/` and `:` as `_`)
    out.join(scenario)
        .join(crate::external::dir_name(detector).as_ref())
        .join(crate::external::dir_name(localizer).as_ref())
        .join(format!("seed-{seed}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signal_with_no_write_in_progress_ends_the_process_at_once() {
        let g = Guard::new();
        assert_eq!(g.stop(2), Some(130));
        let g = Guard::new();
        assert_eq!(g.stop(15), Some(143));
    }

    #[test]
    fn after_a_signal_the_last_write_in_progress_ends_the_process() {
        let g = Guard::new();
        g.begin().unwrap();
        g.begin().unwrap();
        assert_eq!(g.stop(15), None, "two writes are in progress");
        assert_eq!(g.begin(), Err(None), "no new write starts");
        assert_eq!(g.end(), None);
        assert_eq!(g.end(), Some(143));
    }

    #[test]
    fn a_write_refused_just_as_the_last_one_finishes_ends_the_process() {
        // the race: write A is in progress at the signal; write B counts itself (and sees
        // the stop) before A uncounts itself, so A is not the last; B must then be
        let g = Guard::new();
        g.begin().unwrap();
        assert_eq!(g.stop(2), None);
        assert!(g.enter(), "B sees the stop");
        assert_eq!(g.end(), None, "A was not the last: B is counted");
        assert_eq!(
            g.refuse(),
            Some(130),
            "B was the last: nobody else will end it"
        );
    }

    #[test]
    fn once_told_to_end_the_process_no_later_writer_is_told_again() {
        // the last write ends the process; a writer refused after it counts itself in and
        // out with nobody else counted, and must not end the process a second time (its
        // exit would race the first caller's clean-up of the temporaries)
        let g = Guard::new();
        g.begin().unwrap();
        assert_eq!(g.stop(15), None);
        assert_eq!(g.end(), Some(143), "the last write in progress ends it");
        assert_eq!(
            g.begin(),
            Err(None),
            "refused, and not told to end it again"
        );
        assert_eq!(g.begin(), Err(None));
        // and when the signal itself ends it (no write in progress)
        let g = Guard::new();
        assert_eq!(g.stop(2), Some(130));
        assert_eq!(g.begin(), Err(None));
        assert_eq!(g.stop(2), None, "a second signal does not end it again");
    }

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

/// The name of the lock file in an output directory ([`lock_dir`]).
pub const LOCK_FILE: &str = ".fieldsim.lock";

/// Another fieldsim holds the output directory's lock ([`lock_dir`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{} is being written by another fieldsim ({holder}); wait for it to finish, or choose another --out", dir.display())]
pub struct Locked {
    /// The output directory.
    pub dir: PathBuf,
    /// Who holds it, as the holder recorded it: `pid N: fieldsim ARGS...`.
    pub holder: String,
}

/// An output directory's lock, held until dropped (see [`lock_dir`]).
#[derive(Debug)]
pub struct DirLock {
    _file: fs::File,
}

/// Takes the exclusive lock of output directory `dir` (created if missing) for this
/// process, or fails at once: with [`Locked`] (inside the [`std::io::Error`], found by
/// [`locked`]) naming the holder when another fieldsim holds it, with a
/// [`NotRegularFile`] when the lock file's name is taken by something else, or with the
/// I/O error when `dir` cannot be written (so a read-only `--out` is noticed before
/// anything runs).
pub fn lock_dir(dir: &Path) -> std::io::Result<DirLock> {
    fs::create_dir_all(dir)?;
    let path = dir.join(LOCK_FILE);
    check_replaceable(&path)?;
    let mut file = fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .open(&path)?;
    match file.try_lock() {
        Ok(()) => {}
        Err(fs::TryLockError::WouldBlock) => {
            let mut holder = String::new();
            let _ = std::io::Read::read_to_string(&mut file, &mut holder);
            let holder = holder.trim();
            return Err(std::io::Error::other(Locked {
                dir: dir.to_path_buf(),
                holder: if holder.is_empty() {
                    "its holder has not said who it is yet".to_string()
                } else {
                    holder.to_string()
                },
            }));
        }
        Err(fs::TryLockError::Error(e)) => return Err(e),
    }
    let args: Vec<String> = std::env::args().collect();
    file.set_len(0)?;
    writeln!(file, "pid {}: {}", std::process::id(), args.join(" "))?;
    file.sync_all()?;
    Ok(DirLock { _file: file })
}

/// The [`Locked`] inside an error's chain, if any.
pub fn locked<'a>(e: &'a (dyn std::error::Error + 'static)) -> Option<&'a Locked> {
    let mut cur: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(err) = cur {
        if let Some(n) = err.downcast_ref::<Locked>() {
            return Some(n);
        }
        if let Some(io) = err.downcast_ref::<std::io::Error>()
            && let Some(n) = io.get_ref().and_then(|i| i.downcast_ref::<Locked>())
        {
            return Some(n);
        }
        cur = err.source();
    }
    None
}
