//! The progress bar of batches on stderr.

use super::batch::RunRecord;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// second of wall time, time left. Drawn only when stderr is a terminal (indicatif hides
/// itself otherwise), so it never reaches a log, a pipe or an output file.
pub struct Progress {
    bar: indicatif::ProgressBar,
    frames: AtomicU64,
    start: Instant,
}

impl Progress {
    /// A bar for `total` runs; `0` lets each [`run_batch_with`](super::run_batch_with) add its own runs.
    pub fn stderr(total: u64) -> Progress {
        Self::with_bar(indicatif::ProgressBar::new(total))
    }

    /// A bar that draws nothing (for library callers and tests).
    pub fn hidden() -> Progress {
        Self::with_bar(indicatif::ProgressBar::hidden())
    }

    fn with_bar(bar: indicatif::ProgressBar) -> Progress {
        if !bar.is_hidden() {
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:30} {pos}/{len} runs  {msg}  {elapsed} elapsed, {eta} left",
                )
                .expect("a valid template"),
            );
            bar.enable_steady_tick(Duration::from_millis(500));
        }
        Progress {
            bar,
            frames: AtomicU64::new(0),
            start: Instant::now(),
        }
    }

    /// Whether nothing is drawn (stderr is not a terminal).
    pub fn is_hidden(&self) -> bool {
        self.bar.is_hidden()
    }

    /// Runs done so far.
    pub fn done(&self) -> u64 {
        self.bar.position()
    }

    pub(crate) fn add_total(&self, runs: u64) {
        self.bar.inc_length(runs);
    }

    /// Counts finished runs and the localizer-frames they simulated.
    pub(crate) fn record(&self, records: &[RunRecord]) {
        let frames: u64 = records
            .iter()
            .filter(|r| !r.reused)
            .filter_map(|r| r.result.as_ref().ok().map(|s| s.frames))
            .sum();
        let all = self.frames.fetch_add(frames, Ordering::Relaxed) + frames;
        let wall = self.start.elapsed().as_secs_f64().max(1e-9);
        self.bar
            .set_message(format!("{:.0} frames/s", all as f64 / wall));
        self.bar.inc(records.len() as u64);
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
