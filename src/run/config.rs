//! What identifies a run's configuration: the executable's build id and the
//! configuration hash that a resumed batch compares with a stored `summary.json` to
//! decide whether the run is still valid.

use crate::scenario::{Scenario, component_params};
use field::Params;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Identity of the running executable, computed once per process: the linker's GNU
/// build id (`gnu-build-id:` and its hex) where the executable is an ELF file that carries
/// one (the default of the usual Linux toolchains: a hash the linker computes over the
/// whole output, so any change of code or data changes it), else the SHA-256 of the
/// executable's bytes, else "unknown". Part of [`config_hash`], so that a resumed
/// `compare` never reuses a summary made by other code (during development the version
/// does not change with every edit).
///
/// Reading the note costs a few kilobytes of I/O; hashing the whole executable (tens of
/// megabytes with line tables) was about a third of a short run's CPU.
pub fn build_id() -> &'static str {
    static ID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    ID.get_or_init(|| {
        let Ok(path) = std::env::current_exe() else {
            return "unknown".to_string();
        };
        if let Some(id) = std::fs::File::open(&path)
            .ok()
            .and_then(|mut f| gnu_build_id(&mut f))
        {
            return format!("gnu-build-id:{}", hex(&id));
        }
        // streamed: reading the whole executable (tens of MB) at once would set the
        // process's peak memory for the rest of a batch
        std::fs::File::open(&path)
            .and_then(crate::sha256::hex_of_reader)
            .unwrap_or_else(|_| "unknown".to_string())
    })
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

/// The largest note segment [`gnu_build_id`] reads (real ones are tens of bytes).
const MAX_NOTE_SEGMENT: u64 = 1 << 16;

/// The descriptor of the `NT_GNU_BUILD_ID` note (owner "GNU", type 3) of an ELF file
/// (32 or 64 bit, either byte order), found through the program headers' `PT_NOTE`
/// segments; `None` for anything else (not ELF, no such note, truncated, an empty id).
pub(crate) fn gnu_build_id(f: &mut (impl std::io::Read + std::io::Seek)) -> Option<Vec<u8>> {
    use std::io::SeekFrom;
    let mut ident = [0u8; 64];
    f.read_exact(&mut ident[..52]).ok()?;
    if ident[..4] != *b"\x7fELF" {
        return None;
    }
    let wide = match ident[4] {
        1 => false,
        2 => true,
        _ => return None,
    };
    let le = match ident[5] {
        1 => true,
        2 => false,
        _ => return None,
    };
    if wide {
        f.read_exact(&mut ident[52..64]).ok()?;
    }
    let u16_at = |b: &[u8], i: usize| -> Option<u64> {
        let a: [u8; 2] = b.get(i..i + 2)?.try_into().ok()?;
        Some(u64::from(if le {
            u16::from_le_bytes(a)
        } else {
            u16::from_be_bytes(a)
        }))
    };
    let u32_at = |b: &[u8], i: usize| -> Option<u64> {
        let a: [u8; 4] = b.get(i..i + 4)?.try_into().ok()?;
        Some(u64::from(if le {
            u32::from_le_bytes(a)
        } else {
            u32::from_be_bytes(a)
        }))
    };
    let u64_at = |b: &[u8], i: usize| -> Option<u64> {
        let a: [u8; 8] = b.get(i..i + 8)?.try_into().ok()?;
        Some(if le {
            u64::from_le_bytes(a)
        } else {
            u64::from_be_bytes(a)
        })
    };
    let word_at = |b: &[u8], i: usize| if wide { u64_at(b, i) } else { u32_at(b, i) };
    // ELF header: e_phoff, e_phentsize, e_phnum
    let (phoff, phentsize, phnum) = if wide {
        (
            u64_at(&ident, 0x20)?,
            u16_at(&ident, 0x36)?,
            u16_at(&ident, 0x38)?,
        )
    } else {
        (
            u32_at(&ident, 0x1c)?,
            u16_at(&ident, 0x2a)?,
            u16_at(&ident, 0x2c)?,
        )
    };
    // program header: p_type at 0; p_offset, p_filesz, p_align by class
    let (off_at, size_at, align_at, min_ent) = if wide {
        (0x08, 0x20, 0x30, 0x38)
    } else {
        (0x04, 0x10, 0x1c, 0x20)
    };
    if phentsize < min_ent || phnum == 0 {
        return None;
    }
    let mut table = vec![0u8; usize::try_from(phentsize.checked_mul(phnum)?).ok()?];
    f.seek(SeekFrom::Start(phoff)).ok()?;
    f.read_exact(&mut table).ok()?;
    const PT_NOTE: u64 = 4;
    const NT_GNU_BUILD_ID: u64 = 3;
    for ph in table.chunks_exact(usize::try_from(phentsize).ok()?) {
        if u32_at(ph, 0)? != PT_NOTE {
            continue;
        }
        let (offset, size) = (word_at(ph, off_at)?, word_at(ph, size_at)?);
        if size > MAX_NOTE_SEGMENT {
            continue;
        }
        let align = if word_at(ph, align_at)? == 8 { 8 } else { 4 };
        let mut notes = vec![0u8; usize::try_from(size).ok()?];
        f.seek(SeekFrom::Start(offset)).ok()?;
        f.read_exact(&mut notes).ok()?;
        // notes: namesz, descsz, type, then the name; the descriptor and the next note
        // start at the next multiple of `align` (from the segment's start)
        let pad = |n: usize| n.div_ceil(align) * align;
        let mut at = 0usize;
        while at + 12 <= notes.len() {
            let namesz = usize::try_from(u32_at(&notes, at)?).ok()?;
            let descsz = usize::try_from(u32_at(&notes, at + 4)?).ok()?;
            let kind = u32_at(&notes, at + 8)?;
            let name = notes.get(at + 12..at + 12 + namesz)?;
            let desc_at = pad(at + 12 + namesz);
            let desc = notes.get(desc_at..desc_at.checked_add(descsz)?)?;
            if kind == NT_GNU_BUILD_ID && name == b"GNU\0" && !desc.is_empty() {
                return Some(desc.to_vec());
            }
            at = pad(desc_at + descsz);
        }
    }
    None
}

