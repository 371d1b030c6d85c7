//! The run loop end to end: a panicking localizer of a shared-stream job fails only its
//! own run (issue 12 item 9).

mod common;

use field::{ParamError, Percepts, Pose2};
use fieldsim::run::{RunError, RunRequest, run};
use localization::{Estimate, Localizer, RobotSetup};
use std::collections::BTreeMap;

/// Frame at which [`Panicky`] panics.
const PANIC_AT: u64 = 5;

/// Dead reckoning that panics in its `update` of frame [`PANIC_AT`].
struct Panicky {
    pose: Pose2,
    frame: u64,
}

impl Panicky {
    fn build(setup: &RobotSetup<'_>) -> Result<Box<dyn Localizer>, ParamError> {
        Ok(Box::new(Panicky {
            pose: setup.start_or_centre(),
            frame: 0,
        }))
    }
}

impl Localizer for Panicky {
    fn name(&self) -> &'static str {
        "panicky"
    }

    fn predict(&mut self, odometry: &Pose2) {
        self.pose = self.pose.compose(odometry);
    }

    fn update(&mut self, _: &Percepts) {
        if self.frame == PANIC_AT {
            panic!("panicky gives up at its frame {PANIC_AT}");
        }
        self.frame += 1;
    }

    fn estimate(&self) -> Estimate {
        Estimate {
            pose: self.pose,
            covariance: [[0.0; 3]; 3],
            confidence: 1.0,
        }
    }
}

