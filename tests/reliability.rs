//! Reliability of input handling: nothing a user types may crash fieldsim. End to end, every
//! file of the bad-scenario corpus, a directory and a missing file are refused by the
//! binary with exit status 2, a message starting with the path and nothing written; under
//! proptest (the CI stand-in for the cargo-fuzz targets in `fuzz/`), arbitrary bytes and
//! mutated valid scenarios load or fail with a located error, never a panic, and the
//! renderer draws any in-range pose and head angle. A batch interrupted with SIGINT leaves
//! whole files only, and a rerun completes it with the same comparison. Numeric guards:
//! every registered localizer, driven through its public API, keeps a finite estimate
//! without percepts, with percepts at range 0 (standing on a landmark), with contradictory
//! percepts and after huge odometry jumps.

mod common;

use camera::SensorControls;
use camera::{CameraModel, CameraPreset, Frame, HeadJoints};
use common::Scratch;
use field::{FieldMap, Pose2, RobotSpec};
use fieldsim::scenario::{load, load_str};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::SeedableRng;
use render::{FrameEffects, Renderer, Scene};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A fresh scratch directory for one test (removed when the test passes, see
/// [`Scratch`]).
fn scratch(name: &str) -> Scratch {
    common::scratch("reliability", name)
}

/// Runs `fieldsim run <scenario> --out <out>` and checks the bad-input contract: exit
/// status 2, no panic, the error message (after the `error: ` prefix) starts with the
/// scenario's path, and nothing was written to `out`. Returns the message, or what failed.
fn refused_by_the_binary(scenario: &Path, out: &Path) -> Result<String, String> {
    refused_naming(scenario, scenario, out)
}

/// [`refused_by_the_binary`] for an argument whose error names another path (a file in
/// the directory given).
fn refused_naming(arg: &Path, named: &Path, out: &Path) -> Result<String, String> {
    let scenario = arg;
    let o = Command::new(env!("CARGO_BIN_EXE_fieldsim"))
        .arg("run")
        .arg(scenario)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let what = scenario.display();
    if stderr.contains("panicked") {
        return Err(format!("{what}: panicked:\n{stderr}"));
    }
    if o.status.code() != Some(2) {
        return Err(format!("{what}: status {:?}, not 2:\n{stderr}", o.status));
    }
    let message = stderr.strip_prefix("error: ").unwrap_or(&stderr);
    if !message.starts_with(&named.display().to_string()) {
        return Err(format!(
            "{what}: the message does not start with the path:\n{stderr}"
        ));
    }
    let written: Vec<_> = match std::fs::read_dir(out) {
        Ok(entries) => entries.map(|e| e.unwrap().path()).collect(),
        Err(_) => Vec::new(),
    };
    if !written.is_empty() {
        return Err(format!("{what}: wrote {written:?}"));
    }
    Ok(message.to_string())
}

#[test]
fn every_bad_scenario_is_refused_by_the_binary_with_status_2_and_nothing_written() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad-scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 30, "the corpus has {} files", files.len());
    let work = scratch("corpus");
    let failures: Vec<String> = files
        .iter()
        .enumerate()
        .filter_map(|(i, f)| refused_by_the_binary(f, &work.join(format!("out-{i}"))).err())
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn a_directory_where_a_scenario_file_is_expected_is_refused_with_status_2() {
    // `run DIR` runs the directory's `*.toml` files: one of them is a directory
    let work = scratch("dir");
    let suite = work.join("suite");
    let as_file = suite.join("scenario.toml");
    std::fs::create_dir_all(&as_file).unwrap();
    let message = refused_naming(&suite, &as_file, &work.join("out")).unwrap();
    assert!(message.contains("is a directory"), "{message}");
    // and given directly
    let message = refused_by_the_binary(&as_file, &work.join("out")).unwrap();
    assert!(message.contains("no scenario files"), "{message}");
}

#[test]
fn a_directory_without_scenarios_is_refused_with_status_2() {
    let work = scratch("empty-dir");
    let empty = work.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let message = refused_by_the_binary(&empty, &work.join("out")).unwrap();
    assert!(message.contains("no scenario files"), "{message}");
}

