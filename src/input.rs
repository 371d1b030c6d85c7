//! Reading the files a user names (scenario files, baselines, digest files): regular files
//! only (a symlink to one is fine), at most [`MAX_INPUT_BYTES`]. A device (`/dev/zero`), a
//! FIFO (which would block the read forever) or a directory is refused before it is
//! opened, and the read itself stops one byte past the limit, so no input makes fieldsim
//! read without bound.

use std::io::Read as _;
use std::path::Path;

/// The largest input file read, bytes (1 MiB; the suite's scenario files are 1–3 KiB).
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// Why a named file was not read: the message says what is there and what is allowed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReadError {
    /// Nothing at the path.
    #[error("no such file")]
    NotFound,
    /// A directory.
    #[error("is a directory: expected a file")]
    Directory,
    /// A device, FIFO or socket.
    #[error("is {0}, not a regular file: only regular files are read")]
    NotRegular(&'static str),
    /// Over the size limit.
    #[error("is larger than {max} bytes (1 MiB), the most fieldsim reads from one file")]
    TooLarge {
        /// The limit.
        max: u64,
    },
    /// Any other I/O error.
    #[error("cannot read the file: {0}")]
    Io(String),
}

/// The bytes of `path`, a regular file of at most `max` bytes.
pub fn read_regular(path: &Path, max: u64) -> Result<Vec<u8>, ReadError> {
    let io = |e: std::io::Error| match e.kind() {
        std::io::ErrorKind::NotFound => ReadError::NotFound,
        _ => ReadError::Io(e.to_string()),
    };
    let check = |m: &std::fs::Metadata| {
        let t = m.file_type();
        if t.is_dir() {
            Err(ReadError::Directory)
        } else if !t.is_file() {
            Err(ReadError::NotRegular(crate::output::kind_of(&t)))
        } else if m.len() > max {
            Err(ReadError::TooLarge { max })
        } else {
            Ok(())
        }
    };
    // before opening: opening a FIFO would block until someone writes to it
    check(&std::fs::metadata(path).map_err(io)?)?;
    let f = std::fs::File::open(path).map_err(io)?;
    // and what was opened (the path may have changed in between)
    check(&f.metadata().map_err(io)?)?;
    let mut bytes = Vec::new();
    f.take(max + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > max {
        return Err(ReadError::TooLarge { max });
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_regular_files_up_to_the_limit_are_read() {
        let d = std::env::temp_dir().join(format!("fieldsim-input-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        let f = d.join("a.toml");
        std::fs::write(&f, b"0123456789").unwrap();
        assert_eq!(read_regular(&f, 10).unwrap(), b"0123456789");
        assert_eq!(read_regular(&f, 9), Err(ReadError::TooLarge { max: 9 }));
        assert_eq!(read_regular(&d, 10), Err(ReadError::Directory));
        assert_eq!(read_regular(&d.join("no"), 10), Err(ReadError::NotFound));
        #[cfg(unix)]
        {
            let link = d.join("link.toml");
            std::os::unix::fs::symlink(&f, &link).unwrap();
            assert_eq!(read_regular(&link, 10).unwrap(), b"0123456789");
            if Path::new("/dev/zero").exists() {
                assert_eq!(
                    read_regular(Path::new("/dev/zero"), MAX_INPUT_BYTES),
                    Err(ReadError::NotRegular("a character device"))
                );
            }
        }
        std::fs::remove_dir_all(&d).unwrap();
    }
}
