//! `fieldsim run … --record FILE.mcap` end to end, read back: with the `mcap` crate (every
//! channel with its Foxglove schema, message counts per channel of frames × localizers,
//! every message valid JSON of its schema's shape, the image and the particles decoded),
//! and with the `mcap` Python package (`scripts/mcap_summary.py`, which `.ci/run`
//! installs and requires; skipped with a loud message elsewhere). Recording changes no
//! log and no digest, two recordings of one run hold the same messages, closed-loop jobs get
//! topics of their own, and a bad path is refused before anything runs.

mod common;

use base64::Engine as _;
use common::{bin, ok, scratch, short_scenario};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// 3 s at 30 Hz.
const FRAMES: u64 = 90;
const LOCALIZERS: [&str; 4] = ["odometry", "mcl", "markov", "ukf-mht"];

/// `fieldsim run SCENARIO -l … --seed 3 --out OUT [--record FILE]`.
fn run(sc: &Path, out: &Path, record: Option<&Path>, detector: &str) -> std::process::Output {
    let mut c = bin();
    c.arg("run").arg(sc);
    for l in LOCALIZERS {
        c.args(["-l", l]);
    }
    c.args(["-d", detector, "--seed", "3", "--out"]).arg(out);
    if let Some(r) = record {
        c.arg("--record").arg(r);
    }
    c.output().unwrap()
}

fn digest(out: &Path, scenario: &str, detector: &str, localizer: &str) -> String {
    let s = std::fs::read_to_string(
        out.join(scenario)
            .join(detector)
            .join(localizer)
            .join("seed-3/summary.json"),
    )
    .unwrap();
    let v: serde_json::Value = serde_json::from_str(&s).unwrap();
    v["digest"].as_str().unwrap().to_string()
}

fn frames_csv(out: &Path, scenario: &str, localizer: &str) -> String {
    std::fs::read_to_string(
        out.join(scenario)
            .join("oracle")
            .join(localizer)
            .join("seed-3/frames.csv"),
    )
    .unwrap()
}

/// Topic → (schema name, messages), and every message by topic.
struct Readback {
    channels: BTreeMap<String, (String, u64)>,
    messages: BTreeMap<String, Vec<(u64, serde_json::Value)>>,
    metadata: BTreeMap<String, String>,
}

fn read_back(path: &Path) -> Readback {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::read::Summary::read(&bytes)
        .unwrap()
        .expect("a summary section");
    let stats = summary.stats.clone().expect("statistics");
    let mut channels = BTreeMap::new();
    for ch in summary.channels.values() {
        let schema = ch.schema.as_ref().expect("every channel has a schema");
        assert_eq!(schema.encoding, "jsonschema", "{}", ch.topic);
        assert_eq!(ch.message_encoding, "json", "{}", ch.topic);
        let text: serde_json::Value = serde_json::from_slice(&schema.data).unwrap();
        assert_eq!(text["title"], schema.name.as_str(), "{}", ch.topic);
        let n = stats
            .channel_message_counts
            .get(&ch.id)
            .copied()
            .unwrap_or(0);
        channels.insert(ch.topic.clone(), (schema.name.clone(), n));
    }
    let mut messages: BTreeMap<String, Vec<(u64, serde_json::Value)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: serde_json::Value = serde_json::from_slice(&m.data)
            .unwrap_or_else(|e| panic!("{}: not JSON: {e}", m.channel.topic));
        messages
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, v));
    }
    let total: usize = messages.values().map(Vec::len).sum();
    assert_eq!(total as u64, stats.message_count);
    let index = summary
        .metadata_indexes
        .first()
        .expect("the run's metadata");
    let metadata = mcap::read::metadata(&bytes, index).unwrap().metadata;
    Readback {
        channels,
        messages,
        metadata,
    }
}

