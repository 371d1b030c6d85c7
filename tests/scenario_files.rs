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
    // the default suite runs every file × several localizers × 3 seeds in ≤ 60 s (it
    // took 22.5 s for 17 850 frames on a quiet machine; this bound keeps room for that)
    assert!(total_frames <= 21_000, "suite has {total_frames} frames");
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
        "kidnap-spl-2008",
        "penalty-spl-2020",
    ] {
        assert!(
            names.iter().any(|n| n == required),
            "missing scenarios/{required}.toml"
        );
    }
}

/// Issue 11: the suite is a set of scenario families. Every file varies its start pose
/// per seed, and the start headings the main job's seeds (1..=3) and `check`'s draw are
/// not on the 45° lattice that the suite's written poses sit on: no more than half
/// the runs may start within 2° of a multiple of 45°, so no localizer can be tuned to
/// that lattice. Every kidnap target that is written as a pose is jittered too.
#[test]
fn every_suite_file_is_a_family_off_the_45_degree_lattice() {
    let mut runs = 0;
    let mut on_lattice = 0;
    for f in &toml_files("scenarios") {
        let mut starts = std::collections::BTreeSet::new();
        let s = load(f).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            s.vary.start_radius_m > 0.0 && s.vary.start_theta_deg[1] > s.vary.start_theta_deg[0],
            "{}: [vary] must vary the start position and heading",
            f.display()
        );
        let kidnaps_written = std::fs::read_to_string(f)
            .unwrap()
            .contains("kind = \"kidnap\"\nto = {");
        if kidnaps_written {
            assert!(
                s.vary.kidnap_radius_m > 0.0
                    && s.vary.kidnap_theta_deg[1] > s.vary.kidnap_theta_deg[0],
                "{}: written kidnap targets must be jittered",
                f.display()
            );
        }
        for seed in 1..=10 {
            let drawn = s
                .for_seed(seed, fieldsim::boundary::world_root(seed))
                .unwrap_or_else(|e| panic!("{}: seed {seed}: {e}", f.display()));
            let deg = drawn.world.start.theta.to_degrees();
            let off = (deg - 45.0 * (deg / 45.0).round()).abs();
            runs += 1;
            if off <= 2.0 {
                on_lattice += 1;
            }
            starts.insert(format!(
                "{:.6} {:.6}",
                drawn.world.start.x, drawn.world.start.y
            ));
        }
        // every seed starts somewhere else (files with one written start draw alike:
        // the draws depend on the seed and the written values only)
        assert_eq!(
            starts.len(),
            10,
            "{}: two seeds drew one start",
            f.display()
        );
    }
    eprintln!("{on_lattice} of {runs} runs start within 2 deg of a multiple of 45 deg");
    assert!(
        2 * on_lattice <= runs,
        "{on_lattice} of {runs} runs start within 2 deg of a multiple of 45 deg"
    );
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
