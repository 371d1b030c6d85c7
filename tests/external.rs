//! External components (`exec:PATH`, docs/protocol.md) end to end: the reference
//! `clients/python/odometry.py` reproduces the built-in `odometry` frame by frame; a
//! deterministic client gives bit-identical runs; a client that crashes, hangs, writes
//! garbage or a wrong frame fails only its own run with the frame, the reason and its
//! last stderr lines (kept in the run directory), while its sibling completes; an
//! external detector gets exactly the frame the world rendered; every message the
//! harness writes and every example of docs/protocol.md validates against the schema.

mod common;

use common::{bin, ok};
use field::{ParamValue, Params};
use fieldsim::external::protocol::SCHEMA;
use fieldsim::external::schema::{validate, validate_def};
use fieldsim::run::{RunOutput, RunRequest, run, run_with_hook};
use fieldsim::scenario::{Scenario, load};
use std::collections::BTreeMap;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenario(name: &str, seconds: f64) -> Scenario {
    let mut sc = load(&root().join("scenarios").join(format!("{name}.toml"))).unwrap();
    sc.world.frames = (seconds * sc.world.frame_rate_hz) as u64;
    sc
}

fn exec(path: &str) -> String {
    format!("exec:{}", root().join(path).display())
}

fn params(name: &str, kv: &[(&str, ParamValue)]) -> BTreeMap<String, Params> {
    let mut p = Params::new();
    for (k, v) in kv {
        p.set(*k, v.clone());
    }
    BTreeMap::from([(name.to_string(), p)])
}

fn run_all(
    sc: &Scenario,
    detector: &str,
    localizers: &[String],
    overrides: &BTreeMap<String, Params>,
) -> Vec<(String, Result<RunOutput, String>)> {
    run(&RunRequest {
        scenario: sc,
        detector,
        localizers,
        seed: 3,
        overrides,
    })
    .into_iter()
    .map(|(n, r)| (n, r.map_err(|e| e.to_string())))
    .collect()
}

/// (x, y, theta_deg) of every frame's estimate.
fn estimates(frames_csv: &str) -> Vec<[f64; 3]> {
    frames_csv
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            [c[5], c[6], c[7]].map(|v| v.parse::<f64>().unwrap())
        })
        .collect()
}

#[test]
fn the_python_odometry_client_reproduces_the_builtin_frame_by_frame() {
    // closed-loop would let the two drive different worlds: scripted feeds both one stream
    let sc = scenario("kidnap-one", 20.0);
    let py = exec("clients/python/odometry.py");
    let res = run_all(
        &sc,
        "oracle",
        &["odometry".into(), py.clone()],
        &BTreeMap::new(),
    );
    let builtin = estimates(&res[0].1.as_ref().unwrap().frames_csv);
    let client = estimates(&res[1].1.as_ref().expect("the client's run").frames_csv);
    assert_eq!(builtin.len(), client.len());
    assert_eq!(builtin.len(), 600);
    for (f, (b, c)) in builtin.iter().zip(&client).enumerate() {
        let d = libm::hypot(b[0] - c[0], b[1] - c[1]);
        assert!(
            d <= 1e-4,
            "frame {f}: builtin {b:?}, client {c:?} ({d} m apart)"
        );
        let dt = (b[2] - c[2] + 540.0).rem_euclid(360.0) - 180.0;
        assert!(dt.abs() <= 1e-3, "frame {f}: heading {b:?} vs {c:?}");
    }
    // and with parameters: forwarded to the client, refused when it does not know them
    let o = params(&py, &[("sigma_x_per_m", ParamValue::Float(0.3))]);
    let res = run_all(&sc, "oracle", std::slice::from_ref(&py), &o);
    assert!(res[0].1.is_ok(), "{:?}", res[0].1.as_ref().err());
    let o = params(&py, &[("particles", ParamValue::Int(3))]);
    let res = run_all(&sc, "oracle", std::slice::from_ref(&py), &o);
    let e = res[0].1.as_ref().unwrap_err();
    assert!(
        e.contains("before the first frame") && e.contains("unknown parameters: particles"),
        "{e}"
    );
}

#[test]
fn a_deterministic_client_gives_bit_identical_runs() {
    let sc = scenario("nominal-spl-2008", 5.0);
    let py = exec("clients/python/odometry.py");
    let a = run_all(&sc, "oracle", std::slice::from_ref(&py), &BTreeMap::new());
    let b = run_all(&sc, "oracle", std::slice::from_ref(&py), &BTreeMap::new());
    let (a, b) = (a[0].1.as_ref().unwrap(), b[0].1.as_ref().unwrap());
    assert_eq!(a.summary.digest, b.summary.digest);
    assert_eq!(a.frames_csv, b.frames_csv);
}