/// What every channel should hold for a scripted run of [`LOCALIZERS`] over `FRAMES`
/// frames with `events` scenario events.
fn expected(events: u64) -> BTreeMap<String, (String, u64)> {
    let f = FRAMES;
    let n = LOCALIZERS.len() as u64;
    let mut e: BTreeMap<String, (String, u64)> = [
        ("/field", "foxglove.SceneUpdate", 1),
        ("/camera/image", "foxglove.RawImage", f),
        ("/truth/pose", "foxglove.PoseInFrame", f),
        ("/tf", "foxglove.FrameTransform", f * (1 + n)),
        ("/percepts", "foxglove.SceneUpdate", f),
        ("/events", "foxglove.Log", events),
        // particles: the particle filters and the grid; hypotheses: the Gaussian ones
        ("/localizer/mcl/particles", "foxglove.PointCloud", f),
        ("/localizer/markov/particles", "foxglove.PointCloud", f),
        ("/localizer/ukf-mht/hypotheses", "foxglove.SceneUpdate", f),
    ]
    .into_iter()
    .map(|(t, s, c)| (t.to_string(), (s.to_string(), c)))
    .collect();
    for l in LOCALIZERS {
        for (topic, schema) in [
            ("pose", "foxglove.PoseInFrame"),
            ("error", "fieldsim.LocalizationError"),
        ] {
            e.insert(format!("/localizer/{l}/{topic}"), (schema.to_string(), f));
        }
    }
    e
}

/// Events in frames.csv's `event` column (`a+b` is two).
fn events_of(frames_csv: &str) -> u64 {
    frames_csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(12).unwrap())
        .filter(|e| !e.is_empty())
        .map(|e| e.split('+').count() as u64)
        .sum()
}

struct Recorded {
    dir: common::Scratch,
    file: PathBuf,
    out: PathBuf,
    plain: PathBuf,
}

/// A scripted 3 s run with a kidnap, once plain and once recorded.
fn recorded(name: &str) -> Recorded {
    let dir = scratch("record", name);
    let sc = short_scenario(&dir, "short", "scripted", 1.5);
    let plain = dir.join("plain");
    ok(&run(&sc, &plain, None, "oracle"));
    let out = dir.join("out");
    let file = dir.join("rec/run.mcap");
    let o = run(&sc, &out, Some(&file), "oracle");
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("recorded ") && err.contains(" messages on "),
        "{err}"
    );
    Recorded {
        dir,
        file,
        out,
        plain,
    }
}