#[test]
fn a_missing_scenario_file_is_refused_with_status_2() {
    let work = scratch("missing");
    let missing = work.join("no-such-scenario.toml");
    let message = refused_by_the_binary(&missing, &work.join("out")).unwrap();
    assert!(message.contains("no such file"), "{message}");
}

/// Runs the binary with `args`, killing it after 60 s (a read that blocks forever fails
/// the test instead of hanging it).
fn run_with_deadline(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_fieldsim"))
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > std::time::Duration::from_secs(60) {
            let _ = child.kill();
            panic!("{args:?} still running after 60 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

#[test]
fn scenario_paths_that_are_not_regular_files_or_too_large_are_refused_with_status_2() {
    let work = scratch("special-in");
    let fifo = work.join("fifo.toml");
    let mut specials: Vec<(PathBuf, &str)> = Vec::new();
    if Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|s| s.success())
    {
        specials.push((fifo, "FIFO"));
    }
    if Path::new("/dev/zero").exists() {
        specials.push((PathBuf::from("/dev/zero"), "character device"));
    }
    // one byte over the documented limit (1 MiB), made here rather than committed
    let big = work.join("big.toml");
    let mut text = VALID.to_string();
    text.push_str(&"#".repeat(fieldsim::input::MAX_INPUT_BYTES as usize + 1 - text.len()));
    std::fs::write(&big, text).unwrap();
    specials.push((big, "larger than 1048576 bytes"));
    for (p, what) in &specials {
        let out = work.join("out");
        for cmd in [
            vec![
                "run".as_ref(),
                p.as_os_str(),
                "--out".as_ref(),
                out.as_os_str(),
            ],
            vec![
                "report".as_ref(),
                work.as_os_str(),
                "--scenario".as_ref(),
                p.as_os_str(),
            ],
            vec!["check".as_ref(), "--baseline".as_ref(), p.as_os_str()],
        ] {
            let o = run_with_deadline(&cmd);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{cmd:?}: {err}");
            assert!(
                err.starts_with(&format!("error: {}: ", p.display())) && err.contains(what),
                "{cmd:?}: {err}"
            );
            assert!(!out.exists(), "{cmd:?} wrote {}", out.display());
        }
    }
}

/// A valid scenario touching every table, one `key = value` per line, so a mutation can
/// replace any single value or key. `load_str` accepts it unchanged (pinned below).
const VALID: &str = r#"description = "reliability: every table"
field = "spl-2008"
robot = "nao-v3"
duration_s = 4.0
frame_rate_hz = 30.0
substeps = 4
control = "scripted"
[start]
x_m = -1.0
y_m = 0.5
theta_deg = 30.0
[tour]
looping = true
waypoints = [ { x_m = 1.0, y_m = 0.5 }, { x_m = -1.0, y_m = -0.5, theta_deg = 90.0 } ]
[controller]
speed_mps = 0.2
reach_m = 0.1
[head]
pattern = "sweep"
yaw_amplitude_deg = 45.0
period_s = 3.0
pitch_deg = 10.0
[odometry]
sigma_x_per_m = 0.05
bias_theta_deg_per_s = 1.0
[lighting]
illuminance = 1.0
colour_temperature_k = 5000.0
gradient = 0.2
[sensor]
exposure_ms = 10.0
gain = 2.0
[ball]
x_m = 0.5
y_m = 0.0
rolling_decel_mps2 = 0.3
[oracle]
dropout = 0.1
max_range_m = 6.0
[field_overrides]
wall_distance_m = 0.5
[camera_overrides]
fps = 30.0
[localizer.mcl]
particles = 200
known_start = true
[detector.scanlines]
step = 4
[[others]]
start = { x_m = 2.0, y_m = -1.5, theta_deg = 180.0 }
speed_mps = 0.1
[[events]]
at_s = 1.0
kind = "kidnap"
to = { x_m = 1.0, y_m = -1.0, theta_deg = 45.0 }
[[events]]
at_s = 2.0
kind = "lighting"
illuminance = 0.5
ramp_s = 1.0
[[events]]
at_s = 3.0
kind = "blur"
px = 3.0
duration_s = 0.5
"#;

fn path() -> &'static Path {
    Path::new("fuzzed/scenario.toml")
}

/// The contract for any input: Ok, or an error that starts with the path and (unless it is
/// about a key the file lacks, which has no line) names a line.
fn located_or_ok(text: &str) -> Result<(), TestCaseError> {
    match load_str(text, path()) {
        Ok(_) => Ok(()),
        Err(e) => {
            let s = e.to_string();
            let p = path().display().to_string();
            prop_assert!(s.starts_with(&p), "{s}");
            prop_assert!(
                e.line.is_some() || e.message.contains("missing required key"),
                "no line in: {s}\nfor:\n{text}"
            );
            // in the file's words, not Rust's
            prop_assert!(
                !s.contains("struct Raw")
                    && !s.contains("expected u32")
                    && !s.contains("expected f64"),
                "{s}"
            );
            if let Some(l) = e.line {
                prop_assert!(s.starts_with(&format!("{p}:{l}: ")), "{s}");
                prop_assert!(l >= 1 && l <= text.lines().count().max(1) + 1, "{s}");
            }
            Ok(())
        }
    }
}

/// A TOML literal for any f64, including `nan`, `inf` and `-inf`.
fn toml_float(v: f64) -> String {
    if v.is_nan() {
        "nan".to_string()
    } else if v.is_infinite() {
        if v > 0.0 { "inf" } else { "-inf" }.to_string()
    } else {
        // `{:?}` always writes a `.` or an exponent, both valid TOML floats
        format!("{v:?}")
    }
}

/// Numbers a user might type, and ones they should not: specials, signs, huge, tiny.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("9223372036854775807".to_string()),
        Just("-9223372036854775808".to_string()),
        any::<i64>().prop_map(|i| i.to_string()),
        (-1000.0f64..1000.0).prop_map(toml_float),
        any::<f64>().prop_map(toml_float),
    ]
}

