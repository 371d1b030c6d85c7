//! The commands' standard streams. Results go to stdout through [`print()`]: a closed pipe
//! (`fieldsim list | head -1`, or a reader that has gone) ends printing quietly (every
//! later print is skipped and the command goes on to exit 0, as ripgrep does), while any
//! other failure (`> /dev/full`: no space left) is an error, status 1. Commands write their
//! files before they print, so a closed or full stdout never costs a file. Notes and
//! errors go to stderr through [`say`], which never fails.

use anyhow::{Context as _, Result};
use std::io::Write as _;
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once a print found stdout closed.
static STDOUT_CLOSED: AtomicBool = AtomicBool::new(false);

/// Writes `text` to stdout and flushes it. A closed pipe is not an error: `Ok`, and
/// nothing more is printed; any other write error is.
pub fn print(text: &str) -> Result<()> {
    print_to(&mut std::io::stdout().lock(), text, &STDOUT_CLOSED)
}

/// [`print()`] to any writer, with its own closed flag (for tests).
pub fn print_to(out: &mut dyn std::io::Write, text: &str, closed: &AtomicBool) -> Result<()> {
    if closed.load(Ordering::Relaxed) {
        return Ok(());
    }
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
            closed.store(true, Ordering::Relaxed);
            Ok(())
        }
        Err(e) => Err(e).context("writing to stdout"),
    }
}

/// Writes a line to stderr, ignoring failure (a closed stderr must not stop a batch).
pub fn say(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{line}");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A writer that fails every write with `kind`.
    struct Failing(std::io::ErrorKind, usize);

    impl std::io::Write for Failing {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            self.1 += 1;
            Err(self.0.into())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn a_closed_pipe_ends_printing_quietly_and_anything_else_is_an_error() {
        let closed = AtomicBool::new(false);
        let mut pipe = Failing(std::io::ErrorKind::BrokenPipe, 0);
        assert!(print_to(&mut pipe, "a", &closed).is_ok());
        assert!(print_to(&mut pipe, "b", &closed).is_ok());
        assert_eq!(pipe.1, 1, "nothing is tried after the pipe closed");
        let closed = AtomicBool::new(false);
        let mut full = Failing(std::io::ErrorKind::StorageFull, 0);
        let e = print_to(&mut full, "a", &closed).unwrap_err();
        assert!(format!("{e:#}").starts_with("writing to stdout: "), "{e:#}");
        let mut v = Vec::new();
        print_to(&mut v, "text", &AtomicBool::new(false)).unwrap();
        assert_eq!(v, b"text");
    }
}
