//! Where a run's logs go as the frames come: kept in memory (the library's [`super::run`]),
//! streamed into the run directory under temporary names and renamed into place when the
//! run completes ([`super::run_into`]: a run's memory then does not grow with its
//! length), or only hashed (a batch that writes nothing). `frames.csv`'s digest is taken
//! as its bytes go out, whichever the destination.

use super::{DETECTIONS_HEADER, FRAMES_HEADER, RunError};
use crate::metrics::Spill;
use crate::output::StreamingFile;
use crate::sha256::Hasher;
use std::path::{Path, PathBuf};

/// Where the logs of a job's runs go.
#[derive(Debug, Clone, Copy)]
pub(super) enum Target<'a> {
    /// In memory, returned in each [`super::RunOutput`].
    Memory,
    /// Streamed into the run directories under this output directory.
    Disk(&'a Path),
    /// Nowhere (the digest is still taken).
    Discard,
}

/// One log file being written.
enum Log {
    Memory(String),
    File(StreamingFile),
    Discard,
}

impl Log {
    fn open(target: Target<'_>, dir: Option<&Path>, name: &str) -> Result<Log, RunError> {
        Ok(match (target, dir) {
            (Target::Disk(_), Some(dir)) => {
                let path = dir.join(name);
                Log::File(StreamingFile::create(&path).map_err(|e| RunError::output(&path, e))?)
            }
            (Target::Memory, _) => Log::Memory(String::new()),
            _ => Log::Discard,
        })
    }

    fn push(&mut self, text: &str) -> Result<(), RunError> {
        match self {
            Log::Memory(s) => s.push_str(text),
            Log::File(f) => f
                .write(text.as_bytes())
                .map_err(|e| RunError::output(f.dest(), e))?,
            Log::Discard => {}
        }
        Ok(())
    }

    /// The text when kept in memory; a file written out (flushed) into `files`, to be
    /// synced and renamed into place by [`Pending::commit`].
    fn close(self, files: &mut Vec<StreamingFile>) -> Result<String, RunError> {
        match self {
            Log::Memory(s) => Ok(s),
            Log::File(mut f) => {
                f.flush().map_err(|e| RunError::output(f.dest(), e))?;
                files.push(f);
                Ok(String::new())
            }
            Log::Discard => Ok(String::new()),
        }
    }
}

/// A finished run's files on disk, written out under their temporary names (in the
/// contract's order), not yet synced and renamed into place.
pub(super) struct Pending(Vec<StreamingFile>);

impl Pending {
    /// Syncs each file and renames it into place, in order; the first that fails stops
    /// the commit (the later ones' temporaries are removed, none reaches its name).
    pub fn commit(self) -> Result<(), RunError> {
        for f in self.0 {
            let dest = f.dest().to_path_buf();
            f.commit().map_err(|e| RunError::output(&dest, e))?;
        }
        Ok(())
    }
}

/// The logs of one run: `frames.csv` (hashed as it goes), `detections.csv`, `gt.tum`,
/// `est.tum`.
pub(super) struct Logs {
    /// The run directory, when streaming to disk.
    pub dir: Option<PathBuf>,
    frames: Log,
    detections: Log,
    gt: Log,
    est: Log,
    digest: Hasher,
}

/// A finished run's logs: the texts when kept in memory (empty otherwise) and the digest
/// of `frames.csv`.
pub(super) struct Committed {
    pub frames_csv: String,
    pub detections_csv: String,
    pub gt_tum: String,
    pub est_tum: String,
    pub digest: String,
}

impl Logs {
    /// The logs of run directory `dir` (`None` unless streaming to disk), headers
    /// written.
    pub fn open(target: Target<'_>, dir: Option<PathBuf>) -> Result<Logs, RunError> {
        let d = dir.as_deref();
        let mut logs = Logs {
            frames: Log::open(target, d, "frames.csv")?,
            detections: Log::open(target, d, "detections.csv")?,
            gt: Log::open(target, d, "gt.tum")?,
            est: Log::open(target, d, "est.tum")?,
            digest: Hasher::new(),
            dir,
        };
        logs.frames(&format!("{FRAMES_HEADER}\n"))?;
        logs.detections(&format!("{DETECTIONS_HEADER}\n"))?;
        Ok(logs)
    }

    /// The spill for the run's per-frame errors: a file in the run directory when
    /// streaming (removed when done), in memory when the logs are, else a temporary
    /// file.
    pub fn spill(&self, target: Target<'_>) -> Result<Spill, RunError> {
        match (target, &self.dir) {
            (Target::Disk(_), Some(dir)) => {
                Spill::file_in(dir).map_err(|e| RunError::output(&dir.join(".errors.f64"), e))
            }
            (Target::Memory, _) => Ok(Spill::memory()),
            _ => Ok(Spill::temp()),
        }
    }

    /// Appends to `frames.csv`.
    pub fn frames(&mut self, text: &str) -> Result<(), RunError> {
        self.digest.update(text.as_bytes());
        self.frames.push(text)
    }

    /// Appends to `detections.csv`.
    pub fn detections(&mut self, text: &str) -> Result<(), RunError> {
        self.detections.push(text)
    }

    /// Appends to `gt.tum` and `est.tum`.
    pub fn tum(&mut self, gt: &str, est: &str) -> Result<(), RunError> {
        self.gt.push(gt)?;
        self.est.push(est)
    }

    /// Ends the logs: the texts when kept in memory, and the files written out, to be
    /// renamed into place (in the contract's order: `frames.csv`, `detections.csv`,
    /// `gt.tum`, `est.tum`) by [`Pending::commit`].
    pub fn close(self) -> Result<(Committed, Pending), RunError> {
        let mut files = Vec::with_capacity(4);
        let committed = Committed {
            frames_csv: self.frames.close(&mut files)?,
            detections_csv: self.detections.close(&mut files)?,
            gt_tum: self.gt.close(&mut files)?,
            est_tum: self.est.close(&mut files)?,
            digest: self.digest.hex(),
        };
        Ok((committed, Pending(files)))
    }
}