/// Any value, mostly numbers.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        6 => number(),
        1 => Just("true".to_string()),
        1 => "[a-z-]{0,12}".prop_map(|s| format!("\"{s}\"")),
        1 => Just("[]".to_string()),
        1 => Just("{}".to_string()),
        1 => (number(), number()).prop_map(|(a, b)| format!("{{ x_m = {a}, y_m = {b} }}")),
        1 => (number(), number()).prop_map(|(a, b)| format!("[{a}, {b}]")),
    ]
}

/// One mutation of the valid scenario.
#[derive(Debug, Clone)]
enum Mutation {
    /// Replace the value on line `n` (mod the line count) of the lines holding `key = value`.
    Value(usize, String),
    /// Rename the key on line `n`.
    Key(usize, String),
    /// Insert a `key = value` line after line `n`.
    Insert(usize, String, String),
    /// Replace a number inside an inline table or array on line `n`.
    Inner(usize, usize, String),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let key = "[a-z_]{1,16}";
    prop_oneof![
        4 => (any::<usize>(), value()).prop_map(|(n, v)| Mutation::Value(n, v)),
        2 => (any::<usize>(), key).prop_map(|(n, k)| Mutation::Key(n, k)),
        2 => (any::<usize>(), key, value()).prop_map(|(n, k, v)| Mutation::Insert(n, k, v)),
        2 => (any::<usize>(), any::<usize>(), number()).prop_map(|(n, i, v)| Mutation::Inner(n, i, v)),
    ]
}