fn misbehave(mode: &str, extra: &[(&str, ParamValue)]) -> (String, String) {
    let sc = scenario("nominal-four-legged-2007", 1.0);
    let m = exec("tests/clients/misbehave.py");
    let mut kv = vec![
        ("mode", ParamValue::Str(mode.into())),
        ("at", ParamValue::Int(5)),
    ];
    kv.extend_from_slice(extra);
    let o = params(&m, &kv);
    let res = run_all(&sc, "oracle", &[m.clone(), "odometry".into()], &o);
    let sibling = res[1].1.as_ref().expect("the sibling completes");
    assert_eq!(sibling.summary.frames, 30);
    (
        m,
        res[0].1.clone().expect_err("the misbehaving client fails"),
    )
}

#[test]
fn a_crashing_client_fails_its_run_with_the_frame_and_its_last_stderr_lines() {
    let (name, e) = misbehave("crash", &[]);
    assert!(
        e.starts_with(&format!(
            "`{name}` failed at frame 5: the client closed its stdout"
        )),
        "{e}"
    );
    assert!(e.contains("exit status: 1"), "{e}");
    assert!(e.contains("| misbehave.py: about to crash"), "{e}");
    assert!(
        e.contains("RuntimeError: deliberate crash at frame 5"),
        "{e}"
    );
}

#[test]
fn a_hanging_client_fails_its_run_after_the_timeout() {
    // 2 s: long enough that the replies before frame 5 never miss it on a loaded machine
    let (name, e) = misbehave("hang", &[("timeout_s", ParamValue::Float(2.0))]);
    assert!(
        e.starts_with(&format!("`{name}` failed at frame 5: no reply within 2s")),
        "{e}"
    );
    assert!(e.contains("| misbehave.py: about to hang"), "{e}");
}

#[test]
fn a_client_writing_garbage_or_a_wrong_reply_fails_its_run_saying_what_it_wrote() {
    let (_, e) = misbehave("garbage", &[]);
    assert!(
        e.contains("failed at frame 5: malformed reply `this is not json {`"),
        "{e}"
    );
    let (_, e) = misbehave("wrong-frame", &[]);
    assert!(
        e.contains("failed at frame 5: the reply is for frame 6, expected frame 5"),
        "{e}"
    );
    let (_, e) = misbehave("nan", &[]);
    assert!(
        e.contains("failed at frame 5: malformed reply") || e.contains("non-finite"),
        "{e}"
    );
    let (_, e) = misbehave("error", &[]);
    assert!(
        e.contains("failed at frame 5: the client reported an error: lost track of the world"),
        "{e}"
    );
}

#[test]
fn a_client_refusing_hello_or_speaking_another_version_fails_before_the_first_frame() {
    let (_, e) = misbehave("refuse", &[]);
    assert!(
        e.contains("failed before the first frame: the client refused to start: no thanks"),
        "{e}"
    );
    let (_, e) = misbehave("old", &[]);
    assert!(
        e.contains("the client speaks protocol version 0; this harness speaks 1"),
        "{e}"
    );
}

#[test]
fn the_cli_keeps_a_failed_clients_stderr_in_the_run_directory_and_exits_1() {
    let d = common::scratch("external", "cli-failure");
    let m = exec("tests/clients/misbehave.py");
    let o = bin()
        .args([
            "run",
            "nominal-four-legged-2007",
            "-l",
            "odometry",
            "-l",
            &m,
        ])
        .arg("-p")
        .arg(format!("{m}.mode=crash"))
        .arg("--out")
        .arg(&d)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let dir_name = fieldsim::external::dir_name(&m).into_owned();
    let err = d
        .join("nominal-four-legged-2007/oracle")
        .join(dir_name)
        .join("seed-1/error.txt");
    let text = std::fs::read_to_string(&err).unwrap();
    assert!(
        text.contains("failed at frame 5") && text.contains("deliberate crash"),
        "{text}"
    );
    assert!(
        d.join("nominal-four-legged-2007/oracle/odometry/seed-1/summary.json")
            .is_file()
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("kept in"), "{stderr}");
}

