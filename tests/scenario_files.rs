//! Scenario files on disk: every file of the suite in `scenarios/` loads (a broken suite
//! file would fail the default `compare` run), and every file in `tests/bad-scenarios/`
//! is refused with the error its `# expect:` header lines promise — each header line's
//! text must appear in the rendered error, which must also start with the file's path and,
//! when a header line is `:N:`, with `path:N: ` (the line the error must point at).
//! Add a bad example by dropping a file there; no code change needed.

use fieldsim::scenario::load;
use std::path::{Path, PathBuf};

fn toml_files(dir: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_suite_file_loads_with_poses_on_the_field_and_events_in_the_run() {
    let files = toml_files("scenarios");
    assert!(files.len() >= 10, "the suite has {} files", files.len());
    let mut total_frames = 0;
    for f in &files {
        let s = load(f).unwrap_or_else(|e| panic!("{e}"));
        assert!(!s.description.is_empty(), "{}: no description", f.display());
        assert!(
            s.world.frames > 0 && s.world.frames <= 1800,
            "{}: {} frames",
            f.display(),
            s.world.frames
        );
        assert!(s.world.events.iter().all(|e| e.frame < s.world.frames));
        total_frames += s.world.frames;
    }
    // the default suite runs every file × several localizers × 3 seeds in ≤ 60 s
    assert!(total_frames <= 18_000, "suite has {total_frames} frames");
}

#[test]
fn the_suite_covers_the_named_situations() {
    let names: Vec<String> = toml_files("scenarios")
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for required in [
        "nominal-four-legged-2007",
        "nominal-spl-2008",
        "nominal-spl-2020",
        "kidnap-one",
        "kidnap-two",
        "lighting-up",
        "lighting-down",
        "robots-before-goal",
        "blocked-by-robot",
        "fall",
    ] {
        assert!(
            names.iter().any(|n| n == required),
            "missing scenarios/{required}.toml"
        );
    }
}

#[test]
fn every_bad_example_fails_with_its_expected_error_on_its_line() {
    let files = toml_files("tests/bad-scenarios");
    assert!(files.len() >= 30, "the corpus has {} files", files.len());
    let mut failures = Vec::new();
    for f in &files {
        let text = std::fs::read(f).unwrap();
        let text = String::from_utf8_lossy(&text);
        let expected: Vec<&str> = text
            .lines()
            .map_while(|l| l.strip_prefix("# expect: "))
            .collect();
        if expected.is_empty() {
            failures.push(format!("{}: no `# expect: ` header line", f.display()));
            continue;
        }
        let error = match load(f) {
            Ok(_) => {
                failures.push(format!("{} loaded but should fail", f.display()));
                continue;
            }
            Err(e) => e.to_string(),
        };
        let path = f.display().to_string();
        if !error.starts_with(&path) {
            failures.push(format!(
                "{}: does not start with the path:\n{error}",
                f.display()
            ));
        }
        // the line: an expect line `:N:` pins it (`# expect: no line` for errors about
        // something the file lacks, which has no line to point at)
        let line = expected.iter().find_map(|e| {
            let n = e.strip_prefix(':')?.split(':').next()?;
            n.parse::<usize>().ok()
        });
        match line {
            Some(n) if !error.starts_with(&format!("{path}:{n}: ")) => {
                failures.push(format!("{}: expected line {n} in:\n{error}", f.display()))
            }
            Some(_) => {}
            None if expected.contains(&"no line") => {
                if error.starts_with(&format!("{path}:"))
                    && !error.starts_with(&format!("{path}: "))
                {
                    failures.push(format!("{}: expected no line in:\n{error}", f.display()));
                }
            }
            None => failures.push(format!(
                "{}: no `# expect: :N:` line (or `# expect: no line`)",
                f.display()
            )),
        }
        for e in expected {
            if e != "no line" && !error.contains(e.trim_end()) {
                failures.push(format!("{}: expected `{e}` in:\n{error}", f.display()));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}