#[test]
fn a_recording_holds_every_channel_with_its_schema_and_one_message_per_frame_and_localizer() {
    let r = recorded("channels");
    let back = read_back(&r.file);
    let events = events_of(&frames_csv(&r.out, "short", "odometry"));
    assert_eq!(events, 1, "the scenario's one kidnap");
    assert_eq!(back.channels, expected(events));
    assert_eq!(back.metadata["scenario"], "short");
    assert_eq!(back.metadata["detector"], "oracle");
    assert_eq!(back.metadata["seed"], "3");
    assert_eq!(back.metadata["localizers"], LOCALIZERS.join(","));
    assert_eq!(back.metadata["frames"], FRAMES.to_string());

    // log times: simulated time, one per frame, increasing, on every per-frame topic
    let truth = &back.messages["/truth/pose"];
    let times: Vec<u64> = truth.iter().map(|(t, _)| *t).collect();
    assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
    let dt = 1e9 / 30.0;
    assert!((times[1] - times[0]) as f64 - dt < 1e3, "{times:?}");
    for l in LOCALIZERS {
        let pose: Vec<u64> = back.messages[&format!("/localizer/{l}/pose")]
            .iter()
            .map(|(t, _)| *t)
            .collect();
        assert_eq!(pose, times, "{l}");
    }

    // the recorded poses and errors are frames.csv's
    for l in LOCALIZERS {
        let csv = frames_csv(&r.out, "short", l);
        let poses = &back.messages[&format!("/localizer/{l}/pose")];
        let errors = &back.messages[&format!("/localizer/{l}/error")];
        for ((row, (_, pose)), (_, err)) in csv.lines().skip(1).zip(poses).zip(errors) {
            let c: Vec<f64> = row
                .split(',')
                .take(10)
                .map(|v| v.parse().unwrap())
                .collect();
            let p = &pose["pose"]["position"];
            assert!((p["x"].as_f64().unwrap() - c[5]).abs() < 1e-6, "{l}: {row}");
            assert!((p["y"].as_f64().unwrap() - c[6]).abs() < 1e-6, "{l}: {row}");
            assert_eq!(pose["frame_id"], "field");
            assert!(
                (err["pos_err_m"].as_f64().unwrap() - c[8]).abs() < 1e-6,
                "{l}"
            );
            assert!(
                (err["theta_err_deg"].as_f64().unwrap() - c[9]).abs() < 1e-5,
                "{l}"
            );
        }
    }

    // the image: rgb8 of the frame's size, every frame
    let b64 = base64::engine::general_purpose::STANDARD;
    for (_, img) in &back.messages["/camera/image"] {
        assert_eq!(img["encoding"], "rgb8");
        let (w, h) = (
            img["width"].as_u64().unwrap(),
            img["height"].as_u64().unwrap(),
        );
        assert_eq!((w, h), (208, 160));
        assert_eq!(img["step"].as_u64().unwrap(), 3 * w);
        let data = b64.decode(img["data"].as_str().unwrap()).unwrap();
        assert_eq!(data.len() as u64, 3 * w * h);
    }
    // not a black frame: the carpet is green
    let first = b64
        .decode(
            back.messages["/camera/image"][0].1["data"]
                .as_str()
                .unwrap(),
        )
        .unwrap();
    let (r_sum, g_sum): (u64, u64) = first
        .chunks_exact(3)
        .fold((0, 0), |(r, g), px| (r + px[0] as u64, g + px[1] as u64));
    assert!(g_sum > r_sum, "the camera image is mostly carpet green");

    // the belief: 1000 mcl particles, 30 × 20 × 8 markov cells, weights summing to 1
    for (topic, n) in [("mcl", 1000usize), ("markov", 4800)] {
        for (_, cloud) in &back.messages[&format!("/localizer/{topic}/particles")] {
            assert_eq!(cloud["point_stride"], 20);
            let names: Vec<&str> = cloud["fields"]
                .as_array()
                .unwrap()
                .iter()
                .map(|f| f["name"].as_str().unwrap())
                .collect();
            assert_eq!(names, ["x", "y", "z", "theta", "weight"]);
            let data = b64.decode(cloud["data"].as_str().unwrap()).unwrap();
            assert_eq!(data.len() % 20, 0);
            let k = data.len() / 20;
            assert!(k >= 1 && k <= n, "{topic}: {k} of {n} samples");
            let f32_at = |i: usize| f32::from_le_bytes(data[i..i + 4].try_into().unwrap());
            let weights: Vec<f64> = (0..k).map(|j| f32_at(20 * j + 16) as f64).collect();
            let (mass, wmax) = (
                weights.iter().sum::<f64>(),
                weights.iter().fold(0.0, |a: f64, &b| a.max(b)),
            );
            // what was left out weighs under PRUNE × the heaviest each
            let left_out = (n - k) as f64 * fieldsim::record::PRUNE * wmax;
            assert!(
                mass <= 1.0 + 1e-3 && mass >= 1.0 - left_out - 1e-3,
                "{topic}: {k} weights sum to {mass}"
            );
            assert!(
                weights
                    .iter()
                    .all(|&w| w >= fieldsim::record::PRUNE * wmax * (1.0 - 1e-6)),
                "{topic}: a sample below the pruning threshold"
            );
            assert!(
                (0..k).all(|j| f32_at(20 * j).abs() <= 3.5 && f32_at(20 * j + 4).abs() <= 2.5),
                "{topic}: samples on the carpet"
            );
        }
    }
    for (_, u) in &back.messages["/localizer/ukf-mht/hypotheses"] {
        let e = &u["entities"][0];
        assert_eq!(e["frame_id"], "field");
        assert_eq!(e["spheres"].as_array().unwrap().len(), 12, "12 hypotheses");
        assert_eq!(e["arrows"].as_array().unwrap().len(), 12);
    }

    // percepts: one ray per percept in the true robot's frame
    let csv = frames_csv(&r.out, "short", "odometry");
    for (row, (_, u)) in csv.lines().skip(1).zip(&back.messages["/percepts"]) {
        let e = &u["entities"][0];
        assert_eq!(e["frame_id"], "truth");
        let landmarks: usize = row.split(',').nth(11).unwrap().parse().unwrap();
        let rays = e["lines"].as_array().unwrap().len();
        assert!(rays >= landmarks, "{row}: {rays} rays"); // the ball is a percept too
    }
    // the tf tree: truth and every estimate under field
    let children: std::collections::BTreeSet<&str> = back.messages["/tf"]
        .iter()
        .map(|(_, t)| t["child_frame_id"].as_str().unwrap())
        .collect();
    let mut want: std::collections::BTreeSet<String> =
        LOCALIZERS.iter().map(|l| format!("estimate/{l}")).collect();
    want.insert("truth".into());
    assert_eq!(
        children,
        want.iter().map(String::as_str).collect(),
        "tf children"
    );
    // the kidnap as a log message at its frame
    let (t, log) = &back.messages["/events"][0];
    assert_eq!(log["message"], "kidnap");
    assert_eq!(log["level"], 2);
    assert!((*t as f64 / 1e9 - 1.5).abs() < 0.05, "kidnap at {t} ns");
    let _ = std::fs::remove_dir_all(&r.dir);
}