fn mutate(m: &Mutation) -> String {
    let mut lines: Vec<String> = VALID.lines().map(str::to_string).collect();
    let assignments: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].contains(" = "))
        .collect();
    let pick = |n: usize| assignments[n % assignments.len()];
    match m {
        Mutation::Value(n, v) => {
            let i = pick(*n);
            let k = lines[i].split(" = ").next().unwrap().to_string();
            lines[i] = format!("{k} = {v}");
        }
        Mutation::Key(n, k) => {
            let i = pick(*n);
            let v = lines[i].split_once(" = ").unwrap().1.to_string();
            lines[i] = format!("{k} = {v}");
        }
        Mutation::Insert(n, k, v) => {
            let i = *n % lines.len();
            lines.insert(i + 1, format!("{k} = {v}"));
        }
        Mutation::Inner(n, j, v) => {
            let i = pick(*n);
            // the numbers of the line: maximal runs of digits, '.', '-'
            let line = lines[i].clone();
            let mut spans = Vec::new();
            let mut start = None;
            for (p, c) in line.char_indices() {
                let numeric = c.is_ascii_digit() || c == '.' || c == '-';
                match (numeric, start) {
                    (true, None) => start = Some(p),
                    (false, Some(s)) => {
                        spans.push(s..p);
                        start = None;
                    }
                    _ => {}
                }
            }
            if let Some(s) = start {
                spans.push(s..line.len());
            }
            // skip runs inside a key or a string (`duration_s`, `spl-2008`)
            spans.retain(|r| {
                let before = line[..r.start].chars().last();
                before.is_none_or(|c| c == ' ' || c == '[') && !line[..r.start].ends_with('"')
            });
            if !spans.is_empty() {
                let r = spans[*j % spans.len()].clone();
                lines[i] = format!("{}{v}{}", &line[..r.start], &line[r.end..]);
            }
        }
    }
    lines.join("\n") + "\n"
}

#[test]
fn the_mutation_base_is_a_valid_scenario_using_every_table() {
    let s = load_str(VALID, path()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.world.events.len(), 3);
    assert_eq!(s.world.others.len(), 1);
    assert!(s.world.ball.is_some());
    assert_eq!(s.localizer_params["mcl"].iter().count(), 2);
    assert_eq!(s.detector_params["scanlines"].iter().count(), 1);
}