/// Hash of a run's configuration: what `compare` compares to decide whether a stored
/// summary is still valid.
pub fn config_hash(
    scenario: &Scenario,
    detector: &str,
    detector_params: &Params,
    localizer: &str,
    params: &Params,
    seed: u64,
) -> String {
    let mut text = format!(
        "fieldsim {}\nbuild {}\nscenario {}\ndetector {detector}\nlocalizer {localizer}\nseed {seed}\n",
        env!("CARGO_PKG_VERSION"),
        build_id(),
        scenario.file_sha256
    );
    for (k, v) in params.iter() {
        let _ = writeln!(text, "param {k}={v}");
    }
    // an external component's program is part of its configuration
    for name in [detector, localizer] {
        if let Some(id) = crate::external::identity(name) {
            let _ = writeln!(text, "program {name} {id}");
        }
    }
    for (k, v) in detector_params.iter() {
        let _ = writeln!(text, "detector-param {k}={v}");
    }
    crate::sha256::hex(text.as_bytes())
}

/// The [`config_hash`] of one localizer's run of a request: with the parameters the run
/// would give it (the scenario's table, then the command line's).
pub fn run_config_hash(
    scenario: &Scenario,
    detector: &str,
    localizer: &str,
    overrides: &BTreeMap<String, Params>,
    seed: u64,
) -> String {
    let params = component_params(&scenario.localizer_params, localizer, overrides);
    let detector_params = crate::detector::params_for(detector, scenario, overrides);
    config_hash(
        scenario,
        detector,
        &detector_params,
        localizer,
        &params,
        seed,
    )
}

#[cfg(test)]
mod tests {
    use super::gnu_build_id;
    use std::io::Cursor;