fn register() {
    fieldsim::external::register_localizer("panicky", Panicky::build).unwrap();
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn a_panicking_localizer_fails_alone_and_its_siblings_complete() {
    register();
    let d = common::scratch("runloop", "panic-run");
    let path = common::short_scenario(&d, "shared", "scripted", 1.0);
    let sc = [fieldsim::scenario::load(&path).unwrap_or_else(|e| panic!("{e}"))];
    let localizers = strings(&["odometry", "panicky", "ekf"]);
    let overrides = BTreeMap::new();
    let results = run(&RunRequest {
        scenario: &sc[0],
        detector: "oracle",
        localizers: &localizers,
        seed: 3,
        overrides: &overrides,
    });
    let names: Vec<&str> = results.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["odometry", "panicky", "ekf"]);
    for (name, r) in &results {
        match (name.as_str(), r) {
            ("panicky", Err(e)) => {
                assert!(matches!(e, RunError::Panicked { .. }), "{e:?}");
                assert_eq!(
                    e.to_string(),
                    format!(
                        "localizer `panicky` panicked at frame {PANIC_AT}: panicky gives up at its frame {PANIC_AT}"
                    )
                );
            }
            ("panicky", Ok(_)) => panic!("panicky cannot have completed"),
            (_, Err(e)) => panic!("{name} failed for panicky's panic: {e}"),
            (_, Ok(o)) => {
                // every frame of the 3 s scenario, none cut short
                assert_eq!(o.summary.frames, sc[0].world.frames, "{name}");
                assert_eq!(
                    o.frames_csv.lines().count() as u64,
                    sc[0].world.frames + 1,
                    "{name}"
                );
            }
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_batch_writes_the_siblings_of_a_panicking_localizer_and_its_own_message() {
    use clap::Parser as _;
    register();
    let d = common::scratch("runloop", "panic-batch");
    let path = common::short_scenario(&d, "shared", "scripted", 1.0);
    let out = d.join("out");
    let cli = fieldsim::cli::Cli::try_parse_from([
        "fieldsim",
        "compare",
        path.to_str().unwrap(),
        "-d",
        "oracle",
        "-l",
        "odometry",
        "-l",
        "panicky",
        "-l",
        "ekf",
        "--seeds",
        "2",
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let exit = fieldsim::cli::dispatch(cli, &fieldsim::compare::Simulator).unwrap();
    assert_eq!(exit, fieldsim::cli::Exit::Failed);
    for seed in [1, 2] {
        for l in ["odometry", "ekf"] {
            let run = out.join(format!("shared/oracle/{l}/seed-{seed}"));
            for f in [
                "summary.json",
                "frames.csv",
                "detections.csv",
                "gt.tum",
                "est.tum",
            ] {
                assert!(run.join(f).is_file(), "{} missing", run.join(f).display());
            }
            assert!(!run.join("error.txt").exists());
        }
        let run = out.join(format!("shared/oracle/panicky/seed-{seed}"));
        assert!(!run.join("summary.json").exists());
        let msg = std::fs::read_to_string(run.join("error.txt")).unwrap();
        assert!(
            msg.starts_with(&format!("localizer `panicky` panicked at frame {PANIC_AT}")),
            "{msg}"
        );
    }
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(
        md.contains("- shared / oracle / panicky: localizer `panicky` panicked at frame 5"),
        "{md}"
    );
    assert_eq!(
        md.matches("panicked").count(),
        1,
        "panicky's row only: {md}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// The localizers of the hour: the soak's (docs/soak.md).
const HOUR_LOCALIZERS: [&str; 3] = ["odometry", "ekf", "mcl-restarts"];
/// The most the hour may take at its peak (issue 12 item 12), kB.
const HOUR_PEAK_KB: u64 = 40 * 1024;
/// Set in the child process of the hour: its output directory.
const HOUR_CHILD: &str = "FIELDSIM_TEST_HOUR_OUT";

/// `VmHWM` (peak resident memory) of this process, kB (Linux).
fn vm_hwm_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line["VmHWM:".len()..]
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()
}

/// The child's half of the hour: runs it into `out` the way `fieldsim run` does (the
/// logs streamed) and prints its peak memory.
fn hour_child(out: &std::path::Path) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/soak/one-hour.toml");
    let sc = fieldsim::scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(sc.world.frames, 108_000, "one hour at 30 Hz");
    let localizers = strings(&HOUR_LOCALIZERS);
    let overrides = BTreeMap::new();
    let results = fieldsim::run::run_into(
        &RunRequest {
            scenario: &sc,
            detector: "oracle",
            localizers: &localizers,
            seed: 1,
            overrides: &overrides,
        },
        Some(out),
    );
    for (name, r) in &results {
        let s = r.as_ref().unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.frames, 108_000, "{name}");
    }
    println!("child VmHWM kB: {}", vm_hwm_kb().expect("Linux /proc"));
}

#[test]
fn one_simulated_hour_with_three_localizers_streams_its_logs_within_40_mb() {
    if let Some(out) = std::env::var_os(HOUR_CHILD) {
        hour_child(std::path::Path::new(&out));
        return;
    }
    if !std::path::Path::new("/proc/self/status").exists() {
        eprintln!("SKIPPED: no /proc/self/status here, so the peak memory cannot be read");
        return;
    }
    // a fresh process, so that no other test's memory counts: this test binary again,
    // running only this test with the child's variable set
    let d = common::scratch("runloop", "hour");
    let out = d.join("out");
    let child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "one_simulated_hour_with_three_localizers_streams_its_logs_within_40_mb",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(HOUR_CHILD, &out)
        .output()
        .unwrap();
    common::ok(&child);
    let stdout = String::from_utf8_lossy(&child.stdout);
    let peak: u64 = stdout
        .lines()
        .find_map(|l| l.split("child VmHWM kB: ").nth(1))
        .unwrap_or_else(|| panic!("no peak in the child's output:\n{stdout}"))
        .trim()
        .parse()
        .unwrap();
    eprintln!(
        "one simulated hour, {HOUR_LOCALIZERS:?}, oracle: peak {:.1} MB",
        peak as f64 / 1024.0
    );
    assert!(
        peak <= HOUR_PEAK_KB,
        "the hour peaked at {peak} kB, more than {HOUR_PEAK_KB} kB"
    );
    // every run directory whole, its digest that of its frames.csv, nothing else left
    for l in HOUR_LOCALIZERS {
        let dir = out.join(format!("one-hour/oracle/{l}/seed-1"));
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "detections.csv",
                "est.tum",
                "frames.csv",
                "gt.tum",
                "summary.json"
            ],
            "{l}"
        );
        let summary: fieldsim::run::Summary =
            serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
        let frames = std::fs::File::open(dir.join("frames.csv")).unwrap();
        assert_eq!(
            fieldsim::sha256::hex_of_reader(frames).unwrap(),
            summary.digest,
            "{l}"
        );
        assert_eq!(summary.kidnaps.len(), 5, "{l}");
        let lines = |f: &str| {
            std::io::BufRead::lines(std::io::BufReader::new(
                std::fs::File::open(dir.join(f)).unwrap(),
            ))
            .count()
        };
        assert_eq!(lines("frames.csv"), 108_001, "{l}");
        assert_eq!(lines("gt.tum"), 108_000, "{l}");
        assert_eq!(lines("est.tum"), 108_000, "{l}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// `t_s` of frame `frame` in `frames.csv`.
fn t_of(frames_csv: &str, frame: usize) -> f64 {
    frames_csv
        .lines()
        .nth(frame + 1)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn a_kidnap_is_timed_at_its_event_not_one_frame_later_and_mirror_share_only_counts_on_symmetric_fields()
 {
    let d = common::scratch("runloop", "kidnap-time");
    let path = common::short_scenario(&d, "k", "scripted", 1.0);
    let sc = fieldsim::scenario::load(&path).unwrap_or_else(|e| panic!("{e}"));
    let localizers = strings(&["odometry"]);
    let overrides = BTreeMap::new();
    let run_one = |sc: &fieldsim::scenario::Scenario| {
        run(&RunRequest {
            scenario: sc,
            detector: "oracle",
            localizers: &localizers,
            seed: 1,
            overrides: &overrides,
        })
        .remove(0)
        .1
        .unwrap_or_else(|e| panic!("{e}"))
    };
    let o = run_one(&sc);
    // 30 Hz: the kidnap at 1.0 s fires at the start of frame 30, captured at 31/30 s
    let fired = o
        .frames_csv
        .lines()
        .skip(1)
        .position(|l| l.contains(",kidnap,"))
        .unwrap();
    assert_eq!(fired, 30);
    let k = &o.summary.kidnaps[0];
    assert_eq!(
        k.at_s,
        t_of(&o.frames_csv, 29),
        "the start of the kidnap's frame"
    );
    assert!((k.at_s - 1.0).abs() < 1e-9, "{}", k.at_s);
    assert!(k.at_s < t_of(&o.frames_csv, 30));
    assert!(
        !o.summary.symmetric_field,
        "the 2007 field has coloured goals"
    );
    // the same tour on the symmetric field
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("four-legged-2007", "spl-2020");
    let sym =
        fieldsim::scenario::load_str(&text, &d.join("s.toml")).unwrap_or_else(|e| panic!("{e}"));
    assert!(run_one(&sym).summary.symmetric_field);
    let _ = std::fs::remove_dir_all(&d);
}