#[test]
fn a_missing_client_is_an_input_error() {
    let o = bin()
        .args([
            "run",
            "nominal-four-legged-2007",
            "-l",
            "exec:no/such/client.py",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("cannot use `no/such/client.py`"), "{e}");
    let o = bin()
        .args([
            "run",
            "nominal-four-legged-2007",
            "-d",
            "exec:no/such/detector",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn an_external_detector_gets_exactly_the_frame_the_world_rendered() {
    let d = common::scratch("external", "detector");
    let log = d.join("frames.log");
    let sc = scenario("nominal-four-legged-2007", 0.5);
    let det = exec("tests/clients/probe_detector.py");
    let o = params(&det, &[("log", ParamValue::Str(log.display().to_string()))]);
    let mut hashes = Vec::new();
    let res = run_with_hook(
        &RunRequest {
            scenario: &sc,
            detector: &det,
            localizers: &["odometry".to_string()],
            seed: 3,
            overrides: &o,
        },
        &mut |v| {
            hashes.push(fieldsim::sha256::hex(&v.world.image().data));
            true
        },
    );
    let out = res[0].1.as_ref().expect("the run completes");
    assert_eq!(out.summary.frames, 15);
    let lines: Vec<String> = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(lines.len(), 15);
    for (f, (line, h)) in lines.iter().zip(&hashes).enumerate() {
        assert_eq!(line, &format!("{f} 208 160 ycbcr 99840 {h}"));
    }
    // no percepts: every visible object is a miss
    assert!(
        out.detections_csv
            .lines()
            .skip(1)
            .all(|l| l.ends_with(",missed"))
    );
}

fn schema() -> serde_json::Value {
    serde_json::from_str(SCHEMA).expect("the schema is JSON")
}

/// A localizer client that logs every line the harness writes to `d/in.jsonl` and answers
/// each frame with the centre spot.
fn tee_client(d: &std::path::Path) -> PathBuf {
    let client = d.join("tee.py");
    std::fs::write(
        &client,
        format!(
            "#!/usr/bin/env python3\nimport json, sys\nlog = open({:?}, 'w')\nfor line in sys.stdin:\n    log.write(line); log.flush()\n    m = json.loads(line)\n    if m['type'] == 'hello': r = {{'type': 'ready', 'protocol': 1}}\n    elif m['type'] == 'end': break\n    else: r = {{'type': 'estimate', 'frame': m['frame'], 'pose': {{'x': 0.0, 'y': 0.0, 'theta': 0.0}}, 'particles': [[0.0, 0.0, 0.0, 1.0]]}}\n    print(json.dumps(r), flush=True)\n",
            d.join("in.jsonl").display().to_string()
        ),
    )
    .unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&client, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    client
}

/// The lines `tee_client` logged, parsed.
fn teed(d: &std::path::Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(d.join("in.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn the_harness_messages_validate_against_the_schema() {
    // the messages as the harness writes them, captured by a client that logs its input
    let d = common::scratch("external", "schema");
    let client = tee_client(&d);
    let sc = scenario("nominal-four-legged-2007", 1.0);
    let name = format!("exec:{}", client.display());
    let o = params(&name, &[("particles", ParamValue::Int(7))]);
    let res = run_all(&sc, "scanlines", std::slice::from_ref(&name), &o);
    assert!(res[0].1.is_ok(), "{:?}", res[0].1);
    let s = schema();
    let msgs = teed(&d);
    assert_eq!(msgs.len(), 32, "hello, 30 frames, end");
    validate_def(&s, "hello", &msgs[0]).unwrap();
    assert_eq!(msgs[0]["params"], serde_json::json!({"particles": 7}));
    assert!(msgs[0].get("truth").is_none() && msgs[1].get("gt").is_none());
    for m in &msgs[1..31] {
        validate_def(&s, "localizer_frame", m).unwrap();
        validate(&s, m).unwrap();
    }
    assert!(
        msgs[1..31]
            .iter()
            .any(|m| !m["percepts"].as_array().unwrap().is_empty())
    );
    validate_def(&s, "end", &msgs[31]).unwrap();
    // what the reference client writes
    let est = serde_json::json!({"type": "estimate", "frame": 3, "pose": {"x": 1.0, "y": 2.0, "theta": 0.5},
        "covariance": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "confidence": 0.5});
    validate(&s, &est).unwrap();
    let bad = serde_json::json!({"type": "estimate", "frame": 3, "pose": {"x": 1.0, "y": 2.0}});
    assert!(validate(&s, &bad).is_err());
}

#[test]
fn an_external_localizer_is_told_the_game_state_and_where_its_percepts_come_from() {
    // percept latency of 3 frames, a dropped-frame window (captures 60-74) and an
    // announced penalty from 4 s: what the built-in localizers get in `RobotView`
    let text = "field = \"four-legged-2007\"\nduration_s = 8.0\nrender = false\n\
        [start]\nx_m = -1.5\ny_m = 0.0\n\
        [tour]\nwaypoints = [ { x_m = 1.2, y_m = 0.9 }, { x_m = 1.5, y_m = -0.9 } ]\n\
        [sensor]\nlatency_ms = 100.0\n\
        [[events]]\nat_s = 2.0\nkind = \"drop_frames\"\nduration_s = 0.5\n\
        [[events]]\nat_s = 4.0\nkind = \"penalty\"\nduration_s = 2.0\nannounced = true\n";
    let sc = fieldsim::scenario::load_str(text, std::path::Path::new("told.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let d = common::scratch("external", "told");
    let name = format!("exec:{}", tee_client(&d).display());
    let res = run_all(&sc, "oracle", std::slice::from_ref(&name), &BTreeMap::new());
    assert!(res[0].1.is_ok(), "{:?}", res[0].1);
    let s = schema();
    let msgs = teed(&d);
    let frames: Vec<&serde_json::Value> = msgs[1..msgs.len() - 1].iter().collect();
    assert_eq!(frames.len(), 240);
    let penalized: Vec<usize> = (0..frames.len())
        .filter(|&f| frames[f]["game_state"] == "penalized")
        .collect();
    assert!(!penalized.is_empty());
    let (p0, p1) = (penalized[0], *penalized.last().unwrap());
    assert_eq!(penalized.len(), p1 - p0 + 1, "one penalty, one block");
    assert!((119..=121).contains(&p0) && (59..=61).contains(&penalized.len()));
    let mut delivered = 0;
    for (f, m) in frames.iter().enumerate() {
        validate_def(&s, "localizer_frame", m).unwrap();
        assert_eq!(m["frame"], f as u64);
        assert!(m["game_state"] == "playing" || m["game_state"] == "penalized");
        let from = &m["percepts_from"];
        if from.is_null() {
            assert!(m["percepts"].as_array().unwrap().is_empty(), "frame {f}");
            continue;
        }
        delivered += 1;
        // three frames late, stamped with that capture's frame and time
        let c = from["frame"].as_u64().unwrap() as usize;
        assert_eq!(c + 3, f, "frame {f}");
        assert_eq!(from["t_s"], frames[c]["t_s"]);
        // never a dropped capture, nor one taken while penalized
        assert!(
            !(60..75).contains(&c) && !(p0..=p1).contains(&c),
            "capture {c}"
        );
    }
    // every other capture arrives: 240 frames less 3 in flight at the end, 15 dropped
    // and the penalized ones
    assert_eq!(delivered, 240 - 3 - 15 - penalized.len());
}

#[test]
fn every_example_in_the_protocol_document_validates_and_parses() {
    let doc = std::fs::read_to_string(root().join("docs/protocol.md")).unwrap();
    let s = schema();
    let mut n = 0;
    let mut rest = doc.as_str();
    while let Some(i) = rest.find("```json\n") {
        let body = &rest[i + 8..];
        let end = body.find("```").unwrap();
        for line in body[..end].lines().filter(|l| !l.trim().is_empty()) {
            let v: serde_json::Value =
                serde_json::from_str(line).unwrap_or_else(|e| panic!("{e}: {line}"));
            validate(&s, &v).unwrap_or_else(|e| panic!("{e}: {line}"));
            // the client's messages parse as the harness reads them
            if ["ready", "estimate", "percepts", "error"].contains(&v["type"].as_str().unwrap()) {
                serde_json::from_str::<fieldsim::external::protocol::Reply>(line)
                    .unwrap_or_else(|e| panic!("{e}: {line}"));
            }
            n += 1;
        }
        rest = &body[end + 3..];
    }
    assert!(n >= 8, "only {n} examples");
}

#[test]
fn the_schema_command_prints_the_schema() {
    let o = bin().args(["protocol", "--schema"]).output().unwrap();
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v, schema());
}

fn numpy_present() -> bool {
    std::process::Command::new("python3")
        .args(["-c", "import numpy"])
        .status()
        .is_ok_and(|s| s.success())
}

#[test]
fn the_numpy_mcl_client_localizes_and_is_reproducible() {
    if !numpy_present() {
        common::tool_missing("numpy (for clients/python/mcl.py)", "pip install numpy");
        return;
    }
    let sc = scenario("nominal-four-legged-2007", 10.0);
    let py = exec("clients/python/mcl.py");
    let o = params(&py, &[("particles", ParamValue::Int(300))]);
    let a = run_all(&sc, "oracle", std::slice::from_ref(&py), &o);
    let b = run_all(&sc, "oracle", std::slice::from_ref(&py), &o);
    let (a, b) = (a[0].1.as_ref().unwrap(), b[0].1.as_ref().unwrap());
    assert_eq!(a.summary.digest, b.summary.digest, "same seed, same run");
    assert!(a.summary.stats.pos_mae_m < 0.2, "{:?}", a.summary.stats);
}

#[test]
fn the_numpy_mcl_client_told_of_a_penalty_recovers_on_the_return_spots() {
    if !numpy_present() {
        common::tool_missing("numpy (for clients/python/mcl.py)", "pip install numpy");
        return;
    }
    // picked up at 8 s, put down on a touchline at 14 s: with `game_state` the client
    // re-seeds on the two return spots; without it, it has only its belief from before
    let sc = |announced: bool| {
        let text = format!(
            "field = \"spl-2020\"\nrobot = \"nao-v6\"\nduration_s = 20.0\nrender = false\n\
             [start]\nx_m = 2.0\ny_m = 1.0\n\
             [tour]\nwaypoints = [ {{ x_m = 3.0, y_m = -1.5 }}, {{ x_m = 0.5, y_m = 1.5 }} ]\n\
             [head]\npattern = \"sweep\"\nyaw_amplitude_deg = 80.0\nperiod_s = 5.0\n\
             [[events]]\nat_s = 8.0\nkind = \"penalty\"\nduration_s = 6.0\nannounced = {announced}\n"
        );
        fieldsim::scenario::load_str(&text, std::path::Path::new("told.toml"))
            .unwrap_or_else(|e| panic!("{e}"))
    };
    let py = exec("clients/python/mcl.py");
    let o = params(&py, &[("particles", ParamValue::Int(300))]);
    // the mean position error over the 2 s after the return (frames 14-16 s)
    let after = |announced: bool| {
        let res = run_all(&sc(announced), "oracle", std::slice::from_ref(&py), &o);
        let out = res[0].1.as_ref().unwrap_or_else(|e| panic!("{e}"));
        let err: Vec<f64> = out
            .frames_csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').collect::<Vec<_>>())
            .filter(|c| {
                let t: f64 = c[1].parse().unwrap();
                (14.2..16.2).contains(&t)
            })
            .map(|c| c[8].parse::<f64>().unwrap())
            .collect();
        assert!(err.len() > 50);
        err.iter().sum::<f64>() / err.len() as f64
    };
    let (told, untold) = (after(true), after(false));
    assert!(told < 0.3, "told: {told:.3} m after the return");
    assert!(
        untold > 2.0 * told,
        "told {told:.3} m, untold {untold:.3} m"
    );
}

/// A linked-in localizer for the library-API test: holds the announced start pose.
struct Hold(field::Pose2);

impl localization::Localizer for Hold {
    fn name(&self) -> &'static str {
        "test-hold"
    }
    fn predict(&mut self, _odometry: &field::Pose2) {}
    fn update(&mut self, _percepts: &field::Percepts) {}
    fn estimate(&self) -> localization::Estimate {
        localization::Estimate {
            pose: self.0,
            covariance: [[0.0; 3]; 3],
            confidence: 1.0,
        }
    }
}

fn hold(
    setup: &robot::RobotSetup<'_>,
) -> Result<Box<dyn localization::Localizer>, field::ParamError> {
    Ok(Box::new(Hold(setup.start_or_centre())))
}

#[test]
fn a_linked_localizer_runs_beside_the_builtins_with_its_parameters_checked() {
    fieldsim::external::register_localizer("test-hold", hold).unwrap();
    assert!(fieldsim::external::register_localizer("test-hold", hold).is_ok());
    assert!(fieldsim::external::register_localizer("mcl", hold).is_err());
    let sc = scenario("nominal-four-legged-2007", 2.0);
    let res = run_all(
        &sc,
        "oracle",
        &["test-hold".into(), "odometry".into()],
        &BTreeMap::new(),
    );
    let held = estimates(&res[0].1.as_ref().unwrap().frames_csv);
    assert_eq!(held.len(), 60);
    // the announced start is the one seed 3 drew (the suite's files are families)
    let start = sc
        .for_seed(3, fieldsim::boundary::world_root(3))
        .unwrap()
        .world
        .start;
    // frames.csv keeps 6 decimals
    assert!(
        held.iter()
            .all(|e| (e[0] - start.x).abs() < 1e-6 && (e[1] - start.y).abs() < 1e-6),
        "{:?} vs {start:?}",
        held[0]
    );
    assert!(res[1].1.is_ok());
    // a key it never reads is refused, as for a built-in
    let o = params("test-hold", &[("gain", ParamValue::Float(0.5))]);
    let res = run_all(&sc, "oracle", &["test-hold".into()], &o);
    let e = res[0].1.as_ref().unwrap_err();
    assert!(e.contains("gain"), "{e}");
}