proptest! {
    // regressions go next to this file (`tests/reliability.proptest-regressions`): the
    // default looks for a lib.rs or main.rs above integration tests and finds none
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource("proptest-regressions"))),
        ..ProptestConfig::default()
    })]

    #[test]
    fn arbitrary_text_loads_or_fails_without_panicking(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = load_str(&text, path());
    }

    #[test]
    fn toml_like_text_loads_or_fails_with_a_located_error(
        text in "([a-z_]{1,12}( = ([0-9.e+-]{1,8}|nan|inf|\"[a-z]{0,6}\"|\\[\\]|\\{ x_m = 1 \\}))?|\\[{1,2}[a-z_.]{1,10}\\]{1,2}|\n){0,40}"
    ) {
        located_or_ok(&text)?;
    }

    #[test]
    fn a_mutated_valid_scenario_loads_or_fails_with_a_located_error(m in mutation()) {
        let text = mutate(&m);
        located_or_ok(&text)?;
    }

    #[test]
    fn arbitrary_bytes_in_a_file_load_or_fail_with_the_path(bytes in proptest::collection::vec(any::<u8>(), 0..256)) {
        let dir = std::env::temp_dir().join(format!("fieldsim-reliability-{}-bytes", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("bytes.toml");
        std::fs::write(&f, &bytes).unwrap();
        if let Err(e) = load(&f) {
            prop_assert!(e.to_string().starts_with(&f.display().to_string()), "{e}");
        }
        // a passing case leaves nothing behind (a failing one keeps its file)
        let _ = std::fs::remove_file(&f);
        let _ = std::fs::remove_dir(&dir);
    }

    #[test]
    fn rendering_any_in_range_pose_and_head_angle_fills_the_frame_without_panicking(
        preset in 0usize..3,
        fx in 0.0f64..=1.0,
        fy in 0.0f64..=1.0,
        theta in -std::f64::consts::PI..std::f64::consts::PI,
        fyaw in 0.0f64..=1.0,
        fpitch in 0.0f64..=1.0,
        seed in any::<u64>(),
    ) {
        let field = FieldMap::preset(FieldMap::PRESETS[preset]).unwrap();
        let spec = RobotSpec::preset(fieldsim::scenario::default_robot(&field.name)).unwrap();
        let cam = CameraPreset::preset(&spec.camera).unwrap();
        let half = field.carpet_half_extent();
        let pose = Pose2::new((2.0 * fx - 1.0) * half.x, (2.0 * fy - 1.0) * half.y, theta);
        let lerp = |r: [f64; 2], t: f64| r[0] + (r[1] - r[0]) * t;
        let joints = HeadJoints {
            yaw_rad: lerp(spec.head_yaw_range_rad, fyaw),
            pitch_rad: lerp(spec.head_pitch_range_rad, fpitch),
        };
        let mut model = CameraModel::for_robot(&cam, &spec);
        model.set_pose(joints, 0.0);
        let mut renderer = Renderer::new(cam.width, cam.height);
        let mut frame = Frame::new(cam.width, cam.height, cam.colour_space);
        frame.data.fill(0);
        let mut rng = ChaCha8Rng::from_seed(field::seed::stream_seed(seed, "reliability-render"));
        let scene = Scene::of_field(&field);
        renderer.render(
            &scene,
            &model,
            &pose,
            &SensorControls::default(),
            &FrameEffects::default(),
            &mut rng,
            &mut frame,
        );
        // the frame starts black: a rendered one has light in it (a frame left untouched
        // would not)
        prop_assert!(frame.data.iter().any(|&b| b != 0), "a black frame at {pose:?}, {joints:?}");
    }
}

/// The files under `dir`, recursively.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// compare.csv without its timing column (`frames_per_s`, named by the header).
fn compare_csv_without_timing(out: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(out.join("compare.csv")).unwrap();
    let rows: Vec<Vec<String>> = text
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    let timing = rows[0].iter().position(|c| c == "frames_per_s").unwrap();
    rows.into_iter()
        .map(|mut r| {
            r.remove(timing);
            r
        })
        .collect()
}

#[test]
fn an_interrupted_batch_leaves_whole_files_and_a_rerun_completes_it_as_if_uninterrupted() {
    let work = scratch("sigint");
    // closed loop: one job per localizer and seed, 18 runs of 3 s (90 frames) each
    let scenario = work.join("interrupt.toml");
    std::fs::write(
        &scenario,
        r#"description = "test: a batch to interrupt"
duration_s = 3.0
control = "closed-loop"
[start]
x_m = -1.0
y_m = 0.0
[tour]
waypoints = [ { x_m = 1.0, y_m = 0.5 }, { x_m = -1.0, y_m = -0.5 } ]
"#,
    )
    .unwrap();
    let (localizers, seeds) = (["odometry", "ekf", "mcl"], 6);
    let compare = |out: &Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_fieldsim"));
        c.arg("compare").arg(&scenario).args(["-d", "oracle"]);
        for l in localizers {
            c.args(["--localizer", l]);
        }
        c.args(["--seeds", &seeds.to_string(), "--jobs", "2", "--out"])
            .arg(out)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        c
    };
    let summaries = |out: &Path| {
        files_under(out)
            .into_iter()
            .filter(|f| f.ends_with("summary.json"))
            .count()
    };
    let interrupted = work.join("interrupted");
    let mut child = compare(&interrupted).spawn().unwrap();
    // interrupt once two runs are complete (summary.json is each run's last file)
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the batch ended ({status}) before it could be interrupted: make it longer");
        }
        if interrupted.is_dir() && summaries(&interrupted) >= 2 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130), "{status}: 128 + SIGINT");

    let total = localizers.len() * seeds;
    let complete = summaries(&interrupted);
    assert!(
        (2..total).contains(&complete),
        "{complete} of {total} runs complete"
    );
    for f in files_under(&interrupted) {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !name.contains(".tmp-"),
            "a temporary was left: {}",
            f.display()
        );
        let bytes = std::fs::read(&f).unwrap();
        match name.as_str() {
            "summary.json" => {
                serde_json::from_slice::<fieldsim::run::Summary>(&bytes)
                    .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            }
            "frames.csv" => {
                let text = String::from_utf8(bytes).unwrap();
                assert!(
                    text.starts_with(&format!("{}\n", fieldsim::run::FRAMES_HEADER)),
                    "{}: no header",
                    f.display()
                );
                assert!(text.ends_with('\n'), "{}: cut short", f.display());
            }
            _ => {}
        }
    }

    // rerun into the same directory: the complete runs are reused, the rest run
    let rerun = compare(&interrupted).status().unwrap();
    assert!(rerun.success(), "{rerun}");
    assert_eq!(summaries(&interrupted), total);
    let fresh = work.join("fresh");
    assert!(compare(&fresh).status().unwrap().success());
    assert_eq!(
        compare_csv_without_timing(&interrupted),
        compare_csv_without_timing(&fresh)
    );
    // the reused summaries are the ones an uninterrupted batch writes
    let digest = |out: &Path, l: &str, seed: usize| {
        let p = out.join(format!("interrupt/oracle/{l}/seed-{seed}/summary.json"));
        let s: fieldsim::run::Summary = serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap();
        s.digest
    };
    for l in localizers {
        for seed in 1..=seeds {
            assert_eq!(digest(&interrupted, l, seed), digest(&fresh, l, seed));
        }
    }
}