#[test]
fn recording_changes_no_log_and_two_recordings_hold_the_same_messages() {
    let r = recorded("digests");
    for l in LOCALIZERS {
        assert_eq!(
            digest(&r.out, "short", "oracle", l),
            digest(&r.plain, "short", "oracle", l),
            "{l}: recording changed the run"
        );
        for f in ["frames.csv", "detections.csv", "gt.tum", "est.tum"] {
            let p = |o: &Path| o.join("short/oracle").join(l).join("seed-3").join(f);
            assert_eq!(
                std::fs::read(p(&r.out)).unwrap(),
                std::fs::read(p(&r.plain)).unwrap()
            );
        }
    }
    // the same messages, in the same order, with the same times; the summary section's
    // channel and schema records come in the mcap crate's hash-map order, so the files
    // are compared by content
    let again = r.dir.join("again.mcap");
    let sc = r.dir.join("short.toml");
    ok(&run(&sc, &r.dir.join("out2"), Some(&again), "oracle"));
    let stream = |p: &Path| -> Vec<(String, u64, u32, Vec<u8>)> {
        let bytes = std::fs::read(p).unwrap();
        mcap::MessageStream::new(&bytes)
            .unwrap()
            .map(|m| {
                let m = m.unwrap();
                (
                    m.channel.topic.clone(),
                    m.log_time,
                    m.sequence,
                    m.data.to_vec(),
                )
            })
            .collect()
    };
    let (a, b) = (stream(&r.file), stream(&again));
    assert_eq!(a.len(), b.len());
    assert!(a == b, "two recordings of one run hold different messages");
    assert_eq!(read_back(&r.file).metadata, read_back(&again).metadata);
    // no temporary left beside the recordings
    let left: Vec<_> = std::fs::read_dir(r.file.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["run.mcap"]);
    let _ = std::fs::remove_dir_all(&r.dir);
}