    /// A minimal ELF image: header, one `PT_NOTE` program header, and the notes
    /// (an "ABI tag" note first, then the build id), in either class and byte order.
    fn elf(wide: bool, le: bool, id: &[u8], align: usize) -> Vec<u8> {
        let put = |v: &mut Vec<u8>, at: usize, x: u64, n: usize| {
            let b = if le { x.to_le_bytes() } else { x.to_be_bytes() };
            let b = if le { &b[..n] } else { &b[8 - n..] };
            v[at..at + n].copy_from_slice(b);
        };
        let (eh, ph) = if wide { (64, 56) } else { (52, 32) };
        let mut notes = Vec::new();
        let note = |notes: &mut Vec<u8>, name: &[u8], kind: u64, desc: &[u8]| {
            let mut h = vec![0u8; 12];
            put(&mut h, 0, name.len() as u64, 4);
            put(&mut h, 4, desc.len() as u64, 4);
            put(&mut h, 8, kind, 4);
            notes.extend(h);
            notes.extend(name);
            notes.resize(notes.len().div_ceil(align) * align, 0);
            notes.extend(desc);
            notes.resize(notes.len().div_ceil(align) * align, 0);
        };
        note(
            &mut notes,
            b"GNU\0",
            1,
            &[0, 0, 0, 0, 3, 0, 0, 0, 2, 0, 0, 0],
        );
        note(&mut notes, b"GNU\0", 3, id);
        let mut v = vec![0u8; eh + ph];
        v[..4].copy_from_slice(b"\x7fELF");
        v[4] = if wide { 2 } else { 1 };
        v[5] = if le { 1 } else { 2 };
        let off = (eh + ph) as u64;
        if wide {
            put(&mut v, 0x20, eh as u64, 8);
            put(&mut v, 0x36, ph as u64, 2);
            put(&mut v, 0x38, 1, 2);
            put(&mut v, eh, 4, 4);
            put(&mut v, eh + 0x08, off, 8);
            put(&mut v, eh + 0x20, notes.len() as u64, 8);
            put(&mut v, eh + 0x30, align as u64, 8);
        } else {
            put(&mut v, 0x1c, eh as u64, 4);
            put(&mut v, 0x2a, ph as u64, 2);
            put(&mut v, 0x2c, 1, 2);
            put(&mut v, eh, 4, 4);
            put(&mut v, eh + 0x04, off, 4);
            put(&mut v, eh + 0x10, notes.len() as u64, 4);
            put(&mut v, eh + 0x1c, align as u64, 4);
        }
        v.extend(notes);
        v
    }

    #[test]
    fn reads_the_build_id_note_of_every_class_and_byte_order() {
        let id: Vec<u8> = (1..=20).collect();
        for wide in [false, true] {
            for le in [false, true] {
                for align in [4, 8] {
                    let image = elf(wide, le, &id, align);
                    let got = gnu_build_id(&mut Cursor::new(&image));
                    assert_eq!(
                        got.as_deref(),
                        Some(&id[..]),
                        "wide {wide} le {le} align {align}"
                    );
                }
            }
        }
        // an odd-length id (lld's "fast" ids are 8 bytes, sha1 20, md5 16)
        let odd = [7u8, 8, 9];
        assert_eq!(
            gnu_build_id(&mut Cursor::new(elf(true, true, &odd, 4))).as_deref(),
            Some(&odd[..])
        );
    }

    #[test]
    fn anything_else_has_no_build_id() {
        let good = elf(true, true, &[1, 2, 3, 4], 4);
        // not ELF, truncated anywhere, an empty id
        assert_eq!(
            gnu_build_id(&mut Cursor::new(b"#!/bin/sh\n".to_vec())),
            None
        );
        for n in [0, 10, 52, 64, 100, good.len() - 1] {
            assert_eq!(
                gnu_build_id(&mut Cursor::new(&good[..n])),
                None,
                "{n} bytes"
            );
        }
        assert_eq!(
            gnu_build_id(&mut Cursor::new(elf(true, true, &[], 4))),
            None
        );
        let mut bad_class = good.clone();
        bad_class[4] = 9;
        assert_eq!(gnu_build_id(&mut Cursor::new(bad_class)), None);
    }

    /// Where the toolchain gives the executable a build id (the usual Linux linkers do),
    /// `build_id` is it; else the SHA-256 of the executable.
    #[test]
    fn the_running_executable_is_identified() {
        let id = super::build_id();
        let exe = std::env::current_exe().unwrap();
        match gnu_build_id(&mut std::fs::File::open(&exe).unwrap()) {
            Some(note) => assert_eq!(id, format!("gnu-build-id:{}", super::hex(&note))),
            None => assert_eq!(id.len(), 64, "{id}"),
        }
        assert_eq!(id, super::build_id(), "computed once");
    }
}