#[test]
fn sigterm_during_a_batch_ends_it_with_status_143_and_whole_files() {
    let work = scratch("sigterm");
    let scenario = work.join("term.toml");
    std::fs::write(
        &scenario,
        "description = \"test: a batch to terminate\"\nduration_s = 3.0\ncontrol = \"closed-loop\"\n[start]\nx_m = -1.0\ny_m = 0.0\n[tour]\nwaypoints = [ { x_m = 1.0, y_m = 0.5 } ]\n",
    )
    .unwrap();
    let out = work.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_fieldsim"))
        .arg("compare")
        .arg(&scenario)
        .args([
            "-d", "oracle", "-l", "odometry", "-l", "mcl", "--seeds", "8", "--jobs", "2", "--out",
        ])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let summaries = || {
        if !out.is_dir() {
            return 0;
        }
        files_under(&out)
            .into_iter()
            .filter(|f| f.ends_with("summary.json"))
            .count()
    };
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the batch ended ({status}) before it could be terminated: make it longer");
        }
        if summaries() >= 1 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(143), "{status}: 128 + SIGTERM");
    assert!(summaries() < 16, "the batch stopped early");
    for f in files_under(&out) {
        assert!(
            !f.to_string_lossy().contains(".tmp-"),
            "a temporary was left: {}",
            f.display()
        );
    }
}

/// What is wrong with an estimate, if anything: a non-finite pose, covariance or
/// confidence, or a confidence outside [0, 1].
fn insane(e: &localization::Estimate) -> Option<String> {
    if !e.pose.is_finite() {
        return Some(format!("pose {:?}", e.pose));
    }
    if e.covariance.iter().flatten().any(|v| !v.is_finite()) {
        return Some(format!("covariance {:?}", e.covariance));
    }
    if !(e.confidence.is_finite() && (0.0..=1.0).contains(&e.confidence)) {
        return Some(format!("confidence {}", e.confidence));
    }
    None
}

/// Drives every registered localizer, built with default parameters from `start` on
/// `field`, through `frames` (odometry step, percepts), checking the estimate after every
/// step. Returns one line per localizer that went wrong: its name, the frame and what.
fn drive_every_localizer(
    field: &FieldMap,
    start: Pose2,
    frames: &dyn Fn(usize) -> Option<(Pose2, field::Percepts)>,
) -> Vec<String> {
    drive_every_localizer_with(field, start, &field::Params::new(), frames)
}

/// [`drive_every_localizer`] with `params` for every localizer that reads all of them (the
/// others are left out).
fn drive_every_localizer_with(
    field: &FieldMap,
    start: Pose2,
    params: &field::Params,
    frames: &dyn Fn(usize) -> Option<(Pose2, field::Percepts)>,
) -> Vec<String> {
    let landmarks = field.landmarks();
    let mut failures = Vec::new();
    for name in localization::names() {
        let params = params.clone();
        let ctx = localization::RobotSetup {
            field,
            landmarks: &landmarks,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(start),
            seed: localization::RobotSeed::from_root(7),
            params: &params,
        };
        let mut loc = match localization::build(name, &ctx) {
            Ok(l) => l,
            Err(localization::LocalizationError::Param {
                source: field::ParamError::Unknown { .. },
                ..
            }) => continue,
            Err(e) => panic!("{name}: {e}"),
        };
        if let Some(what) = insane(&loc.estimate()) {
            failures.push(format!("{name} on {}: before frame 0: {what}", field.name));
            continue;
        }
        let mut k = 0;
        while let Some((odometry, percepts)) = frames(k) {
            loc.predict(&odometry);
            loc.update(&percepts);
            if let Some(what) = insane(&loc.estimate()) {
                failures.push(format!("{name} on {}: frame {k}: {what}", field.name));
                break;
            }
            k += 1;
        }
    }
    failures
}

