//! The one SHA-256 helper: lower-case hex digests of bytes, of a reader (streamed, so a
//! large file never sits in memory whole), and of text written piece by piece
//! ([`Hasher`], an [`std::io::Write`]). Run digests, configuration hashes, the build id
//! and scenario file hashes all go through it.

use sha2::{Digest as _, Sha256};
use std::io::Read;

/// A SHA-256 being computed; [`Hasher::hex`] ends it.
#[derive(Clone, Default)]
pub struct Hasher(Sha256);

impl Hasher {
    /// An empty hash.
    pub fn new() -> Hasher {
        Hasher(Sha256::new())
    }

    /// Adds bytes.
    pub fn update(&mut self, bytes: &[u8]) {
        self.0.update(bytes);
    }

    /// The digest of everything added, in lower-case hex (64 digits).
    pub fn hex(self) -> String {
        to_hex(&self.0.finalize())
    }
}

impl std::io::Write for Hasher {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.update(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

fn to_hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(2 * bytes.len());
    for b in bytes {
        s.push(DIGITS[usize::from(b >> 4)] as char);
        s.push(DIGITS[usize::from(b & 0xf)] as char);
    }
    s
}

/// The lower-case hex SHA-256 of `bytes`.
pub fn hex(bytes: &[u8]) -> String {
    to_hex(&Sha256::digest(bytes))
}

/// The lower-case hex SHA-256 of everything `r` yields, read in 64 KiB chunks.
pub fn hex_of_reader(mut r: impl Read) -> std::io::Result<String> {
    let mut h = Hasher::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = r.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.hex())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write as _;

    #[test]
    fn digests_match_the_published_test_vectors_whichever_way_the_bytes_come() {
        // FIPS 180-2 examples
        let abc = "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad";
        assert_eq!(hex(b"abc"), abc);
        assert_eq!(
            hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        let mut h = Hasher::new();
        write!(h, "a").unwrap();
        h.update(b"bc");
        assert_eq!(h.hex(), abc);
        assert_eq!(hex_of_reader(&b"abc"[..]).unwrap(), abc);
        // more than one read chunk
        let big = vec![7u8; 200_000];
        assert_eq!(hex_of_reader(&big[..]).unwrap(), hex(&big));
    }
}
