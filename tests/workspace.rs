//! Workspace-wide rules that no single crate's tests can see: every crate of the workspace
//! forbids unsafe code at its root (`#![forbid(unsafe_code)]` in its `lib.rs` and
//! `main.rs`), so a new crate cannot quietly opt out, and no source file allows it back
//! (`forbid` already refuses an inner `allow`; the scan says where someone tried). Run-time
//! SIMD dispatch (vision's colour kernels) goes through `pulp`'s feature tokens instead.

use std::path::Path;

/// The crate roots of every workspace member (from the root `Cargo.toml`), and the root
/// package's binary.
fn crate_roots() -> Vec<std::path::PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let manifest: toml::Table = std::fs::read_to_string(root.join("Cargo.toml"))
        .unwrap()
        .parse()
        .unwrap();
    let members = manifest["workspace"]["members"].as_array().unwrap();
    let mut dirs: Vec<_> = members
        .iter()
        .map(|m| root.join(m.as_str().unwrap()))
        .collect();
    dirs.push(root.to_path_buf());
    let mut roots = Vec::new();
    for d in dirs {
        for f in ["src/lib.rs", "src/main.rs"] {
            let p = d.join(f);
            if p.is_file() {
                roots.push(p);
            }
        }
    }
    roots
}

fn has_line(p: &Path, line: &str) -> bool {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .any(|l| l.trim() == line)
}

/// Every `.rs` file under `dir`.
fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn every_crate_of_the_workspace_forbids_unsafe_code_without_exception() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let roots = crate_roots();
    assert!(roots.len() >= 8, "{roots:?}");
    let lacking: Vec<String> = roots
        .iter()
        .filter(|p| !has_line(p, "#![forbid(unsafe_code)]"))
        .map(|p| p.display().to_string())
        .collect();
    assert!(
        lacking.is_empty(),
        "no #![forbid(unsafe_code)] in {lacking:?}"
    );
    // no `allow(unsafe_code)` in any crate's src/ (outside comments)
    let mut allows = Vec::new();
    for r in &roots {
        let mut files = Vec::new();
        rust_files(r.parent().unwrap(), &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            for (i, l) in text.lines().enumerate() {
                if l.contains("allow(unsafe_code)") && !l.trim_start().starts_with("//") {
                    allows.push(format!(
                        "{}:{}",
                        f.strip_prefix(root).unwrap().display(),
                        i + 1
                    ));
                }
            }
        }
    }
    allows.sort();
    allows.dedup();
    assert!(allows.is_empty(), "allow(unsafe_code) at {allows:?}");
}