/// The percepts of every landmark seen from `pose` at their true range and bearing.
fn true_percepts(field: &FieldMap, pose: &Pose2) -> field::Percepts {
    field::Percepts {
        items: field
            .landmarks()
            .iter()
            .map(|l| {
                let (r, b) = pose.range_bearing_to(l.position);
                field::Percept::of_landmark(l, r, b, true)
            })
            .collect(),
        quality: None,
    }
}

fn fields() -> Vec<FieldMap> {
    FieldMap::PRESETS
        .iter()
        .map(|p| FieldMap::preset(p).unwrap())
        .collect()
}

#[test]
fn every_localizer_stays_finite_through_300_frames_without_percepts() {
    let start = Pose2::new(-1.0, 0.5, 0.3);
    let walk = Pose2::new(0.01, 0.002, 0.01);
    let mut failures = Vec::new();
    for f in fields() {
        failures.extend(drive_every_localizer(&f, start, &|k| {
            (k < 300).then(|| (walk, field::Percepts::default()))
        }));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_localizer_stays_finite_standing_on_a_landmark_seeing_it_at_range_0() {
    let mut failures = Vec::new();
    for f in fields() {
        for l in f.landmarks() {
            let on = Pose2::new(l.position.x, l.position.y, 0.0);
            let mut seen = true_percepts(&f, &on);
            // the landmark underfoot, also without its identity
            seen.items
                .push(field::Percept::of_landmark(&l, 0.0, 0.0, false));
            failures.extend(drive_every_localizer(&f, on, &|k| {
                (k < 20).then(|| (Pose2::new(0.0, 0.0, 0.0), seen.clone()))
            }));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_localizer_stays_finite_under_contradictory_percepts() {
    let mut failures = Vec::new();
    for f in fields() {
        let lm = f.landmarks();
        let (a, b) = (&lm[0], &lm[lm.len() - 1]);
        // two landmarks metres apart, both 5 cm away in opposite directions; one landmark
        // at two ranges at once; and one a thousand kilometres away
        let impossible = field::Percepts {
            items: vec![
                field::Percept::of_landmark(a, 0.05, 0.0, true),
                field::Percept::of_landmark(b, 0.05, std::f64::consts::PI, true),
                field::Percept::of_landmark(a, 5.0, 1.0, true),
                field::Percept::of_landmark(b, 1e6, -2.0, true),
                field::Percept::of_landmark(b, 0.0, 0.0, false),
            ],
            quality: None,
        };
        let start = Pose2::new(0.0, 0.0, 0.0);
        failures.extend(drive_every_localizer(&f, start, &|k| {
            (k < 100).then(|| (Pose2::new(0.01, 0.0, 0.0), impossible.clone()))
        }));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_localizer_with_a_sensor_model_stays_finite_when_every_weight_underflows_to_zero() {
    // no outlier share and the tightest sigmas: a percept 1000 km off gives likelihood 0
    // to every particle, cell and hypothesis at once
    let mut params = field::Params::new();
    for (k, v) in [
        ("sensor_outlier", 0.0),
        ("sensor_range_sigma_rel", 0.0),
        ("sensor_range_sigma_m", 1e-3),
    ] {
        params.set(k, field::ParamValue::Float(v));
    }
    let mut failures = Vec::new();
    let mut driven = 0;
    for f in fields() {
        let lm = f.landmarks();
        let far = field::Percepts {
            items: vec![
                field::Percept::of_landmark(&lm[0], 1e6, 0.0, true),
                field::Percept::of_landmark(&lm[1], 1e6, 3.0, false),
            ],
            quality: None,
        };
        let start = Pose2::new(0.3, 0.2, 0.0);
        let seen = true_percepts(&f, &start);
        failures.extend(drive_every_localizer_with(&f, start, &params, &|k| {
            (k < 60).then(|| {
                // impossible for 20 frames, then the truth again: the filters must come
                // back from a zero-weight state, not stay NaN
                let p = if (10..30).contains(&k) {
                    far.clone()
                } else {
                    seen.clone()
                };
                (Pose2::new(0.0, 0.0, 0.0), p)
            })
        }));
    }
    // not vacuous: the filters with a sensor model took the parameters
    let f = FieldMap::preset("four-legged-2007").unwrap();
    let landmarks = f.landmarks();
    for name in localization::names() {
        let params = params.clone();
        let ctx = localization::RobotSetup {
            field: &f,
            landmarks: &landmarks,
            camera: robot::example_camera(),
            frame_rate_hz: 30.0,
            start: Some(Pose2::new(0.0, 0.0, 0.0)),
            seed: localization::RobotSeed::from_root(7),
            params: &params,
        };
        if localization::build(name, &ctx).is_ok() {
            driven += 1;
        }
    }
    assert!(
        driven >= 8,
        "only {driven} localizers read the sensor model's parameters"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_localizer_stays_finite_after_huge_odometry_jumps() {
    let mut failures = Vec::new();
    for f in fields() {
        let start = Pose2::new(0.5, -0.5, 1.0);
        // the percepts of the start pose throughout: after a jump they contradict the
        // prediction completely
        let seen = true_percepts(&f, &start);
        let jumps = [
            Pose2::new(1e6, -1e6, 1e6),
            Pose2::new(-1e9, 0.0, 0.0),
            Pose2::new(100.0, 100.0, -100.0),
            Pose2::new(0.0, 0.0, 1e12),
        ];
        failures.extend(drive_every_localizer(&f, start, &|k| {
            (k < 80).then(|| {
                let odometry = if k % 20 == 0 {
                    jumps[k / 20]
                } else {
                    Pose2::new(0.0, 0.0, 0.0)
                };
                (odometry, seen.clone())
            })
        }));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// How a localizer took one NaN input at frame 10 of 60 normal frames: `None` when every
/// later estimate stayed sane (rejected), else the first frame whose estimate was not, and
/// whether that estimate's pose itself was non-finite (what the harness checks).
fn after_a_nan(field: &FieldMap, name: &str, nan_odometry: bool) -> Option<(usize, bool, String)> {
    let landmarks = field.landmarks();
    let params = field::Params::new();
    let start = Pose2::new(-1.0, 0.5, 0.3);
    let ctx = localization::RobotSetup {
        field,
        landmarks: &landmarks,
        camera: robot::example_camera(),
        frame_rate_hz: 30.0,
        start: Some(start),
        seed: localization::RobotSeed::from_root(7),
        params: &params,
    };
    let mut loc = localization::build(name, &ctx).unwrap();
    let seen = true_percepts(field, &start);
    for k in 0..60 {
        let mut odometry = Pose2::new(0.0, 0.0, 0.0);
        let mut percepts = seen.clone();
        if k == 10 {
            if nan_odometry {
                odometry = Pose2::new(f64::NAN, 0.0, f64::NAN);
            } else {
                percepts.items[0].range_m = f64::NAN;
                percepts.items[1].bearing_rad = f64::NAN;
            }
        }
        loc.predict(&odometry);
        loc.update(&percepts);
        let e = loc.estimate();
        if let Some(what) = insane(&e) {
            return Some((k, !e.pose.is_finite(), what));
        }
    }
    None
}

#[test]
fn a_nan_input_is_rejected_or_makes_the_pose_itself_non_finite_for_the_harness() {
    let f = FieldMap::preset("four-legged-2007").unwrap();
    let mut report = Vec::new();
    let mut hidden = Vec::new();
    for name in localization::names() {
        for (nan_odometry, what) in [(true, "odometry"), (false, "percept")] {
            let r = after_a_nan(&f, name, nan_odometry);
            report.push(format!("{name} / NaN {what}: {r:?}"));
            if let Some((k, false, e)) = r {
                hidden.push(format!(
                    "{name} / NaN {what}: frame {k}: {e} behind a finite pose"
                ));
            }
        }
    }
    eprintln!("{}", report.join("\n"));
    assert!(hidden.is_empty(), "{}", hidden.join("\n"));
}