#[test]
fn closed_loop_jobs_are_recorded_under_topics_of_their_own() {
    let dir = scratch("record", "closed");
    let sc = short_scenario(&dir, "short", "closed-loop", 1.5);
    let file = dir.join("closed.mcap");
    let o = bin()
        .arg("run")
        .arg(&sc)
        .args(["-l", "ekf", "-l", "mcl", "--seed", "3", "--out"])
        .arg(dir.join("out"))
        .arg("--record")
        .arg(&file)
        .output()
        .unwrap();
    ok(&o);
    let back = read_back(&file);
    for l in ["ekf", "mcl"] {
        for topic in ["camera/image", "truth/pose", "percepts"] {
            assert_eq!(
                back.channels[&format!("/run/{l}/{topic}")].1,
                FRAMES,
                "{l} {topic}"
            );
        }
        // its own truth and its estimate
        assert_eq!(back.channels[&format!("/run/{l}/tf")].1, 2 * FRAMES);
        assert_eq!(back.channels[&format!("/run/{l}/events")].1, 1);
        assert_eq!(back.channels[&format!("/localizer/{l}/pose")].1, FRAMES);
        let truth_frames: std::collections::BTreeSet<&str> = back.messages[&format!("/run/{l}/tf")]
            .iter()
            .map(|(_, t)| t["child_frame_id"].as_str().unwrap())
            .collect();
        assert_eq!(
            truth_frames,
            [format!("estimate/{l}"), format!("truth/{l}")]
                .iter()
                .map(String::as_str)
                .collect()
        );
    }
    assert_eq!(back.channels["/localizer/ekf/hypotheses"].1, FRAMES);
    assert_eq!(back.channels["/localizer/mcl/particles"].1, FRAMES);
    assert!(!back.channels.contains_key("/truth/pose"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_recording_path_that_is_not_mcap_is_refused_before_the_run() {
    let dir = scratch("record", "bad");
    let sc = short_scenario(&dir, "short", "scripted", 1.5);
    let o = bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(dir.join("out"))
        .arg("--record")
        .arg(dir.join("run.json"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("must end in .mcap"), "{err}");
    assert!(!dir.join("out/short").exists(), "nothing ran");
    // a directory in the way of the file
    std::fs::create_dir_all(dir.join("taken.mcap")).unwrap();
    let o = bin()
        .arg("run")
        .arg(&sc)
        .arg("--out")
        .arg(dir.join("out"))
        .arg("--record")
        .arg(dir.join("taken.mcap"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("taken.mcap") && err.contains("directory"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn python_mcap_available() -> bool {
    Command::new("python3")
        .args(["-c", "import mcap.reader"])
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn the_python_mcap_package_reads_the_recording_back() {
    if !python_mcap_available() {
        common::tool_missing(
            "the mcap Python package",
            "python3 -m pip install mcap==1.6.0",
        );
        return;
    }
    let r = recorded("python");
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scripts/mcap_summary.py");
    let o = Command::new("python3")
        .arg(&script)
        .arg("--json")
        .arg(&r.file)
        .output()
        .unwrap();
    ok(&o);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let events = events_of(&frames_csv(&r.out, "short", "odometry"));
    let got: BTreeMap<String, (String, u64)> = v["channels"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(topic, c)| {
            (
                topic.clone(),
                (
                    c["schema"].as_str().unwrap().to_string(),
                    c["messages"].as_u64().unwrap(),
                ),
            )
        })
        .collect();
    assert_eq!(got, expected(events));
    assert_eq!(v["metadata"]["fieldsim"]["scenario"], "short");
    // Python decoded every message as JSON and the image to its size
    assert_eq!(
        v["decoded"].as_u64().unwrap(),
        v["messages"].as_u64().unwrap()
    );
    assert_eq!(v["image"]["bytes"].as_u64().unwrap(), 208 * 160 * 3);
    let _ = std::fs::remove_dir_all(&r.dir);
}
